//! Tests of preset validation: the bounds of every field, targets, calibration names.

use super::{is_dcm_identifier, validation_problems};
use crate::setup::limits;
use crate::setup::load::{DEFAULT_PRESET_JSON, Problem, SetupError, parse_setup};
use crate::setup::params::{Setup, Target};

/// The default preset with `targets.<id>` replaced by `target` (JSON).
fn with_target(id: &str, target: serde_json::Value) -> Result<Setup, SetupError> {
    let mut tree: serde_json::Value =
        serde_json::from_str(DEFAULT_PRESET_JSON).expect("the default preset is JSON");
    tree["targets"][id] = target;
    parse_setup(&tree.to_string(), "test")
}

fn problems(id: &str, target: serde_json::Value) -> Vec<(String, String)> {
    match with_target(id, target) {
        Ok(_) => Vec::new(),
        Err(e) => e
            .problems()
            .iter()
            .map(|p| (p.path.clone(), p.expected.clone()))
            .collect(),
    }
}

/// Every numeric leaf of `tree` under `prefix` with its path (`a.b[2].c`).
fn numeric_leaves(prefix: &str, tree: &serde_json::Value, out: &mut Vec<(String, f64)>) {
    match tree {
        serde_json::Value::Object(map) => {
            for (k, v) in map {
                numeric_leaves(&format!("{prefix}.{k}"), v, out);
            }
        }
        serde_json::Value::Array(xs) => {
            for (i, v) in xs.iter().enumerate() {
                numeric_leaves(&format!("{prefix}[{i}]"), v, out);
            }
        }
        serde_json::Value::Number(n) => out.push((prefix.to_owned(), n.as_f64().unwrap())),
        _ => {}
    }
}

/// The node at a leaf path of [`numeric_leaves`].
fn node_at<'a>(tree: &'a mut serde_json::Value, path: &str) -> &'a mut serde_json::Value {
    let mut node = tree;
    for part in path.split('.') {
        let (key, indices) = part.split_once('[').map_or((part, ""), |(k, r)| (k, r));
        node = &mut node[key];
        for index in indices.split('[').filter(|s| !s.is_empty()) {
            node = &mut node[index.trim_end_matches(']').parse::<usize>().unwrap()];
        }
    }
    node
}

fn default_tree() -> serde_json::Value {
    serde_json::from_str(DEFAULT_PRESET_JSON).expect("the default preset is JSON")
}

/// Fields whose upper bound is part of their own check rather than the table.
const OWN_RANGE: &[&str] = &["steering.assist_efficiency", "ecu.bst.curves[].b"];

#[test]
fn every_vehicle_steering_and_ecu_number_has_an_upper_bound() {
    let tree = default_tree();
    let mut leaves = Vec::new();
    for section in ["vehicle", "steering", "ecu"] {
        numeric_leaves(section, &tree[section], &mut leaves);
    }
    assert!(leaves.len() > 80, "{} leaves", leaves.len());
    let unbounded: Vec<&str> = leaves
        .iter()
        .map(|(p, _)| p.as_str())
        .filter(|p| limits::param_max(p).is_none())
        .filter(|p| {
            !OWN_RANGE
                .iter()
                .any(|own| limits::param_max(own).is_none() && same_field(p, own))
        })
        .collect();
    assert!(unbounded.is_empty(), "no upper bound for {unbounded:?}");
    // And the default car is within every bound it documents.
    for (p, v) in &leaves {
        if let Some((hi, _)) = limits::param_max(p) {
            assert!(v.abs() <= hi, "{p} = {v} above its bound {hi}");
        }
    }
}

/// `ecu.bst.curves[3].b` is the field `ecu.bst.curves[].b`.
fn same_field(path: &str, pattern: &str) -> bool {
    let mut stripped = String::new();
    let mut in_index = false;
    for ch in path.chars() {
        match ch {
            '[' => in_index = true,
            ']' => {
                in_index = false;
                stripped.push_str("[]");
            }
            _ if !in_index => stripped.push(ch),
            _ => {}
        }
    }
    stripped == pattern
}

#[test]
fn a_parameter_beyond_its_bound_is_refused_at_its_path_with_the_range() {
    let base = default_tree();
    let mut leaves = Vec::new();
    for section in ["vehicle", "steering", "ecu", "tyres"] {
        numeric_leaves(section, &base[section], &mut leaves);
    }
    let mut checked = 0;
    for (path, _) in &leaves {
        let Some((hi, unit)) = limits::param_max(path) else {
            continue;
        };
        for beyond in [2.0 * hi, -2.0 * hi] {
            let mut tree = base.clone();
            if path.starts_with("ecu.bst.curves") && path.contains("_nm[") {
                // The tables are checked strictly only when they are the form in use.
                tree["ecu"]["bst"]["form"] = "table".into();
            }
            *node_at(&mut tree, path) = beyond.into();
            let problems = match parse_setup(&tree.to_string(), "test") {
                Ok(_) => panic!("{path} = {beyond} was accepted (bound {hi} {unit})"),
                Err(e) => e.problems().to_vec(),
            };
            let at_path: Vec<&Problem> = problems.iter().filter(|p| p.path == *path).collect();
            assert!(
                at_path
                    .iter()
                    .any(|p| p.expected.contains(&format!("≤ {hi} {unit}"))),
                "{path} = {beyond}: {problems:?}"
            );
        }
        checked += 1;
    }
    assert!(checked > 80, "{checked} bounded fields checked");
}

#[test]
fn a_target_may_leave_one_side_open_by_omission_or_null() {
    let s = with_target("E2", serde_json::json!({"max": 35, "weight": 0})).expect("valid");
    let e2 = &s.targets["E2"];
    assert_eq!((e2.min, e2.max), (f64::NEG_INFINITY, 35.0));
    assert_eq!(
        (e2.lower(), e2.upper(), e2.middle()),
        (None, Some(35.0), None)
    );
    assert!(e2.contains(-1e9) && e2.contains(35.0) && !e2.contains(35.1));
    let s = with_target(
        "E4",
        serde_json::json!({"min": 1.83, "max": null, "weight": 0}),
    )
    .expect("valid");
    assert_eq!(s.targets["E4"].max, f64::INFINITY);
    // The open side is written back as absent, and reads back the same.
    let text = serde_json::to_string(&s.targets["E4"]).expect("serialises");
    assert_eq!(text, r#"{"min":1.83,"weight":0.0}"#);
    let back: Target = serde_json::from_str(&text).expect("parses");
    assert_eq!(back, s.targets["E4"]);
}

#[test]
fn an_open_target_needs_one_bound_and_no_weight() {
    assert_eq!(
        problems("E4", serde_json::json!({"weight": 0})),
        [(
            "targets.E4".to_string(),
            "at least one of min and max".to_string()
        )]
    );
    let weighted = problems("E4", serde_json::json!({"min": 1.83}));
    assert_eq!(weighted.len(), 1);
    assert_eq!(weighted[0].0, "targets.E4.max");
    assert!(
        weighted[0].1.contains("weight > 0 needs both"),
        "{weighted:?}"
    );
    let weighted = problems("E2", serde_json::json!({"max": 35, "weight": 2}));
    assert_eq!(weighted[0].0, "targets.E2.min");
    assert_eq!(
        problems("T1", serde_json::json!({"min": 2.0, "max": 1.0})),
        [(
            "targets.T1.max".to_string(),
            "greater than min (2)".to_string()
        )]
    );
}

/// A subnormal "positive" field is refused, naming it: the model multiplies by its
/// reciprocal, which would be ∞. The smallest normal double itself is taken.
#[test]
fn a_subnormal_positive_field_is_rejected_by_name() {
    let mut s = crate::setup::load::default_setup().expect("the default preset");
    s.ecu.active_damping.fade_torque_nm = 1e-310;
    s.steering.friction.stribeck_velocity_mps = f64::MIN_POSITIVE;
    let problems = validation_problems(&s);
    assert_eq!(problems.len(), 1, "{problems:?}");
    assert_eq!(problems[0].path, "ecu.active_damping.fade_torque_nm");
    assert!(
        problems[0].expected.contains("smallest normal"),
        "{:?}",
        problems[0]
    );
    assert_eq!(problems[0].found, "1e-310");
}

#[test]
fn the_wrong_infinity_is_rejected() {
    let mut s = with_target("E4", serde_json::json!({"min": 1.83, "weight": 0})).expect("valid");
    s.targets.insert(
        "E4".into(),
        Target::between(f64::INFINITY, f64::INFINITY, 0.0),
    );
    let paths: Vec<String> = validation_problems(&s)
        .into_iter()
        .map(|p| p.path)
        .collect();
    assert_eq!(paths, ["targets.E4.min"]);
    s.targets.insert(
        "E4".into(),
        Target::between(f64::NAN, f64::NEG_INFINITY, 0.0),
    );
    let paths: Vec<String> = validation_problems(&s)
        .into_iter()
        .map(|p| p.path)
        .collect();
    assert_eq!(paths, ["targets.E4.min", "targets.E4.max"]);
}

#[test]
fn calibration_names_are_dcm_identifiers_and_unique() {
    let mut tree: serde_json::Value =
        serde_json::from_str(DEFAULT_PRESET_JSON).expect("the default preset is JSON");
    // A partial section keeps the defaults of the keys it leaves out.
    tree["calibration"] = serde_json::json!({"bst_map": "Veh.Assist[0]"});
    let s = parse_setup(&tree.to_string(), "test").expect("valid");
    assert_eq!(s.calibration.bst_map, "Veh.Assist[0]");
    assert_eq!(s.calibration.bst_gain, "EPAS_Bst_Gain_C");
    let paths = |calibration: serde_json::Value| -> Vec<(String, String)> {
        let mut t = tree.clone();
        t["calibration"] = calibration;
        match parse_setup(&t.to_string(), "test") {
            Ok(_) => Vec::new(),
            Err(e) => e
                .problems()
                .iter()
                .map(|p| (p.path.clone(), p.found.clone()))
                .collect(),
        }
    };
    assert_eq!(
        paths(serde_json::json!({"bst_map": "", "bst_gain": "1x", "assist_function": "a b"})),
        [
            ("calibration.bst_map".to_string(), "\"\"".to_string()),
            ("calibration.bst_gain".to_string(), "\"1x\"".to_string()),
            (
                "calibration.assist_function".to_string(),
                "\"a b\"".to_string()
            ),
        ]
    );
    assert_eq!(
        paths(serde_json::json!({"active_damping_gain": "EPAS_Bst_MAP"})),
        [(
            "calibration.active_damping_gain".to_string(),
            "\"EPAS_Bst_MAP\" (used twice)".to_string()
        )]
    );
    // Groups may share one ECU function.
    assert!(
        paths(serde_json::json!({"return_function": "EPAS", "damping_function": "EPAS"}))
            .is_empty()
    );
    let mut t = tree.clone();
    t["calibration"] = serde_json::json!({"bst_mapp": "X"});
    let e = parse_setup(&t.to_string(), "test").unwrap_err().to_string();
    assert!(e.contains("unknown field `bst_mapp`"), "{e}");
    assert!(is_dcm_identifier("_a.b[3]") && !is_dcm_identifier("ä") && !is_dcm_identifier("a\"b"));
}

#[test]
fn the_excursion_is_normalised_by_the_range_or_the_open_bound() {
    let two_sided = Target::between(0.5, 2.0, 0.0);
    assert_eq!(two_sided.excursion(1.0), 0.0);
    assert!((two_sided.excursion(2.3) - 0.2).abs() < 1e-12);
    assert!((two_sided.excursion(0.2) - 0.2).abs() < 1e-12);
    let at_least = Target::at_least(1.83, 0.0);
    assert!((at_least.excursion(1.65) - 0.18 / 1.83).abs() < 1e-12);
    assert_eq!(at_least.excursion(9.0), 0.0);
    let at_most = Target::at_most(35.0, 0.0);
    assert!((at_most.excursion(70.0) - 1.0).abs() < 1e-12);
    assert!((Target::at_most(0.0, 0.0).excursion(0.25) - 0.25).abs() < 1e-12);
}
