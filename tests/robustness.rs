//! `epas-tuner robustness` (issue 13 item 2) through the real binary: a seed gives the same
//! report on 1 and 2 threads, the report's spreads are those of its own variants, each variant
//! equals a single evaluation of its setup, and bad specs are exit 2 naming the field.

use std::fs;

use epas_tuner::evaluation::{EvalOptions, evaluate};
use epas_tuner::optimise::robustness::{RobustnessSpec, quantile};
use epas_tuner::setup::load::load_setup;
use serde_json::Value;

#[path = "common/bin.rs"]
mod bin;
use bin::{TempDir, assert_bad_input, assert_ok, epas};
#[path = "common/small_plan.rs"]
mod small_plan;
use small_plan::write_small_preset;

const SPEC: &str = r#"{
  "params": [
    {"label": "rack friction", "paths": ["steering.friction.coulomb_n", "steering.friction.static_n"],
     "distribution": "normal", "factor": true, "mean": 1.0, "sd": 0.1, "min": 0.8, "max": 1.2},
    {"paths": ["vehicle.mass_kg"], "distribution": "uniform", "min": 1750, "max": 2050}
  ],
  "samples": 12,
  "seed": 5
}"#;

fn run(dir: &TempDir, threads: &str, out: &str) -> Value {
    let (preset, spec, out) = (dir.path("small.json"), dir.path("spec.json"), dir.path(out));
    let args = [
        "--quiet",
        "robustness",
        "--preset",
        preset.to_str().unwrap(),
        "--spec",
        spec.to_str().unwrap(),
        "--threads",
        threads,
        "--out",
        out.to_str().unwrap(),
    ];
    let table = assert_ok(&epas(&args), "robustness");
    assert!(
        table.contains("12 variants (seed 5) of: rack friction, vehicle.mass_kg"),
        "{table}"
    );
    assert!(
        table.contains("cost J over the variants: median"),
        "{table}"
    );
    serde_json::from_str(&fs::read_to_string(&out).unwrap()).unwrap()
}

#[test]
fn a_seed_gives_the_same_report_on_any_thread_count_and_the_spreads_are_its_variants() {
    let dir = TempDir::new("robustness", "seed");
    let preset = write_small_preset(&dir);
    fs::write(dir.path("spec.json"), SPEC).unwrap();
    let one = run(&dir, "1", "one.json");
    let two = run(&dir, "2", "two.json");
    assert_eq!(one, two, "1 and 2 threads");
    assert_eq!(one["samples"], 12);
    assert_eq!(one["failed"], 0);

    // The report's T9 spread is the spread of its variants' T9 values.
    let variants = one["variants"].as_array().unwrap();
    assert_eq!(variants.len(), 12);
    let t9_index = epas_tuner::metrics::catalogue::CATALOGUE
        .iter()
        .position(|d| d.id == "T9")
        .unwrap();
    let mut t9: Vec<f64> = variants
        .iter()
        .map(|v| {
            v["metrics"][t9_index]
                .as_f64()
                .expect("T9 of every variant")
        })
        .collect();
    t9.sort_by(f64::total_cmp);
    let row = one["metrics"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["id"] == "T9")
        .unwrap();
    assert_eq!(row["min"].as_f64(), Some(t9[0]));
    assert_eq!(row["max"].as_f64(), Some(t9[11]));
    assert_eq!(row["p95"].as_f64(), quantile(&t9, 0.95));
    assert!(t9[11] > t9[0], "the variants differ: {t9:?}");
    // T9's target is 3–4 deg (at T* = 1.5 N·m); the default car's 2.92 deg sits just below it,
    // so the share is that of the variants that reach it.
    let within = t9.iter().filter(|v| (3.0..=4.0).contains(*v)).count();
    assert_eq!(row["within_share"].as_f64(), Some(within as f64 / 12.0));

    // A variant is the single evaluation of its setup, bit for bit.
    let setup = load_setup(&preset).unwrap();
    let spec: RobustnessSpec = serde_json::from_str(SPEC).unwrap();
    let samples = spec.samples();
    for k in [0, 7] {
        let sample: Vec<f64> = variants[k]["sample"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(sample, samples[k]);
        let eval = evaluate(
            &spec.variant(&setup, &sample).unwrap(),
            &EvalOptions::default(),
            &|_| {},
        )
        .unwrap();
        assert_eq!(variants[k]["cost"].as_f64(), eval.cost, "variant {k}");
        let t9_single = eval.metrics.iter().find(|m| m.id == "T9").unwrap().value;
        assert_eq!(variants[k]["metrics"][t9_index].as_f64(), t9_single);
    }

    // Another seed, other variants.
    let other = assert_ok(
        &epas(&[
            "--quiet",
            "robustness",
            "--preset",
            preset.to_str().unwrap(),
            "--spec",
            dir.path("spec.json").to_str().unwrap(),
            "--seed",
            "6",
            "--samples",
            "3",
            "--json",
        ]),
        "seed 6",
    );
    let other: Value = serde_json::from_str(&other).unwrap();
    assert_eq!(other["samples"], 3);
    assert_ne!(other["variants"][0]["sample"], one["variants"][0]["sample"]);
}

#[test]
fn bad_robustness_specs_are_exit_2_naming_the_field() {
    let dir = TempDir::new("robustness", "bad");
    let cases = [
        (
            SPEC.replace("\"sd\": 0.1", "\"sd\": -0.1"),
            "params[0]: mean = 1, sd = -0.1",
        ),
        (
            SPEC.replace("vehicle.mass_kg", "vehicle.mass_g"),
            "params[1].paths",
        ),
        (
            SPEC.replace("\"samples\": 12", "\"samples\": 0"),
            "samples = 0: expected 1 ≤ value ≤ 1000000",
        ),
        (
            SPEC.replace("\"seed\": 5", "\"seed\": 5, \"extra\": 1"),
            "unknown field `extra`",
        ),
        (
            SPEC.replace("\"min\": 1750", "\"min\": 2100"),
            "params[1]: min = 2100, max = 2050",
        ),
    ];
    for (k, (spec, fragment)) in cases.iter().enumerate() {
        let path = dir.path(&format!("spec{k}.json"));
        fs::write(&path, spec).unwrap();
        assert_bad_input(
            &epas(&["robustness", "--spec", path.to_str().unwrap()]),
            fragment,
            &[&format!("spec{k}.json"), fragment],
        );
    }
    assert_bad_input(
        &epas(&["robustness", "--samples", "0"]),
        "--samples 0",
        &["samples = 0"],
    );
    assert_bad_input(
        &epas(&["robustness", "--threads", "999"]),
        "--threads 999",
        &["--threads 999"],
    );
}

/// Robust tuning (`"robust"` in a study): each candidate's cost is the p95 of J over the
/// variants, recomputed here from single evaluations of each variant, bit for bit; the nominal
/// car's J is a different number; every variant is counted as an evaluation.
#[test]
fn a_robust_study_tells_ego_the_p95_of_j_over_its_variants() {
    use epas_tuner::optimise::space::{ParamSpec, apply};
    use epas_tuner::optimise::study::{StudySpec, run_study, weighted_cost};
    use epas_tuner::setup::load::parse_setup;

    let setup = parse_setup(&small_plan::small_preset_json().to_string(), "small").unwrap();
    let study: StudySpec = serde_json::from_str(
        r#"{"kind": "optimisation", "name": "robust", "budget": 4, "seed": 3,
            "params": [{"path": "ecu.active_damping.gain", "label": "damping", "min": 0.5, "max": 3.0}],
            "metrics": [{"id": "T1"}],
            "guard": {"enabled": false},
            "robust": {"quantile": 0.95, "variants": {"samples": 3, "seed": 2, "params": [
                {"label": "rack friction", "paths": ["steering.friction.coulomb_n", "steering.friction.static_n"],
                 "distribution": "normal", "factor": true, "mean": 1.0, "sd": 0.1, "min": 0.8, "max": 1.2}]}}}"#,
    )
    .expect("the study reads");
    let StudySpec::Optimisation(spec) = &study else {
        panic!("an optimisation")
    };
    let robust = spec.options.robust.as_ref().expect("robust");
    let result = run_study(&setup, &study, &EvalOptions::default(), &|_| {}).expect("runs");
    assert_eq!(
        result.evaluations,
        4 * (1 + 3),
        "each candidate: nominal + 3 variants"
    );

    let first = &result.history[0];
    let params = vec![ParamSpec::new(
        "ecu.active_damping.gain",
        "damping",
        0.5,
        3.0,
        None,
    )];
    let candidate = apply(&setup, &params, &first.x).unwrap();
    let mut js: Vec<f64> = robust
        .variants
        .samples()
        .iter()
        .map(|s| {
            let v = robust.variants.variant(&candidate, s).unwrap();
            let options = EvalOptions {
                only_groups: Some(vec!["OC-100-ay3".to_owned()]),
                ..EvalOptions::default()
            };
            let e = evaluate(&v, &options, &|_| {}).unwrap();
            weighted_cost(&e, &setup, &spec.metrics).unwrap()
        })
        .collect();
    js.sort_by(f64::total_cmp);
    assert!(js[0] < js[2], "the variants differ: {js:?}");
    assert_eq!(first.cost, quantile(&js, 0.95), "p95 of {js:?}");
    let nominal = evaluate(&candidate, &EvalOptions::default(), &|_| {}).unwrap();
    let j_nominal = weighted_cost(&nominal, &setup, &spec.metrics).unwrap();
    assert_ne!(first.cost, Some(j_nominal));

    // A bad robust spec is an error naming the field.
    let mut bad = study.clone();
    if let StudySpec::Optimisation(o) = &mut bad {
        o.options.robust.as_mut().unwrap().quantile = 1.5;
    }
    let e = run_study(&setup, &bad, &EvalOptions::default(), &|_| {}).unwrap_err();
    assert!(e.to_string().contains("robust.quantile = 1.5"), "{e}");
}
