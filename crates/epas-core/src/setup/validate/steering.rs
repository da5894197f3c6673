//! Validation of the `steering` section: torsion bar, rack and gear, friction and column.

use super::super::Setup;
use super::checker::{Checker, at};

/// The steering section, in field order.
pub(super) fn check_steering(c: &mut Checker, setup: &Setup) {
    let s = &setup.steering;
    let p = "steering";
    c.param(setup, "steering.torsion_bar_stiffness_nm_per_deg");
    c.param(setup, "steering.torsion_bar_damping_nms_per_rad");
    c.param(setup, "steering.rack_travel_per_rev_mm");
    c.param(setup, "steering.steering_arm_m");
    c.param(setup, "steering.rack_mass_kg");
    c.param(setup, "steering.pinion_inertia_kgm2");
    c.param(setup, "steering.kingpin_inertia_kgm2");
    c.param(setup, "steering.motor_inertia_kgm2");
    c.param(setup, "steering.belt_ratio");
    c.param(setup, "steering.ballscrew_lead_mm");
    c.require(
        s.assist_efficiency > 0.0 && s.assist_efficiency <= 1.0,
        &at(p, "assist_efficiency"),
        "a number in (0, 1]",
        s.assist_efficiency,
    );
    c.param(setup, "steering.rack_damping_ns_per_m");
    c.param(setup, "steering.motor_damping_nms_per_rad");
    c.param(setup, "steering.caster_trail_m");
    c.param(setup, "steering.scrub_radius_m");
    c.param(setup, "steering.jacking_m_per_rad");

    let f = &s.friction;
    let p = "steering.friction";
    if c.param(setup, "steering.friction.coulomb_n") && c.param(setup, "steering.friction.static_n")
    {
        c.require(
            f.static_n >= f.coulomb_n,
            &at(p, "static_n"),
            format!("a number >= coulomb_n ({})", f.coulomb_n),
            f.static_n,
        );
    }
    c.param(setup, "steering.friction.stribeck_velocity_mps");
    c.param(setup, "steering.friction.bristle_stiffness_n_per_m");
    c.param(setup, "steering.friction.bristle_damping_ns_per_m");
    c.param(setup, "steering.friction.bristle_damping_velocity_mps");
    c.param(setup, "steering.friction.viscous_ns_per_m");

    c.param(setup, "steering.column.steering_wheel_inertia_kgm2");
    c.param(setup, "steering.column.friction_nm");
    c.param(setup, "steering.column.friction_velocity_rad_s");
    c.param(setup, "steering.column.damping_nms_per_rad");
}
