//! A measured run opened from the File menu: overlaid on the hysteresis plot, marked on the
//! bars, correlated in a table that follows the sliders, bad files refused with the run kept,
//! and a run of a case the plots do not show.

use std::path::{Path, PathBuf};
use std::time::Duration;

use egui::accesskit::Role;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use epas_tuner::correlation::MetricCorrelation;
use epas_tuner::gui::TunerApp;
use epas_tuner::gui::backend::{Backend, default_setup};
use epas_tuner::gui::files::DialogPurpose;
use epas_tuner::gui::panels::correlation::{CORRELATION_TITLE, RMS_LABEL};
use epas_tuner::gui::panels::metric_bars::{MEASURED_LEGEND, format_value};
use epas_tuner::gui::plot_data::WEAVE_CASE;

use crate::{
    DAMPING_SLIDER, app_with, click, click_in_file_menu, harness_sized, node_text, run_until,
    set_slider, synthetic, temp_dir,
};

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

/// T1's row of the correlation table, if there is one.
fn t1_row(h: &Harness<'_, TunerApp>) -> Option<MetricCorrelation> {
    h.state()
        .correlation()
        .and_then(|c| c.run.metrics.iter().find(|m| m.id == "T1"))
        .cloned()
}

fn simulated_t1(h: &Harness<'_, TunerApp>) -> Option<f64> {
    t1_row(h).and_then(|m| m.simulated)
}

fn measured_t1(h: &Harness<'_, TunerApp>) -> Option<f64> {
    t1_row(h).and_then(|m| m.measured)
}

/// The open fixture is shown three ways: its loop overlaid on the hysteresis plot, a marker
/// on the bars, and the correlation table (its columns, rows and RMS).
fn assert_overlaid_marked_and_tabled(h: &Harness<'_, TunerApp>) {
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
}

/// Writes the bad files of the test below into `dir`: (path, what its error names). One is
/// missing, one is not a run, one lacks the torque, and one is the fixture at 37 km/h, a speed
/// no plan case has.
fn bad_measured_files(dir: &Path) -> [(PathBuf, &'static str); 4] {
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
    [
        (dir.join("missing.csv"), "missing.csv"),
        (unreadable, "not-a-run.csv"),
        (no_swt, "no channel `swt_nm`"),
        (slow, "no plan case matches a weave at 37.0 km/h"),
    ]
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
    click_in_file_menu(&mut h, "Open measurement…");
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
    assert_overlaid_marked_and_tabled(&h);
    let before = simulated_t1(&h).expect("a simulated T1");
    assert!(h.query_all_by_label(&format_value(before)).count() >= 1);

    // Moving a slider re-evaluates, and the table follows with the new simulated value.
    set_slider(&mut h, DAMPING_SLIDER, 2.5);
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
    let measured_before = measured_t1(&h);
    assert!(measured_before.is_some());

    // Bad files: the library's message in the messages, the app alive, the run kept.
    for (path, expected) in bad_measured_files(&dir) {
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
    click(&mut h, "File");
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
    set_slider(&mut h, DAMPING_SLIDER, 2.5);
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
