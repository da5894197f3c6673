//! Validation of the `vehicle` section: masses, geometry, roll and the speed controller.

use super::super::Setup;
use super::checker::{Checker, at};

/// The vehicle section, in field order.
pub(super) fn check_vehicle(c: &mut Checker, setup: &Setup) {
    let v = &setup.vehicle;
    let p = "vehicle";
    c.param(setup, "vehicle.mass_kg");
    if c.param(setup, "vehicle.wheelbase_m") && c.param(setup, "vehicle.cog_to_front_axle_m") {
        c.require(
            v.cog_to_front_axle_m > 0.0 && v.cog_to_front_axle_m < v.wheelbase_m,
            &at(p, "cog_to_front_axle_m"),
            format!("a number in (0, wheelbase_m = {})", v.wheelbase_m),
            v.cog_to_front_axle_m,
        );
    }
    c.param(setup, "vehicle.cog_height_m");
    c.param(setup, "vehicle.track_front_m");
    c.param(setup, "vehicle.track_rear_m");
    c.param(setup, "vehicle.yaw_inertia_kgm2");
    c.param(setup, "vehicle.roll_inertia_kgm2");
    let uf = c.param(setup, "vehicle.unsprung_mass_front_kg");
    let ur = c.param(setup, "vehicle.unsprung_mass_rear_kg");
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
    c.param(setup, "vehicle.unsprung_cog_height_m");
    c.param(setup, "vehicle.roll_centre_height_front_m");
    c.param(setup, "vehicle.roll_centre_height_rear_m");
    let kf = c.param(setup, "vehicle.roll_stiffness_front_nm_per_rad");
    let kr = c.param(setup, "vehicle.roll_stiffness_rear_nm_per_rad");
    if kf && kr && v.roll_stiffness_front_nm_per_rad + v.roll_stiffness_rear_nm_per_rad <= 0.0 {
        c.push(
            &at(p, "roll_stiffness_front_nm_per_rad"),
            "a total roll stiffness (front + rear) > 0",
            "0 at both axles",
        );
    }
    c.param(setup, "vehicle.roll_damping_front_nms_per_rad");
    c.param(setup, "vehicle.roll_damping_rear_nms_per_rad");
    c.param(setup, "vehicle.compliance_steer_front_deg_per_kn");
    c.param(setup, "vehicle.compliance_steer_rear_deg_per_kn");
    c.param(setup, "vehicle.roll_steer_front_deg_per_deg");
    c.param(setup, "vehicle.roll_steer_rear_deg_per_deg");
    c.param(setup, "vehicle.drag_area_m2");
    c.param(setup, "vehicle.air_density_kg_per_m3");
    c.param(setup, "vehicle.speed_controller.kp_n_per_mps");
    c.param(setup, "vehicle.speed_controller.ki_n_per_m");
    c.param(setup, "vehicle.speed_controller.max_force_n");
}
