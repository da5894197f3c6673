//! The sine-with-dwell family: E2–E4 over a series of SWD runs, each post-processed by FMVSS 126
//! S7.11 and checked for its start speed (S7.9.1).

use rayon::prelude::*;

use super::{Extracted, channel, plain};
use crate::metrics::ramp::value_at_time;
use crate::metrics::refusal::{BlockResult, Refusal};
use crate::metrics::{SteerDirection, fmvss_swd};
use crate::sim::{Trace, ch};

/// FMVSS 126 S7.9.1: the SWD starts while coasting at 80 ± 2 km/h.
pub const SWD_START_SPEED_KPH: f64 = 80.0;
/// Tolerance of [`SWD_START_SPEED_KPH`].
pub const SWD_START_SPEED_TOLERANCE_KPH: f64 = 2.0;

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
    let results: Vec<(Option<f64>, BlockResult<crate::metrics::SwdResult>)> = runs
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
    let fold = |pick: &dyn Fn(&crate::metrics::SwdResult) -> f64,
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
