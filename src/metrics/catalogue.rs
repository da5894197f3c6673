//! The 32-metric catalogue (METRICS.md §5): stable ids, names and units, and the extraction of
//! each metric from the traces of its manoeuvre, built on the blocks A1–A8. Extraction is per
//! manoeuvre type, so `measure` runs the same code on a measured CSV.

use super::refusal::{BlockResult, Refusal};
use super::{
    Bandwidth, EtfeOptions, SteerDirection, branch_crossings, branch_gradient,
    branch_gradient_symmetric, cycle_window, etfe, etfe_with, first_harmonic, fmvss_swd,
    freq::default_grid_hz, ramp::ols, range_gradient,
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

/// One extracted metric: its id and a value or a refusal.
pub type Extracted = (&'static str, BlockResult<f64>);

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

/// A1 on a weave: the integer-cycle window of the SWA, the steady cycles after the first. The
/// on-centre metrics and the loop-smoothness check both read this window, so they judge the
/// same cycles.
pub fn weave_cycle_window(trace: &Trace, freq_hz: f64) -> BlockResult<super::Window> {
    cycle_window(
        channel(trace, ch::T_S)?,
        channel(trace, ch::SWA_DEG)?,
        freq_hz,
        WEAVE_DISCARD_CYCLES,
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
    if let Some(v) = speed_kph
        && let Some(bad) = speed.iter().find(|s| (**s - v).abs() > 1.0)
    {
        return Err(Refusal::new(format!(
            "speed {bad:.2} km/h leaves {v} ± 1 km/h in the analysis window"
        )));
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
    let f = freq_hz;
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
    // R2: the A4 fit is made of SWA against ay (branches by the sign of ȧy, samples selected in
    // ay), then inverted; the two differ from an ay-on-SWA fit only by the fit's noise.
    let r2 = needs_015().and_then(|_| {
        let g = branch_gradient_symmetric(&w.ay, &w.swa, 0.1, 0.02)?;
        if g.mean.abs() < f64::EPSILON {
            return Err(Refusal::new("SWA does not change with ay near 0.1 g"));
        }
        Ok(100.0 / g.mean)
    });
    let r3 = first_harmonic(&w.t, &w.swa, &w.yaw, f).map(|h| h.gain);
    let r4 = r2.clone().and_then(|s_ay| sensitivity_ratio(&w, s_ay));
    let r6 = first_harmonic(&w.t, &w.swa, &w.yaw, f).map(|h| h.lag_s);
    let r7 = first_harmonic(&w.t, &w.swa, &w.ay, f).map(|h| h.lag_s);
    vec![
        ("T1", t1),
        ("T2", t2),
        ("T3", t3),
        ("T4", t4),
        ("T5", t5),
        ("T6", t6),
        ("T7", t7),
        ("T8", t8),
        ("R1", r1),
        ("R2", r2),
        ("R3", r3),
        ("R4", r4),
        ("R6", r6),
        ("R7", r7),
    ]
}

/// R4: minimum local slope of the loop midline ay(δH) within |ay| ≤ 0.1 g, over S_ay.
fn sensitivity_ratio(w: &WeaveWindow, s_ay_g_per_100deg: f64) -> BlockResult<f64> {
    let delta_01 = 0.1 / (s_ay_g_per_100deg / 100.0);
    if !(delta_01.is_finite() && delta_01 > 0.0 && delta_01 < w.swa_amplitude_deg) {
        return Err(Refusal::new("the 0.1 g level lies outside the weave"));
    }
    let n = 21;
    let mut mid = Vec::with_capacity(n);
    for k in 0..n {
        let level = -delta_01 + 2.0 * delta_01 * k as f64 / (n - 1) as f64;
        mid.push((level, branch_crossings(&w.swa, &w.ay, level)?.midline));
    }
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

fn ramp_part(trace: &Trace) -> BlockResult<RampPart<'_>> {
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
    Ok(RampPart {
        sign,
        t,
        swa,
        swt: channel(trace, ch::SWT_NM)?,
        ay: channel(trace, ch::AY_G)?,
        start,
        end: peak_i + 1,
    })
}

/// T9 and T10 of one ramp.
fn deadband_and_buildup(trace: &Trace, opts: &MetricOptions) -> BlockResult<(f64, f64)> {
    let threshold = opts.deadband_torque_nm;
    let end_ay = opts.buildup_end_ay_g;
    let r = ramp_part(trace)?;
    let pre: Vec<usize> = (0..r.start)
        .filter(|&i| r.t[i] >= r.t[r.start] - 1.0)
        .collect();
    let th0 = pre.iter().map(|&i| r.swt[i]).sum::<f64>() / pre.len().max(1) as f64;
    let d0 = r.swa[r.start.saturating_sub(1)];
    let y = |i: usize| r.sign * (r.swt[i] - th0);
    let mut t_star = None;
    for i in r.start.max(1)..r.end {
        if y(i) >= threshold && y(i - 1) < threshold {
            let f = (threshold - y(i - 1)) / (y(i) - y(i - 1));
            t_star = Some((i, (r.swa[i - 1] + f * (r.swa[i] - r.swa[i - 1]) - d0).abs()));
            break;
        }
    }
    let (i_star, deadband) = t_star.ok_or_else(|| {
        Refusal::new(format!(
            "SWT never rises {threshold} N·m above its start on the ramp"
        ))
    })?;
    let i_end = (i_star..r.end)
        .find(|&i| r.ay[i].abs() >= end_ay)
        .ok_or_else(|| Refusal::new(format!("the ramp never reaches {end_ay} g")))?;
    let fit = ols((i_star..=i_end).map(|i| ((r.swa[i] - d0).abs(), y(i))))?;
    Ok((deadband, fit.slope))
}

/// A7 range gradient of `f(channel)` against |ay| over [lo, hi] g on the loading ramp.
fn ramp_gradient(
    trace: &Trace,
    name: &str,
    signed: bool,
    abs: bool,
    lo: f64,
    hi: f64,
) -> BlockResult<f64> {
    let r = ramp_part(trace)?;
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

/// Ramp metrics T9–T11, S1–S3 as the mean over the given runs (both directions).
pub fn ramp_metrics(traces: &[&Trace], opts: &MetricOptions) -> Vec<Extracted> {
    let db: Vec<BlockResult<(f64, f64)>> = traces
        .iter()
        .map(|t| deadband_and_buildup(t, opts))
        .collect();
    let each =
        |f: &dyn Fn(&Trace) -> BlockResult<f64>| mean_of(traces.iter().map(|t| f(t)).collect());
    vec![
        (
            "T9",
            mean_of(db.iter().map(|r| r.clone().map(|v| v.0)).collect()),
        ),
        (
            "T10",
            mean_of(db.iter().map(|r| r.clone().map(|v| v.1)).collect()),
        ),
        (
            "T11",
            each(&|t| ramp_gradient(t, ch::SWT_NM, true, false, 0.1, 0.4)),
        ),
        (
            "S1",
            each(&|t| ramp_gradient(t, ch::SWA_DEG, false, true, 0.1, 0.3)),
        ),
        (
            "S2",
            each(&|t| ramp_gradient(t, ch::SIDESLIP_DEG, true, false, 0.1, 0.3)),
        ),
        (
            "S3",
            each(&|t| ramp_gradient(t, ch::ROLL_DEG, false, true, 0.1, 0.4)),
        ),
    ]
}

/// E1: FMVSS 126 "A" from the 80 km/h ramps.
pub fn reference_angle_metric(traces: &[&Trace]) -> Extracted {
    ("E1", super::fmvss::fmvss_a_deg(traces))
}

/// Frequency-sweep metrics T12, R8–R11, S4, S5.
pub fn sweep_metrics(trace: &Trace) -> Vec<Extracted> {
    const IDS: [&str; 7] = ["T12", "R8", "R9", "R10", "R11", "S4", "S5"];
    type Channels<'a> = (
        &'a [f64],
        &'a [f64],
        &'a [f64],
        &'a [f64],
        &'a [f64],
        &'a [f64],
    );
    let fetch = || -> BlockResult<Channels<'_>> {
        Ok((
            channel(trace, ch::T_S)?,
            channel(trace, ch::SWA_DEG)?,
            channel(trace, ch::SWT_NM)?,
            channel(trace, ch::YAW_RATE_DPS)?,
            channel(trace, ch::AY_G)?,
            channel(trace, ch::ROLL_DEG)?,
        ))
    };
    let (t, swa, swt, yaw, ay, roll) = match fetch() {
        Ok(v) => v,
        Err(e) => return IDS.iter().map(|id| (*id, Err(e.clone()))).collect(),
    };
    let grid = default_grid_hz();
    let yaw_h = etfe(t, swa, yaw, &grid);
    let ay_h = etfe(t, swa, ay, &grid);
    let torque_h = etfe(t, swa, swt, &grid);
    // ISO 8855: the body rolls outward, φ > 0 in a left turn, in phase with ay > 0. The ay
    // input falls off with frequency, so its bins are accepted down to 1 % of the peak.
    let roll_h = etfe_with(
        t,
        ay,
        roll,
        &grid,
        EtfeOptions {
            excitation_fraction: 0.01,
            ..EtfeOptions::default()
        },
    );
    let with = |h: &BlockResult<super::FreqResponse>,
                f: &dyn Fn(&super::FreqResponse) -> BlockResult<f64>|
     -> BlockResult<f64> {
        match h {
            Ok(h) => f(h),
            Err(e) => Err(e.clone()),
        }
    };
    vec![
        ("T12", with(&torque_h, &|h| h.phase_at(1.0))),
        ("R8", with(&yaw_h, &|h| h.delay_at(1.0))),
        ("R9", with(&ay_h, &|h| h.delay_at(1.0))),
        (
            "R10",
            with(&yaw_h, &|h| {
                h.bandwidth(0.3, 3.0).map(|b| match b {
                    Bandwidth::Found(f) | Bandwidth::Censored(f) => f,
                })
            }),
        ),
        (
            "R11",
            with(&yaw_h, &|h| h.resonance_ratio(0.3, 3.0).map(|r| r.ratio)),
        ),
        ("S4", with(&roll_h, &|h| h.delay_at(1.0))),
        (
            "S5",
            with(&roll_h, &|h| h.resonance_ratio(0.3, 3.0).map(|r| r.ratio)),
        ),
    ]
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
                fmvss_swd(
                    channel(run.trace, ch::T_S)?,
                    channel(run.trace, ch::SWA_DEG)?,
                    channel(run.trace, ch::YAW_RATE_DPS)?,
                    channel(run.trace, ch::AY_G)?,
                    dir,
                )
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
        ("E2", fold(&|r| r.yrr_1_0_pct, true, &|_| true)),
        ("E3", fold(&|r| r.yrr_1_75_pct, true, &|_| true)),
        (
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
        first_harmonic(&w.t, &w.swa, &w.ay, freq_hz).map(|h| h.gain)
    };
    let (hi, lo) = (gain(high)?, gain(low)?);
    if lo <= 0.0 {
        return Err(Refusal::new("the low-level weave has no ay response"));
    }
    Ok(hi / lo)
}
