//! Friction and inertia compensation (docs/model.md §4.5 item 5): the sign, size and fading
//! of each against the ECU ticked directly, and no limit cycle when there is no friction.

use epas_tuner::model::ecu::{EcuInputs, EcuOutput};
use epas_tuner::setup::Setup;
use epas_tuner::sim::engine::{Model, RunSpec, simulate};

use crate::{col, frictionless, held_20_deg_spread, sedan, weave};

/// Ticks a fresh ECU of `s` at 100 km/h for `n` ms with the steering-wheel estimate
/// θ_s(t) = θ_p(t) (no twist change) and a constant torsion-bar torque; returns the last output.
fn tick_ecu(s: &Setup, torque_nm: f64, n: usize, pinion_rad: impl Fn(f64) -> f64) -> EcuOutput {
    let model = Model::new(s, None).expect("model");
    let mut ecu = model.ecu();
    let mut out = EcuOutput::default();
    for k in 0..n {
        let t = k as f64 * 1e-3;
        out = ecu.tick(&EcuInputs {
            torque_nm,
            pinion_angle_rad: pinion_rad(t),
            pinion_rate_rad_s: 0.0,
            speed_mps: 100.0 / 3.6,
        });
    }
    out
}

#[test]
fn friction_compensation_has_the_sign_of_the_steering_rate_and_its_documented_magnitude() {
    let s = sedan();
    let fc = &s.ecu.friction_compensation;
    let t0 = epas_tuner::model::util::interp_clamped(
        &fc.speeds_kph.iter().map(|v| v / 3.6).collect::<Vec<_>>(),
        &fc.torque_nm,
        100.0 / 3.6,
    );
    assert!(t0 > 0.0, "the default car compensates friction at 100 km/h");
    let rate = 0.25; // rad/s, a 14 deg/s ramp
    let expect = t0 * (rate / fc.rate_scale_rad_s).tanh();
    let left = tick_ecu(&s, 0.0, 500, |t| rate * t);
    let right = tick_ecu(&s, 0.0, 500, |t| -rate * t);
    assert!(
        (left.friction_comp_nm - expect).abs() < 1e-6 * expect,
        "{} vs {expect}",
        left.friction_comp_nm
    );
    assert_eq!(right.friction_comp_nm, -left.friction_comp_nm);
    // Held still it is exactly zero: nothing is pushed that the driver does not steer.
    let held = tick_ecu(&s, 1.0, 500, |_| 0.1);
    assert_eq!(held.friction_comp_nm, 0.0);
}

#[test]
fn friction_compensation_fades_with_hands_on_torque_and_scales_with_the_bst_factor() {
    let mut s = sedan();
    let rate = 0.25;
    let free = tick_ecu(&s, 0.0, 500, |t| rate * t).friction_comp_nm;
    let fade = s.ecu.friction_compensation.fade_torque_nm;
    let at_fade = tick_ecu(&s, fade, 500, |t| rate * t).friction_comp_nm;
    assert!(
        (at_fade - 0.5 * free).abs() < 1e-9,
        "{at_fade} vs half of {free}"
    );
    // The compensation belongs to the assist path: BST x 0 turns it off, BST x 2 doubles it
    // up to its output limit.
    s.ecu.bst.gain = 0.0;
    assert_eq!(tick_ecu(&s, 0.0, 500, |t| rate * t).friction_comp_nm, 0.0);
    s.ecu.bst.gain = 2.0;
    let doubled = tick_ecu(&s, 0.0, 500, |t| rate * t).friction_comp_nm;
    let tanh = (rate / s.ecu.friction_compensation.rate_scale_rad_s).tanh();
    let limit = s.ecu.friction_compensation.max_torque_nm;
    let expect = (2.0 * free / tanh).min(limit) * tanh;
    assert!((doubled - expect).abs() < 1e-9, "{doubled} vs {expect}");
    s.ecu.friction_compensation.gain = 10.0;
    let capped = tick_ecu(&s, 0.0, 500, |t| rate * t).friction_comp_nm;
    assert!(
        (capped - limit * tanh).abs() < 1e-9,
        "{capped} vs limit {limit}"
    );
}

#[test]
fn inertia_compensation_is_the_inertia_times_the_steering_acceleration() {
    let s = sedan();
    let ic = &s.ecu.inertia_compensation;
    let j = epas_tuner::model::util::interp_clamped(
        &ic.speeds_kph.iter().map(|v| v / 3.6).collect::<Vec<_>>(),
        &ic.inertia_kgm2,
        100.0 / 3.6,
    );
    let alpha = 3.0; // rad/s²
    let out = tick_ecu(&s, 0.0, 1500, |t| 0.5 * alpha * t * t);
    assert!(
        (out.inertia_comp_nm - j * alpha).abs() < 1e-3 * j * alpha,
        "{} vs {}",
        out.inertia_comp_nm,
        j * alpha
    );
    let reversed = tick_ecu(&s, 0.0, 1500, |t| -0.5 * alpha * t * t);
    assert!((reversed.inertia_comp_nm + out.inertia_comp_nm).abs() < 1e-12);
}

#[test]
fn compensation_cannot_limit_cycle_at_zero_rack_friction() {
    // With no friction to compensate, twice the default compensation on a held and on a
    // weaving wheel must settle: the compensations follow the driver's steering, not the rack.
    let mut s = frictionless(sedan());
    s.ecu.friction_compensation.gain = 2.0;
    s.ecu.inertia_compensation.gain = 2.0;
    let model = Model::new(&s, None).expect("model");
    let spread = held_20_deg_spread(&model);
    assert!(
        spread < 0.01,
        "held: SWT spread {spread:.4} N m in the last second"
    );

    let trace = simulate(&model, &RunSpec::at_speed(100.0), &mut weave(10.0)).expect("runs");
    let t = col(&trace, "t_s");
    let swt = col(&trace, "swt_nm");
    let start = t.iter().position(|&x| x >= 6.0).expect("long enough");
    let end = t.iter().position(|&x| x >= 21.0).unwrap_or(t.len());
    let per_cycle =
        epas_tuner::metrics::smoothness::extrema_per_cycle(&t[start..end], &swt[start..end], 0.2)
            .expect("checkable")
            .per_cycle;
    assert!(
        per_cycle <= 2.5,
        "weave at zero friction: {per_cycle} extrema per cycle"
    );
}
