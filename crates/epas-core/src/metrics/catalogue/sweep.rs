//! The frequency-sweep family: the A8 checks over the whole record and the frequency-response
//! metrics T12, R8–R11, S4, S5, by full-record ETFE (simulation) or H1 Welch (measured data).

use super::{Extracted, SPEED_TOLERANCE_KPH, channel, mean_over, plain, require_speed_band};
use crate::metrics::freq::{F_MAX_HZ, F_REF_HZ, PRE_REST_S, default_grid_hz};
use crate::metrics::refusal::{BlockResult, Refusal};
use crate::metrics::report::MetricValue;
use crate::metrics::{
    Bandwidth, EtfeOptions, FreqResponse, MIN_COHERENCE_MEASURED, WelchOptions, etfe, etfe_with,
    welch_h1,
};
use crate::sim::{Trace, ch};

/// Peak |ay| a frequency sweep may reach (docs/metrics.md §3.2): above it the tyres leave the
/// linear range the transfer functions assume.
pub const SWEEP_MAX_AY_G: f64 = 0.45;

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
        let dt = crate::metrics::sample_interval_s(c.t)?;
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
