//! Validation of the `steering` section: torsion bar, rack and gear, friction and column.

use super::super::params::SteeringParams;
use super::checker::{Checker, at};

/// The steering section, in field order.
pub(super) fn check_steering(c: &mut Checker, s: &SteeringParams) {
    let p = "steering";
    c.positive(
        &at(p, "torsion_bar_stiffness_nm_per_deg"),
        s.torsion_bar_stiffness_nm_per_deg,
    );
    c.non_negative(
        &at(p, "torsion_bar_damping_nms_per_rad"),
        s.torsion_bar_damping_nms_per_rad,
    );
    c.positive(&at(p, "rack_travel_per_rev_mm"), s.rack_travel_per_rev_mm);
    c.positive(&at(p, "steering_arm_m"), s.steering_arm_m);
    c.positive(&at(p, "rack_mass_kg"), s.rack_mass_kg);
    c.non_negative(&at(p, "pinion_inertia_kgm2"), s.pinion_inertia_kgm2);
    c.non_negative(&at(p, "kingpin_inertia_kgm2"), s.kingpin_inertia_kgm2);
    c.non_negative(&at(p, "motor_inertia_kgm2"), s.motor_inertia_kgm2);
    c.positive(&at(p, "belt_ratio"), s.belt_ratio);
    c.positive(&at(p, "ballscrew_lead_mm"), s.ballscrew_lead_mm);
    c.require(
        s.assist_efficiency > 0.0 && s.assist_efficiency <= 1.0,
        &at(p, "assist_efficiency"),
        "a number in (0, 1]",
        s.assist_efficiency,
    );
    c.non_negative(&at(p, "rack_damping_ns_per_m"), s.rack_damping_ns_per_m);
    c.non_negative(
        &at(p, "motor_damping_nms_per_rad"),
        s.motor_damping_nms_per_rad,
    );
    c.finite(&at(p, "caster_trail_m"), s.caster_trail_m);
    c.finite(&at(p, "scrub_radius_m"), s.scrub_radius_m);
    c.finite(&at(p, "jacking_m_per_rad"), s.jacking_m_per_rad);

    let f = &s.friction;
    let p = "steering.friction";
    if c.non_negative(&at(p, "coulomb_n"), f.coulomb_n) && c.finite(&at(p, "static_n"), f.static_n)
    {
        c.require(
            f.static_n >= f.coulomb_n,
            &at(p, "static_n"),
            format!("a number >= coulomb_n ({})", f.coulomb_n),
            f.static_n,
        );
    }
    c.positive(&at(p, "stribeck_velocity_mps"), f.stribeck_velocity_mps);
    c.positive(
        &at(p, "bristle_stiffness_n_per_m"),
        f.bristle_stiffness_n_per_m,
    );
    c.non_negative(
        &at(p, "bristle_damping_ns_per_m"),
        f.bristle_damping_ns_per_m,
    );
    c.positive(
        &at(p, "bristle_damping_velocity_mps"),
        f.bristle_damping_velocity_mps,
    );
    c.non_negative(&at(p, "viscous_ns_per_m"), f.viscous_ns_per_m);

    let col = &s.column;
    let p = "steering.column";
    c.positive(
        &at(p, "steering_wheel_inertia_kgm2"),
        col.steering_wheel_inertia_kgm2,
    );
    c.non_negative(&at(p, "friction_nm"), col.friction_nm);
    c.positive(
        &at(p, "friction_velocity_rad_s"),
        col.friction_velocity_rad_s,
    );
    c.non_negative(&at(p, "damping_nms_per_rad"), col.damping_nms_per_rad);
}
