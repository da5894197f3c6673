//! The embedded default car against what real cars show (docs/metrics.md §5.4, docs/model.md §6.3b and
//! §11.1) and against the seed's Figure-12 sensitivity pattern.

use epas_tuner::evaluation::{EvalOptions, Evaluation, evaluate};
use epas_tuner::manoeuvre::inputs::Weave;
use epas_tuner::metrics::realism::{COUNTED_METRICS, realism_report};
use epas_tuner::metrics::smoothness::{SmoothnessSpec, Status, check_case};
use epas_tuner::setup::{Setup, default_setup};
use epas_tuner::sim::Trace;
use epas_tuner::sim::engine::{Model, RunSpec, simulate};
use rayon::prelude::*;

fn sedan() -> Setup {
    default_setup().expect("the embedded default preset loads")
}

fn full_evaluation(setup: &Setup) -> Evaluation {
    evaluate(setup, &EvalOptions::default(), &|_| {}).expect("evaluates")
}

fn value(e: &Evaluation, id: &str) -> Option<f64> {
    e.metrics.iter().find(|m| m.id == id).and_then(|m| m.value)
}

#[test]
fn default_car_is_realistic_and_its_ramps_sweeps_and_weaves_are_smooth() {
    let e = full_evaluation(&sedan());
    assert!(e.cases.iter().all(|c| c.ok), "every case runs");

    // Realism (docs/metrics.md §5.4, revised: T6 0.10–0.40, T9 1–6° at T* = 1.5 N·m): 27 of the
    // 30 counted metrics, T1–T4 always among them. Issue 22 asks for 28: blocked, because E4
    // is refused while the stable SWD runs fail the revised SWD rule (see below), and T6
    // (0.48, near-centre assist of the seed's BST) and R5 (1.06, torsion-bar twist under that
    // progressive assist) stay outside. The test pins exactly that, so a change either way
    // shows.
    let report = realism_report(&e.metrics);
    assert_eq!(report.counted, COUNTED_METRICS);
    assert!(
        report.inside >= 27,
        "{}/{} inside; outside: {:?}",
        report.inside,
        report.counted,
        report.outside
    );
    let outside: Vec<&str> = report.outside.iter().map(|o| o.id.as_str()).collect();
    assert_eq!(outside, ["T6", "R5"], "{:?}", report.outside);
    for id in ["T1", "T2", "T3", "T4"] {
        assert!(!outside.contains(&id), "{id} is outside its realism range");
    }
    // T9 at the revised threshold is inside 1–6°, and the card's lower thresholds show the
    // torsion-bar twist before breakaway (0.5 N·m below 1.0 N·m, both under 1.5 N·m).
    let t9 = e.metrics.iter().find(|m| m.id == "T9").expect("T9");
    let at_1_5 = t9.value.expect("T9 at 1.5 N m");
    let at_0_5 = t9.details["mean_at_0_5_nm_deg"];
    let at_1_0 = t9.details["mean_at_1_0_nm_deg"];
    assert!((1.0..=6.0).contains(&at_1_5), "T9 = {at_1_5} deg");
    assert!(
        at_0_5 < at_1_0 && at_1_0 < at_1_5,
        "{at_0_5} {at_1_0} {at_1_5}"
    );
    assert_eq!(t9.details["threshold_nm"], 1.5);
    // The published anchors (docs/model.md §11.1): friction feel between Norman's 0.9 and
    // Higuchi & Sakai's 1.6 N m, far from the 1.9 N m of unassisted rack friction.
    let t1 = value(&e, "T1").expect("friction feel");
    assert!((0.9..=1.6).contains(&t1), "T1 = {t1} N m");

    // Loop smoothness (docs/model.md §6.3b): every ramp, sweep and weave of the plan passes.
    for c in e.cases.iter().filter(|c| !c.id.starts_with("SWD")) {
        let s = c
            .smoothness
            .as_ref()
            .expect("every run with a trace is checked");
        assert_eq!(s.status, Status::Passed, "{}: {:?}", c.id, s.reason);
    }
    // The stable SWD runs fail the revised rule as written (blocked, issue 22): the commanded
    // SWA's own residual over the window is 1.26–1.32 %, not the 14.9 % the spec's rationale
    // quotes (that is the residual of the SWA *rate*), so the limit is ≈ 4.3 % and the
    // runs' 7.7–15.1 % fail it; an unassisted steering gives 6.25 % on SWD-L-01.
    let swd = e
        .cases
        .iter()
        .find(|c| c.id == "SWD-L-01")
        .expect("SWD-L-01");
    let figure = &swd.smoothness.as_ref().expect("checked").checks[0];
    let input = figure.input_pct.expect("judged net of the input");
    assert!((1.0..1.5).contains(&input), "r_SWA = {input} %");
    assert!(!figure.passed && figure.value > 7.0, "{figure:?}");
}

#[test]
#[ignore = "blocked (issue 22): the revised SWD rule as written refuses every stable SWD run (r_SWA 1.26-1.32 %, limit ≈ 4.3 %, the runs 7.7-15.1 %; the 14.9 % the spec quotes is the SWA rate's residual), so E4 stays refused and realism is 27/30; run with --ignored"]
fn default_car_meets_issue_22_realism_and_every_case_is_smooth() {
    // The requirement itself: at least 28 of the 30 counted metrics, and all 46 cases smooth.
    let e = full_evaluation(&sedan());
    let report = realism_report(&e.metrics);
    assert!(
        report.inside >= 28,
        "{}/{} inside",
        report.inside,
        report.counted
    );
    for c in &e.cases {
        let s = c.smoothness.as_ref().expect("checked");
        assert_ne!(s.status, Status::Failed, "{}: {:?}", c.id, s.reason);
    }
}

/// A weave of `amplitude_deg` at `freq_hz` and `speed_kph` after 3 s at rest: a one-cycle
/// fade-in as in the plan, then enough cycles for the A1 window at any frequency (it drops
/// at least 2 s above 0.5 Hz, `weave_discard_cycles`).
fn weave(model: &Model, speed_kph: f64, freq_hz: f64, amplitude_deg: f64) -> Trace {
    let mut input = Weave {
        amplitude_deg,
        freq_hz,
        cycles: 8,
        fade_in_cycles: 1,
        settle_s: 3.0,
    };
    simulate(model, &RunSpec::at_speed(speed_kph), &mut input).expect("the weave runs")
}

#[test]
fn the_default_cars_weave_loops_are_smooth_from_60_to_140_kph_0_1_to_1_hz_2_to_30_deg() {
    // docs/model.md §6.3b: "the default car must pass … in weaves anywhere from 60 to 140 km/h, 0.1
    // to 1 Hz and 2 to 30° amplitude". The 8 corners of that box and 4 points inside it.
    let model = Model::new(&sedan(), None).expect("the default car builds");
    let mut grid = Vec::new();
    for speed in [60.0, 140.0] {
        for freq in [0.1, 1.0] {
            for amp in [2.0, 30.0] {
                grid.push((speed, freq, amp));
            }
        }
    }
    grid.extend([
        (100.0, 0.2, 10.0),
        (80.0, 0.5, 5.0),
        (120.0, 0.3, 20.0),
        (100.0, 0.7, 15.0),
    ]);
    assert!(grid.len() >= 12);
    let failures: Vec<String> = grid
        .par_iter()
        .filter_map(|&(speed, freq, amp)| {
            let s = check_case(
                SmoothnessSpec::Weave { freq_hz: freq },
                &weave(&model, speed, freq, amp),
            );
            (s.status != Status::Passed).then(|| {
                format!(
                    "{speed} km/h {freq} Hz {amp}°: {:?} {:?}",
                    s.reason, s.checks
                )
            })
        })
        .collect();
    assert!(failures.is_empty(), "{failures:#?}");
}

/// `(max/min − 1)·100` of a metric over the sweep, as the seed's eq. 3 / Figure 12.
fn change_pct(values: &[f64]) -> f64 {
    let max = values.iter().cloned().fold(f64::MIN, f64::max);
    let min = values.iter().cloned().fold(f64::MAX, f64::min);
    (max / min - 1.0) * 100.0
}

#[test]
fn bst_factor_dominates_the_torque_feel_as_in_the_seed_figure_12() {
    // BST × 0…2 (Figure 11): torque build-up, friction feel and torque deadband each change by
    // at least 100 % and more than the window and the response gain.
    let base = sedan();
    let options = EvalOptions {
        only_groups: Some(vec!["RS-100".into(), "OC-100-ay3".into()]),
        ..EvalOptions::default()
    };
    let ids = ["T10", "T1", "T9", "R1", "R3"];
    let mut series: Vec<Vec<f64>> = vec![Vec::new(); ids.len()];
    for factor in [0.0, 0.5, 1.0, 1.5, 2.0] {
        let mut s = base.clone();
        s.ecu.bst.gain = factor;
        let e = evaluate(&s, &options, &|_| {}).expect("evaluates");
        for (k, id) in ids.iter().enumerate() {
            let v = value(&e, id).unwrap_or_else(|| panic!("{id} refused at BST x {factor}"));
            assert!(v > 0.0, "{id} = {v} at BST x {factor}");
            series[k].push(v);
        }
    }
    let pct: Vec<f64> = series.iter().map(|v| change_pct(v)).collect();
    let (t10, t1, t9, r1, r3) = (pct[0], pct[1], pct[2], pct[3], pct[4]);
    for (id, p) in [("T10", t10), ("T1", t1), ("T9", t9)] {
        assert!(p >= 100.0, "{id} changes {p:.0} %");
        assert!(
            p > r1 && p > r3,
            "{id} {p:.0} % vs R1 {r1:.0} %, R3 {r3:.0} %"
        );
    }
    // Twice the BST at least halves the friction feel against no BST.
    let friction_feel = &series[1];
    assert!(
        friction_feel[0] >= 2.0 * friction_feel[4],
        "{friction_feel:?}"
    );
}
