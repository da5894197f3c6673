//! Validation of a parsed preset: every field's range and the consistency of tables, curves,
//! the test plan and the targets, each problem reported with its JSON path.

use std::collections::HashSet;

use super::limits::{self, MAX_SWD_RUNS};
use super::load::{Problem, SetupError};
use super::params::*;
use super::plan::{AmplitudeSpec, CaseGroup, Direction, TestPlan};
use super::tyre::{MfCoefficients, TyreSource, tir_name};

/// Checks a setup; on failure the error holds every problem (file label "setup").
pub fn validate(setup: &Setup) -> Result<(), SetupError> {
    let problems = validation_problems(setup);
    if problems.is_empty() {
        Ok(())
    } else {
        Err(SetupError::Invalid {
            file: "setup".to_owned(),
            problems,
        })
    }
}

/// All validation problems of a setup, in field order (empty = valid). For the GUI.
pub fn validation_problems(setup: &Setup) -> Vec<Problem> {
    let mut c = Checker::default();
    if setup.format != PRESET_FORMAT {
        c.push(
            "format",
            format!("{PRESET_FORMAT}"),
            setup.format.to_string(),
        );
    }
    check_vehicle(&mut c, &setup.vehicle);
    check_tyre(&mut c, "tyres.front", &setup.tyres.front);
    check_tyre(&mut c, "tyres.rear", &setup.tyres.rear);
    check_steering(&mut c, &setup.steering);
    check_ecu(&mut c, &setup.ecu);
    check_options(&mut c, &setup.options);
    check_plan(&mut c, &setup.test_plan);
    for (id, t) in &setup.targets {
        let p = format!("targets.{id}");
        if id.trim().is_empty() {
            c.push(&p, "a non-empty metric id", format!("{id:?}"));
        }
        check_target(&mut c, &p, t);
    }
    check_calibration(&mut c, &setup.calibration);
    c.problems
}

/// True for a name a DCM file can carry: `[A-Za-z_][A-Za-z0-9_.\[\]]*` (ASAM identifiers,
/// with the dots and indices of structured names). A space or a quote would split the name
/// in the file, and INCA/CANape match names exactly.
pub fn is_dcm_identifier(name: &str) -> bool {
    let mut chars = name.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '[' | ']'))
}

/// Calibration names: each a DCM identifier, and the characteristic names unique, since an
/// import maps a name in the file back to one table. Functions may be shared.
fn check_calibration(c: &mut Checker, names: &CalibrationNames) {
    let identifier = "a DCM name: a letter or `_`, then letters, digits, `_`, `.`, `[`, `]`";
    let mut seen: Vec<(&str, &str)> = Vec::new();
    for (key, name) in names.characteristics() {
        let p = format!("calibration.{key}");
        if !is_dcm_identifier(name) {
            c.push(&p, identifier, format!("{name:?}"));
        } else if let Some((other, _)) = seen.iter().find(|(_, n)| *n == name) {
            c.push(
                &p,
                format!("a name not used by `calibration.{other}`"),
                format!("{name:?} (used twice)"),
            );
        }
        seen.push((key, name));
    }
    for (key, name) in names.functions() {
        if !is_dcm_identifier(name) {
            c.push(
                &format!("calibration.{key}"),
                identifier,
                format!("{name:?}"),
            );
        }
    }
}

/// A target: at least one bound (an open one is −∞/+∞), min < max, and both bounds when it is
/// weighted, because eq. 4 measures the distance from the middle of the range.
fn check_target(c: &mut Checker, p: &str, t: &Target) {
    let (min_path, max_path) = (format!("{p}.min"), format!("{p}.max"));
    // JSON cannot write ±∞, so an infinity here is an open side; only the wrong one is an error.
    let min_ok = c.require(
        !t.min.is_nan() && t.min != f64::INFINITY,
        &min_path,
        "a finite number, or absent/null for no lower bound",
        t.min,
    );
    let max_ok = c.require(
        !t.max.is_nan() && t.max != f64::NEG_INFINITY,
        &max_path,
        "a finite number, or absent/null for no upper bound",
        t.max,
    );
    if min_ok && max_ok {
        match (t.lower(), t.upper()) {
            (None, None) => c.push(p, "at least one of min and max", "neither"),
            (Some(lo), Some(hi)) => {
                c.require(lo < hi, &max_path, format!("greater than min ({lo})"), hi);
            }
            (None, Some(_)) if t.weight > 0.0 => c.push(
                &min_path,
                "a lower bound: a target with weight > 0 needs both (eq. 4 uses the middle)",
                "none",
            ),
            (Some(_), None) if t.weight > 0.0 => c.push(
                &max_path,
                "an upper bound: a target with weight > 0 needs both (eq. 4 uses the middle)",
                "none",
            ),
            _ => {}
        }
    }
    c.non_negative(&format!("{p}.weight"), t.weight);
}

/// A found value as a message shows it: plain decimals, but an exponent far from 1, where the
/// plain form of 1e-310 would be 300 digits.
fn number_text(v: f64) -> String {
    let a = v.abs();
    if a.is_finite() && a != 0.0 && !(1e-6..1e15).contains(&a) {
        format!("{v:e}")
    } else {
        v.to_string()
    }
}

/// Collects problems; each check returns whether the value passed.
#[derive(Default)]
struct Checker {
    problems: Vec<Problem>,
}

impl Checker {
    fn push(&mut self, path: &str, expected: impl Into<String>, found: impl Into<String>) {
        self.problems.push(Problem {
            path: path.to_owned(),
            expected: expected.into(),
            found: found.into(),
        });
    }

    fn require(&mut self, ok: bool, path: &str, expected: impl Into<String>, v: f64) -> bool {
        if !ok {
            self.push(path, expected, number_text(v));
        }
        ok
    }

    /// A finite number, within ± its [`limits::param_max`] where the field has one.
    fn finite(&mut self, path: &str, v: f64) -> bool {
        match limits::param_max(path) {
            Some((hi, unit)) => self.range(path, v, -hi, false, hi, unit),
            None => self.finite_unbounded(path, v),
        }
    }

    /// A finite number with no upper bound (the numbers of a BST form not in use, which only
    /// need to load).
    fn finite_unbounded(&mut self, path: &str, v: f64) -> bool {
        self.require(v.is_finite(), path, "a finite number", v)
    }

    /// A number > 0, at most its [`limits::param_max`] where the field has one. Not a
    /// subnormal: the model multiplies by the reciprocals of such fields (fade torques, the
    /// Stribeck velocity, ...), and 1/x of a subnormal overflows to ∞, so the sim would meet
    /// 0·∞ where the quotient was 0.
    fn positive(&mut self, path: &str, v: f64) -> bool {
        if v > 0.0 && v < f64::MIN_POSITIVE {
            return self.require(
                false,
                path,
                "a number > 0 of at least 2.2250738585072014e-308 (the smallest normal double)",
                v,
            );
        }
        match limits::param_max(path) {
            Some((hi, unit)) => self.range(path, v, 0.0, true, hi, unit),
            None => self.require(v.is_finite() && v > 0.0, path, "a finite number > 0", v),
        }
    }

    /// A number ≥ 0, at most its [`limits::param_max`] where the field has one.
    fn non_negative(&mut self, path: &str, v: f64) -> bool {
        match limits::param_max(path) {
            Some((hi, unit)) => self.range(path, v, 0.0, false, hi, unit),
            None => self.require(v.is_finite() && v >= 0.0, path, "a finite number >= 0", v),
        }
    }

    /// `lo ≤ v ≤ hi` (or `lo < v` when `lo_open`) for a finite `v`, with the unit in the message.
    fn range(&mut self, path: &str, v: f64, lo: f64, lo_open: bool, hi: f64, unit: &str) -> bool {
        self.require(
            limits::in_range(v, lo, lo_open, hi),
            path,
            limits::range_text(lo, lo_open, hi, unit),
            v,
        )
    }

    /// A vehicle speed of a test: above 0, at most [`limits::MAX_SPEED_KPH`].
    fn speed(&mut self, path: &str, v: f64) -> bool {
        self.range(path, v, 0.0, true, limits::MAX_SPEED_KPH, "km/h")
    }

    /// A drive frequency within [`limits::MIN_FREQ_HZ`]..=[`limits::MAX_FREQ_HZ`].
    fn freq(&mut self, path: &str, v: f64) -> bool {
        self.range(
            path,
            v,
            limits::MIN_FREQ_HZ,
            false,
            limits::MAX_FREQ_HZ,
            "Hz",
        )
    }

    /// A duration field: 0 to [`limits::MAX_RUN_S`].
    fn duration(&mut self, path: &str, v: f64) -> bool {
        self.range(path, v, 0.0, false, limits::MAX_RUN_S, "s")
    }

    /// The whole run a group asks for, `run_s` by `how`, within [`limits::MAX_RUN_S`].
    fn run_length(&mut self, path: &str, run_s: f64, how: &str) {
        // Written so that a NaN run length is refused too.
        if !limits::within(run_s, 0.0, limits::MAX_RUN_S) {
            self.push(
                path,
                format!("a run of at most {} s", limits::MAX_RUN_S),
                format!("{run_s:.0} s ({how})"),
            );
        }
    }

    /// A speed/breakpoint axis: at least one point, finite, >= 0, strictly increasing.
    fn axis(&mut self, path: &str, xs: &[f64]) -> bool {
        if xs.is_empty() {
            self.push(path, "at least one value", "an empty list");
            return false;
        }
        let mut ok = true;
        for (i, &x) in xs.iter().enumerate() {
            ok &= self.non_negative(&format!("{path}[{i}]"), x);
            if i > 0 && x.is_finite() && xs[i - 1].is_finite() && x <= xs[i - 1] {
                self.push(
                    &format!("{path}[{i}]"),
                    format!("strictly increasing values (greater than {})", xs[i - 1]),
                    x.to_string(),
                );
                ok = false;
            }
        }
        ok
    }

    /// A table column that must have as many entries as its axis.
    fn same_len(&mut self, path: &str, len: usize, axis_name: &str, axis_len: usize) -> bool {
        if len != axis_len {
            self.push(
                path,
                format!("as many values as `{axis_name}` ({axis_len})"),
                format!("{len} values"),
            );
        }
        len == axis_len
    }
}

fn at(prefix: &str, key: &str) -> String {
    format!("{prefix}.{key}")
}

fn check_vehicle(c: &mut Checker, v: &VehicleParams) {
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

fn check_tyre(c: &mut Checker, prefix: &str, source: &TyreSource) {
    match source {
        TyreSource::TirFile(path) => {
            if path.trim().is_empty() {
                c.push(
                    &at(prefix, "tir_file"),
                    "the path of a .tir file",
                    "an empty string",
                );
            }
        }
        TyreSource::Coefficients(mf) => check_mf(c, &at(prefix, "coefficients"), mf),
    }
}

fn check_mf(c: &mut Checker, p: &str, mf: &MfCoefficients) {
    let before = c.problems.len();
    for key in MfCoefficients::KEYS {
        if let Some(v) = mf.get(key) {
            // Bounded fields get their range from the checks below, once.
            c.finite_unbounded(&at(p, key), v);
        }
    }
    c.positive(&at(p, "fnomin_n"), mf.fnomin);
    c.positive(&at(p, "unloaded_radius_m"), mf.unloaded_radius);
    c.positive(&at(p, "PCY1"), mf.pcy1);
    c.positive(&at(p, "PDY1"), mf.pdy1);
    // LFZO scales the nominal load, which divides in dfz.
    c.positive(&at(p, "LFZO"), mf.lfzo);
    c.positive(&at(p, "vxlow_mps"), mf.vxlow);
    c.positive(&at(p, "longvl_mps"), mf.longvl);
    for key in [
        "lateral_stiffness_n_per_m",
        "vertical_stiffness_n_per_m",
        "nompres_pa",
        "inflpres_pa",
    ] {
        if let Some(v) = mf.get(key) {
            c.non_negative(&at(p, key), v);
        }
    }
    // The tyre model's own conditions (the signs and factors its formulas divide by, the
    // relaxation inputs of the version), so that a preset that validates also builds a model:
    // a PKY1 > 0 used to pass here and fail only when a run started. Only when the checks above
    // found nothing, so that one field is not reported twice.
    if c.problems.len() == before
        && let Some(super::tyre::CoefficientProblem {
            key,
            value,
            why,
            not_finite: false,
        }) = mf.model_problem()
    {
        let field = MfCoefficients::KEYS
            .iter()
            .find(|k| tir_name(k) == key)
            .map_or(key, |k| *k);
        c.push(
            &at(p, field),
            format!("a value the tyre model accepts ({why})"),
            value.to_string(),
        );
    }
}

fn check_steering(c: &mut Checker, s: &SteeringParams) {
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

fn check_ecu(c: &mut Checker, e: &EcuParams) {
    c.non_negative("ecu.torque_sensor_filter_s", e.torque_sensor_filter_s);
    check_bst(c, &e.bst);

    let p = "ecu.compensator";
    c.non_negative(&at(p, "lead_time_s"), e.compensator.lead_time_s);
    c.non_negative(
        &at(p, "derivative_filter_s"),
        e.compensator.derivative_filter_s,
    );
    c.non_negative(
        &at(p, "torque_rate_gain_s"),
        e.compensator.torque_rate_gain_s,
    );

    let r = &e.active_return;
    let p = "ecu.active_return";
    c.non_negative(&at(p, "gain"), r.gain);
    c.axis(&at(p, "speeds_kph"), &r.speeds_kph);
    c.same_len(
        &at(p, "stiffness_nm_per_deg"),
        r.stiffness_nm_per_deg.len(),
        "speeds_kph",
        r.speeds_kph.len(),
    );
    for (i, &k) in r.stiffness_nm_per_deg.iter().enumerate() {
        c.non_negative(&format!("{p}.stiffness_nm_per_deg[{i}]"), k);
    }
    c.non_negative(
        &at(p, "rate_damping_nms_per_rad"),
        r.rate_damping_nms_per_rad,
    );
    c.positive(&at(p, "fade_torque_nm"), r.fade_torque_nm);
    c.non_negative(&at(p, "max_torque_nm"), r.max_torque_nm);

    let d = &e.active_damping;
    let p = "ecu.active_damping";
    c.non_negative(&at(p, "gain"), d.gain);
    c.axis(&at(p, "speeds_kph"), &d.speeds_kph);
    c.same_len(
        &at(p, "damping_nms_per_rad"),
        d.damping_nms_per_rad.len(),
        "speeds_kph",
        d.speeds_kph.len(),
    );
    for (i, &k) in d.damping_nms_per_rad.iter().enumerate() {
        c.non_negative(&format!("{p}.damping_nms_per_rad[{i}]"), k);
    }
    c.positive(&at(p, "fade_torque_nm"), d.fade_torque_nm);

    let f = &e.friction_compensation;
    let p = "ecu.friction_compensation";
    c.non_negative(&at(p, "gain"), f.gain);
    speed_table(c, p, &f.speeds_kph, "torque_nm", &f.torque_nm);
    c.positive(&at(p, "rate_scale_rad_s"), f.rate_scale_rad_s);
    c.non_negative(&at(p, "rate_filter_s"), f.rate_filter_s);
    c.positive(&at(p, "fade_torque_nm"), f.fade_torque_nm);
    c.non_negative(&at(p, "max_torque_nm"), f.max_torque_nm);

    let j = &e.inertia_compensation;
    let p = "ecu.inertia_compensation";
    c.non_negative(&at(p, "gain"), j.gain);
    speed_table(c, p, &j.speeds_kph, "inertia_kgm2", &j.inertia_kgm2);
    c.non_negative(&at(p, "acceleration_filter_s"), j.acceleration_filter_s);

    let m = &e.motor;
    let p = "ecu.motor";
    c.positive(&at(p, "torque_limit_nm"), m.torque_limit_nm);
    if c.positive(&at(p, "base_speed_rad_s"), m.base_speed_rad_s)
        && c.finite(&at(p, "max_speed_rad_s"), m.max_speed_rad_s)
    {
        c.require(
            m.max_speed_rad_s > m.base_speed_rad_s,
            &at(p, "max_speed_rad_s"),
            format!("a number > base_speed_rad_s ({})", m.base_speed_rad_s),
            m.max_speed_rad_s,
        );
    }
    c.non_negative(&at(p, "time_constant_s"), m.time_constant_s);
    c.positive(
        &at(p, "torque_constant_nm_per_a"),
        m.torque_constant_nm_per_a,
    );
}

/// A per-speed table: a speed axis and non-negative values of the same length.
fn speed_table(c: &mut Checker, p: &str, speeds_kph: &[f64], name: &str, values: &[f64]) {
    c.axis(&at(p, "speeds_kph"), speeds_kph);
    c.same_len(&at(p, name), values.len(), "speeds_kph", speeds_kph.len());
    for (i, &k) in values.iter().enumerate() {
        c.non_negative(&format!("{p}.{name}[{i}]"), k);
    }
}

/// The form in use is checked strictly; the other form's numbers only need to be finite, so
/// a preset can carry both (the default does) and switch `form` without edits.
fn check_bst(c: &mut Checker, bst: &BstParams) {
    let p = "ecu.bst.curves";
    if bst.curves.is_empty() {
        c.push(p, "at least one BST curve", "an empty list");
        return;
    }
    c.non_negative("ecu.bst.gain", bst.gain);
    let speeds: Vec<f64> = bst.curves.iter().map(|k| k.speed_kph).collect();
    for (i, curve) in bst.curves.iter().enumerate() {
        let cp = format!("{p}[{i}]");
        let speed_path = at(&cp, "speed_kph");
        if c.non_negative(&speed_path, curve.speed_kph)
            && i > 0
            && speeds[i - 1].is_finite()
            && curve.speed_kph <= speeds[i - 1]
        {
            c.push(
                &speed_path,
                format!(
                    "curves sorted by strictly increasing speed_kph (greater than curves[{}].speed_kph = {})",
                    i - 1,
                    speeds[i - 1]
                ),
                curve.speed_kph.to_string(),
            );
        }
        match bst.form {
            BstForm::PowerLaw | BstForm::PowerLawTotal => {
                c.positive(&at(&cp, "a"), curve.a);
                c.require(
                    curve.b > 0.0 && curve.b < 1.0,
                    &at(&cp, "b"),
                    "a number in (0, 1)",
                    curve.b,
                );
                finite_all(c, &at(&cp, "swt_nm"), &curve.swt_nm);
                finite_all(c, &at(&cp, "assist_nm"), &curve.assist_nm);
            }
            BstForm::Table => {
                c.finite_unbounded(&at(&cp, "a"), curve.a);
                c.finite_unbounded(&at(&cp, "b"), curve.b);
                check_bst_table(c, &cp, curve);
            }
            BstForm::Boost => {
                c.non_negative(&at(&cp, "a"), curve.a);
                c.require(
                    curve.b >= 1.0 && curve.b.is_finite(),
                    &at(&cp, "b"),
                    "an exponent ≥ 1 (the boost law grows at least linearly)",
                    curve.b,
                );
                c.non_negative(&at(&cp, "t0_nm"), curve.t0_nm);
                finite_all(c, &at(&cp, "swt_nm"), &curve.swt_nm);
                finite_all(c, &at(&cp, "assist_nm"), &curve.assist_nm);
            }
        }
    }
}

/// The tables of a power-law or boost preset: not in use, so finite is enough (a power law
/// sampled at 8 N·m may ask for more assist than any table would).
fn finite_all(c: &mut Checker, path: &str, xs: &[f64]) {
    for (i, &x) in xs.iter().enumerate() {
        c.finite_unbounded(&format!("{path}[{i}]"), x);
    }
}

fn check_bst_table(c: &mut Checker, cp: &str, curve: &BstCurve) {
    let swt_path = at(cp, "swt_nm");
    let assist_path = at(cp, "assist_nm");
    let swt = &curve.swt_nm;
    if swt.len() < 2 {
        c.push(
            &swt_path,
            "at least 2 points for form = table",
            format!("{} points", swt.len()),
        );
    }
    for (i, &x) in swt.iter().enumerate() {
        let pi = format!("{swt_path}[{i}]");
        if !c.finite(&pi, x) {
            continue;
        }
        if i == 0 && x != 0.0 {
            c.push(&pi, "0 (the table starts at zero torque)", x.to_string());
        }
        if i > 0 && swt[i - 1].is_finite() && x <= swt[i - 1] {
            c.push(
                &pi,
                format!(
                    "strictly increasing values (greater than swt_nm[{}] = {})",
                    i - 1,
                    swt[i - 1]
                ),
                x.to_string(),
            );
        }
    }
    if curve.assist_nm.len() != swt.len() {
        c.push(
            &assist_path,
            format!("as many values as swt_nm ({} values)", swt.len()),
            format!("{} values", curve.assist_nm.len()),
        );
    }
    let assist = &curve.assist_nm;
    for (i, &y) in assist.iter().enumerate() {
        let pi = format!("{assist_path}[{i}]");
        if !c.finite(&pi, y) {
            continue;
        }
        if i == 0 && y < 0.0 {
            c.push(&pi, "a number >= 0 (assist at zero torque)", y.to_string());
        }
        if i > 0 && assist[i - 1].is_finite() && y < assist[i - 1] {
            c.push(
                &pi,
                format!(
                    "non-decreasing values (at least assist_nm[{}] = {})",
                    i - 1,
                    assist[i - 1]
                ),
                y.to_string(),
            );
        }
    }
}

fn check_options(c: &mut Checker, o: &ModelOptions) {
    let p = "options";
    // At most 100 plant steps per 1 ms ECU tick: a 1e-9 s step would be a million per tick and
    // a run of days.
    let step_ok = c.range(
        &at(p, "step_s"),
        o.step_s,
        limits::MIN_STEP_S,
        false,
        0.001,
        "s",
    );
    if step_ok {
        // The ECU runs at 1 kHz on the plant's clock.
        let ratio = 0.001 / o.step_s;
        c.require(
            ratio >= 1.0 - 1e-9 && (ratio - ratio.round()).abs() <= 1e-9,
            &at(p, "step_s"),
            "a step that divides 1 ms (0.001 / step_s an integer)",
            o.step_s,
        );
    }
    if c.positive(&at(p, "record_interval_s"), o.record_interval_s) {
        c.require(
            o.record_interval_s >= 0.001 - 1e-12,
            &at(p, "record_interval_s"),
            "at least 0.001 s",
            o.record_interval_s,
        );
        if step_ok {
            let ratio = o.record_interval_s / o.step_s;
            c.require(
                (ratio - ratio.round()).abs() <= 1e-9 * ratio.max(1.0),
                &at(p, "record_interval_s"),
                format!("a multiple of step_s ({})", o.step_s),
                o.record_interval_s,
            );
        }
    }
}

fn check_plan(c: &mut Checker, plan: &TestPlan) {
    let ramps: HashSet<&str> = plan
        .groups
        .iter()
        .filter(|g| matches!(g, CaseGroup::RampSteer(_)))
        .map(|g| g.id())
        .collect();
    let mut seen = HashSet::new();
    for (i, group) in plan.groups.iter().enumerate() {
        let p = format!("test_plan.groups[{i}]");
        let id = group.id();
        if id.trim().is_empty() {
            c.push(&at(&p, "id"), "a non-empty id", format!("{id:?}"));
        } else if !seen.insert(id) {
            c.push(
                &at(&p, "id"),
                "an id not used by another group",
                format!("{id:?} (used twice)"),
            );
        }
        let ramp_ref = |c: &mut Checker, key: &str, from: &str| {
            if !ramps.contains(from) {
                let mut known: Vec<&str> = ramps.iter().copied().collect();
                known.sort_unstable();
                c.push(
                    &at(&p, key),
                    format!("the id of a ramp_steer group ({})", known.join(", ")),
                    format!("{from:?}"),
                );
            }
        };
        match group {
            CaseGroup::RampSteer(s) => {
                c.speed(&at(&p, "speed_kph"), s.speed_kph);
                let rate_ok = c.range(
                    &at(&p, "rate_dps"),
                    s.rate_dps,
                    limits::MIN_SWA_RATE_DPS,
                    false,
                    limits::MAX_SWA_RATE_DPS,
                    "deg/s",
                );
                c.range(
                    &at(&p, "stop_ay_g"),
                    s.stop_ay_g,
                    0.0,
                    true,
                    limits::MAX_AY_G,
                    "g",
                );
                let swa_ok = c.range(
                    &at(&p, "max_swa_deg"),
                    s.max_swa_deg,
                    0.0,
                    true,
                    limits::MAX_SWA_DEG,
                    "deg",
                );
                let settle_ok = c.duration(&at(&p, "settle_s"), s.settle_s);
                if c.duration(&at(&p, "hold_s"), s.hold_s) && settle_ok && rate_ok && swa_ok {
                    c.run_length(
                        &p,
                        s.settle_s + s.max_swa_deg / s.rate_dps + s.hold_s,
                        "settle_s + max_swa_deg / rate_dps + hold_s",
                    );
                }
                if s.directions.is_empty() {
                    c.push(
                        &at(&p, "directions"),
                        "at least one of \"left\", \"right\"",
                        "an empty list",
                    );
                }
                let left = s
                    .directions
                    .iter()
                    .filter(|d| **d == Direction::Left)
                    .count();
                let right = s.directions.len() - left;
                if left > 1 || right > 1 {
                    c.push(
                        &at(&p, "directions"),
                        "each direction at most once (case ids would repeat)",
                        format!("{:?}", s.directions),
                    );
                }
            }
            CaseGroup::FrequencySweep(s) => {
                c.speed(&at(&p, "speed_kph"), s.speed_kph);
                c.require(
                    s.record_interval_s.is_finite()
                        && s.record_interval_s >= 0.001 - 1e-12
                        && s.record_interval_s * 2.0 * s.end_hz <= 0.5,
                    &at(&p, "record_interval_s"),
                    format!(
                        "between 0.001 s and 1/(4·end_hz) = {:.4} s (four samples per cycle at the top frequency)",
                        0.25 / s.end_hz
                    ),
                    s.record_interval_s,
                );
                if c.freq(&at(&p, "start_hz"), s.start_hz) && c.freq(&at(&p, "end_hz"), s.end_hz) {
                    c.require(
                        s.end_hz > s.start_hz,
                        &at(&p, "end_hz"),
                        format!("a frequency > start_hz ({})", s.start_hz),
                        s.end_hz,
                    );
                }
                let sweep_ok = c.range(
                    &at(&p, "sweep_s"),
                    s.sweep_s,
                    0.0,
                    true,
                    limits::MAX_RUN_S,
                    "s",
                );
                if sweep_ok && c.non_negative(&at(&p, "taper_s"), s.taper_s) {
                    c.require(
                        2.0 * s.taper_s <= s.sweep_s,
                        &at(&p, "taper_s"),
                        format!("at most half of sweep_s ({})", s.sweep_s),
                        s.taper_s,
                    );
                }
                let settle_ok = c.duration(&at(&p, "settle_s"), s.settle_s);
                if c.duration(&at(&p, "rest_s"), s.rest_s) && settle_ok && sweep_ok {
                    c.run_length(
                        &p,
                        s.settle_s + s.sweep_s + s.rest_s,
                        "settle_s + sweep_s + rest_s",
                    );
                }
                check_amplitude(c, &at(&p, "amplitude"), &s.amplitude);
                ramp_ref(c, "amplitude.from", &s.amplitude.from);
            }
            CaseGroup::Weave(s) => {
                c.speed(&at(&p, "speed_kph"), s.speed_kph);
                let freq_ok = c.freq(&at(&p, "freq_hz"), s.freq_hz);
                let cycles_ok = (1..=limits::MAX_COUNT).contains(&(s.cycles as usize));
                if !cycles_ok {
                    c.push(
                        &at(&p, "cycles"),
                        format!("1 to {} cycles", limits::MAX_COUNT),
                        s.cycles.to_string(),
                    );
                }
                if s.fade_in_cycles > s.cycles {
                    c.push(
                        &at(&p, "fade_in_cycles"),
                        format!("at most cycles ({})", s.cycles),
                        s.fade_in_cycles.to_string(),
                    );
                }
                if c.duration(&at(&p, "settle_s"), s.settle_s) && freq_ok && cycles_ok {
                    c.run_length(
                        &p,
                        s.settle_s + f64::from(s.cycles) / s.freq_hz,
                        "settle_s + cycles / freq_hz",
                    );
                }
                check_amplitude(c, &at(&p, "amplitude"), &s.amplitude);
                ramp_ref(c, "amplitude.from", &s.amplitude.from);
            }
            CaseGroup::SineWithDwell(s) => {
                c.speed(&at(&p, "speed_kph"), s.speed_kph);
                let freq_ok = c.freq(&at(&p, "freq_hz"), s.freq_hz);
                let dwell_ok = c.duration(&at(&p, "dwell_s"), s.dwell_s);
                if s.multipliers.len() > MAX_SWD_RUNS {
                    c.push(
                        &at(&p, "multipliers"),
                        format!("at most {MAX_SWD_RUNS} multipliers"),
                        format!("{} multipliers", s.multipliers.len()),
                    );
                }
                if s.multipliers.is_empty() {
                    c.push(
                        &at(&p, "multipliers"),
                        "at least one multiplier",
                        "an empty list",
                    );
                }
                for (k, &m) in s.multipliers.iter().enumerate() {
                    let mp = format!("{p}.multipliers[{k}]");
                    if c.range(&mp, m, 0.0, true, MAX_SWD_MULTIPLIER, "× A")
                        && k > 0
                        && s.multipliers[k - 1].is_finite()
                        && m <= s.multipliers[k - 1]
                    {
                        c.push(
                            &mp,
                            format!(
                                "strictly increasing multipliers (greater than {})",
                                s.multipliers[k - 1]
                            ),
                            m.to_string(),
                        );
                    }
                }
                c.range(
                    &at(&p, "stop_at_deg"),
                    s.stop_at_deg,
                    0.0,
                    true,
                    limits::MAX_SWA_DEG,
                    "deg",
                );
                ramp_ref(c, "reference_from", &s.reference_from);
                let settle_ok = c.duration(&at(&p, "settle_s"), s.settle_s);
                if c.duration(&at(&p, "after_s"), s.after_s) && settle_ok && freq_ok && dwell_ok {
                    // The steer is 1.5 sine cycles plus the dwell (FMVSS 126 S7.9).
                    c.run_length(
                        &p,
                        s.settle_s + 1.5 / s.freq_hz + s.dwell_s + s.after_s,
                        "settle_s + 1.5 / freq_hz + dwell_s + after_s",
                    );
                }
            }
        }
    }
}

/// Largest SWD multiplier of "A": FMVSS 126 stops at 6.5·A or 270–300°; 50·A is no test.
const MAX_SWD_MULTIPLIER: f64 = 50.0;
/// Most pilot corrections of a weave or sweep amplitude (each is a short run; 2–3 converge).
const MAX_AMPLITUDE_CORRECTIONS: u32 = 20;

fn check_amplitude(c: &mut Checker, p: &str, a: &AmplitudeSpec) {
    c.range(
        &at(p, "target_ay_g"),
        a.target_ay_g,
        0.0,
        true,
        limits::MAX_AY_G,
        "g",
    );
    if a.correct_iterations > MAX_AMPLITUDE_CORRECTIONS {
        c.push(
            &at(p, "correct_iterations"),
            format!("at most {MAX_AMPLITUDE_CORRECTIONS} pilot corrections"),
            a.correct_iterations.to_string(),
        );
    }
    c.require(
        a.tolerance > 0.0 && a.tolerance < 1.0,
        &at(p, "tolerance"),
        "a relative error in (0, 1)",
        a.tolerance,
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::setup::load::{DEFAULT_PRESET_JSON, parse_setup};

    /// The default preset with `targets.<id>` replaced by `target` (JSON).
    fn with_target(id: &str, target: serde_json::Value) -> Result<Setup, SetupError> {
        let mut tree: serde_json::Value =
            serde_json::from_str(DEFAULT_PRESET_JSON).expect("the default preset is JSON");
        tree["targets"][id] = target;
        parse_setup(&tree.to_string(), "test")
    }

    fn problems(id: &str, target: serde_json::Value) -> Vec<(String, String)> {
        match with_target(id, target) {
            Ok(_) => Vec::new(),
            Err(e) => e
                .problems()
                .iter()
                .map(|p| (p.path.clone(), p.expected.clone()))
                .collect(),
        }
    }

    /// Every numeric leaf of `tree` under `prefix` with its path (`a.b[2].c`).
    fn numeric_leaves(prefix: &str, tree: &serde_json::Value, out: &mut Vec<(String, f64)>) {
        match tree {
            serde_json::Value::Object(map) => {
                for (k, v) in map {
                    numeric_leaves(&format!("{prefix}.{k}"), v, out);
                }
            }
            serde_json::Value::Array(xs) => {
                for (i, v) in xs.iter().enumerate() {
                    numeric_leaves(&format!("{prefix}[{i}]"), v, out);
                }
            }
            serde_json::Value::Number(n) => out.push((prefix.to_owned(), n.as_f64().unwrap())),
            _ => {}
        }
    }

    /// The node at a leaf path of [`numeric_leaves`].
    fn node_at<'a>(tree: &'a mut serde_json::Value, path: &str) -> &'a mut serde_json::Value {
        let mut node = tree;
        for part in path.split('.') {
            let (key, indices) = part.split_once('[').map_or((part, ""), |(k, r)| (k, r));
            node = &mut node[key];
            for index in indices.split('[').filter(|s| !s.is_empty()) {
                node = &mut node[index.trim_end_matches(']').parse::<usize>().unwrap()];
            }
        }
        node
    }

    fn default_tree() -> serde_json::Value {
        serde_json::from_str(DEFAULT_PRESET_JSON).expect("the default preset is JSON")
    }

    /// Fields whose upper bound is part of their own check rather than the table.
    const OWN_RANGE: &[&str] = &["steering.assist_efficiency", "ecu.bst.curves[].b"];

    #[test]
    fn every_vehicle_steering_and_ecu_number_has_an_upper_bound() {
        let tree = default_tree();
        let mut leaves = Vec::new();
        for section in ["vehicle", "steering", "ecu"] {
            numeric_leaves(section, &tree[section], &mut leaves);
        }
        assert!(leaves.len() > 80, "{} leaves", leaves.len());
        let unbounded: Vec<&str> = leaves
            .iter()
            .map(|(p, _)| p.as_str())
            .filter(|p| limits::param_max(p).is_none())
            .filter(|p| {
                !OWN_RANGE
                    .iter()
                    .any(|own| limits::param_max(own).is_none() && same_field(p, own))
            })
            .collect();
        assert!(unbounded.is_empty(), "no upper bound for {unbounded:?}");
        // And the default car is within every bound it documents.
        for (p, v) in &leaves {
            if let Some((hi, _)) = limits::param_max(p) {
                assert!(v.abs() <= hi, "{p} = {v} above its bound {hi}");
            }
        }
    }

    /// `ecu.bst.curves[3].b` is the field `ecu.bst.curves[].b`.
    fn same_field(path: &str, pattern: &str) -> bool {
        let mut stripped = String::new();
        let mut in_index = false;
        for ch in path.chars() {
            match ch {
                '[' => in_index = true,
                ']' => {
                    in_index = false;
                    stripped.push_str("[]");
                }
                _ if !in_index => stripped.push(ch),
                _ => {}
            }
        }
        stripped == pattern
    }

    #[test]
    fn a_parameter_beyond_its_bound_is_refused_at_its_path_with_the_range() {
        let base = default_tree();
        let mut leaves = Vec::new();
        for section in ["vehicle", "steering", "ecu", "tyres"] {
            numeric_leaves(section, &base[section], &mut leaves);
        }
        let mut checked = 0;
        for (path, _) in &leaves {
            let Some((hi, unit)) = limits::param_max(path) else {
                continue;
            };
            for beyond in [2.0 * hi, -2.0 * hi] {
                let mut tree = base.clone();
                if path.starts_with("ecu.bst.curves") && path.contains("_nm[") {
                    // The tables are checked strictly only when they are the form in use.
                    tree["ecu"]["bst"]["form"] = "table".into();
                }
                *node_at(&mut tree, path) = beyond.into();
                let problems = match parse_setup(&tree.to_string(), "test") {
                    Ok(_) => panic!("{path} = {beyond} was accepted (bound {hi} {unit})"),
                    Err(e) => e.problems().to_vec(),
                };
                let at_path: Vec<&Problem> = problems.iter().filter(|p| p.path == *path).collect();
                assert!(
                    at_path
                        .iter()
                        .any(|p| p.expected.contains(&format!("≤ {hi} {unit}"))),
                    "{path} = {beyond}: {problems:?}"
                );
            }
            checked += 1;
        }
        assert!(checked > 80, "{checked} bounded fields checked");
    }

    #[test]
    fn a_target_may_leave_one_side_open_by_omission_or_null() {
        let s = with_target("E2", serde_json::json!({"max": 35, "weight": 0})).expect("valid");
        let e2 = &s.targets["E2"];
        assert_eq!((e2.min, e2.max), (f64::NEG_INFINITY, 35.0));
        assert_eq!(
            (e2.lower(), e2.upper(), e2.middle()),
            (None, Some(35.0), None)
        );
        assert!(e2.contains(-1e9) && e2.contains(35.0) && !e2.contains(35.1));
        let s = with_target(
            "E4",
            serde_json::json!({"min": 1.83, "max": null, "weight": 0}),
        )
        .expect("valid");
        assert_eq!(s.targets["E4"].max, f64::INFINITY);
        // The open side is written back as absent, and reads back the same.
        let text = serde_json::to_string(&s.targets["E4"]).expect("serialises");
        assert_eq!(text, r#"{"min":1.83,"weight":0.0}"#);
        let back: Target = serde_json::from_str(&text).expect("parses");
        assert_eq!(back, s.targets["E4"]);
    }

    #[test]
    fn an_open_target_needs_one_bound_and_no_weight() {
        assert_eq!(
            problems("E4", serde_json::json!({"weight": 0})),
            [(
                "targets.E4".to_string(),
                "at least one of min and max".to_string()
            )]
        );
        let weighted = problems("E4", serde_json::json!({"min": 1.83}));
        assert_eq!(weighted.len(), 1);
        assert_eq!(weighted[0].0, "targets.E4.max");
        assert!(
            weighted[0].1.contains("weight > 0 needs both"),
            "{weighted:?}"
        );
        let weighted = problems("E2", serde_json::json!({"max": 35, "weight": 2}));
        assert_eq!(weighted[0].0, "targets.E2.min");
        assert_eq!(
            problems("T1", serde_json::json!({"min": 2.0, "max": 1.0})),
            [(
                "targets.T1.max".to_string(),
                "greater than min (2)".to_string()
            )]
        );
    }

    /// A subnormal "positive" field is refused, naming it: the model multiplies by its
    /// reciprocal, which would be ∞. The smallest normal double itself is taken.
    #[test]
    fn a_subnormal_positive_field_is_rejected_by_name() {
        let mut s = crate::setup::load::default_setup().expect("the default preset");
        s.ecu.active_damping.fade_torque_nm = 1e-310;
        s.steering.friction.stribeck_velocity_mps = f64::MIN_POSITIVE;
        let problems = validation_problems(&s);
        assert_eq!(problems.len(), 1, "{problems:?}");
        assert_eq!(problems[0].path, "ecu.active_damping.fade_torque_nm");
        assert!(
            problems[0].expected.contains("smallest normal"),
            "{:?}",
            problems[0]
        );
        assert_eq!(problems[0].found, "1e-310");
    }

    #[test]
    fn the_wrong_infinity_is_rejected() {
        let mut s =
            with_target("E4", serde_json::json!({"min": 1.83, "weight": 0})).expect("valid");
        s.targets.insert(
            "E4".into(),
            Target::between(f64::INFINITY, f64::INFINITY, 0.0),
        );
        let paths: Vec<String> = validation_problems(&s)
            .into_iter()
            .map(|p| p.path)
            .collect();
        assert_eq!(paths, ["targets.E4.min"]);
        s.targets.insert(
            "E4".into(),
            Target::between(f64::NAN, f64::NEG_INFINITY, 0.0),
        );
        let paths: Vec<String> = validation_problems(&s)
            .into_iter()
            .map(|p| p.path)
            .collect();
        assert_eq!(paths, ["targets.E4.min", "targets.E4.max"]);
    }

    #[test]
    fn calibration_names_are_dcm_identifiers_and_unique() {
        let mut tree: serde_json::Value =
            serde_json::from_str(DEFAULT_PRESET_JSON).expect("the default preset is JSON");
        // A partial section keeps the defaults of the keys it leaves out.
        tree["calibration"] = serde_json::json!({"bst_map": "Veh.Assist[0]"});
        let s = parse_setup(&tree.to_string(), "test").expect("valid");
        assert_eq!(s.calibration.bst_map, "Veh.Assist[0]");
        assert_eq!(s.calibration.bst_gain, "EPAS_Bst_Gain_C");
        let paths = |calibration: serde_json::Value| -> Vec<(String, String)> {
            let mut t = tree.clone();
            t["calibration"] = calibration;
            match parse_setup(&t.to_string(), "test") {
                Ok(_) => Vec::new(),
                Err(e) => e
                    .problems()
                    .iter()
                    .map(|p| (p.path.clone(), p.found.clone()))
                    .collect(),
            }
        };
        assert_eq!(
            paths(serde_json::json!({"bst_map": "", "bst_gain": "1x", "assist_function": "a b"})),
            [
                ("calibration.bst_map".to_string(), "\"\"".to_string()),
                ("calibration.bst_gain".to_string(), "\"1x\"".to_string()),
                (
                    "calibration.assist_function".to_string(),
                    "\"a b\"".to_string()
                ),
            ]
        );
        assert_eq!(
            paths(serde_json::json!({"active_damping_gain": "EPAS_Bst_MAP"})),
            [(
                "calibration.active_damping_gain".to_string(),
                "\"EPAS_Bst_MAP\" (used twice)".to_string()
            )]
        );
        // Groups may share one ECU function.
        assert!(
            paths(serde_json::json!({"return_function": "EPAS", "damping_function": "EPAS"}))
                .is_empty()
        );
        let mut t = tree.clone();
        t["calibration"] = serde_json::json!({"bst_mapp": "X"});
        let e = parse_setup(&t.to_string(), "test").unwrap_err().to_string();
        assert!(e.contains("unknown field `bst_mapp`"), "{e}");
        assert!(
            is_dcm_identifier("_a.b[3]") && !is_dcm_identifier("ä") && !is_dcm_identifier("a\"b")
        );
    }

    #[test]
    fn the_excursion_is_normalised_by_the_range_or_the_open_bound() {
        let two_sided = Target::between(0.5, 2.0, 0.0);
        assert_eq!(two_sided.excursion(1.0), 0.0);
        assert!((two_sided.excursion(2.3) - 0.2).abs() < 1e-12);
        assert!((two_sided.excursion(0.2) - 0.2).abs() < 1e-12);
        let at_least = Target::at_least(1.83, 0.0);
        assert!((at_least.excursion(1.65) - 0.18 / 1.83).abs() < 1e-12);
        assert_eq!(at_least.excursion(9.0), 0.0);
        let at_most = Target::at_most(35.0, 0.0);
        assert!((at_most.excursion(70.0) - 1.0).abs() < 1e-12);
        assert!((Target::at_most(0.0, 0.0).excursion(0.25) - 0.25).abs() < 1e-12);
    }
}
