//! Studies from the GUI: an optimisation that iterates and stops, the seed paper's three-step
//! process shown step by step, the sensitivity table and the robustness whiskers.

use std::time::{Duration, Instant};

use egui::accesskit::Role;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use epas_tuner::gui::TunerApp;
use epas_tuner::gui::backend::{Backend, StopReason, StudyKind};
use epas_tuner::gui::optimise_view::{SINGLE_STUDY_LABEL, THREE_STEP_LABEL};
use epas_tuner::gui::panels::metric_bars::WHISKERS_LEGEND;

use crate::{
    FRICTION_COMP_SLIDER, app_with, click, harness, harness_sized, run_until, synthetic, temp_dir,
};

/// The core's step names of the seed's three-step process, in order.
const THREE_STEPS: [&str; 5] = ["single T9", "single T10", "single T1", "multi", "global"];

/// Clicks Stop, waits (up to `timeout`) for the study to end, and checks that no iteration
/// comes after it, 100 ms and three frames later. Returns the number of iterations.
fn stop_and_wait(h: &mut Harness<'_, TunerApp>, timeout: Duration) -> usize {
    h.get_by_label("Stop").click();
    run_until(h, "the study to stop", timeout, |h| {
        !h.state().optimise().is_running()
    });
    let count = h.state().optimise().iterations.len();
    std::thread::sleep(Duration::from_millis(100));
    h.run_steps(3);
    assert_eq!(
        h.state().optimise().iterations.len(),
        count,
        "no iterations after Stop"
    );
    count
}

#[test]
fn optimise_synthetic_produces_iterations_and_stop_ends_them() {
    let dir = temp_dir("optimise-synthetic");
    let mut h = harness(app_with(synthetic(5), &dir));
    h.run_steps(2);
    h.state_mut().optimise_mut().budget = 500;
    // The synthetic evaluator reports friction feel, not the ramp metrics of the default cost.
    h.state_mut().optimise_mut().metric_ids = vec!["T1".into()];
    click(&mut h, "Optimisation");
    h.get_by_label("Optimise").click();
    run_until(&mut h, "two iterations", Duration::from_secs(30), |h| {
        h.state().optimise().iterations.len() >= 2
    });
    assert!(h.state().optimise().is_running());
    let count = stop_and_wait(&mut h, Duration::from_secs(30));
    assert!(count < 500, "stopped before the budget ({count})");
    let outcome = h.state().optimise().outcome.clone();
    assert!(outcome.is_some_and(|o| o.best_x.is_some()));
    // Apply best copies the result into the editable setup.
    let best = h
        .state()
        .optimise()
        .outcome
        .as_ref()
        .and_then(|o| o.best_x.clone());
    click(&mut h, "Apply best");
    let a = h.state().setup().ecu.bst.curves[epas_tuner::optimise::space::PAPER_BST_CURVE].a;
    assert_eq!(best.map(|b| b[0]), Some(a));
}

#[test]
fn optimise_core_produces_iterations() {
    let dir = temp_dir("optimise-core");
    let mut h = harness(app_with(Backend::core(), &dir));
    h.run_steps(2);
    h.state_mut().optimise_mut().budget = 2;
    click(&mut h, "Optimisation");
    h.get_by_label("Optimise").click();
    run_until(&mut h, "an iteration", Duration::from_secs(600), |h| {
        !h.state().optimise().iterations.is_empty()
    });
    h.get_by_label("Stop").click();
    run_until(&mut h, "the study to end", Duration::from_secs(600), |h| {
        !h.state().optimise().is_running()
    });
}

#[test]
fn sensitivity_synthetic_table_runs_from_the_button() {
    let dir = temp_dir("sensitivity");
    let mut h = harness(app_with(synthetic(1), &dir));
    h.run_steps(2);
    click(&mut h, "Sensitivity");
    h.get_by_label("Run sensitivity").click();
    run_until(
        &mut h,
        "the sensitivity table",
        Duration::from_secs(30),
        |h| h.state().sensitivity().table.is_some(),
    );
    let table = h.state().sensitivity().table.clone();
    let Some(table) = table else { return };
    let t1 = table
        .metrics
        .iter()
        .position(|m| m.0 == "T1")
        .unwrap_or(usize::MAX);
    let damping = table
        .param_labels
        .iter()
        .position(|p| p.starts_with("Active damping gain"))
        .unwrap_or(usize::MAX);
    let value = table
        .values
        .get(t1)
        .and_then(|r| r.get(damping))
        .copied()
        .flatten();
    assert!(
        value.is_some_and(|v| v > 0.0),
        "friction feel rises with damping: {value:?}"
    );
}

#[test]
fn robustness_synthetic_run_draws_whiskers_that_fade_after_an_edit() {
    let dir = temp_dir("robustness");
    let mut h = harness(app_with(synthetic(0), &dir));
    h.run_steps(2);
    assert!(h.query_by_label(WHISKERS_LEGEND).is_none());
    h.get_by_label("Run robustness").click();
    run_until(
        &mut h,
        "the robustness spread",
        Duration::from_secs(60),
        |h| h.state().robustness().spread.is_some(),
    );
    h.run_steps(2);
    h.get_by_label(WHISKERS_LEGEND);
    h.get_by_label("whiskers: p5–p95 over 30 variants");
    let setup = h.state().setup().clone();
    let base = epas_tuner_gui_tests::synthetic_friction_feel(&setup);
    let (p5, p95) = h
        .state()
        .robustness()
        .whiskers(&setup)
        .and_then(|w| {
            assert!(!w.stale);
            w.p5_p95.get("T1").copied()
        })
        .expect("T1 has whiskers");
    // Rack friction ×[0.8, 1.2] on 250 N moves the synthetic friction feel by ±0.1 N·m; a
    // normal with sd 0.1 puts p5 and p95 near ∓1.645 sd, i.e. about ∓0.08 N·m.
    assert!(p5 < base && base < p95, "{p5} < {base} < {p95}");
    assert!(
        (base - 0.1..base - 0.06).contains(&p5) && (base + 0.06..base + 0.1).contains(&p95),
        "T1 p5 {p5}, p95 {p95} around {base}"
    );
    // After an edit the whiskers belong to an earlier setup.
    h.get_by_role_and_label(Role::Slider, FRICTION_COMP_SLIDER)
        .set_value_accesskit(1.6);
    h.run_steps(3);
    let edited = h.state().setup().clone();
    assert_ne!(edited, setup);
    assert!(
        h.state()
            .robustness()
            .whiskers(&edited)
            .is_some_and(|w| w.stale)
    );
    h.get_by_label("whiskers: p5–p95 over 30 variants (of an earlier setup)");
}

/// Starts the three-step process from the optimisation view.
fn start_three_step(h: &mut Harness<'_, TunerApp>) {
    click(h, "Optimisation");
    h.get_by_role_and_label(Role::RadioButton, SINGLE_STUDY_LABEL);
    h.get_by_role_and_label(Role::RadioButton, THREE_STEP_LABEL)
        .click();
    h.run_steps(2);
    assert_eq!(h.state().optimise().kind, StudyKind::ThreeStep);
    h.get_by_label_contains("The seed paper's three-step process");
    h.get_by_label("Optimise").click();
    h.run_steps(1);
    assert!(h.state().optimise().is_running());
}

#[test]
fn three_step_synthetic_shows_each_step_live_and_finishes() {
    let dir = temp_dir("three-step");
    let mut h = harness_sized(app_with(synthetic(1), &dir), 1400.0, 1400.0);
    h.run_steps(2);
    start_three_step(&mut h);
    // Steps seen running (iterations shown, not finished), in the order first seen; the
    // single-metric steps run side by side on a pool of two or more, so several can be.
    let mut shown: Vec<String> = Vec::new();
    let mut side_by_side = false;
    let deadline = Instant::now() + Duration::from_secs(600);
    while h.state().optimise().is_running() {
        assert!(Instant::now() < deadline, "timed out waiting for the study");
        std::thread::sleep(Duration::from_millis(5));
        h.step();
        let running: Vec<String> = h
            .state()
            .optimise()
            .steps
            .iter()
            .filter(|s| s.finished.is_none() && s.iterations > 0)
            .map(|s| s.info.name.clone())
            .collect();
        for name in &running {
            if !shown.contains(name) {
                shown.push(name.clone());
            }
        }
        if let Some(current) = h
            .state()
            .optimise()
            .current_step()
            .filter(|s| s.finished.is_none() && s.iterations > 0)
            .map(|s| s.info.name.clone())
        {
            // The status line names the first running step, and says what runs beside it.
            h.get_by_label_contains(&format!("Step {current} ("));
            if h.state().optimise().running_steps() > 1 {
                h.get_by_label_contains("running beside it");
                side_by_side = true;
            }
        }
    }
    h.run_steps(2);
    // The single-metric steps start together, so which of them shows its first iteration first
    // is the scheduler's choice; the order that matters is singles, then multi, then global.
    let mut seen_sorted = shown.clone();
    seen_sorted.sort();
    let mut all_sorted: Vec<String> = THREE_STEPS.iter().map(|s| s.to_string()).collect();
    all_sorted.sort();
    assert_eq!(
        seen_sorted, all_sorted,
        "every step was shown live: {shown:?}"
    );
    let stage = |name: &String| match name.as_str() {
        "multi" => 1,
        "global" => 2,
        _ => 0,
    };
    assert!(
        shown.windows(2).all(|w| stage(&w[0]) <= stage(&w[1])),
        "the steps were shown in the process's order: {shown:?}"
    );
    // The test pool has two threads or more only where the machine has two cores.
    if rayon::current_num_threads() >= 2 {
        assert!(side_by_side, "the single-metric steps ran side by side");
    }
    let optimise = h.state().optimise();
    let steps: Vec<&str> = optimise
        .steps
        .iter()
        .map(|s| s.info.name.as_str())
        .collect();
    assert_eq!(steps, THREE_STEPS);
    assert!(
        optimise
            .steps
            .iter()
            .all(|s| s.finished.as_ref().is_some_and(|(_, c)| c.is_some())),
        "every step finished with a best cost"
    );
    assert_eq!(optimise.steps[4].info.params.len(), 1, "global is 1-D");
    let outcome = optimise.outcome.clone();
    assert!(
        outcome
            .as_ref()
            .is_some_and(|o| o.reason == StopReason::BudgetReached && o.tuned.len() == 3)
    );
    // The table of finished steps, and the heat map stays on the last 2-D step.
    for name in THREE_STEPS {
        h.get_by_label(name);
    }
    h.get_by_label_contains("the map shows step multi");
    // The global step's parameters were chosen by their effect on what was still outside
    // (issue 22): the table under the steps lists every candidate with its box.
    let choice = h
        .state()
        .optimise()
        .outcome
        .as_ref()
        .and_then(|o| o.global_choice.clone())
        .expect("the three-step process records its global choice");
    h.get_by_label_contains("Global step's parameters: effect over each box on");
    for row in &choice.rows {
        h.get_by_label(&format!(
            "{} [{}, {}]",
            row.param.display_name(),
            row.param.min,
            row.param.max
        ));
    }
    assert_eq!(choice.rows.iter().filter(|r| r.chosen).count(), 1);
    // Apply best writes the tuned A, B and the chosen global parameter.
    click(&mut h, "Apply best");
    for (path, value) in outcome.map(|o| o.tuned).unwrap_or_default() {
        let now = epas_tuner::setup::load::get_param(h.state().setup(), &path).ok();
        assert_eq!(now, Some(value), "{path}");
    }
    assert!(h.state().has_unsaved_changes());
}

#[test]
fn three_step_synthetic_stop_ends_it_within_a_step() {
    let dir = temp_dir("three-step-stop");
    let mut h = harness(app_with(synthetic(5), &dir));
    h.run_steps(2);
    start_three_step(&mut h);
    // Stop within the single-metric steps (side by side on a pool of two, in turn on one).
    run_until(&mut h, "the second step", Duration::from_secs(300), |h| {
        h.state()
            .optimise()
            .steps
            .iter()
            .any(|s| s.info.name == "single T10" && s.iterations >= 2 && s.finished.is_none())
    });
    h.get_by_label_contains("Optimising: step ");
    stop_and_wait(&mut h, Duration::from_secs(60));
    let optimise = h.state().optimise();
    let names: Vec<&str> = optimise
        .steps
        .iter()
        .map(|s| s.info.name.as_str())
        .collect();
    // In turn, the third step never starts; side by side, all three are announced at once.
    let expected: &[&str] = if rayon::current_num_threads() >= 2 {
        &THREE_STEPS[..3]
    } else {
        &THREE_STEPS[..2]
    };
    assert_eq!(names, expected, "stopped within the single-metric steps");
    assert!(
        optimise
            .outcome
            .as_ref()
            .is_some_and(|o| o.reason == StopReason::StoppedByUser)
    );
}
