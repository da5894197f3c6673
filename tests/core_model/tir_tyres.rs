//! A preset's tyres from a `.tir` file: an absolute path, and a path relative to the preset's
//! folder that resolves only with that folder.

use epas_tuner::manoeuvre::inputs::Hold;
use epas_tuner::sim::engine::{Model, RunSpec, simulate};

use crate::{last, sedan};

#[test]
fn a_preset_can_take_its_tyres_from_a_tir_file() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("presets/tyres");
    let mut s = sedan();
    let file = dir.join("Sedan_Pac02Tire.tir").display().to_string();
    s.tyres.front = epas_tuner::setup::TyreSource::TirFile(file.clone());
    s.tyres.rear = epas_tuner::setup::TyreSource::TirFile(file);
    let model = Model::new(&s, None).expect("the .tir file loads");
    // The Chrono copy has LFZO = 0.81, so its cornering stiffness differs from the inline set.
    let inline = Model::new(&sedan(), None)
        .expect("model")
        .static_cornering_stiffness()[0];
    let from_file = model.static_cornering_stiffness()[0];
    assert!(
        from_file < 0.0 && (from_file / inline - 1.0).abs() > 0.01,
        "{from_file} vs {inline}"
    );
    let trace =
        simulate(&model, &RunSpec::at_speed(100.0), &mut Hold::new(10.0, 4.0)).expect("runs");
    assert!(last(&trace, "ay_g") > 0.1);

    s.tyres.front = epas_tuner::setup::TyreSource::TirFile("no/such/file.tir".into());
    let err = Model::new(&s, None)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(
        err.contains("tyres.front") && err.contains("no/such/file.tir"),
        "{err}"
    );
}

#[test]
fn a_preset_beside_the_shipped_tyres_loads_them_by_relative_path() {
    // What a user writes in a preset saved in presets/: the path is resolved against the
    // preset's folder, and the file ships with the repository.
    let presets = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("presets");
    let mut s = sedan();
    let relative = epas_tuner::setup::TyreSource::TirFile("tyres/Sedan_Pac02Tire.tir".into());
    s.tyres.front = relative.clone();
    s.tyres.rear = relative;
    let model = Model::new(&s, Some(&presets)).expect("the shipped .tir loads from presets/");
    assert!(model.static_cornering_stiffness()[0] < 0.0);
    assert!(
        Model::new(&s, None).is_err(),
        "without the preset's folder the relative path must not resolve by accident"
    );
}
