//! The bugs the fuzzer (`examples/fuzz.rs`) found, each with the minimal input it reduced to.

use serde_json::Value;

use epas_tuner::setup::DEFAULT_PRESET_JSON;
use epas_tuner::setup::load::{SetupError, parse_setup};
use epas_tuner::sim::engine::Model;

/// The sim target: a mutated preset validated, then `Model::new` refused its tyre, so the
/// preset loaded (GUI, `cases`) but every run of it failed. Validation now applies the tyre
/// model's own conditions, naming the field.
#[test]
fn a_tyre_the_model_would_refuse_is_refused_by_validation_with_its_path() {
    let base: Value = serde_json::from_str(DEFAULT_PRESET_JSON).unwrap();
    let cases = [
        // PKY1 with the sign flipped (the fuzzer's ×(−1)), PKY2 and PTY1 scaled by 0, PTY2 ×(−1).
        ("front", "PKY1", 21.92, "must be < 0"),
        ("front", "PKY2", 0.0, "must be > 0"),
        ("rear", "PTY1", 0.0, "PTY1 > 0"),
        ("rear", "PTY2", -1.9829, "PTY2 > 0"),
    ];
    for (axle, key, value, why) in cases {
        let mut preset = base.clone();
        preset["tyres"][axle]["coefficients"][key] = Value::from(value);
        let text = serde_json::to_string(&preset).unwrap();
        let err = parse_setup(&text, "p.json").expect_err(key);
        let SetupError::Invalid { problems, .. } = &err else {
            panic!("{key}: {err}");
        };
        assert_eq!(problems.len(), 1, "{key}: {err}");
        assert_eq!(problems[0].path, format!("tyres.{axle}.coefficients.{key}"));
        assert_eq!(problems[0].found, value.to_string());
        assert!(problems[0].expected.contains(why), "{key}: {err}");
    }
    // The unchanged tyre still validates and builds.
    let setup = parse_setup(DEFAULT_PRESET_JSON, "p.json").unwrap();
    Model::new(&setup, None).expect("the default preset builds a model");
}
