//! FMVSS 126 S7.11 post-processing of one sine-with-dwell run (docs/metrics.md §3.4, §5.2 E2–E4):
//! filtering, zeroing, BOS/COS, the second yaw-rate peak, the yaw-rate ratios and the lateral
//! displacement at BOS + 1.07 s.
//!
//! Everything is done on the SWA in the initial direction (`dir·δH`), never on a hard-coded sign:
//! FMVSS writes BOS as δH = −5° for a CCW start, while this crate uses ISO 8855 (CCW positive).
//! `ay` is expected in the road plane at the CG (the simulation provides it); a body-fixed
//! accelerometer must be roll-corrected by the caller (docs/metrics.md §2.3).

use super::filter::{Butterworth, moving_average_centered, rate_at};
use super::ramp::value_at_time;
use super::refusal::{
    BlockResult, Refusal, require_finite, require_len, require_same_len, sample_interval_s,
};
use super::swd_profile::SteerDirection;
use crate::sim::{Trace, ch};

/// Standard gravity, for ay in g → m/s².
pub const G_MPS2: f64 = 9.80665;
/// SWA filter cut-off (S7.11.2).
pub const SWA_CUTOFF_HZ: f64 = 10.0;
/// Yaw-rate and lateral-acceleration filter cut-off (S7.11.3).
pub const YAW_AY_CUTOFF_HZ: f64 = 6.0;
/// Order of each pass of the "12-pole phaseless" filter.
pub const FILTER_ORDER: usize = 6;
/// SW-rate threshold that marks the steer start (S7.11.5).
pub const RATE_THRESHOLD_DPS: f64 = 75.0;
/// How long the SW rate must stay above the threshold.
pub const RATE_HOLD_S: f64 = 0.2;
/// Length of the SW-rate running average.
pub const RATE_AVERAGE_S: f64 = 0.1;
/// Length of the zeroing range before the steer start.
pub const ZEROING_S: f64 = 1.0;
/// |SWA| in the initial direction that defines BOS.
pub const BOS_LEVEL_DEG: f64 = 5.0;
/// Time after BOS at which the lateral displacement is read (S5.2.3).
pub const DISPLACEMENT_TIME_S: f64 = 1.07;
/// Lowest sample rate accepted (docs/metrics.md §2.3).
pub const MIN_SAMPLE_RATE_HZ: f64 = 200.0;

/// The FMVSS 126 quantities of one SWD run. Times are on the record's clock.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwdResult {
    /// Beginning of steer: `dir·δH` reaches 5° (interpolated).
    pub t_bos_s: f64,
    /// Completion of steer: δH returns to zero after the dwell (interpolated).
    pub t_cos_s: f64,
    /// The 1.0 s zeroing range `(start, end)`; `end` is the sustained 75 deg/s instant.
    pub t_zero_range_s: (f64, f64),
    /// Second yaw-rate peak (signed, opposite to the initial yaw).
    pub peak_yaw_rate_dps: f64,
    /// When the second peak occurs.
    pub t_peak_yaw_s: f64,
    /// Yaw rate at COS + 1.0 s and COS + 1.75 s (signed).
    pub yaw_rate_cos_1_0_dps: f64,
    pub yaw_rate_cos_1_75_dps: f64,
    /// `100·ψ̇(COS + 1.0)/ψ̇_peak` (signed: > 0 still yawing in the second-peak direction).
    pub yrr_1_0_pct: f64,
    /// `100·ψ̇(COS + 1.75)/ψ̇_peak`.
    pub yrr_1_75_pct: f64,
    /// `|Y(BOS + 1.07 s)|`, the double integral of ay from BOS (docs/metrics.md E4 card).
    pub lateral_displacement_1_07_m: f64,
    /// `dir·Y(BOS + 1.07 s)`: positive when moving towards the initial steer direction.
    pub lateral_displacement_signed_m: f64,
    /// Largest |δH| (filtered, zeroed) between BOS and COS.
    pub peak_swa_deg: f64,
}

/// Post-processes one SWD run (S7.11). Inputs are raw (unfiltered) channels on a uniform grid:
/// `t_s`, `swa_deg`, `yaw_rate_dps`, `ay_g`; `dir` is the initial steer direction.
///
/// Refuses on NaN/inf, unequal lengths, a sample rate below 200 Hz, fewer than 1.0 s before the
/// steer start, a steer start never sustained, BOS/COS/second peak not found, or a record that
/// ends before COS + 1.75 s or BOS + 1.07 s.
pub fn fmvss_swd(
    t_s: &[f64],
    swa_deg: &[f64],
    yaw_rate_dps: &[f64],
    ay_g: &[f64],
    dir: SteerDirection,
) -> BlockResult<SwdResult> {
    let dt = checked_interval_s(t_s, swa_deg, yaw_rate_dps, ay_g)?;
    let s = dir.sign();
    let [mut swa, mut yaw, mut ay] = filtered(swa_deg, yaw_rate_dps, ay_g, 1.0 / dt)?;
    let i75 = steer_start(&swa, dt)?;
    let n_zero = (ZEROING_S / dt).round() as usize;
    if i75 < n_zero {
        return Err(Refusal::new(format!(
            "only {:.3} s of data before the steer start; the zeroing range needs {ZEROING_S} s",
            i75 as f64 * dt
        )));
    }
    let zero = i75 - n_zero..i75;
    for ch in [&mut swa, &mut yaw, &mut ay] {
        let offset = ch[zero.clone()].iter().sum::<f64>() / n_zero as f64;
        ch.iter_mut().for_each(|v| *v -= offset);
    }
    let steer = SteerEvents::find(t_s, dt, &swa, dir, i75)?;
    let (peak_yaw_rate_dps, t_peak_yaw_s) = second_yaw_peak(t_s, dt, &yaw, s, steer.reversal)?;

    let read =
        |t_query: f64, what: &str| value_at_time(t_s, &yaw, t_query).map_err(|r| r.context(what));
    let yaw_rate_cos_1_0_dps = read(steer.t_cos_s + 1.0, "yaw rate at COS + 1.0 s")?;
    let yaw_rate_cos_1_75_dps = read(steer.t_cos_s + 1.75, "yaw rate at COS + 1.75 s")?;

    let y_m = double_integral(t_s, &ay, steer.t_bos_s, steer.t_bos_s + DISPLACEMENT_TIME_S)
        .map_err(|r| r.context("lateral displacement at BOS + 1.07 s"))?
        * G_MPS2;

    Ok(SwdResult {
        t_bos_s: steer.t_bos_s,
        t_cos_s: steer.t_cos_s,
        t_zero_range_s: (t_s[i75 - n_zero], t_s[i75]),
        peak_yaw_rate_dps,
        t_peak_yaw_s,
        yaw_rate_cos_1_0_dps,
        yaw_rate_cos_1_75_dps,
        yrr_1_0_pct: 100.0 * yaw_rate_cos_1_0_dps / peak_yaw_rate_dps,
        yrr_1_75_pct: 100.0 * yaw_rate_cos_1_75_dps / peak_yaw_rate_dps,
        lateral_displacement_1_07_m: y_m.abs(),
        lateral_displacement_signed_m: s * y_m,
        peak_swa_deg: steer.peak_swa_deg,
    })
}

/// The input checks of [`fmvss_swd`]: equal lengths, enough samples, finite values, a uniform
/// grid of at least [`MIN_SAMPLE_RATE_HZ`]. Returns the sample interval.
fn checked_interval_s(
    t_s: &[f64],
    swa_deg: &[f64],
    yaw_rate_dps: &[f64],
    ay_g: &[f64],
) -> BlockResult<f64> {
    require_same_len("t_s", t_s, "swa_deg", swa_deg)?;
    require_same_len("t_s", t_s, "yaw_rate_dps", yaw_rate_dps)?;
    require_same_len("t_s", t_s, "ay_g", ay_g)?;
    require_len("swa_deg", swa_deg, 64)?;
    require_finite("swa_deg", swa_deg)?;
    require_finite("yaw_rate_dps", yaw_rate_dps)?;
    require_finite("ay_g", ay_g)?;
    let dt = sample_interval_s(t_s)?;
    let fs = 1.0 / dt;
    if fs < MIN_SAMPLE_RATE_HZ * (1.0 - 1e-9) {
        return Err(Refusal::new(format!(
            "SWD needs ≥ {MIN_SAMPLE_RATE_HZ} Hz sampling, got {fs:.1} Hz"
        )));
    }
    Ok(dt)
}

/// The S7.11.2–3 filters: the SWA at 10 Hz, yaw rate and ay at 6 Hz, each "12-pole phaseless"
/// (a 6th-order Butterworth forwards and backwards).
fn filtered(
    swa_deg: &[f64],
    yaw_rate_dps: &[f64],
    ay_g: &[f64],
    fs: f64,
) -> BlockResult<[Vec<f64>; 3]> {
    let swa_filter = Butterworth::lowpass(FILTER_ORDER, SWA_CUTOFF_HZ, fs)?;
    let slow_filter = Butterworth::lowpass(FILTER_ORDER, YAW_AY_CUTOFF_HZ, fs)?;
    Ok([
        swa_filter.filtfilt(swa_deg)?,
        slow_filter.filtfilt(yaw_rate_dps)?,
        slow_filter.filtfilt(ay_g)?,
    ])
}

/// Steer start (S7.11.5): the first sample where the averaged SW rate exceeds 75 deg/s and
/// stays there ≥ 0.2 s.
fn steer_start(swa: &[f64], dt: f64) -> BlockResult<usize> {
    let rate: Vec<f64> = (0..swa.len()).map(|i| rate_at(swa, i) / dt).collect();
    let rate = moving_average_centered(&rate, dt, RATE_AVERAGE_S)?;
    let hold = (RATE_HOLD_S / dt).round() as usize;
    let mut run = 0usize;
    for (i, r) in rate.iter().enumerate() {
        if r.abs() > RATE_THRESHOLD_DPS {
            run += 1;
            if run > hold {
                return Ok(i + 1 - run);
            }
        } else {
            run = 0;
        }
    }
    Err(Refusal::new(format!(
        "the SW rate never exceeds {RATE_THRESHOLD_DPS} deg/s for {RATE_HOLD_S} s"
    )))
}

/// The steer's events on the filtered, zeroed SWA.
struct SteerEvents {
    /// Beginning of steer [s] (interpolated).
    t_bos_s: f64,
    /// The first sample where the SWA has reversed after BOS.
    reversal: usize,
    /// Completion of steer [s] (interpolated).
    t_cos_s: f64,
    /// Largest |δH| between BOS and COS.
    peak_swa_deg: f64,
}

impl SteerEvents {
    /// BOS, the reversal and COS of the steer that starts at sample `i75`, in the direction
    /// `dir`.
    fn find(
        t_s: &[f64],
        dt: f64,
        swa: &[f64],
        dir: SteerDirection,
        i75: usize,
    ) -> BlockResult<Self> {
        let s = dir.sign();
        let t_at = |i: usize, frac: f64| t_s[i] + frac * dt;

        // The first 5° excursion must go the stated way: a wrong `dir` would otherwise find "BOS"
        // in the second half of the sine and report nonsense.
        if let Some(i) = (i75..swa.len()).find(|&i| swa[i].abs() >= BOS_LEVEL_DEG)
            && s * swa[i] < 0.0
        {
            return Err(Refusal::new(format!(
                "the SWA first moves against the stated initial direction {dir:?}"
            )));
        }
        // BOS: dir·δH reaches +5° (first crossing at or after the steer start).
        let ib = (i75.max(1)..swa.len())
            .find(|&i| s * swa[i] >= BOS_LEVEL_DEG)
            .ok_or_else(|| {
                Refusal::new(format!(
                    "BOS not found: the SWA never reaches {BOS_LEVEL_DEG}° in the initial direction"
                ))
            })?;
        let t_bos_s = t_at(
            ib - 1,
            crossing_frac(s * swa[ib - 1], s * swa[ib], BOS_LEVEL_DEG),
        );

        // Reversal: dir·δH changes sign after BOS.
        let irev = (ib..swa.len())
            .find(|&i| s * swa[i] <= 0.0)
            .ok_or_else(|| {
                Refusal::new("the SWA never reverses after BOS (no second half of the sine)")
            })?;

        // COS: after the dwell peak (max of −dir·δH), δH returns to zero.
        let ipk = (irev..swa.len())
            .max_by(|&a, &b| (-s * swa[a]).total_cmp(&(-s * swa[b])))
            .unwrap_or(irev);
        let ic = (ipk + 1..swa.len())
            .find(|&i| -s * swa[i] <= 0.0)
            .ok_or_else(|| {
                Refusal::new("COS not found: the SWA does not return to zero after the dwell")
            })?;
        let t_cos_s = t_at(ic - 1, crossing_frac(-s * swa[ic - 1], -s * swa[ic], 0.0));

        let peak_swa_deg = swa[ib..=ic].iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        Ok(Self {
            t_bos_s,
            reversal: irev,
            t_cos_s,
            peak_swa_deg,
        })
    }
}

/// Second yaw-rate peak: the first local maximum of −dir·ψ̇ (> 0) after the SWA's reversal,
/// refined by a parabola. Returns (signed peak [deg/s], its time [s]).
fn second_yaw_peak(
    t_s: &[f64],
    dt: f64,
    yaw: &[f64],
    s: f64,
    irev: usize,
) -> BlockResult<(f64, f64)> {
    let second = |i: usize| -s * yaw[i];
    let ip = (irev.max(1)..yaw.len() - 1)
        .find(|&i| second(i) > 0.0 && second(i) >= second(i - 1) && second(i) > second(i + 1))
        .ok_or_else(|| {
            Refusal::new("no second yaw-rate peak: the yaw rate never reverses after the SWA does")
        })?;
    let (peak, offset) = parabolic_peak(second(ip - 1), second(ip), second(ip + 1));
    Ok((-s * peak, t_s[ip] + offset * dt))
}

/// Fraction in [0, 1] where the segment `a → b` crosses `level`.
fn crossing_frac(a: f64, b: f64, level: f64) -> f64 {
    if a == b {
        0.0
    } else {
        ((level - a) / (b - a)).clamp(0.0, 1.0)
    }
}

/// Vertex of the parabola through three equally spaced samples: (value, offset in samples).
fn parabolic_peak(a: f64, b: f64, c: f64) -> (f64, f64) {
    let curvature = a - 2.0 * b + c;
    if curvature >= 0.0 {
        return (b, 0.0);
    }
    let offset = (0.5 * (a - c) / curvature).clamp(-0.5, 0.5);
    (b - 0.25 * (a - c) * offset, offset)
}

/// `∫_{t0}^{t1} ∫_{t0}^{s} a(u) du ds` for `a` linear between samples (exact for that), with the
/// start and end inside the record.
pub fn double_integral(t_s: &[f64], a: &[f64], t0_s: f64, t1_s: f64) -> BlockResult<f64> {
    require_same_len("t_s", t_s, "signal", a)?;
    let a0 = value_at_time(t_s, a, t0_s)?;
    let a1 = value_at_time(t_s, a, t1_s)?;
    if t1_s < t0_s {
        return Err(Refusal::new("double integral: end before start"));
    }
    let (mut v, mut y) = (0.0, 0.0);
    let (mut tp, mut ap) = (t0_s, a0);
    let mut step = |tn: f64, an: f64| {
        let h = tn - tp;
        y += v * h + h * h * (2.0 * ap + an) / 6.0;
        v += 0.5 * h * (ap + an);
        tp = tn;
        ap = an;
    };
    for (ti, ai) in t_s.iter().zip(a) {
        if *ti > t0_s && *ti < t1_s {
            step(*ti, *ai);
        }
    }
    step(t1_s, a1);
    Ok(y)
}

/// FMVSS 126 S7.6.1 "A": per ramp, OLS of |ay| on |SWA| over 0.1–0.375 g, solved for 0.3 g;
/// the mean of both directions, rounded to 0.1°. The test plan needs it as a pre-event (the SWD
/// amplitudes are multiples of "A") and the catalogue reports it as E1; it lives here so the
/// plan depends on the metrics and never the other way.
pub fn fmvss_a_deg(ramps: &[&Trace]) -> BlockResult<f64> {
    let mut values = Vec::new();
    for trace in ramps {
        let (Some(ay), Some(swa)) = (trace.get(ch::AY_G), trace.get(ch::SWA_DEG)) else {
            return Err(Refusal::new("ramp trace lacks ay_g or swa_deg"));
        };
        let (mut n, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
        let mut peak: f64 = 0.0;
        for (a, s) in ay.iter().zip(swa) {
            let (a, s) = (a.abs(), s.abs());
            peak = peak.max(a);
            if (0.1..=0.375).contains(&a) {
                n += 1.0;
                sx += s;
                sy += a;
                sxx += s * s;
                sxy += s * a;
            }
        }
        if peak < 0.375 {
            return Err(Refusal::new(format!(
                "the ramp reached only {peak:.3} g; \"A\" needs 0.375 g"
            )));
        }
        let denom = n * sxx - sx * sx;
        if n < 10.0 || denom.abs() < f64::EPSILON {
            return Err(Refusal::new("too few ramp samples between 0.1 and 0.375 g"));
        }
        let slope = (n * sxy - sx * sy) / denom;
        let intercept = (sy - slope * sx) / n;
        values.push((0.3 - intercept) / slope);
    }
    if values.is_empty() {
        return Err(Refusal::new("no ramp runs"));
    }
    let mean = values.iter().sum::<f64>() / values.len() as f64;
    Ok((mean * 10.0).round() / 10.0)
}
