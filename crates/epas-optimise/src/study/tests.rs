//! Guard metrics on a 2-D toy with a known answer. The toy evaluator reads the active-damping
//! gain d and the active-return gain r and reports, per case group it was asked to run:
//!
//! | metric | group | value | target | at the start (d = r = 0.2) |
//! |---|---|---|---|---|
//! | T1 (study) | OC-100-ay3 | 1 + d | 2…3 | outside |
//! | T2 (study) | OC-100-ay3 | 1 + r | 1…2 | within, but a study metric |
//! | T3 (guard, free) | OC-100-ay3 | 10 − 4r | 5…15 | within |
//! | T9 (guard, re-checked) | RS-100 | 1 + d | 0.5…2 | within |
//! | T10 | RS-100 | 0.5 + r | 2…3 | outside: never a guard |
//! | R8 | FS-100-ay3 | refused | 0.03…0.1 | refused: never a guard |
//! | E4 (one-sided guard) | SWD-L/R | 3 | ≥ 1.83 | within |
//!
//! J over T1, T2 (middles 2.5 and 1.5) is 0 at (d, r) = (1.5, 0.5), where T9 = 2.5 is out of
//! its target. T9 ≤ 2 means d ≤ 1, so the guarded optimum is (1, 0.5) with
//! J = √(½·((2 − 2.5)/2)²) = 0.1767767.

use std::collections::BTreeMap;
use std::sync::Mutex;

use super::*;
use crate::ego::{Ego, EgoConfig, InitialDesign};
use crate::space::{apply, start_point};
use epas_core::evaluation::{MetricValue, Progress, Timing, cost_j, report_metrics};
use epas_core::metrics::realism::realism_report;
use epas_core::metrics::refusal::Refusal;
use epas_core::setup::load::default_setup;

const GUARDED_OPTIMUM_J: f64 = 0.176_776_695_296_636_9;

fn toy_setup() -> Setup {
    let mut s = default_setup().expect("embedded preset");
    s.ecu.active_damping.gain = 0.2;
    s.ecu.active_return.gain = 0.2;
    s.targets = BTreeMap::from([
        ("T1".to_string(), Target::between(2.0, 3.0, 1.0)),
        ("T2".to_string(), Target::between(1.0, 2.0, 1.0)),
        ("T3".to_string(), Target::between(5.0, 15.0, 0.0)),
        ("T9".to_string(), Target::between(0.5, 2.0, 0.0)),
        ("T10".to_string(), Target::between(2.0, 3.0, 0.0)),
        ("R8".to_string(), Target::between(0.03, 0.1, 0.0)),
        ("E4".to_string(), Target::at_least(1.83, 0.0)),
    ]);
    s
}

fn toy_params() -> Vec<ParamSpec> {
    vec![
        ParamSpec::new("ecu.active_damping.gain", "d", 0.0, 2.0, None),
        ParamSpec::new("ecu.active_return.gain", "r", 0.0, 2.0, None),
    ]
}

/// The toy evaluator; `calls` records the groups of every call (`None` = whole plan).
fn toy_evaluate(
    calls: &Mutex<Vec<Option<Vec<String>>>>,
    setup: &Setup,
    options: &EvalOptions,
) -> Result<Evaluation, EvalError> {
    if let Ok(mut c) = calls.lock() {
        c.push(options.only_groups.clone());
    }
    let d = setup.ecu.active_damping.gain;
    let r = setup.ecu.active_return.gain;
    let ran = |group: &str| {
        options
            .only_groups
            .as_ref()
            .is_none_or(|g| g.iter().any(|x| x == group))
    };
    let mut values: epas_core::evaluation::ExtractedMap = BTreeMap::new();
    if ran("OC-100-ay3") {
        values.insert("T1", Ok(MetricValue::from(1.0 + d)));
        values.insert("T2", Ok(MetricValue::from(1.0 + r)));
        values.insert("T3", Ok(MetricValue::from(10.0 - 4.0 * r)));
    }
    if ran("RS-100") {
        values.insert("T9", Ok(MetricValue::from(1.0 + d)));
        values.insert("T10", Ok(MetricValue::from(0.5 + r)));
    }
    if ran("FS-100-ay3") {
        values.insert("R8", Err(Refusal::new("toy: no coherence")));
    }
    if ran("SWD-L") && ran("SWD-R") {
        values.insert("E4", Ok(MetricValue::from(3.0)));
    }
    let metrics = report_metrics(&values, &setup.targets);
    Ok(Evaluation {
        preset: "toy".into(),
        cost: cost_j(&metrics, &setup.targets),
        realism: realism_report(&metrics),
        metrics,
        cases: Vec::new(),
        timing: Timing { wall_ms: 0.0 },
    })
}

/// The toy's three-step process: T1 and T2 over the toy parameters, the global step over a
/// parameter the toy ignores, small budgets, guard off.
fn toy_three_step() -> ThreeStepSpec {
    ThreeStepSpec {
        metrics: vec!["T1".into(), "T2".into()],
        bst: toy_params(),
        weight_param: 0,
        weight_step: 0.02,
        next: vec![ParamSpec::new(
            "ecu.active_return.fade_torque_nm",
            "fade",
            0.5,
            4.0,
            None,
        )],
        next_candidates: Vec::new(),
        next_max: 3,
        budget_single: 8,
        budget_multi: 8,
        budget_global: 4,
        options: StudyOptions {
            seed: 5,
            guard: GuardSpec { enabled: false },
            robust: None,
            batch: DEFAULT_BATCH,
        },
    }
}

/// The groups of every evaluator call (`None` = whole plan), in call order.
type Calls = Vec<Option<Vec<String>>>;

fn run_toy(guard: bool, budget: usize) -> (StudyResult, Calls) {
    run_toy_batch(guard, budget, DEFAULT_BATCH).expect("the toy study runs")
}

fn run_toy_batch(
    guard: bool,
    budget: usize,
    batch: usize,
) -> Result<(StudyResult, Calls), StudyError> {
    let calls = Mutex::new(Vec::new());
    let evaluator =
        |s: &Setup, o: &EvalOptions, _: &(dyn Fn(Progress) + Sync)| toy_evaluate(&calls, s, o);
    let spec = StudySpec::Optimisation(OptimisationSpec {
        name: "toy".into(),
        params: toy_params(),
        metrics: vec![
            MetricWeight {
                id: "T1".into(),
                weight: 1.0,
            },
            MetricWeight {
                id: "T2".into(),
                weight: 1.0,
            },
        ],
        budget,
        options: StudyOptions {
            seed: 3,
            guard: GuardSpec { enabled: guard },
            robust: None,
            batch,
        },
    });
    let result = run_study_with(
        &evaluator,
        &toy_setup(),
        &spec,
        &EvalOptions::default(),
        &|_| {},
    )?;
    Ok((result, calls.into_inner().unwrap_or_default()))
}

/// T9 of a tuned setup, on the whole toy plan.
fn tuned_t9(result: &StudyResult) -> f64 {
    let calls = Mutex::new(Vec::new());
    let e = toy_evaluate(&calls, &result.tuned, &EvalOptions::default()).expect("evaluates");
    e.metrics
        .iter()
        .find(|m| m.id == "T9")
        .and_then(|m| m.value)
        .expect("T9")
}

fn guard_feasible(x: &[f64]) -> bool {
    let (d, r) = (x[0], x[1]);
    1.0 + d <= 2.0 && 10.0 - 4.0 * r >= 5.0
}

#[test]
fn the_guard_set_is_what_was_within_at_the_start_minus_the_study_metrics() {
    let (result, calls) = run_toy(true, 8);
    let g = &result.guard;
    assert!(g.enabled);
    let ids: Vec<&str> = g.metrics.iter().map(|m| m.id.as_str()).collect();
    assert_eq!(ids, ["T3", "T9", "E4"]);
    // T10 was outside and R8 refused at the start; T1, T2 are the study's own metrics.
    assert_eq!(g.outside_at_start, ["T10", "R8"]);
    let e4 = &g.metrics[2];
    assert_eq!(
        (e4.start_value, e4.target_min, e4.target_max),
        (3.0, Some(1.83), None)
    );
    let t3 = &g.metrics[0];
    assert!((t3.start_value - 9.2).abs() < 1e-12);
    // The guard set comes from one evaluation of the whole plan, the first call.
    assert_eq!(calls[0], None);
    assert_eq!(calls.iter().filter(|c| c.is_none()).count(), 1);
    let json = serde_json::to_value(&result).expect("serialises");
    assert_eq!(
        json["guard"]["metrics"][2]["target_max"],
        serde_json::Value::Null
    );
    assert!(json["history"][0]["guard_lost"].is_array());
}

#[test]
fn the_guard_keeps_the_guard_metric_in_range_and_the_best_is_the_best_feasible() {
    let (result, calls) = run_toy(true, 30);
    let step = &result.steps[0];
    let best = step.best_cost.expect("a feasible best");
    // The tuned point keeps T9 within 0.5…2, so it cannot beat the guarded optimum …
    let t9 = tuned_t9(&result);
    assert!(t9 <= 2.0, "T9 = {t9}");
    assert!(best >= GUARDED_OPTIMUM_J - 1e-12, "J = {best}");
    // … but gets close to it in 30 evaluations: d near the guard's edge d = 1, r near 0.5.
    assert!(best < 0.21, "J = {best}, x = {:?}", step.best_x);
    assert!(
        step.best_x[0] > 0.9 && step.best_x[0] <= 1.0,
        "{:?}",
        step.best_x
    );
    // The best is the lowest J of every guard-feasible point evaluated (the feasible ones are
    // told J itself), and no point that lost a guard is ever the best.
    let best_feasible = result
        .history
        .iter()
        .filter(|h| guard_feasible(&h.x))
        .filter_map(|h| h.cost)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(best, best_feasible);
    let rejected: Vec<&IterationRecord> = result
        .history
        .iter()
        .filter(|h| !h.guard_lost.is_empty())
        .collect();
    assert!(!rejected.is_empty(), "the optimum pulls EGO past the guard");
    assert_eq!(step.guard_rejected, rejected.len());
    assert_eq!(result.guard.rejected, rejected.len());
    for h in &rejected {
        assert!(!guard_feasible(&h.x), "{h:?}");
        // Told cost = J + Σ e over the guards seen lost: e = (5 − (10 − 4r))/(15 − 5) for the
        // free T3; only when T3 holds is T9 re-checked, e = (1 + d − 2)/(2 − 0.5).
        let (d, r) = (h.x[0], h.x[1]);
        let e9 = ((1.0 + d - 2.0) / 1.5).max(0.0);
        let e3 = ((5.0 - (10.0 - 4.0 * r)) / 10.0).max(0.0);
        let (expected_lost, expected_penalty) = if h.guard_checked {
            (vec!["T9".to_string()], e9)
        } else {
            (vec!["T3".to_string()], e3)
        };
        assert_eq!(h.guard_lost, expected_lost, "{h:?}");
        assert!((h.guard_penalty - expected_penalty).abs() < 1e-12, "{h:?}");
        let j = (0.5 * (((d - 1.5) / (1.0 + d)).powi(2) + ((r - 0.5) / (1.0 + r)).powi(2))).sqrt();
        let cost = h.cost.expect("told a cost");
        assert!((cost - (j + h.guard_penalty)).abs() < 1e-12, "{h:?}");
        assert!(cost != best);
    }
    // Extra evaluations: the start on the whole plan, then one re-check per would-be best, on
    // the groups of T9 and E4 that the study's own OC-100-ay3 does not cover.
    let checked = result.history.iter().filter(|h| h.guard_checked).count();
    assert!(checked >= 1);
    assert_eq!(result.guard.evaluations, 1 + checked);
    assert_eq!(result.evaluations, 30 + 1 + checked);
    assert_eq!(calls.len(), result.evaluations);
    let rechecks: Vec<&Option<Vec<String>>> = calls
        .iter()
        .filter(|c| {
            c.as_ref()
                .is_some_and(|g| g.contains(&"RS-100".to_string()))
        })
        .collect();
    assert_eq!(rechecks.len(), checked);
    for c in rechecks {
        assert_eq!(
            c.as_deref(),
            Some(&["RS-100".to_string(), "SWD-L".into(), "SWD-R".into()][..])
        );
    }
    // The start point (the setup itself) is feasible by construction: never re-checked.
    assert!(!result.history[0].guard_checked);
}

#[test]
fn without_the_guard_the_optimum_pushes_the_guard_metric_out() {
    let (result, calls) = run_toy(false, 30);
    assert!(!result.guard.enabled);
    assert!(result.guard.metrics.is_empty() && result.guard.evaluations == 0);
    assert!(
        calls.iter().all(|c| c.is_some()),
        "no whole-plan evaluation"
    );
    assert_eq!(result.evaluations, 30);
    let t9 = tuned_t9(&result);
    assert!(t9 > 2.0, "T9 = {t9}: the unguarded optimum is at d = 1.5");
    let best = result.steps[0].best_cost.expect("a best");
    assert!(best < GUARDED_OPTIMUM_J, "J = {best}");
    assert!(result.history.iter().all(|h| h.guard_lost.is_empty()));
}

#[test]
fn the_guard_holds_in_every_step_of_the_three_step_process() {
    let calls = Mutex::new(Vec::new());
    let evaluator =
        |s: &Setup, o: &EvalOptions, _: &(dyn Fn(Progress) + Sync)| toy_evaluate(&calls, s, o);
    // The toy ignores the global step's parameter: it only re-tells the multi optimum.
    let spec = StudySpec::ThreeStep(ThreeStepSpec {
        budget_single: 14,
        budget_multi: 14,
        options: StudyOptions {
            guard: GuardSpec::default(),
            ..toy_three_step().options
        },
        ..toy_three_step()
    });
    let result = run_study_with(
        &evaluator,
        &toy_setup(),
        &spec,
        &EvalOptions::default(),
        &|_| {},
    )
    .expect("runs");
    let ids: Vec<&str> = result.guard.metrics.iter().map(|m| m.id.as_str()).collect();
    assert_eq!(ids, ["T3", "T9", "E4"]);
    // T1 alone wants d = 1.5: its single step stops at the guard's edge. (The global step
    // moves only the fade torque.)
    for step in &result.steps[..3] {
        assert!(
            guard_feasible(&step.best_x),
            "{}: {:?}",
            step.step,
            step.best_x
        );
    }
    assert!(tuned_t9(&result) <= 2.0);
    assert!(
        result
            .history
            .iter()
            .any(|h| h.step == "single T1" && h.guard_lost == ["T9"]),
        "the single T1 step runs into the guard"
    );
    // Eq. 7 differences are not guarded: 3 plain evaluations per metric, none re-checked.
    let checked = result.history.iter().filter(|h| h.guard_checked).count();
    let budgets = 2 * 14 + 14 + 4;
    assert_eq!(result.evaluations, budgets + 2 * 3 + 1 + checked);
}

#[test]
fn study_files_without_a_guard_key_are_guarded() {
    let text = r#"{"kind": "optimisation", "params": [], "metrics": [], "budget": 10}"#;
    let spec: StudySpec = serde_json::from_str(text).expect("parses");
    let StudySpec::Optimisation(o) = spec else {
        panic!("an optimisation");
    };
    assert!(o.options.guard.enabled);
    let off = r#"{"kind": "optimisation", "params": [], "metrics": [], "budget": 10,
        "guard": {"enabled": false}}"#;
    let spec: StudySpec = serde_json::from_str(off).expect("parses");
    assert!(matches!(spec, StudySpec::Optimisation(o) if !o.options.guard.enabled));
    let typo = r#"{"kind": "optimisation", "params": [], "metrics": [], "budget": 10,
        "guard": {"enable": false}}"#;
    assert!(serde_json::from_str::<StudySpec>(typo).is_err());
    assert!(ThreeStepSpec::paper().options.guard.enabled);
}

/// The options every study shares are keys of the study itself in its file, read and written
/// there as when each spec had its own; unknown keys are refused with the whole list of keys.
#[test]
fn study_options_are_keys_of_the_study_file() {
    let text = r#"{"kind":"optimisation","name":"n","params":[],"metrics":[],"budget":4,"seed":3,"guard":{"enabled":false},"batch":2}"#;
    let spec: StudySpec = serde_json::from_str(text).expect("parses");
    let expected = StudyOptions {
        seed: 3,
        guard: GuardSpec { enabled: false },
        robust: None,
        batch: 2,
    };
    assert_eq!(spec.options(), &expected);
    assert_eq!(serde_json::to_string(&spec).expect("writes"), text);
    let paper =
        serde_json::to_string(&StudySpec::ThreeStep(ThreeStepSpec::paper())).expect("writes");
    assert!(
        paper.ends_with(r#""budget_global":30,"seed":1,"guard":{"enabled":true},"batch":1}"#),
        "{paper}"
    );

    let unknown = r#"{"kind": "three_step", "metrics": [], "bst": [], "weight_param": 0,
        "weight_step": 0.02, "budget_single": 1, "budget_multi": 1, "budget_global": 1, "sede": 1}"#;
    let err = serde_json::from_str::<StudySpec>(unknown).expect_err("unknown key");
    assert_eq!(
        err.to_string(),
        "unknown field `sede`, expected one of `metrics`, `bst`, `weight_param`, `weight_step`, \
         `next`, `next_candidates`, `next_max`, `budget_single`, `budget_multi`, `budget_global`, \
         `seed`, `guard`, `robust`, `batch`"
    );
    let err = serde_json::from_str::<StudySpec>(r#"["optimisation"]"#).expect_err("too short");
    assert_eq!(
        err.to_string(),
        "invalid length 1, expected struct OptimisationSpec with 8 elements"
    );
}

#[test]
fn a_bad_batch_is_an_error_naming_the_field_value_and_range() {
    for batch in [0, 9, 1000] {
        let err = run_toy_batch(true, 8, batch)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(
            err.contains(&format!("batch = {batch}")) && err.contains("1–8"),
            "{err}"
        );
    }
    let text = r#"{"kind": "optimisation", "params": [], "metrics": [], "budget": 10}"#;
    let spec: StudySpec = serde_json::from_str(text).expect("parses");
    assert!(matches!(spec, StudySpec::Optimisation(o) if o.options.batch == DEFAULT_BATCH));
    let negative = r#"{"kind": "optimisation", "params": [], "metrics": [], "budget": 10,
        "batch": -1}"#;
    assert!(serde_json::from_str::<StudySpec>(negative).is_err());
    assert_eq!(ThreeStepSpec::paper().options.batch, DEFAULT_BATCH);
}

#[test]
fn batches_of_one_and_two_both_find_the_guarded_optimum_and_record_their_rounds() {
    for batch in [1, 2, 3] {
        let (result, calls) = run_toy_batch(true, 30, batch).expect("runs");
        let step = &result.steps[0];
        let best = step.best_cost.expect("a feasible best");
        assert!(
            best >= GUARDED_OPTIMUM_J - 1e-12,
            "batch {batch}: J = {best}"
        );
        assert!(
            best < 0.21,
            "batch {batch}: J = {best}, x = {:?}",
            step.best_x
        );
        assert_eq!(result.history.len(), 30);
        // The initial design (2·2 + 1 points) is one round, then rounds of `batch`.
        let design = 2 * toy_params().len() + 1;
        for (i, h) in result.history.iter().enumerate() {
            let round = if i < design {
                0
            } else {
                1 + (i - design) / batch
            };
            assert_eq!((h.iteration, h.round), (i, round), "batch {batch}");
        }
        // Every candidate and re-check was one evaluator call, counted once.
        assert_eq!(calls.len(), result.evaluations);
    }
}

#[test]
fn a_one_sided_target_cannot_be_a_study_metric() {
    let mut setup = toy_setup();
    setup.targets.insert("T1".into(), Target::at_most(3.0, 0.0));
    let calls = Mutex::new(Vec::new());
    let evaluator =
        |s: &Setup, o: &EvalOptions, _: &(dyn Fn(Progress) + Sync)| toy_evaluate(&calls, s, o);
    let spec = StudySpec::Optimisation(OptimisationSpec {
        name: String::new(),
        params: toy_params(),
        metrics: vec![MetricWeight {
            id: "T1".into(),
            weight: 1.0,
        }],
        budget: 5,
        options: StudyOptions {
            seed: 1,
            guard: GuardSpec { enabled: false },
            robust: None,
            batch: DEFAULT_BATCH,
        },
    });
    let err = run_study_with(&evaluator, &setup, &spec, &EvalOptions::default(), &|_| {})
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(err.contains("T1's target is one-sided"), "{err}");
}

#[test]
fn a_step_without_a_feasible_point_keeps_the_setup() {
    // The box d ∈ [1.2, 2] lies wholly beyond the T9 guard (d ≤ 1); the setup's d = 0.2 is
    // outside the box, so even the start point (clamped to 1.2) loses the guard.
    let calls = Mutex::new(Vec::new());
    let evaluator =
        |s: &Setup, o: &EvalOptions, _: &(dyn Fn(Progress) + Sync)| toy_evaluate(&calls, s, o);
    let spec = StudySpec::Optimisation(OptimisationSpec {
        name: "infeasible box".into(),
        params: vec![ParamSpec::new(
            "ecu.active_damping.gain",
            "d",
            1.2,
            2.0,
            None,
        )],
        metrics: vec![MetricWeight {
            id: "T1".into(),
            weight: 1.0,
        }],
        budget: 6,
        options: StudyOptions {
            seed: 2,
            guard: GuardSpec::default(),
            robust: None,
            batch: DEFAULT_BATCH,
        },
    });
    let setup = toy_setup();
    let result =
        run_study_with(&evaluator, &setup, &spec, &EvalOptions::default(), &|_| {}).expect("runs");
    assert!(result.history.iter().all(|h| h.guard_lost == ["T9"]));
    assert_eq!(result.steps[0].guard_rejected, 6);
    assert_eq!(result.steps[0].best_cost, None);
    assert_eq!(result.steps[0].best_x, vec![0.2]);
    assert_eq!(result.tuned, setup);
}

#[test]
fn a_cancellation_during_the_eq7_weights_stops_the_study_instead_of_failing_it() {
    // The evaluator reports a cancellation once both single steps are done, i.e. during the
    // eq. 7 differences. Once those turned it into "the metric was refused", an error.
    let calls = Mutex::new(Vec::new());
    let singles_done = std::sync::atomic::AtomicBool::new(false);
    let evaluator = |s: &Setup, o: &EvalOptions, _: &(dyn Fn(Progress) + Sync)| {
        if singles_done.load(std::sync::atomic::Ordering::SeqCst) {
            return Err(EvalError::Cancelled);
        }
        toy_evaluate(&calls, s, o)
    };
    let on_event = |event: StudyEvent| {
        if let StudyEvent::StepFinished { step, .. } = event
            && step == "single T2"
        {
            singles_done.store(true, std::sync::atomic::Ordering::SeqCst);
        }
    };
    let spec = StudySpec::ThreeStep(toy_three_step());
    let result = run_study_with(
        &evaluator,
        &toy_setup(),
        &spec,
        &EvalOptions::default(),
        &on_event,
    )
    .expect("a cancelled study is a stopped result, not an error");
    assert!(result.stopped);
    let steps: Vec<&str> = result.steps.iter().map(|s| s.step.as_str()).collect();
    assert_eq!(steps, ["single T1", "single T2"]);
    assert!(result.weights.is_empty());
}

/// A cancel during the initial design's round keeps the design points that finished before it:
/// they are told and reported, and the best of them is the step's result, as when each point
/// was its own round. One thread, so the evaluations run in index order.
#[test]
fn a_cancel_inside_the_design_round_keeps_the_points_that_finished() {
    let calls = Mutex::new(Vec::new());
    let evaluator = |s: &Setup, o: &EvalOptions, _: &(dyn Fn(Progress) + Sync)| {
        let n = calls.lock().map(|c| c.len()).unwrap_or(0);
        if n == 3 {
            o.cancel.cancel();
        }
        if o.cancel.is_cancelled() {
            return Err(EvalError::Cancelled);
        }
        toy_evaluate(&calls, s, o)
    };
    let spec = StudySpec::Optimisation(OptimisationSpec {
        name: "toy".into(),
        params: toy_params(),
        metrics: vec![MetricWeight {
            id: "T1".into(),
            weight: 1.0,
        }],
        budget: 20,
        options: StudyOptions {
            seed: 3,
            guard: GuardSpec { enabled: false },
            robust: None,
            batch: 1,
        },
    });
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    let result = pool
        .install(|| {
            run_study_with(
                &evaluator,
                &toy_setup(),
                &spec,
                &EvalOptions::default(),
                &|_| {},
            )
        })
        .expect("a cancelled study still returns its result");
    assert!(result.stopped);
    // The design has 2·2 + 1 points; the 4th evaluation was cut short.
    assert_eq!(result.history.len(), 3, "{:?}", result.history);
    assert!(
        result
            .history
            .iter()
            .all(|h| h.round == 0 && h.cost.is_some())
    );
    let best = result.steps[0]
        .best_cost
        .expect("the best of the finished points");
    let lowest = result
        .history
        .iter()
        .filter_map(|h| h.cost)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(best, lowest);
    assert_ne!(
        result.tuned,
        toy_setup(),
        "the step moved to its best point"
    );
}

/// A study at batch 1 (its initial design now one round, evaluated side by side) tells EGO
/// exactly what a plain ask/evaluate/tell loop does: the same points and costs, bit for bit.
#[test]
fn a_batch_one_study_is_the_plain_ask_and_tell_loop() {
    let (budget, metrics) = (12, ["T1", "T2"]);
    let weights: Vec<MetricWeight> = metrics
        .iter()
        .map(|id| MetricWeight {
            id: (*id).into(),
            weight: 1.0,
        })
        .collect();
    let (result, _) = run_toy_batch(false, budget, 1).expect("runs");

    let setup = toy_setup();
    let params = toy_params();
    let mut config = EgoConfig::new(params.iter().map(|p| (p.min, p.max)).collect(), 3);
    config.initial_design = InitialDesign::StartPlusLhs {
        start: Some(start_point(&setup, &params).expect("start")),
        n: 2 * params.len() + 1,
    };
    config.max_evaluations = Some(budget);
    config.auto_transform = false;
    let mut ego = Ego::new(config).expect("config");
    let calls = Mutex::new(Vec::new());
    let mut plain = Vec::new();
    for _ in 0..budget {
        let x = ego.ask().expect("a point").x;
        let candidate = apply(&setup, &params, &x).expect("in the box");
        let groups: Vec<String> = metrics.iter().map(|m| (*m).to_owned()).collect();
        let options = EvalOptions {
            only_groups: Some(groups_for_metrics(&groups)),
            ..EvalOptions::default()
        };
        let eval = toy_evaluate(&calls, &candidate, &options).expect("evaluates");
        let cost = weighted_cost(&eval, &setup, &weights).expect("a cost");
        ego.tell(&x, cost).expect("told");
        plain.push((x, cost));
    }
    let bits = |x: &[f64], c: f64| {
        (
            x.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            c.to_bits(),
        )
    };
    let study: Vec<_> = result
        .history
        .iter()
        .map(|h| bits(&h.x, h.cost.expect("a cost")))
        .collect();
    let plain: Vec<_> = plain.iter().map(|(x, c)| bits(x, *c)).collect();
    assert_eq!(study, plain);
}

#[test]
fn the_global_step_chooses_by_effect_and_never_takes_a_candidate_that_failed() {
    // The toy with friction compensation moving T1 (through the damping it adds to) and an
    // inertia-compensation gain of 2 that the evaluation refuses.
    let calls = Mutex::new(Vec::new());
    let evaluator = |s: &Setup, o: &EvalOptions, _: &(dyn Fn(Progress) + Sync)| {
        if s.ecu.inertia_compensation.gain >= 2.0 {
            return Err(EvalError::Plan(
                "toy: inertia compensation ×2 diverges".into(),
            ));
        }
        let mut shifted = s.clone();
        shifted.ecu.active_damping.gain += 0.5 * (s.ecu.friction_compensation.gain - 1.0);
        toy_evaluate(&calls, &shifted, o)
    };
    let candidates = vec![
        ParamSpec::new("ecu.friction_compensation.gain", "fc", 0.0, 2.0, None),
        ParamSpec::new("ecu.inertia_compensation.gain", "ic", 0.0, 2.0, None),
        ParamSpec::new("ecu.active_return.fade_torque_nm", "fade", 0.5, 4.0, None),
    ];
    let spec = StudySpec::ThreeStep(ThreeStepSpec {
        next: Vec::new(),
        next_candidates: candidates,
        ..toy_three_step()
    });
    let result = run_study_with(
        &evaluator,
        &toy_setup(),
        &spec,
        &EvalOptions::default(),
        &|_| {},
    )
    .expect("one failed candidate does not fail the study");
    let choice = result.global_choice.expect("the choice is recorded");
    let row = |label: &str| {
        choice
            .rows
            .iter()
            .find(|r| r.param.label == label)
            .expect("every candidate has a row")
    };
    let ic = row("ic");
    assert!(!ic.chosen && ic.score == 0.0, "{ic:?}");
    assert!(
        ic.failure.as_deref().is_some_and(
            |f| f.contains("ecu.inertia_compensation.gain = 2") && f.contains("diverges")
        ),
        "{ic:?}"
    );
    // The fade torque moves nothing: effect 0, not chosen; friction compensation moves T1 by
    // ±0.5 over its box, one band width when T1 is scored.
    let fade = row("fade");
    assert!(
        !fade.chosen && fade.score == 0.0 && fade.failure.is_none(),
        "{fade:?}"
    );
    let fc = row("fc");
    assert!(fc.chosen && fc.failure.is_none(), "{fc:?}");
    if choice.metrics.iter().any(|m| m == "T1") {
        // (the multi optimum's damping plus ±0.5: equal to 1 within rounding)
        assert!((fc.score - 1.0).abs() < 1e-12, "{fc:?}");
    }
    let global = result.steps.last().expect("a global step");
    assert_eq!(global.step, "global");
    let paths: Vec<&str> = global.params.iter().map(|p| p.path.as_str()).collect();
    assert_eq!(paths, ["ecu.friction_compensation.gain"]);
    // The budgets (two single steps, multi, global), eq. 7's 3 points per metric and two
    // evaluations per candidate, all counted.
    assert_eq!(result.history.len(), 2 * 8 + 8 + 4);
    assert_eq!(result.evaluations, result.history.len() + 3 * 2 + 2 * 3);
}
