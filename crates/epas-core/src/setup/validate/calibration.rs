//! Validation of the `calibration` section: the DCM names the export writes.

use super::super::params::CalibrationNames;
use super::checker::Checker;

/// True for a name a DCM file can carry: `[A-Za-z_][A-Za-z0-9_.\[\]]*` (ASAM identifiers,
/// with the dots and indices of structured names). A space or a quote would split the name
/// in the file, and INCA/CANape match names exactly.
pub fn is_dcm_identifier(name: &str) -> bool {
    let mut chars = name.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '[' | ']'))
}

/// Calibration names: each a DCM identifier, and the characteristic names unique, since an
/// import maps a name in the file back to one table. Functions may be shared.
pub(super) fn check_calibration(c: &mut Checker, names: &CalibrationNames) {
    let identifier = "a DCM name: a letter or `_`, then letters, digits, `_`, `.`, `[`, `]`";
    let mut seen: Vec<(&str, &str)> = Vec::new();
    for (key, name) in names.characteristics() {
        let p = format!("calibration.{key}");
        if !is_dcm_identifier(name) {
            c.push(&p, identifier, format!("{name:?}"));
        } else if let Some((other, _)) = seen.iter().find(|(_, n)| *n == name) {
            c.push(
                &p,
                format!("a name not used by `calibration.{other}`"),
                format!("{name:?} (used twice)"),
            );
        }
        seen.push((key, name));
    }
    for (key, name) in names.functions() {
        if !is_dcm_identifier(name) {
            c.push(
                &format!("calibration.{key}"),
                identifier,
                format!("{name:?}"),
            );
        }
    }
}
