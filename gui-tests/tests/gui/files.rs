//! What the GUI reads and writes: presets opened (bad and good) and saved, undo and redo, the
//! autosave offered after a quit or a kill, the persisted app state, the unsaved-changes
//! prompt, and the DCM export and import of the File menu.

use std::time::{Duration, Instant};

use egui_kittest::kittest::Queryable;
use epas_tuner::gui::backend::{default_setup, save_setup_atomic};
use epas_tuner::gui::files::DialogPurpose;
use epas_tuner::gui::persist::{Autosave, MainView};

use crate::{
    DAMPING_SLIDER, app_with, click, click_in_file_menu, harness, node_text, run_until, set_slider,
    synthetic, temp_dir,
};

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
    click_in_file_menu(&mut h, "Open preset…");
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
    click(&mut h, "Undo");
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
    set_slider(&mut h, DAMPING_SLIDER, 2.0);
    click(&mut h, "Undo");
    assert_eq!(h.state().setup().ecu.active_damping.gain, original);
    click(&mut h, "Redo");
    assert_eq!(h.state().setup().ecu.active_damping.gain, 2.0);
}

#[test]
fn autosave_is_offered_on_the_next_start() {
    let dir = temp_dir("autosave");
    {
        let mut h = harness(app_with(synthetic(1), &dir));
        h.run_steps(2);
        set_slider(&mut h, DAMPING_SLIDER, 2.75);
        h.state_mut().autosave_now();
        h.state_mut().on_exit();
    }
    assert!(dir.join("autosave.json").exists());
    let mut h = harness(app_with(synthetic(1), &dir));
    h.run_steps(2);
    assert!(h.state().restore_offered());
    click(&mut h, "Restore autosave");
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
        click(&mut h, "Response");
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
    set_slider(&mut h, DAMPING_SLIDER, 1.9);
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
    set_slider(&mut h, DAMPING_SLIDER, 2.1);
    assert!(
        !h.state_mut().request_quit(),
        "unsaved changes: no immediate quit"
    );
    h.run_steps(2);
    h.get_by_label("Unsaved changes");
    click(&mut h, "Cancel");
    assert!(h.query_by_label("Unsaved changes").is_none());
    assert!(!h.state().quit_confirmed());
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
            click(&mut h, "Restore autosave");
            assert_eq!(h.state().setup().ecu.active_damping.gain, gain, "life {k}");
        }
        let gain = 0.25 + 0.5 * k as f64;
        set_slider(&mut h, DAMPING_SLIDER, gain);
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

#[test]
fn dcm_synthetic_export_and_import_from_the_file_menu_round_trip_and_undo() {
    let dir = temp_dir("dcm");
    let mut h = harness(app_with(synthetic(1), &dir));
    h.run_steps(2);
    // The File menu asks for the two dialogs (never opened in tests) …
    for item in ["Export calibration (DCM)…", "Import calibration (DCM)…"] {
        click_in_file_menu(&mut h, item);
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
    click(&mut h, "Undo");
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
