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
        *field(&mut setup) = sentinel;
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
