//! Preset loading, validation, saving and parameter access through the public API.

use std::fs;
use std::path::PathBuf;

use epas_tuner::setup::*;

/// A fresh directory under the system temp dir, removed when dropped.
struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("epas-setup-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = fs::remove_dir_all(&self.0);
    }
}

fn default_value() -> serde_json::Value {
    serde_json::from_str(DEFAULT_PRESET_JSON).unwrap()
}

fn parse_value(v: &serde_json::Value) -> Result<Setup, SetupError> {
    parse_setup(&serde_json::to_string_pretty(v).unwrap(), "bad.json")
}

/// Asserts the message names the file, the path and each expected fragment.
fn assert_message(err: &SetupError, path: &str, fragments: &[&str]) {
    let msg = err.to_string();
    assert!(msg.starts_with("bad.json: "), "no file label: {msg}");
    assert!(
        msg.contains(&format!("`{path}`")),
        "no path `{path}`: {msg}"
    );
    for f in fragments {
        assert!(msg.contains(f), "missing {f:?}: {msg}");
    }
}

fn first_problem(err: &SetupError) -> &Problem {
    match err {
        SetupError::Invalid { file, problems } => {
            assert_eq!(file, "bad.json");
            &problems[0]
        }
        other => panic!("expected SetupError::Invalid, got {other:?}"),
    }
}

#[test]
fn embedded_default_parses_and_validates() {
    let setup = default_setup().unwrap();
    validate(&setup).unwrap();
    assert_eq!(setup.format, PRESET_FORMAT);
    assert_eq!(setup.name, "MidSedan-1800");
    assert_eq!(setup.vehicle.mass_kg, 1800.0);
    assert_eq!(setup.ecu.bst.form, BstForm::PowerLaw);
    assert_eq!(setup.ecu.bst.curves.len(), 7);
    assert_eq!(setup.ecu.bst.curves[5].speed_kph, 100.0);
    assert_eq!(setup.ecu.bst.curves[5].a, 0.2864);
    assert_eq!(setup.ecu.bst.curves[5].b, 0.3421);
    assert_eq!(setup.tyres.offsets, TyreOffsets::Zeroed);
    let TyreSource::Coefficients(front) = &setup.tyres.front else {
        panic!("the default front tyre is inline");
    };
    assert_eq!(front.get("PKY1"), Some(-21.92));
    assert_eq!(front.get("LFZO"), Some(1.0));
    assert_eq!(front.get("fnomin_n"), Some(4850.0));
    assert_eq!(setup.tyres.front, setup.tyres.rear);
    assert_eq!(setup.targets.len(), 32);
    let weighted: Vec<&str> = setup
        .targets
        .iter()
        .filter(|(_, t)| t.weight > 0.0)
        .map(|(id, _)| id.as_str())
        .collect();
    assert_eq!(weighted, ["T1", "T10", "T9"]);
}

#[test]
fn default_plan_expands_to_46_cases() {
    let setup = default_setup().unwrap();
    let plan = &setup.test_plan;
    assert_eq!(plan.nominal_case_count(), 46);
    let count = |pred: fn(&CaseGroup) -> bool| {
        TestPlan {
            groups: plan.groups.iter().filter(|g| pred(g)).cloned().collect(),
        }
        .nominal_case_count()
    };
    assert_eq!(count(|g| matches!(g, CaseGroup::RampSteer(_))), 8);
    assert_eq!(count(|g| matches!(g, CaseGroup::FrequencySweep(_))), 6);
    assert_eq!(count(|g| matches!(g, CaseGroup::Weave(_))), 10);
    assert_eq!(count(|g| matches!(g, CaseGroup::SineWithDwell(_))), 22);
}

/// The tables shipped with the power-law curves are the same curves in the Figure-6 reading
/// (assist = r_p·(T/A)^(1/B)), so switching `form` to `table` gives nearly the same car.
#[test]
fn default_bst_tables_match_the_power_law() {
    let mut setup = default_setup().unwrap();
    let r_p = 0.054 / (2.0 * std::f64::consts::PI);
    for curve in &setup.ecu.bst.curves {
        assert_eq!(curve.torsion_bar_torque_nm.len(), 12);
        for (&t, &assist) in curve.torsion_bar_torque_nm.iter().zip(&curve.assist_nm) {
            let exact = r_p * (t / curve.a).powf(1.0 / curve.b);
            assert!((assist - exact).abs() < 1e-4, "{t} {assist} {exact}");
        }
    }
    setup.ecu.bst.form = BstForm::Table;
    validate(&setup).unwrap();
}

#[test]
fn save_then_load_round_trips() {
    let dir = TempDir::new("roundtrip");
    let path = dir.0.join("sedan copy.json");
    let setup = default_setup().unwrap();
    save_setup_atomic(&setup, &path).unwrap();
    assert_eq!(load_setup(&path).unwrap(), setup);
    // Saving again over the existing file also works and leaves no temporary files.
    let edited = set_param(&setup, "vehicle.mass_kg", 1900.0).unwrap();
    save_setup_atomic(&edited, &path).unwrap();
    assert_eq!(load_setup(&path).unwrap(), edited);
    let names: Vec<_> = fs::read_dir(&dir.0)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
}

#[test]
fn negative_mass_is_rejected_with_its_path() {
    let mut v = default_value();
    v["vehicle"]["mass_kg"] = (-5.0).into();
    let err = parse_value(&v).unwrap_err();
    let p = first_problem(&err);
    assert_eq!(p.path, "vehicle.mass_kg");
    assert_eq!(p.expected, "0 < value ≤ 10000 kg");
    assert_eq!(p.found, "-5");
    assert_message(
        &err,
        "vehicle.mass_kg",
        &["expected 0 < value ≤ 10000 kg", "found -5"],
    );
}

#[test]
fn unknown_key_is_rejected_with_its_path() {
    let text = DEFAULT_PRESET_JSON.replace("\"mass_kg\"", "\"masss_kg\"");
    let err = parse_setup(&text, "bad.json").unwrap_err();
    match &err {
        SetupError::Parse {
            file,
            path,
            message,
        } => {
            assert_eq!(file, "bad.json");
            assert_eq!(path, "vehicle.masss_kg");
            assert!(
                message.contains("unknown field `masss_kg`, expected one of"),
                "{message}"
            );
            assert!(message.contains("`mass_kg`"), "{message}");
        }
        other => panic!("expected Parse, got {other:?}"),
    }
    assert_message(
        &err,
        "vehicle.masss_kg",
        &["unknown field `masss_kg`", "line "],
    );
}

#[test]
fn unknown_key_in_a_weave_group_is_rejected_with_its_path() {
    // As written (the `manoeuvre` tag first): the first weave is groups[10].
    let text = DEFAULT_PRESET_JSON.replacen(
        "\"correct_iterations\": 1,",
        "\"correct_iterations\": 1, \"tolerence\": 0.1,",
        1,
    );
    let err = parse_setup(&text, "bad.json").unwrap_err();
    assert!(matches!(err, SetupError::Parse { .. }), "{err:?}");
    assert_message(
        &err,
        "test_plan.groups[10].amplitude.tolerence",
        &["unknown field `tolerence`", "`tolerance`"],
    );
    // With keys sorted (serde_json::Value sorts them), `manoeuvre` is not first: same error.
    let mut v = default_value();
    v["test_plan"]["groups"][12]["amplitude"]["tolerence"] = 0.1.into();
    let err = parse_value(&v).unwrap_err();
    assert!(matches!(err, SetupError::Parse { .. }), "{err:?}");
    assert_message(
        &err,
        "test_plan.groups[12].amplitude.tolerence",
        &["unknown field `tolerence`", "`tolerance`"],
    );
    assert!(!err.to_string().contains("inside the group"), "{err}");
    let mut v = default_value();
    v["test_plan"]["groups"][12]["manoeuvre"] = "weev".into();
    let err = parse_value(&v).unwrap_err();
    assert_message(
        &err,
        "test_plan.groups[12].manoeuvre",
        &["unknown variant `weev`"],
    );
}

#[test]
fn wrong_type_is_rejected_with_its_path() {
    let mut v = default_value();
    v["steering"]["friction"]["coulomb_n"] = "250".into();
    let err = parse_value(&v).unwrap_err();
    assert!(matches!(err, SetupError::Parse { .. }), "{err:?}");
    assert_message(
        &err,
        "steering.friction.coulomb_n",
        &["invalid type: string \"250\", expected f64"],
    );
    // Inside an inline tyre (an externally tagged enum) the path stays complete.
    let mut v = default_value();
    v["tyres"]["rear"]["coefficients"]["PKY1"] = true.into();
    let err = parse_value(&v).unwrap_err();
    assert_message(
        &err,
        "tyres.rear.coefficients.PKY1",
        &["invalid type: boolean `true`, expected f64"],
    );
}

#[test]
fn non_monotone_bst_table_names_the_index() {
    let mut v = default_value();
    v["ecu"]["bst"]["form"] = "table".into();
    v["ecu"]["bst"]["curves"][3]["assist_nm"][6] = 1.0.into();
    let err = parse_value(&v).unwrap_err();
    let p = first_problem(&err);
    assert_eq!(p.path, "ecu.bst.curves[3].assist_nm[6]");
    assert!(p.expected.contains("non-decreasing"), "{p}");
    assert_message(
        &err,
        "ecu.bst.curves[3].assist_nm[6]",
        &[
            "non-decreasing values (at least assist_nm[5] = 8.1126)",
            "found 1",
        ],
    );

    let mut v = default_value();
    v["ecu"]["bst"]["form"] = "table".into();
    v["ecu"]["bst"]["curves"][0]["swt_nm"][2] = 0.5.into();
    let err = parse_value(&v).unwrap_err();
    assert_message(
        &err,
        "ecu.bst.curves[0].swt_nm[2]",
        &[
            "strictly increasing values (greater than swt_nm[1] = 0.5)",
            "found 0.5",
        ],
    );
}

#[test]
fn bst_curve_length_mismatch_names_both_lengths() {
    let mut v = default_value();
    v["ecu"]["bst"]["form"] = "table".into();
    v["ecu"]["bst"]["curves"][2]["assist_nm"]
        .as_array_mut()
        .unwrap()
        .pop();
    let err = parse_value(&v).unwrap_err();
    let p = first_problem(&err);
    assert_eq!(p.path, "ecu.bst.curves[2].assist_nm");
    assert_message(
        &err,
        "ecu.bst.curves[2].assist_nm",
        &["as many values as swt_nm (12 values)", "found 11 values"],
    );
}

#[test]
fn bst_curves_out_of_speed_order_are_rejected() {
    let mut v = default_value();
    v["ecu"]["bst"]["curves"][4]["speed_kph"] = 50.0.into();
    v["ecu"]["bst"]["curves"][5]["speed_kph"] = 50.0.into();
    let err = parse_value(&v).unwrap_err();
    let p = first_problem(&err);
    assert_eq!(p.path, "ecu.bst.curves[4].speed_kph");
    assert_message(
        &err,
        "ecu.bst.curves[4].speed_kph",
        &[
            "sorted by strictly increasing speed_kph",
            "curves[3].speed_kph = 60",
            "found 50",
            "and 1 more: `ecu.bst.curves[5].speed_kph`",
        ],
    );
    assert_eq!(err.problems().len(), 2);
}

#[test]
fn power_law_exponent_out_of_range_is_rejected() {
    let mut v = default_value();
    v["ecu"]["bst"]["curves"][1]["b"] = 1.2.into();
    let err = parse_value(&v).unwrap_err();
    assert_message(
        &err,
        "ecu.bst.curves[1].b",
        &["expected a number in (0, 1)", "found 1.2"],
    );
}

#[test]
fn wrong_format_is_rejected() {
    let text = DEFAULT_PRESET_JSON.replacen("\"format\": 1", "\"format\": 2", 1);
    let err = parse_setup(&text, "bad.json").unwrap_err();
    match &err {
        SetupError::Format {
            file,
            expected,
            found,
        } => {
            assert_eq!(
                (file.as_str(), *expected, found.as_str()),
                ("bad.json", 1, "2")
            );
        }
        other => panic!("expected Format, got {other:?}"),
    }
    assert_message(&err, "format", &["expected 1", "found 2"]);

    let text = DEFAULT_PRESET_JSON.replacen("\"format\": 1,", "", 1);
    let err = parse_setup(&text, "bad.json").unwrap_err();
    assert!(matches!(err, SetupError::Format { .. }), "{err:?}");
    assert_message(&err, "format", &["found no `format` key"]);
}

#[test]
fn malformed_json_names_line_and_column() {
    let err = parse_setup("{\n  \"format\": 1,\n  oops\n}", "bad.json").unwrap_err();
    match &err {
        SetupError::Json { line, column, .. } => assert_eq!((*line, *column), (3, 3)),
        other => panic!("expected Json, got {other:?}"),
    }
    assert!(
        err.to_string()
            .starts_with("bad.json: not valid JSON at line 3 column 3"),
        "{err}"
    );
}

#[test]
fn plan_group_from_a_missing_ramp_is_rejected() {
    let mut v = default_value();
    v["test_plan"]["groups"][7]["amplitude"]["from"] = "RS-140".into();
    let err = parse_value(&v).unwrap_err();
    let p = first_problem(&err);
    assert_eq!(p.path, "test_plan.groups[7].amplitude.from");
    assert_message(
        &err,
        "test_plan.groups[7].amplitude.from",
        &[
            "expected the id of a ramp_steer group (RS-060, RS-080, RS-100, RS-120)",
            "found \"RS-140\"",
        ],
    );
    // A reference to a group that exists but is not a ramp is just as wrong.
    let mut v = default_value();
    v["test_plan"]["groups"][20]["reference_from"] = "FS-080-ay3".into();
    let err = parse_value(&v).unwrap_err();
    assert_message(
        &err,
        "test_plan.groups[20].reference_from",
        &["ramp_steer group"],
    );
}

#[test]
fn duplicate_group_ids_are_rejected() {
    let mut v = default_value();
    v["test_plan"]["groups"][13]["id"] = "OC-100-ay3".into();
    let err = parse_value(&v).unwrap_err();
    assert_message(
        &err,
        "test_plan.groups[13].id",
        &["not used by another group"],
    );
}

#[test]
fn other_physics_checks() {
    let cases: &[(&[&str], serde_json::Value, &str, &str)] = &[
        (
            &["vehicle", "cog_to_front_axle_m"],
            3.0.into(),
            "vehicle.cog_to_front_axle_m",
            "(0, wheelbase_m = 2.872)",
        ),
        (
            &["steering", "torsion_bar_stiffness_nm_per_deg"],
            0.0.into(),
            "steering.torsion_bar_stiffness_nm_per_deg",
            "0 < value ≤ 100 N·m/deg",
        ),
        (
            &["steering", "friction", "static_n"],
            200.0.into(),
            "steering.friction.static_n",
            ">= coulomb_n (250)",
        ),
        (
            &["ecu", "motor", "max_speed_rad_s"],
            250.0.into(),
            "ecu.motor.max_speed_rad_s",
            "> base_speed_rad_s (250)",
        ),
        (
            &["options", "step_s"],
            0.0003.into(),
            "options.step_s",
            "divides 1 ms",
        ),
        (
            &["options", "record_interval_s"],
            0.0015.into(),
            "options.record_interval_s",
            "a multiple of step_s",
        ),
        (
            &["targets", "T1", "max"],
            0.2.into(),
            "targets.T1.max",
            "greater than min (0.8)",
        ),
        (
            &["targets", "T9", "weight"],
            (-1.0).into(),
            "targets.T9.weight",
            ">= 0",
        ),
        (
            &["tyres", "front", "coefficients", "PDY1"],
            0.0.into(),
            "tyres.front.coefficients.PDY1",
            "> 0",
        ),
        (
            &["ecu", "active_damping", "speeds_kph"],
            serde_json::json!([0, 50, 50, 150]),
            "ecu.active_damping.speeds_kph[2]",
            "strictly increasing",
        ),
        (
            &["ecu", "active_return", "stiffness_nm_per_deg"],
            serde_json::json!([0, 0.02]),
            "ecu.active_return.stiffness_nm_per_deg",
            "as many values as `speeds_kph` (5)",
        ),
    ];
    for (keys, value, path, expected) in cases {
        let mut v = default_value();
        let mut slot = &mut v;
        for k in *keys {
            slot = &mut slot[*k];
        }
        *slot = value.clone();
        let err = parse_value(&v).unwrap_err();
        assert_eq!(first_problem(&err).path, *path, "{err}");
        assert_message(&err, path, &[expected]);
    }
    // 0.5 ms plant step with 1 ms recording is fine.
    let mut v = default_value();
    v["options"]["step_s"] = 0.0005.into();
    parse_value(&v).unwrap();
}

#[test]
fn get_and_set_param_by_path() {
    let setup = default_setup().unwrap();
    assert_eq!(get_param(&setup, "ecu.bst.curves[5].a").unwrap(), 0.2864);
    assert_eq!(get_param(&setup, "vehicle.mass_kg").unwrap(), 1800.0);
    assert_eq!(get_param(&setup, "ecu.active_damping.gain").unwrap(), 1.0);
    assert_eq!(
        get_param(&setup, "tyres.front.coefficients.PKY1").unwrap(),
        -21.92
    );
    assert_eq!(get_param(&setup, "targets.T10.max").unwrap(), 0.18);

    let edited = set_param(&setup, "ecu.bst.curves[5].a", 0.31).unwrap();
    assert_eq!(edited.ecu.bst.curves[5].a, 0.31);
    assert_eq!(get_param(&edited, "ecu.bst.curves[5].a").unwrap(), 0.31);
    // Nothing else changed.
    let mut expected = setup.clone();
    expected.ecu.bst.curves[5].a = 0.31;
    assert_eq!(edited, expected);

    // The result is validated.
    let err = set_param(&setup, "ecu.bst.curves[5].b", 1.5).unwrap_err();
    assert!(matches!(err, SetupError::Invalid { .. }), "{err:?}");
    assert!(err.to_string().contains("`ecu.bst.curves[5].b`"), "{err}");
    assert!(set_param(&setup, "vehicle.mass_kg", f64::NAN).is_err());
}

#[test]
fn bad_parameter_paths_say_what_is_wrong() {
    let setup = default_setup().unwrap();
    let problem = |r: Result<f64, SetupError>| match r {
        Err(SetupError::Param { path, problem }) => format!("{path} | {problem}"),
        other => panic!("expected Param, got {other:?}"),
    };
    let msg = problem(get_param(&setup, "vehicle.masss_kg"));
    assert!(
        msg.starts_with("vehicle.masss_kg | no field `masss_kg` in `vehicle`"),
        "{msg}"
    );
    assert!(msg.contains("mass_kg"), "{msg}");
    let msg = problem(get_param(&setup, "ecu.bst.curves[7].a"));
    assert_eq!(
        msg,
        "ecu.bst.curves[7].a | index 7 out of range: `ecu.bst.curves` has 7 elements"
    );
    let msg = problem(get_param(&setup, "ecu.bst.form"));
    assert_eq!(msg, "ecu.bst.form | not a number: it is a string");
    let msg = problem(get_param(&setup, "vehicle.mass_kg[0]"));
    assert!(
        msg.contains("`vehicle.mass_kg` is a number, not a list"),
        "{msg}"
    );
    let msg = problem(get_param(&setup, "ecu..bst"));
    assert!(msg.contains("malformed path"), "{msg}");

    let err = set_param(&setup, "ecu.bst.curves[9].a", 0.3).unwrap_err();
    assert_eq!(
        err.to_string(),
        "parameter `ecu.bst.curves[9].a`: index 9 out of range: `ecu.bst.curves` has 7 elements"
    );
}

#[test]
fn failed_save_keeps_the_old_file() {
    let dir = TempDir::new("failsave");
    let setup = default_setup().unwrap();

    // Into a folder that does not exist: nothing is written anywhere.
    let missing = dir.0.join("no such folder").join("p.json");
    let err = save_setup_atomic(&setup, &missing).unwrap_err();
    assert!(matches!(err, SetupError::Io { .. }), "{err:?}");
    assert!(err.to_string().contains("no such folder"), "{err}");

    // Over a target the rename cannot replace (a non-empty directory): the failure comes after
    // the temporary file was written; the target and its content survive, the temporary file
    // is removed.
    let target = dir.0.join("p.json");
    fs::create_dir(&target).unwrap();
    fs::write(target.join("keep.txt"), "old").unwrap();
    let err = save_setup_atomic(&setup, &target).unwrap_err();
    assert!(err.to_string().contains("cannot replace the file"), "{err}");
    assert_eq!(fs::read_to_string(target.join("keep.txt")).unwrap(), "old");
    let names: Vec<_> = fs::read_dir(&dir.0)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, ["p.json"], "no temporary file left behind");

    // An invalid setup is refused before anything is written.
    let good = dir.0.join("good.json");
    save_setup_atomic(&setup, &good).unwrap();
    let before = fs::read_to_string(&good).unwrap();
    let mut bad = setup.clone();
    bad.vehicle.mass_kg = f64::NAN;
    let err = save_setup_atomic(&bad, &good).unwrap_err();
    assert!(err.to_string().contains("`vehicle.mass_kg`"), "{err}");
    assert_eq!(fs::read_to_string(&good).unwrap(), before);
}

#[test]
fn tir_paths_resolve_against_the_preset_folder() {
    let preset = std::path::Path::new("/data/presets/car.json");
    assert_eq!(
        resolve_tyre_path(Some(preset), "tyres/front.tir"),
        PathBuf::from("/data/presets/tyres/front.tir")
    );
    assert_eq!(
        resolve_tyre_path(Some(preset), "/abs/x.tir"),
        PathBuf::from("/abs/x.tir")
    );
    assert_eq!(resolve_tyre_path(None, "x.tir"), PathBuf::from("x.tir"));

    // load_setup checks that the file exists, relative to the preset, not the working dir.
    let dir = TempDir::new("tir");
    let mut v = default_value();
    v["tyres"]["rear"] = serde_json::json!({ "tir_file": "rear.tir" });
    let path = dir.0.join("car.json");
    fs::write(&path, serde_json::to_string(&v).unwrap()).unwrap();
    let err = load_setup(&path).unwrap_err();
    assert_eq!(err.problems()[0].path, "tyres.rear.tir_file");
    assert!(
        err.to_string().contains(&path.display().to_string()),
        "{err}"
    );
    fs::write(dir.0.join("rear.tir"), "[MODEL]\n").unwrap();
    let setup = load_setup(&path).unwrap();
    assert_eq!(setup.tyres.rear, TyreSource::TirFile("rear.tir".into()));
}

#[test]
fn unreadable_file_is_an_io_error_naming_it() {
    let err = load_setup(std::path::Path::new("/nonexistent/preset.json")).unwrap_err();
    assert!(matches!(err, SetupError::Io { .. }), "{err:?}");
    assert!(
        err.to_string()
            .starts_with("/nonexistent/preset.json: cannot read:"),
        "{err}"
    );
}
