//! The table is consistent with the preset it describes.

use super::*;
use crate::setup::load::default_setup;

/// The JSON value at a dotted path (no indices) of a serialised setup.
fn json_at<'a>(json: &'a serde_json::Value, path: &str) -> Option<&'a serde_json::Value> {
    path.split('.').try_fold(json, |v, key| v.get(key))
}

#[test]
fn each_field_is_the_field_at_its_path() {
    let mut checked = 0;
    for (k, p) in PARAMS.iter().enumerate() {
        let Some(field) = p.field else { continue };
        let mut setup = default_setup().expect("the embedded preset loads");
        // A value no preset field holds, different for each row.
        let sentinel = 1234.5 + k as f64;
        *(field.get_mut)(&mut setup) = sentinel;
        assert_eq!(
            (field.get)(&setup),
            sentinel,
            "{}: get and get_mut differ",
            p.path
        );
        let json = serde_json::to_value(&setup).expect("a setup serialises");
        let at = json_at(&json, p.path).unwrap_or_else(|| panic!("{}: no such JSON path", p.path));
        assert_eq!(
            at.as_f64(),
            Some(sentinel),
            "{}: the row's field is another one",
            p.path
        );
        checked += 1;
    }
    assert!(checked > 60, "only {checked} fields checked");
}

#[test]
fn paths_are_unique_and_ranges_inside_the_bounds() {
    for (i, p) in PARAMS.iter().enumerate() {
        assert!(
            PARAMS[i + 1..].iter().all(|q| q.path != p.path),
            "{} twice",
            p.path
        );
        if let Some((lo, hi)) = p.gui_range {
            assert!(lo < hi, "{}: GUI range {lo}..{hi}", p.path);
            if let Some(max) = p.max {
                assert!(
                    hi <= max && lo >= -max,
                    "{}: GUI range beyond ±{max}",
                    p.path
                );
            }
        }
        assert!(!p.unit.is_empty(), "{}: no unit", p.path);
    }
}

#[test]
fn an_indexed_path_finds_its_row() {
    assert_eq!(
        param("ecu.bst.curves[3].a").map(|p| p.path),
        Some("ecu.bst.curves[].a")
    );
    assert_eq!(param("vehicle.mass_kg").and_then(|p| p.max), Some(10_000.0));
    assert!(param("vehicle.no_such_field").is_none());
    let vehicle: Vec<&str> = gui_params("vehicle.").map(|p| p.path).collect();
    assert_eq!(vehicle.first(), Some(&"vehicle.mass_kg"));
    assert!(vehicle.contains(&"vehicle.speed_controller.max_force_n"));
    assert!(vehicle.iter().all(|p| p.starts_with("vehicle.")));
}

/// Validation reads the table: for every row with a field and a lower bound of the table's
/// (not a rule of its own), a NaN there is reported at that path, and a value beyond the
/// row's bound is reported with the row's bound and unit.
#[test]
fn validation_checks_every_row_against_the_table() {
    let mut checked = 0;
    for p in PARAMS {
        let (Some(field), true) = (p.field, p.lower != Lower::OwnRule) else {
            continue;
        };
        let mut setup = default_setup().expect("the embedded preset loads");
        *(field.get_mut)(&mut setup) = f64::NAN;
        let problems = crate::setup::validate::validation_problems(&setup);
        assert!(
            problems.iter().any(|q| q.path == p.path),
            "{}: a NaN is not reported there: {problems:?}",
            p.path
        );
        if let Some(max) = p.max {
            let mut setup = default_setup().expect("the embedded preset loads");
            *(field.get_mut)(&mut setup) = 2.0 * max;
            let problems = crate::setup::validate::validation_problems(&setup);
            let problem = problems.iter().find(|q| q.path == p.path);
            let expected = problem.map(|q| q.expected.as_str()).unwrap_or("");
            assert!(
                expected.contains(&format!("value ≤ {max} {}", p.unit)),
                "{}: 2 × the bound gives {expected:?}",
                p.path
            );
        }
        checked += 1;
    }
    assert!(checked > 70, "only {checked} rows checked");
}
