#!/usr/bin/env python3
"""Makes the MDF4 test fixtures under tests/data/measured/ from a simulated run, once.

The fixtures are committed; no test needs Python. Run (asammdf as a tool, in a throw-away venv):

    python3 -m venv /tmp/venv && /tmp/venv/bin/pip install asammdf==8.8.35 numpy
    cargo run --release -- simulate --case OC-100-ay3 --csv /tmp/oc100.csv
    /tmp/venv/bin/python tools/make_mdf_fixture.py /tmp/oc100.csv tests/data/measured

Writes:
  oc100.csv          the run at 100 Hz with our channel names (the reference for the tests);
  oc100_same.mf4     the same numbers, bit for bit, under logger names in one 100 Hz group;
  oc100_logger.mf4   logger names and units (rad, m/s^2, m/s) in two groups, 100 Hz and 50 Hz;
  logger_map.json    the channel mapping that brings oc100_logger.mf4 back to our units.
"""
import csv
import json
import math
import sys
from pathlib import Path

import numpy as np
from asammdf import MDF, Signal

KEEP = ["t_s", "swa_deg", "swt_nm", "ay_g", "yaw_rate_dps", "speed_kph"]
DECIMATE = 10  # 1 kHz -> 100 Hz
G = 9.80665


def main(src: str, out_dir: str) -> None:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with open(src, newline="") as f:
        rows = list(csv.DictReader(f))[::DECIMATE]
    # The CSV is the reference: write it with the 9 decimals our CSV writer uses, and build
    # every MDF from the parsed text so the numbers are the same floats.
    with open(out / "oc100.csv", "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(KEEP)
        for r in rows:
            w.writerow([f"{float(r[k]):.9f}" for k in KEEP])
    with open(out / "oc100.csv", newline="") as f:
        parsed = list(csv.DictReader(f))
    cols = {k: np.array([float(r[k]) for r in parsed]) for k in KEEP}
    t = cols["t_s"]

    same = MDF(version="4.10")
    same.append(
        [
            Signal(cols["swa_deg"], t, name="SteerWhlAg", unit="deg"),
            Signal(cols["swt_nm"], t, name="SteerWhlTq", unit="N m"),
            Signal(cols["ay_g"], t, name="AccY", unit="g"),
            Signal(cols["yaw_rate_dps"], t, name="YawRate", unit="deg/s"),
            Signal(cols["speed_kph"], t, name="VehSpd", unit="km/h"),
        ],
        comment="OC-100-ay3 at 100 Hz, our units under logger names",
    )
    same.save(out / "oc100_same.mf4", overwrite=True, compression=0)

    logger = MDF(version="4.10")
    logger.append(
        [
            Signal(cols["swa_deg"] * math.pi / 180.0, t, name="SteerWhlAg", unit="rad"),
            Signal(cols["swt_nm"], t, name="SteerWhlTq", unit="N m"),
            Signal(cols["speed_kph"] / 3.6, t, name="VehSpd", unit="m/s"),
        ],
        comment="steering at 100 Hz",
    )
    logger.append(
        [
            Signal(cols["ay_g"][::2] * G, t[::2], name="AccY", unit="m/s^2"),
            Signal(cols["yaw_rate_dps"][::2] * math.pi / 180.0, t[::2], name="YawRate", unit="rad/s"),
        ],
        comment="inertial unit at 50 Hz",
    )
    logger.save(out / "oc100_logger.mf4", overwrite=True, compression=0)

    mapping = {
        "swa_deg": f"SteerWhlAg*{180.0 / math.pi!r}",
        "swt_nm": "SteerWhlTq",
        "speed_kph": "VehSpd*3.6",
        "ay_g": f"AccY*{1.0 / G!r}",
        "yaw_rate_dps": f"YawRate*{180.0 / math.pi!r}",
    }
    (out / "logger_map.json").write_text(json.dumps(mapping, indent=2) + "\n")

    # Read back with asammdf as a check of what was written.
    for name in ["oc100_same.mf4", "oc100_logger.mf4"]:
        with MDF(out / name) as m:
            print(name, [(c.name, len(c.samples)) for c in m.iter_channels()])


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
