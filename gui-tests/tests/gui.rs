//! egui_kittest tests of the GUI, headless (no display needed): they drive `TunerApp::ui`
//! frame by frame and find widgets by their accessible labels.
//!
//! Tests named `*_core_*` use the real `epas_tuner::evaluation::evaluate` and optimiser; tests
//! named `*_synthetic_*` use the synthetic core of this package for controlled timing.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use egui::accesskit::Role;
use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT, Queryable};

use epas_tuner::gui::backend::{Backend, StopReason, StudyKind, default_setup, save_setup_atomic};
use epas_tuner::gui::files::DialogPurpose;
use epas_tuner::gui::optimise_view::{SINGLE_STUDY_LABEL, THREE_STEP_LABEL};
use epas_tuner::gui::panels::correlation::{CORRELATION_TITLE, RMS_LABEL};
use epas_tuner::gui::panels::metric_bars::{
    MEASURED_LEGEND, METRIC_BARS_TITLE, WHISKERS_LEGEND, format_value,
};
use epas_tuner::gui::panels::params::BST_PLOT_TITLE;
use epas_tuner::gui::panels::plots::HYSTERESIS_TITLE;
use epas_tuner::gui::persist::{AppPaths, Autosave, MainView};
use epas_tuner::gui::plot_data::WEAVE_CASE;
use epas_tuner::gui::{AppOptions, TunerApp, app::FRICTION_FEEL_LABEL};
use epas_tuner_gui_tests::Synthetic;

const DAMPING_SLIDER: &str = "Active damping gain [-]";
const FRICTION_COMP_SLIDER: &str = "Friction compensation gain [-]";
const INERTIA_COMP_SLIDER: &str = "Inertia compensation gain [-]";
/// The core's step names of the seed's three-step process, in order.
const THREE_STEPS: [&str; 5] = ["single T9", "single T10", "single T1", "multi", "global"];

/// A fresh folder for one test's state and autosave files (never the real home).
fn temp_dir(test: &str) -> PathBuf {
    epas_tuner_gui_tests::test_dir("epas-gui-tests", test)
}

fn app_with(backend: Backend, dir: &Path) -> TunerApp {
    TunerApp::with_options(
        default_setup().expect("embedded preset"),
        None,
        AppOptions {
            paths: AppPaths::in_dir(dir),
            backend,
            native_dialogs: false,
        },
    )
}

fn synthetic(case_delay_ms: u64) -> Backend {
    Backend::with_evaluate(
        Synthetic {
            case_delay: Duration::from_millis(case_delay_ms),
            panic: false,
        }
        .evaluate_fn(),
    )
}

fn harness(app: TunerApp) -> Harness<'static, TunerApp> {
    harness_sized(app, 1400.0, 900.0)
}

fn harness_sized(app: TunerApp, width: f32, height: f32) -> Harness<'static, TunerApp> {
    Harness::builder()
        .with_size(egui::vec2(width, height))
        .build_ui_state(|ui, app: &mut TunerApp| app.ui(ui), app)
}

/// Steps frames (with small sleeps, for the worker threads) until `done` holds.
fn run_until(
    h: &mut Harness<'_, TunerApp>,
    what: &str,
    timeout: Duration,
    done: impl Fn(&mut Harness<'_, TunerApp>) -> bool,
) {
    let deadline = Instant::now() + timeout;
    while !done(h) {
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(5));
        h.step();
    }
    h.run_steps(2);
}

/// The text of a node: AccessKit keeps a `Role::Label`'s text in its value.
fn node_text(node: &egui_kittest::Node<'_>) -> String {
    let n = node.accesskit_node();
    n.value().or_else(|| n.label()).unwrap_or_default()
}

/// The text of the header label that shows the friction feel.
fn friction_feel_text(h: &Harness<'_, TunerApp>) -> String {
    node_text(&h.get_by_label_contains(FRICTION_FEEL_LABEL))
}

fn evaluation_settled(h: &mut Harness<'_, TunerApp>) -> bool {
    !h.state().is_evaluating()
}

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
    h.get_by_role_and_label(Role::Slider, DAMPING_SLIDER)
        .set_value_accesskit(2.0);
    h.run_steps(2);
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

fn open_optimisation_view(h: &mut Harness<'_, TunerApp>) {
    h.get_by_label("Optimisation").click();
    h.run_steps(2);
}

#[test]
fn optimise_synthetic_produces_iterations_and_stop_ends_them() {
    let dir = temp_dir("optimise-synthetic");
    let mut h = harness(app_with(synthetic(5), &dir));
    h.run_steps(2);
    h.state_mut().optimise_mut().budget = 500;
    // The synthetic evaluator reports friction feel, not the ramp metrics of the default cost.
    h.state_mut().optimise_mut().metric_ids = vec!["T1".into()];
    open_optimisation_view(&mut h);
    h.get_by_label("Optimise").click();
    run_until(&mut h, "two iterations", Duration::from_secs(30), |h| {
        h.state().optimise().iterations.len() >= 2
    });
    assert!(h.state().optimise().is_running());
    h.get_by_label("Stop").click();
    run_until(&mut h, "the study to stop", Duration::from_secs(30), |h| {
        !h.state().optimise().is_running()
    });
    let count = h.state().optimise().iterations.len();
    assert!(count < 500, "stopped before the budget ({count})");
    std::thread::sleep(Duration::from_millis(100));
    h.run_steps(3);
    assert_eq!(
        h.state().optimise().iterations.len(),
        count,
        "no iterations after Stop"
    );
    let outcome = h.state().optimise().outcome.clone();
    assert!(outcome.is_some_and(|o| o.best_x.is_some()));
    // Apply best copies the result into the editable setup.
    let best = h
        .state()
        .optimise()
        .outcome
        .as_ref()
        .and_then(|o| o.best_x.clone());
    h.get_by_label("Apply best").click();
    h.run_steps(2);
    let a = h.state().setup().ecu.bst.curves[epas_tuner::optimise::space::PAPER_BST_CURVE].a;
    assert_eq!(best.map(|b| b[0]), Some(a));
}

#[test]
fn optimise_core_produces_iterations() {
    let dir = temp_dir("optimise-core");
    let mut h = harness(app_with(Backend::core(), &dir));
    h.run_steps(2);
    h.state_mut().optimise_mut().budget = 2;
    open_optimisation_view(&mut h);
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
fn invalid_preset_shows_error_and_keeps_setup() {
    let dir = temp_dir("invalid-preset");
    let bad = dir.join("broken.json");
    if let Err(e) = std::fs::write(&bad, "{ \"format\": 1, \"name\": 3 }") {
        panic!("cannot write the fixture: {e}");
    }
    let mut h = harness(app_with(synthetic(1), &dir));
    h.run_steps(2);
    let before = h.state().setup().clone();
    // The File menu asks for a dialog (never opened in tests) …
    h.get_by_label("File").click();
    h.run_steps(2);
    h.get_by_label("Open preset…").click();
    h.run_steps(2);
    assert_eq!(h.state().requested_dialogs(), &[DialogPurpose::OpenPreset]);
    // … whose answer goes here.
    h.state_mut().open_preset(&bad);
    h.run_steps(3);
    let error = h.get_by_label_contains("Could not load the preset");
    let text = node_text(&error);
    assert!(
        text.contains("broken.json") && text.contains("name"),
        "{text}"
    );
    assert_eq!(h.state().setup(), &before, "the current setup is kept");
}

#[test]
fn valid_preset_loads_and_undo_returns() {
    let dir = temp_dir("valid-preset");
    let mut other = default_setup().expect("embedded preset");
    other.name = "Other car".into();
    other.ecu.active_return.gain = 0.25;
    let path = dir.join("other.json");
    assert!(save_setup_atomic(&other, &path).is_ok());
    let mut h = harness(app_with(synthetic(1), &dir));
    h.run_steps(2);
    h.state_mut().open_preset(&path);
    h.run_steps(2);
    assert_eq!(h.state().setup().name, "Other car");
    assert!(!h.state().has_unsaved_changes());
    assert_eq!(h.state().persisted().recent_files.first(), Some(&path));
    h.get_by_label("Undo").click();
    h.run_steps(2);
    assert_eq!(
        h.state().setup().ecu.active_return.gain,
        default_setup()
            .expect("embedded preset")
            .ecu
            .active_return
            .gain
    );
}

#[test]
fn undo_and_redo_synthetic_slider_edit() {
    let dir = temp_dir("undo");
    let mut h = harness(app_with(synthetic(1), &dir));
    h.run_steps(2);
    let original = h.state().setup().ecu.active_damping.gain;
    h.get_by_role_and_label(Role::Slider, DAMPING_SLIDER)
        .set_value_accesskit(2.0);
    h.run_steps(2);
    h.get_by_label("Undo").click();
    h.run_steps(2);
    assert_eq!(h.state().setup().ecu.active_damping.gain, original);
    h.get_by_label("Redo").click();
    h.run_steps(2);
    assert_eq!(h.state().setup().ecu.active_damping.gain, 2.0);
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
    h.get_by_role_and_label(Role::Slider, DAMPING_SLIDER)
        .set_value_accesskit(1.7);
    h.run_steps(2);
    assert!(h.state().evaluations_started() > started);
}

#[test]
fn autosave_is_offered_on_the_next_start() {
    let dir = temp_dir("autosave");
    {
        let mut h = harness(app_with(synthetic(1), &dir));
        h.run_steps(2);
        h.get_by_role_and_label(Role::Slider, DAMPING_SLIDER)
            .set_value_accesskit(2.75);
        h.run_steps(2);
        h.state_mut().autosave_now();
        h.state_mut().on_exit();
    }
    assert!(dir.join("autosave.json").exists());
    let mut h = harness(app_with(synthetic(1), &dir));
    h.run_steps(2);
    assert!(h.state().restore_offered());
    h.get_by_label("Restore autosave").click();
    h.run_steps(2);
    assert_eq!(h.state().setup().ecu.active_damping.gain, 2.75);
    assert!(
        h.state().has_unsaved_changes(),
        "restored changes are still unsaved"
    );
}

#[test]
fn app_state_persists_between_runs() {
    let dir = temp_dir("state");
    {
        let mut h = harness(app_with(synthetic(1), &dir));
        h.run_steps(2);
        h.get_by_label("Response").click();
        h.run_steps(2);
        h.state_mut().on_exit();
    }
    let h = harness(app_with(synthetic(1), &dir));
    assert_eq!(h.state().persisted().view, MainView::Response);
}

#[test]
fn failed_save_shows_error_and_keeps_the_old_file() {
    let dir = temp_dir("failed-save");
    // A directory where the preset should go: the rename fails, the old content stays.
    let target = dir.join("preset.json");
    assert!(std::fs::create_dir_all(target.join("old")).is_ok());
    let mut h = harness(app_with(synthetic(1), &dir));
    h.run_steps(2);
    h.get_by_role_and_label(Role::Slider, DAMPING_SLIDER)
        .set_value_accesskit(1.9);
    h.run_steps(2);
    assert!(!h.state_mut().save_preset_to(&target));
    h.run_steps(2);
    h.get_by_label_contains("Could not save the preset");
    assert!(target.join("old").is_dir());
    assert!(h.state().has_unsaved_changes());
}

#[test]
fn quit_with_unsaved_changes_prompts() {
    let dir = temp_dir("quit");
    let mut h = harness(app_with(synthetic(1), &dir));
    h.run_steps(2);
    h.get_by_role_and_label(Role::Slider, DAMPING_SLIDER)
        .set_value_accesskit(2.1);
    h.run_steps(2);
    assert!(
        !h.state_mut().request_quit(),
        "unsaved changes: no immediate quit"
    );
    h.run_steps(2);
    h.get_by_label("Unsaved changes");
    h.get_by_label("Cancel").click();
    h.run_steps(2);
    assert!(h.query_by_label("Unsaved changes").is_none());
    assert!(!h.state().quit_confirmed());
}

#[test]
fn sensitivity_synthetic_table_runs_from_the_button() {
    let dir = temp_dir("sensitivity");
    let mut h = harness(app_with(synthetic(1), &dir));
    h.run_steps(2);
    h.get_by_label("Sensitivity").click();
    h.run_steps(2);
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
    h.get_by_role_and_label(Role::Slider, FRICTION_COMP_SLIDER)
        .set_value_accesskit(1.6);
    h.run_steps(2);
    assert!((h.state().setup().ecu.friction_compensation.gain - 1.6).abs() < 1e-9);
    assert!(
        h.state().evaluations_started() > started,
        "the friction-compensation edit queued an evaluation"
    );
    assert!(h.state().has_unsaved_changes());

    let started = h.state().evaluations_started();
    h.get_by_role_and_label(Role::Slider, INERTIA_COMP_SLIDER)
        .set_value_accesskit(0.4);
    h.run_steps(2);
    assert!((h.state().setup().ecu.inertia_compensation.gain - 0.4).abs() < 1e-9);
    assert!(h.state().evaluations_started() > started);

    // The per-speed table: open it and edit the 100 km/h entry.
    h.get_by_label("Compensated friction per speed").click();
    h.run_steps(2);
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
    h.get_by_label("Compensated inertia per speed").click();
    h.run_steps(2);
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
        h.get_by_label("Undo").click();
        h.run_steps(2);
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

/// Starts the three-step process from the optimisation view.
fn start_three_step(h: &mut Harness<'_, TunerApp>) {
    open_optimisation_view(h);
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
    h.get_by_label("Apply best").click();
    h.run_steps(2);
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
    h.get_by_label("Stop").click();
    run_until(&mut h, "the study to stop", Duration::from_secs(60), |h| {
        !h.state().optimise().is_running()
    });
    let count = h.state().optimise().iterations.len();
    std::thread::sleep(Duration::from_millis(100));
    h.run_steps(3);
    assert_eq!(
        h.state().optimise().iterations.len(),
        count,
        "nothing after Stop"
    );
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

#[test]
fn edits_survive_a_kill_at_any_moment_through_the_autosave() {
    // A kill runs no exit code: the app is leaked (no Drop, no on_exit) right after edits made
    // as a user makes them, at moments before and after the autosave delay (1.5 s).
    let dir = temp_dir("kill-autosave");
    let mut restored_gain = None;
    for (k, wait_ms) in [1700_u64, 200, 2600, 0, 1900].into_iter().enumerate() {
        let mut h = harness(app_with(synthetic(1), &dir));
        h.run_steps(2);
        if let Some(gain) = restored_gain {
            // The previous life's edits come back on restart.
            assert!(
                h.state().restore_offered(),
                "life {k}: the autosave is offered"
            );
            h.get_by_label("Restore autosave").click();
            h.run_steps(2);
            assert_eq!(h.state().setup().ecu.active_damping.gain, gain, "life {k}");
        }
        let gain = 0.25 + 0.5 * k as f64;
        h.get_by_role_and_label(Role::Slider, DAMPING_SLIDER)
            .set_value_accesskit(gain);
        h.run_steps(2);
        let deadline = Instant::now() + Duration::from_millis(wait_ms);
        while Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(20));
            h.step();
        }
        std::mem::forget(h);
        // The file on disk is a complete autosave whenever it exists (atomic writes), and
        // once the autosave delay has passed it holds this life's edit.
        let saved = Autosave::load(&dir.join("autosave.json")).expect("a complete autosave");
        if wait_ms >= 1600 {
            let saved = saved.expect("autosaved after the delay");
            assert_eq!(saved.setup.ecu.active_damping.gain, gain, "life {k}");
            restored_gain = Some(gain);
        } else {
            // Killed inside the delay: the previous autosave (if any) is what survives.
            restored_gain = restored_gain.filter(|_| saved.is_some());
        }
    }
}

/// The committed measured fixture: OC-100-ay3 of the default car at 100 Hz, our channel names.
fn measured_fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/measured/oc100.csv")
}

/// Waits until the open measurement's correlation is for the working setup and up to date.
fn correlation_current(h: &mut Harness<'_, TunerApp>) -> bool {
    let app = h.state();
    !app.is_loading_measurement()
        && !app.is_correlating()
        && app
            .correlation()
            .is_some_and(|c| !c.stale && *c.setup == *app.setup())
}

fn simulated_t1(h: &Harness<'_, TunerApp>) -> Option<f64> {
    h.state()
        .correlation()
        .and_then(|c| c.run.metrics.iter().find(|m| m.id == "T1"))
        .and_then(|m| m.simulated)
}

#[test]
fn measured_run_synthetic_is_overlaid_marked_correlated_and_follows_the_sliders() {
    let dir = temp_dir("measured-synthetic");
    // Tall, so the correlation table under the hysteresis is laid out without scrolling.
    let mut h = harness_sized(app_with(synthetic(1), &dir), 1400.0, 2000.0);
    run_until(
        &mut h,
        "the full evaluation",
        Duration::from_secs(30),
        |h| h.state().status().last_wall_ms.is_some(),
    );
    // The File menu asks for a dialog (never opened in tests) …
    h.get_by_label("File").click();
    h.run_steps(2);
    h.get_by_label("Open measurement…").click();
    h.run_steps(2);
    assert_eq!(
        h.state().requested_dialogs(),
        &[DialogPurpose::OpenMeasurement]
    );
    // … whose answer goes here.
    h.state_mut().open_measurement(&measured_fixture());
    run_until(
        &mut h,
        "the measurement's correlation",
        Duration::from_secs(30),
        correlation_current,
    );
    assert_eq!(
        h.state().measurement().map(|m| m.case_id()),
        Some(WEAVE_CASE)
    );
    // The overlay: the measured loop in the hysteresis plot's legend, beside the current one.
    h.get_by_role_and_label(Role::CheckBox, "measured oc100.csv");
    h.get_by_role_and_label(Role::CheckBox, "current OC-100-ay3");
    h.get_by_label_contains("measured: 4 steady cycles");
    // The bars' third marker, with its legend swatch, for the weave metrics the run yields
    // (the swatch's text and the table's column heading are the two "measured" labels).
    assert_eq!(h.query_all_by_label(MEASURED_LEGEND).count(), 2);
    let markers = h.state().correlation().map(|c| c.markers.clone());
    assert!(
        markers
            .as_ref()
            .is_some_and(|m| m.case == WEAVE_CASE && m.values.contains_key("T1")),
        "{markers:?}"
    );
    // The table: its rows (id column) and the RMS.
    h.get_by_label(CORRELATION_TITLE);
    for head in ["simulated", "sim − meas", "relative"] {
        h.get_by_label(head);
    }
    assert!(h.query_all_by_label("T1").count() >= 1, "a T1 row");
    assert!(h.query_all_by_label("T7").count() >= 1, "a T7 row");
    h.get_by_label_contains(RMS_LABEL);
    let before = simulated_t1(&h).expect("a simulated T1");
    assert!(h.query_all_by_label(&format_value(before)).count() >= 1);

    // Moving a slider re-evaluates, and the table follows with the new simulated value.
    h.get_by_role_and_label(Role::Slider, DAMPING_SLIDER)
        .set_value_accesskit(2.5);
    h.run_steps(2);
    assert!((h.state().setup().ecu.active_damping.gain - 2.5).abs() < 1e-9);
    run_until(
        &mut h,
        "the correlation of the edited setup",
        Duration::from_secs(30),
        correlation_current,
    );
    let after = simulated_t1(&h).expect("a simulated T1 after the edit");
    assert_ne!(after, before, "the simulated side follows the slider");
    assert!(h.query_all_by_label(&format_value(after)).count() >= 1);
    let measured_t1 = |h: &Harness<'_, TunerApp>| {
        h.state()
            .correlation()
            .and_then(|c| c.run.metrics.iter().find(|m| m.id == "T1"))
            .and_then(|m| m.measured)
    };
    let measured_before = measured_t1(&h);
    assert!(measured_before.is_some());

    // Bad files: the library's message in the messages, the app alive, the run kept.
    let unreadable = dir.join("not-a-run.csv");
    let no_swt = dir.join("no-swt.csv");
    let slow = dir.join("slow.csv");
    let fixture = std::fs::read_to_string(measured_fixture()).expect("the fixture");
    let without_swt: String = fixture
        .lines()
        .map(|l| {
            let cols: Vec<&str> = l.split(',').collect();
            format!("{},{},{}\n", cols[0], cols[1], cols[5])
        })
        .collect();
    // The same run at 37 km/h: no plan case has that speed.
    let at_37: String = fixture
        .lines()
        .enumerate()
        .map(|(i, l)| match l.rsplit_once(',') {
            Some((rest, _)) if i > 0 => format!("{rest},37\n"),
            _ => format!("{l}\n"),
        })
        .collect();
    for (path, text) in [
        (&unreadable, "this is not, a measured\nrun"),
        (&no_swt, without_swt.as_str()),
        (&slow, at_37.as_str()),
    ] {
        if let Err(e) = std::fs::write(path, text) {
            panic!("cannot write {}: {e}", path.display());
        }
    }
    for (path, expected) in [
        (dir.join("missing.csv"), "missing.csv"),
        (unreadable, "not-a-run.csv"),
        (no_swt, "no channel `swt_nm`"),
        (slow, "no plan case matches a weave at 37.0 km/h"),
    ] {
        h.state_mut().open_measurement(&path);
        run_until(
            &mut h,
            "the bad file's answer",
            Duration::from_secs(30),
            |h| !h.state().is_loading_measurement(),
        );
        let error = h.get_by_label_contains(expected);
        let text = node_text(&error);
        assert!(text.contains("Could not open the measurement"), "{text}");
        assert_eq!(
            h.state().measurement().map(|m| m.label.as_str()),
            Some("oc100.csv"),
            "the open measurement stays after {}",
            path.display()
        );
        assert_eq!(measured_t1(&h), measured_before);
        h.get_by_role_and_label(Role::CheckBox, "measured oc100.csv");
    }

    // File → Close measurement removes the overlay, the marker and the table.
    h.get_by_label("File").click();
    h.run_steps(2);
    h.get_by_label("Close measurement").click();
    h.run_steps(3);
    assert!(h.state().measurement().is_none());
    assert!(h.query_by_label(CORRELATION_TITLE).is_none());
    assert!(h.query_by_label(MEASURED_LEGEND).is_none());
    assert!(
        h.query_by_role_and_label(Role::CheckBox, "measured oc100.csv")
            .is_none()
    );
}

/// The fixture is the default car's own OC-100-ay3 at 100 Hz: against the real core's run of
/// that case (already in the quick pass) every metric agrees within the decimation, as the
/// CLI's `correlate` finds.
#[test]
fn measured_run_core_correlates_with_its_own_simulation() {
    let dir = temp_dir("measured-core");
    let mut h = harness_sized(app_with(Backend::core(), &dir), 1400.0, 2000.0);
    h.run_steps(2);
    h.state_mut().open_measurement(&measured_fixture());
    run_until(
        &mut h,
        "the correlation with the quick pass",
        Duration::from_secs(600),
        |h| h.state().correlation().is_some(),
    );
    let correlation = h.state().correlation().cloned().expect("a correlation");
    assert_eq!(correlation.run.case, WEAVE_CASE);
    let rms = correlation.run.rms_relative.expect("an RMS");
    assert!(rms < 0.02, "RMS {rms}");
    let compared = correlation
        .run
        .metrics
        .iter()
        .filter(|m| m.simulated.is_some() && m.measured.is_some())
        .count();
    assert!(compared >= 10, "{compared} metrics on both sides");
    h.get_by_role_and_label(Role::CheckBox, "measured oc100.csv");
    h.get_by_label_contains(RMS_LABEL);
}

/// A run of a case the plots do not show (the default car's OC-080-ay3, simulated here and
/// written as CSV): no overlay and no bar markers (the bars read OC-100-ay3), but the table,
/// which waits for the full evaluation since the quick pass does not run that case.
#[test]
fn measured_run_core_of_an_unplotted_case_gets_the_table_after_the_full_pass() {
    use epas_tuner::correlation::simulate_cases;
    use epas_tuner::manoeuvre::plan::expand;
    use epas_tuner::sim::engine::Model;

    let dir = temp_dir("measured-unplotted");
    let setup = default_setup().expect("embedded preset");
    let case = expand(&setup.test_plan)
        .into_iter()
        .find(|c| c.id == "OC-080-ay3")
        .expect("the plan has OC-080-ay3");
    let model = Model::new(&setup, None).expect("the default model");
    let runs = simulate_cases(&model, &setup, &[case], &Default::default());
    let trace = match runs.get("OC-080-ay3") {
        Some(Ok(t)) => t.clone(),
        other => panic!("OC-080-ay3 did not simulate: {other:?}"),
    };
    let file = dir.join("oc080.csv");
    if let Err(e) = std::fs::write(&file, trace.to_csv()) {
        panic!("cannot write {}: {e}", file.display());
    }

    let mut h = harness_sized(app_with(Backend::core(), &dir), 1400.0, 2000.0);
    h.run_steps(2);
    h.state_mut().open_measurement(&file);
    run_until(&mut h, "the measurement", Duration::from_secs(60), |h| {
        h.state().measurement().is_some()
    });
    assert_eq!(
        h.state().measurement().map(|m| m.case_id()),
        Some("OC-080-ay3")
    );
    h.get_by_label(CORRELATION_TITLE);
    h.get_by_label_contains("oc080.csv: matched to case OC-080-ay3");
    run_until(
        &mut h,
        "the correlation with the full evaluation",
        Duration::from_secs(600),
        correlation_current,
    );
    assert!(
        h.state().status().last_wall_ms.is_some(),
        "only the full pass runs OC-080-ay3"
    );
    // The same car, sample for sample (to the CSV's nine decimals): every metric agrees.
    let correlation = h.state().correlation().cloned().expect("a correlation");
    assert_eq!(correlation.run.case, "OC-080-ay3");
    let rms = correlation.run.rms_relative.expect("an RMS");
    assert!(rms < 1e-6, "RMS {rms}");
    assert!(correlation.markers.values.is_empty(), "no bar reads OC-080");
    h.get_by_label_contains(RMS_LABEL);
    assert!(
        h.query_by_role_and_label(Role::CheckBox, "measured oc080.csv")
            .is_none(),
        "no overlay of an unplotted case"
    );
    assert_eq!(
        h.query_all_by_label(MEASURED_LEGEND).count(),
        1,
        "only the table's heading: no bar swatch"
    );

    // An edit: the quick pass does not run OC-080-ay3, so the table says its simulated side
    // is the previous run's, until the full pass brings the edited setup's run.
    let before = simulated_t1(&h);
    h.get_by_role_and_label(Role::Slider, DAMPING_SLIDER)
        .set_value_accesskit(2.5);
    h.run_steps(2);
    run_until(&mut h, "the quick pass", Duration::from_secs(600), |h| {
        h.state().correlation().is_some_and(|c| c.stale)
    });
    h.get_by_label_contains("Simulated side from the previous run");
    run_until(
        &mut h,
        "the edited setup's full pass",
        Duration::from_secs(600),
        correlation_current,
    );
    assert!(
        h.query_by_label_contains("Simulated side from the previous run")
            .is_none()
    );
    assert_ne!(
        simulated_t1(&h),
        before,
        "the damping gain moves T1 of OC-080"
    );
}

#[test]
fn dcm_synthetic_export_and_import_from_the_file_menu_round_trip_and_undo() {
    let dir = temp_dir("dcm");
    let mut h = harness(app_with(synthetic(1), &dir));
    h.run_steps(2);
    // The File menu asks for the two dialogs (never opened in tests) …
    for item in ["Export calibration (DCM)…", "Import calibration (DCM)…"] {
        h.get_by_label("File").click();
        h.run_steps(2);
        h.get_by_label(item).click();
        h.run_steps(2);
    }
    assert_eq!(
        h.state().requested_dialogs(),
        &[DialogPurpose::ExportDcm, DialogPurpose::ImportDcm]
    );
    // … whose answers go here.
    let exported = dir.join("working.dcm");
    h.state_mut().export_dcm_to(&exported);
    h.run_steps(2);
    h.get_by_label_contains("Exported 10 characteristics");
    let text = std::fs::read_to_string(&exported).expect("the DCM file was written");
    assert!(text.contains("\nKONSERVIERUNG_FORMAT 2.0\n"), "{text}");
    // A tuner's edit in the calibration tool: the active damping gain becomes 1.75.
    let block = text
        .find("FESTWERT EPAS_ActDamp_Gain_C")
        .expect("the damping gain block");
    let wert = block + text[block..].find("WERT 1").expect("its value");
    let edited = format!(
        "{}WERT 1.75{}",
        &text[..wert],
        &text[wert + "WERT 1".len()..]
    );
    let edited_path = dir.join("edited.dcm");
    std::fs::write(&edited_path, edited).expect("write the edited DCM");
    let before = h.state().setup().clone();
    h.state_mut().import_dcm_from(&edited_path);
    h.run_steps(2);
    assert_eq!(h.state().setup().ecu.active_damping.gain, 1.75);
    assert!(h.state().has_unsaved_changes());
    h.get_by_label_contains("Imported 10 of the 10 characteristics of edited.dcm");
    run_until(&mut h, "the re-evaluation", Duration::from_secs(30), |h| {
        h.state().evaluated_setup() == Some(h.state().setup())
    });
    // Undo returns to the setup before the import.
    h.get_by_label("Undo").click();
    h.run_steps(2);
    assert_eq!(h.state().setup(), &before);
    // A file that does not parse is an error, and the setup stays as it is.
    let broken = dir.join("broken.dcm");
    std::fs::write(
        &broken,
        "KONSERVIERUNG_FORMAT 2.0\nFESTWERT X\n   WERT abc\nEND\n",
    )
    .expect("write the broken DCM");
    h.state_mut().import_dcm_from(&broken);
    h.run_steps(2);
    h.get_by_label_contains("Could not import the calibration");
    assert_eq!(h.state().setup(), &before);
}
