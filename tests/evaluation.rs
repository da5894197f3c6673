//! `evaluate()` through the library API, as the CLI, the GUI and the optimiser call it: the
//! default car's full plan, progress, thread-count determinism, the quick groups, the seed
//! paper's Figure 12 sensitivity pattern, and setups that must fail cleanly.
//!
//! The expensive evaluations run once and are shared between tests (`OnceLock`).

use std::collections::BTreeSet;
use std::sync::{Mutex, OnceLock};

use epas_tuner::evaluation::{
    Channels, EvalOptions, Evaluation, MetricResult, Progress, QUICK_GROUPS, evaluate,
};
use epas_tuner::metrics::catalogue::CATALOGUE;
use epas_tuner::setup::{Setup, default_setup, get_param, set_param};
use epas_tuner::sim::engine::CHANNELS;
use epas_tuner::sim::{Trace, ch};

#[path = "common/metric_ids.rs"]
mod metric_ids;
use metric_ids::{METRIC_IDS, WEAVE_METRICS};

/// Metrics read from the nominal ramps RS-100-L/R.
const RAMP_METRICS: [&str; 6] = ["T9", "T10", "T11", "S1", "S2", "S3"];
/// Metrics read from the nominal sweep FS-100-ay3.
const SWEEP_METRICS: [&str; 7] = ["T12", "R8", "R9", "R10", "R11", "S4", "S5"];

const NO_PROGRESS: &(dyn Fn(Progress) + Sync) = &|_| {};

fn default_car() -> Setup {
    default_setup().expect("the embedded default preset loads")
}

fn only(groups: &[&str]) -> EvalOptions {
    EvalOptions {
        only_groups: Some(groups.iter().map(|g| g.to_string()).collect()),
        ..EvalOptions::default()
    }
}

fn run(setup: &Setup, options: &EvalOptions) -> Evaluation {
    evaluate(setup, options, NO_PROGRESS).expect("the evaluation produces a result")
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a rayon pool")
        .install(f)
}

fn metric<'a>(eval: &'a Evaluation, id: &str) -> &'a MetricResult {
    eval.metrics
        .iter()
        .find(|m| m.id == id)
        .unwrap_or_else(|| panic!("metric {id} missing"))
}

fn value(eval: &Evaluation, id: &str) -> f64 {
    let m = metric(eval, id);
    m.value
        .unwrap_or_else(|| panic!("metric {id} refused: {:?}", m.refused))
}

fn refusal<'a>(eval: &'a Evaluation, id: &str) -> &'a str {
    let m = metric(eval, id);
    assert!(m.value.is_none(), "{id} has value {:?}", m.value);
    m.refused
        .as_deref()
        .unwrap_or_else(|| panic!("metric {id} has neither value nor refusal"))
}

/// Every metric has exactly one of value/refused, and no value is NaN or infinite.
fn assert_well_formed(eval: &Evaluation) {
    let ids: Vec<&str> = eval.metrics.iter().map(|m| m.id.as_str()).collect();
    assert_eq!(ids, METRIC_IDS, "metric ids and their order");
    for m in &eval.metrics {
        assert!(
            m.value.is_some() != m.refused.is_some(),
            "{}: value {:?}, refused {:?}",
            m.id,
            m.value,
            m.refused
        );
        if let Some(v) = m.value {
            assert!(v.is_finite(), "{} = {v}", m.id);
        }
        if let Some(r) = &m.refused {
            assert!(!r.trim().is_empty(), "{} refused without a reason", m.id);
            assert!(
                m.within.is_none(),
                "{}: refused but within = {:?}",
                m.id,
                m.within
            );
        }
    }
    if let Some(j) = eval.cost {
        assert!(j.is_finite() && j >= 0.0, "cost {j}");
    }
}

/// Default car, whole plan, in a pool of 2 threads, with every progress event recorded.
fn full() -> &'static (Evaluation, Vec<Progress>) {
    static FULL: OnceLock<(Evaluation, Vec<Progress>)> = OnceLock::new();
    FULL.get_or_init(|| {
        let events = Mutex::new(Vec::new());
        let on_progress = |p: Progress| events.lock().unwrap().push(p);
        let eval = in_pool(2, || {
            evaluate(&default_car(), &EvalOptions::default(), &on_progress)
        })
        .expect("the default car evaluates");
        (eval, events.into_inner().unwrap())
    })
}

/// Default car, quick groups only (RS-100 and OC-100-ay3), ECU BST gain 1 (as in the preset).
fn quick() -> &'static Evaluation {
    static QUICK: OnceLock<Evaluation> = OnceLock::new();
    QUICK.get_or_init(|| {
        let options = EvalOptions {
            only_groups: Some(QUICK_GROUPS.iter().map(|g| g.to_string()).collect()),
            ..EvalOptions::default()
        };
        run(&default_car(), &options)
    })
}

#[test]
fn the_catalogue_lists_the_32_metrics_in_report_order() {
    let ids: Vec<&str> = CATALOGUE.iter().map(|d| d.id).collect();
    assert_eq!(ids, METRIC_IDS);
}

#[test]
fn the_default_car_runs_all_46_cases_and_reports_all_32_metrics() {
    let (eval, _) = full();
    assert_eq!(eval.preset, "MidSedan-1800");
    assert_eq!(eval.cases.len(), 46, "cases");
    let failed: Vec<String> = eval
        .cases
        .iter()
        .filter(|c| !c.ok)
        .map(|c| {
            format!(
                "{}: {}",
                c.id,
                c.error.as_deref().unwrap_or("(no error text)")
            )
        })
        .collect();
    assert!(failed.is_empty(), "failed cases:\n{}", failed.join("\n"));
    for c in &eval.cases {
        assert!(c.error.is_none(), "{} ok but error {:?}", c.id, c.error);
        assert!(c.trace.is_some(), "{} ok but has no trace", c.id);
    }
    let ids: BTreeSet<&str> = eval.cases.iter().map(|c| c.id.as_str()).collect();
    assert_eq!(ids.len(), 46, "case ids are unique");
    for id in [
        "RS-100-L",
        "RS-100-R",
        "OC-100-ay3",
        "FS-100-ay3",
        "SWD-L-01",
        "SWD-R-11",
    ] {
        assert!(ids.contains(id), "case {id} missing");
    }

    assert_well_formed(eval);
    // The three metrics the seed paper optimises.
    for id in ["T9", "T10", "T1"] {
        assert!(value(eval, id) > 0.0, "{id} = {}", value(eval, id));
    }
    let names = [
        ("T1", "Friction feel"),
        ("T9", "Torque deadband"),
        ("T10", "Torque build-up"),
    ];
    for (id, name) in names {
        assert!(
            metric(eval, id).name.starts_with(name),
            "{id}: {}",
            metric(eval, id).name
        );
    }
    // Every metric has a target in the default preset, so within is set wherever a value is.
    for m in &eval.metrics {
        assert!(m.target.is_some(), "{} has no target", m.id);
        if let (Some(v), Some(t)) = (m.value, m.target) {
            assert_eq!(m.within, Some(v >= t.min && v <= t.max), "{}", m.id);
        }
    }
    assert!(eval.timing.wall_ms > 0.0);
}

#[test]
fn the_cost_is_seed_eq_4_over_the_weighted_targets() {
    let (eval, _) = full();
    let setup = default_car();
    let weighted: Vec<(&String, f64, f64)> = setup
        .targets
        .iter()
        .filter(|(_, t)| t.weight > 0.0)
        .map(|(id, t)| (id, t.weight, 0.5 * (t.min + t.max)))
        .collect();
    let ids: BTreeSet<&str> = weighted.iter().map(|(id, _, _)| id.as_str()).collect();
    assert_eq!(ids, BTreeSet::from(["T1", "T9", "T10"]), "weighted metrics");
    let sum: f64 = weighted
        .iter()
        .map(|(id, w, desired)| {
            let actual = value(eval, id);
            w * ((actual - desired) / actual).powi(2)
        })
        .sum();
    let expected = (sum / weighted.len() as f64).sqrt();
    let j = eval
        .cost
        .expect("a cost when every weighted metric has a value");
    assert!(
        (j - expected).abs() <= 1e-12 * expected,
        "J = {j}, eq. 4 gives {expected}"
    );
}

#[test]
fn progress_is_reported_once_per_case_and_counts_to_the_total() {
    let (eval, events) = full();
    assert_eq!(events.len(), 46, "one progress event per case");
    let mut done: Vec<usize> = Vec::new();
    let mut ids = BTreeSet::new();
    for Progress::CaseFinished {
        id,
        ok,
        done: d,
        total,
    } in events
    {
        assert_eq!(*total, 46, "total");
        done.push(*d);
        assert!(ids.insert(id.clone()), "case {id} reported twice");
        let case = eval
            .cases
            .iter()
            .find(|c| &c.id == id)
            .expect("a known case");
        assert_eq!(*ok, case.ok, "{id}: progress ok flag");
    }
    done.sort_unstable();
    assert_eq!(done, (1..=46).collect::<Vec<_>>(), "done counts 1..=46");
}

/// One thread recording only the required channels against two recording all: the same
/// metrics, cost and verdicts to the bit. The two differences are tested together so the
/// full plan runs once more, not twice; either one alone breaking fails it.
#[test]
fn one_thread_with_the_required_channels_and_two_with_all_give_bit_identical_results() {
    let (two, _) = full();
    let required = EvalOptions {
        channels: Channels::Required,
        ..EvalOptions::default()
    };
    let one = in_pool(1, || run(&default_car(), &required));
    assert_eq!(one.metrics.len(), two.metrics.len());
    for (a, b) in one.metrics.iter().zip(&two.metrics) {
        assert_eq!(a.id, b.id);
        assert_eq!(
            a.value.map(f64::to_bits),
            b.value.map(f64::to_bits),
            "{}: 1 thread {:?}, 2 threads {:?}",
            a.id,
            a.value,
            b.value
        );
        assert_eq!(a.refused, b.refused, "{}", a.id);
    }
    assert_eq!(
        one.cost.map(f64::to_bits),
        two.cost.map(f64::to_bits),
        "cost"
    );
    let oks = |e: &Evaluation| -> Vec<(String, bool)> {
        e.cases.iter().map(|c| (c.id.clone(), c.ok)).collect()
    };
    assert_eq!(oks(&one), oks(two), "case order and outcomes");
    let verdicts = |e: &Evaluation| -> Vec<String> {
        e.cases
            .iter()
            .map(|c| format!("{:?}", c.smoothness))
            .collect()
    };
    assert_eq!(verdicts(&one), verdicts(two), "loop-smoothness verdicts");

    // The lean traces are the CSV contract's columns, each the same samples as in the full one.
    assert_eq!(CHANNELS[..ch::REQUIRED.len()], ch::REQUIRED);
    let names =
        |t: &Trace| -> Vec<String> { t.channels().iter().map(|c| c.name.clone()).collect() };
    for (lean_case, all_case) in one.cases.iter().zip(&two.cases) {
        let id = &all_case.id;
        let (Some(lean), Some(all)) = (&lean_case.trace, &all_case.trace) else {
            panic!("{id}: a trace is missing");
        };
        assert_eq!(names(lean), ch::REQUIRED, "{id}");
        assert_eq!(names(all), CHANNELS, "{id}");
        for name in ch::REQUIRED {
            assert_eq!(lean.get(name), all.get(name), "{id}: channel {name}");
        }
    }
}

#[test]
fn the_quick_groups_run_three_cases_and_give_the_same_friction_feel() {
    let quick = quick();
    let ids: Vec<&str> = quick.cases.iter().map(|c| c.id.as_str()).collect();
    assert_eq!(ids, ["RS-100-L", "RS-100-R", "OC-100-ay3"]);
    assert!(quick.cases.iter().all(|c| c.ok), "{:?}", quick.cases);
    assert_well_formed(quick);

    let (full, _) = full();
    assert_eq!(
        value(quick, "T1").to_bits(),
        value(full, "T1").to_bits(),
        "T1 quick {} vs full {}",
        value(quick, "T1"),
        value(full, "T1")
    );
    // Everything the two groups feed is the same as in the full run.
    for id in WEAVE_METRICS.iter().chain(&RAMP_METRICS) {
        assert_eq!(
            value(quick, id).to_bits(),
            value(full, id).to_bits(),
            "{id}"
        );
    }
    for id in SWEEP_METRICS {
        let why = refusal(quick, id);
        assert!(
            why.contains("FS-100-ay3") && why.contains("not run"),
            "{id}: {why}"
        );
    }
    let why = refusal(quick, "R5");
    assert!(
        why.contains("OC-100-ay4") && why.contains("not run"),
        "R5: {why}"
    );
    let why = refusal(quick, "E1");
    assert!(
        why.contains("RS-080") && why.contains("not run"),
        "E1: {why}"
    );
    for id in ["E2", "E3", "E4"] {
        // The SWD series has no single nominal case; the reason names the manoeuvre.
        let why = refusal(quick, id);
        assert!(
            why.contains("no sine-with-dwell case was run"),
            "{id}: {why}"
        );
    }
    // T1, T9, T10 have values, so the cost exists and equals the full run's.
    assert_eq!(quick.cost.map(f64::to_bits), full.cost.map(f64::to_bits));
}

/// Seed paper Figures 11 and 12: sweeping the BST factor from 0 to 2 (eq. 3) moves torque
/// build-up (T10) and friction feel (T1) strongly and the (yaw-rate) response gain (R3) weakly;
/// more assist, lighter steering. Doubling the default (1 → 2) alone moves T1 by < 1 %: the
/// seed's power-law curve gives no assist below ≈ 1.8 N·m, where the on-centre loop lives, so
/// the sweep has to include the unassisted end, as the paper's did.
#[test]
fn sweeping_the_bst_factor_moves_torque_metrics_much_more_than_response_gain() {
    let base = default_car();
    assert_eq!(get_param(&base, "ecu.bst.gain").unwrap(), 1.0);
    let at = |g: f64| {
        let s = set_param(&base, "ecu.bst.gain", g).expect("a valid gain");
        let e = run(&s, &only(&QUICK_GROUPS));
        assert!(e.cases.iter().all(|c| c.ok), "{:?}", e.cases);
        e
    };
    let evals = [at(0.0), quick().clone(), at(2.0)];
    let series = |id: &str| evals.iter().map(|e| value(e, id)).collect::<Vec<f64>>();
    // Eq. 3 as a "% change": max/min − 1 over the sweep.
    let change = |id: &str| {
        let v = series(id);
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        hi / lo - 1.0
    };
    let (t10, t1, r3) = (change("T10"), change("T1"), change("R3"));
    let report = format!(
        "T10 {:?} ({:.0} %), T1 {:?} ({:.0} %), R3 {:?} ({:.0} %)",
        series("T10"),
        100.0 * t10,
        series("T1"),
        100.0 * t1,
        series("R3"),
        100.0 * r3
    );
    println!("Figure 12 check (BST factor 0, 1, 2): {report}");
    assert!(r3 > 0.0, "R3 did not move at all: {report}");
    assert!(t10 > 10.0 * r3, "T10 must move far more than R3: {report}");
    assert!(t1 > 2.0 * r3, "T1 must move more than R3: {report}");
    let (t10s, t1s) = (series("T10"), series("T1"));
    assert!(
        t10s[0] > t10s[1] && t10s[1] > t10s[2],
        "more assist lowers the torque build-up: {report}"
    );
    assert!(
        t1s[2] < t1s[0],
        "more assist lowers the friction feel: {report}"
    );
}

#[test]
fn an_unreachable_weave_target_fails_that_case_and_refuses_its_metrics() {
    let base = default_car();
    let index = base
        .test_plan
        .groups
        .iter()
        .position(|g| g.id() == "OC-100-ay3")
        .expect("the plan has OC-100-ay3");
    let path = format!("test_plan.groups[{index}].amplitude.target_ay_g");
    assert_eq!(get_param(&base, &path).unwrap(), 0.2, "{path}");
    // The RS-100 pre-event stops at 0.55 g, so 0.9 g has no SWA on its curve.
    let setup = set_param(&base, &path, 0.9).expect("0.9 g is a valid number");
    let eval = run(&setup, &only(&QUICK_GROUPS));
    assert_well_formed(&eval);

    let ramps: Vec<_> = eval
        .cases
        .iter()
        .filter(|c| c.id.starts_with("RS-100"))
        .collect();
    assert_eq!(ramps.len(), 2);
    assert!(
        ramps.iter().all(|c| c.ok),
        "the ramps themselves run: {ramps:?}"
    );
    let weave = eval
        .cases
        .iter()
        .find(|c| c.id == "OC-100-ay3")
        .expect("OC-100-ay3 is reported");
    assert!(!weave.ok, "OC-100-ay3 must fail");
    assert!(weave.trace.is_none());
    let error = weave.error.as_deref().expect("an error text");
    assert!(
        error.contains("cannot be reached")
            && error.contains("0.900 g")
            && error.contains("RS-100"),
        "{error}"
    );
    for id in WEAVE_METRICS {
        let why = refusal(&eval, id);
        assert!(
            why.contains("OC-100-ay3") && why.contains("cannot be reached"),
            "{id}: {why}"
        );
    }
    // T1 has weight 1 and is refused: no cost (a refusal is infeasible, never zero).
    assert_eq!(eval.cost, None);
    // The ramp metrics are untouched.
    let (full, _) = full();
    for id in RAMP_METRICS {
        assert_eq!(
            value(&eval, id).to_bits(),
            value(full, id).to_bits(),
            "{id}"
        );
    }
}

#[test]
fn a_diverging_assist_loop_fails_its_cases_without_nan_or_panic() {
    let mut setup = default_car();
    setup.ecu.compensator.enabled = false;
    setup.steering.friction.coulomb_n = 1.0;
    setup.steering.friction.static_n = 1.0;
    let eval = run(&setup, &only(&["RS-100", "OC-100-ay3"]));
    assert_well_formed(&eval);

    let ids: Vec<&str> = eval.cases.iter().map(|c| c.id.as_str()).collect();
    assert_eq!(ids, ["RS-100-L", "RS-100-R", "OC-100-ay3"]);
    for c in &eval.cases {
        assert!(!c.ok, "{} should fail", c.id);
        assert!(c.trace.is_none(), "{}", c.id);
    }
    for c in eval.cases.iter().filter(|c| c.id.starts_with("RS-100")) {
        let e = c.error.as_deref().unwrap_or_default();
        assert!(e.contains("diverged"), "{}: {e}", c.id);
    }
    // The weave never starts: its pre-event has no trace to take the amplitude from.
    let weave = eval.cases.iter().find(|c| c.id == "OC-100-ay3").unwrap();
    let e = weave.error.as_deref().unwrap_or_default();
    assert!(e.contains("RS-100"), "{e}");

    for m in &eval.metrics {
        assert!(
            m.value.is_none(),
            "{} = {:?} from a diverged run",
            m.id,
            m.value
        );
    }
    for id in RAMP_METRICS {
        let why = refusal(&eval, id);
        assert!(
            why.contains("RS-100-") && why.contains("diverged"),
            "{id}: {why}"
        );
    }
    for id in WEAVE_METRICS {
        let why = refusal(&eval, id);
        assert!(why.contains("OC-100-ay3"), "{id}: {why}");
    }
    assert_eq!(eval.cost, None);
}

/// FMVSS 126 S7.9.4 as an option: 0.5A steps continue past 6.5A to the greater of 6.5A or 270°,
/// capped at 300°. With A = 27.2° that is 1.5A … 9.5A and a final run at 270°: 18 runs.
#[test]
fn the_full_fmvss_series_continues_to_270_degrees() {
    use epas_tuner::manoeuvre::plan::run_plan;
    use epas_tuner::setup::{CaseGroup, SwdSeries};
    use epas_tuner::sim::engine::Model;
    let mut setup = default_car();
    for g in &mut setup.test_plan.groups {
        if let CaseGroup::SineWithDwell(s) = g {
            s.series = SwdSeries::Fmvss126Full;
        }
    }
    let model = Model::new(&setup, None).expect("model");
    let only = vec!["SWD-L".to_string()];
    let (runs, pre) = run_plan(
        &model,
        &setup.test_plan,
        Some(&only),
        Channels::All,
        &Default::default(),
        &|_| {},
    );
    let a = pre
        .fmvss_a_deg
        .iter()
        .find(|(g, _)| g == "RS-080")
        .and_then(|(_, a)| a.clone().ok())
        .expect("A");
    // The recalibrated default car (issue 9: Figure-6 BST, compensation, roll damping).
    assert!((a - 27.0).abs() < 0.05, "A = {a}");
    let swd: Vec<_> = runs.iter().filter(|r| r.info.group == "SWD-L").collect();
    assert_eq!(
        swd.len(),
        18,
        "{:?}",
        swd.iter().map(|r| &r.info.id).collect::<Vec<_>>()
    );
    let amplitudes: Vec<f64> = swd.iter().filter_map(|r| r.amplitude_deg).collect();
    assert!((amplitudes[0] - 1.5 * a).abs() < 1e-9);
    assert!((amplitudes[16] - 9.5 * a).abs() < 1e-9);
    assert!(
        (amplitudes[17] - 270.0).abs() < 1e-9,
        "final run {}",
        amplitudes[17]
    );
    assert_eq!(swd[17].info.id, "SWD-L-18");
    assert!(swd.iter().all(|r| r.result.is_ok()), "every run simulated");
}

/// A seed-series run above the stop angle is skipped by rule, as a typed variant: the case
/// reports it, and the FMVSS metrics read the runs that were made instead of failing on it.
#[test]
fn a_run_skipped_by_the_stop_angle_is_typed_and_does_not_fail_the_series() {
    use epas_tuner::manoeuvre::plan::{CaseError, run_plan};
    use epas_tuner::setup::{CaseGroup, SwdSeries};
    use epas_tuner::sim::engine::Model;
    let mut setup = default_car();
    for g in &mut setup.test_plan.groups {
        if let CaseGroup::SineWithDwell(s) = g {
            s.series = SwdSeries::Seed;
            s.multipliers = vec![1.5, 2.0, 12.0];
            s.stop_at_deg = 270.0;
        }
    }
    let model = Model::new(&setup, None).expect("model");
    let swd_only = vec!["SWD-L".to_string()];
    let (runs, _) = run_plan(
        &model,
        &setup.test_plan,
        Some(&swd_only),
        Channels::All,
        &Default::default(),
        &|_| {},
    );
    let swd: Vec<_> = runs.iter().filter(|r| r.info.group == "SWD-L").collect();
    assert_eq!(swd.len(), 3);
    assert!(swd[0].result.is_ok() && swd[1].result.is_ok());
    // 12·A = 324° > 270°.
    match &swd[2].result {
        Err(CaseError::Skipped(why)) => assert!(why.contains("exceeds the 270° stop"), "{why}"),
        other => panic!(
            "expected a skip, got {:?}",
            other.as_ref().map(|_| "a trace")
        ),
    }
    let eval = run(&setup, &only(&["RS-080", "SWD-L", "SWD-R"]));
    let outcome = eval
        .cases
        .iter()
        .find(|c| c.id == swd[2].info.id)
        .expect("reported");
    assert!(
        !outcome.ok
            && outcome
                .error
                .as_deref()
                .is_some_and(|e| e.starts_with("skipped: "))
    );
    for id in ["E2", "E3", "E4"] {
        let m = metric(&eval, id);
        assert!(
            m.refused.as_deref().is_none_or(|r| !r.contains("skipped")),
            "{id}: {:?}",
            m.refused
        );
    }
}

/// Progress counts arrive in counting order even when two cases finish together: the first
/// report is held up (as a slow terminal or a busy GUI channel would) while the other worker
/// finishes its case. With the count taken outside the report's lock, 2/3 came before 1/3.
#[test]
fn progress_counts_arrive_in_order_when_a_report_is_slow() {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("a pool");
    let options = EvalOptions {
        only_groups: Some(QUICK_GROUPS.iter().map(|g| g.to_string()).collect()),
        ..EvalOptions::default()
    };
    let seen = Mutex::new(Vec::new());
    pool.install(|| {
        evaluate(&default_car(), &options, &|p| {
            let Progress::CaseFinished { done, .. } = p;
            if done == 1 {
                // Long enough for the other ramp (about 5 ms) to finish meanwhile.
                std::thread::sleep(std::time::Duration::from_millis(200));
            }
            seen.lock().expect("not poisoned").push(done);
        })
    })
    .expect("the quick groups evaluate");
    let seen = seen.into_inner().expect("not poisoned");
    assert_eq!(seen, (1..=seen.len()).collect::<Vec<_>>());
    assert_eq!(seen.len(), 3, "RS-100-L, RS-100-R and OC-100-ay3");
}
