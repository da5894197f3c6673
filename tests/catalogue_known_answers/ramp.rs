//! Ramp steer: T9–T11, S1–S3 and E1, at 100 Hz.
//!
//! 3 s at rest, then |δH| = 13.5 °/s·(t − 3 s) in direction s (+1 left, −1 right) until
//! ay = 0.55 g, then a 2 s hold. The car is linear and lag-free:
//!   ay = δH / Uδ            Uδ = 90 °/g
//!   TH = TH0 + s·k_s·|δH|   TH0 = 0.15 N·m, k_L = 0.12, k_R = 0.10 N·m/°
//!   β  = −1.5 °/g · ay,     φ = 4 °/g · ay
//! At 100 Hz the first sample past 0.05° is 0.135°, so δ0 (the sample before) is 0 exactly.

use epas_tuner::metrics::catalogue::{ramp_metrics, reference_angle_metric};
use epas_tuner::setup::MetricOptions;
use epas_tuner::sim::{Trace, ch};

use crate::{assert_rel, detail, refusal, times, trace, value};

const U_DEG_PER_G: f64 = 90.0;
const K_LEFT: f64 = 0.12;
const K_RIGHT: f64 = 0.10;

fn ramp_trace(sign: f64, k_nm_per_deg: f64, speed: &dyn Fn(f64) -> f64) -> Trace {
    ramp_trace_with(sign, &|d| k_nm_per_deg * d, speed)
}

/// The analytic ramp with the torque rise s·(TH − TH0) = `rise`(|δH|).
fn ramp_trace_with(sign: f64, rise: &dyn Fn(f64) -> f64, speed: &dyn Fn(f64) -> f64) -> Trace {
    let t = times(0.01, 3.0 + 0.55 * U_DEG_PER_G / 13.5 + 2.0);
    let swa: Vec<f64> = t
        .iter()
        .map(|t| sign * (13.5 * (t - 3.0)).clamp(0.0, 0.55 * U_DEG_PER_G))
        .collect();
    let ay: Vec<f64> = swa.iter().map(|d| d / U_DEG_PER_G).collect();
    trace(vec![
        (
            ch::SWT_NM,
            swa.iter().map(|d| 0.15 + sign * rise(d.abs())).collect(),
        ),
        (ch::SIDESLIP_DEG, ay.iter().map(|a| -1.5 * a).collect()),
        (ch::ROLL_DEG, ay.iter().map(|a| 4.0 * a).collect()),
        (ch::SPEED_KPH, t.iter().map(|t| speed(*t)).collect()),
        (ch::SWA_DEG, swa),
        (ch::AY_G, ay),
        (ch::T_S, t),
    ])
}

/// A ramp whose rack breaks away: the torque rise s·(TH − TH0) is the torsion-bar twist
/// `K_TB`·|δ| until it reaches the breakaway torque `T_BREAK`, then `T_BREAK` + `K_SLIDE`·(|δ| −
/// δ_b) as the assist takes over (docs/model.md §11.1's picture of T9).
fn breakaway_ramp(sign: f64) -> Trace {
    let delta_b = T_BREAK / K_TB;
    let rise = |d: f64| {
        if d <= delta_b {
            K_TB * d
        } else {
            T_BREAK + K_SLIDE * (d - delta_b)
        }
    };
    ramp_trace_with(sign, &rise, &|_| 100.0)
}

/// Torsion-bar stiffness of [`breakaway_ramp`] [N·m/deg], its breakaway torque [N·m] and
/// the slope after breakaway [N·m/deg].
const K_TB: f64 = 2.0;
const T_BREAK: f64 = 1.2;
const K_SLIDE: f64 = 0.12;

#[test]
fn t9_reads_each_threshold_on_a_ramp_with_breakaway() {
    // T* = 1.5 N·m (the default, docs/metrics.md T9 card): past breakaway at 0.6°, so 0.6 + 0.3 /
    // 0.12 = 3.1°. At 0.5 and 1.0 N·m the rack is still stuck and T9 is the torsion-bar
    // twist alone: 0.25° and 0.5°, blind to the assist (why the default moved to 1.5).
    let (left, right) = (breakaway_ramp(1.0), breakaway_ramp(-1.0));
    let opts = MetricOptions::default();
    assert_eq!(opts.deadband_torque_nm, 1.5);
    let m = ramp_metrics(&[&left, &right], &opts, Some(100.0));
    let at = |torque: f64| {
        if torque <= T_BREAK {
            torque / K_TB
        } else {
            T_BREAK / K_TB + (torque - T_BREAK) / K_SLIDE
        }
    };
    // At 100 Hz (0.135° a sample) δ0 is 0 exactly, as in the ramp above, and A5 interpolates
    // linearly: exact on each straight piece, and no threshold falls in the sample interval
    // that holds the kink (0.54° … 0.675°).
    assert_rel(value(&m, "T9"), at(1.5), 1e-9, "T9 at 1.5 N·m");
    assert_rel(
        detail(&m, "T9", "mean_at_0_5_nm_deg"),
        at(0.5),
        1e-9,
        "T9 at 0.5 N·m",
    );
    assert_rel(
        detail(&m, "T9", "mean_at_1_0_nm_deg"),
        at(1.0),
        1e-9,
        "T9 at 1.0 N·m",
    );
    assert_eq!(detail(&m, "T9", "threshold_nm"), 1.5);
}

#[test]
fn ramp_metrics_read_the_analytic_ramp() {
    let steady = |_: f64| 100.0;
    let left = ramp_trace(1.0, K_LEFT, &steady);
    let right = ramp_trace(-1.0, K_RIGHT, &steady);
    let opts = MetricOptions {
        deadband_torque_nm: 1.0,
        buildup_end_ay_g: 0.3,
    };
    let m = ramp_metrics(&[&left, &right], &opts, Some(100.0));

    // T9: s·(TH − TH0) = k|δ| reaches T* = 1 N·m at |δ| = T*/k: 8.333° left, 10° right, mean
    // 9.1667°; |L − R| = 1.6667°; at T* = 0.5 N·m half of each (mean 4.5833°).
    assert_rel(
        value(&m, "T9"),
        0.5 * (1.0 / K_LEFT + 1.0 / K_RIGHT),
        1e-9,
        "T9",
    );
    assert_rel(detail(&m, "T9", "left_deg"), 1.0 / K_LEFT, 1e-9, "T9 left");
    assert_rel(
        detail(&m, "T9", "right_deg"),
        1.0 / K_RIGHT,
        1e-9,
        "T9 right",
    );
    assert_rel(
        detail(&m, "T9", "abs_left_minus_right_deg"),
        1.0 / K_RIGHT - 1.0 / K_LEFT,
        1e-9,
        "T9 |L − R|",
    );
    assert_rel(
        detail(&m, "T9", "mean_at_0_5_nm_deg"),
        0.5 * (0.5 / K_LEFT + 0.5 / K_RIGHT),
        1e-9,
        "T9 at 0.5 N·m",
    );
    assert_rel(
        detail(&m, "T9", "mean_at_1_0_nm_deg"),
        0.5 * (1.0 / K_LEFT + 1.0 / K_RIGHT),
        1e-9,
        "T9 at 1.0 N·m",
    );
    // T10: the torque rise is exactly k|δ| between the T9 point and 0.3 g: mean slope 0.11.
    assert_rel(value(&m, "T10"), 0.5 * (K_LEFT + K_RIGHT), 1e-9, "T10");
    // T11: s·TH = s·TH0 + k·Uδ·|ay|: slope k·Uδ, mean 0.11 × 90 = 9.9 N·m/g.
    assert_rel(
        value(&m, "T11"),
        0.5 * (K_LEFT + K_RIGHT) * U_DEG_PER_G,
        1e-9,
        "T11",
    );
    // S1: |δ| = Uδ·|ay|: 90 °/g. S2: s·β = −1.5·|ay|: −1.5 °/g. S3: |φ| = 4·|ay|: 4 °/g.
    assert_rel(value(&m, "S1"), U_DEG_PER_G, 1e-9, "S1");
    assert_rel(value(&m, "S2"), -1.5, 1e-9, "S2");
    assert_rel(value(&m, "S3"), 4.0, 1e-9, "S3");

    // E1: |ay| = |δ|/90 is a line, so the 0.1–0.375 g regression solved at 0.3 g gives
    // 0.3 × 90 = 27.0° in both directions.
    let (id, e1) = reference_angle_metric(&[&left, &right]);
    assert_eq!(id, "E1");
    assert_eq!(e1.expect("E1").value, 27.0);
}

#[test]
fn ramp_metrics_refuse_a_ramp_that_loses_speed() {
    // The car slows by 0.5 km/h per second once the ramp starts: 1 km/h lost after 2 s, well
    // before the 4.1 s of loading end.
    let slowing = |t: f64| 100.0 - 0.5 * (t - 3.0).max(0.0);
    let left = ramp_trace(1.0, K_LEFT, &slowing);
    let opts = MetricOptions::default();
    for speed_kph in [Some(100.0), None] {
        // Without a plan speed (measured data) the speed held before the ramp is the target.
        let m = ramp_metrics(&[&left], &opts, speed_kph);
        for id in ["T9", "T10", "T11", "S1", "S2", "S3"] {
            let why = refusal(&m, id);
            assert!(
                why.contains("leaves 100 ± 1 km/h in the loading ramp"),
                "{id}: {why}"
            );
        }
    }
}
