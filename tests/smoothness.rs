//! Known-answer tests of the loop-smoothness checks (docs/model.md §6.3b) on synthetic signals, and
//! of their wiring into the evaluation: a rippling weave refuses the on-centre metrics.

use std::f64::consts::{PI, SQRT_2};
use std::sync::Arc;

use epas_tuner::evaluation::{check_smoothness, extract_nominal};
use epas_tuner::manoeuvre::plan::{CaseInfo, CaseRun, ManoeuvreKind, PreEvents};
use epas_tuner::metrics::smoothness::{
    Check, MAX_EXTREMA_PER_CYCLE, MAX_RESIDUAL_PCT, PROMINENCE_NM, SmoothnessSpec, Status,
    check_case, extrema_per_cycle, extrema_per_cycle_in, harmonic_residual, local_maxima,
    lowpass_cutoff_hz, lowpass_residual, peak_prominences, prominent_extrema,
};
use epas_tuner::setup::load::default_setup;
use epas_tuner::sim::{Trace, ch};

const DT: f64 = 1e-3;
/// Drive frequency of the synthetic weaves [Hz].
const F: f64 = 0.2;
const W: f64 = 2.0 * PI * F;

fn time(n: usize) -> Vec<f64> {
    (0..n).map(|i| i as f64 * DT).collect()
}

/// `cycles` whole cycles of the 0.2 Hz drive at 1 kHz, from phase 0.
fn cycles(cycles: usize) -> Vec<f64> {
    time((cycles as f64 / (F * DT)).round() as usize)
}

fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// A smooth friction-like loop under angle control: `a` N·m in phase with the SWA plus a
/// friction torque of `h` N·m that follows the sign of the SWA rate (cos θ), its corner smoothed
/// by tanh over |cos θ| < 0.5, i.e. over the last 13 % of the SWA amplitude.
fn friction_loop(t: f64, a: f64, h: f64) -> f64 {
    let theta = W * t;
    a * theta.sin() + h * (theta.cos() / 0.5).tanh()
}

// ---------------------------------------------------------------- prominence

#[test]
fn prominence_follows_the_scipy_definition() {
    // Peaks 3, 4, 5 at 1, 3, 5. 3: left base 0 (the start), right base 1 (before the higher 4):
    // 3 − max(0, 1) = 2. 4: left 0 (nothing higher to the left), right 2: 2. 5: 5 − 0 = 5.
    let x = [0.0, 3.0, 1.0, 4.0, 2.0, 5.0, 0.0];
    assert_eq!(peak_prominences(&x), vec![(1, 2.0), (3, 2.0), (5, 5.0)]);
    // A flat top is one peak at its middle (rounded down); a plateau touching the end is none.
    let x = [0.0, 2.0, 2.0, 2.0, 1.0, 3.0, 0.0, 1.0, 1.0];
    assert_eq!(local_maxima(&x), vec![2, 5]);
    assert_eq!(peak_prominences(&x), vec![(2, 1.0), (5, 3.0)]);
    // The record's first and last samples are never extrema: a cut on a slope is not a peak.
    assert!(local_maxima(&[5.0, 4.0, 3.0, 4.0, 5.0]).is_empty());
    assert_eq!(prominent_extrema(&[5.0, 4.0, 3.0, 4.0, 5.0], 0.5), vec![2]);
    // Minima are the maxima of −x: the dip of 1 between 4 and 3 has prominence 2.
    assert_eq!(
        prominent_extrema(&[0.0, 4.0, 1.0, 3.0, 0.0], 2.0),
        vec![1, 2, 3]
    );
    assert_eq!(prominent_extrema(&[0.0, 4.0, 1.0, 3.0, 0.0], 2.1), vec![1]);
}

// ---------------------------------------------------------------- periodic runs

#[test]
fn a_pure_sine_and_a_smooth_friction_loop_turn_twice_per_cycle_and_fit_exactly() {
    let t = cycles(5);
    let sine: Vec<f64> = t.iter().map(|t| 2.0 * (W * t).sin()).collect();
    let count = extrema_per_cycle(&t, &sine, F).unwrap();
    assert_eq!(count.extrema, 10);
    assert!(rel(count.cycles, 5.0) < 1e-9, "{count:?}");
    assert!((count.per_cycle - 2.0).abs() < 1e-9, "{count:?}");
    let fit = harmonic_residual(&t, &sine, F, 9).unwrap();
    assert!(fit.ratio < 1e-6, "pure sine: {fit:?}");
    assert!(rel(fit.signal_rms_nm, SQRT_2) < 1e-9, "{fit:?}");

    let friction: Vec<f64> = t.iter().map(|t| friction_loop(*t, 1.5, 0.3)).collect();
    let count = extrema_per_cycle(&t, &friction, F).unwrap();
    assert_eq!(count.extrema, 10, "{count:?}");
    let fit = harmonic_residual(&t, &friction, F, 9).unwrap();
    assert!(fit.pct() < 0.1, "friction loop: {} %", fit.pct());
    // The corners do need the harmonics: the fundamental alone leaves several per cent.
    let first = harmonic_residual(&t, &friction, F, 1).unwrap();
    assert!(first.pct() > 3.0, "first harmonic only: {} %", first.pct());
}

#[test]
fn a_ninth_harmonic_is_fitted_by_nine_harmonics_but_not_by_eight() {
    let t = cycles(4);
    let (a, c) = (1.0, 0.2);
    let y: Vec<f64> = t
        .iter()
        .map(|t| 0.3 + a * (W * t).sin() + c * (9.0 * W * t + 0.4).cos())
        .collect();
    assert!(harmonic_residual(&t, &y, F, 9).unwrap().ratio < 1e-6);
    // With eight harmonics the ninth is left whole (orthogonal over whole cycles): its RMS
    // c/√2 over the RMS of the whole signal, √(0.3² + a²/2 + c²/2).
    let expected = (c / SQRT_2) / (0.09 + 0.5 * a * a + 0.5 * c * c).sqrt();
    let r = harmonic_residual(&t, &y, F, 8).unwrap();
    assert!(rel(r.ratio, expected) < 1e-6, "{} vs {expected}", r.ratio);
}

#[test]
fn the_fit_is_a_true_least_squares_fit_on_a_window_of_partial_cycles() {
    // Over 3.37 cycles the basis is not orthogonal, so only the full normal equations fit a
    // sum of harmonics exactly.
    let t: Vec<f64> = (0..(3.37 / F / 0.01) as usize)
        .map(|i| i as f64 * 0.01)
        .collect();
    let harmonics = |t: f64| {
        let th = W * t;
        0.3 + th.sin() + 0.2 * (3.0 * th).cos() - 0.05 * (9.0 * th).sin()
    };
    let y: Vec<f64> = t.iter().map(|t| harmonics(*t)).collect();
    let r = harmonic_residual(&t, &y, F, 9).unwrap();
    assert!(r.ratio < 1e-7, "{r:?}");
    // A signal outside the basis: the residual equals a reference least-squares solve (SVD of
    // the 19-column design matrix).
    let y: Vec<f64> = t
        .iter()
        .map(|t| harmonics(*t) + 0.1 * (2.0 * PI * 2.13 * t).sin() + 0.01 * t * t)
        .collect();
    let x = nalgebra::DMatrix::from_fn(t.len(), 19, |i, j| {
        let th = W * t[i] * j.div_ceil(2) as f64;
        match j {
            0 => 1.0,
            _ if j % 2 == 1 => th.cos(),
            _ => th.sin(),
        }
    });
    let yv = nalgebra::DVector::from_vec(y.clone());
    let beta = x.clone().svd(true, true).solve(&yv, 1e-12).unwrap();
    let reference = (&yv - &x * beta).norm() / yv.norm();
    let r = harmonic_residual(&t, &y, F, 9).unwrap();
    assert!(rel(r.ratio, reference) < 1e-6, "{} vs {reference}", r.ratio);
    assert!(r.ratio > 0.01, "{}", r.ratio);
}

/// 1 N·m at 0.2 Hz plus `ripple_nm` at 5 Hz (the 25th harmonic), 5 whole cycles.
fn sine_with_ripple(ripple_nm: f64, ripple_hz: f64) -> (Vec<f64>, Vec<f64>) {
    let t = cycles(5);
    let y = t
        .iter()
        .map(|t| (W * t).sin() + ripple_nm * (2.0 * PI * ripple_hz * t).sin())
        .collect();
    (t, y)
}

#[test]
fn a_5_hz_ripple_of_0_1_nm_gives_50_extrema_per_cycle_and_its_rms_share() {
    let (t, y) = sine_with_ripple(0.1, 5.0);
    // The ripple's slope 0.1·2π·5 = 3.14 N·m/s exceeds the sine's largest, 2π·0.2 = 1.26 N·m/s,
    // so SWT turns at every ripple turn and nowhere else: exactly 2·(5/0.2) = 50 extrema per
    // cycle (the loop's own two turns are two of the ripple's). The shallowest, on the steepest
    // part of the sine, is 2·0.1·(√(1−c²) − c·acos c) = 0.091 N·m deep with c = 1.26/3.14 = 0.4,
    // well above the 0.05 N·m prominence.
    let count = extrema_per_cycle(&t, &y, F).unwrap();
    assert_eq!(count.extrema, 250, "{count:?}");
    assert!((count.per_cycle - 50.0).abs() < 1e-9, "{count:?}");
    assert!(count.per_cycle > MAX_EXTREMA_PER_CYCLE);
    // The ripple is orthogonal to the nine harmonics over whole cycles, so the residual is the
    // ripple itself: (0.1/√2) / √(1/2 + 0.1²/2) = 0.1/√1.01.
    let expected = 0.1 / 1.01_f64.sqrt();
    let fit = harmonic_residual(&t, &y, F, 9).unwrap();
    assert!(
        rel(fit.ratio, expected) < 0.01,
        "{} vs {expected}",
        fit.ratio
    );
    assert!(rel(fit.residual_rms_nm, 0.1 / SQRT_2) < 0.01, "{fit:?}");
}

#[test]
fn ripple_below_the_prominence_and_noise_above_30_hz_are_not_counted() {
    // 0.02 N·m at 5 Hz: its turns near the loop's peaks are at most 2·0.02 = 0.04 N·m deep.
    let (t, y) = sine_with_ripple(0.02, 5.0);
    const { assert!(2.0 * 0.02 < PROMINENCE_NM) };
    let count = extrema_per_cycle(&t, &y, F).unwrap();
    assert_eq!(count.extrema, 10, "{count:?}");
    // 0.04 N·m at 150 Hz would give 300 turns per second 0.08 N·m deep, but it is numerical
    // noise: the 30 Hz zero-phase low-pass takes it to 0.04/(1 + 5⁴) N·m.
    let (t, y) = sine_with_ripple(0.04, 150.0);
    assert!(
        prominent_extrema(&y, PROMINENCE_NM).len() > 1000,
        "unfiltered"
    );
    let count = extrema_per_cycle(&t, &y, F).unwrap();
    assert_eq!(count.extrema, 10, "{count:?}");
}

#[test]
fn a_window_cut_mid_slope_counts_no_extremum_at_its_edges() {
    // 2 N·m at 0.2 Hz for 30 s; the window 1.0–21.0 s starts and ends on a rising slope and
    // holds the 8 turns at 1.25 + 2.5k s.
    let t = time(30_000);
    let y: Vec<f64> = t.iter().map(|t| 2.0 * (W * t).sin()).collect();
    let window = 1_000..21_000;
    let count = extrema_per_cycle_in(&t, &y, F, window.clone()).unwrap();
    assert_eq!(count.extrema, 8, "{count:?}");
    assert!((count.per_cycle - 2.0).abs() < 1e-9);
    // The same window as a record of its own: its first and last samples are not turns.
    let count = extrema_per_cycle(&t[window.clone()], &y[window], F).unwrap();
    assert_eq!(count.extrema, 8, "{count:?}");
}

#[test]
fn inputs_that_cannot_be_checked_are_refused_with_a_reason() {
    let t = cycles(2);
    let y: Vec<f64> = t.iter().map(|t| (W * t).sin()).collect();
    fn why<T>(r: Result<T, epas_tuner::metrics::Refusal>) -> Option<String> {
        r.err().map(|e| e.reason)
    }
    assert!(why(extrema_per_cycle(&t[..100], &y, F)).is_some_and(|r| r.contains("samples")));
    assert!(why(extrema_per_cycle(&t, &y, 0.0)).is_some_and(|r| r.contains("not positive")));
    assert!(
        why(harmonic_residual(&t[..1000], &y[..1000], F, 9)).is_some_and(|r| r.contains("cycles"))
    );
    assert!(why(harmonic_residual(&t, &y, 60.0, 9)).is_some_and(|r| r.contains("Nyquist")));
    let zero = vec![0.0; t.len()];
    assert!(why(harmonic_residual(&t, &zero, F, 9)).is_some_and(|r| r.contains("zero")));
    let mut bad = y.clone();
    bad[7] = f64::NAN;
    assert!(why(lowpass_residual(&t, &bad, 2.0)).is_some_and(|r| r.contains("non-finite")));
    assert!(
        why(extrema_per_cycle_in(&t, &y, F, 10..t.len() + 1)).is_some_and(|r| r.contains("window"))
    );
}

// ---------------------------------------------------------------- non-periodic runs

/// A slow ramp plus two tanh-shaped friction steps (0.25 s wide), 20 s at 1 kHz.
fn ramp_with_steps(t: f64) -> f64 {
    0.1 * t + 0.3 * ((t - 4.0) / 0.25).tanh() + 0.3 * ((t - 12.0) / 0.25).tanh()
}

#[test]
fn the_lowpass_residual_passes_a_smooth_ramp_and_measures_a_10_hz_ripple() {
    assert_eq!(lowpass_cutoff_hz(0.0), 2.0);
    assert_eq!(lowpass_cutoff_hz(0.7), 3.5);
    assert_eq!(lowpass_cutoff_hz(4.0), 20.0);
    let t = time(20_000);
    let smooth: Vec<f64> = t.iter().map(|t| ramp_with_steps(*t)).collect();
    let r = lowpass_residual(&t, &smooth, 2.0).unwrap();
    assert!(r.pct() < 0.1, "smooth ramp: {} %", r.pct());

    // 0.1 N·m at 10 Hz is far above the 2 Hz cut-off, so the residual is the ripple: its RMS
    // 0.1/√2 over the RMS of the whole signal (the ripple is orthogonal to the slow part to
    // within the cross term of a ramp and 200 whole ripple periods).
    let b = 0.1;
    let rippled: Vec<f64> = t
        .iter()
        .zip(&smooth)
        .map(|(t, y)| y + b * (2.0 * PI * 10.0 * t).sin())
        .collect();
    let expected = (b / SQRT_2) / (rms(&smooth).powi(2) + 0.5 * b * b).sqrt();
    let r = lowpass_residual(&t, &rippled, 2.0).unwrap();
    assert!(rel(r.ratio, expected) < 0.01, "{} vs {expected}", r.ratio);
    assert!(r.pct() > MAX_RESIDUAL_PCT, "{} %", r.pct());
}

// ---------------------------------------------------------------- verdicts per run

/// Time and the five channels a run is driven and judged by, as trace columns.
fn driven_channels(
    t: Vec<f64>,
    swa: Vec<f64>,
    swt: Vec<f64>,
    ay: Vec<f64>,
    yaw: Vec<f64>,
    speed: Vec<f64>,
) -> Vec<(String, Vec<f64>)> {
    vec![
        (ch::T_S.into(), t),
        (ch::SWA_DEG.into(), swa),
        (ch::SWT_NM.into(), swt),
        (ch::AY_G.into(), ay),
        (ch::YAW_RATE_DPS.into(), yaw),
        (ch::SPEED_KPH.into(), speed),
    ]
}

/// A weave trace as the plan records it at 100 km/h: 6 cycles of SWA after 3 s at rest,
/// ay 0.2 g peak lagging the SWA by 0.2 rad, SWT a friction loop (1 N·m, 0.1 N·m of friction)
/// plus `ripple_nm` at 5 Hz.
///
/// The loop's steepest slope is 2π·0.2·(1 + 0.1/0.5) = 1.51 N·m/s, below a 0.1 N·m ripple's
/// 3.14 N·m/s, so with that ripple SWT turns exactly at the ripple's 50 turns per cycle, the
/// shallowest 2·0.1·(√(1−c²) − c·acos c) = 0.073 N·m deep (c = 1.51/3.14), above 0.05 N·m.
fn weave_trace(ripple_nm: f64) -> Trace {
    let settle = 3.0;
    let t = time(((settle + 6.0 / F) / DT) as usize + 500);
    let tau = |t: f64| (t - settle).max(0.0);
    let active = |t: f64| {
        if t > settle && t < settle + 6.0 / F {
            1.0
        } else {
            0.0
        }
    };
    let col = |f: &dyn Fn(f64) -> f64| t.iter().map(|t| f(*t)).collect::<Vec<f64>>();
    let swa = col(&|t| active(t) * 14.0 * (W * tau(t)).sin());
    let ay = col(&|t| active(t) * 0.2 * (W * tau(t) - 0.2).sin());
    let yaw = col(&|t| active(t) * 3.0 * (W * tau(t) - 0.1).sin());
    let swt = col(&|t| {
        active(t) * (friction_loop(tau(t), 1.0, 0.1) + ripple_nm * (2.0 * PI * 5.0 * tau(t)).sin())
    });
    let speed = vec![100.0; t.len()];
    let zeros = vec![0.0; t.len()];
    let mut columns = driven_channels(t, swa, swt, ay, yaw, speed);
    columns.extend([
        (ch::ROLL_DEG.into(), zeros.clone()),
        (ch::SIDESLIP_DEG.into(), zeros.clone()),
        (ch::RACK_POS_MM.into(), zeros.clone()),
        (ch::ASSIST_TORQUE_NM.into(), zeros),
    ]);
    Trace::from_columns(columns)
}

#[test]
fn a_weave_verdict_names_both_figures_and_fails_on_ripple() {
    let spec = SmoothnessSpec::Weave { freq_hz: F };
    let clean = check_case(spec, &weave_trace(0.0));
    assert_eq!(clean.status, Status::Passed, "{clean:?}");
    assert_eq!(clean.reason, None);
    let checks: Vec<Check> = clean.checks.iter().map(|c| c.check).collect();
    assert_eq!(checks, [Check::ExtremaPerCycle, Check::HarmonicResidual]);
    assert_eq!(clean.checks[0].value, 2.0, "{clean:?}");
    assert!(clean.checks[1].value < 0.1, "{clean:?}");
    // The steady cycles: the window starts one cycle after the first accepted SWA crossing.
    let [start, end] = clean.window_s.expect("a window");
    assert!(
        (start - 10.5).abs() < 0.01 && (end - 30.5).abs() < 0.01,
        "{start}..{end}"
    );

    let rippled = check_case(spec, &weave_trace(0.1));
    assert_eq!(rippled.status, Status::Failed, "{rippled:?}");
    let why = rippled.failure().expect("a reason");
    assert!(
        why.starts_with("ripple: 50 extrema per cycle (allowed 2.5)"),
        "{why}"
    );
    assert!(
        why.contains("harmonic residual") && why.contains("(allowed 3 %)"),
        "{why}"
    );
    let json = serde_json::to_value(&rippled).unwrap();
    assert_eq!(json["status"], "failed");
    assert_eq!(json["checks"][0]["check"], "extrema_per_cycle");
    assert_eq!(json["checks"][1]["unit"], "%");
    assert_eq!(json["checks"][1]["passed"], false);

    // A trace without SWT cannot be checked; it says so instead of passing.
    let no_swt = Trace::from_columns(vec![(ch::T_S.into(), time(10))]);
    let s = check_case(spec, &no_swt);
    assert_eq!(s.status, Status::NotChecked);
    assert!(
        s.reason
            .is_some_and(|r| r.starts_with("not checked: ") && r.contains("swt_nm"))
    );
}

#[test]
fn a_ramp_is_checked_from_its_start_against_2_hz() {
    let t = time(20_000);
    let start = 3.0;
    let swa: Vec<f64> = t.iter().map(|t| 13.5 * (t - start).max(0.0)).collect();
    let swt: Vec<f64> = t
        .iter()
        .map(|t| {
            if *t > start {
                ramp_with_steps(t - start)
            } else {
                0.0
            }
        })
        .collect();
    let trace = |swt: Vec<f64>| {
        Trace::from_columns(vec![
            (ch::T_S.into(), t.clone()),
            (ch::SWA_DEG.into(), swa.clone()),
            (ch::SWT_NM.into(), swt),
        ])
    };
    let s = check_case(SmoothnessSpec::Ramp, &trace(swt.clone()));
    assert_eq!(s.status, Status::Passed, "{s:?}");
    assert_eq!(s.checks[0].check, Check::LowpassResidual);
    assert_eq!(s.checks[0].cutoff_hz, Some(2.0));
    // The window starts at the first |SWA| > 0.05° (3.004 s at 13.5°/s).
    let [w0, _] = s.window_s.unwrap();
    assert!((w0 - 3.004).abs() < 1.5e-3, "{w0}");
    let rippled: Vec<f64> = t
        .iter()
        .zip(&swt)
        .map(|(t, y)| {
            y + if *t > start {
                0.1 * (2.0 * PI * 10.0 * t).sin()
            } else {
                0.0
            }
        })
        .collect();
    let s = check_case(SmoothnessSpec::Ramp, &trace(rippled));
    assert_eq!(s.status, Status::Failed, "{s:?}");
    let why = s.failure().unwrap();
    assert!(
        why.starts_with("ripple: low-pass residual ")
            && why.ends_with("% against 2 Hz (allowed 3.12 %: the commanded SWA's own 0.12 % + 3)"),
        "{why}"
    );
}

#[test]
fn a_coarse_sweep_record_clamps_the_cutoff_below_nyquist_and_says_so() {
    // Recorded at 20 Hz, a sweep to 4 Hz would want a 20 Hz low-pass, above Nyquist (10 Hz).
    let t: Vec<f64> = (0..2000).map(|i| i as f64 * 0.05).collect();
    let swt: Vec<f64> = t.iter().map(|t| (2.0 * PI * 0.5 * t).sin()).collect();
    let swa: Vec<f64> = swt.iter().map(|v| 10.0 * v).collect();
    let trace = Trace::from_columns(vec![
        (ch::T_S.into(), t),
        (ch::SWT_NM.into(), swt),
        (ch::SWA_DEG.into(), swa),
    ]);
    let s = check_case(SmoothnessSpec::Sweep { end_hz: 4.0 }, &trace);
    assert_eq!(s.status, Status::Passed, "{s:?}");
    assert_eq!(s.checks[0].cutoff_hz, Some(8.0));
    let note = s.note.unwrap_or_default();
    assert!(
        note.contains("clamped from 20 Hz to 8 Hz") && note.contains("Nyquist"),
        "{note}"
    );
}

// ---------------------------------------------------------------- wiring into the evaluation

fn weave_run(trace: Trace) -> CaseRun {
    CaseRun {
        info: CaseInfo::new(
            "OC-100-ay3",
            "OC-100-ay3",
            ManoeuvreKind::Weave,
            100.0,
            1.0,
            None,
        ),
        amplitude_deg: Some(14.0),
        result: Ok(Arc::new(trace)),
    }
}

#[test]
fn a_rippling_weave_refuses_the_on_centre_metrics_with_its_figure() {
    let setup = default_setup().expect("the embedded preset");
    let extract = |ripple_nm: f64| {
        let runs = vec![weave_run(weave_trace(ripple_nm))];
        let smoothness = check_smoothness(&setup.test_plan, &runs);
        assert_eq!(smoothness.len(), 1);
        extract_nominal(&setup, &runs, &PreEvents::default(), &smoothness)
    };
    // The clean loop gives T1, the friction feel: the SWT half-width at ay = 0.
    // At ay = 0 the phase is 0.2 rad past the SWA's (rising) or π + 0.2 (falling), so the
    // half-width is sin 0.2 + 0.1·tanh(cos 0.2 / 0.5).
    let clean = extract(0.0);
    let t1 = clean["T1"].clone().expect("T1 from the clean loop").value;
    let expected = 0.2_f64.sin() + 0.1 * (0.2_f64.cos() / 0.5).tanh();
    assert!(rel(t1, expected) < 1e-3, "T1 = {t1}, expected {expected}");

    let rippled = extract(0.1);
    for id in ["T1", "T2", "T7", "R3", "R7"] {
        let why = rippled[id].clone().expect_err("refused").reason;
        assert!(
            why.starts_with(
                "case OC-100-ay3: ripple: 50 extrema per cycle (allowed 2.5), harmonic residual "
            ),
            "{id}: {why}"
        );
    }
    // Metrics from other cases are untouched (here: refused because their cases did not run).
    let why = rippled["T9"].clone().expect_err("no ramp ran").reason;
    assert!(why.contains("not run"), "{why}");
}

// ---------------------------------------------------------------- sine with dwell

/// Start of steer of the synthetic SWD runs [s] (the FMVSS zeroing range needs 1 s before it).
const SWD_START_S: f64 = 2.0;
const SWD_AMPLITUDE_DEG: f64 = 100.0;

/// A left-first SWD run of 100° at 0.7 Hz with a 0.5 s dwell, to 3 s after completion of steer.
/// Stable: the yaw rate follows the SWA and is zero after completion. Spinning: from the dwell
/// on, the yaw rate keeps growing in the second direction (with a last swing, so the second peak
/// exists) and is still at ≈ 90 % of that peak 1.75 s after completion. SWT follows a smoothed
/// copy of the SWA plus `ripple_nm` at 10 Hz while the wheel moves.
fn swd_trace(spinning: bool, ripple_nm: f64) -> Trace {
    use epas_tuner::metrics::swd_profile::{SteerDirection, swd_profile, swd_timing};
    let timing = swd_timing(0.7, 0.5);
    let t = time(((SWD_START_S + timing.completion_s + 3.0) / DT) as usize);
    let swa: Vec<f64> = t
        .iter()
        .map(|t| {
            swd_profile(
                t - SWD_START_S,
                SWD_AMPLITUDE_DEG,
                0.7,
                0.5,
                SteerDirection::Left,
            )
            .0
        })
        .collect();
    let yaw: Vec<f64> = t
        .iter()
        .zip(&swa)
        .map(|(t, swa)| {
            let tau = t - SWD_START_S - timing.dwell_start_s;
            if spinning && tau > 0.0 {
                -(30.0 + 30.0 * (tau / 0.5).min(1.0) + 10.0 * (PI * tau).sin())
            } else {
                0.3 * swa
            }
        })
        .collect();
    let ay: Vec<f64> = swa.iter().map(|s| 0.004 * s).collect();
    // SWT: a 0.2 s moving average of 0.03·SWA (no corners for a 3.5 Hz low-pass to miss).
    let half = 100;
    let swt: Vec<f64> = (0..t.len())
        .map(|i| {
            let lo = i.saturating_sub(half);
            let hi = (i + half + 1).min(t.len());
            let mean = swa[lo..hi].iter().sum::<f64>() / (hi - lo) as f64;
            let moving = t[i] > SWD_START_S && t[i] < SWD_START_S + timing.completion_s;
            0.03 * mean
                + if moving {
                    ripple_nm * (2.0 * PI * 10.0 * t[i]).sin()
                } else {
                    0.0
                }
        })
        .collect();
    // 80 km/h throughout: the series refuses a run not at 80 ± 2 km/h at steer start.
    let speed = vec![80.0; t.len()];
    Trace::from_columns(driven_channels(t, swa, swt, ay, yaw, speed))
}

const SWD_SPEC: SmoothnessSpec = SmoothnessSpec::SineWithDwell {
    freq_hz: 0.7,
    direction: epas_tuner::metrics::swd_profile::SteerDirection::Left,
};

#[test]
fn an_swd_run_is_checked_from_bos_to_cos_plus_1_s_only_while_the_car_stays_stable() {
    let s = check_case(SWD_SPEC, &swd_trace(false, 0.0));
    assert_eq!(s.status, Status::Passed, "{s:?}");
    assert_eq!(s.checks[0].cutoff_hz, Some(3.5), "5 × 0.7 Hz");
    // BOS: SWA reaches 5° at asin(5/100)/(2π·0.7) after the start; COS 1/0.7 + 0.5 s after it,
    // as FMVSS 126 detects it on the 10 Hz filtered SWA, which rounds the corner where the
    // wheel stops and crosses zero up to 15 ms late.
    let bos = SWD_START_S + (0.05_f64).asin() / (2.0 * PI * 0.7);
    let cos = SWD_START_S + 1.0 / 0.7 + 0.5;
    let [w0, w1] = s.window_s.unwrap();
    assert!((w0 - bos).abs() < 2e-3, "{w0} vs BOS {bos}");
    let late = w1 - (cos + 1.0);
    assert!(
        (0.0..0.015).contains(&late),
        "{w1} vs COS + 1 s {}",
        cos + 1.0
    );

    let s = check_case(SWD_SPEC, &swd_trace(false, 0.2));
    assert_eq!(s.status, Status::Failed, "{s:?}");
    assert!(s.failure().unwrap().contains("against 3.5 Hz"), "{s:?}");

    // The same ripple in a spinning run is not judged: a spin is a result, not a limit cycle.
    let s = check_case(SWD_SPEC, &swd_trace(true, 0.2));
    assert_eq!(s.status, Status::NotChecked, "{s:?}");
    let why = s.reason.clone().unwrap_or_default();
    assert!(
        why.starts_with("not checked: the car spun (yaw rate 1.75 s after"),
        "{why}"
    );
    assert!(s.checks.is_empty() && s.failure().is_none());
}

/// The left-first 100° SWD run of [`swd_trace`] with SWT exactly proportional to the
/// commanded SWA, plus `ripple_nm` at 20 Hz while the wheel moves.
fn swd_follows_input(ripple_nm: f64) -> Trace {
    let base = swd_trace(false, 0.0);
    let (t, swa) = (base.get(ch::T_S).unwrap(), base.get(ch::SWA_DEG).unwrap());
    let timing = epas_tuner::metrics::swd_profile::swd_timing(0.7, 0.5);
    let swt: Vec<f64> = t
        .iter()
        .zip(swa)
        .map(|(t, swa)| {
            let moving = *t > SWD_START_S && *t < SWD_START_S + timing.completion_s;
            0.03 * swa
                + if moving {
                    ripple_nm * (2.0 * PI * 20.0 * t).sin()
                } else {
                    0.0
                }
        })
        .collect();
    let columns = [
        ch::T_S,
        ch::SWA_DEG,
        ch::AY_G,
        ch::YAW_RATE_DPS,
        ch::SPEED_KPH,
    ]
    .into_iter()
    .map(|c| (c.to_string(), base.get(c).unwrap().to_vec()))
    .chain([(ch::SWT_NM.to_string(), swt)])
    .collect();
    Trace::from_columns(columns)
}

#[test]
fn an_swd_run_is_judged_net_of_the_commanded_swas_own_residual() {
    // docs/model.md §6.3b (revised): fail when r_SWT > r_SWA + 3 points, both against the same
    // 3.5 Hz low-pass over BOS … COS + 1 s. SWT proportional to the SWA has exactly the SWA's
    // residual, whatever the profile's corners put above 3.5 Hz.
    let s = check_case(SWD_SPEC, &swd_follows_input(0.0));
    assert_eq!(s.status, Status::Passed, "{s:?}");
    let c = &s.checks[0];
    let input = c.input_pct.expect("the input's residual is reported");
    assert!(rel(c.value, input) < 1e-9, "{} vs {input}", c.value);
    assert!(rel(c.limit, input + MAX_RESIDUAL_PCT) < 1e-12, "{c:?}");
    // Known answer: SciPy's butter(4, 3.5/500) + filtfilt of the same 100° profile over the
    // same window leaves 1.3121 % (the profile's corners where the wheel starts, dwells and
    // stops); the 14.9 % docs/model.md quotes is the residual of the SWA *rate*, not of the SWA.
    assert!((input - 1.3121).abs() < 0.01, "r_SWA = {input} %");
    assert!(
        s.note.as_deref().is_some_and(|n| n.contains("BOS")),
        "{s:?}"
    );

    // 0.2 N·m at 20 Hz on the ≈ 2.2 N·m RMS torque adds ≈ 6 % of residual: it fails, and the
    // reason names the input's share of the limit.
    let s = check_case(SWD_SPEC, &swd_follows_input(0.2));
    assert_eq!(s.status, Status::Failed, "{s:?}");
    let c = &s.checks[0];
    assert!(c.value > c.limit && c.value > input + 3.0, "{c:?}");
    let why = s.failure().unwrap();
    assert!(why.contains("the commanded SWA's own 1.32 % + 3"), "{why}");
}

fn swd_run(id: &str, trace: Trace) -> CaseRun {
    CaseRun {
        info: CaseInfo::new(
            id,
            "SWD-L",
            ManoeuvreKind::SineWithDwell,
            80.0,
            1.0,
            Some(5.0),
        ),
        amplitude_deg: Some(SWD_AMPLITUDE_DEG),
        result: Ok(Arc::new(trace)),
    }
}

#[test]
fn a_rippling_stable_swd_run_refuses_e2_to_e4_and_a_spinning_one_does_not() {
    let setup = default_setup().expect("the embedded preset");
    let extract = |runs: Vec<CaseRun>| {
        let smoothness = check_smoothness(&setup.test_plan, &runs);
        extract_nominal(&setup, &runs, &PreEvents::default(), &smoothness)
    };
    let m = extract(vec![
        swd_run("SWD-L-01", swd_trace(false, 0.0)),
        swd_run("SWD-L-02", swd_trace(false, 0.2)),
    ]);
    for id in ["E2", "E3", "E4"] {
        let why = m[id].clone().expect_err("refused").reason;
        assert!(
            why.starts_with("case SWD-L-02: ripple: low-pass residual "),
            "{id}: {why}"
        );
    }
    let m = extract(vec![
        swd_run("SWD-L-01", swd_trace(false, 0.0)),
        swd_run("SWD-L-02", swd_trace(true, 0.2)),
    ]);
    let e3 = m["E3"].clone().expect("E3 from the series").value;
    assert!(e3 > 20.0, "the spinning run is the worst: E3 = {e3} %");
}
