//! The on-centre weave family: the integer-cycle analysis window (A1, A8) and the metrics read
//! from it, T1–T8, R1–R4, R6, R7, and R5 from two weaves.

use super::{Extracted, SPEED_TOLERANCE_KPH, channel, plain, require_speed_band};
use crate::metrics::refusal::{BlockResult, Refusal};
use crate::metrics::{
    BranchRule, Window, branch_crossings, branch_crossings_levels, branch_gradient,
    branch_gradient_symmetric, branch_slopes_selected, cycle_window, first_harmonic, ramp::ols,
};
use crate::sim::{Trace, ch};

/// On-centre validity ceiling (A8).
pub const OC_MAX_AY_G: f64 = 0.35;

/// The analysed part of an on-centre weave: integer cycles after the first, with A8 checks.
pub struct WeaveWindow {
    pub t: Vec<f64>,
    pub swa: Vec<f64>,
    pub swt: Vec<f64>,
    pub ay: Vec<f64>,
    pub yaw: Vec<f64>,
    pub swa_amplitude_deg: f64,
    pub peak_ay_g: f64,
    pub freq_hz: f64,
}

/// Cycles dropped after the first accepted SWA crossing of a weave: the fade-in ends there, so
/// the next cycle still carries its transient.
pub const WEAVE_DISCARD_CYCLES: usize = 1;
/// Fewest whole weave cycles the on-centre metrics accept (A8).
pub const WEAVE_MIN_CYCLES: usize = 4;
/// The dropped cycles span at least this long [s]. A1 drops one cycle, which at the plan's
/// 0.2 Hz is 5 s; at 1 Hz it is 0.5 s past a one-cycle fade-in, and the car is still in its
/// lateral transient (measured at 140 km/h, ±30°: ay 4 % over its steady amplitude in that
/// cycle, 0.9 % in the next). Steady cycles are what A1 and docs/model.md §6.3b ask for, so above
/// 0.5 Hz as many whole cycles are dropped as make 2 s; at and below it nothing changes.
pub const WEAVE_DISCARD_MIN_S: f64 = 2.0;

/// Cycles a weave at `freq_hz` drops after its first accepted crossing: one (A1), or as many
/// as span [`WEAVE_DISCARD_MIN_S`].
pub fn weave_discard_cycles(freq_hz: f64) -> usize {
    let by_time = (WEAVE_DISCARD_MIN_S * freq_hz).ceil();
    if by_time.is_finite() && by_time > WEAVE_DISCARD_CYCLES as f64 {
        by_time as usize
    } else {
        WEAVE_DISCARD_CYCLES
    }
}

/// A1 on a weave: the integer-cycle window of the SWA, the steady cycles after the first. The
/// on-centre metrics and the loop-smoothness check both read this window, so they judge the
/// same cycles.
pub fn weave_cycle_window(trace: &Trace, freq_hz: f64) -> BlockResult<Window> {
    cycle_window(
        channel(trace, ch::T_S)?,
        channel(trace, ch::SWA_DEG)?,
        freq_hz,
        weave_discard_cycles(freq_hz),
        WEAVE_MIN_CYCLES,
    )
}

/// A1 + A8 on a weave: window, speed band, ay ceiling and (if given) the target ay band.
pub fn weave_window(
    trace: &Trace,
    freq_hz: f64,
    speed_kph: Option<f64>,
    target_ay_g: Option<f64>,
) -> BlockResult<WeaveWindow> {
    let w = weave_cycle_window(trace, freq_hz)?;
    let cut =
        |name: &str| -> BlockResult<Vec<f64>> { Ok(w.slice(channel(trace, name)?)?.to_vec()) };
    let speed = cut(ch::SPEED_KPH)?;
    if let Some(v) = speed_kph {
        require_speed_band(&speed, v, SPEED_TOLERANCE_KPH, "the analysis window")?;
    }
    let ay = cut(ch::AY_G)?;
    let peak_ay_g = ay.iter().fold(0.0_f64, |m, a| m.max(a.abs()));
    if peak_ay_g > OC_MAX_AY_G {
        return Err(Refusal::new(format!(
            "peak |ay| {peak_ay_g:.3} g exceeds the on-centre ceiling of {OC_MAX_AY_G} g"
        )));
    }
    if let Some(target) = target_ay_g
        && ((peak_ay_g - target) / target).abs() > 0.15
    {
        return Err(Refusal::new(format!(
            "peak |ay| {peak_ay_g:.3} g is outside ±15 % of the {target} g target"
        )));
    }
    let swa_w = cut(ch::SWA_DEG)?;
    let swa_amplitude_deg = swa_w.iter().fold(0.0_f64, |m, a| m.max(a.abs()));
    Ok(WeaveWindow {
        t: cut(ch::T_S)?,
        swt: cut(ch::SWT_NM)?,
        yaw: cut(ch::YAW_RATE_DPS)?,
        swa: swa_w,
        ay,
        swa_amplitude_deg,
        peak_ay_g,
        freq_hz: w.freq_hz,
    })
}

/// On-centre metrics T1–T8, R1–R4, R6, R7 from one weave.
pub fn weave_metrics(
    trace: &Trace,
    freq_hz: f64,
    speed_kph: Option<f64>,
    target_ay_g: Option<f64>,
) -> Vec<Extracted> {
    const IDS: [&str; 14] = [
        "T1", "T2", "T3", "T4", "T5", "T6", "T7", "T8", "R1", "R2", "R3", "R4", "R6", "R7",
    ];
    let w = match weave_window(trace, freq_hz, speed_kph, target_ay_g) {
        Ok(w) => w,
        Err(e) => return IDS.iter().map(|id| (*id, Err(e.clone()))).collect(),
    };
    // The harmonics are read at the frequency A1 measured from the SWA crossings: a weave that
    // ran off its nominal frequency would otherwise leak into a DFT bin beside its own.
    let f = w.freq_hz;
    let t1 = branch_crossings(&w.ay, &w.swt, 0.0).map(|c| c.half_width);
    let t2 = branch_gradient(&w.ay, &w.swt, 0.0, 0.02);
    let needs_015 = || -> BlockResult<()> {
        if w.peak_ay_g < 0.15 {
            Err(Refusal::new(format!(
                "peak |ay| {:.3} g < 0.15 g: the 0.1 g level is not covered",
                w.peak_ay_g
            )))
        } else {
            Ok(())
        }
    };
    let t3 = needs_015()
        .and_then(|_| branch_gradient_symmetric(&w.ay, &w.swt, 0.1, 0.02).map(|g| g.mean));
    let t4 = needs_015().and_then(|_| {
        let plus = branch_crossings(&w.ay, &w.swt, 0.1)?;
        let minus = branch_crossings(&w.ay, &w.swt, -0.1)?;
        Ok(0.5 * (plus.midline.abs() + minus.midline.abs()))
    });
    let t5 = branch_crossings(&w.swt, &w.ay, 0.0).map(|c| c.half_width);
    let t6 = branch_gradient(&w.swa, &w.swt, 0.0, 0.10 * w.swa_amplitude_deg);
    let t7 = branch_crossings(&w.swa, &w.swt, 0.0).map(|c| c.width);
    let t8 = branch_crossings(&w.swt, &w.swa, 0.0).map(|c| c.width.abs());
    let r1 = branch_crossings(&w.ay, &w.swa, 0.0).map(|c| c.width.abs());
    let r2 = needs_015().and_then(|_| steering_sensitivity(&w));
    let r3 = first_harmonic(&w.t, &w.swa, &w.yaw, f).map(|h| h.gain);
    let r4 = r2.clone().and_then(|s_ay| sensitivity_ratio(&w, s_ay));
    let r6 = first_harmonic(&w.t, &w.swa, &w.yaw, f).map(|h| h.lag_s);
    let r7 = first_harmonic(&w.t, &w.swa, &w.ay, f).map(|h| h.lag_s);
    vec![
        plain("T1", t1),
        plain("T2", t2),
        plain("T3", t3),
        plain("T4", t4),
        plain("T5", t5),
        plain("T6", t6),
        plain("T7", t7),
        plain("T8", t8),
        plain("R1", r1),
        plain("R2", r2),
        plain("R3", r3),
        plain("R4", r4),
        plain("R6", r6),
        plain("R7", r7),
    ]
}

/// Level and half-window of the R2 fit: samples with |ay ∓ 0.1 g| ≤ 0.02 g.
const R2_LEVEL_G: f64 = 0.1;
const R2_HALF_WINDOW_G: f64 = 0.02;

/// R2 as its card says: per side (ay ≈ +0.1 g and −0.1 g) and per branch (the sign of δ̇H), an
/// OLS fit of ay on δH over the samples near the level; the mean of the four slopes, in g/100°.
fn steering_sensitivity(w: &WeaveWindow) -> BlockResult<f64> {
    let rule = BranchRule::default();
    let mut sum = 0.0;
    for level in [R2_LEVEL_G, -R2_LEVEL_G] {
        let slopes = branch_slopes_selected(&w.swa, &w.ay, &w.ay, level, R2_HALF_WINDOW_G, rule)
            .map_err(|r| r.context(&format!("R2 fit of ay on SWA near {level} g")))?;
        sum += slopes.rising + slopes.falling;
    }
    Ok(100.0 * sum / 4.0)
}

/// R4: minimum local slope of the loop midline ay(δH) within |ay| ≤ 0.1 g, over S_ay.
fn sensitivity_ratio(w: &WeaveWindow, s_ay_g_per_100deg: f64) -> BlockResult<f64> {
    let delta_01 = 0.1 / (s_ay_g_per_100deg / 100.0);
    if !(delta_01.is_finite() && delta_01 > 0.0 && delta_01 < w.swa_amplitude_deg) {
        return Err(Refusal::new("the 0.1 g level lies outside the weave"));
    }
    let n = 21;
    let levels: Vec<f64> = (0..n)
        .map(|k| -delta_01 + 2.0 * delta_01 * k as f64 / (n - 1) as f64)
        .collect();
    let crossings = branch_crossings_levels(&w.swa, &w.ay, &levels, BranchRule::default())?;
    let mid: Vec<(f64, f64)> = levels
        .iter()
        .zip(&crossings)
        .map(|(&level, c)| (level, c.midline))
        .collect();
    let half = 0.1 * w.swa_amplitude_deg;
    let mut s_min = f64::INFINITY;
    for &(x0, _) in &mid {
        let pts = mid
            .iter()
            .copied()
            .filter(|(x, _)| (x - x0).abs() <= half + 1e-12);
        if let Ok(fit) = ols(pts) {
            s_min = s_min.min(fit.slope * 100.0);
        }
    }
    if !s_min.is_finite() {
        return Err(Refusal::new("too few midline points for a local slope"));
    }
    Ok(s_min / s_ay_g_per_100deg)
}

/// R5: first-harmonic ay gain of the high-level weave over the low-level one.
pub fn gain_linearity(high: &Trace, low: &Trace, freq_hz: f64) -> BlockResult<f64> {
    let gain = |t: &Trace| -> BlockResult<f64> {
        let w = weave_window(t, freq_hz, None, None)?;
        // At the measured frequency, as for the other weave metrics.
        first_harmonic(&w.t, &w.swa, &w.ay, w.freq_hz).map(|h| h.gain)
    };
    let (hi, lo) = (gain(high)?, gain(low)?);
    if lo <= 0.0 {
        return Err(Refusal::new("the low-level weave has no ay response"));
    }
    Ok(hi / lo)
}
