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

use epas_core::model::ecu::curve_assist_nm;
use epas_core::model::steering::SteeringGeometry;
use epas_core::setup::load::Problem;
use epas_core::setup::validate::validation_problems;
use epas_core::setup::{BstCurve, BstForm, CalibrationNames, EcuParams, Setup};

use super::CalibrationError;
use super::dcm::{Block, BlockKind, DcmFile, Function, Note, Unit, Values};

/// The SWT grid a power-law or boost BST is sampled on, on top of the preset's own table
/// breakpoints, as (end of segment, step) in N·m: 25 points from 0 to 8 N·m, 0.125 N·m apart
/// below 1 N·m. The on-centre metrics live below 1–2 N·m, where the power law (assist ∝ T^2.9)
/// bends most for its size: a uniform 0.5 N·m grid moved the default car's J by 1.9 %, this one
/// by 0.07 % (a 0.25 N·m grid by 0.46 %; steps above 4 N·m do not change J at all, the motor
/// limit caps the assist there). Above 8 N·m the ECU extrapolates the last slope.
const SAMPLE_GRID_NM: [(f64, f64); 3] = [(1.0, 0.125), (2.0, 0.25), (8.0, 0.5)];
/// Table breakpoints of a non-table BST beyond this are not sampled: they are no driver's
/// torque, and a power law there can overflow.
const SAMPLE_TABLE_MAX_NM: f64 = 20.0;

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
    /// JSON keys in `calibration` of the curve and its gain.
    curve_key: &'static str,
    gain_key: &'static str,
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
        gain_key: "active_return_gain",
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
        gain_key: "active_damping_gain",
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
        gain_key: "friction_compensation_gain",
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
        gain_key: "inertia_compensation_gain",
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

// ---------------------------------------------------------------------------------------------
// Export

/// The setup's ECU tables and gains as a DCM file, under the preset's `calibration` names.
/// The setup must validate (its tables are written as they are).
pub fn export_setup(setup: &Setup) -> Result<DcmFile, CalibrationError> {
    let problems = validation_problems(setup);
    if !problems.is_empty() {
        return Err(CalibrationError::InvalidSetup(
            epas_core::setup::load::SetupError::Invalid {
                file: "setup".to_owned(),
                problems,
            },
        ));
    }
    let names = &setup.calibration;
    let bst = &setup.ecu.bst;
    let map = bst_map(setup)?;
    let sampled = match bst.form {
        BstForm::Table => "its table breakpoints".to_owned(),
        _ => format!(
            "form {} sampled with the ECU's curve law on {} torques",
            form_name(bst.form),
            match &map {
                Values::Map { x, .. } => x.len(),
                _ => 0,
            }
        ),
    };
    let mut blocks = vec![
        block(
            &names.bst_map,
            BST_MAP_LONG_NAME,
            &names.assist_function,
            [
                Some(Quantity::Torque),
                Some(Quantity::Speed),
                Some(Quantity::Torque),
            ],
            map,
        ),
        block(
            &names.bst_gain,
            BST_GAIN_LONG_NAME,
            &names.assist_function,
            [None, None, Some(Quantity::Factor)],
            Values::Scalar(bst.gain),
        ),
    ];
    for spec in &CURVES {
        let (curve_name, gain_name, function) = (spec.names)(names);
        let table = (spec.get)(&setup.ecu);
        blocks.push(block(
            curve_name,
            spec.long_name,
            function,
            [Some(Quantity::Speed), None, Some(spec.quantity)],
            Values::Curve {
                x: table.speeds_kph.to_vec(),
                w: table.values.to_vec(),
            },
        ));
        blocks.push(block(
            gain_name,
            spec.gain_long_name,
            function,
            [None, None, Some(Quantity::Factor)],
            Values::Scalar(table.gain),
        ));
    }
    let mut functions: Vec<Function> = Vec::new();
    for (key, name) in names.functions() {
        if !functions.iter().any(|f| f.name == name) {
            functions.push(Function {
                name: name.to_owned(),
                version: String::new(),
                long_name: function_long_name(key).to_owned(),
            });
        }
    }
    Ok(DcmFile {
        comments: vec![
            format!(
                "EPAS calibration of preset \"{}\", written by epas-tuner {}",
                setup.name,
                env!("CARGO_PKG_VERSION")
            ),
            "Torques are pinion-equivalent Nm.".to_owned(),
            format!(
                "{} excludes the BST gain {}, which multiplies it; BST from {sampled}.",
                names.bst_map, names.bst_gain
            ),
        ],
        functions,
        blocks,
        notes: Vec::new(),
    })
}

fn block(
    name: &str,
    long_name: &str,
    function: &str,
    [x, y, w]: [Option<Quantity>; 3],
    values: Values,
) -> Block {
    let unit = |q: Option<Quantity>| q.map(|q| Unit::new(q.unit()));
    Block {
        name: name.to_owned(),
        long_name: long_name.to_owned(),
        functions: vec![function.to_owned()],
        unit_x: unit(x),
        unit_y: unit(y),
        unit_w: unit(w),
        values,
        line: 0,
        text_line: None,
    }
}

fn form_name(form: BstForm) -> &'static str {
    match form {
        BstForm::PowerLaw => "power_law",
        BstForm::PowerLawTotal => "power_law_total",
        BstForm::Table => "table",
        BstForm::Boost => "boost",
    }
}

/// Sorted, duplicate-free union of torque breakpoints.
fn sorted_union(points: impl IntoIterator<Item = f64>) -> Vec<f64> {
    let mut xs: Vec<f64> = points.into_iter().collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    xs
}

/// The BST curves as one map: the X axis is the curves' common breakpoints (table form) or
/// a sampling grid (other forms), one row per curve speed, without the gain.
fn bst_map(setup: &Setup) -> Result<Values, CalibrationError> {
    let bst = &setup.ecu.bst;
    // The pinion radius the ECU's curves are built with: `sim` takes it from the rack's
    // c-factor through `SteeringGeometry` and hands it to `Ecu::new` → `Bst::new`.
    let pinion_radius_m = SteeringGeometry::new(&setup.steering).pinion_radius_m;
    let x = match bst.form {
        BstForm::Table => sorted_union(
            bst.curves
                .iter()
                .flat_map(|c| c.torsion_bar_torque_nm.iter().copied()),
        ),
        _ => {
            let table = bst
                .curves
                .iter()
                .flat_map(|c| c.torsion_bar_torque_nm.iter().copied())
                .filter(|t| (0.0..=SAMPLE_TABLE_MAX_NM).contains(t));
            sorted_union(sample_grid_nm().into_iter().chain(table))
        }
    };
    let mut w = Vec::with_capacity(bst.curves.len());
    for curve in &bst.curves {
        let row: Vec<f64> = x
            .iter()
            .map(|&t| sample(curve, bst.form, t, pinion_radius_m))
            .collect();
        if let Some(i) = row.iter().position(|v| !v.is_finite()) {
            return Err(CalibrationError::Export(format!(
                "the BST curve at {} km/h gives no finite assist at {} N·m",
                curve.speed_kph, x[i]
            )));
        }
        w.push(row);
    }
    Ok(Values::Map {
        x,
        y: bst.curves.iter().map(|c| c.speed_kph).collect(),
        w,
    })
}

/// The points of [`SAMPLE_GRID_NM`], 0 included. Every one is a multiple of 1/8, exact in
/// binary, so a table breakpoint at the same torque merges with it.
fn sample_grid_nm() -> Vec<f64> {
    let mut grid = vec![0.0];
    for (end, step) in SAMPLE_GRID_NM {
        while let Some(&last) = grid.last()
            && last + step <= end + 1e-9
        {
            grid.push(last + step);
        }
    }
    grid
}

/// One curve's assist at `t_nm`. A table's own breakpoint gives its own value: the
/// interpolation `a + 1·(b − a)` at a right-hand node need not give `b` to the bit, and an
/// export → import must give the table back unchanged. Between breakpoints (a union point of
/// another curve) and for the analytic forms, the ECU's own curve evaluation answers.
fn sample(curve: &BstCurve, form: BstForm, t_nm: f64, pinion_radius_m: f64) -> f64 {
    if form == BstForm::Table
        && let Some(i) = curve.torsion_bar_torque_nm.iter().position(|&s| s == t_nm)
        && let Some(&own) = curve.assist_nm.get(i)
    {
        return own;
    }
    curve_assist_nm(curve, form, t_nm, pinion_radius_m)
}

// ---------------------------------------------------------------------------------------------
// Import

/// One characteristic of the file that changed the preset.
#[derive(Debug, Clone, PartialEq)]
pub struct Applied {
    pub name: String,
    pub kind: BlockKind,
    /// Line of its header in the file.
    pub line: usize,
    /// What it replaced, e.g. "ecu.bst.curves: form table, 7 curves × 17 SWT points".
    pub target: String,
}

/// A characteristic whose name the preset's `calibration` section does not map.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Unknown {
    pub name: String,
    pub kind: BlockKind,
    pub line: usize,
}

/// The result of applying a calibration file to a setup.
#[derive(Debug, Clone)]
pub struct Import {
    /// The setup with the file's characteristics applied; validated.
    pub setup: Setup,
    pub applied: Vec<Applied>,
    pub unknown: Vec<Unknown>,
    /// What the parser skipped (other block types, unused keywords).
    pub notes: Vec<Note>,
}

/// What a known name stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Slot {
    BstMap,
    BstGain,
    Curve(usize),
    Gain(usize),
}

impl Slot {
    fn kind(self) -> BlockKind {
        match self {
            Slot::BstMap => BlockKind::Kennfeld,
            Slot::Curve(_) => BlockKind::Kennlinie,
            Slot::BstGain | Slot::Gain(_) => BlockKind::Festwert,
        }
    }

    fn key(self) -> &'static str {
        match self {
            Slot::BstMap => "bst_map",
            Slot::BstGain => "bst_gain",
            Slot::Curve(i) => CURVES[i].curve_key,
            Slot::Gain(i) => CURVES[i].gain_key,
        }
    }

    /// Units expected for X, Y and W.
    fn quantities(self) -> [Option<Quantity>; 3] {
        match self {
            Slot::BstMap => [
                Some(Quantity::Torque),
                Some(Quantity::Speed),
                Some(Quantity::Torque),
            ],
            Slot::Curve(i) => [Some(Quantity::Speed), None, Some(CURVES[i].quantity)],
            Slot::BstGain | Slot::Gain(_) => [None, None, Some(Quantity::Factor)],
        }
    }

    /// Preset fields it writes, to tell which characteristic a validation problem came from.
    fn paths(self) -> Vec<String> {
        match self {
            Slot::BstMap => vec!["ecu.bst.curves".into(), "ecu.bst.form".into()],
            Slot::BstGain => vec!["ecu.bst.gain".into()],
            Slot::Curve(i) => vec![
                format!("{}.speeds_kph", CURVES[i].path),
                format!("{}.{}", CURVES[i].path, CURVES[i].values_field),
            ],
            Slot::Gain(i) => vec![format!("{}.gain", CURVES[i].path)],
        }
    }
}

fn slot_of(names: &CalibrationNames, name: &str) -> Option<Slot> {
    if name == names.bst_map {
        return Some(Slot::BstMap);
    }
    if name == names.bst_gain {
        return Some(Slot::BstGain);
    }
    CURVES.iter().enumerate().find_map(|(i, spec)| {
        let (curve, gain, _) = (spec.names)(names);
        if name == curve {
            Some(Slot::Curve(i))
        } else if name == gain {
            Some(Slot::Gain(i))
        } else {
            None
        }
    })
}

/// Applies the characteristics of `dcm` that the setup's `calibration` names map, reports the
/// others, and validates the result; `file` names the DCM file in errors.
///
/// A BST map replaces the BST with a `form: table` one: a curve at each Y speed, the X axis
/// as its `swt_nm`, the row as its `assist_nm`; a curve at a speed the preset already has
/// keeps that curve's power-law numbers (`a`, `b`, `t0_nm`), so switching the form back still
/// works. A curve replaces its table, its X axis becoming `speeds_kph`; a FESTWERT replaces
/// its gain. Sizes, numbers and units are checked against what [`export_setup`] writes.
pub fn import_into(setup: &Setup, dcm: &DcmFile, file: &str) -> Result<Import, CalibrationError> {
    let names = &setup.calibration;
    let mut out = setup.clone();
    let mut applied: Vec<Applied> = Vec::new();
    let mut unknown = Vec::new();
    // (slot, header line, name) of every applied characteristic.
    let mut written: Vec<(Slot, usize, &str)> = Vec::new();
    let syntax = |line: usize, message: String| CalibrationError::Syntax {
        file: file.to_owned(),
        line,
        message,
    };
    for b in &dcm.blocks {
        let kind = b.values.kind();
        let Some(slot) = slot_of(names, &b.name) else {
            unknown.push(Unknown {
                name: b.name.clone(),
                kind,
                line: b.line,
            });
            continue;
        };
        if let Some((_, first, _)) = written.iter().find(|(s, ..)| *s == slot) {
            return Err(syntax(
                b.line,
                format!("{} is given twice (first at line {first})", b.name),
            ));
        }
        if kind != slot.kind() {
            return Err(syntax(
                b.line,
                format!(
                    "expected {} as a {} (the preset's `calibration.{}`), found a {}",
                    b.name,
                    slot.kind().keyword(),
                    slot.key(),
                    kind.keyword()
                ),
            ));
        }
        if let Some(line) = b.text_line {
            return Err(syntax(
                line,
                format!(
                    "expected numbers in {} {}, found text",
                    kind.keyword(),
                    b.name
                ),
            ));
        }
        for (axis, unit, quantity) in [
            ("EINHEIT_X", &b.unit_x, slot.quantities()[0]),
            ("EINHEIT_Y", &b.unit_y, slot.quantities()[1]),
            ("EINHEIT_W", &b.unit_w, slot.quantities()[2]),
        ] {
            if let (Some(u), Some(q)) = (unit, quantity)
                && !q.accepts(&u.text)
            {
                return Err(syntax(
                    u.line,
                    format!(
                        "{}: expected {axis} \"{}\" (also accepted: {}), found \"{}\"",
                        b.name,
                        q.unit(),
                        q.other_spellings(),
                        u.text
                    ),
                ));
            }
        }
        let target = apply(&mut out, slot, &b.values);
        written.push((slot, b.line, &b.name));
        applied.push(Applied {
            name: b.name.clone(),
            kind,
            line: b.line,
            target,
        });
    }
    if applied.is_empty() {
        let mut found: Vec<String> = dcm.blocks.iter().take(8).map(|b| b.name.clone()).collect();
        if dcm.blocks.len() > 8 {
            found.push("…".into());
        }
        if found.is_empty() {
            found.push("no FESTWERT, KENNLINIE or KENNFELD".into());
        }
        return Err(CalibrationError::NothingKnown {
            file: file.to_owned(),
            found: found.join(", "),
        });
    }
    let problems = validation_problems(&out);
    if let Some(first) = problems.first() {
        let culprit = written.iter().find(|(slot, ..)| {
            slot.paths().iter().any(|p| {
                first.path == *p
                    || first.path.starts_with(&format!("{p}["))
                    || first.path.starts_with(&format!("{p}."))
            })
        });
        let what = culprit.map_or_else(
            || "the file".to_owned(),
            |(_, line, name)| format!("{name} (line {line})"),
        );
        return Err(CalibrationError::Invalid {
            file: file.to_owned(),
            what,
            problems,
        });
    }
    Ok(Import {
        setup: out,
        applied,
        unknown,
        notes: dcm.notes.clone(),
    })
}

/// Writes one characteristic into the setup (kind and units already checked); returns what
/// it replaced, for the report.
fn apply(setup: &mut Setup, slot: Slot, values: &Values) -> String {
    match (slot, values) {
        (Slot::BstMap, Values::Map { x, y, w }) => {
            let bst = &mut setup.ecu.bst;
            let curves: Vec<BstCurve> = y
                .iter()
                .zip(w)
                .map(|(&speed_kph, row)| {
                    let old = bst.curves.iter().find(|c| c.speed_kph == speed_kph);
                    BstCurve {
                        speed_kph,
                        a: old.map_or(0.0, |c| c.a),
                        b: old.map_or(0.0, |c| c.b),
                        t0_nm: old.map_or(0.0, |c| c.t0_nm),
                        torsion_bar_torque_nm: x.clone(),
                        assist_nm: row.clone(),
                    }
                })
                .collect();
            bst.form = BstForm::Table;
            bst.curves = curves;
            format!(
                "ecu.bst.curves: form table, {} curves × {} SWT points",
                y.len(),
                x.len()
            )
        }
        (Slot::BstGain, Values::Scalar(v)) => {
            setup.ecu.bst.gain = *v;
            format!("ecu.bst.gain = {v}")
        }
        (Slot::Curve(i), Values::Curve { x, w }) => {
            let table = (CURVES[i].set)(&mut setup.ecu);
            *table.speeds_kph = x.clone();
            *table.values = w.clone();
            format!(
                "{}.speeds_kph and .{}: {} speeds",
                CURVES[i].path,
                CURVES[i].values_field,
                x.len()
            )
        }
        (Slot::Gain(i), Values::Scalar(v)) => {
            *(CURVES[i].set)(&mut setup.ecu).gain = *v;
            format!("{}.gain = {v}", CURVES[i].path)
        }
        // `import_into` checked the kind against the slot before calling.
        _ => String::new(),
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

#[cfg(test)]
mod tests {
    use super::*;
    use epas_core::setup::load::default_setup;

    #[test]
    fn unit_spellings() {
        for ok in ["Nm", "N·m", "N m", "N*m", "N.m", " Nm "] {
            assert!(Quantity::Torque.accepts(ok), "{ok}");
        }
        for bad in ["N", "mNm", "nm", "Nm/deg", "kNm"] {
            assert!(!Quantity::Torque.accepts(bad), "{bad}");
        }
        for ok in ["km/h", "kph", "km / h"] {
            assert!(Quantity::Speed.accepts(ok), "{ok}");
        }
        assert!(!Quantity::Speed.accepts("m/s"));
        for ok in ["Nm/deg", "N·m/°", "N m/deg", "Nm/°"] {
            assert!(Quantity::StiffnessPerDeg.accepts(ok), "{ok}");
        }
        assert!(!Quantity::StiffnessPerDeg.accepts("Nm/rad"));
        for ok in ["Nms/rad", "N·m·s/rad", "N m s/rad", "Nm s/rad"] {
            assert!(Quantity::DampingPerRad.accepts(ok), "{ok}");
        }
        for ok in ["kgm^2", "kg·m²", "kg m^2", "kgm2"] {
            assert!(Quantity::Inertia.accepts(ok), "{ok}");
        }
        for ok in ["-", "1", ""] {
            assert!(Quantity::Factor.accepts(ok), "{ok}");
        }
        assert!(!Quantity::Factor.accepts("%"));
    }

    #[test]
    fn the_power_law_map_has_25_points_up_to_8_nm_and_uses_the_ecu_law() {
        let setup = default_setup().unwrap();
        assert_eq!(setup.ecu.bst.form, BstForm::PowerLaw);
        let Values::Map { x, y, w } = bst_map(&setup).unwrap() else {
            panic!("a map")
        };
        // The grid holds the preset's table breakpoints (0, 0.5, …, 4, 5, 6, 8) already.
        assert_eq!(x.len(), 25, "{x:?}");
        assert_eq!(
            x[..9],
            [0.0, 0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875, 1.0]
        );
        assert_eq!(x[x.len() - 1], 8.0);
        assert_eq!(y.len(), setup.ecu.bst.curves.len());
        let r_p = SteeringGeometry::new(&setup.steering).pinion_radius_m;
        let c = &setup.ecu.bst.curves[5];
        let i = x.iter().position(|&t| t == 2.0).unwrap();
        assert_eq!(w[5][i], curve_assist_nm(c, BstForm::PowerLaw, 2.0, r_p));
        // V5 at 2 N·m: 290 N of rack force (the preset's description).
        assert!((w[5][i] / r_p - 290.0).abs() < 5.0, "{}", w[5][i] / r_p);
    }

    #[test]
    fn differing_table_breakpoints_are_exported_as_their_union_and_stay_exact() {
        let mut setup = default_setup().unwrap();
        setup.ecu.bst.form = BstForm::Table;
        let c0 = &mut setup.ecu.bst.curves[0];
        c0.torsion_bar_torque_nm = vec![0.0, 0.75, 3.0, 8.5];
        c0.assist_nm = vec![0.0, 0.5, 40.0, 900.0];
        let Values::Map { x, w, .. } = bst_map(&setup).unwrap() else {
            panic!("a map")
        };
        assert!(x.contains(&0.75) && x.contains(&8.5) && x.contains(&0.5));
        // Curve 0 keeps its own values at its own breakpoints and interpolates at the others.
        let at = |t: f64| x.iter().position(|&v| v == t).unwrap();
        assert_eq!(w[0][at(3.0)], 40.0);
        assert_eq!(w[0][at(8.5)], 900.0);
        assert!((w[0][at(0.5)] - 0.5 / 0.75 * 0.5).abs() < 1e-15);
        // Curve 1 (breakpoints to 8 N·m) is extrapolated with its last slope at 8.5.
        let c1 = &setup.ecu.bst.curves[1];
        let n = c1.torsion_bar_torque_nm.len();
        let slope = (c1.assist_nm[n - 1] - c1.assist_nm[n - 2])
            / (c1.torsion_bar_torque_nm[n - 1] - c1.torsion_bar_torque_nm[n - 2]);
        assert!((w[1][at(8.5)] - (c1.assist_nm[n - 1] + 0.5 * slope)).abs() < 1e-9);
    }
}
