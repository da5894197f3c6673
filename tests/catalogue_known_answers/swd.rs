//! Sine with dwell: E2–E4, at 200 Hz.
//!
//! The SWA is the FMVSS profile (0.7 Hz, 0.5 s dwell) starting at ts = 3 s, amplitude A, first
//! direction s. The yaw rate is two Gaussians, smooth enough that the 6 Hz filter leaves them
//! (their spectra are ~1e-6 at 6 Hz); t_c = ts + 1.9286 s is the profile's completion:
//!   r(t) = s·20·exp(−((t − ts − 0.35)/0.2)²) − s·30·exp(−((t − tp)/1.2)²),  tp = t_c + Δp
//! The second peak is −s·30 at tp, so YRR(x) = 100·exp(−((t_COS + x − tp)/1.2)²), signed like
//! the peak. ay grows linearly in the steer direction from ts: ay = s·j·(t − ts) g. With
//! u = t − ts, v = g·j·(u² − u_B²)/2 from BOS and Y = g·j·[(u³ − u_B³)/6 − u_B²(u − u_B)/2],
//! read at u = u_B + 1.07 s, u_B = t_BOS − ts.
//!
//! BOS and COS are the S7.11 instants on the 10 Hz filtered SWA: the filter rounds the kinks
//! where the sine leaves and rejoins zero, which moves COS ~15 ms after t_c (and BOS by less
//! than 1 ms from asin(5/A)/(2π·0.7) after ts). The answers therefore use the instants
//! `fmvss_swd` reports, after checking they are where the profile puts them.

use std::f64::consts::PI;

use epas_tuner::metrics::catalogue::{SwdRun, swd_metrics};
use epas_tuner::metrics::fmvss_swd;
use epas_tuner::metrics::swd_profile::{SteerDirection, swd_profile, swd_timing};
use epas_tuner::sim::{Trace, ch};

use crate::{G, assert_rel, refusal, times, trace, value};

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
