//! The parameter table: every number of a preset that has a bound, a GUI control or a DCM
//! name, written once. A row gives the field's path in the preset (`[]` standing for any
//! index), its unit, the largest magnitude validation allows, the label and range of its GUI
//! control, the key of its DCM name in the preset's `calibration` section, and the Rust field
//! itself. Validation and [`limits::param_max`](super::limits::param_max) read the bounds, the
//! GUI its controls from here, the GUI's tunable parameters their ranges, and the DCM mapping
//! its scalar names; `tests` below check that each row's field is the field at its path.
//!
//! Lower bounds stay with each check in `setup::validate` (> 0 or ≥ 0, with their cross-field
//! conditions). Each upper bound is generous for any road vehicle up to a light truck, so a
//! value beyond it is a unit slip (grams for kilograms, N·m/rad for N·m/deg) or a typo, and the
//! model is never run on it. Signed fields (roll centre heights, compliance and roll steer,
//! trail, scrub) are bounded in magnitude.

use super::Setup;
use super::limits::MAX_SPEED_KPH;

/// One parameter of a preset.
#[derive(Debug, Clone, Copy)]
pub struct Param {
    /// Its path in the preset, `[]` standing for any index: `ecu.bst.curves[].a`.
    pub path: &'static str,
    /// Its unit as the messages and labels write it (`-` for a ratio or gain).
    pub unit: &'static str,
    /// The largest magnitude a preset may hold, if the field has a bound.
    pub max: Option<f64>,
    /// The GUI control's label (without the unit; empty where the GUI composes its own).
    pub label: &'static str,
    /// The GUI control's range, if the GUI draws one (also a tunable parameter's allowed range).
    pub gui_range: Option<(f64, f64)>,
    /// The key of its DCM name in the preset's `calibration` section, if the DCM file has it.
    pub dcm_key: Option<&'static str>,
    /// The field in a [`Setup`], for a field at a fixed path (none for an indexed one).
    pub field: Option<fn(&mut Setup) -> &mut f64>,
}

impl Param {
    const fn new(path: &'static str, unit: &'static str) -> Self {
        Self {
            path,
            unit,
            max: None,
            label: "",
            gui_range: None,
            dcm_key: None,
            field: None,
        }
    }

    const fn max(mut self, max: f64) -> Self {
        self.max = Some(max);
        self
    }

    const fn gui(mut self, label: &'static str, lo: f64, hi: f64) -> Self {
        self.label = label;
        self.gui_range = Some((lo, hi));
        self
    }

    const fn dcm(mut self, key: &'static str) -> Self {
        self.dcm_key = Some(key);
        self
    }

    const fn field(mut self, field: fn(&mut Setup) -> &mut f64) -> Self {
        self.field = Some(field);
        self
    }

    /// The GUI's label with the unit: `Mass [kg]`.
    pub fn label_with_unit(&self) -> String {
        format!("{} [{}]", self.label, self.unit)
    }
}

/// Every parameter, in the order the GUI shows them within a section.
#[rustfmt::skip]
pub const PARAMS: &[Param] = &[
    Param::new("vehicle.mass_kg", "kg").max(10000.0)
        .gui("Mass", 500.0, 5000.0).field(|s| &mut s.vehicle.mass_kg),
    Param::new("vehicle.wheelbase_m", "m").max(6.0)
        .gui("Wheelbase", 1.5, 4.5).field(|s| &mut s.vehicle.wheelbase_m),
    Param::new("vehicle.cog_to_front_axle_m", "m").max(6.0)
        .gui("CoG to front axle", 0.3, 4.0).field(|s| &mut s.vehicle.cog_to_front_axle_m),
    Param::new("vehicle.cog_height_m", "m").max(3.0)
        .gui("CoG height", 0.2, 1.5).field(|s| &mut s.vehicle.cog_height_m),
    Param::new("vehicle.track_front_m", "m").max(3.0)
        .gui("Track front", 1.0, 2.2).field(|s| &mut s.vehicle.track_front_m),
    Param::new("vehicle.track_rear_m", "m").max(3.0)
        .gui("Track rear", 1.0, 2.2).field(|s| &mut s.vehicle.track_rear_m),
    Param::new("vehicle.yaw_inertia_kgm2", "kg·m²").max(100000.0)
        .gui("Yaw inertia", 300.0, 15000.0).field(|s| &mut s.vehicle.yaw_inertia_kgm2),
    Param::new("vehicle.roll_inertia_kgm2", "kg·m²").max(50000.0)
        .gui("Roll inertia", 50.0, 5000.0).field(|s| &mut s.vehicle.roll_inertia_kgm2),
    Param::new("vehicle.unsprung_mass_front_kg", "kg").max(2000.0)
        .gui("Unsprung mass front", 10.0, 400.0).field(|s| &mut s.vehicle.unsprung_mass_front_kg),
    Param::new("vehicle.unsprung_mass_rear_kg", "kg").max(2000.0)
        .gui("Unsprung mass rear", 10.0, 400.0).field(|s| &mut s.vehicle.unsprung_mass_rear_kg),
    Param::new("vehicle.unsprung_cog_height_m", "m").max(2.0)
        .gui("Unsprung CoG height", 0.1, 0.8).field(|s| &mut s.vehicle.unsprung_cog_height_m),
    Param::new("vehicle.roll_centre_height_front_m", "m").max(2.0)
        .gui("Roll centre height front", -0.2, 0.6).field(|s| &mut s.vehicle.roll_centre_height_front_m),
    Param::new("vehicle.roll_centre_height_rear_m", "m").max(2.0)
        .gui("Roll centre height rear", -0.2, 0.6).field(|s| &mut s.vehicle.roll_centre_height_rear_m),
    Param::new("vehicle.roll_stiffness_front_nm_per_rad", "N·m/rad").max(1e7)
        .gui("Roll stiffness front", 1e3, 5e5).field(|s| &mut s.vehicle.roll_stiffness_front_nm_per_rad),
    Param::new("vehicle.roll_stiffness_rear_nm_per_rad", "N·m/rad").max(1e7)
        .gui("Roll stiffness rear", 1e3, 5e5).field(|s| &mut s.vehicle.roll_stiffness_rear_nm_per_rad),
    Param::new("vehicle.roll_damping_front_nms_per_rad", "N·m·s/rad").max(1e6)
        .gui("Roll damping front", 0.0, 5e4).field(|s| &mut s.vehicle.roll_damping_front_nms_per_rad),
    Param::new("vehicle.roll_damping_rear_nms_per_rad", "N·m·s/rad").max(1e6)
        .gui("Roll damping rear", 0.0, 5e4).field(|s| &mut s.vehicle.roll_damping_rear_nms_per_rad),
    Param::new("vehicle.compliance_steer_front_deg_per_kn", "deg/kN").max(5.0)
        .gui("Compliance steer front", -1.0, 1.0).field(|s| &mut s.vehicle.compliance_steer_front_deg_per_kn),
    Param::new("vehicle.compliance_steer_rear_deg_per_kn", "deg/kN").max(5.0)
        .gui("Compliance steer rear", -1.0, 1.0).field(|s| &mut s.vehicle.compliance_steer_rear_deg_per_kn),
    Param::new("vehicle.roll_steer_front_deg_per_deg", "deg/deg").max(1.0)
        .gui("Roll steer front", -0.5, 0.5).field(|s| &mut s.vehicle.roll_steer_front_deg_per_deg),
    Param::new("vehicle.roll_steer_rear_deg_per_deg", "deg/deg").max(1.0)
        .gui("Roll steer rear", -0.5, 0.5).field(|s| &mut s.vehicle.roll_steer_rear_deg_per_deg),
    Param::new("vehicle.drag_area_m2", "m²").max(20.0)
        .gui("Drag area", 0.0, 3.0).field(|s| &mut s.vehicle.drag_area_m2),
    Param::new("vehicle.air_density_kg_per_m3", "kg/m³").max(2.0)
        .gui("Air density", 0.8, 1.5).field(|s| &mut s.vehicle.air_density_kg_per_m3),
    Param::new("vehicle.speed_controller.kp_n_per_mps", "N/(m/s)").max(1e6)
        .gui("Speed control Kp", 0.0, 50000.0).field(|s| &mut s.vehicle.speed_controller.kp_n_per_mps),
    Param::new("vehicle.speed_controller.ki_n_per_m", "N/m").max(1e6)
        .gui("Speed control Ki", 0.0, 50000.0).field(|s| &mut s.vehicle.speed_controller.ki_n_per_m),
    Param::new("vehicle.speed_controller.max_force_n", "N").max(1e5)
        .gui("Speed control max force", 0.0, 50000.0).field(|s| &mut s.vehicle.speed_controller.max_force_n),
    Param::new("tyres.front.coefficients.fnomin_n", "N").max(1e5),
    Param::new("tyres.rear.coefficients.fnomin_n", "N").max(1e5),
    Param::new("tyres.front.coefficients.unloaded_radius_m", "m").max(2.0),
    Param::new("tyres.rear.coefficients.unloaded_radius_m", "m").max(2.0),
    Param::new("steering.torsion_bar_stiffness_nm_per_deg", "N·m/deg").max(100.0)
        .gui("Torsion bar stiffness", 0.5, 10.0).field(|s| &mut s.steering.torsion_bar_stiffness_nm_per_deg),
    Param::new("steering.torsion_bar_damping_nms_per_rad", "N·m·s/rad").max(10.0)
        .gui("Torsion bar damping", 0.0, 2.0).field(|s| &mut s.steering.torsion_bar_damping_nms_per_rad),
    Param::new("steering.rack_travel_per_rev_mm", "mm").max(200.0)
        .gui("Rack travel per rev", 20.0, 120.0).field(|s| &mut s.steering.rack_travel_per_rev_mm),
    Param::new("steering.steering_arm_m", "m").max(0.5)
        .gui("Steering arm", 0.05, 0.4).field(|s| &mut s.steering.steering_arm_m),
    Param::new("steering.rack_mass_kg", "kg").max(100.0)
        .gui("Rack mass", 0.5, 40.0).field(|s| &mut s.steering.rack_mass_kg),
    Param::new("steering.pinion_inertia_kgm2", "kg·m²").max(1.0)
        .gui("Pinion inertia", 0.0, 0.05).field(|s| &mut s.steering.pinion_inertia_kgm2),
    Param::new("steering.kingpin_inertia_kgm2", "kg·m²").max(50.0)
        .gui("Kingpin inertia", 0.0, 10.0).field(|s| &mut s.steering.kingpin_inertia_kgm2),
    Param::new("steering.motor_inertia_kgm2", "kg·m²").max(0.1)
        .gui("Motor inertia", 0.0, 0.01).field(|s| &mut s.steering.motor_inertia_kgm2),
    Param::new("steering.belt_ratio", "-").max(20.0)
        .gui("Belt ratio", 0.5, 10.0).field(|s| &mut s.steering.belt_ratio),
    Param::new("steering.ballscrew_lead_mm", "mm").max(50.0)
        .gui("Ball-screw lead", 1.0, 20.0).field(|s| &mut s.steering.ballscrew_lead_mm),
    Param::new("steering.assist_efficiency", "-")
        .gui("Assist efficiency", 0.1, 1.0).field(|s| &mut s.steering.assist_efficiency),
    Param::new("steering.rack_damping_ns_per_m", "N·s/m").max(1e5)
        .gui("Rack damping", 0.0, 10000.0).field(|s| &mut s.steering.rack_damping_ns_per_m),
    Param::new("steering.motor_damping_nms_per_rad", "N·m·s/rad").max(1.0)
        .gui("Motor damping", 0.0, 0.01).field(|s| &mut s.steering.motor_damping_nms_per_rad),
    Param::new("steering.caster_trail_m", "m").max(0.2)
        .gui("Caster trail", -0.05, 0.1).field(|s| &mut s.steering.caster_trail_m),
    Param::new("steering.scrub_radius_m", "m").max(0.2)
        .gui("Scrub radius", -0.1, 0.1).field(|s| &mut s.steering.scrub_radius_m),
    Param::new("steering.jacking_m_per_rad", "m/rad").max(1.0)
        .gui("Jacking", -0.5, 0.5).field(|s| &mut s.steering.jacking_m_per_rad),
    Param::new("steering.friction.coulomb_n", "N").max(10000.0)
        .gui("Rack Coulomb friction", 0.0, 2000.0).field(|s| &mut s.steering.friction.coulomb_n),
    Param::new("steering.friction.static_n", "N").max(10000.0)
        .gui("Rack static friction", 0.0, 2000.0).field(|s| &mut s.steering.friction.static_n),
    Param::new("steering.friction.stribeck_velocity_mps", "m/s").max(1.0)
        .gui("Stribeck velocity", 1e-5, 0.05).field(|s| &mut s.steering.friction.stribeck_velocity_mps),
    Param::new("steering.friction.bristle_stiffness_n_per_m", "N/m").max(1e10)
        .gui("Bristle stiffness", 1e4, 1e8).field(|s| &mut s.steering.friction.bristle_stiffness_n_per_m),
    Param::new("steering.friction.bristle_damping_ns_per_m", "N·s/m").max(1e8)
        .gui("Bristle damping", 0.0, 1e6).field(|s| &mut s.steering.friction.bristle_damping_ns_per_m),
    Param::new("steering.friction.bristle_damping_velocity_mps", "m/s").max(1.0)
        .gui("Bristle damping velocity", 1e-5, 0.05).field(|s| &mut s.steering.friction.bristle_damping_velocity_mps),
    Param::new("steering.friction.viscous_ns_per_m", "N·s/m").max(1e5)
        .gui("Friction viscous", 0.0, 10000.0).field(|s| &mut s.steering.friction.viscous_ns_per_m),
    Param::new("steering.column.steering_wheel_inertia_kgm2", "kg·m²").max(1.0)
        .gui("Steering wheel inertia", 0.0, 0.2).field(|s| &mut s.steering.column.steering_wheel_inertia_kgm2),
    Param::new("steering.column.friction_nm", "N·m").max(20.0)
        .gui("Column friction", 0.0, 2.0).field(|s| &mut s.steering.column.friction_nm),
    Param::new("steering.column.friction_velocity_rad_s", "rad/s").max(10.0)
        .gui("Column friction velocity", 1e-4, 1.0).field(|s| &mut s.steering.column.friction_velocity_rad_s),
    Param::new("steering.column.damping_nms_per_rad", "N·m·s/rad").max(10.0)
        .gui("Column damping", 0.0, 1.0).field(|s| &mut s.steering.column.damping_nms_per_rad),
    Param::new("ecu.torque_sensor_filter_s", "s").max(1.0)
        .field(|s| &mut s.ecu.torque_sensor_filter_s),
    Param::new("ecu.bst.gain", "-").max(10.0).dcm("bst_gain").field(|s| &mut s.ecu.bst.gain),
    Param::new("ecu.bst.curves[].speed_kph", "km/h").max(MAX_SPEED_KPH),
    Param::new("ecu.bst.curves[].a", "-").max(100.0).gui("", 0.05, 1.0),
    Param::new("ecu.bst.curves[].b", "-").gui("", 0.1, 0.9),
    Param::new("ecu.bst.curves[].t0_nm", "N·m").max(50.0),
    Param::new("ecu.bst.curves[].swt_nm[]", "N·m").max(50.0),
    Param::new("ecu.bst.curves[].assist_nm[]", "N·m").max(10000.0),
    Param::new("ecu.compensator.lead_time_s", "s").max(1.0)
        .gui("Gradient-scaled lead τd", 0.0, 0.02).field(|s| &mut s.ecu.compensator.lead_time_s),
    Param::new("ecu.compensator.derivative_filter_s", "s").max(1.0)
        .gui("Derivative filter", 0.0, 0.01).field(|s| &mut s.ecu.compensator.derivative_filter_s),
    Param::new("ecu.compensator.torque_rate_gain_s", "s").max(1.0)
        .gui("Torque-rate lead τ0", 0.0, 0.01).field(|s| &mut s.ecu.compensator.torque_rate_gain_s),
    Param::new("ecu.active_return.gain", "-").max(10.0)
        .gui("Active return gain", 0.0, 3.0).dcm("active_return_gain").field(|s| &mut s.ecu.active_return.gain),
    Param::new("ecu.active_return.speeds_kph[]", "km/h").max(MAX_SPEED_KPH),
    Param::new("ecu.active_return.stiffness_nm_per_deg[]", "N·m/deg").max(1.0),
    Param::new("ecu.active_return.rate_damping_nms_per_rad", "N·m·s/rad").max(10.0)
        .gui("Return rate damping", 0.0, 2.0).field(|s| &mut s.ecu.active_return.rate_damping_nms_per_rad),
    Param::new("ecu.active_return.fade_torque_nm", "N·m").max(100.0)
        .gui("Active return fade torque", 0.2, 6.0).field(|s| &mut s.ecu.active_return.fade_torque_nm),
    Param::new("ecu.active_return.max_torque_nm", "N·m").max(100.0)
        .gui("Active return max torque", 0.0, 5.0).field(|s| &mut s.ecu.active_return.max_torque_nm),
    Param::new("ecu.active_damping.gain", "-").max(10.0)
        .gui("Active damping gain", 0.0, 3.0).dcm("active_damping_gain").field(|s| &mut s.ecu.active_damping.gain),
    Param::new("ecu.active_damping.speeds_kph[]", "km/h").max(MAX_SPEED_KPH),
    Param::new("ecu.active_damping.damping_nms_per_rad[]", "N·m·s/rad").max(10.0),
    Param::new("ecu.active_damping.fade_torque_nm", "N·m").max(100.0)
        .gui("Active damping fade torque", 0.2, 6.0).field(|s| &mut s.ecu.active_damping.fade_torque_nm),
    Param::new("ecu.friction_compensation.gain", "-").max(10.0)
        .gui("Friction compensation gain", 0.0, 2.0).dcm("friction_compensation_gain").field(|s| &mut s.ecu.friction_compensation.gain),
    Param::new("ecu.friction_compensation.speeds_kph[]", "km/h").max(MAX_SPEED_KPH),
    Param::new("ecu.friction_compensation.torque_nm[]", "N·m").max(50.0),
    Param::new("ecu.friction_compensation.rate_scale_rad_s", "rad/s").max(100.0)
        .gui("Friction comp. rate scale ω0", 0.001, 0.2).field(|s| &mut s.ecu.friction_compensation.rate_scale_rad_s),
    Param::new("ecu.friction_compensation.rate_filter_s", "s").max(1.0)
        .gui("Friction comp. rate filter", 0.0, 0.05).field(|s| &mut s.ecu.friction_compensation.rate_filter_s),
    Param::new("ecu.friction_compensation.fade_torque_nm", "N·m").max(100.0)
        .gui("Friction comp. fade torque", 0.2, 8.0).field(|s| &mut s.ecu.friction_compensation.fade_torque_nm),
    Param::new("ecu.friction_compensation.max_torque_nm", "N·m").max(100.0)
        .gui("Friction comp. max torque", 0.0, 5.0).field(|s| &mut s.ecu.friction_compensation.max_torque_nm),
    Param::new("ecu.inertia_compensation.gain", "-").max(10.0)
        .gui("Inertia compensation gain", 0.0, 2.0).dcm("inertia_compensation_gain").field(|s| &mut s.ecu.inertia_compensation.gain),
    Param::new("ecu.inertia_compensation.speeds_kph[]", "km/h").max(MAX_SPEED_KPH),
    Param::new("ecu.inertia_compensation.inertia_kgm2[]", "kg·m²").max(1.0),
    Param::new("ecu.inertia_compensation.acceleration_filter_s", "s").max(1.0)
        .gui("Inertia comp. acceleration filter", 0.0, 0.05).field(|s| &mut s.ecu.inertia_compensation.acceleration_filter_s),
    Param::new("ecu.motor.torque_limit_nm", "N·m").max(100.0)
        .field(|s| &mut s.ecu.motor.torque_limit_nm),
    Param::new("ecu.motor.base_speed_rad_s", "rad/s").max(10000.0)
        .field(|s| &mut s.ecu.motor.base_speed_rad_s),
    Param::new("ecu.motor.max_speed_rad_s", "rad/s").max(10000.0)
        .field(|s| &mut s.ecu.motor.max_speed_rad_s),
    Param::new("ecu.motor.time_constant_s", "s").max(1.0)
        .field(|s| &mut s.ecu.motor.time_constant_s),
    Param::new("ecu.motor.torque_constant_nm_per_a", "N·m/A").max(10.0)
        .field(|s| &mut s.ecu.motor.torque_constant_nm_per_a),
];

/// The row of a path, `ecu.bst.curves[3].a` matching `ecu.bst.curves[].a`.
pub fn param(path: &str) -> Option<&'static Param> {
    let mut pattern = String::with_capacity(path.len());
    let mut in_index = false;
    for ch in path.chars() {
        match ch {
            '[' => {
                in_index = true;
                pattern.push('[');
            }
            ']' => {
                in_index = false;
                pattern.push(']');
            }
            _ if in_index => {}
            _ => pattern.push(ch),
        }
    }
    PARAMS.iter().find(|p| p.path == pattern)
}

/// The rows under a path prefix that the GUI draws as controls of a field (`vehicle.`), in
/// table order.
pub fn gui_params(prefix: &'static str) -> impl Iterator<Item = &'static Param> {
    PARAMS
        .iter()
        .filter(move |p| p.path.starts_with(prefix) && p.gui_range.is_some() && p.field.is_some())
}

#[cfg(test)]
mod tests;
