//! The shared settle (`sim::engine::settle` and `simulate_from`): a run continued from the
//! straight-ahead start of its speed must be the run simulated from rest, bit for bit, for every
//! manoeuvre of the plan; where the start does not apply (another speed, another model, an input
//! that steers during the settle, a coast that begins inside it) the run falls back to rest and is
//! still the same.

use epas_tuner::manoeuvre::inputs::{Hold, Ramp, SineWithDwell, Sweep, SweepInput, Weave};
use epas_tuner::sim::Trace;
use epas_tuner::sim::engine::{
    Model, RunSpec, SettledStart, SpeedMode, SteerInput, settle, settle_steps, simulate,
    simulate_from,
};

fn model() -> Model {
    let setup = epas_tuner::setup::load::default_setup().expect("embedded preset is valid");
    Model::new(&setup, None).expect("the default model")
}

/// Every sample of every channel, compared by bits (so −0.0 against 0.0 or a NaN would show).
fn assert_bit_identical(label: &str, a: &Trace, b: &Trace) {
    assert_eq!(a.len(), b.len(), "{label}: sample count");
    assert!(a.len() > 100, "{label}: a real run has samples");
    for (ca, cb) in a.channels().iter().zip(b.channels()) {
        assert_eq!(ca.name, cb.name, "{label}");
        for (k, (x, y)) in ca.data.iter().zip(&cb.data).enumerate() {
            assert_eq!(
                x.to_bits(),
                y.to_bits(),
                "{label}: {} sample {k}: {x} from rest, {y} continued",
                ca.name
            );
        }
    }
}

fn three_s(model: &Model, speed_kph: f64) -> SettledStart<'_> {
    let steps = settle_steps(model.options().step_s, 3.0, None);
    settle(model, &RunSpec::at_speed(speed_kph), steps).expect("a straight settle runs")
}

fn weave() -> Weave {
    Weave {
        amplitude_deg: 20.0,
        freq_hz: 0.2,
        cycles: 2,
        fade_in_cycles: 1,
        settle_s: 3.0,
    }
}

fn sweep() -> SweepInput {
    Sweep {
        amplitude_deg: 15.0,
        start_hz: 0.2,
        end_hz: 3.0,
        sweep_s: 8.0,
        taper_s: 1.0,
        settle_s: 3.0,
        rest_s: 1.0,
    }
    .input()
}

fn swd() -> SineWithDwell {
    SineWithDwell {
        amplitude_deg: 90.0,
        sign: 1.0,
        freq_hz: 0.7,
        dwell_s: 0.5,
        settle_s: 3.0,
        after_s: 1.0,
    }
}

/// Runs `make()` from rest and from `start`, checks both give the same trace, and that the start
/// was used (`applies`) or not.
fn same_both_ways(
    label: &str,
    model: &Model,
    run: &RunSpec,
    start: &SettledStart<'_>,
    applies: bool,
    make: &dyn Fn() -> Box<dyn SteerInput>,
) -> Trace {
    assert_eq!(
        start.applies_to(model, run, make().as_ref()),
        applies,
        "{label}: whether the start is used"
    );
    let from_rest = simulate(model, run, make().as_mut()).expect("runs from rest");
    let continued =
        simulate_from(model, run, make().as_mut(), Some(start)).expect("runs from the start");
    assert_bit_identical(label, &from_rest, &continued);
    from_rest
}

#[test]
fn every_manoeuvre_continued_from_the_settle_is_the_run_from_rest() {
    let model = model();
    let start = three_s(&model, 100.0);
    assert_eq!(start.steps(), 3001, "k = 0..=3000 are at t ≤ 3 s");
    let run = RunSpec::at_speed(100.0);
    let ramp = || -> Box<dyn SteerInput> { Box::new(Ramp::new(1.0, 13.5, 3.0, 0.5, 60.0, 1.0)) };
    let trace = same_both_ways("ramp", &model, &run, &start, true, &ramp);
    // The ramp reacts to the car (its stop rule reads ay): it stopped, after the settle.
    let ay = trace.get("ay_g").expect("ay");
    assert!(
        ay.iter().any(|a| a.abs() >= 0.5),
        "the ramp reached its stop"
    );
    same_both_ways("weave", &model, &run, &start, true, &|| Box::new(weave()));
    // A coarser record interval takes every tenth row of the settle.
    let every_10_ms = RunSpec {
        record_interval_s: Some(0.01),
        ..RunSpec::at_speed(100.0)
    };
    same_both_ways("sweep", &model, &every_10_ms, &start, true, &|| {
        Box::new(sweep())
    });
}

#[test]
fn a_coast_from_the_end_of_the_settle_uses_one_step_less() {
    let model = model();
    let h = model.options().step_s;
    // The sine with dwell coasts from t = settle_s: the step at exactly 3 s already coasts.
    let steps = settle_steps(h, 3.0, Some(3.0));
    assert_eq!(steps, 3000);
    let run = RunSpec {
        speed_mode: SpeedMode::CoastFrom { t_s: 3.0 },
        ..RunSpec::at_speed(80.0)
    };
    let start = settle(&model, &RunSpec::at_speed(80.0), steps).expect("settles");
    same_both_ways("swd", &model, &run, &start, true, &|| Box::new(swd()));
    // The longer, held settle does not apply to the coasting run: it falls back to rest, and
    // the result is still the same.
    let longer = three_s(&model, 80.0);
    same_both_ways("swd, longer settle", &model, &run, &longer, false, &|| {
        Box::new(swd())
    });
}

#[test]
fn a_start_that_does_not_fit_the_run_is_not_used() {
    let model = model();
    let start = three_s(&model, 100.0);
    // Steers at 1 s, inside the 3 s settle.
    let hold = || -> Box<dyn SteerInput> { Box::new(Hold::new(10.0, 4.0)) };
    same_both_ways(
        "hold",
        &model,
        &RunSpec::at_speed(100.0),
        &start,
        false,
        &hold,
    );
    // Another speed.
    same_both_ways(
        "weave at 80",
        &model,
        &RunSpec::at_speed(80.0),
        &start,
        false,
        &|| Box::new(weave()),
    );
    // Another model (a heavier car): its own run, not the default car's settle.
    let mut setup = epas_tuner::setup::load::default_setup().expect("preset");
    setup.vehicle.mass_kg *= 1.2;
    let heavy = Model::new(&setup, None).expect("the heavy model");
    same_both_ways(
        "heavy car",
        &heavy,
        &RunSpec::at_speed(100.0),
        &start,
        false,
        &|| Box::new(weave()),
    );
    // A sanity check that the comparison can fail: the heavy car's run is not the default's.
    let a = simulate(&model, &RunSpec::at_speed(100.0), &mut weave()).expect("runs");
    let b = simulate(&heavy, &RunSpec::at_speed(100.0), &mut weave()).expect("runs");
    assert_ne!(a.get("swt_nm"), b.get("swt_nm"));
}

#[test]
fn settle_steps_counts_the_steps_at_or_before_the_end_of_the_settle() {
    assert_eq!(settle_steps(1e-3, 3.0, None), 3001);
    assert_eq!(settle_steps(1e-3, 0.0, None), 1);
    assert_eq!(settle_steps(1e-3, 0.0005, None), 1);
    assert_eq!(settle_steps(1e-3, 2.9995, None), 3000);
    assert_eq!(settle_steps(0.5e-3, 1.0, None), 2001);
    assert_eq!(settle_steps(1e-3, 3.0, Some(1.0)), 1000);
    assert_eq!(settle_steps(1e-3, -1.0, None), 0);
    assert_eq!(settle_steps(1e-3, f64::NEG_INFINITY, None), 0);
    assert_eq!(settle_steps(1e-3, f64::NAN, None), 0);
    // Longer than any run: no start, and no overflow of the step count.
    assert_eq!(settle_steps(1e-3, 1e300, None), 0);
    assert_eq!(settle_steps(1e-300, 1.0, None), 0);
}
