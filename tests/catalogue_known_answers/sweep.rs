//! Frequency sweep: T12, R8–R11, S4, S5, at 200 Hz.
//!
//! δH is the docs/metrics.md §3.2 chirp (0.2 → 4 Hz log sweep over 90 s, 2 s Tukey ramps, 20° peak)
//! after 3 s at rest, followed by 7 s at rest. The outputs are LTI responses of δH, integrated by
//! RK4 (0.5 ms steps) on the analytic input, so the record starts and ends at rest:
//!   r   = 2nd order of δH:  gain 0.3 (°/s)/°, f_n = 1.2 Hz, ζ = 0.35
//!   ay  = 0.01 g/° · δH(t − 0.12 s)       (a pure delay)
//!   TH  = 0.05 N·m/° · δH(t − 0.04 s)     (a pure delay)
//!   φ   = 2nd order of ay:  gain 4 °/g,  f_n = 2 Hz, ζ = 0.3

use std::collections::BTreeMap;
use std::f64::consts::PI;

use epas_tuner::evaluation::{Censored, ExtractedMap, report_metrics};
use epas_tuner::metrics::catalogue::{SweepEstimator, sweep_metrics};
use epas_tuner::setup::Target;
use epas_tuner::sim::{Trace, ch};

use crate::chirp::{SWEEP_T_S, sweep_swa_deg};
use crate::{assert_rel, detail, get, refusal, times, trace, value};

const SWEEP_DT_S: f64 = 0.005;
const SWEEP_START_S: f64 = 3.0;

fn chirp_deg(t: f64) -> f64 {
    sweep_swa_deg(t - SWEEP_START_S)
}

/// `K ωn² / (s² + 2ζωn s + ωn²)` driven by `input(t)`, sampled every `SWEEP_DT_S`.
fn second_order(
    t: &[f64],
    input: &dyn Fn(f64) -> f64,
    gain: f64,
    fn_hz: f64,
    zeta: f64,
) -> Vec<f64> {
    let wn = 2.0 * PI * fn_hz;
    let deriv = |time: f64, (x, v): (f64, f64)| {
        (v, wn * wn * (gain * input(time) - x) - 2.0 * zeta * wn * v)
    };
    let substeps = 10;
    let h = SWEEP_DT_S / substeps as f64;
    let mut state = (0.0, 0.0);
    let mut out = Vec::with_capacity(t.len());
    for &t0 in t {
        out.push(state.0);
        for k in 0..substeps {
            let s = t0 + k as f64 * h;
            let k1 = deriv(s, state);
            let k2 = deriv(
                s + 0.5 * h,
                (state.0 + 0.5 * h * k1.0, state.1 + 0.5 * h * k1.1),
            );
            let k3 = deriv(
                s + 0.5 * h,
                (state.0 + 0.5 * h * k2.0, state.1 + 0.5 * h * k2.1),
            );
            let k4 = deriv(s + h, (state.0 + h * k3.0, state.1 + h * k3.1));
            state = (
                state.0 + h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0),
                state.1 + h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1),
            );
        }
    }
    out
}

struct SweepSystem {
    yaw_fn_hz: f64,
    yaw_zeta: f64,
    ay_scale: f64,
}

const NOMINAL_SWEEP: SweepSystem = SweepSystem {
    yaw_fn_hz: 1.2,
    yaw_zeta: 0.35,
    ay_scale: 1.0,
};

fn sweep_trace(sys: &SweepSystem, swt: Option<Vec<f64>>, speed: &dyn Fn(f64) -> f64) -> Trace {
    let t = times(SWEEP_DT_S, SWEEP_START_S + SWEEP_T_S + 7.0);
    let ay_at = |time: f64| sys.ay_scale * 0.01 * chirp_deg(time - 0.12);
    trace(vec![
        (ch::SWA_DEG, t.iter().map(|t| chirp_deg(*t)).collect()),
        (ch::AY_G, t.iter().map(|t| ay_at(*t)).collect()),
        (
            ch::SWT_NM,
            swt.unwrap_or_else(|| t.iter().map(|t| 0.05 * chirp_deg(t - 0.04)).collect()),
        ),
        (
            ch::YAW_RATE_DPS,
            second_order(&t, &chirp_deg, 0.3, sys.yaw_fn_hz, sys.yaw_zeta),
        ),
        (ch::ROLL_DEG, second_order(&t, &ay_at, 4.0, 2.0, 0.3)),
        (ch::SPEED_KPH, t.iter().map(|t| speed(*t)).collect()),
        (ch::T_S, t),
    ])
}

/// `|1 − ρ²|² + (2ζρ)²`: the squared denominator of a 2nd-order gain at ρ = f/f_n.
fn denominator(rho: f64, zeta: f64) -> f64 {
    (1.0 - rho * rho).powi(2) + (2.0 * zeta * rho).powi(2)
}

/// Phase delay of a 2nd-order system at `f_hz`: atan2(2ζρ, 1 − ρ²) / (360° f).
fn second_order_delay_s(f_hz: f64, fn_hz: f64, zeta: f64) -> f64 {
    let rho = f_hz / fn_hz;
    (2.0 * zeta * rho).atan2(1.0 - rho * rho).to_degrees() / (360.0 * f_hz)
}

/// Resonance ratio over [0.3, 3] Hz with the peak inside: max|H|/|H(0.3)| =
/// √D(ρ_ref) / (2ζ√(1 − ζ²)), the peak at ρ = √(1 − 2ζ²).
fn second_order_resonance(fn_hz: f64, zeta: f64) -> f64 {
    denominator(0.3 / fn_hz, zeta).sqrt() / (2.0 * zeta * (1.0 - zeta * zeta).sqrt())
}

#[test]
fn sweep_metrics_read_the_analytic_transfer_functions() {
    let sweep = sweep_trace(&NOMINAL_SWEEP, None, &|_| 100.0);
    let m = sweep_metrics(&sweep, SweepEstimator::Etfe, Some(100.0));
    let (fn_r, zeta_r) = (NOMINAL_SWEEP.yaw_fn_hz, NOMINAL_SWEEP.yaw_zeta);

    // T12: TH = 0.05·δ(t − 0.04 s), a pure delay: phase −360°·1 Hz·0.04 s = −14.4°; the
    // relation is linear, so the 1 Hz coherence is ≈ 1.
    assert_rel(value(&m, "T12"), -14.4, 2e-3, "T12");
    assert!(detail(&m, "T12", "coherence_at_1_hz") > 0.99);
    // R8: the yaw 2nd order at 1 Hz, ρ = 1/1.2: atan2(0.5833, 0.3056) = 62.35° → 0.1732 s.
    assert_rel(
        value(&m, "R8"),
        second_order_delay_s(1.0, fn_r, zeta_r),
        5e-3,
        "R8",
    );
    // R9: ay is δ delayed by 0.12 s: the phase delay is 0.12 s at every frequency.
    assert_rel(value(&m, "R9"), 0.12, 2e-3, "R9");
    // R10: |H(ρ)|² ∝ 1/D(ρ); the gain is 3 dB below |H(0.3 Hz)| where D(ρ) = 2·D(ρ_ref),
    // ρ_ref = 0.25. With u = ρ²: u² + (4ζ² − 2)u + 1 − 2D_ref = 0, so
    // u = [(2 − 4ζ²) + √((2 − 4ζ²)² − 4(1 − 2D_ref))]/2 and f_bw = f_n √u = 1.9003 Hz.
    let d_ref = denominator(0.3 / fn_r, zeta_r);
    let b = 2.0 - 4.0 * zeta_r * zeta_r;
    let u = 0.5 * (b + (b * b - 4.0 * (1.0 - 2.0 * d_ref)).sqrt());
    let r10 = get(&m, "R10").expect("R10");
    assert_eq!(r10.censored, None);
    assert_rel(r10.value, fn_r * u.sqrt(), 3e-3, "R10");
    // R11: √D(0.25)/(2·0.35·√(1 − 0.35²)) = 1.4322, the peak at 1.2·√(1 − 2·0.35²) = 1.04 Hz.
    assert_rel(
        value(&m, "R11"),
        second_order_resonance(fn_r, zeta_r),
        3e-3,
        "R11",
    );
    // S4: roll over ay is the 2nd order at f_n = 2 Hz, ζ = 0.3: at ρ = 0.5, atan2(0.3, 0.75) =
    // 21.80° → 0.06056 s. S5: √D(0.15)/(2·0.3·√0.91) = 1.7150.
    assert_rel(
        value(&m, "S4"),
        second_order_delay_s(1.0, 2.0, 0.3),
        5e-3,
        "S4",
    );
    assert_rel(
        value(&m, "S5"),
        second_order_resonance(2.0, 0.3),
        3e-3,
        "S5",
    );

    // The H1 (Welch) path that `measure` uses on measured data reads the same system: its 20 s
    // segments see the chirp only in pieces, so it agrees to ~1 %, not to the ETFE's 0.1 %.
    let h1 = sweep_metrics(&sweep, SweepEstimator::WelchH1, None);
    for (id, expected) in [
        ("T12", -14.4),
        ("R8", second_order_delay_s(1.0, fn_r, zeta_r)),
        ("R9", 0.12),
        ("R10", fn_r * u.sqrt()),
        ("R11", second_order_resonance(fn_r, zeta_r)),
        ("S4", second_order_delay_s(1.0, 2.0, 0.3)),
        ("S5", second_order_resonance(2.0, 0.3)),
    ] {
        assert_rel(value(&h1, id), expected, 2e-2, &format!("{id} by H1"));
    }
}

#[test]
fn a_sweep_without_a_roll_channel_keeps_the_steering_and_yaw_metrics() {
    // A steering robot's log has no roll gyro: only S4 and S5 read roll, so only they are
    // refused; the others keep their analytic values (as above).
    let full = sweep_trace(&NOMINAL_SWEEP, None, &|_| 100.0);
    let no_roll = Trace::from_columns(
        full.channels()
            .iter()
            .filter(|c| c.name != ch::ROLL_DEG)
            .map(|c| (c.name.clone(), c.data.clone()))
            .collect(),
    );
    let m = sweep_metrics(&no_roll, SweepEstimator::Etfe, Some(100.0));
    assert_rel(value(&m, "T12"), -14.4, 2e-3, "T12 without roll");
    assert_rel(value(&m, "R9"), 0.12, 2e-3, "R9 without roll");
    for id in ["R8", "R10", "R11"] {
        assert!(get(&m, id).is_ok(), "{id} refused without roll");
    }
    for id in ["S4", "S5"] {
        let why = get(&m, id).expect_err("refused without roll");
        assert!(why.reason.contains("roll_deg"), "{id}: {why}");
    }
}

#[test]
fn a_bandwidth_beyond_the_band_is_censored_and_claims_only_what_its_bound_decides() {
    // Yaw 2nd order at f_n = 4 Hz, ζ = 0.6: at 3 Hz (ρ = 0.75) D = 0.1914 + 0.81 = 1.0014 while
    // D(0.075) = 0.9969, so the gain has fallen only 0.2 % by 3 Hz: R10 is "≥ 3 Hz".
    let sys = SweepSystem {
        yaw_fn_hz: 4.0,
        yaw_zeta: 0.6,
        ay_scale: 1.0,
    };
    let m = sweep_metrics(
        &sweep_trace(&sys, None, &|_| 100.0),
        SweepEstimator::Etfe,
        None,
    );
    let r10 = get(&m, "R10").expect("R10");
    assert_eq!((r10.value, r10.censored), (3.0, Some(Censored::Above)));

    let extracted: ExtractedMap = m.into_iter().collect();
    let within_for = |target: Target| {
        let targets = BTreeMap::from([("R10".to_string(), target)]);
        let rows = report_metrics(&extracted, &targets);
        let row = rows.into_iter().find(|r| r.id == "R10").expect("R10 row");
        assert_eq!(row.bound_mark(), "≥");
        row
    };
    // The realism range 1.5–4 Hz: the true value may lie above 4 Hz, so it is not "within".
    let row = within_for(Target::between(1.5, 4.0, 1.0));
    assert_eq!(row.within, None);
    let json = serde_json::to_value(&row).expect("serialises");
    assert_eq!(json["censored"], "above");
    assert_eq!(json["value"], 3.0);
    assert_eq!(json["within"], serde_json::Value::Null);
    // A lower bound alone: ≥ 3 Hz satisfies "≥ 1.5 Hz" whatever the true value.
    assert_eq!(within_for(Target::at_least(1.5, 0.0)).within, Some(true));
    // A range that ends below 3 Hz: the true value is above it for certain.
    assert_eq!(
        within_for(Target::between(1.0, 2.5, 1.0)).within,
        Some(false)
    );
    // A range starting above the bound: undecided (the true value may or may not reach 3.5).
    assert_eq!(within_for(Target::at_least(3.5, 0.0)).within, None);
}

#[test]
fn t12_is_refused_when_the_torque_is_not_coherent_with_the_angle_at_1_hz() {
    // TH is deterministic white noise (an LCG, uniform in ±1 N·m) with no relation to δH: the
    // Welch coherence at 1 Hz is then only the estimator's bias, far below 0.8.
    let n = (SWEEP_START_S + SWEEP_T_S + 7.0) / SWEEP_DT_S;
    let mut seed: u64 = 0x2545_f491_4f6c_dd1d;
    let noise: Vec<f64> = (0..=n.round() as usize)
        .map(|_| {
            seed = seed
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        })
        .collect();
    let m = sweep_metrics(
        &sweep_trace(&NOMINAL_SWEEP, Some(noise), &|_| 100.0),
        SweepEstimator::Etfe,
        Some(100.0),
    );
    let why = refusal(&m, "T12");
    assert!(
        why.starts_with("SWT/SWA coherence γ² = 0.") && why.ends_with("at 1 Hz is below 0.8"),
        "{why}"
    );
    // The vehicle channels are untouched by the torque channel.
    assert!(get(&m, "R8").is_ok());
}

#[test]
fn sweep_metrics_refuse_a_speed_drift_and_an_ay_above_the_ceiling() {
    // 1.5 km/h of drift over the record leaves the ±1 km/h band.
    let drifting = |t: f64| 100.0 + 1.5 * t / 100.0;
    let m = sweep_metrics(
        &sweep_trace(&NOMINAL_SWEEP, None, &drifting),
        SweepEstimator::Etfe,
        Some(100.0),
    );
    for id in ["T12", "R8", "R9", "R10", "R11", "S4", "S5"] {
        assert!(
            refusal(&m, id).contains("leaves 100 ± 1 km/h in the sweep"),
            "{id}"
        );
    }
    // ay scaled to a 0.5 g peak: above the 0.45 g sweep ceiling.
    let hard = SweepSystem {
        ay_scale: 2.5,
        ..NOMINAL_SWEEP
    };
    let m = sweep_metrics(
        &sweep_trace(&hard, None, &|_| 100.0),
        SweepEstimator::Etfe,
        None,
    );
    let why = refusal(&m, "R9");
    assert!(why.contains("exceeds the sweep's 0.45 g ceiling"), "{why}");
}
