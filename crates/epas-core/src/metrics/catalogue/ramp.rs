//! The ramp-steer family: the loading part of a ramp and the metrics read from it, T9–T11,
//! S1–S3 (means over both directions), and E1, FMVSS 126 "A".

use super::{Extracted, SPEED_TOLERANCE_KPH, channel, mean_over, plain, require_speed_band};
use crate::metrics::ramp::ols;
use crate::metrics::range_gradient;
use crate::metrics::refusal::{BlockResult, Refusal};
use crate::metrics::report::MetricValue;
use crate::setup::MetricOptions;
use crate::sim::{Trace, ch};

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
    plain("E1", crate::metrics::fmvss::fmvss_a_deg(traces))
}
