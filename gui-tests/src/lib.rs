//! Test support for the GUI tests: a SYNTHETIC stand-in for `crate::evaluation::evaluate` with
//! the same signature, so the GUI can be exercised end to end before the real core lands (and
//! with controlled timing afterwards). Its numbers are made up: the friction feel rises with the
//! active-damping gain, the torque deadband falls with the active-return gain and rises with B
//! of the seed's curve V5, the torque build-up rises with its A (so the seed's three-step
//! process over A and B has something to find). Never used by the product. Also the tests'
//! scratch folders ([`test_dir`]).

use std::sync::Arc;
use std::time::Duration;

use epas_tuner::evaluation::{
    CaseOutcome, EvalError, EvalOptions, Evaluation, MetricResult, Progress, TargetRange, Timing,
};
use epas_tuner::gui::backend::EvaluateFn;
use epas_tuner::metrics::realism::realism_report;
use epas_tuner::setup::Setup;
use epas_tuner::sim::{Trace, ch};

/// A fresh, empty folder `group/test-PID` in the temp dir for one test's files (never the
/// real home).
pub fn test_dir(group: &str, test: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir()
        .join(group)
        .join(format!("{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    if let Err(e) = std::fs::create_dir_all(&dir) {
        panic!("cannot create {}: {e}", dir.display());
    }
    dir
}

/// How the synthetic core behaves.
#[derive(Debug, Clone, Copy, Default)]
pub struct Synthetic {
    /// Simulated work per case (checked for cancellation in small slices).
    pub case_delay: Duration,
    /// Panic inside the evaluation (to test that the worker catches it).
    pub panic: bool,
}

impl Synthetic {
    /// The evaluation function to put into a `Backend`.
    pub fn evaluate_fn(self) -> EvaluateFn {
        Arc::new(
            move |setup: &Setup, options: &EvalOptions, progress: &(dyn Fn(Progress) + Sync)| {
                evaluate(self, setup, options, progress)
            },
        )
    }
}

const ALL_CASES: [(&str, &str, &str, f64); 6] = [
    ("RS-100-L", "RS-100", "ramp_steer", 100.0),
    ("RS-100-R", "RS-100", "ramp_steer", 100.0),
    ("OC-100-ay3", "OC-100-ay3", "weave", 100.0),
    ("FS-100-ay3", "FS-100-ay3", "frequency_sweep", 100.0),
    ("SWD-L-01", "SWD-L", "sine_with_dwell", 80.0),
    ("SWD-L-02", "SWD-L", "sine_with_dwell", 80.0),
];

/// The friction feel the synthetic core reports for `setup` [N·m].
pub fn synthetic_friction_feel(setup: &Setup) -> f64 {
    let a = setup.ecu.bst.curves.iter().map(|c| c.a).sum::<f64>()
        / setup.ecu.bst.curves.len().max(1) as f64;
    // Rack friction counts too (zero at the default 250 N), so robustness variants spread it.
    0.6 + 0.35 * setup.ecu.active_damping.gain
        + 0.5 * a
        + 0.002 * (setup.steering.friction.coulomb_n - 250.0)
}

fn evaluate(
    behaviour: Synthetic,
    setup: &Setup,
    options: &EvalOptions,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Evaluation, EvalError> {
    if behaviour.panic {
        panic!("synthetic core: deliberate panic");
    }
    let selected: Vec<_> = ALL_CASES
        .iter()
        .filter(|(_, group, _, _)| {
            options
                .only_groups
                .as_ref()
                .is_none_or(|groups| groups.iter().any(|g| g == group))
        })
        .collect();
    let friction = synthetic_friction_feel(setup);
    let mut cases = Vec::new();
    for (done, (id, _, manoeuvre, speed)) in selected.iter().enumerate() {
        let slices = 10;
        for _ in 0..slices {
            if options.cancel.is_cancelled() {
                return Err(EvalError::Cancelled);
            }
            std::thread::sleep(behaviour.case_delay / slices);
        }
        cases.push(CaseOutcome {
            id: (*id).to_string(),
            manoeuvre: (*manoeuvre).to_string(),
            speed_kph: *speed,
            ok: true,
            error: None,
            smoothness: None,
            trace: Some(Arc::new(trace_for(id, friction))),
        });
        progress(Progress::CaseFinished {
            id: (*id).to_string(),
            ok: true,
            done: done + 1,
            total: selected.len(),
        });
    }
    let ran = |group: &str| selected.iter().any(|(_, g, _, _)| *g == group);
    let metrics = synthetic_metrics(setup, friction, &ran);
    let cost = synthetic_cost(&metrics);
    Ok(Evaluation {
        preset: setup.name.clone(),
        cost: Some(cost),
        realism: realism_report(&metrics),
        metrics,
        cases,
        timing: Timing { wall_ms: 1.0 },
    })
}

/// The synthetic metrics of `setup`: a value where `ran(group)` says its case group ran.
fn synthetic_metrics(
    setup: &Setup,
    friction: f64,
    ran: &dyn Fn(&str) -> bool,
) -> Vec<MetricResult> {
    let v5 = setup
        .ecu
        .bst
        .curves
        .get(epas_tuner::optimise::space::PAPER_BST_CURVE);
    let (a5, b5) = v5.map_or((0.0, 0.0), |c| (c.a, c.b));
    let deadband = 2.0 / (1.0 + setup.ecu.active_return.gain) + 4.0 * b5 + 2.0 * a5;
    let build_up = 0.04 + 0.3 * a5;
    let metric = |id: &str, name: &str, unit: &str, value: Option<f64>| {
        let target = setup.targets.get(id).map(TargetRange::from);
        MetricResult {
            id: id.into(),
            name: name.into(),
            unit: unit.into(),
            value,
            censored: None,
            refused: value.is_none().then(|| "its case did not run".to_string()),
            within: match (value, target) {
                (Some(v), Some(t)) => Some(v >= t.min && v <= t.max),
                _ => None,
            },
            target,
            details: Default::default(),
        }
    };
    vec![
        metric(
            "T1",
            "Friction feel (SWT at 0 g)",
            "N·m",
            ran("OC-100-ay3").then_some(friction),
        ),
        metric(
            "T7",
            "Torque hysteresis at 0° SWA",
            "N·m",
            ran("OC-100-ay3").then_some(2.0 * friction),
        ),
        metric(
            "T9",
            "Torque deadband (ramp)",
            "deg",
            ran("RS-100").then_some(deadband),
        ),
        metric(
            "T10",
            "Torque build-up (ramp)",
            "N·m/deg",
            ran("RS-100").then_some(build_up),
        ),
        metric(
            "R8",
            "Response time delay at 1 Hz",
            "s",
            ran("FS-100-ay3").then_some(0.09),
        ),
        metric(
            "E2",
            "Yaw-rate ratio 1.0 s after COS",
            "%",
            ran("SWD-L").then_some(12.0),
        ),
    ]
}

/// Seed eq. 4 with unit weights over the metrics that have a two-sided target.
fn synthetic_cost(metrics: &[MetricResult]) -> f64 {
    metrics
        .iter()
        .filter_map(|m| {
            let t = m.target?;
            let v = m.value?;
            // A one-sided target (an infinite bound) has no middle to measure from.
            if !(t.min.is_finite() && t.max.is_finite()) {
                return None;
            }
            let half = (0.5 * (t.max - t.min)).max(1e-12);
            Some(((v - 0.5 * (t.min + t.max)) / half).powi(2))
        })
        .sum::<f64>()
}

fn trace_for(id: &str, friction: f64) -> Trace {
    let n = 3000;
    let dt = 0.01;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
    let tau = std::f64::consts::TAU;
    let (swa, swt, ay, yaw): (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) = match id {
        "OC-100-ay3" => {
            let swa: Vec<f64> = t.iter().map(|t| 10.0 * (tau * 0.2 * t).sin()).collect();
            let rate: Vec<f64> = t.iter().map(|t| (tau * 0.2 * t).cos()).collect();
            let swt = swa
                .iter()
                .zip(&rate)
                .map(|(a, r)| 0.12 * a + friction * (r / 0.1).tanh())
                .collect();
            let ay = swa.iter().map(|a| a / 50.0).collect();
            let yaw = swa.iter().map(|a| a * 0.3).collect();
            (swa, swt, ay, yaw)
        }
        "FS-100-ay3" => {
            let swa: Vec<f64> = t
                .iter()
                .map(|t| 10.0 * (tau * (0.3 * t + 0.045 * t * t)).sin())
                .collect();
            let mut yaw = vec![0.0; n];
            for i in 1..n {
                yaw[i] = yaw[i - 1] + dt / 0.08 * (0.3 * swa[i - 1] - yaw[i - 1]);
            }
            let ay = yaw.iter().map(|y| y / 15.0).collect();
            (swa.clone(), swa.iter().map(|a| 0.1 * a).collect(), ay, yaw)
        }
        _ if id.starts_with("SWD") => {
            let swa: Vec<f64> = t
                .iter()
                .map(|t| 60.0 * (tau * 0.7 * t).sin() * (-t / 5.0).exp())
                .collect();
            let yaw = swa.iter().map(|a| 0.4 * a).collect();
            (
                swa.clone(),
                swa.iter().map(|a| 0.05 * a).collect(),
                swa.iter().map(|a| a / 60.0).collect(),
                yaw,
            )
        }
        _ => {
            let swa: Vec<f64> = t.iter().map(|t| 4.0 * t).collect();
            let ay: Vec<f64> = swa.iter().map(|a| (a / 60.0).min(0.6)).collect();
            let swt = ay.iter().map(|a| friction + 3.0 * a.powf(0.7)).collect();
            let yaw = ay.iter().map(|a| a * 20.0).collect();
            (swa, swt, ay, yaw)
        }
    };
    Trace::from_columns(vec![
        (ch::T_S.into(), t.clone()),
        (ch::SWA_DEG.into(), swa),
        (ch::SWT_NM.into(), swt),
        (ch::AY_G.into(), ay),
        (ch::YAW_RATE_DPS.into(), yaw),
        (ch::SPEED_KPH.into(), vec![100.0; n]),
    ])
}
