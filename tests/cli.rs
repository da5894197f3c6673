//! The real `epas-tuner` binary as a user runs it: the JSON contract of docs/architecture.md §3, the CSV
//! of `simulate`, the `measure` round trip, and the exit code 2 with a useful message for
//! every kind of bad input.

use std::collections::BTreeSet;
use std::ffi::OsStr;
use std::fs;
use std::path::PathBuf;
use std::process::{Command, Output};
use std::sync::OnceLock;

use serde_json::Value;

use epas_tuner::setup::DEFAULT_PRESET_JSON;

/// The 32 metric ids in report order.
const METRIC_IDS: [&str; 32] = [
    "T1", "T2", "T3", "T4", "T5", "T6", "T7", "T8", "T9", "T10", "T11", "T12", "R1", "R2", "R3",
    "R4", "R5", "R6", "R7", "R8", "R9", "R10", "R11", "S1", "S2", "S3", "S4", "S5", "E1", "E2",
    "E3", "E4",
];

/// The on-centre metrics `measure --manoeuvre weave` extracts, as `evaluate` does from OC-100-ay3.
const WEAVE_METRICS: [&str; 14] = [
    "T1", "T2", "T3", "T4", "T5", "T6", "T7", "T8", "R1", "R2", "R3", "R4", "R6", "R7",
];

/// The columns every CSV must have (docs/architecture.md §3).
const REQUIRED_COLUMNS: [&str; 10] = [
    "t_s",
    "swa_deg",
    "swt_nm",
    "ay_g",
    "yaw_rate_dps",
    "speed_kph",
    "roll_deg",
    "sideslip_deg",
    "rack_pos_mm",
    "assist_torque_nm",
];

#[path = "common/bin.rs"]
mod bin;
use bin::{assert_bad_input, assert_ok, epas, text};

/// A temporary folder named after this test file.
struct TempDir(bin::TempDir);

impl TempDir {
    fn new(name: &str) -> Self {
        Self(bin::TempDir::new("cli", name))
    }

    fn path(&self, file: &str) -> PathBuf {
        self.0.path(file)
    }
}

fn keys(v: &Value) -> BTreeSet<&str> {
    v.as_object()
        .unwrap_or_else(|| panic!("not an object: {v}"))
        .keys()
        .map(String::as_str)
        .collect()
}

fn set(names: &[&'static str]) -> BTreeSet<&'static str> {
    names.iter().copied().collect()
}

/// A CSV as columns by header name.
struct Csv {
    header: Vec<String>,
    columns: Vec<Vec<f64>>,
}

impl Csv {
    fn parse(text: &str) -> Self {
        let mut lines = text.lines();
        let header: Vec<String> = lines
            .next()
            .expect("a header row")
            .split(',')
            .map(|s| s.trim().to_string())
            .collect();
        let mut columns = vec![Vec::new(); header.len()];
        for (n, line) in lines.enumerate() {
            let cells: Vec<&str> = line.split(',').collect();
            assert_eq!(cells.len(), header.len(), "row {} length", n + 2);
            for (k, c) in cells.iter().enumerate() {
                let v: f64 = c
                    .trim()
                    .parse()
                    .unwrap_or_else(|_| panic!("line {}: {c}", n + 2));
                assert!(v.is_finite(), "line {}: {c}", n + 2);
                columns[k].push(v);
            }
        }
        Csv { header, columns }
    }

    fn col(&self, name: &str) -> &[f64] {
        let k = self
            .header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.header));
        &self.columns[k]
    }

    fn assert_required_columns_at_1_khz(&self) {
        for c in REQUIRED_COLUMNS {
            assert!(
                self.header.iter().any(|h| h == c),
                "missing {c}: {:?}",
                self.header
            );
        }
        let t = self.col("t_s");
        assert!(t.len() > 1000, "{} samples", t.len());
        assert_eq!(t[0], 0.0);
        for w in t.windows(2) {
            assert!(
                (w[1] - w[0] - 0.001).abs() < 1e-9,
                "step {} -> {}",
                w[0],
                w[1]
            );
        }
    }
}

/// Writes `json` as a preset file in `dir`.
fn write_preset(dir: &TempDir, name: &str, json: &Value) -> PathBuf {
    let path = dir.path(name);
    fs::write(&path, serde_json::to_string_pretty(json).unwrap()).unwrap();
    path
}

fn default_preset() -> Value {
    serde_json::from_str(DEFAULT_PRESET_JSON).unwrap()
}

/// `evaluate --json --out FILE` on the default preset: (stdout, the file's text).
fn evaluate_json() -> &'static (String, String) {
    static EVAL: OnceLock<(String, String)> = OnceLock::new();
    EVAL.get_or_init(|| {
        let dir = TempDir::new("evaluate");
        let file = dir.path("report.json");
        let out = epas(&[
            "evaluate".as_ref(),
            "--json".as_ref(),
            "--out".as_ref(),
            file.as_os_str(),
        ]);
        assert_ok(&out, "evaluate --json --out");
        let written = fs::read_to_string(&file).expect("--out wrote the report");
        (text(&out.stdout), written)
    })
}

/// The CSV of `simulate --case OC-100-ay3`.
fn oc_100_csv() -> &'static str {
    static CSV: OnceLock<String> = OnceLock::new();
    CSV.get_or_init(|| {
        let dir = TempDir::new("simulate-case");
        let file = dir.path("oc.csv");
        let out = epas(&[
            "simulate".as_ref(),
            "--case".as_ref(),
            "OC-100-ay3".as_ref(),
            "--csv".as_ref(),
            file.as_os_str(),
        ]);
        assert_ok(&out, "simulate --case OC-100-ay3");
        fs::read_to_string(&file).expect("simulate wrote the CSV")
    })
}

fn simulate(dir: &TempDir, name: &str, args: &[&str]) -> (Output, PathBuf) {
    let file = dir.path(name);
    let mut all: Vec<&OsStr> = vec!["simulate".as_ref()];
    all.extend(args.iter().map(OsStr::new));
    all.push("--csv".as_ref());
    all.push(file.as_os_str());
    (epas(&all), file)
}

#[test]
fn evaluate_json_follows_the_contract() {
    let (stdout, _) = evaluate_json();
    // The whole of stdout is one JSON object.
    let v: Value = serde_json::from_str(stdout).expect("stdout is exactly one JSON value");
    assert_eq!(
        keys(&v),
        set(&["preset", "cost", "metrics", "cases", "realism", "timing"])
    );
    assert_eq!(v["preset"], "MidSedan-1800");
    let cost = v["cost"]
        .as_f64()
        .expect("cost is a number for the default car");
    assert!(cost.is_finite() && cost > 0.0, "{cost}");
    assert_eq!(keys(&v["timing"]), set(&["wall_ms"]));
    assert!(v["timing"]["wall_ms"].as_f64().is_some_and(|ms| ms > 0.0));

    let metrics = v["metrics"].as_array().expect("metrics is an array");
    let ids: Vec<&str> = metrics.iter().map(|m| m["id"].as_str().unwrap()).collect();
    assert_eq!(ids, METRIC_IDS);
    let metric_keys = set(&[
        "id", "name", "unit", "value", "censored", "refused", "target", "within",
    ]);
    for m in metrics {
        let id = m["id"].as_str().unwrap();
        // `details` (extra named figures) appears only where a metric has some.
        let mut present = keys(m);
        if present.remove("details") {
            assert!(
                m["details"].as_object().is_some_and(|d| !d.is_empty()),
                "{id}: {m}"
            );
        }
        assert_eq!(present, metric_keys, "{id}");
        // Only a bandwidth beyond the analysed band is censored, and then only "above".
        assert!(
            m["censored"].is_null() || (id == "R10" && m["censored"] == "above"),
            "{id}: {m}"
        );
        assert!(m["name"].as_str().is_some_and(|s| !s.is_empty()), "{id}");
        assert!(m["unit"].is_string(), "{id}");
        assert!(m["value"].is_number() || m["value"].is_null(), "{id}");
        assert!(m["refused"].is_string() || m["refused"].is_null(), "{id}");
        assert!(
            m["value"].is_null() != m["refused"].is_null(),
            "{id}: exactly one of value/refused: {m}"
        );
        assert!(m["within"].is_boolean() || m["within"].is_null(), "{id}");
        if m["target"].is_null() {
            assert!(m["within"].is_null(), "{id}");
        } else {
            assert_eq!(keys(&m["target"]), set(&["min", "max"]), "{id}");
            // A one-sided target has null on its open side, never both.
            let (lo, hi) = (&m["target"]["min"], &m["target"]["max"]);
            assert!(lo.is_number() || lo.is_null(), "{id}: {}", m["target"]);
            assert!(hi.is_number() || hi.is_null(), "{id}: {}", m["target"]);
            assert!(!(lo.is_null() && hi.is_null()), "{id}: {}", m["target"]);
            if let (Some(lo), Some(hi)) = (lo.as_f64(), hi.as_f64()) {
                assert!(lo < hi, "{id}: {}", m["target"]);
            }
        }
    }
    for id in ["T1", "T9", "T10"] {
        let m = &metrics[METRIC_IDS.iter().position(|x| *x == id).unwrap()];
        assert!(m["value"].is_number(), "{id}: {m}");
    }

    // The realism count over the 30 counted metrics (E2, E3 are informational).
    let r = &v["realism"];
    assert_eq!(
        keys(r),
        set(&["inside", "counted", "outside", "undecided", "refused"])
    );
    assert_eq!(r["counted"], 30);
    let outside = r["outside"].as_array().expect("outside is an array");
    for o in outside {
        assert_eq!(keys(o), set(&["id", "value", "unit", "min", "max"]), "{o}");
        let (v, lo, hi) = (o["value"].as_f64(), o["min"].as_f64(), o["max"].as_f64());
        assert!(v < lo || v > hi, "{o}");
    }
    let refused = r["refused"].as_array().expect("refused is an array");
    let undecided = r["undecided"].as_array().expect("undecided is an array");
    assert_eq!(
        r["inside"]
            .as_u64()
            .map(|n| n as usize + outside.len() + undecided.len() + refused.len()),
        Some(30)
    );

    let cases = v["cases"].as_array().expect("cases is an array");
    assert_eq!(cases.len(), 46);
    for c in cases {
        assert_eq!(
            keys(c),
            set(&["id", "manoeuvre", "speed_kph", "ok", "error", "smoothness"]),
            "{c}"
        );
        assert!(c["id"].is_string() && c["manoeuvre"].is_string(), "{c}");
        assert!(c["speed_kph"].as_f64().is_some_and(|s| s > 0.0), "{c}");
        assert_eq!(c["ok"], true, "{c}");
        assert!(c["error"].is_null(), "{c}");
    }
    let manoeuvres: BTreeSet<&str> = cases
        .iter()
        .map(|c| c["manoeuvre"].as_str().unwrap())
        .collect();
    assert_eq!(
        manoeuvres,
        set(&["ramp_steer", "frequency_sweep", "weave", "sine_with_dwell"])
    );
}

#[test]
fn evaluate_out_writes_the_same_json() {
    let (stdout, written) = evaluate_json();
    let printed: Value = serde_json::from_str(stdout).unwrap();
    let file: Value = serde_json::from_str(written).expect("the --out file is JSON");
    assert_eq!(printed, file);
}

#[test]
fn evaluate_prints_a_table_by_default() {
    let out = epas(&["evaluate"]);
    assert_ok(&out, "evaluate");
    let stdout = text(&out.stdout);
    for id in METRIC_IDS {
        assert!(
            stdout.lines().any(|l| l.starts_with(&format!("{id:<4} "))),
            "no row for {id}:\n{stdout}"
        );
    }
    assert!(stdout.contains("46 cases, 46 ok"), "{stdout}");
    assert!(stdout.contains("cost J = "), "{stdout}");
    assert!(
        stdout
            .lines()
            .any(|l| l.starts_with("realism: ") && l.contains("/30 inside")),
        "{stdout}"
    );
}

#[test]
fn cases_lists_the_46_cases() {
    let out = epas(&["cases"]);
    assert_ok(&out, "cases");
    let stdout = text(&out.stdout);
    let lines: Vec<&str> = stdout.lines().collect();
    assert!(lines[0].starts_with("id "), "{stdout}");
    assert_eq!(lines.last(), Some(&"46 cases"), "{stdout}");
    let ids: Vec<&str> = lines[1..lines.len() - 1]
        .iter()
        .map(|l| l.split_whitespace().next().unwrap())
        .collect();
    assert_eq!(ids.len(), 46, "{stdout}");
    assert_eq!(ids.iter().collect::<BTreeSet<_>>().len(), 46, "unique ids");
    assert_eq!(ids[0], "RS-080-L");
    assert_eq!(ids[45], "SWD-R-11");
    for id in [
        "RS-100-R",
        "FS-100-ay3",
        "OC-100-ay3",
        "OC-100-ay4",
        "SWD-L-01",
    ] {
        assert!(ids.contains(&id), "{id}");
    }
}

#[test]
fn simulate_a_case_writes_the_required_columns_at_1_khz() {
    let csv = Csv::parse(oc_100_csv());
    csv.assert_required_columns_at_1_khz();
    // Settle, 6 weave cycles at 0.2 Hz: more than 30 s.
    assert!(csv.col("t_s").len() > 30_000, "{}", csv.col("t_s").len());
    let speed = csv.col("speed_kph");
    assert!(
        speed.iter().all(|v| (v - 100.0).abs() < 1.0),
        "held at 100 km/h"
    );
    // The weave is sized for 0.2 g.
    let peak = csv.col("ay_g").iter().fold(0.0f64, |m, a| m.max(a.abs()));
    assert!((peak - 0.2).abs() < 0.2 * 0.15, "peak ay {peak}");
}

/// Index and value of the first sample whose magnitude exceeds `eps`.
fn first_move(x: &[f64], eps: f64) -> (usize, f64) {
    x.iter()
        .copied()
        .enumerate()
        .find(|(_, v)| v.abs() > eps)
        .expect("the signal moves")
}

#[test]
fn simulate_weave_with_a_negative_amplitude_steers_right_first() {
    let dir = TempDir::new("weave");
    let (out, file) = simulate(
        &dir,
        "weave.csv",
        &[
            "--manoeuvre",
            "weave",
            "--speed-kph",
            "100",
            "--amplitude-deg",
            "-10",
        ],
    );
    assert_ok(&out, "simulate weave");
    let csv = Csv::parse(&fs::read_to_string(&file).unwrap());
    csv.assert_required_columns_at_1_khz();
    let swa = csv.col("swa_deg");
    let (i_swa, first_swa) = first_move(swa, 1e-6);
    assert!(
        first_swa < 0.0,
        "first SWA move {first_swa} at sample {i_swa}"
    );
    let (i_yaw, first_yaw) = first_move(csv.col("yaw_rate_dps"), 1e-6);
    assert!(
        first_yaw < 0.0,
        "first yaw-rate move {first_yaw} at sample {i_yaw}"
    );
    assert!(i_yaw >= i_swa, "the car yaws only after the wheel moves");
    let (lo, hi) = swa
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), v| (l.min(*v), h.max(*v)));
    assert!(
        (lo + 10.0).abs() < 0.05 && (hi - 10.0).abs() < 0.05,
        "SWA {lo}..{hi}"
    );
    let speed = csv.col("speed_kph");
    assert!(speed.iter().all(|v| (v - 100.0).abs() < 1.0));
}

#[test]
fn simulate_hold_and_ramp_reach_the_requested_angle() {
    let dir = TempDir::new("hold-ramp");
    let (out, file) = simulate(
        &dir,
        "hold.csv",
        &[
            "--manoeuvre",
            "hold",
            "--speed-kph",
            "80",
            "--amplitude-deg",
            "20",
            "--duration-s",
            "4",
        ],
    );
    assert_ok(&out, "simulate hold");
    let csv = Csv::parse(&fs::read_to_string(&file).unwrap());
    csv.assert_required_columns_at_1_khz();
    let t = csv.col("t_s");
    assert!(
        (t[t.len() - 1] - 4.0).abs() < 0.01,
        "hold lasts 4 s: {}",
        t[t.len() - 1]
    );
    let swa = csv.col("swa_deg");
    assert!(
        (swa[swa.len() - 1] - 20.0).abs() < 1e-6,
        "{}",
        swa[swa.len() - 1]
    );
    assert!(csv.col("ay_g")[t.len() - 1] > 0.05, "a left turn");
    assert!(csv.col("yaw_rate_dps")[t.len() - 1] > 0.0, "a left turn");

    let (out, file) = simulate(
        &dir,
        "ramp.csv",
        &[
            "--manoeuvre",
            "ramp",
            "--speed-kph",
            "100",
            "--amplitude-deg",
            "30",
            "--rate-dps",
            "15",
        ],
    );
    assert_ok(&out, "simulate ramp");
    let csv = Csv::parse(&fs::read_to_string(&file).unwrap());
    csv.assert_required_columns_at_1_khz();
    let swa = csv.col("swa_deg");
    assert!(
        swa.windows(2).all(|w| w[1] >= w[0] - 1e-9),
        "a ramp never steers back"
    );
    assert!(
        (swa[swa.len() - 1] - 30.0).abs() < 1e-6,
        "{}",
        swa[swa.len() - 1]
    );
    // 15 deg/s: 10 % to 90 % of 30 deg takes 1.6 s.
    let t = csv.col("t_s");
    let at = |deg: f64| t[swa.iter().position(|v| *v >= deg).unwrap()];
    assert!(
        (at(27.0) - at(3.0) - 1.6).abs() < 0.01,
        "{} .. {}",
        at(3.0),
        at(27.0)
    );
    let ay = csv.col("ay_g");
    assert!(ay[ay.len() - 1] > 0.1, "ay {}", ay[ay.len() - 1]);
}

#[test]
fn measure_on_the_simulated_weave_reproduces_evaluate() {
    let dir = TempDir::new("measure");
    let file = dir.path("oc.csv");
    fs::write(&file, oc_100_csv()).unwrap();
    let out = epas(&[
        "measure".as_ref(),
        "--csv".as_ref(),
        file.as_os_str(),
        "--manoeuvre".as_ref(),
        "weave".as_ref(),
        "--speed-kph".as_ref(),
        "100".as_ref(),
        "--json".as_ref(),
    ]);
    assert_ok(&out, "measure");
    let measured: Value = serde_json::from_str(&text(&out.stdout)).expect("one JSON object");
    let rows = measured["metrics"].as_array().expect("metrics");
    let ids: Vec<&str> = rows.iter().map(|m| m["id"].as_str().unwrap()).collect();
    assert_eq!(ids, WEAVE_METRICS);

    let (stdout, _) = evaluate_json();
    let evaluated: Value = serde_json::from_str(stdout).unwrap();
    let reference = |id: &str| -> f64 {
        evaluated["metrics"]
            .as_array()
            .unwrap()
            .iter()
            .find(|m| m["id"] == id)
            .and_then(|m| m["value"].as_f64())
            .unwrap_or_else(|| panic!("evaluate has no value for {id}"))
    };
    // `measure` conditions a run as measured data (docs/metrics.md 2.3): this simulated run starts
    // at rest with no offsets, so only the 10 Hz zero-phase low-pass acts, and it rounds the
    // friction corners of the loop a little (seen: up to 6.5e-4 relative, T7). Unconditioned,
    // the two agreed within 1e-8 (the CSV's 9 decimals); 1e-3 still catches any difference in
    // the extraction itself, which moves these metrics by percent.
    let mut worst = (0.0f64, "");
    for row in rows {
        let id = row["id"].as_str().unwrap();
        let v = row["value"]
            .as_f64()
            .unwrap_or_else(|| panic!("{id} refused: {}", row["refused"]));
        let r = reference(id);
        let rel = ((v - r) / r).abs();
        println!("{id}: evaluate {r:.12}, measure {v:.12}, relative {rel:.2e}");
        if rel > worst.0 {
            worst = (rel, id);
        }
        let tolerance = 1e-3;
        assert!(
            rel <= tolerance,
            "{id}: measure {v} vs evaluate {r} (relative {rel:.2e})"
        );
    }
    println!("worst relative difference {:.2e} ({})", worst.0, worst.1);
}

#[test]
fn an_unknown_case_is_bad_input_and_lists_the_known_ids() {
    let dir = TempDir::new("unknown-case");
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
    let dir = TempDir::new("neg-mass");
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
    let dir = TempDir::new("unknown-key");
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
    let dir = TempDir::new("missing-preset");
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
fn measure_names_a_missing_column() {
    let dir = TempDir::new("missing-column");
    // A required channel (the torque) missing: bad input naming it, the header and the fix.
    let file = dir.path("no-swt.csv");
    let mut lines = oc_100_csv().lines();
    let header = lines.next().unwrap().replace("swt_nm,", "steer_tq,");
    let body: Vec<&str> = lines.take(200).collect();
    fs::write(&file, format!("{header}\n{}\n", body.join("\n"))).unwrap();
    let out = epas(&[
        "measure".as_ref(),
        "--csv".as_ref(),
        file.as_os_str(),
        "--manoeuvre".as_ref(),
        "weave".as_ref(),
    ]);
    let name = file.display().to_string();
    assert_bad_input(
        &out,
        "missing column",
        &[
            &name,
            "no channel `swt_nm`",
            "steer_tq",
            "--channel swt_nm=NAME",
        ],
    );
    // An optional one (ay) missing: the run is measured and the metrics that need ay are
    // refused, naming it.
    let file = dir.path("no-ay.csv");
    let mut lines = oc_100_csv().lines();
    let header = lines.next().unwrap().replace("ay_g,", "lat_acc_g,");
    let body: Vec<&str> = lines.collect();
    fs::write(&file, format!("{header}\n{}\n", body.join("\n"))).unwrap();
    let out = epas(&[
        "measure".as_ref(),
        "--csv".as_ref(),
        file.as_os_str(),
        "--manoeuvre".as_ref(),
        "weave".as_ref(),
        "--json".as_ref(),
    ]);
    assert_ok(&out, "optional column missing");
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let t1 = &v["metrics"][0];
    assert_eq!(t1["id"], "T1");
    assert!(
        t1["refused"].as_str().unwrap_or("").contains("`ay_g`"),
        "{t1}"
    );
}

#[test]
fn measure_names_the_line_and_column_of_a_non_numeric_cell() {
    let dir = TempDir::new("bad-cell");
    let file = dir.path("bad-cell.csv");
    let mut lines: Vec<String> = oc_100_csv().lines().take(200).map(String::from).collect();
    // File line 5 (header is line 1), third column swt_nm.
    let mut cells: Vec<&str> = lines[4].split(',').collect();
    cells[2] = "n/a";
    lines[4] = cells.join(",");
    fs::write(&file, lines.join("\n") + "\n").unwrap();
    let out = epas(&[
        "measure".as_ref(),
        "--csv".as_ref(),
        file.as_os_str(),
        "--manoeuvre".as_ref(),
        "ramp".as_ref(),
    ]);
    let name = file.display().to_string();
    assert_bad_input(
        &out,
        "non-numeric cell",
        &[
            &format!("{name}:5:"),
            "column `swt_nm`",
            "`n/a` is not a number",
        ],
    );
}

#[test]
fn a_negative_speed_is_bad_input_naming_the_option() {
    let dir = TempDir::new("negative-speed");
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
    let dir = TempDir::new("negative-options");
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
    let dir = TempDir::new("bad-manoeuvre");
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
    let dir = TempDir::new("limits");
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
    let dir = TempDir::new("endless");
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
fn a_closed_stdout_ends_the_command_quietly_with_success() {
    use std::io::Read as _;
    use std::process::Stdio;
    for args in [&["cases"][..], &["evaluate"][..]] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_epas-tuner"))
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("the binary starts");
        // Read one byte, then hang up, as `| head -c 1` does.
        let mut first = [0_u8; 1];
        let mut stdout = child.stdout.take().expect("piped");
        stdout.read_exact(&mut first).expect("some output");
        drop(stdout);
        let out = child.wait_with_output().expect("it ends");
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert!(!stderr.contains("Broken pipe"), "{args:?}: {stderr}");
    }
}

#[test]
fn a_parameter_that_does_not_exist_or_that_the_model_ignores_is_bad_input() {
    let dir = TempDir::new("ignored-param");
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
    let dir = TempDir::new("tiny-step");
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

#[test]
fn every_command_s_help_shows_an_example_line() {
    for command in [
        "gui",
        "evaluate",
        "check",
        "cases",
        "simulate",
        "measure",
        "correlate",
        "fit",
        "sensitivity",
        "optimise",
        "dcm export",
        "dcm import",
    ] {
        let mut args: Vec<&str> = command.split(' ').collect();
        args.push("--help");
        let help = assert_ok(&epas(&args), command);
        // The example starts at a line "Example:" (or "Examples:") and may wrap.
        let example: String = help
            .lines()
            .skip_while(|l| !l.trim_start().starts_with("Example"))
            .take(3)
            .collect::<Vec<_>>()
            .join(" ");
        assert!(
            example.contains(&format!("epas-tuner {command} ")),
            "`{command} --help` has no example running `epas-tuner {command}`:\n{help}"
        );
    }
}

#[test]
fn sensitivity_progress_into_a_pipe_is_one_line_per_evaluation() {
    let dir = TempDir::new("sensitivity-progress");
    let spec = dir.path("spec.json");
    fs::write(
        &spec,
        r#"{"params": [{"path": "ecu.active_damping.gain", "min": 0.5, "max": 1.5}], "steps": 2}"#,
    )
    .unwrap();
    // The test's stderr is a pipe, as in CI or `2> log`.
    let out = epas(&["sensitivity", "--spec", spec.to_str().unwrap()]);
    assert_ok(&out, "sensitivity");
    let stderr = text(&out.stderr);
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(
        lines,
        ["sensitivity 1/2 evaluations", "sensitivity 2/2 evaluations"],
        "{stderr:?}"
    );
    assert!(
        !stderr.contains('\r') && !stderr.contains('\x1b'),
        "{stderr:?}"
    );

    // On a terminal (a pseudo-terminal from util-linux `script`, part of every Debian): a bar
    // redrawn in place, ending full.
    let log = dir.path("tty.log");
    let command = format!(
        "{} sensitivity --spec {} > /dev/null",
        env!("CARGO_BIN_EXE_epas-tuner"),
        spec.display()
    );
    let status = Command::new("script")
        .args(["-qec", &command, log.to_str().unwrap()])
        .stdin(std::process::Stdio::null())
        .output()
        .expect("util-linux `script` runs (Debian's bsdutils)");
    assert_eq!(status.status.code(), Some(0), "{}", text(&status.stderr));
    let tty = fs::read_to_string(&log).unwrap();
    assert!(tty.contains("\r\x1b[2K"), "no redraw in place: {tty:?}");
    assert!(
        tty.contains("[==============================] 2/2 evaluations"),
        "no full bar: {tty:?}"
    );
    assert!(
        !tty.contains("sensitivity 1/2 evaluations\n"),
        "plain lines on a terminal: {tty:?}"
    );

    // --quiet: nothing on stderr, the table still on stdout.
    let out = epas(&["sensitivity", "--spec", spec.to_str().unwrap(), "--quiet"]);
    let stdout = assert_ok(&out, "sensitivity --quiet");
    assert_eq!(text(&out.stderr), "");
    assert!(stdout.contains("metric"), "{stdout}");
}

#[test]
fn evaluate_progress_is_one_line_per_case_and_quiet_silences_it() {
    let out = epas(&["evaluate", "--json"]);
    assert_ok(&out, "evaluate");
    let stderr = text(&out.stderr);
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 46, "{stderr}");
    for (i, line) in lines.iter().enumerate() {
        assert!(
            line.starts_with(&format!("evaluate {}/46 cases  ", i + 1)),
            "line {i}: {line}"
        );
    }
    let out = epas(&["evaluate", "--json", "--quiet"]);
    assert_ok(&out, "evaluate --quiet");
    assert_eq!(text(&out.stderr), "");
}
