//! docs/model.md §6.3 / §9.4 numerical and regression checks: the assist loop needs its
//! compensator, a mirrored input gives a mirrored car, halving the step barely moves the
//! on-centre torque, two runs are bit-identical, and a run too long for memory is refused.

use epas_tuner::manoeuvre::inputs::Hold;
use epas_tuner::sim::Trace;
use epas_tuner::sim::engine::{Model, RunSpec, SimError, simulate};

use crate::{col, held_20_deg_spread, sedan, weave};

#[test]
fn assist_loop_diverges_without_compensator_and_is_stable_with_it() {
    let mut s = sedan();
    s.steering.friction.coulomb_n = 1.0;
    s.steering.friction.static_n = 1.0;
    s.ecu.compensator.enabled = false;
    let model = Model::new(&s, None).expect("model");
    let result = simulate(&model, &RunSpec::at_speed(100.0), &mut Hold::new(20.0, 6.0));
    match result {
        Err(SimError::Diverged { state, t_s, .. }) => assert!(t_s > 1.0 && !state.is_empty()),
        other => panic!("expected divergence, got {:?}", other.map(|t| t.len())),
    }

    s.ecu.compensator.enabled = true;
    let model = Model::new(&s, None).expect("model");
    let spread = held_20_deg_spread(&model);
    assert!(
        spread < 0.01,
        "settled: SWT spread {spread:.4} N m in the last second"
    );
}

#[test]
fn mirrored_input_gives_mirrored_torque_and_yaw() {
    let model = Model::new(&sedan(), None).expect("model");
    let left = simulate(&model, &RunSpec::at_speed(100.0), &mut weave(12.0)).expect("runs");
    let right = simulate(&model, &RunSpec::at_speed(100.0), &mut weave(-12.0)).expect("runs");
    for name in ["swt_nm", "yaw_rate_dps", "ay_g", "rack_pos_mm"] {
        let (l, r) = (col(&left, name), col(&right, name));
        let scale = l.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let worst = l
            .iter()
            .zip(r)
            .fold(0.0_f64, |m, (a, b)| m.max((a + b).abs()));
        assert!(
            worst <= 1e-9 * scale,
            "{name}: asymmetry {worst:e} of {scale}"
        );
    }
}

/// SWT at the SWA zero crossings (mean magnitude), the on-centre torque level.
fn swt_at_zero_swa(trace: &Trace) -> f64 {
    let (t, swa, swt) = (
        col(trace, "t_s"),
        col(trace, "swa_deg"),
        col(trace, "swt_nm"),
    );
    let mut values = Vec::new();
    for i in 1..swa.len() {
        if t[i] > 6.0 && (swa[i - 1] < 0.0) != (swa[i] < 0.0) {
            let f = swa[i - 1] / (swa[i - 1] - swa[i]);
            values.push((swt[i - 1] + f * (swt[i] - swt[i - 1])).abs());
        }
    }
    values.iter().sum::<f64>() / values.len() as f64
}

#[test]
fn halving_the_step_changes_on_centre_torque_by_less_than_half_a_percent() {
    let coarse = sedan();
    let mut fine = sedan();
    fine.options.step_s = 0.0005;
    let a = simulate(
        &Model::new(&coarse, None).expect("model"),
        &RunSpec::at_speed(100.0),
        &mut weave(12.0),
    )
    .expect("runs");
    let b = simulate(
        &Model::new(&fine, None).expect("model"),
        &RunSpec::at_speed(100.0),
        &mut weave(12.0),
    )
    .expect("runs");
    let (ta, tb) = (swt_at_zero_swa(&a), swt_at_zero_swa(&b));
    assert!(ta > 0.1, "on-centre torque {ta}");
    assert!(
        ((ta - tb) / tb).abs() < 0.005,
        "h=1 ms {ta:.5} vs h=0.5 ms {tb:.5}"
    );
    assert!((a.dt_s() - b.dt_s()).abs() < 1e-12, "both record at 1 kHz");
}

#[test]
fn two_runs_are_bit_identical() {
    let model = Model::new(&sedan(), None).expect("model");
    let a = simulate(&model, &RunSpec::at_speed(100.0), &mut weave(12.0)).expect("runs");
    let b = simulate(&model, &RunSpec::at_speed(100.0), &mut weave(12.0)).expect("runs");
    assert_eq!(a, b);
}

#[test]
fn a_run_too_long_for_memory_is_refused_before_its_trace_is_allocated() {
    // 1e7 s at 1 kHz would be 1e10 samples × 17 channels: an allocator abort, not an error,
    // unless the engine sizes the trace first.
    let model = Model::new(&sedan(), None).expect("model");
    match simulate(&model, &RunSpec::at_speed(100.0), &mut Hold::new(10.0, 1e7)) {
        Err(SimError::TooLong {
            duration_s, max_s, ..
        }) => assert!(duration_s >= 1e7 && max_s == 600.0),
        other => panic!("expected a refusal, got {:?}", other.map(|t| t.len())),
    }
}
