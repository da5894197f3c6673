//! `epas-tuner batch` (issue 13 item 1) through the real binary: its records equal single
//! evaluations of the same setups bit for bit; bad lines are reported with their line number
//! and do not stop the batch; a run killed with SIGKILL resumes to the same results, each id
//! once; bad options are exit 2.
//!
//! The setups run a reduced plan (the 100 km/h ramps and on-centre weave) so each evaluation
//! takes a fraction of a second; the batch machinery does not depend on the plan.

use std::collections::BTreeMap;
use std::fs;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use epas_tuner::evaluation::{EvalOptions, evaluate};
use epas_tuner::setup::Setup;
use epas_tuner::setup::load::{load_setup, parse_setup};
use epas_tuner::setup::param_path::set_params;
use serde_json::Value;

#[path = "common/bin.rs"]
mod bin;
use bin::{TempDir, assert_bad_input, assert_ok, epas};
#[path = "common/small_plan.rs"]
mod small_plan;
use small_plan::{small_preset_json, write_small_preset};

/// The records of an output file by id (each id must appear once).
fn records(path: &Path) -> BTreeMap<String, Value> {
    let mut by_id = BTreeMap::new();
    for line in fs::read_to_string(path).expect("the output exists").lines() {
        let v: Value = serde_json::from_str(line).unwrap_or_else(|e| panic!("{line}: {e}"));
        let id = v["id"].as_str().expect("a string id").to_owned();
        assert!(by_id.insert(id.clone(), v).is_none(), "id {id} twice");
    }
    by_id
}

/// The record fields `evaluate` decides, from the library's evaluation of `setup`.
fn expected(setup: &Setup) -> (Value, Value) {
    let eval = evaluate(setup, &EvalOptions::default(), &|_| {}).expect("evaluates");
    let metrics: serde_json::Map<String, Value> = eval
        .metrics
        .iter()
        .map(|m| (m.id.clone(), serde_json::json!(m.value)))
        .collect();
    (serde_json::json!(eval.cost), Value::Object(metrics))
}

/// A batch record holds what the library's evaluation of its setup gives, bit for bit: no
/// error, the same cost and metrics, and a reason for every metric without a value.
fn assert_record_is_its_evaluation(id: &str, record: &Value, setup: &Setup) {
    let (cost, metrics) = expected(setup);
    assert_eq!(record["error"], Value::Null, "{id}: {record}");
    // serde_json writes the shortest text that reads back to the same f64: equal Values
    // are equal bits.
    assert_eq!(record["cost"], cost, "{id}: cost");
    assert_eq!(record["metrics"], metrics, "{id}: metrics");
    assert!(
        record["cost"].is_f64(),
        "{id}: the weighted metrics have values"
    );
    let values = metrics.as_object().unwrap().values();
    assert!(
        values.filter(|v| v.is_f64()).count() >= 20,
        "{id}: {metrics}"
    );
    let n_refused = metrics
        .as_object()
        .unwrap()
        .values()
        .filter(|v| v.is_null())
        .count();
    assert_eq!(
        record["refused"].as_object().unwrap().len(),
        n_refused,
        "{id}: every missing value has its reason"
    );
}

#[test]
fn batch_records_equal_single_evaluations_and_bad_lines_do_not_stop_it() {
    let dir = TempDir::new("batch", "equal");
    let preset = write_small_preset(&dir);
    let mut whole = small_preset_json();
    whole["vehicle"]["mass_kg"] = 1700.0.into();
    let lines = [
        r#"{"id": "base", "set": {}}"#.to_owned(),
        r#"{"id": "damped", "set": {"ecu.active_damping.gain": 3.0, "ecu.active_return.gain": 0.5}}"#.to_owned(),
        format!(r#"{{"id": "light", "preset": {whole}}}"#),
        "not json".to_owned(),
        String::new(),
        r#"{"id": "nopath", "set": {"ecu.no_such_gain": 1.0}}"#.to_owned(),
        r#"{"id": "damped", "set": {}}"#.to_owned(),
        r#"{"set": {}}"#.to_owned(),
        r#"{"id": "heavy", "set": {"vehicle.mass_kg": 1.8e6}}"#.to_owned(),
    ];
    fs::write(dir.path("in.jsonl"), lines.join("\n")).unwrap();
    let (input, output) = (dir.path("in.jsonl"), dir.path("out.jsonl"));
    let args = [
        "--quiet",
        "batch",
        "--preset",
        preset.to_str().unwrap(),
        "--in",
        input.to_str().unwrap(),
        "--out",
        output.to_str().unwrap(),
        "--threads",
        "2",
    ];
    let out = epas(&args);
    // Three lines cannot be read (not JSON, an id used before, no id): exit 2 after the rest ran.
    let stderr = assert_bad_input(
        &out,
        "batch with bad lines",
        &[
            "in.jsonl:4: not valid JSON",
            "in.jsonl:7: `id` \"damped\" is used by an earlier line",
            "in.jsonl:8: `id`: expected a non-empty string",
            "3 lines could not be read",
        ],
    );
    assert!(
        !stderr.contains("in.jsonl:5"),
        "a blank line is no error: {stderr}"
    );

    let got = records(&dir.path("out.jsonl"));
    assert_eq!(
        got.keys().collect::<Vec<_>>(),
        ["base", "damped", "heavy", "light", "nopath"]
    );
    // Lines with an id but a problem get an error record naming it.
    for (id, path) in [("nopath", "ecu.no_such_gain"), ("heavy", "vehicle.mass_kg")] {
        let error = got[id]["error"].as_str().unwrap();
        assert!(error.contains(path), "{}", got[id]);
    }

    let base = load_setup(&preset).expect("the preset loads");
    let damped = set_params(
        &base,
        &[
            ("ecu.active_damping.gain", 3.0),
            ("ecu.active_return.gain", 0.5),
        ],
    )
    .unwrap();
    let light = parse_setup(&whole.to_string(), "light").unwrap();
    for (id, setup) in [("base", &base), ("damped", &damped), ("light", &light)] {
        assert_record_is_its_evaluation(id, &got[id], setup);
    }
    assert_ne!(got["base"]["metrics"], got["damped"]["metrics"]);
    assert_ne!(got["base"]["metrics"], got["light"]["metrics"]);

    // And the same numbers as the `evaluate` command prints for the preset.
    let report: Value = serde_json::from_str(&assert_ok(
        &epas(&["evaluate", "--preset", preset.to_str().unwrap(), "--json"]),
        "evaluate",
    ))
    .unwrap();
    for m in report["metrics"].as_array().unwrap() {
        let id = m["id"].as_str().unwrap();
        assert_eq!(
            got["base"]["metrics"][id], m["value"],
            "{id} against evaluate"
        );
    }
    assert_eq!(got["base"]["cost"], report["cost"]);
}

/// Starts a batch; returns the child.
fn spawn_batch(dir: &TempDir, preset: &Path, threads: &str) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_epas-tuner"))
        .args([
            "--quiet",
            "batch",
            "--preset",
            preset.to_str().unwrap(),
            "--in",
            dir.path("in.jsonl").to_str().unwrap(),
            "--out",
            dir.path("out.jsonl").to_str().unwrap(),
            "--threads",
            threads,
        ])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts")
}

fn complete_lines(path: &Path) -> usize {
    fs::read(path).map_or(0, |b| b.iter().filter(|&&c| c == b'\n').count())
}

#[test]
fn a_killed_batch_resumes_to_the_same_results_each_id_once() {
    const N: usize = 10;
    let dir = TempDir::new("batch", "resume");
    let preset = write_small_preset(&dir);
    let lines: Vec<String> = (0..N)
        .map(|k| {
            format!(
                r#"{{"id": "d{k}", "set": {{"ecu.active_damping.gain": {}}}}}"#,
                0.5 * k as f64
            )
        })
        .collect();
    fs::write(dir.path("in.jsonl"), lines.join("\n") + "\n").unwrap();

    // The reference: one uninterrupted run on one thread.
    let reference = {
        let mut child = spawn_batch(&dir, &preset, "1");
        assert!(child.wait().unwrap().success());
        let r = records(&dir.path("out.jsonl"));
        fs::remove_file(dir.path("out.jsonl")).unwrap();
        r
    };
    assert_eq!(reference.len(), N);
    let costs: std::collections::BTreeSet<String> = reference
        .values()
        .map(|r| {
            assert!(r["cost"].is_f64(), "{r}");
            r["cost"].to_string()
        })
        .collect();
    assert_eq!(costs.len(), N, "each damping gain gives its own cost");

    // Kill once 2, then 5 results are written, at whatever moment the poll sees them.
    let mut kills = 0;
    for after in [2, 5] {
        let mut child = spawn_batch(&dir, &preset, "2");
        let started = Instant::now();
        while complete_lines(&dir.path("out.jsonl")) < after
            && started.elapsed() < Duration::from_secs(300)
        {
            std::thread::sleep(Duration::from_millis(5));
        }
        if child.try_wait().unwrap().is_none() {
            child.kill().unwrap(); // SIGKILL
            kills += 1;
        }
        child.wait().unwrap();
        // Whatever the kill left is whole lines, each a record.
        let text = fs::read_to_string(dir.path("out.jsonl")).unwrap();
        for line in text.lines() {
            serde_json::from_str::<Value>(line).unwrap_or_else(|e| panic!("{line:?}: {e}"));
        }
    }
    assert!(kills >= 1, "no run was still going when killed");
    // A torn last line, as a kill in the middle of a write would leave it.
    let mut text = fs::read_to_string(dir.path("out.jsonl")).unwrap();
    let done_before = text.lines().count();
    text.push_str(r#"{"id":"d9","cost":0.12"#);
    fs::write(dir.path("out.jsonl"), text).unwrap();

    let mut child = spawn_batch(&dir, &preset, "2");
    let status = child.wait().unwrap();
    let mut stderr = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut stderr).unwrap();
    assert!(status.success(), "{stderr}");
    let resumed = records(&dir.path("out.jsonl"));
    assert_eq!(
        resumed, reference,
        "after {kills} kills ({done_before} records before the resume)"
    );
    // Bit for bit: the same lines, whatever the order they finished in.
    let mut a: Vec<String> = fs::read_to_string(dir.path("out.jsonl"))
        .unwrap()
        .lines()
        .map(str::to_owned)
        .collect();
    let mut b: Vec<String> = reference.values().map(|v| v.to_string()).collect();
    a.sort();
    b.sort();
    let a: Vec<Value> = a.iter().map(|l| serde_json::from_str(l).unwrap()).collect();
    let b: Vec<Value> = b.iter().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(a, b);
}

#[test]
fn bad_batch_options_are_exit_2_naming_them() {
    let dir = TempDir::new("batch", "options");
    fs::write(dir.path("in.jsonl"), "{\"id\": \"a\", \"set\": {}}\n").unwrap();
    let input = dir.path("in.jsonl");
    let input = input.to_str().unwrap();
    let out = dir.path("out.jsonl");
    let out = out.to_str().unwrap();
    assert_bad_input(
        &epas(&["batch", "--in", input, "--out", out, "--threads", "0"]),
        "--threads 0",
        &["--threads 0", "1 ≤ value ≤ 256"],
    );
    assert_bad_input(
        &epas(&["batch", "--in", "no-such.jsonl", "--out", out]),
        "missing input",
        &["no-such.jsonl", "cannot read"],
    );
    assert_bad_input(
        &epas(&["batch", "--in", input, "--out", input]),
        "in = out",
        &["the same file as --in"],
    );
    fs::write(dir.path("out.jsonl"), "this is not a batch output\n").unwrap();
    assert_bad_input(
        &epas(&["batch", "--in", input, "--out", out]),
        "foreign output",
        &["out.jsonl", "line 1: not a result record"],
    );
}
