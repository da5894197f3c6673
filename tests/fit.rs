//! `epas-tuner fit` recovers a known car. The "measured" car is the default preset with rack
//! friction +20 %, front cornering stiffness (PKY1) −10 % and rack damping +50 %; its runs are
//! simulated and then given what loggers add: zero offsets on every sensor, white noise, the
//! 0.1° and 0.01 N·m resolution of angle and torque sensors, and only the six channels a
//! steering robot logs (no roll, no sideslip). Starting from the default preset, the fit must
//! find each changed factor within 5 %, and the fitted model's metrics must lie within 2 % of
//! the true car's (its noise-free runs).

#[path = "common/bin.rs"]
mod bin;
#[path = "common/rng.rs"]
mod rng;

use std::fs;

use bin::{TempDir, assert_bad_input, assert_ok, epas};
use epas_tuner::correlation::simulate_cases;
use epas_tuner::manoeuvre::plan::expand;
use epas_tuner::setup::Setup;
use epas_tuner::setup::load::{default_setup, get_param, save_setup_atomic, set_params};
use epas_tuner::sim::engine::Model;
use epas_tuner::sim::{Trace, ch};
use rng::Rng;

const FRICTION: f64 = 1.2;
const CORNERING: f64 = 0.9;
const DAMPING: f64 = 1.5;
const CASES: [&str; 4] = ["OC-100-ay3", "RS-100-L", "FS-100-ay3", "FS-080-ay3"];

/// What a logger makes of a run: (channel, offset, noise σ, resolution).
const LOGGER: [(&str, f64, f64, f64); 5] = [
    (ch::SWA_DEG, 0.3, 0.05, 0.1),
    (ch::SWT_NM, 0.05, 0.02, 0.01),
    (ch::AY_G, 0.01, 0.005, 0.0),
    (ch::YAW_RATE_DPS, 0.1, 0.05, 0.0),
    (ch::SPEED_KPH, 0.5, 0.1, 0.0),
];

fn logged(trace: &Trace, noise: &mut Rng) -> Trace {
    let mut columns = vec![(ch::T_S.to_owned(), trace.get(ch::T_S).unwrap().to_vec())];
    for (name, offset, sigma, resolution) in LOGGER {
        let data = trace
            .get(name)
            .unwrap()
            .iter()
            .map(|v| {
                let x = v + offset + sigma * noise.gauss();
                if resolution > 0.0 {
                    (x / resolution).round() * resolution
                } else {
                    x
                }
            })
            .collect();
        columns.push((name.to_owned(), data));
    }
    Trace::from_columns(columns)
}

/// The "measured" car (the default with the three factors applied): writes each of its CASES
/// as the logger records it (`{id}.csv`) and noise-free (`{id}_clean.csv`), and returns the
/// `--measured FILE=ID` arguments of each set.
fn write_true_car_runs(dir: &TempDir, default: &Setup) -> (Vec<String>, Vec<String>) {
    let paths = [
        ("steering.friction.coulomb_n", FRICTION),
        ("steering.friction.static_n", FRICTION),
        ("tyres.front.coefficients.PKY1", CORNERING),
        ("steering.rack_damping_ns_per_m", DAMPING),
    ];
    let edits: Vec<(&str, f64)> = paths
        .iter()
        .map(|(p, f)| (*p, get_param(default, p).unwrap() * f))
        .collect();
    let truth = set_params(default, &edits).unwrap();
    let cases: Vec<_> = expand(&truth.test_plan)
        .into_iter()
        .filter(|c| CASES.contains(&c.id.as_str()))
        .collect();
    assert_eq!(cases.len(), CASES.len());
    let model = Model::new(&truth, None).unwrap();
    let runs = simulate_cases(&model, &truth, &cases, &Default::default());
    let mut noise = Rng(20261217);
    let mut measured_args = Vec::new();
    let mut clean_args = Vec::new();
    for id in CASES {
        let trace = runs[id].as_ref().unwrap();
        let logged_path = dir.path(&format!("{id}.csv"));
        fs::write(&logged_path, logged(trace, &mut noise).to_csv()).unwrap();
        measured_args.push("--measured".to_owned());
        measured_args.push(format!("{}={id}", logged_path.display()));
        let clean_path = dir.path(&format!("{id}_clean.csv"));
        fs::write(&clean_path, trace.to_csv()).unwrap();
        clean_args.push("--measured".to_owned());
        clean_args.push(format!("{}={id}", clean_path.display()));
    }
    (measured_args, clean_args)
}

#[test]
fn fit_recovers_friction_cornering_stiffness_and_damping_from_noisy_logged_runs() {
    let dir = TempDir::new("fit", "recovery");
    let default = default_setup().unwrap();
    let (measured_args, clean_args) = write_true_car_runs(&dir, &default);
    let spec = dir.path("spec.json");
    fs::write(
        &spec,
        r#"{
  "params": [
    {"label": "rack friction", "paths": ["steering.friction.coulomb_n", "steering.friction.static_n"], "min": 0.6, "max": 1.6},
    {"label": "front cornering stiffness", "paths": ["tyres.front.coefficients.PKY1"], "min": 0.7, "max": 1.3},
    {"label": "rack damping", "paths": ["steering.rack_damping_ns_per_m"], "min": 0.5, "max": 2.5}
  ],
  "evaluations": 50,
  "seed": 1
}"#,
    )
    .unwrap();
    let start = dir.path("start.json");
    save_setup_atomic(&default, &start).unwrap();
    let fitted = dir.path("fitted.json");
    let mut args: Vec<String> = vec![
        "fit".into(),
        "--preset".into(),
        start.display().to_string(),
        "--params".into(),
        spec.display().to_string(),
        "--out".into(),
        fitted.display().to_string(),
    ];
    args.extend(measured_args);
    let out = assert_ok(&epas(&args), "fit");
    eprintln!("{out}");
    let report: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(dir.path("fitted.fit.json")).unwrap()).unwrap();
    let expected = [FRICTION, CORNERING, DAMPING];
    for (p, want) in report["params"].as_array().unwrap().iter().zip(expected) {
        let got = p["factor"].as_f64().unwrap();
        let error = got / want - 1.0;
        eprintln!(
            "{}: factor {got:.4}, true {want}, error {:+.2} %",
            p["label"],
            100.0 * error
        );
        assert!(
            error.abs() <= 0.05,
            "{}: fitted ×{got:.4}, the car has ×{want} ({:+.1} %)",
            p["label"],
            100.0 * error
        );
    }
    let start_rms = report["cost_start"].as_f64().unwrap();
    let best_rms = report["cost_best"].as_f64().unwrap();
    assert!(best_rms < 0.25 * start_rms, "{start_rms} → {best_rms}");

    // The fitted model against the true car's noise-free runs: every metric within 2 %.
    let mut args: Vec<String> = vec![
        "correlate".into(),
        "--preset".into(),
        fitted.display().to_string(),
        "--json".into(),
    ];
    args.extend(clean_args);
    let json: serde_json::Value =
        serde_json::from_str(&assert_ok(&epas(&args), "correlate fitted")).unwrap();
    let mut worst = (String::new(), 0.0_f64);
    let mut compared = 0;
    for run in json["runs"].as_array().unwrap() {
        for m in run["metrics"].as_array().unwrap() {
            if let Some(r) = m["relative"].as_f64() {
                compared += 1;
                if r.abs() > worst.1.abs() {
                    worst = (format!("{} {}", run["case"], m["id"]), r);
                }
            }
        }
    }
    eprintln!(
        "fitted vs true car: {compared} metrics, worst {} {:+.2} %, RMS {:.3} %",
        worst.0,
        100.0 * worst.1,
        100.0 * json["rms_relative"].as_f64().unwrap()
    );
    assert!(compared >= 30, "only {compared} metrics compared");
    assert!(
        worst.1.abs() <= 0.02,
        "{} differs by {:+.2} %",
        worst.0,
        100.0 * worst.1
    );
}

#[test]
fn a_bad_fit_spec_is_refused_with_its_field() {
    let dir = TempDir::new("fit", "bad-spec");
    let run = dir.path("run.csv");
    let setup = default_setup().unwrap();
    let cases: Vec<_> = expand(&setup.test_plan)
        .into_iter()
        .filter(|c| c.id == "RS-100-L")
        .collect();
    let model = Model::new(&setup, None).unwrap();
    let runs = simulate_cases(&model, &setup, &cases, &Default::default());
    fs::write(&run, runs["RS-100-L"].as_ref().unwrap().to_csv()).unwrap();
    let spec = dir.path("spec.json");
    let out_path = dir.path("out.json");
    let fit = |text: &str| {
        fs::write(&spec, text).unwrap();
        epas(&[
            "fit".as_ref(),
            "--measured".as_ref(),
            run.as_os_str(),
            "--params".as_ref(),
            spec.as_os_str(),
            "--out".as_ref(),
            out_path.as_os_str(),
        ])
    };
    let one = |path: &str, min: f64, max: f64| {
        format!(
            r#"{{"params": [{{"label": "x", "paths": ["{path}"], "min": {min}, "max": {max}}}]}}"#
        )
    };
    assert_bad_input(
        &fit(&one("steering.no_such_n", 0.5, 2.0)),
        "unknown path",
        &["spec.json", "steering.no_such_n"],
    );
    assert_bad_input(
        &fit(&one("steering.rack_damping_ns_per_m", 2.0, 0.5)),
        "reversed bounds",
        &["params[0]", "0 < min < max"],
    );
    assert_bad_input(
        &fit(&one("steering.friction.viscous_ns_per_m", 0.5, 2.0)),
        "a zero value",
        &["steering.friction.viscous_ns_per_m", "is 0"],
    );
    assert_bad_input(
        &fit(r#"{"params": [], "evaluations": 10}"#),
        "no params",
        &["params", "empty"],
    );
    assert_bad_input(
        &fit(
            r#"{"params": [{"label": "x", "paths": ["steering.rack_damping_ns_per_m"], "min": 0.5, "max": 2}], "evaluations": 3}"#,
        ),
        "too few evaluations",
        &["evaluations", "3"],
    );
    assert_bad_input(
        &fit(r#"{"params": [], "budget": 10}"#),
        "unknown field",
        &["spec.json", "budget"],
    );
    assert!(!out_path.exists(), "a refused fit wrote its preset");
}
