//! Bad input is exit 2 with one message that names what is wrong and where: an unknown case,
//! key or manoeuvre, a bad preset value or file, an option out of its range, a run that would
//! never end (issue 10), a parameter the model ignores.

use serde_json::Value;

use crate::bin::{assert_bad_input, epas, text};
use crate::{TempDir, default_preset, simulate, write_preset};

#[test]
fn an_unknown_case_is_bad_input_and_lists_the_known_ids() {
    let dir = TempDir::new("cli", "unknown-case");
    let (out, file) = simulate(&dir, "x.csv", &["--case", "OC-999"]);
    assert_bad_input(
        &out,
        "unknown case",
        &[
            "unknown case `OC-999`",
            "RS-080-L",
            "OC-100-ay3",
            "SWD-R-11",
        ],
    );
    assert!(!file.exists(), "no CSV for a failed run");
}

#[test]
fn a_negative_mass_is_bad_input_naming_the_file_and_the_field() {
    let dir = TempDir::new("cli", "neg-mass");
    let mut json = default_preset();
    json["vehicle"]["mass_kg"] = (-1800.0).into();
    let preset = write_preset(&dir, "negative-mass.json", &json);
    let name = preset.display().to_string();
    for cmd in ["evaluate", "cases"] {
        let out = epas(&[cmd.as_ref(), "--preset".as_ref(), preset.as_os_str()]);
        assert_bad_input(&out, cmd, &[&name, "`vehicle.mass_kg`", "-1800"]);
        assert!(out.stdout.is_empty(), "{cmd} printed a report");
    }
}

#[test]
fn an_unknown_preset_key_is_bad_input_naming_the_key() {
    let dir = TempDir::new("cli", "unknown-key");
    let mut json = default_preset();
    json["steering"]["friction"]["coulomb_nm"] = 250.0.into();
    let preset = write_preset(&dir, "unknown-key.json", &json);
    let out = epas(&["evaluate".as_ref(), "--preset".as_ref(), preset.as_os_str()]);
    let name = preset.display().to_string();
    assert_bad_input(
        &out,
        "unknown key",
        &[
            &name,
            "`steering.friction.coulomb_nm`",
            "unknown field `coulomb_nm`",
        ],
    );
}

#[test]
fn a_missing_preset_file_is_bad_input_said_once() {
    let dir = TempDir::new("cli", "missing-preset");
    let preset = dir.path("no-such-preset.json");
    let out = epas(&["cases".as_ref(), "--preset".as_ref(), preset.as_os_str()]);
    let name = preset.display().to_string();
    let stderr = assert_bad_input(&out, "missing preset", &[&name, "cannot read"]);
    // The OS error is the cause; it belongs in the one-paragraph message exactly once.
    assert_eq!(
        stderr.matches("(os error").count(),
        1,
        "the cause is said once: {stderr}"
    );
}

#[test]
fn a_negative_speed_is_bad_input_naming_the_option() {
    let dir = TempDir::new("cli", "negative-speed");
    for speed in [["--speed-kph", "-5"], ["--speed-kph=-5", ""]] {
        let mut args = vec!["--manoeuvre", "hold"];
        args.extend(speed.iter().filter(|a| !a.is_empty()));
        args.extend(["--amplitude-deg", "10"]);
        let (out, file) = simulate(&dir, "x.csv", &args);
        assert_bad_input(
            &out,
            &args.join(" "),
            &["--speed-kph = -5: expected 0 < value ≤ 250 km/h"],
        );
        assert!(!file.exists(), "no CSV for bad input");
    }
}

#[test]
fn other_negative_numbers_reach_the_range_check() {
    let dir = TempDir::new("cli", "negative-options");
    let cases = [
        ("ramp", "--rate-dps", "0.1 ≤ value ≤ 2000 deg/s"),
        ("weave", "--freq-hz", "0.01 ≤ value ≤ 20 Hz"),
        ("hold", "--duration-s", "0 < value ≤ 600 s"),
    ];
    for (manoeuvre, option, range) in cases {
        let args = [
            "--manoeuvre",
            manoeuvre,
            "--speed-kph",
            "100",
            "--amplitude-deg",
            "10",
            option,
            "-3",
        ];
        let (out, file) = simulate(&dir, "x.csv", &args);
        let expected = format!("{option} = -3: expected {range}");
        assert_bad_input(&out, &args.join(" "), &[&expected]);
        assert!(!file.exists(), "no CSV for bad input");
    }
}

#[test]
fn a_bad_manoeuvre_value_is_bad_input_listing_the_choices() {
    let dir = TempDir::new("cli", "bad-manoeuvre");
    let (out, _) = simulate(
        &dir,
        "x.csv",
        &[
            "--manoeuvre",
            "slalom",
            "--speed-kph",
            "100",
            "--amplitude-deg",
            "10",
        ],
    );
    assert_bad_input(
        &out,
        "simulate --manoeuvre slalom",
        &["slalom", "hold", "ramp", "weave"],
    );
    let out = epas(&["measure", "--csv", "whatever.csv", "--manoeuvre", "slalom"]);
    assert_bad_input(
        &out,
        "measure --manoeuvre slalom",
        &["slalom", "weave", "ramp", "sweep", "swd"],
    );
}

// ---------------------------------------------------------------- input limits (issue 10)

#[test]
fn out_of_range_options_are_refused_before_anything_runs() {
    // Each of these once aborted in the allocator (exit 134), ran (exit 0) or "diverged" (1).
    let dir = TempDir::new("cli", "limits");
    let cases: [(&[&str], &str); 8] = [
        (
            &["--manoeuvre", "hold", "--duration-s", "1e7"],
            "--duration-s = 10000000: expected 0 < value ≤ 600 s",
        ),
        (
            &["--manoeuvre", "weave", "--freq-hz", "1e-7"],
            "--freq-hz = 0.0000001: expected 0.01 ≤ value ≤ 20 Hz",
        ),
        (
            &["--manoeuvre", "weave", "--freq-hz", "1e5"],
            "--freq-hz = 100000: expected 0.01 ≤ value ≤ 20 Hz",
        ),
        (
            &["--manoeuvre", "ramp", "--rate-dps", "1e-6"],
            "--rate-dps = 0.000001: expected 0.1 ≤ value ≤ 2000 deg/s",
        ),
        (
            &["--manoeuvre", "hold", "--speed-kph", "1e9"],
            "--speed-kph = 1000000000: expected 0 < value ≤ 250 km/h",
        ),
        (
            &["--manoeuvre", "weave", "--amplitude-deg", "1e6"],
            "--amplitude-deg = 1000000: expected -720 ≤ value ≤ 720 deg",
        ),
        // In range one by one, too long together.
        (
            &[
                "--manoeuvre",
                "ramp",
                "--amplitude-deg",
                "720",
                "--rate-dps",
                "0.2",
            ],
            "the ramp would run 3605 s (--amplitude-deg 720 at --rate-dps 0.2); allowed: at most 600 s",
        ),
        (
            &["--manoeuvre", "weave", "--freq-hz", "0.01"],
            "the weave would run 604 s (--freq-hz 0.01); allowed: at most 600 s",
        ),
    ];
    for (extra, expected) in cases {
        let mut args = extra.to_vec();
        for (option, default) in [("--speed-kph", "100"), ("--amplitude-deg", "10")] {
            if !args.contains(&option) {
                args.extend([option, default]);
            }
        }
        let (out, file) = simulate(&dir, "x.csv", &args);
        assert_bad_input(&out, &args.join(" "), &[expected]);
        assert!(!file.exists(), "no CSV for bad input");
    }
}

#[test]
fn a_preset_asking_for_an_endless_run_is_refused_with_its_field_path() {
    let dir = TempDir::new("cli", "endless");
    // (group index in the default plan, field, value, what the message names)
    let cases: [(usize, &str, Value, &[&str]); 5] = [
        (
            5,
            "sweep_s",
            Value::from(1e9),
            &[
                "test_plan.groups[5].sweep_s",
                "0 < value ≤ 600 s",
                "1000000000",
            ],
        ),
        (
            1,
            "hold_s",
            Value::from(1e9),
            &["test_plan.groups[1].hold_s", "0 ≤ value ≤ 600 s"],
        ),
        (
            12,
            "cycles",
            Value::from(4_000_000_000_u64),
            &[
                "test_plan.groups[12].cycles",
                "1 to 1000000 cycles",
                "4000000000",
            ],
        ),
        // Each field in range, the run too long: 100 cycles at 0.2 Hz = 500 s + 3 s settling is
        // fine, 200 cycles is not.
        (
            12,
            "cycles",
            Value::from(200),
            &[
                "test_plan.groups[12]",
                "a run of at most 600 s",
                "1003 s (settle_s + cycles / freq_hz)",
            ],
        ),
        (
            20,
            "freq_hz",
            Value::from(50.0),
            &["test_plan.groups[20].freq_hz", "0.01 ≤ value ≤ 20 Hz"],
        ),
    ];
    for (group, field, value, fragments) in cases {
        let mut preset = default_preset();
        preset["test_plan"]["groups"][group][field] = value.clone();
        let path = write_preset(&dir, "p.json", &preset);
        let out = epas(&["cases", "--preset", path.to_str().unwrap()]);
        let what = format!("groups[{group}].{field} = {value}");
        assert_bad_input(&out, &what, fragments);
        assert!(
            text(&out.stderr).contains("p.json"),
            "{what}: names the file"
        );
    }
}

#[test]
fn a_parameter_that_does_not_exist_or_that_the_model_ignores_is_bad_input() {
    let dir = TempDir::new("cli", "ignored-param");
    let spec = |path: &str| {
        serde_json::json!({"params": [{"path": path, "label": "x", "min": 0.1, "max": 0.5}],
                           "steps": 3})
    };
    // Once a table of "n/a" and exit 0.
    let missing = write_preset(&dir, "missing.json", &spec("ecu.no_such.gain"));
    let out = epas(&["sensitivity", "--spec", missing.to_str().unwrap()]);
    assert_bad_input(
        &out,
        "missing path",
        &["ecu.no_such.gain", "no field `no_such` in `ecu`"],
    );
    // A/B on a table BST: once "tuned" to weights 0 and a cost of 0.00000.
    let mut table = default_preset();
    table["ecu"]["bst"]["form"] = Value::from("table");
    let preset = write_preset(&dir, "table.json", &table);
    let ab = write_preset(&dir, "ab.json", &spec("ecu.bst.curves[5].a"));
    let ignored = [
        "ecu.bst.curves[5].a",
        "the model ignores it",
        "\"form\": \"table\"",
    ];
    let out = epas(&[
        "sensitivity",
        "--preset",
        preset.to_str().unwrap(),
        "--spec",
        ab.to_str().unwrap(),
    ]);
    assert_bad_input(&out, "sensitivity of A on a table BST", &ignored);
    let tuned = dir.path("tuned.json");
    let out = epas(&[
        "optimise",
        "--preset",
        preset.to_str().unwrap(),
        "--out",
        tuned.to_str().unwrap(),
    ]);
    assert_bad_input(
        &out,
        "the default three-step study on a table BST",
        &ignored,
    );
    assert!(!tuned.exists(), "nothing written for bad input");
}

#[test]
fn a_plant_step_too_small_to_finish_is_refused() {
    let dir = TempDir::new("cli", "tiny-step");
    let mut preset = default_preset();
    preset["options"]["step_s"] = Value::from(1e-9);
    let path = write_preset(&dir, "p.json", &preset);
    let out = epas(&["cases", "--preset", path.to_str().unwrap()]);
    assert_bad_input(
        &out,
        "step_s = 1e-9",
        &["options.step_s", "0.00001 ≤ value ≤ 0.001 s", "p.json"],
    );
}
