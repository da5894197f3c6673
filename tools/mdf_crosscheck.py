#!/usr/bin/env python3
"""Reads an MDF4 file written by `epas-tuner simulate --mf4` with asammdf (an independent
reader) and checks it against the CSV of the same run: the same channels, units, sample count,
time axis and values (the CSV carries 9 decimals). Exit 1 on any mismatch."""
import csv
import sys

from asammdf import MDF

UNITS = {"t_s": "s", "swa_deg": "deg", "swt_nm": "N m", "ay_g": "g", "yaw_rate_dps": "deg/s",
         "speed_kph": "km/h", "rack_pos_mm": "mm", "rack_force_n": "N"}


def main(mf4: str, csv_path: str) -> int:
    with open(csv_path, newline="") as f:
        rows = list(csv.DictReader(f))
    names = list(rows[0].keys())
    problems = []
    with MDF(mf4) as mdf:
        found = {c.name for c in mdf.iter_channels()}
        t = None
        for name in names:
            if name == "t_s":
                continue
            if name not in found:
                problems.append(f"{name}: missing in the MDF4 file")
                continue
            sig = mdf.get(name)
            if t is None:
                t = sig.timestamps
            if len(sig.samples) != len(rows):
                problems.append(f"{name}: {len(sig.samples)} samples, CSV {len(rows)}")
                continue
            worst = max(abs(float(r[name]) - float(v)) for r, v in zip(rows, sig.samples))
            if worst > 5e-9 * max(1.0, max(abs(float(r[name])) for r in rows)):
                problems.append(f"{name}: differs from the CSV by up to {worst}")
            want = UNITS.get(name)
            if want is not None and sig.unit != want:
                problems.append(f"{name}: unit {sig.unit!r}, expected {want!r}")
        if t is not None:
            worst_t = max(abs(float(r["t_s"]) - float(x)) for r, x in zip(rows, t))
            if worst_t > 5e-9:
                problems.append(f"t_s: master differs from the CSV by up to {worst_t}")
    for p in problems:
        print("MISMATCH", p)
    print(f"mdf cross-check: {len(names)} channels x {len(rows)} samples read by asammdf, "
          f"{len(problems)} mismatches")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
