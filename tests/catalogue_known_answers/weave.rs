//! On-centre weave: T1–T8, R1–R4, R6, R7, and R5 from two levels.
//!
//! Every channel is a pure sinusoid at the true frequency f = 0.21 Hz (s = ωt):
//!   δH = A sin s,            A  = 20°
//!   ay = a sin(s − θ),       a  = 0.3 g,    θ  = 30°   (ay lags the SWA)
//!   r  = b sin(s − θr),      b  = 6 °/s,    θr = 18°
//!   TH = c sin(s + φT),      c  = 3 N·m,    φT = 12°   (SWT leads the SWA; it leads ay by
//!                                                       φ = φT + θ = 42°)
//! The catalogue is told the nominal 0.2 Hz: A1 must measure 0.21 Hz and the harmonics must be
//! read there (at 0.2 Hz the 0.21 Hz cycles would leak and the lags be scaled by 0.21/0.2).

use std::f64::consts::PI;

use epas_tuner::metrics::catalogue::{gain_linearity, weave_metrics};
use epas_tuner::sim::{Trace, ch};

use crate::{assert_rel, refusal, times, trace, value};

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
