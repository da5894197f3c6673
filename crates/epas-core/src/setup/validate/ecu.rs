//! Validation of the `ecu` section: the BST (the curves of the form in use strictly, the other
//! form's numbers only finite), compensator, active return and damping, friction and inertia
//! compensation, motor.

use super::super::Setup;
use super::super::params::{BstCurve, BstForm};
use super::checker::{Checker, at};

/// The ECU section, in field order.
pub(super) fn check_ecu(c: &mut Checker, setup: &Setup) {
    let e = &setup.ecu;
    c.param(setup, "ecu.torque_sensor_filter_s");
    check_bst(c, setup);

    c.param(setup, "ecu.compensator.lead_time_s");
    c.param(setup, "ecu.compensator.derivative_filter_s");
    c.param(setup, "ecu.compensator.torque_rate_gain_s");

    let r = &e.active_return;
    let p = "ecu.active_return";
    c.param(setup, "ecu.active_return.gain");
    speed_table(
        c,
        p,
        &r.speeds_kph,
        "stiffness_nm_per_deg",
        &r.stiffness_nm_per_deg,
    );
    c.param(setup, "ecu.active_return.rate_damping_nms_per_rad");
    c.param(setup, "ecu.active_return.fade_torque_nm");
    c.param(setup, "ecu.active_return.max_torque_nm");

    let d = &e.active_damping;
    let p = "ecu.active_damping";
    c.param(setup, "ecu.active_damping.gain");
    speed_table(
        c,
        p,
        &d.speeds_kph,
        "damping_nms_per_rad",
        &d.damping_nms_per_rad,
    );
    c.param(setup, "ecu.active_damping.fade_torque_nm");

    let f = &e.friction_compensation;
    let p = "ecu.friction_compensation";
    c.param(setup, "ecu.friction_compensation.gain");
    speed_table(c, p, &f.speeds_kph, "torque_nm", &f.torque_nm);
    c.param(setup, "ecu.friction_compensation.rate_scale_rad_s");
    c.param(setup, "ecu.friction_compensation.rate_filter_s");
    c.param(setup, "ecu.friction_compensation.fade_torque_nm");
    c.param(setup, "ecu.friction_compensation.max_torque_nm");

    let j = &e.inertia_compensation;
    let p = "ecu.inertia_compensation";
    c.param(setup, "ecu.inertia_compensation.gain");
    speed_table(c, p, &j.speeds_kph, "inertia_kgm2", &j.inertia_kgm2);
    c.param(setup, "ecu.inertia_compensation.acceleration_filter_s");

    let m = &e.motor;
    let p = "ecu.motor";
    c.param(setup, "ecu.motor.torque_limit_nm");
    if c.param(setup, "ecu.motor.base_speed_rad_s") && c.param(setup, "ecu.motor.max_speed_rad_s") {
        c.require(
            m.max_speed_rad_s > m.base_speed_rad_s,
            &at(p, "max_speed_rad_s"),
            format!("a number > base_speed_rad_s ({})", m.base_speed_rad_s),
            m.max_speed_rad_s,
        );
    }
    c.param(setup, "ecu.motor.time_constant_s");
    c.param(setup, "ecu.motor.torque_constant_nm_per_a");
}

/// A per-speed table: a speed axis and non-negative values of the same length.
/// A speed table of the ECU: its axis, a value per speed, each ≥ 0 within its bound.
fn speed_table(c: &mut Checker, p: &str, speeds_kph: &[f64], name: &str, values: &[f64]) {
    c.axis(&at(p, "speeds_kph"), speeds_kph);
    c.same_len(&at(p, name), values.len(), "speeds_kph", speeds_kph.len());
    for (i, &k) in values.iter().enumerate() {
        c.non_negative(&format!("{p}.{name}[{i}]"), k);
    }
}

/// The form in use is checked strictly; the other form's numbers only need to be finite, so
/// a preset can carry both (the default does) and switch `form` without edits.
fn check_bst(c: &mut Checker, setup: &Setup) {
    let bst = &setup.ecu.bst;
    let p = "ecu.bst.curves";
    if bst.curves.is_empty() {
        c.push(p, "at least one BST curve", "an empty list");
        return;
    }
    c.param(setup, "ecu.bst.gain");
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
                finite_all(c, &at(&cp, "swt_nm"), &curve.torsion_bar_torque_nm);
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
                finite_all(c, &at(&cp, "swt_nm"), &curve.torsion_bar_torque_nm);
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

/// A BST curve of `form = table`: torque points from 0 strictly up, as many assist values,
/// the assist from >= 0 non-decreasing.
fn check_bst_table(c: &mut Checker, cp: &str, curve: &BstCurve) {
    let swt_path = at(cp, "swt_nm");
    let assist_path = at(cp, "assist_nm");
    let swt = &curve.torsion_bar_torque_nm;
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
