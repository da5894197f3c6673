//! The documented bounds of every user-supplied number that has a physical or practical limit:
//! one table, used by preset validation, the CLI and the engine, so a value is refused before
//! anything is allocated or run on it (README "Input limits").

/// Vehicle speed [km/h]: no passenger-car test runs faster.
pub const MAX_SPEED_KPH: f64 = 250.0;
/// Steering-wheel angle or amplitude [deg]: two turns, beyond any rack's lock.
pub const MAX_SWA_DEG: f64 = 720.0;
/// Steering rate [deg/s]: faster than any steering robot (≈ 1500 °/s).
pub const MAX_SWA_RATE_DPS: f64 = 2000.0;
/// Lowest steering rate of a ramp [deg/s]: slower never reaches a test angle within
/// [`MAX_RUN_S`].
pub const MIN_SWA_RATE_DPS: f64 = 0.1;
/// Drive frequencies of weaves, sweeps and SWD [Hz]: below 0.01 Hz one cycle outlasts a run;
/// above 20 Hz the 1 kHz ECU resolves a cycle with fewer than 50 samples and no driver steers.
pub const MIN_FREQ_HZ: f64 = 0.01;
/// See [`MIN_FREQ_HZ`].
pub const MAX_FREQ_HZ: f64 = 20.0;
/// Simulated length of one run [s], and of any duration field in a preset.
pub const MAX_RUN_S: f64 = 600.0;
/// Smallest plant step [s]: 100 steps per 1 ms ECU tick.
pub const MIN_STEP_S: f64 = 1e-5;
/// Counts (cycles, steps, points) [-].
pub const MAX_COUNT: usize = 1_000_000;
/// Lateral acceleration targets and stops [g]: no road tyre reaches more.
pub const MAX_AY_G: f64 = 1.5;
/// Most SWD runs one series may expand to (and most multipliers a seed series may list). The
/// FMVSS 126 series of a real car is 9–20 runs (A ≈ 15–40°); more means an "A" no car has, and
/// the expansion must not run away on it.
pub const MAX_SWD_RUNS: usize = 200;
/// Memory one recorded trace may take [bytes]: checked before it is allocated.
pub const MAX_TRACE_BYTES: u64 = 2 << 30;

/// `lo ≤ v ≤ hi` (or `lo < v ≤ hi` when `lo_open`) for a finite `v`.
pub fn in_range(v: f64, lo: f64, lo_open: bool, hi: f64) -> bool {
    let above_lo = if lo_open { v > lo } else { v >= lo };
    v.is_finite() && above_lo && v <= hi
}

/// How a range reads in an error message: `0 < value ≤ 250 km/h`.
pub fn range_text(lo: f64, lo_open: bool, hi: f64, unit: &str) -> String {
    let op = if lo_open { "<" } else { "≤" };
    format!("{lo} {op} value ≤ {hi} {unit}")
}

/// `lo ≤ v ≤ hi` for a finite `v` (a NaN is never within).
pub fn within(v: f64, lo: f64, hi: f64) -> bool {
    in_range(v, lo, false, hi)
}

/// Upper bounds of the vehicle, steering, ECU and tyre parameters: `(field path, largest
/// magnitude, unit)`, `[]` standing for any index. Each is generous for any road vehicle up to a
/// light truck, so a value beyond it is a unit slip (grams for kilograms, N·m/rad for N·m/deg)
/// or a typo, and the model is never run on it. Signed fields (roll centre heights, compliance
/// and roll steer, trail, scrub) are bounded in magnitude. The lower bounds stay with each check
/// in `setup::validate` (> 0 or ≥ 0, with their cross-field conditions).
pub const PARAM_MAX: &[(&str, f64, &str)] = &[
    ("vehicle.mass_kg", 10_000.0, "kg"),
    ("vehicle.wheelbase_m", 6.0, "m"),
    ("vehicle.cog_to_front_axle_m", 6.0, "m"),
    ("vehicle.cog_height_m", 3.0, "m"),
    ("vehicle.track_front_m", 3.0, "m"),
    ("vehicle.track_rear_m", 3.0, "m"),
    ("vehicle.yaw_inertia_kgm2", 100_000.0, "kg·m²"),
    ("vehicle.roll_inertia_kgm2", 50_000.0, "kg·m²"),
    ("vehicle.unsprung_mass_front_kg", 2_000.0, "kg"),
    ("vehicle.unsprung_mass_rear_kg", 2_000.0, "kg"),
    ("vehicle.unsprung_cog_height_m", 2.0, "m"),
    ("vehicle.roll_centre_height_front_m", 2.0, "m"),
    ("vehicle.roll_centre_height_rear_m", 2.0, "m"),
    ("vehicle.roll_stiffness_front_nm_per_rad", 1e7, "N·m/rad"),
    ("vehicle.roll_stiffness_rear_nm_per_rad", 1e7, "N·m/rad"),
    ("vehicle.roll_damping_front_nms_per_rad", 1e6, "N·m·s/rad"),
    ("vehicle.roll_damping_rear_nms_per_rad", 1e6, "N·m·s/rad"),
    ("vehicle.compliance_steer_front_deg_per_kn", 5.0, "deg/kN"),
    ("vehicle.compliance_steer_rear_deg_per_kn", 5.0, "deg/kN"),
    ("vehicle.roll_steer_front_deg_per_deg", 1.0, "deg/deg"),
    ("vehicle.roll_steer_rear_deg_per_deg", 1.0, "deg/deg"),
    ("vehicle.drag_area_m2", 20.0, "m²"),
    ("vehicle.air_density_kg_per_m3", 2.0, "kg/m³"),
    ("vehicle.speed_controller.kp_n_per_mps", 1e6, "N/(m/s)"),
    ("vehicle.speed_controller.ki_n_per_m", 1e6, "N/m"),
    ("vehicle.speed_controller.max_force_n", 1e5, "N"),
    ("tyres.front.coefficients.fnomin_n", 1e5, "N"),
    ("tyres.rear.coefficients.fnomin_n", 1e5, "N"),
    ("tyres.front.coefficients.unloaded_radius_m", 2.0, "m"),
    ("tyres.rear.coefficients.unloaded_radius_m", 2.0, "m"),
    (
        "steering.torsion_bar_stiffness_nm_per_deg",
        100.0,
        "N·m/deg",
    ),
    (
        "steering.torsion_bar_damping_nms_per_rad",
        10.0,
        "N·m·s/rad",
    ),
    ("steering.rack_travel_per_rev_mm", 200.0, "mm"),
    ("steering.steering_arm_m", 0.5, "m"),
    ("steering.rack_mass_kg", 100.0, "kg"),
    ("steering.pinion_inertia_kgm2", 1.0, "kg·m²"),
    ("steering.kingpin_inertia_kgm2", 50.0, "kg·m²"),
    ("steering.motor_inertia_kgm2", 0.1, "kg·m²"),
    ("steering.belt_ratio", 20.0, "-"),
    ("steering.ballscrew_lead_mm", 50.0, "mm"),
    ("steering.rack_damping_ns_per_m", 1e5, "N·s/m"),
    ("steering.motor_damping_nms_per_rad", 1.0, "N·m·s/rad"),
    ("steering.caster_trail_m", 0.2, "m"),
    ("steering.scrub_radius_m", 0.2, "m"),
    ("steering.jacking_m_per_rad", 1.0, "m/rad"),
    ("steering.friction.coulomb_n", 10_000.0, "N"),
    ("steering.friction.static_n", 10_000.0, "N"),
    ("steering.friction.stribeck_velocity_mps", 1.0, "m/s"),
    ("steering.friction.bristle_stiffness_n_per_m", 1e10, "N/m"),
    ("steering.friction.bristle_damping_ns_per_m", 1e8, "N·s/m"),
    ("steering.friction.bristle_damping_velocity_mps", 1.0, "m/s"),
    ("steering.friction.viscous_ns_per_m", 1e5, "N·s/m"),
    ("steering.column.steering_wheel_inertia_kgm2", 1.0, "kg·m²"),
    ("steering.column.friction_nm", 20.0, "N·m"),
    ("steering.column.friction_velocity_rad_s", 10.0, "rad/s"),
    ("steering.column.damping_nms_per_rad", 10.0, "N·m·s/rad"),
    ("ecu.torque_sensor_filter_s", 1.0, "s"),
    ("ecu.bst.gain", 10.0, "-"),
    ("ecu.bst.curves[].speed_kph", MAX_SPEED_KPH, "km/h"),
    ("ecu.bst.curves[].a", 100.0, "-"),
    ("ecu.bst.curves[].t0_nm", 50.0, "N·m"),
    ("ecu.bst.curves[].swt_nm[]", 50.0, "N·m"),
    ("ecu.bst.curves[].assist_nm[]", 10_000.0, "N·m"),
    ("ecu.compensator.lead_time_s", 1.0, "s"),
    ("ecu.compensator.derivative_filter_s", 1.0, "s"),
    ("ecu.compensator.torque_rate_gain_s", 1.0, "s"),
    ("ecu.active_return.gain", 10.0, "-"),
    ("ecu.active_return.speeds_kph[]", MAX_SPEED_KPH, "km/h"),
    ("ecu.active_return.stiffness_nm_per_deg[]", 1.0, "N·m/deg"),
    (
        "ecu.active_return.rate_damping_nms_per_rad",
        10.0,
        "N·m·s/rad",
    ),
    ("ecu.active_return.fade_torque_nm", 100.0, "N·m"),
    ("ecu.active_return.max_torque_nm", 100.0, "N·m"),
    ("ecu.active_damping.gain", 10.0, "-"),
    ("ecu.active_damping.speeds_kph[]", MAX_SPEED_KPH, "km/h"),
    (
        "ecu.active_damping.damping_nms_per_rad[]",
        10.0,
        "N·m·s/rad",
    ),
    ("ecu.active_damping.fade_torque_nm", 100.0, "N·m"),
    ("ecu.friction_compensation.gain", 10.0, "-"),
    (
        "ecu.friction_compensation.speeds_kph[]",
        MAX_SPEED_KPH,
        "km/h",
    ),
    ("ecu.friction_compensation.torque_nm[]", 50.0, "N·m"),
    ("ecu.friction_compensation.rate_scale_rad_s", 100.0, "rad/s"),
    ("ecu.friction_compensation.rate_filter_s", 1.0, "s"),
    ("ecu.friction_compensation.fade_torque_nm", 100.0, "N·m"),
    ("ecu.friction_compensation.max_torque_nm", 100.0, "N·m"),
    ("ecu.inertia_compensation.gain", 10.0, "-"),
    (
        "ecu.inertia_compensation.speeds_kph[]",
        MAX_SPEED_KPH,
        "km/h",
    ),
    ("ecu.inertia_compensation.inertia_kgm2[]", 1.0, "kg·m²"),
    ("ecu.inertia_compensation.acceleration_filter_s", 1.0, "s"),
    ("ecu.motor.torque_limit_nm", 100.0, "N·m"),
    ("ecu.motor.base_speed_rad_s", 10_000.0, "rad/s"),
    ("ecu.motor.max_speed_rad_s", 10_000.0, "rad/s"),
    ("ecu.motor.time_constant_s", 1.0, "s"),
    ("ecu.motor.torque_constant_nm_per_a", 10.0, "N·m/A"),
];

/// The upper bound of a parameter field (`ecu.bst.curves[3].a` matches `ecu.bst.curves[].a`):
/// `(largest magnitude, unit)`, or `None` for a field without one.
pub fn param_max(path: &str) -> Option<(f64, &'static str)> {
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
    PARAM_MAX
        .iter()
        .find(|(p, _, _)| *p == pattern)
        .map(|&(_, hi, unit)| (hi, unit))
}
