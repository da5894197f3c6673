//! Reference checks of the simulation core (docs/model.md §9): closed-form bicycle results in linear
//! mode, the steering bench, assist-loop stability, symmetry, convergence and determinism.
//! One test binary; a module per part of the model, and here the setups, inputs and trace
//! readers they share.

mod bench;
mod compensation;
mod linear;
mod numerics;
mod tir_tyres;

use epas_tuner::manoeuvre::inputs::{Hold, Weave};
use epas_tuner::setup::Setup;
use epas_tuner::sim::Trace;
use epas_tuner::sim::engine::{Model, RackLoad, RunSpec, simulate};

fn sedan() -> Setup {
    epas_tuner::setup::load::default_setup().expect("embedded preset is valid")
}

fn col<'a>(trace: &'a Trace, name: &str) -> &'a [f64] {
    trace.get(name).unwrap_or_else(|| panic!("channel {name}"))
}

fn last(trace: &Trace, name: &str) -> f64 {
    *col(trace, name).last().expect("samples")
}

/// Holds 20° at 100 km/h on `model` for 6 s, which must not diverge, and returns the spread
/// (max − min) of the steering-wheel torque over the last second: ~0 once the run has settled.
fn held_20_deg_spread(model: &Model) -> f64 {
    let trace =
        simulate(model, &RunSpec::at_speed(100.0), &mut Hold::new(20.0, 6.0)).expect("stable");
    let swt = col(&trace, "swt_nm");
    let tail = &swt[swt.len() - 1000..];
    let (lo, hi) = tail
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(*v), b.max(*v)));
    hi - lo
}

fn bench(stiffness_n_per_m: f64, assist: bool) -> RunSpec {
    RunSpec {
        rack_load: RackLoad::Spring { stiffness_n_per_m },
        assist,
        ..RunSpec::at_speed(100.0)
    }
}

fn frictionless(mut s: Setup) -> Setup {
    let f = &mut s.steering.friction;
    f.coulomb_n = 0.0;
    f.static_n = 0.0;
    f.viscous_ns_per_m = 0.0;
    s
}

/// The bench with no losses: no friction and no damping anywhere in the steering.
fn lossless(s: Setup) -> Setup {
    let mut s = frictionless(s);
    s.steering.rack_damping_ns_per_m = 0.0;
    s.steering.motor_damping_nms_per_rad = 0.0;
    s.steering.torsion_bar_damping_nms_per_rad = 0.0;
    s
}

fn weave(amp: f64) -> Weave {
    Weave {
        amplitude_deg: amp,
        freq_hz: 0.2,
        cycles: 4,
        fade_in_cycles: 1,
        settle_s: 1.0,
    }
}
