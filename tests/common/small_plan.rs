//! A preset whose plan is cut to the 100 km/h ramps and the on-centre weave, for tests of the
//! machinery around evaluations (batch, robustness) that need many of them quickly.

// Each test binary that includes this uses a part of it.
#![allow(dead_code)]

use std::fs;
use std::path::PathBuf;

use serde_json::Value;

use super::bin::TempDir;

/// The default preset with its plan cut to the 100 km/h ramps and the on-centre weave that
/// builds on them: 21 of the 32 metrics, the weighted T1, T9 and T10 among them.
pub fn small_preset_json() -> Value {
    let mut tree: Value =
        serde_json::from_str(include_str!("../../presets/sedan.json")).expect("the preset is JSON");
    let groups: Vec<Value> = tree["test_plan"]["groups"]
        .as_array()
        .expect("groups")
        .iter()
        .filter(|g| g["id"] == "RS-100" || g["id"] == "OC-100-ay3")
        .cloned()
        .collect();
    assert_eq!(groups.len(), 2);
    tree["test_plan"]["groups"] = Value::Array(groups);
    tree
}

pub fn write_small_preset(dir: &TempDir) -> PathBuf {
    let path = dir.path("small.json");
    fs::write(&path, small_preset_json().to_string()).expect("write the preset");
    path
}
