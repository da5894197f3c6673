//! Catalogue-level known answers: for each of the 32 metrics a synthetic trace with an analytic
//! answer goes through the catalogue function that `evaluate` and `measure` call
//! (`weave_metrics`, `ramp_metrics`, `reference_angle_metric`, `sweep_metrics`, `swd_metrics`,
//! `gain_linearity`), so the wiring of channels, levels, signs and units is checked, not only
//! the blocks. Each answer is derived by hand in the comment above its assertion.

use std::collections::BTreeMap;
use std::f64::consts::PI;

use epas_tuner::evaluation::{Censored, ExtractedMap, MetricValue, report_metrics};
use epas_tuner::metrics::catalogue::{
    Extracted, SwdRun, SweepEstimator, gain_linearity, ramp_metrics, reference_angle_metric,
    swd_metrics, sweep_metrics, weave_metrics,
};
use epas_tuner::metrics::swd_profile::{SteerDirection, swd_profile, swd_timing};
use epas_tuner::metrics::{BlockResult, fmvss_swd};
use epas_tuner::setup::{MetricOptions, Target};
use epas_tuner::sim::{Trace, ch};

const G: f64 = 9.80665;

fn times(dt_s: f64, duration_s: f64) -> Vec<f64> {
    (0..=(duration_s / dt_s).round() as usize)
        .map(|i| i as f64 * dt_s)
        .collect()
}

fn trace(columns: Vec<(&str, Vec<f64>)>) -> Trace {
    Trace::from_columns(
        columns
            .into_iter()
            .map(|(n, v)| (n.to_string(), v))
            .collect(),
    )
}

fn get(list: &[Extracted], id: &str) -> BlockResult<MetricValue> {
    list.iter()
        .find(|(i, _)| *i == id)
        .map(|(_, r)| r.clone())
        .unwrap_or_else(|| panic!("{id} was not extracted"))
}

fn value(list: &[Extracted], id: &str) -> f64 {
    match get(list, id) {
        Ok(v) => v.value,
        Err(e) => panic!("{id} refused: {}", e.reason),
    }
}

fn detail(list: &[Extracted], id: &str, name: &str) -> f64 {
    let v = get(list, id).unwrap_or_else(|e| panic!("{id} refused: {}", e.reason));
    v.details
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, x)| *x)
        .unwrap_or_else(|| panic!("{id} has no detail {name}: {:?}", v.details))
}

fn refusal(list: &[Extracted], id: &str) -> String {
    match get(list, id) {
        Ok(v) => panic!("{id} should be refused, got {v:?}"),
        Err(e) => e.reason,
    }
}

#[track_caller]
fn assert_rel(actual: f64, expected: f64, tol: f64, what: &str) {
    let err = ((actual - expected) / expected).abs();
    assert!(
        err <= tol,
        "{what}: {actual} vs the analytic {expected} (relative error {err:.2e} > {tol:.0e})"
    );
}

// ---------------------------------------------------------------------------------------------
// On-centre weave: T1–T8, R1–R4, R6, R7, and R5 from two levels.
//
// Every channel is a pure sinusoid at the true frequency f = 0.21 Hz (s = ωt):
//   δH = A sin s,            A  = 20°
//   ay = a sin(s − θ),       a  = 0.3 g,    θ  = 30°   (ay lags the SWA)
//   r  = b sin(s − θr),      b  = 6 °/s,    θr = 18°
//   TH = c sin(s + φT),      c  = 3 N·m,    φT = 12°   (SWT leads the SWA; it leads ay by
//                                                       φ = φT + θ = 42°)
// The catalogue is told the nominal 0.2 Hz: A1 must measure 0.21 Hz and the harmonics must be
// read there (at 0.2 Hz the 0.21 Hz cycles would leak and the lags be scaled by 0.21/0.2).

const WEAVE_F_HZ: f64 = 0.21;
const WEAVE_NOMINAL_HZ: f64 = 0.2;
const A_DEG: f64 = 20.0;
const AY_G: f64 = 0.3;
const THETA_DEG: f64 = 30.0;
const YAW_DPS: f64 = 6.0;
const THETA_R_DEG: f64 = 18.0;
const SWT_NM: f64 = 3.0;
const PHI_T_DEG: f64 = 12.0;

fn weave_trace(swa_amplitude_deg: f64, ay_amplitude_g: f64) -> Trace {
    let t = times(0.001, 36.0);
    let w = 2.0 * PI * WEAVE_F_HZ;
    let sine = |amp: f64, shift_deg: f64| -> Vec<f64> {
        t.iter()
            .map(|t| amp * (w * t + shift_deg.to_radians()).sin())
            .collect()
    };
    trace(vec![
        (ch::SWA_DEG, sine(swa_amplitude_deg, 0.0)),
        (ch::AY_G, sine(ay_amplitude_g, -THETA_DEG)),
        (ch::YAW_RATE_DPS, sine(YAW_DPS, -THETA_R_DEG)),
        (ch::SWT_NM, sine(SWT_NM, PHI_T_DEG)),
        (ch::SPEED_KPH, vec![100.0; t.len()]),
        (ch::T_S, t),
    ])
}

#[test]
fn weave_metrics_read_the_analytic_loop() {
    let m = weave_metrics(
        &weave_trace(A_DEG, AY_G),
        WEAVE_NOMINAL_HZ,
        Some(100.0),
        Some(AY_G),
    );
    let (a, c) = (AY_G, SWT_NM);
    let phi = (PHI_T_DEG + THETA_DEG).to_radians();
    let phi_t = PHI_T_DEG.to_radians();
    let theta = THETA_DEG.to_radians();

    // T1: loop(TH vs ay) at ay = 0. Rising ay crosses at s = θ, where TH = c sin(θ + φT) = c sin φ;
    // falling at s = θ + π, TH = −c sin φ. Half-width = c sin 42° = 2.0074 N·m.
    assert_rel(value(&m, "T1"), c * phi.sin(), 1e-4, "T1");
    // T2: on each branch TH(ay) = c cos φ·ay/a ± c sin φ·√(1 − (ay/a)²); the root is even in ay,
    // so over the symmetric ±0.02 g window the slope is c cos φ / a = 7.4314 N·m/g.
    assert_rel(value(&m, "T2"), c * phi.cos() / a, 1e-3, "T2");
    // T3: at ±0.1 g the ± root terms of the two branches have opposite slopes and cancel in the
    // mean of the four: again c cos φ / a.
    assert_rel(value(&m, "T3"), c * phi.cos() / a, 1e-3, "T3");
    // T4: the midline (mean of the branches) is c cos φ·ay/a, at 0.1 g: 0.74314 N·m.
    assert_rel(value(&m, "T4"), c * phi.cos() * 0.1 / a, 1e-4, "T4");
    // T5: loop(ay vs TH) at TH = 0: TH rises through 0 at s = −φT, where ay = a sin(−φ); falls at
    // s = π − φT, ay = +a sin φ. Half-width a sin 42° = 0.20074 g.
    assert_rel(value(&m, "T5"), a * phi.sin(), 1e-4, "T5");
    // T6: TH(δ) = c cos φT·δ/A ± c sin φT·√(1 − (δ/A)²), even root: slope c cos φT / A over
    // ±0.1·A = 0.14672 N·m/deg.
    assert_rel(value(&m, "T6"), c * phi_t.cos() / A_DEG, 1e-3, "T6");
    // T7: TH at δ = 0: c sin φT (rising δ, s = 0) minus −c sin φT (falling, s = π): 2c sin 12°.
    assert_rel(value(&m, "T7"), 2.0 * c * phi_t.sin(), 1e-4, "T7");
    // T8: δ at TH = 0: −A sin φT (TH rising) and +A sin φT (falling): |width| = 2A sin 12°.
    assert_rel(value(&m, "T8"), 2.0 * A_DEG * phi_t.sin(), 1e-4, "T8");
    // R1: δ at ay = 0: A sin θ (ay rising, s = θ) and −A sin θ: |width| = 2A sin 30° = 20°.
    assert_rel(value(&m, "R1"), 2.0 * A_DEG * theta.sin(), 1e-4, "R1");

    // R2 (card: ay on δH per δ̇H branch near ay = ±0.1 g, four slopes averaged). With
    // q = 0.1/a and α = asin q, ay = +0.1 g on the rising-δ branch at s1 = α + θ and on the
    // falling-δ branch at s2 = π − α + θ. The loop's slope dAy/dδ = a cos(s − θ)/(A cos s) is
    // a cos α / (A cos(α + θ)) at s1 and a cos α / (A cos(α − θ)) at s2; at −0.1 g the same two
    // by symmetry. Mean × 100 = 1.2048 g/100°. (Inverting a fit of δ on ay, as before, gives
    // the harmonic mean of the two, 1.1547: 4 % off, which the tolerance would catch.)
    let alpha = (0.1 / a).asin();
    let slope_1 = a * alpha.cos() / (A_DEG * (alpha + theta).cos());
    let slope_2 = a * alpha.cos() / (A_DEG * (alpha - theta).cos());
    let s_ay = 100.0 * 0.5 * (slope_1 + slope_2);
    assert_rel(value(&m, "R2"), s_ay, 5e-3, "R2");
    let harmonic = 100.0 * 2.0 / (1.0 / slope_1 + 1.0 / slope_2);
    assert!(
        (value(&m, "R2") - harmonic).abs() > 0.03,
        "R2 must not invert a δ-on-ay fit"
    );

    // R3: first-harmonic yaw gain b/A = 0.3 (°/s)/°.
    assert_rel(value(&m, "R3"), YAW_DPS / A_DEG, 1e-4, "R3");
    // R4: the midline of ay(δ) is (ay_rising + ay_falling)/2 = a cos θ·δ/A, a straight line, so
    // every local slope is 100·a cos θ / A g/100°; ρ = that / S_ay = 1.0781.
    assert_rel(
        value(&m, "R4"),
        100.0 * a * theta.cos() / A_DEG / s_ay,
        5e-3,
        "R4",
    );
    // R6, R7: lags θ/(360° f) at the measured 0.21 Hz: 18/75.6 = 0.23810 s, 30/75.6 = 0.39683 s
    // (read at the nominal 0.2 Hz they would be 5 % longer). A1 measures f from interpolated
    // crossings, to ~1e-6, hence the 1e-4 tolerance of R3, R6 and R7.
    assert_rel(
        value(&m, "R6"),
        THETA_R_DEG / (360.0 * WEAVE_F_HZ),
        1e-4,
        "R6",
    );
    assert_rel(
        value(&m, "R7"),
        THETA_DEG / (360.0 * WEAVE_F_HZ),
        1e-4,
        "R7",
    );
}

#[test]
fn gain_linearity_is_the_ratio_of_the_first_harmonic_ay_gains() {
    // High level: 0.285 g over 30° = 0.0095 g/deg; low level: 0.1 g over 10° = 0.01 g/deg.
    // R5 = 0.0095 / 0.01 = 0.95, whatever the (common) lag, read at the measured 0.21 Hz.
    let high = weave_trace(30.0, 0.285);
    let low = weave_trace(10.0, 0.1);
    let r5 = gain_linearity(&high, &low, WEAVE_NOMINAL_HZ).expect("R5");
    assert_rel(r5, 0.95, 1e-6, "R5");
}

#[test]
fn weave_metrics_refuse_a_speed_outside_the_band() {
    let mut t = weave_trace(A_DEG, AY_G);
    let speed: Vec<f64> = t
        .get(ch::T_S)
        .unwrap()
        .iter()
        .map(|t| 100.0 + 0.1 * t)
        .collect();
    t = trace(vec![
        (ch::T_S, t.get(ch::T_S).unwrap().to_vec()),
        (ch::SWA_DEG, t.get(ch::SWA_DEG).unwrap().to_vec()),
        (ch::AY_G, t.get(ch::AY_G).unwrap().to_vec()),
        (ch::YAW_RATE_DPS, t.get(ch::YAW_RATE_DPS).unwrap().to_vec()),
        (ch::SWT_NM, t.get(ch::SWT_NM).unwrap().to_vec()),
        (ch::SPEED_KPH, speed),
    ]);
    let m = weave_metrics(&t, WEAVE_NOMINAL_HZ, Some(100.0), Some(AY_G));
    assert!(refusal(&m, "T1").contains("leaves 100 ± 1 km/h"));
}

// ---------------------------------------------------------------------------------------------
// Ramp steer: T9–T11, S1–S3 and E1, at 100 Hz.
//
// 3 s at rest, then |δH| = 13.5 °/s·(t − 3 s) in direction s (+1 left, −1 right) until
// ay = 0.55 g, then a 2 s hold. The car is linear and lag-free:
//   ay = δH / Uδ            Uδ = 90 °/g
//   TH = TH0 + s·k_s·|δH|   TH0 = 0.15 N·m, k_L = 0.12, k_R = 0.10 N·m/°
//   β  = −1.5 °/g · ay,     φ = 4 °/g · ay
// At 100 Hz the first sample past 0.05° is 0.135°, so δ0 (the sample before) is 0 exactly.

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

// ---------------------------------------------------------------------------------------------
// Frequency sweep: T12, R8–R11, S4, S5, at 200 Hz.
//
// δH is the docs/metrics.md §3.2 chirp (0.2 → 4 Hz log sweep over 90 s, 2 s Tukey ramps, 20° peak)
// after 3 s at rest, followed by 7 s at rest. The outputs are LTI responses of δH, integrated by
// RK4 (0.5 ms steps) on the analytic input, so the record starts and ends at rest:
//   r   = 2nd order of δH:  gain 0.3 (°/s)/°, f_n = 1.2 Hz, ζ = 0.35
//   ay  = 0.01 g/° · δH(t − 0.12 s)       (a pure delay)
//   TH  = 0.05 N·m/° · δH(t − 0.04 s)     (a pure delay)
//   φ   = 2nd order of ay:  gain 4 °/g,  f_n = 2 Hz, ζ = 0.3

const SWEEP_DT_S: f64 = 0.005;
const SWEEP_START_S: f64 = 3.0;
const SWEEP_T_S: f64 = 90.0;
const SWEEP_AMPLITUDE_DEG: f64 = 20.0;

fn chirp_deg(t: f64) -> f64 {
    let (f0, f1) = (0.2_f64, 4.0_f64);
    let tau = t - SWEEP_START_S;
    if !(0.0..=SWEEP_T_S).contains(&tau) {
        return 0.0;
    }
    let ramp = 2.0;
    let taper = if tau < ramp {
        0.5 * (1.0 - (PI * tau / ramp).cos())
    } else if tau > SWEEP_T_S - ramp {
        0.5 * (1.0 - (PI * (SWEEP_T_S - tau) / ramp).cos())
    } else {
        1.0
    };
    let k = (f1 / f0).ln();
    let phase = 2.0 * PI * f0 * SWEEP_T_S / k * ((k * tau / SWEEP_T_S).exp() - 1.0);
    SWEEP_AMPLITUDE_DEG * taper * phase.sin()
}

/// `K ωn² / (s² + 2ζωn s + ωn²)` driven by `input(t)`, sampled every `SWEEP_DT_S`.
fn second_order(
    t: &[f64],
    input: &dyn Fn(f64) -> f64,
    gain: f64,
    fn_hz: f64,
    zeta: f64,
) -> Vec<f64> {
    let wn = 2.0 * PI * fn_hz;
    let deriv = |time: f64, (x, v): (f64, f64)| {
        (v, wn * wn * (gain * input(time) - x) - 2.0 * zeta * wn * v)
    };
    let substeps = 10;
    let h = SWEEP_DT_S / substeps as f64;
    let mut state = (0.0, 0.0);
    let mut out = Vec::with_capacity(t.len());
    for &t0 in t {
        out.push(state.0);
        for k in 0..substeps {
            let s = t0 + k as f64 * h;
            let k1 = deriv(s, state);
            let k2 = deriv(
                s + 0.5 * h,
                (state.0 + 0.5 * h * k1.0, state.1 + 0.5 * h * k1.1),
            );
            let k3 = deriv(
                s + 0.5 * h,
                (state.0 + 0.5 * h * k2.0, state.1 + 0.5 * h * k2.1),
            );
            let k4 = deriv(s + h, (state.0 + h * k3.0, state.1 + h * k3.1));
            state = (
                state.0 + h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0),
                state.1 + h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1),
            );
        }
    }
    out
}

struct SweepSystem {
    yaw_fn_hz: f64,
    yaw_zeta: f64,
    ay_scale: f64,
}

const NOMINAL_SWEEP: SweepSystem = SweepSystem {
    yaw_fn_hz: 1.2,
    yaw_zeta: 0.35,
    ay_scale: 1.0,
};

fn sweep_trace(sys: &SweepSystem, swt: Option<Vec<f64>>, speed: &dyn Fn(f64) -> f64) -> Trace {
    let t = times(SWEEP_DT_S, SWEEP_START_S + SWEEP_T_S + 7.0);
    let ay_at = |time: f64| sys.ay_scale * 0.01 * chirp_deg(time - 0.12);
    trace(vec![
        (ch::SWA_DEG, t.iter().map(|t| chirp_deg(*t)).collect()),
        (ch::AY_G, t.iter().map(|t| ay_at(*t)).collect()),
        (
            ch::SWT_NM,
            swt.unwrap_or_else(|| t.iter().map(|t| 0.05 * chirp_deg(t - 0.04)).collect()),
        ),
        (
            ch::YAW_RATE_DPS,
            second_order(&t, &chirp_deg, 0.3, sys.yaw_fn_hz, sys.yaw_zeta),
        ),
        (ch::ROLL_DEG, second_order(&t, &ay_at, 4.0, 2.0, 0.3)),
        (ch::SPEED_KPH, t.iter().map(|t| speed(*t)).collect()),
        (ch::T_S, t),
    ])
}

/// `|1 − ρ²|² + (2ζρ)²`: the squared denominator of a 2nd-order gain at ρ = f/f_n.
fn denominator(rho: f64, zeta: f64) -> f64 {
    (1.0 - rho * rho).powi(2) + (2.0 * zeta * rho).powi(2)
}

/// Phase delay of a 2nd-order system at `f_hz`: atan2(2ζρ, 1 − ρ²) / (360° f).
fn second_order_delay_s(f_hz: f64, fn_hz: f64, zeta: f64) -> f64 {
    let rho = f_hz / fn_hz;
    (2.0 * zeta * rho).atan2(1.0 - rho * rho).to_degrees() / (360.0 * f_hz)
}

/// Resonance ratio over [0.3, 3] Hz with the peak inside: max|H|/|H(0.3)| =
/// √D(ρ_ref) / (2ζ√(1 − ζ²)), the peak at ρ = √(1 − 2ζ²).
fn second_order_resonance(fn_hz: f64, zeta: f64) -> f64 {
    denominator(0.3 / fn_hz, zeta).sqrt() / (2.0 * zeta * (1.0 - zeta * zeta).sqrt())
}

#[test]
fn sweep_metrics_read_the_analytic_transfer_functions() {
    let sweep = sweep_trace(&NOMINAL_SWEEP, None, &|_| 100.0);
    let m = sweep_metrics(&sweep, SweepEstimator::Etfe, Some(100.0));
    let (fn_r, zeta_r) = (NOMINAL_SWEEP.yaw_fn_hz, NOMINAL_SWEEP.yaw_zeta);

    // T12: TH = 0.05·δ(t − 0.04 s), a pure delay: phase −360°·1 Hz·0.04 s = −14.4°; the
    // relation is linear, so the 1 Hz coherence is ≈ 1.
    assert_rel(value(&m, "T12"), -14.4, 2e-3, "T12");
    assert!(detail(&m, "T12", "coherence_at_1_hz") > 0.99);
    // R8: the yaw 2nd order at 1 Hz, ρ = 1/1.2: atan2(0.5833, 0.3056) = 62.35° → 0.1732 s.
    assert_rel(
        value(&m, "R8"),
        second_order_delay_s(1.0, fn_r, zeta_r),
        5e-3,
        "R8",
    );
    // R9: ay is δ delayed by 0.12 s: the phase delay is 0.12 s at every frequency.
    assert_rel(value(&m, "R9"), 0.12, 2e-3, "R9");
    // R10: |H(ρ)|² ∝ 1/D(ρ); the gain is 3 dB below |H(0.3 Hz)| where D(ρ) = 2·D(ρ_ref),
    // ρ_ref = 0.25. With u = ρ²: u² + (4ζ² − 2)u + 1 − 2D_ref = 0, so
    // u = [(2 − 4ζ²) + √((2 − 4ζ²)² − 4(1 − 2D_ref))]/2 and f_bw = f_n √u = 1.9003 Hz.
    let d_ref = denominator(0.3 / fn_r, zeta_r);
    let b = 2.0 - 4.0 * zeta_r * zeta_r;
    let u = 0.5 * (b + (b * b - 4.0 * (1.0 - 2.0 * d_ref)).sqrt());
    let r10 = get(&m, "R10").expect("R10");
    assert_eq!(r10.censored, None);
    assert_rel(r10.value, fn_r * u.sqrt(), 3e-3, "R10");
    // R11: √D(0.25)/(2·0.35·√(1 − 0.35²)) = 1.4322, the peak at 1.2·√(1 − 2·0.35²) = 1.04 Hz.
    assert_rel(
        value(&m, "R11"),
        second_order_resonance(fn_r, zeta_r),
        3e-3,
        "R11",
    );
    // S4: roll over ay is the 2nd order at f_n = 2 Hz, ζ = 0.3: at ρ = 0.5, atan2(0.3, 0.75) =
    // 21.80° → 0.06056 s. S5: √D(0.15)/(2·0.3·√0.91) = 1.7150.
    assert_rel(
        value(&m, "S4"),
        second_order_delay_s(1.0, 2.0, 0.3),
        5e-3,
        "S4",
    );
    assert_rel(
        value(&m, "S5"),
        second_order_resonance(2.0, 0.3),
        3e-3,
        "S5",
    );

    // The H1 (Welch) path that `measure` uses on measured data reads the same system: its 20 s
    // segments see the chirp only in pieces, so it agrees to ~1 %, not to the ETFE's 0.1 %.
    let h1 = sweep_metrics(&sweep, SweepEstimator::WelchH1, None);
    for (id, expected) in [
        ("T12", -14.4),
        ("R8", second_order_delay_s(1.0, fn_r, zeta_r)),
        ("R9", 0.12),
        ("R10", fn_r * u.sqrt()),
        ("R11", second_order_resonance(fn_r, zeta_r)),
        ("S4", second_order_delay_s(1.0, 2.0, 0.3)),
        ("S5", second_order_resonance(2.0, 0.3)),
    ] {
        assert_rel(value(&h1, id), expected, 2e-2, &format!("{id} by H1"));
    }
}

#[test]
fn a_sweep_without_a_roll_channel_keeps_the_steering_and_yaw_metrics() {
    // A steering robot's log has no roll gyro: only S4 and S5 read roll, so only they are
    // refused; the others keep their analytic values (as above).
    let full = sweep_trace(&NOMINAL_SWEEP, None, &|_| 100.0);
    let no_roll = Trace::from_columns(
        full.channels()
            .iter()
            .filter(|c| c.name != ch::ROLL_DEG)
            .map(|c| (c.name.clone(), c.data.clone()))
            .collect(),
    );
    let m = sweep_metrics(&no_roll, SweepEstimator::Etfe, Some(100.0));
    assert_rel(value(&m, "T12"), -14.4, 2e-3, "T12 without roll");
    assert_rel(value(&m, "R9"), 0.12, 2e-3, "R9 without roll");
    for id in ["R8", "R10", "R11"] {
        assert!(get(&m, id).is_ok(), "{id} refused without roll");
    }
    for id in ["S4", "S5"] {
        let why = get(&m, id).expect_err("refused without roll");
        assert!(why.reason.contains("roll_deg"), "{id}: {why}");
    }
}

#[test]
fn a_bandwidth_beyond_the_band_is_censored_and_claims_only_what_its_bound_decides() {
    // Yaw 2nd order at f_n = 4 Hz, ζ = 0.6: at 3 Hz (ρ = 0.75) D = 0.1914 + 0.81 = 1.0014 while
    // D(0.075) = 0.9969, so the gain has fallen only 0.2 % by 3 Hz: R10 is "≥ 3 Hz".
    let sys = SweepSystem {
        yaw_fn_hz: 4.0,
        yaw_zeta: 0.6,
        ay_scale: 1.0,
    };
    let m = sweep_metrics(
        &sweep_trace(&sys, None, &|_| 100.0),
        SweepEstimator::Etfe,
        None,
    );
    let r10 = get(&m, "R10").expect("R10");
    assert_eq!((r10.value, r10.censored), (3.0, Some(Censored::Above)));

    let extracted: ExtractedMap = m.into_iter().collect();
    let within_for = |target: Target| {
        let targets = BTreeMap::from([("R10".to_string(), target)]);
        let rows = report_metrics(&extracted, &targets);
        let row = rows.into_iter().find(|r| r.id == "R10").expect("R10 row");
        assert_eq!(row.bound_mark(), "≥");
        row
    };
    // The realism range 1.5–4 Hz: the true value may lie above 4 Hz, so it is not "within".
    let row = within_for(Target::between(1.5, 4.0, 1.0));
    assert_eq!(row.within, None);
    let json = serde_json::to_value(&row).expect("serialises");
    assert_eq!(json["censored"], "above");
    assert_eq!(json["value"], 3.0);
    assert_eq!(json["within"], serde_json::Value::Null);
    // A lower bound alone: ≥ 3 Hz satisfies "≥ 1.5 Hz" whatever the true value.
    assert_eq!(within_for(Target::at_least(1.5, 0.0)).within, Some(true));
    // A range that ends below 3 Hz: the true value is above it for certain.
    assert_eq!(
        within_for(Target::between(1.0, 2.5, 1.0)).within,
        Some(false)
    );
    // A range starting above the bound: undecided (the true value may or may not reach 3.5).
    assert_eq!(within_for(Target::at_least(3.5, 0.0)).within, None);
}

#[test]
fn t12_is_refused_when_the_torque_is_not_coherent_with_the_angle_at_1_hz() {
    // TH is deterministic white noise (an LCG, uniform in ±1 N·m) with no relation to δH: the
    // Welch coherence at 1 Hz is then only the estimator's bias, far below 0.8.
    let n = (SWEEP_START_S + SWEEP_T_S + 7.0) / SWEEP_DT_S;
    let mut seed: u64 = 0x2545_f491_4f6c_dd1d;
    let noise: Vec<f64> = (0..=n.round() as usize)
        .map(|_| {
            seed = seed
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        })
        .collect();
    let m = sweep_metrics(
        &sweep_trace(&NOMINAL_SWEEP, Some(noise), &|_| 100.0),
        SweepEstimator::Etfe,
        Some(100.0),
    );
    let why = refusal(&m, "T12");
    assert!(
        why.starts_with("SWT/SWA coherence γ² = 0.") && why.ends_with("at 1 Hz is below 0.8"),
        "{why}"
    );
    // The vehicle channels are untouched by the torque channel.
    assert!(get(&m, "R8").is_ok());
}

#[test]
fn sweep_metrics_refuse_a_speed_drift_and_an_ay_above_the_ceiling() {
    // 1.5 km/h of drift over the record leaves the ±1 km/h band.
    let drifting = |t: f64| 100.0 + 1.5 * t / 100.0;
    let m = sweep_metrics(
        &sweep_trace(&NOMINAL_SWEEP, None, &drifting),
        SweepEstimator::Etfe,
        Some(100.0),
    );
    for id in ["T12", "R8", "R9", "R10", "R11", "S4", "S5"] {
        assert!(
            refusal(&m, id).contains("leaves 100 ± 1 km/h in the sweep"),
            "{id}"
        );
    }
    // ay scaled to a 0.5 g peak: above the 0.45 g sweep ceiling.
    let hard = SweepSystem {
        ay_scale: 2.5,
        ..NOMINAL_SWEEP
    };
    let m = sweep_metrics(
        &sweep_trace(&hard, None, &|_| 100.0),
        SweepEstimator::Etfe,
        None,
    );
    let why = refusal(&m, "R9");
    assert!(why.contains("exceeds the sweep's 0.45 g ceiling"), "{why}");
}

// ---------------------------------------------------------------------------------------------
// Sine with dwell: E2–E4, at 200 Hz.
//
// The SWA is the FMVSS profile (0.7 Hz, 0.5 s dwell) starting at ts = 3 s, amplitude A, first
// direction s. The yaw rate is two Gaussians, smooth enough that the 6 Hz filter leaves them
// (their spectra are ~1e-6 at 6 Hz); t_c = ts + 1.9286 s is the profile's completion:
//   r(t) = s·20·exp(−((t − ts − 0.35)/0.2)²) − s·30·exp(−((t − tp)/1.2)²),  tp = t_c + Δp
// The second peak is −s·30 at tp, so YRR(x) = 100·exp(−((t_COS + x − tp)/1.2)²), signed like
// the peak. ay grows linearly in the steer direction from ts: ay = s·j·(t − ts) g. With
// u = t − ts, v = g·j·(u² − u_B²)/2 from BOS and Y = g·j·[(u³ − u_B³)/6 − u_B²(u − u_B)/2],
// read at u = u_B + 1.07 s, u_B = t_BOS − ts.
//
// BOS and COS are the S7.11 instants on the 10 Hz filtered SWA: the filter rounds the kinks
// where the sine leaves and rejoins zero, which moves COS ~15 ms after t_c (and BOS by less
// than 1 ms from asin(5/A)/(2π·0.7) after ts). The answers therefore use the instants
// `fmvss_swd` reports, after checking they are where the profile puts them.

const SWD_TS: f64 = 3.0;
const SWD_PEAK_WIDTH_S: f64 = 1.2;

fn swd_trace(
    amplitude_deg: f64,
    dir: SteerDirection,
    peak_delay_s: f64,
    jerk_g_per_s: f64,
    speed_kph: f64,
) -> Trace {
    let s = dir.sign();
    let timing = swd_timing(0.7, 0.5);
    let t = times(0.005, SWD_TS + timing.completion_s + 4.0);
    let tp = SWD_TS + timing.completion_s + peak_delay_s;
    trace(vec![
        (
            ch::SWA_DEG,
            t.iter()
                .map(|t| swd_profile(t - SWD_TS, amplitude_deg, 0.7, 0.5, dir).0)
                .collect(),
        ),
        (
            ch::YAW_RATE_DPS,
            t.iter()
                .map(|t| {
                    s * 20.0 * (-((t - SWD_TS - 0.35) / 0.2).powi(2)).exp()
                        - s * 30.0 * (-((t - tp) / SWD_PEAK_WIDTH_S).powi(2)).exp()
                })
                .collect(),
        ),
        (
            ch::AY_G,
            t.iter()
                .map(|t| s * jerk_g_per_s * (t - SWD_TS).max(0.0))
                .collect(),
        ),
        (ch::SWT_NM, vec![0.0; t.len()]),
        (ch::SPEED_KPH, vec![speed_kph; t.len()]),
        (ch::T_S, t),
    ])
}

/// `(t_BOS, t_COS)` by the S7.11 rule, checked against the profile's nominal instants.
fn swd_instants(trace: &Trace, amplitude_deg: f64, dir: SteerDirection) -> (f64, f64) {
    let r = fmvss_swd(
        trace.get(ch::T_S).unwrap(),
        trace.get(ch::SWA_DEG).unwrap(),
        trace.get(ch::YAW_RATE_DPS).unwrap(),
        trace.get(ch::AY_G).unwrap(),
        dir,
    )
    .expect("the SWD block reads the synthetic run");
    let bos_nominal = SWD_TS + (5.0 / amplitude_deg).asin() / (2.0 * PI * 0.7);
    let cos_nominal = SWD_TS + swd_timing(0.7, 0.5).completion_s;
    assert!((r.t_bos_s - bos_nominal).abs() < 2e-3, "BOS {}", r.t_bos_s);
    assert!((r.t_cos_s - cos_nominal).abs() < 0.03, "COS {}", r.t_cos_s);
    (r.t_bos_s, r.t_cos_s)
}

fn yrr_pct(t_cos_s: f64, x_s: f64, peak_delay_s: f64) -> f64 {
    let tp = SWD_TS + swd_timing(0.7, 0.5).completion_s + peak_delay_s;
    100.0 * (-((t_cos_s + x_s - tp) / SWD_PEAK_WIDTH_S).powi(2)).exp()
}

fn displacement_m(t_bos_s: f64, jerk_g_per_s: f64) -> f64 {
    let u_b = t_bos_s - SWD_TS;
    let u = u_b + 1.07;
    G * jerk_g_per_s * ((u.powi(3) - u_b.powi(3)) / 6.0 - u_b * u_b * (u - u_b) / 2.0)
}

#[test]
fn swd_metrics_take_the_worst_run_and_e4_only_from_runs_of_5a_and_more() {
    // Run 1 (left, 5·A with A = 20°): yaw peak 0.9 s after t_c, ay at 0.5 g/s.
    // Run 2 (right, 2·A): yaw peak 1.2 s after t_c, ay at 0.1 g/s.
    let run1 = swd_trace(100.0, SteerDirection::Left, 0.9, 0.5, 80.0);
    let run2 = swd_trace(40.0, SteerDirection::Right, 1.2, 0.1, 80.0);
    let (bos1, cos1) = swd_instants(&run1, 100.0, SteerDirection::Left);
    let (_, cos2) = swd_instants(&run2, 40.0, SteerDirection::Right);
    let m = swd_metrics(&[
        SwdRun {
            trace: &run1,
            sign: 1.0,
            multiplier: Some(5.0),
        },
        SwdRun {
            trace: &run2,
            sign: -1.0,
            multiplier: Some(2.0),
        },
    ]);
    // E2 = the larger YRR(1 s): run 1, 100·exp(−(0.1/1.2)²) ≈ 99.3 % (run 2 ≈ 97.3 %).
    let e2 = [yrr_pct(cos1, 1.0, 0.9), yrr_pct(cos2, 1.0, 1.2)];
    assert!(e2[0] > e2[1]);
    assert_rel(value(&m, "E2"), e2[0], 2e-3, "E2");
    // E3 = the larger YRR(1.75 s): run 2, 100·exp(−(0.55/1.2)²) ≈ 81.0 % (run 1 ≈ 60.6 %).
    let e3 = [yrr_pct(cos1, 1.75, 0.9), yrr_pct(cos2, 1.75, 1.2)];
    assert!(e3[1] > e3[0]);
    assert_rel(value(&m, "E3"), e3[1], 2e-3, "E3");
    // E4 = the smallest |Y| over the runs of ≥ 5A, so run 1 alone: with u_B ≈ 0.0114 s,
    // Y ≈ 9.80665·0.5·1.0814³/6 ≈ 1.033 m (run 2's ≈ 0.2 m would be the minimum had it counted).
    assert_rel(value(&m, "E4"), displacement_m(bos1, 0.5), 5e-3, "E4");
    assert!(value(&m, "E4") > 0.9);
}

#[test]
fn swd_metrics_refuse_a_run_not_started_at_80_kph() {
    // 77 km/h at steer start is outside FMVSS S7.9.1's 80 ± 2 km/h.
    let run = swd_trace(100.0, SteerDirection::Left, 0.9, 0.5, 77.0);
    let m = swd_metrics(&[SwdRun {
        trace: &run,
        sign: 1.0,
        multiplier: Some(5.0),
    }]);
    for id in ["E2", "E3", "E4"] {
        let why = refusal(&m, id);
        assert!(
            why.contains("speed 77.00 km/h at steer start") && why.contains("80 ± 2 km/h"),
            "{id}: {why}"
        );
    }
}
