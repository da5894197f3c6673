#!/usr/bin/env python3
"""Cross-check of `epas-tuner dcm export` with an independent DCM reader.

Reads an exported DCM file with dcmReader (PyPI) and compares every characteristic, axis and
value with the preset it was exported from, read here from the preset's JSON, so that neither
the Rust writer nor the Rust parser takes part in the check:

* the four speed curves and five gains equal the preset's numbers exactly;
* the BST map's Y axis is the curve speeds and its rows are the curves: a table BST at its
  own breakpoints exactly (between them, the linear interpolation the ECU uses); a power-law or
  boost BST through this file's own copy of the curve law (docs/model.md 4.5), to 1e-12 relative;
* units, FUNKTION names and the FUNKTIONEN list are the ones the tool writes;
* dcmReader logged no warning or error (it logs, rather than raises, on a size mismatch).

Usage: dcm_crosscheck.py --dcm FILE.dcm --preset PRESET.json
Exit 0 when everything matches, 1 on any mismatch (each one listed).
"""

import argparse
import importlib.metadata
import json
import logging
import math
import sys

DEFAULT_NAMES = {
    "bst_map": "EPAS_Bst_MAP",
    "bst_gain": "EPAS_Bst_Gain_C",
    "active_return_curve": "EPAS_ActRet_CUR",
    "active_return_gain": "EPAS_ActRet_Gain_C",
    "active_damping_curve": "EPAS_ActDamp_CUR",
    "active_damping_gain": "EPAS_ActDamp_Gain_C",
    "friction_compensation_curve": "EPAS_FricComp_CUR",
    "friction_compensation_gain": "EPAS_FricComp_Gain_C",
    "inertia_compensation_curve": "EPAS_InertComp_CUR",
    "inertia_compensation_gain": "EPAS_InertComp_Gain_C",
    "assist_function": "EPAS_Assist",
    "return_function": "EPAS_Return",
    "damping_function": "EPAS_Damping",
    "compensation_function": "EPAS_Compensation",
}

# (curve key, gain key, preset block, values field, unit of the values, function key)
CURVES = [
    ("active_return_curve", "active_return_gain", "active_return", "stiffness_nm_per_deg", "Nm/deg", "return_function"),
    ("active_damping_curve", "active_damping_gain", "active_damping", "damping_nms_per_rad", "Nms/rad", "damping_function"),
    ("friction_compensation_curve", "friction_compensation_gain", "friction_compensation", "torque_nm", "Nm", "compensation_function"),
    ("inertia_compensation_curve", "inertia_compensation_gain", "inertia_compensation", "inertia_kgm2", "kgm^2", "compensation_function"),
]

# The defaults of src/setup/params.rs for blocks an older preset may leave out.
ECU_DEFAULTS = {
    "friction_compensation": {"gain": 1.0, "speeds_kph": [0, 50, 100, 150], "torque_nm": [0.7, 0.9, 0.9, 0.9]},
    "inertia_compensation": {"gain": 1.0, "speeds_kph": [0, 150], "inertia_kgm2": [0.06, 0.06]},
}


class Collect(logging.Handler):
    """Keeps every warning and error dcmReader logs."""

    def __init__(self):
        super().__init__(level=logging.WARNING)
        self.records = []

    def emit(self, record):
        self.records.append(record.getMessage())


def curve_assist_nm(curve, form, t, pinion_radius_m):
    """Assist of one BST curve at torsion-bar torque t (docs/model.md 4.5), independent of the Rust."""
    t = abs(t)
    if form == "power_law":
        return 0.0 if t <= 0 else pinion_radius_m * (t / curve["a"]) ** (1.0 / curve["b"])
    if form == "power_law_total":
        if t <= 0:
            return 0.0
        return max(pinion_radius_m * (t / curve["a"]) ** (1.0 / curve["b"]) - t, 0.0)
    if form == "boost":
        excess = t - curve.get("t0_nm", 0.0)
        return 0.0 if excess <= 0 else curve["a"] * excess ** curve["b"]
    xs, ys = curve["swt_nm"], curve["assist_nm"]
    if t in xs:
        return ys[xs.index(t)]
    i = len(xs) - 2
    for k in range(len(xs) - 1):
        if t < xs[k + 1]:
            i = k
            break
    value = ys[i] + (t - xs[i]) / (xs[i + 1] - xs[i]) * (ys[i + 1] - ys[i])
    return max(value, 0.0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dcm", required=True)
    ap.add_argument("--preset", required=True)
    args = ap.parse_args()

    collect = Collect()
    logging.getLogger().addHandler(collect)
    from dcmReader.dcm_reader import DcmReader  # noqa: E402 (after the log handler)

    # dcmReader configures the root logger at DEBUG; its info lines are noise here.
    logging.getLogger().setLevel(logging.WARNING)

    with open(args.preset, encoding="utf-8") as f:
        preset = json.load(f)
    names = dict(DEFAULT_NAMES)
    names.update(preset.get("calibration", {}))
    ecu = preset["ecu"]
    for key, default in ECU_DEFAULTS.items():
        ecu.setdefault(key, default)

    reader = DcmReader()
    # The export is ASCII, so both encodings read it the same; Latin-1 is what INCA uses.
    reader.read(args.dcm, file_encoding="latin-1")

    problems = []
    checked = 0

    def same(what, got, expected, rel=0.0):
        nonlocal checked
        checked += 1
        got, expected = float(got), float(expected)
        if rel == 0.0:
            ok = got == expected
        else:
            ok = abs(got - expected) <= rel * max(abs(expected), 1e-300) or got == expected
        if not ok:
            problems.append(f"{what}: dcmReader read {got!r}, the preset gives {expected!r}")

    def text(what, got, expected):
        if got != expected:
            problems.append(f"{what}: dcmReader read {got!r}, expected {expected!r}")

    def one(items, name, kind):
        found = [i for i in items if i.name == name]
        if len(found) != 1:
            problems.append(f"{kind} {name}: found {len(found)} times")
            return None
        return found[0]

    functions = [f.name for f in reader.get_functions()]
    for key in ("assist_function", "return_function", "damping_function", "compensation_function"):
        if names[key] not in functions:
            problems.append(f"FUNKTIONEN lacks {names[key]} ({key}); it has {functions}")

    # The BST map, without the gain.
    bst = ecu["bst"]
    form = bst["form"]
    pinion_radius_m = preset["steering"]["rack_travel_per_rev_mm"] / 1000.0 / (2.0 * math.pi)
    m = one(reader.get_characteristic_maps(), names["bst_map"], "KENNFELD")
    if m is not None:
        text(f"{m.name} EINHEIT_X", m.unit_x, "Nm")
        text(f"{m.name} EINHEIT_Y", m.unit_y, "km/h")
        text(f"{m.name} EINHEIT_W", m.unit_values, "Nm")
        text(f"{m.name} FUNKTION", m.function, names["assist_function"])
        speeds = [c["speed_kph"] for c in bst["curves"]]
        ys = list(m.values.keys())
        if [float(y) for y in ys] != [float(s) for s in speeds]:
            problems.append(f"{m.name} ST/Y {ys} are not the curve speeds {speeds}")
        if (m.x_dimension, m.y_dimension) != (len(next(iter(m.values.values()), {})), len(speeds)):
            problems.append(f"{m.name}: header {m.x_dimension} x {m.y_dimension} does not fit the values")
        rel = 0.0 if form == "table" else 1e-12
        for y, curve in zip(ys, bst["curves"]):
            row = m.values[y]
            xs = [float(x) for x in row.keys()]
            if xs != sorted(xs) or xs[0] != 0.0:
                problems.append(f"{m.name} ST/X {xs} is not sorted from 0")
            if form == "table":
                missing = [t for t in curve["swt_nm"] if float(t) not in xs]
                if missing:
                    problems.append(f"{m.name}: the curve at {y} km/h lacks breakpoints {missing}")
            elif sum(1 for t in xs if 0.0 <= t <= 8.0) < 16:
                problems.append(f"{m.name}: fewer than 16 points from 0 to 8 N m: {xs}")
            for x, value in row.items():
                expected = curve_assist_nm(curve, form, float(x), pinion_radius_m)
                # Between a table's breakpoints the interpolation may round differently.
                own = form != "table" or float(x) in [float(t) for t in curve["swt_nm"]]
                same(f"{m.name} at ({x} Nm, {y} km/h)", value, expected, rel if own else 1e-12)

    params = reader.get_parameters()
    gain = one(params, names["bst_gain"], "FESTWERT")
    if gain is not None:
        same(f"{gain.name}", gain.value, bst.get("gain", 1.0))
        text(f"{gain.name} EINHEIT_W", gain.unit, "-")
        text(f"{gain.name} FUNKTION", gain.function, names["assist_function"])

    lines = reader.get_characteristic_lines()
    for curve_key, gain_key, block, field, unit, function_key in CURVES:
        table = ecu[block]
        c = one(lines, names[curve_key], "KENNLINIE")
        if c is not None:
            text(f"{c.name} EINHEIT_X", c.unit_x, "km/h")
            text(f"{c.name} EINHEIT_W", c.unit_values, unit)
            text(f"{c.name} FUNKTION", c.function, names[function_key])
            xs = list(c.values.keys())
            if c.x_dimension != len(table["speeds_kph"]) or len(xs) != len(table["speeds_kph"]):
                problems.append(f"{c.name}: {c.x_dimension} / {len(xs)} points, the preset has {len(table['speeds_kph'])}")
            for x, speed in zip(xs, table["speeds_kph"]):
                same(f"{c.name} ST/X", x, speed)
            for (x, value), expected in zip(c.values.items(), table[field]):
                same(f"{c.name} at {x} km/h", value, expected)
        g = one(params, names[gain_key], "FESTWERT")
        if g is not None:
            same(f"{g.name}", g.value, table["gain"])
            text(f"{g.name} EINHEIT_W", g.unit, "-")
            text(f"{g.name} FUNKTION", g.function, names[function_key])

    extra = (
        len(reader.get_block_parameters())
        + len(reader.get_fixed_characteristic_lines())
        + len(reader.get_group_characteristic_lines())
        + len(reader.get_fixed_characteristic_maps())
        + len(reader.get_group_characteristic_maps())
        + len(reader.get_distributions())
    )
    if extra:
        problems.append(f"{extra} characteristics of types the export never writes")
    total = len(params) + len(lines) + len(reader.get_characteristic_maps())
    if total != 10:
        problems.append(f"{total} characteristics, expected 10")
    for message in collect.records:
        problems.append(f"dcmReader logged: {message}")

    version = importlib.metadata.version("dcmReader")
    if problems:
        print(f"dcm cross-check FAILED (dcmReader {version}, {args.dcm}):")
        for p in problems:
            print(f"  {p}")
        return 1
    print(
        f"dcm cross-check passed: dcmReader {version} read {total} characteristics of {args.dcm}, "
        f"{checked} values and axis points equal to {args.preset} (BST form {form})"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
