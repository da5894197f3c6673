//! The main window and its live evaluation: the metric bars and plots, sliders and tables that
//! re-evaluate, rapid edits that coalesce to the latest, an invalid edit shown at its field,
//! and a worker panic reported without ending the app.

use std::time::Duration;

use egui::accesskit::Role;
use egui_kittest::kittest::Queryable;
use epas_tuner::gui::backend::Backend;
use epas_tuner::gui::panels::metric_bars::METRIC_BARS_TITLE;
use epas_tuner::gui::panels::params::BST_PLOT_TITLE;
use epas_tuner::gui::panels::plots::HYSTERESIS_TITLE;
use epas_tuner_gui_tests::Synthetic;

use crate::{
    DAMPING_SLIDER, FRICTION_COMP_SLIDER, INERTIA_COMP_SLIDER, app_with, click, evaluation_settled,
    friction_feel_text, harness, harness_sized, run_until, set_slider, synthetic, temp_dir,
};

#[test]
fn main_window_core_shows_metric_bars_and_hysteresis_plot() {
    let dir = temp_dir("main-window-core");
    let mut h = harness(app_with(Backend::core(), &dir));
    h.run_steps(3);
    h.get_by_label(METRIC_BARS_TITLE);
    h.get_by_label(HYSTERESIS_TITLE);
    // Before any result the bars show the targets of the preset.
    h.get_by_label("T1");
    assert!(
        h.state().evaluations_started() >= 1,
        "the first evaluation starts at once"
    );
    run_until(
        &mut h,
        "the first evaluation",
        Duration::from_secs(600),
        evaluation_settled,
    );
    h.get_by_label(METRIC_BARS_TITLE);
    h.get_by_label(HYSTERESIS_TITLE);
}

#[test]
fn main_window_synthetic_shows_bars_and_hysteresis_data() {
    let dir = temp_dir("main-window-synthetic");
    let mut h = harness(app_with(synthetic(1), &dir));
    run_until(
        &mut h,
        "the full evaluation",
        Duration::from_secs(30),
        |h| h.state().status().last_wall_ms.is_some(),
    );
    h.get_by_label(METRIC_BARS_TITLE);
    h.get_by_label(HYSTERESIS_TITLE);
    h.get_by_label("T1 Friction feel (SWT at 0 g)");
    let hysteresis = h.state().plot_data().hysteresis.clone().unwrap_or_default();
    assert!(
        hysteresis.points.len() > 100 && hysteresis.points.len() <= 2001,
        "downsampled weave loop: {} points",
        hysteresis.points.len()
    );
    // Only the steady cycles: the synthetic weave starts at t = 0 with no fade-in, A1 takes its
    // crossing at 2.5 s, drops one full cycle and starts at 7.5 s.
    let window = h.state().plot_data().hysteresis_window;
    assert!(
        window.is_some_and(|w| (w.start_s - 7.5).abs() < 0.02 && w.cycles == 4),
        "{window:?}"
    );
    h.get_by_label_contains("steady cycles, t = 7.5");
    assert!(h.state().plot_data().ramp_swt_vs_ay.is_some());
    assert!(h.state().plot_data().yaw_response.is_some());
    assert_eq!(h.state().plot_data().swd_yaw_rate.len(), 2);
}

#[test]
fn damping_slider_core_triggers_reevaluation() {
    let dir = temp_dir("slider-core");
    let mut h = harness(app_with(Backend::core(), &dir));
    h.run_steps(2);
    let started = h.state().evaluations_started();
    set_slider(&mut h, DAMPING_SLIDER, 2.0);
    assert!((h.state().setup().ecu.active_damping.gain - 2.0).abs() < 1e-9);
    assert!(
        h.state().evaluations_started() > started,
        "the edit started a re-evaluation"
    );
    assert!(h.state().has_unsaved_changes());
}

/// The acceptance test of "moving an active-damping slider changes the friction feel shown".
#[test]
fn damping_slider_core_changes_friction_feel() {
    let dir = temp_dir("friction-core");
    let mut h = harness(app_with(Backend::core(), &dir));
    run_until(
        &mut h,
        "the first friction-feel value",
        Duration::from_secs(600),
        |h| h.state().friction_feel().is_some() && !h.state().is_evaluating(),
    );
    let before = friction_feel_text(&h);
    h.get_by_role_and_label(Role::Slider, DAMPING_SLIDER)
        .set_value_accesskit(2.5);
    run_until(&mut h, "the re-evaluation", Duration::from_secs(600), |h| {
        h.step();
        !h.state().is_evaluating() && friction_feel_text(h) != before
    });
    assert_ne!(friction_feel_text(&h), before);
}

#[test]
fn damping_slider_synthetic_changes_friction_feel() {
    let dir = temp_dir("friction-synthetic");
    let mut h = harness(app_with(synthetic(2), &dir));
    run_until(
        &mut h,
        "the first friction-feel value",
        Duration::from_secs(30),
        |h| h.state().friction_feel().is_some() && !h.state().is_evaluating(),
    );
    let before = friction_feel_text(&h);
    assert!(before.contains("N·m"), "{before}");
    h.get_by_role_and_label(Role::Slider, DAMPING_SLIDER)
        .set_value_accesskit(2.5);
    run_until(&mut h, "the re-evaluation", Duration::from_secs(30), |h| {
        !h.state().is_evaluating() && friction_feel_text(h) != before
    });
    let after = friction_feel_text(&h);
    assert_ne!(after, before);
    let expected = epas_tuner_gui_tests::synthetic_friction_feel(h.state().setup());
    assert!((h.state().friction_feel().unwrap_or(f64::NAN) - expected).abs() < 1e-12);
}

#[test]
fn rapid_edits_synthetic_coalesce_to_the_latest() {
    let dir = temp_dir("coalesce");
    let mut h = harness(app_with(synthetic(20), &dir));
    h.run_steps(2);
    for gain in [0.5, 1.5, 2.2, 2.9] {
        h.get_by_role_and_label(Role::Slider, DAMPING_SLIDER)
            .set_value_accesskit(gain);
        h.run_steps(1);
    }
    run_until(
        &mut h,
        "the last evaluation",
        Duration::from_secs(30),
        |h| !h.state().is_evaluating() && h.state().status().last_wall_ms.is_some(),
    );
    let expected = epas_tuner_gui_tests::synthetic_friction_feel(h.state().setup());
    assert_eq!(
        h.state().friction_feel(),
        Some(expected),
        "the latest edit wins"
    );
}

#[test]
fn worker_panic_synthetic_is_reported_not_fatal() {
    let dir = temp_dir("panic");
    let backend = Backend::with_evaluate(
        Synthetic {
            case_delay: Duration::ZERO,
            panic: true,
        }
        .evaluate_fn(),
    );
    let mut h = harness(app_with(backend, &dir));
    run_until(&mut h, "the panic report", Duration::from_secs(30), |h| {
        h.state().status().error.is_some()
    });
    h.get_by_label_contains("panicked");
    // The app keeps working: an edit starts a new evaluation.
    let started = h.state().evaluations_started();
    set_slider(&mut h, DAMPING_SLIDER, 1.7);
    assert!(h.state().evaluations_started() > started);
}

#[test]
fn bst_plot_synthetic_is_shown_with_force_axis() {
    let dir = temp_dir("bst-plot");
    let mut h = harness(app_with(synthetic(1), &dir));
    h.run_steps(3);
    h.get_by_label(BST_PLOT_TITLE);
}

#[test]
fn compensation_sliders_synthetic_edit_the_setup_and_reevaluate() {
    let dir = temp_dir("compensation-sliders");
    // Tall, so the whole parameter panel is laid out without scrolling.
    let mut h = harness_sized(app_with(synthetic(1), &dir), 1400.0, 2000.0);
    h.run_steps(2);
    let original = h.state().setup().clone();

    let started = h.state().evaluations_started();
    set_slider(&mut h, FRICTION_COMP_SLIDER, 1.6);
    assert!((h.state().setup().ecu.friction_compensation.gain - 1.6).abs() < 1e-9);
    assert!(
        h.state().evaluations_started() > started,
        "the friction-compensation edit queued an evaluation"
    );
    assert!(h.state().has_unsaved_changes());

    let started = h.state().evaluations_started();
    set_slider(&mut h, INERTIA_COMP_SLIDER, 0.4);
    assert!((h.state().setup().ecu.inertia_compensation.gain - 0.4).abs() < 1e-9);
    assert!(h.state().evaluations_started() > started);

    // The per-speed table: open it and edit the 100 km/h entry.
    click(&mut h, "Compensated friction per speed");
    let started = h.state().evaluations_started();
    h.get_by_role_and_label(Role::SpinButton, "100")
        .set_value_accesskit(1.25);
    h.run_steps(2);
    let fc = &h.state().setup().ecu.friction_compensation;
    let i100 = fc.speeds_kph.iter().position(|v| *v == 100.0);
    assert_eq!(i100.map(|i| fc.torque_nm[i]), Some(1.25));
    assert!(h.state().evaluations_started() > started);

    // Close the friction table (its speeds include 150 km/h too), then open the inertia one.
    h.get_by_label("Compensated friction per speed").click();
    h.run_steps(30);
    click(&mut h, "Compensated inertia per speed");
    let started = h.state().evaluations_started();
    h.get_by_role_and_label(Role::SpinButton, "150")
        .set_value_accesskit(0.09);
    h.run_steps(2);
    assert_eq!(
        h.state()
            .setup()
            .ecu
            .inertia_compensation
            .inertia_kgm2
            .last(),
        Some(&0.09)
    );
    assert!(h.state().evaluations_started() > started);

    // Each edit is an undo step like the other sliders' (wait out the coalescing window).
    for _ in 0..4 {
        std::thread::sleep(Duration::from_millis(550));
        h.run_steps(1);
        click(&mut h, "Undo");
    }
    assert_eq!(
        h.state().setup().ecu.friction_compensation,
        original.ecu.friction_compensation
    );
    assert_eq!(
        h.state().setup().ecu.inertia_compensation,
        original.ecu.inertia_compensation
    );
}

#[test]
fn an_invalid_edit_is_shown_at_its_field_and_not_evaluated_until_corrected() {
    let dir = temp_dir("invalid-edit");
    let mut h = harness_sized(app_with(synthetic(1), &dir), 1400.0, 2000.0);
    h.run_steps(2);
    let evaluated_before = h.state().evaluations_started();
    // Speeds of a table must increase: 40 after 50 km/h is what a slip of the hand gives.
    h.state_mut()
        .apply_edit(|s| s.ecu.friction_compensation.speeds_kph = vec![0.0, 50.0, 40.0, 150.0]);
    h.run_steps(2);
    let path = "ecu.friction_compensation.speeds_kph[2]";
    assert_eq!(
        h.state().evaluations_started(),
        evaluated_before,
        "an invalid setup is not evaluated"
    );
    let problems = h.state().invalid_edit();
    assert_eq!(problems.len(), 1, "{problems:?}");
    assert_eq!(problems[0].path, path);
    // The edit is kept for the user to correct.
    assert_eq!(
        h.state().setup().ecu.friction_compensation.speeds_kph,
        [0.0, 50.0, 40.0, 150.0]
    );
    // At the field (its section of the parameter panel) and in the error panel.
    h.get_by_label_contains(&format!("Invalid: {path}: expected strictly increasing"));
    assert!(
        h.state()
            .messages()
            .all()
            .iter()
            .any(|m| m.text.starts_with("Not evaluated") && m.text.contains(path)),
        "the error panel names the field"
    );
    h.get_by_label_contains("Edit not valid (1)");
    // Corrected: evaluated again, the marks go.
    h.state_mut()
        .apply_edit(|s| s.ecu.friction_compensation.speeds_kph = vec![0.0, 50.0, 100.0, 150.0]);
    h.run_steps(2);
    assert!(h.state().evaluations_started() > evaluated_before);
    assert!(h.state().invalid_edit().is_empty());
    assert!(
        h.query_by_label_contains("Invalid: ecu.friction_compensation")
            .is_none()
    );
}

#[test]
fn two_hundred_rapid_edits_end_with_the_latest_setup_evaluated_and_shown() {
    let dir = temp_dir("rapid-edits");
    // 2 ms per case: each evaluation takes ~0.1 s, far longer than the edits' spacing, so
    // almost every edit replaces a running evaluation.
    let mut h = harness(app_with(synthetic(2), &dir));
    h.run_steps(2);
    for k in 0..200 {
        let gain = 0.5 + 0.005 * f64::from(k);
        h.state_mut()
            .apply_edit(|s| s.ecu.active_damping.gain = gain);
        h.step();
    }
    let latest = h.state().setup().clone();
    assert!((latest.ecu.active_damping.gain - (0.5 + 0.005 * 199.0)).abs() < 1e-12);
    run_until(
        &mut h,
        "the last edit's evaluation",
        Duration::from_secs(60),
        |h| !h.state().is_evaluating() && h.state().evaluated_setup() == Some(h.state().setup()),
    );
    assert_eq!(h.state().evaluated_setup(), Some(&latest));
    assert!(
        h.state().evaluations_started() >= 200,
        "every edit was submitted"
    );
}
