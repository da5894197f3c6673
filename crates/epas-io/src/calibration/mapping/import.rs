//! Import: the characteristics of a DCM file applied to a setup by the preset's
//! `calibration` names, each checked (kind, numbers, units) and the result validated; the
//! others are reported.

use epas_core::setup::validate::validation_problems;
use epas_core::setup::{BstCurve, BstForm, CalibrationNames, Setup};

use super::{CURVES, Quantity, dcm_key};
use crate::calibration::CalibrationError;
use crate::calibration::dcm::{BlockKind, DcmFile, Note, Values};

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
            Slot::BstGain => dcm_key("ecu.bst.gain"),
            Slot::Curve(i) => CURVES[i].curve_key,
            Slot::Gain(i) => CURVES[i].gain_key(),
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
/// its gain. Sizes, numbers and units are checked against what [`export_setup`](super::export_setup) writes.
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
