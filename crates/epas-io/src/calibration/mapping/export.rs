//! Export: the setup's ECU tables and gains as DCM blocks under the preset's `calibration`
//! names; a BST that is not a table is sampled into a map with the ECU's own curve law.

use epas_core::model::ecu::curve_assist_nm;
use epas_core::model::steering::SteeringGeometry;
use epas_core::setup::validate::validation_problems;
use epas_core::setup::{BstCurve, BstForm, Setup};

use super::{BST_GAIN_LONG_NAME, BST_MAP_LONG_NAME, CURVES, Quantity, function_long_name};
use crate::calibration::CalibrationError;
use crate::calibration::dcm::{Block, DcmFile, Function, Unit, Values};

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
pub(super) fn bst_map(setup: &Setup) -> Result<Values, CalibrationError> {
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
