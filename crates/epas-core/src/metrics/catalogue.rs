//! The 32-metric catalogue (docs/metrics.md §5): stable ids, names and units, and the extraction of
//! each metric from the traces of its manoeuvre, built on the blocks A1–A8. Extraction is per
//! manoeuvre type, so `measure` runs the same code on a measured CSV.

use super::refusal::{BlockResult, Refusal};
use super::report::MetricValue;
use super::{
    Bandwidth, BranchRule, EtfeOptions, FreqResponse, MIN_COHERENCE_MEASURED, SteerDirection,
    WelchOptions, branch_crossings, branch_crossings_levels, branch_gradient,
    branch_gradient_symmetric, branch_slopes_selected, cycle_window, etfe, etfe_with,
    first_harmonic, fmvss_swd,
    freq::{F_MAX_HZ, F_REF_HZ, PRE_REST_S, default_grid_hz},
    ramp::{ols, value_at_time},
    range_gradient, welch_h1,
};
use rayon::prelude::*;

use crate::setup::MetricOptions;
use crate::sim::{Trace, ch};

/// Static description of one metric.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MetricDef {
    pub id: &'static str,
    pub name: &'static str,
    pub unit: &'static str,
    /// The nominal test case(s) it is read from.
    pub source: &'static str,
}

/// All 32 metrics in report order.
pub const CATALOGUE: [MetricDef; 32] = [
    MetricDef {
        id: "T1",
        name: "Friction feel (SWT at 0 g)",
        unit: "N·m",
        source: "OC-100-ay3",
    },
    MetricDef {
        id: "T2",
        name: "SWT gradient at 0 g",
        unit: "N·m/g",
        source: "OC-100-ay3",
    },
    MetricDef {
        id: "T3",
        name: "SWT gradient at 0.1 g",
        unit: "N·m/g",
        source: "OC-100-ay3",
    },
    MetricDef {
        id: "T4",
        name: "SWT at 0.1 g (effort level)",
        unit: "N·m",
        source: "OC-100-ay3",
    },
    MetricDef {
        id: "T5",
        name: "Lateral acceleration at 0 N·m",
        unit: "g",
        source: "OC-100-ay3",
    },
    MetricDef {
        id: "T6",
        name: "Steering stiffness at 0° SWA",
        unit: "N·m/deg",
        source: "OC-100-ay3",
    },
    MetricDef {
        id: "T7",
        name: "Torque hysteresis at 0° SWA",
        unit: "N·m",
        source: "OC-100-ay3",
    },
    MetricDef {
        id: "T8",
        name: "On-centre torque deadband (SWA width at 0 N·m)",
        unit: "deg",
        source: "OC-100-ay3",
    },
    MetricDef {
        id: "T9",
        name: "Torque deadband (ramp)",
        unit: "deg",
        source: "RS-100-L/R",
    },
    MetricDef {
        id: "T10",
        name: "Torque build-up (ramp)",
        unit: "N·m/deg",
        source: "RS-100-L/R",
    },
    MetricDef {
        id: "T11",
        name: "Off-centre SWT gradient vs ay",
        unit: "N·m/g",
        source: "RS-100-L/R",
    },
    MetricDef {
        id: "T12",
        name: "Dynamic torque phase (SWT vs SWA at 1 Hz)",
        unit: "deg",
        source: "FS-100-ay3",
    },
    MetricDef {
        id: "R1",
        name: "Window (SWA hysteresis at 0 g)",
        unit: "deg",
        source: "OC-100-ay3",
    },
    MetricDef {
        id: "R2",
        name: "Lateral-acceleration response gain (at 0.1 g)",
        unit: "g/100deg",
        source: "OC-100-ay3",
    },
    MetricDef {
        id: "R3",
        name: "Yaw-rate response gain at 0.2 Hz",
        unit: "(deg/s)/deg",
        source: "OC-100-ay3",
    },
    MetricDef {
        id: "R4",
        name: "On-centre sensitivity ratio",
        unit: "-",
        source: "OC-100-ay3",
    },
    MetricDef {
        id: "R5",
        name: "Gain linearity",
        unit: "-",
        source: "OC-100-ay4 / OC-100-ay2",
    },
    MetricDef {
        id: "R6",
        name: "Yaw-rate time lag at 0.2 Hz",
        unit: "s",
        source: "OC-100-ay3",
    },
    MetricDef {
        id: "R7",
        name: "Lateral-acceleration time lag at 0.2 Hz",
        unit: "s",
        source: "OC-100-ay3",
    },
    MetricDef {
        id: "R8",
        name: "Response time delay (yaw rate at 1 Hz)",
        unit: "s",
        source: "FS-100-ay3",
    },
    MetricDef {
        id: "R9",
        name: "Lateral-acceleration time delay at 1 Hz",
        unit: "s",
        source: "FS-100-ay3",
    },
    MetricDef {
        id: "R10",
        name: "Yaw-rate bandwidth (-3 dB)",
        unit: "Hz",
        source: "FS-100-ay3",
    },
    MetricDef {
        id: "R11",
        name: "Yaw-rate gain resonance ratio",
        unit: "-",
        source: "FS-100-ay3",
    },
    MetricDef {
        id: "S1",
        name: "Steering-wheel-angle gradient",
        unit: "deg/g",
        source: "RS-100-L/R",
    },
    MetricDef {
        id: "S2",
        name: "Sideslip-angle gradient",
        unit: "deg/g",
        source: "RS-100-L/R",
    },
    MetricDef {
        id: "S3",
        name: "Roll gradient (roll control)",
        unit: "deg/g",
        source: "RS-100-L/R",
    },
    MetricDef {
        id: "S4",
        name: "Roll time delay vs ay at 1 Hz",
        unit: "s",
        source: "FS-100-ay3",
    },
    MetricDef {
        id: "S5",
        name: "Roll gain resonance ratio",
        unit: "-",
        source: "FS-100-ay3",
    },
    MetricDef {
        id: "E1",
        name: "SIS reference angle A (SWA at 0.3 g, 80 km/h)",
        unit: "deg",
        source: "RS-080-L/R",
    },
    MetricDef {
        id: "E2",
        name: "Yaw-rate ratio 1.0 s after COS (worst run)",
        unit: "%",
        source: "SWD series",
    },
    MetricDef {
        id: "E3",
        name: "Yaw-rate ratio 1.75 s after COS (worst run)",
        unit: "%",
        source: "SWD series",
    },
    MetricDef {
        id: "E4",
        name: "Lateral displacement 1.07 s after BOS (worst run >= 5A)",
        unit: "m",
        source: "SWD series",
    },
];

/// The definition of a metric id.
pub fn definition(id: &str) -> Option<&'static MetricDef> {
    CATALOGUE.iter().find(|d| d.id == id)
}

/// One extracted metric: its id and a value (possibly censored, with details) or a refusal.
pub type Extracted = (&'static str, BlockResult<MetricValue>);

/// A metric whose value is a plain number.
fn plain(id: &'static str, r: BlockResult<f64>) -> Extracted {
    (id, r.map(MetricValue::from))
}

/// Speed band of the ramp and sweep analysis windows (A8): V_target ± 1 km/h.
pub const SPEED_TOLERANCE_KPH: f64 = 1.0;
/// FMVSS 126 S7.9.1: the SWD starts while coasting at 80 ± 2 km/h.
pub const SWD_START_SPEED_KPH: f64 = 80.0;
/// Tolerance of [`SWD_START_SPEED_KPH`].
pub const SWD_START_SPEED_TOLERANCE_KPH: f64 = 2.0;
/// Peak |ay| a frequency sweep may reach (docs/metrics.md §3.2): above it the tyres leave the
/// linear range the transfer functions assume.
pub const SWEEP_MAX_AY_G: f64 = 0.45;

/// A8: refuses when a sample of `speed_kph` leaves `target ± tolerance` (names the worst one).
fn require_speed_band(
    speed_kph: &[f64],
    target_kph: f64,
    tolerance_kph: f64,
    window: &str,
) -> BlockResult<()> {
    let worst = speed_kph
        .iter()
        .copied()
        .max_by(|a, b| (a - target_kph).abs().total_cmp(&(b - target_kph).abs()));
    match worst {
        Some(v) if (v - target_kph).abs() > tolerance_kph => Err(Refusal::new(format!(
            "speed {v:.2} km/h leaves {target_kph} ± {tolerance_kph} km/h in {window}"
        ))),
        _ => Ok(()),
    }
}

/// The mean of `values[range]`, for the speed held before a manoeuvre starts.
fn mean_over(values: &[f64], range: std::ops::Range<usize>) -> f64 {
    let part = values.get(range).unwrap_or(&[]);
    part.iter().sum::<f64>() / part.len().max(1) as f64
}

/// On-centre validity ceiling (A8).
pub const OC_MAX_AY_G: f64 = 0.35;

/// A channel of `trace`, or a refusal naming it.
pub(crate) fn channel<'a>(trace: &'a Trace, name: &str) -> BlockResult<&'a [f64]> {
    trace
        .get(name)
        .ok_or_else(|| Refusal::new(format!("the trace has no `{name}` channel")))
}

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
pub fn weave_cycle_window(trace: &Trace, freq_hz: f64) -> BlockResult<super::Window> {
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

/// The loading part of a ramp: from the start to the first instant of the largest |SWA|.
struct RampPart<'a> {
    sign: f64,
    t: &'a [f64],
    swa: &'a [f64],
    swt: &'a [f64],
    ay: &'a [f64],
    start: usize,
    end: usize,
}

/// The loading ramp of `trace`, refused (A8) when its speed leaves `speed_kph` ± 1 km/h between
/// the start and the end of loading. Without a target speed (measured data), the speed held in
/// the second before the ramp is the target.
fn ramp_part(trace: &Trace, speed_kph: Option<f64>) -> BlockResult<RampPart<'_>> {
    let t = channel(trace, ch::T_S)?;
    let swa = channel(trace, ch::SWA_DEG)?;
    let (peak_i, peak) = swa
        .iter()
        .enumerate()
        .fold((0, 0.0_f64), |(bi, b), (i, v)| {
            if v.abs() > b.abs() { (i, *v) } else { (bi, b) }
        });
    if peak.abs() < 1.0 {
        return Err(Refusal::new(
            "the ramp never leaves the centre (|SWA| < 1°)",
        ));
    }
    let sign = peak.signum();
    let start = swa
        .iter()
        .position(|v| v.abs() > 0.05)
        .ok_or_else(|| Refusal::new("no ramp start found"))?;
    if t[start] - t[0] < 1.0 {
        return Err(Refusal::new(
            "fewer than 1 s at rest before the ramp starts",
        ));
    }
    let end = peak_i + 1;
    let speed = channel(trace, ch::SPEED_KPH)?;
    let pre_start = t.partition_point(|&ti| ti < t[start] - 1.0);
    let target = speed_kph.unwrap_or_else(|| mean_over(speed, pre_start..start));
    require_speed_band(
        speed.get(start..end).unwrap_or(&[]),
        target,
        SPEED_TOLERANCE_KPH,
        "the loading ramp",
    )?;
    Ok(RampPart {
        sign,
        t,
        swa,
        swt: channel(trace, ch::SWT_NM)?,
        ay: channel(trace, ch::AY_G)?,
        start,
        end,
    })
}

impl RampPart<'_> {
    /// TH0 (mean SWT in the second before the start) and δ0 (SWA at the start).
    fn origin(&self) -> (f64, f64) {
        let pre_start = self.t.partition_point(|&ti| ti < self.t[self.start] - 1.0);
        let th0 = mean_over(self.swt, pre_start..self.start);
        (th0, self.swa[self.start.saturating_sub(1)])
    }

    /// `s·(TH − TH0)`: the torque rise in the direction of the ramp.
    fn torque_rise(&self, i: usize, th0: f64) -> f64 {
        self.sign * (self.swt[i] - th0)
    }

    /// A5 of T9: the first sample where the torque rise reaches `threshold_nm` and the SWA
    /// travelled until then, `|δH(t*) − δ0|` (interpolated).
    fn deadband(&self, threshold_nm: f64) -> BlockResult<(usize, f64)> {
        let (th0, d0) = self.origin();
        let y = |i: usize| self.torque_rise(i, th0);
        for i in self.start.max(1)..self.end {
            if y(i) >= threshold_nm && y(i - 1) < threshold_nm {
                let f = (threshold_nm - y(i - 1)) / (y(i) - y(i - 1));
                let swa = self.swa[i - 1] + f * (self.swa[i] - self.swa[i - 1]);
                return Ok((i, (swa - d0).abs()));
            }
        }
        Err(Refusal::new(format!(
            "SWT never rises {threshold_nm} N·m above its start on the ramp"
        )))
    }
}

/// T9 and T10 of one ramp, and the ramp's direction.
fn deadband_and_buildup(
    trace: &Trace,
    opts: &MetricOptions,
    speed_kph: Option<f64>,
) -> BlockResult<(f64, f64, f64)> {
    let end_ay = opts.buildup_end_ay_g;
    let r = ramp_part(trace, speed_kph)?;
    let (i_star, deadband) = r.deadband(opts.deadband_torque_nm)?;
    let (th0, d0) = r.origin();
    let i_end = (i_star..r.end)
        .find(|&i| r.ay[i].abs() >= end_ay)
        .ok_or_else(|| Refusal::new(format!("the ramp never reaches {end_ay} g")))?;
    let fit = ols((i_star..=i_end).map(|i| ((r.swa[i] - d0).abs(), r.torque_rise(i, th0))))?;
    Ok((deadband, fit.slope, r.sign))
}

/// The two thresholds T9 is reported at besides the preset's own (docs/metrics.md T9 card, §5.4:
/// T* = 1.5 N·m by default, also reported at 0.5 and 1.0 N·m), with the `details` key of each.
pub const DEADBAND_THRESHOLDS_NM: [(f64, &str); 2] =
    [(0.5, "mean_at_0_5_nm_deg"), (1.0, "mean_at_1_0_nm_deg")];

/// T9 with its extra figures: the runs to the left and right, their difference, and the mean
/// at both card thresholds (a threshold a run never reaches is left out).
fn torque_deadband(
    traces: &[&Trace],
    per_run: &[BlockResult<(f64, f64, f64)>],
    speed_kph: Option<f64>,
) -> BlockResult<MetricValue> {
    let mean = mean_of(per_run.iter().map(|r| r.clone().map(|v| v.0)).collect())?;
    let mut value = MetricValue::from(mean);
    let side = |wanted: f64| {
        per_run
            .iter()
            .filter_map(|r| r.as_ref().ok())
            .find(|v| v.2 == wanted)
            .map(|v| v.0)
    };
    let (left, right) = (side(1.0), side(-1.0));
    if let Some(l) = left {
        value = value.with_detail("left_deg", l);
    }
    if let Some(r) = right {
        value = value.with_detail("right_deg", r);
    }
    if let (Some(l), Some(r)) = (left, right) {
        value = value.with_detail("abs_left_minus_right_deg", (l - r).abs());
    }
    for &(threshold, name) in &DEADBAND_THRESHOLDS_NM {
        let at = mean_of(
            traces
                .iter()
                .map(|t| {
                    ramp_part(t, speed_kph)
                        .and_then(|r| r.deadband(threshold))
                        .map(|d| d.1)
                })
                .collect(),
        );
        if let Ok(v) = at {
            value = value.with_detail(name, v);
        }
    }
    Ok(value)
}

/// A7 range gradient of `f(channel)` against |ay| over [lo, hi] g on the loading ramp.
fn ramp_gradient(
    r: &RampPart<'_>,
    trace: &Trace,
    name: &str,
    signed: bool,
    abs: bool,
    (lo, hi): (f64, f64),
) -> BlockResult<f64> {
    let y_all = channel(trace, name)?;
    let ay: Vec<f64> = r.ay[r.start..r.end].iter().map(|a| a.abs()).collect();
    let y: Vec<f64> = y_all[r.start..r.end]
        .iter()
        .map(|v| {
            if abs {
                v.abs()
            } else if signed {
                r.sign * v
            } else {
                *v
            }
        })
        .collect();
    let peak = ay.iter().fold(0.0_f64, |m, a| m.max(*a));
    if peak < hi {
        return Err(Refusal::new(format!(
            "the ramp reached {peak:.3} g; the fit needs {hi} g"
        )));
    }
    range_gradient(&ay, &y, lo, hi)
}

fn mean_of(values: Vec<BlockResult<f64>>) -> BlockResult<f64> {
    let n = values.len();
    if n == 0 {
        return Err(Refusal::new("no ramp runs"));
    }
    let mut sum = 0.0;
    for v in values {
        sum += v?;
    }
    Ok(sum / n as f64)
}

/// Ramp metrics T9–T11, S1–S3 as the mean over the given runs (both directions). `speed_kph`
/// is the plan's speed; `None` (measured data) takes the speed held before each ramp.
pub fn ramp_metrics(
    traces: &[&Trace],
    opts: &MetricOptions,
    speed_kph: Option<f64>,
) -> Vec<Extracted> {
    let db: Vec<BlockResult<(f64, f64, f64)>> = traces
        .iter()
        .map(|t| deadband_and_buildup(t, opts, speed_kph))
        .collect();
    let each = |name: &str, signed: bool, abs: bool, band: (f64, f64)| {
        mean_of(
            traces
                .iter()
                .map(|t| {
                    ramp_part(t, speed_kph)
                        .and_then(|r| ramp_gradient(&r, t, name, signed, abs, band))
                })
                .collect(),
        )
    };
    vec![
        (
            "T9",
            torque_deadband(traces, &db, speed_kph)
                .map(|v| v.with_detail("threshold_nm", opts.deadband_torque_nm)),
        ),
        plain(
            "T10",
            mean_of(db.iter().map(|r| r.clone().map(|v| v.1)).collect()),
        ),
        plain("T11", each(ch::SWT_NM, true, false, (0.1, 0.4))),
        plain("S1", each(ch::SWA_DEG, false, true, (0.1, 0.3))),
        plain("S2", each(ch::SIDESLIP_DEG, true, false, (0.1, 0.3))),
        plain("S3", each(ch::ROLL_DEG, false, true, (0.1, 0.4))),
    ]
}

/// E1: FMVSS 126 "A" from the 80 km/h ramps.
pub fn reference_angle_metric(traces: &[&Trace]) -> Extracted {
    plain("E1", super::fmvss::fmvss_a_deg(traces))
}

/// How the sweep's frequency responses are estimated (docs/metrics.md A6).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SweepEstimator {
    /// Full-record ETFE: exact for a noise-free record that starts and ends at rest, as the
    /// simulation's are (A6 primary).
    Etfe,
    /// H1 (Welch, 20 s Hann segments, 75 % overlap) with bins of coherence γ² < 0.8 left out:
    /// the A6 method for measured data, where noise and a record that does not end at rest
    /// would bias the ETFE.
    WelchH1,
}

/// Frequency where T12 is read and its coherence is required.
pub const T12_FREQ_HZ: f64 = 1.0;

/// Frequency-sweep metrics T12, R8–R11, S4, S5. `speed_kph` is the plan's speed; `None`
/// (measured data) takes the speed held in the first second of the record.
pub fn sweep_metrics(
    trace: &Trace,
    estimator: SweepEstimator,
    speed_kph: Option<f64>,
) -> Vec<Extracted> {
    const IDS: [&str; 7] = ["T12", "R8", "R9", "R10", "R11", "S4", "S5"];
    let checked = || -> BlockResult<SweepChannels<'_>> {
        let c = SweepChannels::of(trace)?;
        // A8: the whole record is analysed, so the speed band and the ay ceiling hold over all of it.
        let dt = super::sample_interval_s(c.t)?;
        let n_pre = ((PRE_REST_S / dt).round() as usize).clamp(1, c.speed.len());
        let target = speed_kph.unwrap_or_else(|| mean_over(c.speed, 0..n_pre));
        require_speed_band(c.speed, target, SPEED_TOLERANCE_KPH, "the sweep")?;
        let peak_ay_g = c.ay.iter().fold(0.0_f64, |m, a| m.max(a.abs()));
        if peak_ay_g > SWEEP_MAX_AY_G {
            return Err(Refusal::new(format!(
                "peak |ay| {peak_ay_g:.3} g exceeds the sweep's {SWEEP_MAX_AY_G} g ceiling"
            )));
        }
        Ok(c)
    };
    let c = match checked() {
        Ok(c) => c,
        Err(e) => return IDS.iter().map(|id| (*id, Err(e.clone()))).collect(),
    };
    let response = |x: &[f64], y: &[f64], excitation_fraction: f64| match estimator {
        SweepEstimator::Etfe => etfe_with(
            c.t,
            x,
            y,
            &default_grid_hz(),
            EtfeOptions {
                excitation_fraction,
                ..EtfeOptions::default()
            },
        ),
        SweepEstimator::WelchH1 => welch_h1(c.t, x, y, WelchOptions::default())
            .and_then(|w| w.to_freq_response(MIN_COHERENCE_MEASURED, F_REF_HZ)),
    };
    let default_fraction = EtfeOptions::default().excitation_fraction;
    let yaw_h = c
        .yaw
        .clone()
        .and_then(|yaw| response(c.swa, yaw, default_fraction));
    let ay_h = response(c.swa, c.ay, default_fraction);
    // ISO 8855: the body rolls outward, φ > 0 in a left turn, in phase with ay > 0. The ay
    // input falls off with frequency, so its bins are accepted down to 1 % of the peak.
    let roll_h = c.roll.clone().and_then(|roll| response(c.ay, roll, 0.01));
    let with = |h: &BlockResult<FreqResponse>, f: &dyn Fn(&FreqResponse) -> BlockResult<f64>| {
        h.as_ref().map_err(Clone::clone).and_then(f)
    };
    vec![
        ("T12", torque_phase(&c, estimator)),
        plain("R8", with(&yaw_h, &|h| h.delay_at(1.0))),
        plain("R9", with(&ay_h, &|h| h.delay_at(1.0))),
        (
            "R10",
            yaw_h
                .as_ref()
                .map_err(Clone::clone)
                .and_then(|h| h.bandwidth(F_REF_HZ, F_MAX_HZ))
                .map(|b| match b {
                    Bandwidth::Found(f) => MetricValue::from(f),
                    Bandwidth::Censored(f) => MetricValue::censored_above(f),
                }),
        ),
        plain(
            "R11",
            with(&yaw_h, &|h| {
                h.resonance_ratio(F_REF_HZ, F_MAX_HZ).map(|r| r.ratio)
            }),
        ),
        plain("S4", with(&roll_h, &|h| h.delay_at(1.0))),
        plain(
            "S5",
            with(&roll_h, &|h| {
                h.resonance_ratio(F_REF_HZ, F_MAX_HZ).map(|r| r.ratio)
            }),
        ),
    ]
}

/// The channels a sweep is read from. The block needs time, angle, speed and ay (its A8
/// checks); a missing torque, yaw-rate or roll channel refuses only the metrics read from it
/// (a logger without a roll gyro still gives T12 and R8–R11).
struct SweepChannels<'a> {
    t: &'a [f64],
    swa: &'a [f64],
    swt: BlockResult<&'a [f64]>,
    yaw: BlockResult<&'a [f64]>,
    ay: &'a [f64],
    roll: BlockResult<&'a [f64]>,
    speed: &'a [f64],
}

impl<'a> SweepChannels<'a> {
    fn of(trace: &'a Trace) -> BlockResult<Self> {
        Ok(Self {
            t: channel(trace, ch::T_S)?,
            swa: channel(trace, ch::SWA_DEG)?,
            swt: channel(trace, ch::SWT_NM),
            yaw: channel(trace, ch::YAW_RATE_DPS),
            ay: channel(trace, ch::AY_G)?,
            roll: channel(trace, ch::ROLL_DEG),
            speed: channel(trace, ch::SPEED_KPH)?,
        })
    }
}

/// T12: the SWT-over-SWA phase at 1 Hz, refused unless the H1 coherence there reaches 0.8 (its
/// card: friction makes SWT the least linear channel, and a phase read through a bin that
/// noise or nonlinearity dominates means nothing). The coherence is reported beside the value.
fn torque_phase(c: &SweepChannels<'_>, estimator: SweepEstimator) -> BlockResult<MetricValue> {
    let swt = c.swt.clone()?;
    let welch = welch_h1(c.t, c.swa, swt, WelchOptions::default())?;
    let coherence = welch.coherence_at(T12_FREQ_HZ)?;
    if coherence.is_nan() || coherence < MIN_COHERENCE_MEASURED {
        return Err(Refusal::new(format!(
            "SWT/SWA coherence γ² = {coherence:.3} at {T12_FREQ_HZ} Hz is below {MIN_COHERENCE_MEASURED}"
        )));
    }
    let phase = match estimator {
        SweepEstimator::Etfe => etfe(c.t, c.swa, swt, &default_grid_hz())?,
        SweepEstimator::WelchH1 => welch.to_freq_response(MIN_COHERENCE_MEASURED, F_REF_HZ)?,
    }
    .phase_at(T12_FREQ_HZ)?;
    Ok(MetricValue::from(phase).with_detail("coherence_at_1_hz", coherence))
}

/// One SWD run's FMVSS 126 result, with its multiplier of "A".
pub struct SwdRun<'a> {
    pub trace: &'a Trace,
    pub sign: f64,
    pub multiplier: Option<f64>,
}

/// E2–E4 over a series of SWD runs (E4 only over runs with multiplier ≥ 5; with no multiplier
/// known, as for a measured run, every run counts).
pub fn swd_metrics(runs: &[SwdRun<'_>]) -> Vec<Extracted> {
    // The runs are independent; collecting a parallel iterator keeps their order.
    let results: Vec<(Option<f64>, BlockResult<super::SwdResult>)> = runs
        .par_iter()
        .map(|run| {
            let dir = if run.sign >= 0.0 {
                SteerDirection::Left
            } else {
                SteerDirection::Right
            };
            let r = (|| {
                let t = channel(run.trace, ch::T_S)?;
                let result = fmvss_swd(
                    t,
                    channel(run.trace, ch::SWA_DEG)?,
                    channel(run.trace, ch::YAW_RATE_DPS)?,
                    channel(run.trace, ch::AY_G)?,
                    dir,
                )?;
                // A8 / FMVSS S7.9.1: 80 ± 2 km/h when the steer starts (the sustained
                // 75 deg/s instant that ends the zeroing range).
                let steer_start_s = result.t_zero_range_s.1;
                let v = value_at_time(t, channel(run.trace, ch::SPEED_KPH)?, steer_start_s)?;
                if (v - SWD_START_SPEED_KPH).abs() > SWD_START_SPEED_TOLERANCE_KPH {
                    return Err(Refusal::new(format!(
                        "speed {v:.2} km/h at steer start ({steer_start_s:.3} s) leaves \
                         {SWD_START_SPEED_KPH} ± {SWD_START_SPEED_TOLERANCE_KPH} km/h"
                    )));
                }
                Ok(result)
            })();
            (run.multiplier, r)
        })
        .collect();
    let fold = |pick: &dyn Fn(&super::SwdResult) -> f64,
                worst_is_max: bool,
                filter: &dyn Fn(Option<f64>) -> bool|
     -> BlockResult<f64> {
        let mut acc: Option<f64> = None;
        for (m, r) in &results {
            if !filter(*m) {
                continue;
            }
            let v = pick(r.as_ref().map_err(|e| e.clone().context("SWD run"))?);
            acc = Some(match acc {
                None => v,
                Some(a) if worst_is_max => a.max(v),
                Some(a) => a.min(v),
            });
        }
        acc.ok_or_else(|| Refusal::new("no SWD run qualifies"))
    };
    vec![
        plain("E2", fold(&|r| r.yrr_1_0_pct, true, &|_| true)),
        plain("E3", fold(&|r| r.yrr_1_75_pct, true, &|_| true)),
        plain(
            "E4",
            fold(&|r| r.lateral_displacement_1_07_m, false, &|m| {
                m.is_none_or(|m| m >= 5.0 - 1e-9)
            }),
        ),
    ]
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
