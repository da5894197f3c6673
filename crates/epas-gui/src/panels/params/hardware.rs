//! The vehicle and steering hardware parameters: collapsible sections (closed by default) of
//! labelled drag values, one row per field of the tables below (label with unit, the field,
//! its range).

use std::ops::RangeInclusive;

use epas_core::setup::{ColumnParams, SteeringParams, VehicleParams};

use super::drag_row_ui;

/// One editable field: its label with unit, where it is, its range.
type FieldRow<T> = (&'static str, fn(&mut T) -> &mut f64, RangeInclusive<f64>);

/// The vehicle's fields, in drawing order.
const VEHICLE_ROWS: [FieldRow<VehicleParams>; 26] = [
    ("Mass [kg]", |v| &mut v.mass_kg, 500.0..=5000.0),
    ("Wheelbase [m]", |v| &mut v.wheelbase_m, 1.5..=4.5),
    (
        "CoG to front axle [m]",
        |v| &mut v.cog_to_front_axle_m,
        0.3..=4.0,
    ),
    ("CoG height [m]", |v| &mut v.cog_height_m, 0.2..=1.5),
    ("Track front [m]", |v| &mut v.track_front_m, 1.0..=2.2),
    ("Track rear [m]", |v| &mut v.track_rear_m, 1.0..=2.2),
    (
        "Yaw inertia [kg·m²]",
        |v| &mut v.yaw_inertia_kgm2,
        300.0..=15000.0,
    ),
    (
        "Roll inertia [kg·m²]",
        |v| &mut v.roll_inertia_kgm2,
        50.0..=5000.0,
    ),
    (
        "Unsprung mass front [kg]",
        |v| &mut v.unsprung_mass_front_kg,
        10.0..=400.0,
    ),
    (
        "Unsprung mass rear [kg]",
        |v| &mut v.unsprung_mass_rear_kg,
        10.0..=400.0,
    ),
    (
        "Unsprung CoG height [m]",
        |v| &mut v.unsprung_cog_height_m,
        0.1..=0.8,
    ),
    (
        "Roll centre height front [m]",
        |v| &mut v.roll_centre_height_front_m,
        -0.2..=0.6,
    ),
    (
        "Roll centre height rear [m]",
        |v| &mut v.roll_centre_height_rear_m,
        -0.2..=0.6,
    ),
    (
        "Roll stiffness front [N·m/rad]",
        |v| &mut v.roll_stiffness_front_nm_per_rad,
        1e3..=5e5,
    ),
    (
        "Roll stiffness rear [N·m/rad]",
        |v| &mut v.roll_stiffness_rear_nm_per_rad,
        1e3..=5e5,
    ),
    (
        "Roll damping front [N·m·s/rad]",
        |v| &mut v.roll_damping_front_nms_per_rad,
        0.0..=5e4,
    ),
    (
        "Roll damping rear [N·m·s/rad]",
        |v| &mut v.roll_damping_rear_nms_per_rad,
        0.0..=5e4,
    ),
    (
        "Compliance steer front [deg/kN]",
        |v| &mut v.compliance_steer_front_deg_per_kn,
        -1.0..=1.0,
    ),
    (
        "Compliance steer rear [deg/kN]",
        |v| &mut v.compliance_steer_rear_deg_per_kn,
        -1.0..=1.0,
    ),
    (
        "Roll steer front [deg/deg]",
        |v| &mut v.roll_steer_front_deg_per_deg,
        -0.5..=0.5,
    ),
    (
        "Roll steer rear [deg/deg]",
        |v| &mut v.roll_steer_rear_deg_per_deg,
        -0.5..=0.5,
    ),
    ("Drag area [m²]", |v| &mut v.drag_area_m2, 0.0..=3.0),
    (
        "Air density [kg/m³]",
        |v| &mut v.air_density_kg_per_m3,
        0.8..=1.5,
    ),
    (
        "Speed control Kp [N/(m/s)]",
        |v| &mut v.speed_controller.kp_n_per_mps,
        0.0..=50_000.0,
    ),
    (
        "Speed control Ki [N/m]",
        |v| &mut v.speed_controller.ki_n_per_m,
        0.0..=50_000.0,
    ),
    (
        "Speed control max force [N]",
        |v| &mut v.speed_controller.max_force_n,
        0.0..=50_000.0,
    ),
];

/// The steering hardware's fields (rack friction included), in drawing order.
const STEERING_ROWS: [FieldRow<SteeringParams>; 23] = [
    (
        "Torsion bar stiffness [N·m/deg]",
        |s| &mut s.torsion_bar_stiffness_nm_per_deg,
        0.5..=10.0,
    ),
    (
        "Torsion bar damping [N·m·s/rad]",
        |s| &mut s.torsion_bar_damping_nms_per_rad,
        0.0..=2.0,
    ),
    (
        "Rack travel per rev [mm]",
        |s| &mut s.rack_travel_per_rev_mm,
        20.0..=120.0,
    ),
    ("Steering arm [m]", |s| &mut s.steering_arm_m, 0.05..=0.4),
    ("Rack mass [kg]", |s| &mut s.rack_mass_kg, 0.5..=40.0),
    (
        "Pinion inertia [kg·m²]",
        |s| &mut s.pinion_inertia_kgm2,
        0.0..=0.05,
    ),
    (
        "Kingpin inertia [kg·m²]",
        |s| &mut s.kingpin_inertia_kgm2,
        0.0..=10.0,
    ),
    (
        "Motor inertia [kg·m²]",
        |s| &mut s.motor_inertia_kgm2,
        0.0..=0.01,
    ),
    ("Belt ratio [-]", |s| &mut s.belt_ratio, 0.5..=10.0),
    (
        "Ball-screw lead [mm]",
        |s| &mut s.ballscrew_lead_mm,
        1.0..=20.0,
    ),
    (
        "Assist efficiency [-]",
        |s| &mut s.assist_efficiency,
        0.1..=1.0,
    ),
    (
        "Rack damping [N·s/m]",
        |s| &mut s.rack_damping_ns_per_m,
        0.0..=10_000.0,
    ),
    (
        "Motor damping [N·m·s/rad]",
        |s| &mut s.motor_damping_nms_per_rad,
        0.0..=0.01,
    ),
    ("Caster trail [m]", |s| &mut s.caster_trail_m, -0.05..=0.1),
    ("Scrub radius [m]", |s| &mut s.scrub_radius_m, -0.1..=0.1),
    ("Jacking [m/rad]", |s| &mut s.jacking_m_per_rad, -0.5..=0.5),
    (
        "Rack Coulomb friction [N]",
        |s| &mut s.friction.coulomb_n,
        0.0..=2000.0,
    ),
    (
        "Rack static friction [N]",
        |s| &mut s.friction.static_n,
        0.0..=2000.0,
    ),
    (
        "Stribeck velocity [m/s]",
        |s| &mut s.friction.stribeck_velocity_mps,
        1e-5..=0.05,
    ),
    (
        "Bristle stiffness [N/m]",
        |s| &mut s.friction.bristle_stiffness_n_per_m,
        1e4..=1e8,
    ),
    (
        "Bristle damping [N·s/m]",
        |s| &mut s.friction.bristle_damping_ns_per_m,
        0.0..=1e6,
    ),
    (
        "Bristle damping velocity [m/s]",
        |s| &mut s.friction.bristle_damping_velocity_mps,
        1e-5..=0.05,
    ),
    (
        "Friction viscous [N·s/m]",
        |s| &mut s.friction.viscous_ns_per_m,
        0.0..=10_000.0,
    ),
];

/// The upper column's fields, in drawing order (shown when the column is modelled).
const COLUMN_ROWS: [FieldRow<ColumnParams>; 4] = [
    (
        "Steering wheel inertia [kg·m²]",
        |c| &mut c.steering_wheel_inertia_kgm2,
        0.0..=0.2,
    ),
    ("Column friction [N·m]", |c| &mut c.friction_nm, 0.0..=2.0),
    (
        "Column friction velocity [rad/s]",
        |c| &mut c.friction_velocity_rad_s,
        1e-4..=1.0,
    ),
    (
        "Column damping [N·m·s/rad]",
        |c| &mut c.damping_nms_per_rad,
        0.0..=1.0,
    ),
];

/// A striped two-column grid of `rows` of `params`.
fn field_grid_ui<T>(ui: &mut egui::Ui, id: &str, params: &mut T, rows: &[FieldRow<T>]) {
    egui::Grid::new(id)
        .num_columns(2)
        .striped(true)
        .show(ui, |ui| {
            for (label, field, range) in rows {
                drag_row_ui(ui, label, field(params), range.clone());
            }
        });
}

/// The vehicle parameters, collapsible (closed by default).
pub fn vehicle_ui(ui: &mut egui::Ui, vehicle: &mut VehicleParams) {
    egui::CollapsingHeader::new("Vehicle")
        .id_salt("vehicle-section")
        .show(ui, |ui| {
            field_grid_ui(ui, "vehicle-grid", vehicle, &VEHICLE_ROWS)
        });
}

/// The steering hardware parameters, collapsible (closed by default).
pub fn steering_ui(ui: &mut egui::Ui, steering: &mut SteeringParams) {
    egui::CollapsingHeader::new("Steering")
        .id_salt("steering-section")
        .show(ui, |ui| {
            field_grid_ui(ui, "steering-grid", steering, &STEERING_ROWS);
            ui.checkbox(
                &mut steering.column.enabled,
                "Model the upper column (rim torque)",
            );
            if steering.column.enabled {
                field_grid_ui(ui, "column-grid", &mut steering.column, &COLUMN_ROWS);
            }
        });
}
