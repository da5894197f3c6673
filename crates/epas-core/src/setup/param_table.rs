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

/// The lower bound validation applies to a parameter (its upper bound is [`Param::max`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lower {
    /// Any finite number (within ± the bound, where there is one): signed fields.
    Finite,
    /// ≥ 0.
    NonNegative,
    /// > 0 (and not subnormal: the model divides by such fields).
    Positive,
    /// A rule of its own in `setup::validate` (a range, or one that depends on other fields).
    OwnRule,
}

/// A field of a [`Setup`] at a fixed path: the path and the field, from one `field!(a.b.c)`.
#[derive(Debug, Clone, Copy)]
pub struct Field {
    /// Its path in the preset (the same as the Rust path: the preset's keys are the fields').
    pub path: &'static str,
    /// Its value.
    pub get: fn(&Setup) -> f64,
    /// The field itself, to edit.
    pub get_mut: fn(&mut Setup) -> &mut f64,
}

/// The [`Field`] at a Rust path of a [`Setup`], written once: `field!(vehicle.mass_kg)`.
macro_rules! field {
    ($($name:ident).+) => {
        Field {
            path: stringify!($($name).+),
            get: |s| s.$($name).+,
            get_mut: |s| &mut s.$($name).+,
        }
    };
}

/// One parameter of a preset.
#[derive(Debug, Clone, Copy)]
pub struct Param {
    /// Its path in the preset, `[]` standing for any index: `ecu.bst.curves[].a`.
    pub path: &'static str,
    /// Its unit as the messages and labels write it (`-` for a ratio or gain).
    pub unit: &'static str,
    /// The lower bound validation checks.
    pub lower: Lower,
    /// The largest magnitude a preset may hold, if the field has a bound.
    pub max: Option<f64>,
    /// The GUI control's label (without the unit; empty where the GUI composes its own).
    pub label: &'static str,
    /// The GUI control's range, if the GUI draws one (also a tunable parameter's allowed range).
    pub gui_range: Option<(f64, f64)>,
    /// The key of its DCM name in the preset's `calibration` section, if the DCM file has it.
    pub dcm_key: Option<&'static str>,
    /// The field in a [`Setup`], for a field at a fixed path (none for an indexed one).
    pub field: Option<Field>,
}

impl Param {
    const fn new(path: &'static str, unit: &'static str) -> Self {
        Self {
            path,
            unit,
            lower: Lower::Finite,
            max: None,
            label: "",
            gui_range: None,
            dcm_key: None,
            field: None,
        }
    }

    /// The parameter of a field at a fixed path.
    const fn of(field: Field, unit: &'static str) -> Self {
        let mut param = Self::new(field.path, unit);
        param.field = Some(field);
        param
    }

    const fn positive(mut self) -> Self {
        self.lower = Lower::Positive;
        self
    }

    const fn non_negative(mut self) -> Self {
        self.lower = Lower::NonNegative;
        self
    }

    const fn own_rule(mut self) -> Self {
        self.lower = Lower::OwnRule;
        self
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

    /// The GUI's label with the unit: `Mass [kg]`.
    pub fn label_with_unit(&self) -> String {
        format!("{} [{}]", self.label, self.unit)
    }
}

/// Every parameter, in the order the GUI shows them within a section.
#[rustfmt::skip]
pub const PARAMS: &[Param] = &[
    Param::of(field!(vehicle.mass_kg), "kg").positive().max(10000.0).gui("Mass", 500.0, 5000.0),
    Param::of(field!(vehicle.wheelbase_m), "m").positive().max(6.0).gui("Wheelbase", 1.5, 4.5),
    Param::of(field!(vehicle.cog_to_front_axle_m), "m").max(6.0).gui("CoG to front axle", 0.3, 4.0),
    Param::of(field!(vehicle.cog_height_m), "m").positive().max(3.0).gui("CoG height", 0.2, 1.5),
    Param::of(field!(vehicle.track_front_m), "m").positive().max(3.0).gui("Track front", 1.0, 2.2),
    Param::of(field!(vehicle.track_rear_m), "m").positive().max(3.0).gui("Track rear", 1.0, 2.2),
    Param::of(field!(vehicle.yaw_inertia_kgm2), "kg·m²").positive().max(100000.0)
        .gui("Yaw inertia", 300.0, 15000.0),
    Param::of(field!(vehicle.roll_inertia_kgm2), "kg·m²").positive().max(50000.0)
        .gui("Roll inertia", 50.0, 5000.0),
    Param::of(field!(vehicle.unsprung_mass_front_kg), "kg").positive().max(2000.0)
        .gui("Unsprung mass front", 10.0, 400.0),
    Param::of(field!(vehicle.unsprung_mass_rear_kg), "kg").positive().max(2000.0)
        .gui("Unsprung mass rear", 10.0, 400.0),
    Param::of(field!(vehicle.unsprung_cog_height_m), "m").positive().max(2.0)
        .gui("Unsprung CoG height", 0.1, 0.8),
    Param::of(field!(vehicle.roll_centre_height_front_m), "m").max(2.0)
        .gui("Roll centre height front", -0.2, 0.6),
    Param::of(field!(vehicle.roll_centre_height_rear_m), "m").max(2.0)
        .gui("Roll centre height rear", -0.2, 0.6),
    Param::of(field!(vehicle.roll_stiffness_front_nm_per_rad), "N·m/rad").non_negative().max(1e7)
        .gui("Roll stiffness front", 1e3, 5e5),
    Param::of(field!(vehicle.roll_stiffness_rear_nm_per_rad), "N·m/rad").non_negative().max(1e7)
        .gui("Roll stiffness rear", 1e3, 5e5),
    Param::of(field!(vehicle.roll_damping_front_nms_per_rad), "N·m·s/rad").non_negative().max(1e6)
        .gui("Roll damping front", 0.0, 5e4),
    Param::of(field!(vehicle.roll_damping_rear_nms_per_rad), "N·m·s/rad").non_negative().max(1e6)
        .gui("Roll damping rear", 0.0, 5e4),
    Param::of(field!(vehicle.compliance_steer_front_deg_per_kn), "deg/kN").max(5.0)
        .gui("Compliance steer front", -1.0, 1.0),
    Param::of(field!(vehicle.compliance_steer_rear_deg_per_kn), "deg/kN").max(5.0)
        .gui("Compliance steer rear", -1.0, 1.0),
    Param::of(field!(vehicle.roll_steer_front_deg_per_deg), "deg/deg").max(1.0)
        .gui("Roll steer front", -0.5, 0.5),
    Param::of(field!(vehicle.roll_steer_rear_deg_per_deg), "deg/deg").max(1.0)
        .gui("Roll steer rear", -0.5, 0.5),
    Param::of(field!(vehicle.drag_area_m2), "m²").non_negative().max(20.0)
        .gui("Drag area", 0.0, 3.0),
    Param::of(field!(vehicle.air_density_kg_per_m3), "kg/m³").non_negative().max(2.0)
        .gui("Air density", 0.8, 1.5),
    Param::of(field!(vehicle.speed_controller.kp_n_per_mps), "N/(m/s)").non_negative().max(1e6)
        .gui("Speed control Kp", 0.0, 50000.0),
    Param::of(field!(vehicle.speed_controller.ki_n_per_m), "N/m").non_negative().max(1e6)
        .gui("Speed control Ki", 0.0, 50000.0),
    Param::of(field!(vehicle.speed_controller.max_force_n), "N").positive().max(1e5)
        .gui("Speed control max force", 0.0, 50000.0),
    Param::new("tyres.front.coefficients.fnomin_n", "N").max(1e5),
    Param::new("tyres.rear.coefficients.fnomin_n", "N").max(1e5),
    Param::new("tyres.front.coefficients.unloaded_radius_m", "m").max(2.0),
    Param::new("tyres.rear.coefficients.unloaded_radius_m", "m").max(2.0),
    Param::of(field!(steering.torsion_bar_stiffness_nm_per_deg), "N·m/deg").positive().max(100.0)
        .gui("Torsion bar stiffness", 0.5, 10.0),
    Param::of(field!(steering.torsion_bar_damping_nms_per_rad), "N·m·s/rad").non_negative().max(10.0)
        .gui("Torsion bar damping", 0.0, 2.0),
    Param::of(field!(steering.rack_travel_per_rev_mm), "mm").positive().max(200.0)
        .gui("Rack travel per rev", 20.0, 120.0),
    Param::of(field!(steering.steering_arm_m), "m").positive().max(0.5)
        .gui("Steering arm", 0.05, 0.4),
    Param::of(field!(steering.rack_mass_kg), "kg").positive().max(100.0)
        .gui("Rack mass", 0.5, 40.0),
    Param::of(field!(steering.pinion_inertia_kgm2), "kg·m²").non_negative().max(1.0)
        .gui("Pinion inertia", 0.0, 0.05),
    Param::of(field!(steering.kingpin_inertia_kgm2), "kg·m²").non_negative().max(50.0)
        .gui("Kingpin inertia", 0.0, 10.0),
    Param::of(field!(steering.motor_inertia_kgm2), "kg·m²").non_negative().max(0.1)
        .gui("Motor inertia", 0.0, 0.01),
    Param::of(field!(steering.belt_ratio), "-").positive().max(20.0).gui("Belt ratio", 0.5, 10.0),
    Param::of(field!(steering.ballscrew_lead_mm), "mm").positive().max(50.0)
        .gui("Ball-screw lead", 1.0, 20.0),
    Param::of(field!(steering.assist_efficiency), "-").own_rule().gui("Assist efficiency", 0.1, 1.0),
    Param::of(field!(steering.rack_damping_ns_per_m), "N·s/m").non_negative().max(1e5)
        .gui("Rack damping", 0.0, 10000.0),
    Param::of(field!(steering.motor_damping_nms_per_rad), "N·m·s/rad").non_negative().max(1.0)
        .gui("Motor damping", 0.0, 0.01),
    Param::of(field!(steering.caster_trail_m), "m").max(0.2).gui("Caster trail", -0.05, 0.1),
    Param::of(field!(steering.scrub_radius_m), "m").max(0.2).gui("Scrub radius", -0.1, 0.1),
    Param::of(field!(steering.jacking_m_per_rad), "m/rad").max(1.0).gui("Jacking", -0.5, 0.5),
    Param::of(field!(steering.friction.coulomb_n), "N").non_negative().max(10000.0)
        .gui("Rack Coulomb friction", 0.0, 2000.0),
    Param::of(field!(steering.friction.static_n), "N").max(10000.0)
        .gui("Rack static friction", 0.0, 2000.0),
    Param::of(field!(steering.friction.stribeck_velocity_mps), "m/s").positive().max(1.0)
        .gui("Stribeck velocity", 1e-5, 0.05),
    Param::of(field!(steering.friction.bristle_stiffness_n_per_m), "N/m").positive().max(1e10)
        .gui("Bristle stiffness", 1e4, 1e8),
    Param::of(field!(steering.friction.bristle_damping_ns_per_m), "N·s/m").non_negative().max(1e8)
        .gui("Bristle damping", 0.0, 1e6),
    Param::of(field!(steering.friction.bristle_damping_velocity_mps), "m/s").positive().max(1.0)
        .gui("Bristle damping velocity", 1e-5, 0.05),
    Param::of(field!(steering.friction.viscous_ns_per_m), "N·s/m").non_negative().max(1e5)
        .gui("Friction viscous", 0.0, 10000.0),
    Param::of(field!(steering.column.steering_wheel_inertia_kgm2), "kg·m²").positive().max(1.0)
        .gui("Steering wheel inertia", 0.0, 0.2),
    Param::of(field!(steering.column.friction_nm), "N·m").non_negative().max(20.0)
        .gui("Column friction", 0.0, 2.0),
    Param::of(field!(steering.column.friction_velocity_rad_s), "rad/s").positive().max(10.0)
        .gui("Column friction velocity", 1e-4, 1.0),
    Param::of(field!(steering.column.damping_nms_per_rad), "N·m·s/rad").non_negative().max(10.0)
        .gui("Column damping", 0.0, 1.0),
    Param::of(field!(ecu.torque_sensor_filter_s), "s").non_negative().max(1.0),
    Param::of(field!(ecu.bst.gain), "-").non_negative().max(10.0).dcm("bst_gain"),
    Param::new("ecu.bst.curves[].speed_kph", "km/h").max(MAX_SPEED_KPH),
    Param::new("ecu.bst.curves[].a", "-").max(100.0).gui("", 0.05, 1.0),
    Param::new("ecu.bst.curves[].b", "-").gui("", 0.1, 0.9),
    Param::new("ecu.bst.curves[].t0_nm", "N·m").max(50.0),
    Param::new("ecu.bst.curves[].swt_nm[]", "N·m").max(50.0),
    Param::new("ecu.bst.curves[].assist_nm[]", "N·m").max(10000.0),
    Param::of(field!(ecu.compensator.lead_time_s), "s").non_negative().max(1.0)
        .gui("Gradient-scaled lead τd", 0.0, 0.02),
    Param::of(field!(ecu.compensator.derivative_filter_s), "s").non_negative().max(1.0)
        .gui("Derivative filter", 0.0, 0.01),
    Param::of(field!(ecu.compensator.torque_rate_gain_s), "s").non_negative().max(1.0)
        .gui("Torque-rate lead τ0", 0.0, 0.01),
    Param::of(field!(ecu.active_return.gain), "-").non_negative().max(10.0)
        .gui("Active return gain", 0.0, 3.0).dcm("active_return_gain"),
    Param::new("ecu.active_return.speeds_kph[]", "km/h").max(MAX_SPEED_KPH),
    Param::new("ecu.active_return.stiffness_nm_per_deg[]", "N·m/deg").max(1.0),
    Param::of(field!(ecu.active_return.rate_damping_nms_per_rad), "N·m·s/rad").non_negative().max(10.0)
        .gui("Return rate damping", 0.0, 2.0),
    Param::of(field!(ecu.active_return.fade_torque_nm), "N·m").positive().max(100.0)
        .gui("Active return fade torque", 0.2, 6.0),
    Param::of(field!(ecu.active_return.max_torque_nm), "N·m").non_negative().max(100.0)
        .gui("Active return max torque", 0.0, 5.0),
    Param::of(field!(ecu.active_damping.gain), "-").non_negative().max(10.0)
        .gui("Active damping gain", 0.0, 3.0).dcm("active_damping_gain"),
    Param::new("ecu.active_damping.speeds_kph[]", "km/h").max(MAX_SPEED_KPH),
    Param::new("ecu.active_damping.damping_nms_per_rad[]", "N·m·s/rad").max(10.0),
    Param::of(field!(ecu.active_damping.fade_torque_nm), "N·m").positive().max(100.0)
        .gui("Active damping fade torque", 0.2, 6.0),
    Param::of(field!(ecu.friction_compensation.gain), "-").non_negative().max(10.0)
        .gui("Friction compensation gain", 0.0, 2.0).dcm("friction_compensation_gain"),
    Param::new("ecu.friction_compensation.speeds_kph[]", "km/h").max(MAX_SPEED_KPH),
    Param::new("ecu.friction_compensation.torque_nm[]", "N·m").max(50.0),
    Param::of(field!(ecu.friction_compensation.rate_scale_rad_s), "rad/s").positive().max(100.0)
        .gui("Friction comp. rate scale ω0", 0.001, 0.2),
    Param::of(field!(ecu.friction_compensation.rate_filter_s), "s").non_negative().max(1.0)
        .gui("Friction comp. rate filter", 0.0, 0.05),
    Param::of(field!(ecu.friction_compensation.fade_torque_nm), "N·m").positive().max(100.0)
        .gui("Friction comp. fade torque", 0.2, 8.0),
    Param::of(field!(ecu.friction_compensation.max_torque_nm), "N·m").non_negative().max(100.0)
        .gui("Friction comp. max torque", 0.0, 5.0),
    Param::of(field!(ecu.inertia_compensation.gain), "-").non_negative().max(10.0)
        .gui("Inertia compensation gain", 0.0, 2.0).dcm("inertia_compensation_gain"),
    Param::new("ecu.inertia_compensation.speeds_kph[]", "km/h").max(MAX_SPEED_KPH),
    Param::new("ecu.inertia_compensation.inertia_kgm2[]", "kg·m²").max(1.0),
    Param::of(field!(ecu.inertia_compensation.acceleration_filter_s), "s").non_negative().max(1.0)
        .gui("Inertia comp. acceleration filter", 0.0, 0.05),
    Param::of(field!(ecu.motor.torque_limit_nm), "N·m").positive().max(100.0),
    Param::of(field!(ecu.motor.base_speed_rad_s), "rad/s").positive().max(10000.0),
    Param::of(field!(ecu.motor.max_speed_rad_s), "rad/s").max(10000.0),
    Param::of(field!(ecu.motor.time_constant_s), "s").non_negative().max(1.0),
    Param::of(field!(ecu.motor.torque_constant_nm_per_a), "N·m/A").positive().max(10.0),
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
