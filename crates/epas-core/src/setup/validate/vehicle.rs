//! Validation of the `vehicle` section: masses, geometry, roll and the speed controller.

use super::super::params::VehicleParams;
use super::checker::{Checker, at};

/// The vehicle section, in field order.
pub(super) fn check_vehicle(c: &mut Checker, v: &VehicleParams) {
    let p = "vehicle";
    c.positive(&at(p, "mass_kg"), v.mass_kg);
    if c.positive(&at(p, "wheelbase_m"), v.wheelbase_m)
        && c.finite(&at(p, "cog_to_front_axle_m"), v.cog_to_front_axle_m)
    {
        c.require(
            v.cog_to_front_axle_m > 0.0 && v.cog_to_front_axle_m < v.wheelbase_m,
            &at(p, "cog_to_front_axle_m"),
            format!("a number in (0, wheelbase_m = {})", v.wheelbase_m),
            v.cog_to_front_axle_m,
        );
    }
    c.positive(&at(p, "cog_height_m"), v.cog_height_m);
    c.positive(&at(p, "track_front_m"), v.track_front_m);
    c.positive(&at(p, "track_rear_m"), v.track_rear_m);
    c.positive(&at(p, "yaw_inertia_kgm2"), v.yaw_inertia_kgm2);
    c.positive(&at(p, "roll_inertia_kgm2"), v.roll_inertia_kgm2);
    let uf = c.positive(&at(p, "unsprung_mass_front_kg"), v.unsprung_mass_front_kg);
    let ur = c.positive(&at(p, "unsprung_mass_rear_kg"), v.unsprung_mass_rear_kg);
    if uf && ur && v.mass_kg.is_finite() {
        // The sprung mass m − m_uf − m_ur carries the roll DOF.
        let unsprung = v.unsprung_mass_front_kg + v.unsprung_mass_rear_kg;
        if unsprung >= v.mass_kg {
            c.push(
                &at(p, "unsprung_mass_rear_kg"),
                format!(
                    "unsprung_mass_front_kg + unsprung_mass_rear_kg < mass_kg ({})",
                    v.mass_kg
                ),
                format!("a sum of {unsprung}"),
            );
        }
    }
    c.positive(&at(p, "unsprung_cog_height_m"), v.unsprung_cog_height_m);
    c.finite(
        &at(p, "roll_centre_height_front_m"),
        v.roll_centre_height_front_m,
    );
    c.finite(
        &at(p, "roll_centre_height_rear_m"),
        v.roll_centre_height_rear_m,
    );
    let kf = c.non_negative(
        &at(p, "roll_stiffness_front_nm_per_rad"),
        v.roll_stiffness_front_nm_per_rad,
    );
    let kr = c.non_negative(
        &at(p, "roll_stiffness_rear_nm_per_rad"),
        v.roll_stiffness_rear_nm_per_rad,
    );
    if kf && kr && v.roll_stiffness_front_nm_per_rad + v.roll_stiffness_rear_nm_per_rad <= 0.0 {
        c.push(
            &at(p, "roll_stiffness_front_nm_per_rad"),
            "a total roll stiffness (front + rear) > 0",
            "0 at both axles",
        );
    }
    c.non_negative(
        &at(p, "roll_damping_front_nms_per_rad"),
        v.roll_damping_front_nms_per_rad,
    );
    c.non_negative(
        &at(p, "roll_damping_rear_nms_per_rad"),
        v.roll_damping_rear_nms_per_rad,
    );
    c.finite(
        &at(p, "compliance_steer_front_deg_per_kn"),
        v.compliance_steer_front_deg_per_kn,
    );
    c.finite(
        &at(p, "compliance_steer_rear_deg_per_kn"),
        v.compliance_steer_rear_deg_per_kn,
    );
    c.finite(
        &at(p, "roll_steer_front_deg_per_deg"),
        v.roll_steer_front_deg_per_deg,
    );
    c.finite(
        &at(p, "roll_steer_rear_deg_per_deg"),
        v.roll_steer_rear_deg_per_deg,
    );
    c.non_negative(&at(p, "drag_area_m2"), v.drag_area_m2);
    c.non_negative(&at(p, "air_density_kg_per_m3"), v.air_density_kg_per_m3);
    let s = &v.speed_controller;
    let p = "vehicle.speed_controller";
    c.non_negative(&at(p, "kp_n_per_mps"), s.kp_n_per_mps);
    c.non_negative(&at(p, "ki_n_per_m"), s.ki_n_per_m);
    c.positive(&at(p, "max_force_n"), s.max_force_n);
}
