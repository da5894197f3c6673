//! What the characteristics of a calibration file mean: the preset's `calibration` names,
//! the preset table each one fills, its units, and the conversion both ways.
//!
//! Written (and read back):
//!
//! | name key                      | block     | axes / value                          | units (X, Y, W)   |
//! |-------------------------------|-----------|---------------------------------------|-------------------|
//! | `bst_map`                     | KENNFELD  | SWT × speed → assist (no gain)        | Nm, km/h, Nm      |
//! | `bst_gain`                    | FESTWERT  | `ecu.bst.gain`                        | -                 |
//! | `active_return_curve`         | KENNLINIE | speed → `stiffness_nm_per_deg`        | km/h, Nm/deg      |
//! | `active_damping_curve`        | KENNLINIE | speed → `damping_nms_per_rad`         | km/h, Nms/rad     |
//! | `friction_compensation_curve` | KENNLINIE | speed → `torque_nm`                   | km/h, Nm          |
//! | `inertia_compensation_curve`  | KENNLINIE | speed → `inertia_kgm2`                | km/h, kgm^2       |
//! | `…_gain` (four)               | FESTWERT  | the table's `gain`                    | -                 |
//!
//! All torques are pinion-equivalent N·m, as in the preset. A table-form BST is written as
//! its own breakpoints (the sorted union when curves differ); a power-law or boost BST, which
//! an ECU map cannot hold, is sampled with the ECU's own curve function on a grid fine enough
//! that an evaluation of the imported table changes the cost J by well under 1 % (README).
//!
//! This module holds what both directions share: the names, the units each accepts and the
//! preset tables behind them. `export` writes a setup as blocks, `import` applies blocks to a
//! setup.

use epas_core::setup::load::Problem;
use epas_core::setup::param_table;
use epas_core::setup::{CalibrationNames, EcuParams};

mod export;
mod import;
#[cfg(test)]
mod tests;

pub use export::export_setup;
pub use import::{Applied, Import, Unknown, import_into};

/// What a characteristic's numbers are, for its unit check.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Quantity {
    Torque,
    Speed,
    StiffnessPerDeg,
    DampingPerRad,
    Inertia,
    Factor,
}

impl Quantity {
    /// The unit written on export (ASCII, see `dcm::write_dcm`).
    fn unit(self) -> &'static str {
        match self {
            Quantity::Torque => "Nm",
            Quantity::Speed => "km/h",
            Quantity::StiffnessPerDeg => "Nm/deg",
            Quantity::DampingPerRad => "Nms/rad",
            Quantity::Inertia => "kgm^2",
            Quantity::Factor => "-",
        }
    }

    /// Other spellings accepted on import, for the error message.
    fn other_spellings(self) -> &'static str {
        match self {
            Quantity::Torque => "\"N·m\", \"N m\", \"N*m\"",
            Quantity::Speed => "\"kph\"",
            Quantity::StiffnessPerDeg => "\"N·m/°\", \"N m/deg\"",
            Quantity::DampingPerRad => "\"N·m·s/rad\", \"N m s/rad\"",
            Quantity::Inertia => "\"kg·m²\", \"kg m^2\", \"kgm2\"",
            Quantity::Factor => "\"1\", \"\"",
        }
    }

    /// Whether a unit text means this quantity in the units this tool uses. Spellings differ
    /// between tools (`N·m`, `N m`, `°`), so the text is normalised first; a different unit
    /// (`N`, `mNm`, `rad` for degrees) is refused, as its numbers would be read wrongly.
    fn accepts(self, text: &str) -> bool {
        let n = normalise_unit(text);
        match self {
            Quantity::Torque => n == "Nm",
            Quantity::Speed => n == "km/h",
            Quantity::StiffnessPerDeg => n == "Nm/deg",
            Quantity::DampingPerRad => n == "Nms/rad",
            Quantity::Inertia => n == "kgm^2" || n == "kgm2",
            Quantity::Factor => matches!(n.as_str(), "-" | "1" | ""),
        }
    }
}

/// `N·m·s/rad` → `Nms/rad`, `°` → `deg`, `²` → `^2`, `kph` → `km/h`: separators between unit
/// symbols (space, middle dot, `*`, `.`) are dropped.
fn normalise_unit(text: &str) -> String {
    text.trim()
        .replace('°', "deg")
        .replace('²', "^2")
        .replace("kph", "km/h")
        .chars()
        .filter(|c| !matches!(c, ' ' | '·' | '⋅' | '*' | '.'))
        .collect()
}

/// One speed table of the ECU with its gain: active return, active damping, friction and
/// inertia compensation.
struct CurveSpec {
    /// JSON key in `calibration` of the curve (its gain's is the parameter table's `dcm_key`
    /// of `{path}.gain`).
    curve_key: &'static str,
    /// Preset path of the block, and of the values field inside it.
    path: &'static str,
    values_field: &'static str,
    quantity: Quantity,
    long_name: &'static str,
    gain_long_name: &'static str,
    names: fn(&CalibrationNames) -> (&str, &str, &str),
    get: fn(&EcuParams) -> SpeedTable<'_>,
    set: fn(&mut EcuParams) -> SpeedTableMut<'_>,
}

impl CurveSpec {
    /// The JSON key in `calibration` of the gain's DCM name, from the parameter table.
    fn gain_key(&self) -> &'static str {
        dcm_key(&format!("{}.gain", self.path))
    }
}

/// The JSON key in `calibration` of a scalar's DCM name: the parameter table's `dcm_key` of its
/// path (every gain the file holds has one; tested).
fn dcm_key(path: &str) -> &'static str {
    param_table::param(path)
        .and_then(|p| p.dcm_key)
        .unwrap_or("")
}

/// A speed table of the ECU as the file sees it: the axis, the values, the gain.
struct SpeedTable<'a> {
    speeds_kph: &'a [f64],
    values: &'a [f64],
    gain: f64,
}

/// [`SpeedTable`] to write into.
struct SpeedTableMut<'a> {
    speeds_kph: &'a mut Vec<f64>,
    values: &'a mut Vec<f64>,
    gain: &'a mut f64,
}

const CURVES: [CurveSpec; 4] = [
    CurveSpec {
        curve_key: "active_return_curve",
        path: "ecu.active_return",
        values_field: "stiffness_nm_per_deg",
        quantity: Quantity::StiffnessPerDeg,
        long_name: "Active return stiffness over vehicle speed (pinion angle, before the gain)",
        gain_long_name: "Active return gain: multiplier on the stiffness curve",
        names: |n| {
            (
                &n.active_return_curve,
                &n.active_return_gain,
                &n.return_function,
            )
        },
        get: |e| {
            let t = &e.active_return;
            SpeedTable {
                speeds_kph: &t.speeds_kph,
                values: &t.stiffness_nm_per_deg,
                gain: t.gain,
            }
        },
        set: |e| {
            let t = &mut e.active_return;
            SpeedTableMut {
                speeds_kph: &mut t.speeds_kph,
                values: &mut t.stiffness_nm_per_deg,
                gain: &mut t.gain,
            }
        },
    },
    CurveSpec {
        curve_key: "active_damping_curve",
        path: "ecu.active_damping",
        values_field: "damping_nms_per_rad",
        quantity: Quantity::DampingPerRad,
        long_name: "Active damping over vehicle speed (pinion rate, before the gain)",
        gain_long_name: "Active damping gain: multiplier on the damping curve",
        names: |n| {
            (
                &n.active_damping_curve,
                &n.active_damping_gain,
                &n.damping_function,
            )
        },
        get: |e| {
            let t = &e.active_damping;
            SpeedTable {
                speeds_kph: &t.speeds_kph,
                values: &t.damping_nms_per_rad,
                gain: t.gain,
            }
        },
        set: |e| {
            let t = &mut e.active_damping;
            SpeedTableMut {
                speeds_kph: &mut t.speeds_kph,
                values: &mut t.damping_nms_per_rad,
                gain: &mut t.gain,
            }
        },
    },
    CurveSpec {
        curve_key: "friction_compensation_curve",
        path: "ecu.friction_compensation",
        values_field: "torque_nm",
        quantity: Quantity::Torque,
        long_name: "Friction compensation torque over vehicle speed (pinion-equivalent, before the gains)",
        gain_long_name: "Friction compensation gain: multiplier on the torque curve",
        names: |n| {
            (
                &n.friction_compensation_curve,
                &n.friction_compensation_gain,
                &n.compensation_function,
            )
        },
        get: |e| {
            let t = &e.friction_compensation;
            SpeedTable {
                speeds_kph: &t.speeds_kph,
                values: &t.torque_nm,
                gain: t.gain,
            }
        },
        set: |e| {
            let t = &mut e.friction_compensation;
            SpeedTableMut {
                speeds_kph: &mut t.speeds_kph,
                values: &mut t.torque_nm,
                gain: &mut t.gain,
            }
        },
    },
    CurveSpec {
        curve_key: "inertia_compensation_curve",
        path: "ecu.inertia_compensation",
        values_field: "inertia_kgm2",
        quantity: Quantity::Inertia,
        long_name: "Inertia compensation over vehicle speed (pinion-equivalent, before the gains)",
        gain_long_name: "Inertia compensation gain: multiplier on the inertia curve",
        names: |n| {
            (
                &n.inertia_compensation_curve,
                &n.inertia_compensation_gain,
                &n.compensation_function,
            )
        },
        get: |e| {
            let t = &e.inertia_compensation;
            SpeedTable {
                speeds_kph: &t.speeds_kph,
                values: &t.inertia_kgm2,
                gain: t.gain,
            }
        },
        set: |e| {
            let t = &mut e.inertia_compensation;
            SpeedTableMut {
                speeds_kph: &mut t.speeds_kph,
                values: &mut t.inertia_kgm2,
                gain: &mut t.gain,
            }
        },
    },
];

const BST_MAP_LONG_NAME: &str = "BST assist torque (pinion-equivalent Nm) over torsion-bar torque and vehicle speed, before the BST gain";
const BST_GAIN_LONG_NAME: &str = "BST gain: multiplier on the whole assist map";

/// Long names of the FKT entries, by function key.
fn function_long_name(key: &str) -> &'static str {
    match key {
        "assist_function" => "EPAS basic steering torque (BST): assist map and gain",
        "return_function" => "EPAS active return",
        "damping_function" => "EPAS active damping",
        _ => "EPAS friction and inertia compensation",
    }
}

/// "at `path`: expected …, found … (and N more)", as the preset loader words it.
pub(super) fn problems_text(problems: &[Problem]) -> String {
    let Some(first) = problems.first() else {
        return "no problems recorded".to_owned();
    };
    match problems.len() {
        1 => first.to_string(),
        n => format!("{first} (and {} more)", n - 1),
    }
}
