//! Known-answer tests of the metric extraction blocks (docs/metrics.md §7), through the public API.

use epas_tuner::metrics::freq::{F_MAX_HZ, F_REF_HZ};
use epas_tuner::metrics::*;
use std::f64::consts::{PI, SQRT_2};

#[path = "common/chirp.rs"]
mod chirp;
use chirp::sweep_swa_deg;

const FS: f64 = 1000.0;
const DT: f64 = 1.0 / FS;

fn time(n: usize) -> Vec<f64> {
    (0..n).map(|i| i as f64 * DT).collect()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

// ---------------------------------------------------------------- A1, A3, A4: synthetic loop

/// y = k·x + h·sign(ẋ), x = A sin(2π·0.2 t), 6 cycles at 1 kHz.
fn synthetic_loop(k: f64, h: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let (a, f) = (30.0, 0.2);
    let t = time(30_000);
    let x: Vec<f64> = t.iter().map(|t| a * (2.0 * PI * f * t).sin()).collect();
    let y: Vec<f64> = t
        .iter()
        .zip(&x)
        .map(|(t, x)| k * x + h * (2.0 * PI * f * t).cos().signum())
        .collect();
    (t, x, y)
}

#[test]
fn cycle_window_finds_whole_cycles_and_frequency() {
    let (t, x, _) = synthetic_loop(0.1, 0.5);
    let w = cycle_window(&t, &x, 0.2, 1, 4).unwrap();
    // Crossings at 2.5, 5.0, …, 27.5 s (the start at rest sets the trigger, t = 30 s is past the end):
    // dropping one cycle leaves 7.5 … 27.5 s = 4 whole cycles.
    assert_eq!(w.cycles, 4);
    assert!(rel(w.freq_hz, 0.2) < 1e-9, "freq {}", w.freq_hz);
    // The crossing at 7.5 s is on sample 7500: the window starts after it.
    assert_eq!(w.start, 7_501);
    assert_eq!(w.len(), 20_000);
}

/// A weave whose crossings fall on samples (whole-millisecond half periods, as the simulated plan
/// has) must give the same window and the same A3 crossings whatever the sign of the rounding
/// error on those samples: 1e-15 offsets and 1-ulp amplitudes used to move the window start by
/// a sample and add or drop the crossing at its edge, which moved T7 by 3e-5 of its value.
#[test]
fn crossings_on_samples_do_not_depend_on_rounding() {
    let (k, h) = (0.08, 0.6);
    let (t, x, y) = synthetic_loop(k, h);
    let reference = cycle_window(&t, &x, 0.2, 1, 4).unwrap();
    let xw = reference.slice(&x).unwrap();
    let reference_c = branch_crossings(xw, reference.slice(&y).unwrap(), 0.0).unwrap();
    let mut starts = std::collections::BTreeSet::new();
    // The rounding error lives on the samples at the crossings (every 2500th): give each of them
    // ±1e-14 (about what sin(kπ) leaves there), in several sign patterns, with 2-ulp scales of
    // the whole record.
    let on_crossings: Vec<usize> = (1..12).map(|k| k * 2500).collect();
    for pattern in 0u32..8 {
        for scale in [1.0 - 2.0 * f64::EPSILON, 1.0, 1.0 + 2.0 * f64::EPSILON] {
            let mut xp: Vec<f64> = x.iter().map(|v| v * scale).collect();
            for (j, &k) in on_crossings.iter().enumerate() {
                let sign = if (pattern >> (j % 3)) & 1 == 1 {
                    1.0
                } else {
                    -1.0
                };
                xp[k] = sign * 1e-14;
            }
            let w = cycle_window(&t, &xp, 0.2, 1, 4).unwrap();
            starts.insert(w.start);
            assert_eq!(
                (w.start, w.end),
                (reference.start, reference.end),
                "pattern {pattern}, scale {scale}"
            );
            let c = branch_crossings(w.slice(&xp).unwrap(), w.slice(&y).unwrap(), 0.0).unwrap();
            assert_eq!(
                (c.n_rising, c.n_falling),
                (reference_c.n_rising, reference_c.n_falling),
                "pattern {pattern}, scale {scale}"
            );
            assert!((c.width - reference_c.width).abs() < 1e-12);
        }
    }
    assert_eq!(starts.len(), 1);
    // Four whole cycles between two falling crossings (x = A sin ωt at 7.5 s and 27.5 s): 4 rising
    // and 3 falling inside.
    assert_eq!((reference_c.n_rising, reference_c.n_falling), (4, 3));
    // A slice starting or ending on a crossing sample leaves that crossing out whatever its sign.
    let (start, end) = (reference.start, reference.end);
    for sign in [-1.0, 1.0] {
        let mut xs = x[start - 1..end].to_vec();
        xs[0] = sign * 1e-14;
        let c = branch_crossings(&xs, &y[start - 1..end], 0.0).unwrap();
        assert_eq!(
            (c.n_rising, c.n_falling),
            (4, 3),
            "first sample {:e}",
            xs[0]
        );
    }
    for sign in [-1.0, 1.0] {
        let mut xs = xw.to_vec();
        let ys = reference.slice(&y).unwrap();
        let last = xs.len() - 1;
        xs[last] = sign * 1e-15;
        let c = branch_crossings(&xs, ys, 0.0).unwrap();
        assert_eq!(
            (c.n_rising, c.n_falling),
            (4, 3),
            "last sample {:e}",
            xs[last]
        );
    }
}

#[test]
fn loop_half_width_and_slope_are_exact() {
    let (k, h) = (0.08, 0.6);
    let (t, x, y) = synthetic_loop(k, h);
    let w = cycle_window(&t, &x, 0.2, 1, 4).unwrap();
    let (xw, yw) = (w.slice(&x).unwrap(), w.slice(&y).unwrap());

    // A3 at 0: interpolation between two samples of the same branch is exact for y = kx ± h.
    let c = branch_crossings(xw, yw, 0.0).unwrap();
    assert!(rel(c.half_width, h) < 1e-9, "half-width {}", c.half_width);
    assert!(rel(c.width, 2.0 * h) < 1e-9, "y leads x: width {}", c.width);
    assert!(c.midline.abs() < 1e-9);
    assert!(c.n_rising >= 3 && c.n_falling >= 3);

    // Off-centre level: midline = k·x0.
    let c = branch_crossings(xw, yw, 9.0).unwrap();
    assert!(rel(c.midline, k * 9.0) < 1e-9);
    assert!(rel(c.half_width, h) < 1e-9);

    // A4: per-branch OLS of a line with a constant branch offset returns k exactly.
    let g = branch_gradient(xw, yw, 0.0, 3.0).unwrap();
    assert!(rel(g, k) < 1e-9, "slope {g}");
    let s = branch_gradient_symmetric(xw, yw, 15.0, 3.0).unwrap();
    assert!(rel(s.mean, k) < 1e-9);
    assert!(s.asymmetry.abs() < 1e-9);
    assert!(rel(s.loading, k) < 1e-9 && rel(s.unloading, k) < 1e-9);
}

#[test]
fn crossings_at_many_levels_are_the_single_level_crossings() {
    let (k, h) = (0.08, 0.6);
    let (t, x, y) = synthetic_loop(k, h);
    let w = cycle_window(&t, &x, 0.2, 1, 4).unwrap();
    let (xw, yw) = (w.slice(&x).unwrap(), w.slice(&y).unwrap());
    let rule = BranchRule::default();
    let levels: Vec<f64> = (0..21).map(|i| -20.0 + 2.0 * f64::from(i)).collect();
    let many = branch_crossings_levels(xw, yw, &levels, rule).unwrap();
    assert_eq!(many.len(), levels.len());
    for (c, &level) in many.iter().zip(&levels) {
        assert_eq!(*c, branch_crossings_with(xw, yw, level, rule).unwrap());
        assert!(
            rel(c.midline, k * level) < 1e-9 || level == 0.0,
            "at {level}"
        );
    }
    // A level beyond the loop is refused, and that refusal is the one returned, as a loop of
    // single-level calls stopping at its first refusal would.
    let with_outside = [0.0, 40.0, -50.0];
    let refused = branch_crossings_levels(xw, yw, &with_outside, rule).unwrap_err();
    assert_eq!(
        refused,
        branch_crossings_with(xw, yw, 40.0, rule).unwrap_err()
    );
    // Inputs the single-level block refuses are refused here too.
    let short = branch_crossings_levels(&xw[..2], &yw[..2], &levels, rule).unwrap_err();
    assert_eq!(
        short,
        branch_crossings_with(&xw[..2], &yw[..2], 0.0, rule).unwrap_err()
    );
}

// ---------------------------------------------------------------- A2: first harmonic

#[test]
fn first_order_lag_gain_and_delay() {
    let big_t = 0.1;
    for (f, tol) in [(0.2, 1e-9), (1.0, 1e-9), (0.7, 2e-4)] {
        let w = 2.0 * PI * f;
        let gain = 1.0 / (1.0 + (w * big_t).powi(2)).sqrt();
        let phi = (w * big_t).atan();
        let t = time((12.0 / f * FS) as usize);
        // Exact steady-state response of 1/(1+Ts) to sin(ωt).
        let x: Vec<f64> = t.iter().map(|t| (w * t).sin()).collect();
        let y: Vec<f64> = t.iter().map(|t| gain * (w * t - phi).sin()).collect();
        let win = cycle_window(&t, &x, f, 1, 4).unwrap();
        let hm = first_harmonic(
            win.slice(&t).unwrap(),
            win.slice(&x).unwrap(),
            win.slice(&y).unwrap(),
            win.freq_hz,
        )
        .unwrap();
        assert!(
            rel(hm.gain, gain) < tol,
            "f {f}: gain {} vs {gain}",
            hm.gain
        );
        let lag = phi / w;
        assert!(
            (hm.lag_s - lag).abs() < tol * lag.max(1.0),
            "f {f}: lag {} vs {lag}",
            hm.lag_s
        );
    }
}

#[test]
fn pure_delay_phase() {
    let (f, tau) = (1.0, 0.05);
    let t = time(8_000);
    let x: Vec<f64> = t.iter().map(|t| 2.0 * (2.0 * PI * f * t).sin()).collect();
    let y: Vec<f64> = t
        .iter()
        .map(|t| 3.0 * (2.0 * PI * f * (t - tau)).sin() + 0.7)
        .collect();
    let hm = first_harmonic(&t[1000..7000], &x[1000..7000], &y[1000..7000], f).unwrap();
    assert!(
        (hm.phase_deg - (-360.0 * f * tau)).abs() < 1e-9,
        "{}",
        hm.phase_deg
    );
    assert!((hm.lag_s - tau).abs() < 1e-12);
    assert!(rel(hm.gain, 1.5) < 1e-12);
}

// ---------------------------------------------------------------- A6: ETFE on a chirp

struct SecondOrder {
    wn: f64,
    zeta: f64,
    /// Tustin constant, pre-warped at 1 Hz.
    k: f64,
}

impl SecondOrder {
    fn new(fn_hz: f64, zeta: f64) -> Self {
        let w1 = 2.0 * PI;
        Self {
            wn: 2.0 * PI * fn_hz,
            zeta,
            k: w1 / (w1 * DT / 2.0).tan(),
        }
    }

    /// |H| and phase of the discretised system at f: the continuous H at the Tustin-warped
    /// frequency (equal to the continuous H at 1 Hz, within ~1e-6 elsewhere in the band).
    fn h(&self, f: f64) -> (f64, f64) {
        let w = self.k * (PI * f * DT).tan();
        let re = self.wn * self.wn - w * w;
        let im = 2.0 * self.zeta * self.wn * w;
        let g = self.wn * self.wn / (re * re + im * im).sqrt();
        (g, -im.atan2(re).to_degrees())
    }

    fn simulate(&self, x: &[f64]) -> Vec<f64> {
        let (k, wn, z) = (self.k, self.wn, self.zeta);
        let a0 = k * k + 2.0 * z * wn * k + wn * wn;
        let a1 = (2.0 * wn * wn - 2.0 * k * k) / a0;
        let a2 = (k * k - 2.0 * z * wn * k + wn * wn) / a0;
        let b = wn * wn / a0;
        let (mut x1, mut x2, mut y1, mut y2) = (0.0, 0.0, 0.0, 0.0);
        x.iter()
            .map(|&x0| {
                let y0 = b * (x0 + 2.0 * x1 + x2) - a1 * y1 - a2 * y2;
                (x2, x1, y2, y1) = (x1, x0, y1, y0);
                y0
            })
            .collect()
    }
}

/// docs/metrics.md §3.2 sweep: 3 s rest, 90 s log chirp 0.2→4 Hz with 2 s Tukey ramps, 7 s rest.
fn chirp() -> (Vec<f64>, Vec<f64>) {
    let rest = 3.0;
    let t = time(100_000);
    let x = t.iter().map(|&t| sweep_swa_deg(t - rest)).collect();
    (t, x)
}

/// Smallest f above the peak with |H(f)| = |H(f_ref)|/√2, by bisection on the analytic |H|.
fn analytic_bandwidth(sys: &SecondOrder, f_ref: f64) -> f64 {
    let target = sys.h(f_ref).0 / SQRT_2;
    let (mut lo, mut hi) = (f_ref, 20.0);
    // |H| rises to the peak then falls monotonically: start the bracket at the peak.
    let mut f_pk = f_ref;
    let mut g_pk = 0.0;
    for i in 0..20_000 {
        let f = f_ref + i as f64 * 1e-3;
        if sys.h(f).0 > g_pk {
            g_pk = sys.h(f).0;
            f_pk = f;
        }
    }
    lo = lo.max(f_pk);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if sys.h(mid).0 > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn etfe_matches_analytic_second_order() {
    let sys = SecondOrder::new(1.2, 0.35);
    let (t, x) = chirp();
    let y = sys.simulate(&x);
    let grid = default_grid_hz();
    let started = std::time::Instant::now();
    let fr = etfe(&t, &x, &y, &grid).unwrap();
    let elapsed = started.elapsed();
    eprintln!("ETFE on 100 s × 1 kHz, 381 bins: {elapsed:?} (dev profile)");

    let (g1, p1) = sys.h(1.0);
    let g = fr.gain_at(1.0).unwrap();
    let p = fr.phase_at(1.0).unwrap();
    assert!(rel(g, g1) < 0.01, "gain at 1 Hz {g} vs {g1}");
    assert!((p - p1).abs() < 1.0, "phase at 1 Hz {p} vs {p1}");
    let d = fr.delay_at(1.0).unwrap();
    assert!((d - (-p1 / 360.0)).abs() < 1.0 / 360.0);

    // Unwrapped continuously: at 3 Hz the 2nd-order lag is near −162°, not wrapped to +.
    let p3 = fr.phase_at(3.0).unwrap();
    assert!(
        (p3 - sys.h(3.0).1).abs() < 1.0,
        "phase at 3 Hz {p3} vs {}",
        sys.h(3.0).1
    );
    assert!(p3 < -150.0);
    eprintln!(
        "1 Hz: gain err {:.2e} rel, phase err {:.3e} deg",
        rel(g, g1),
        p - p1
    );

    // Without the ±0.03 Hz smoothing the at-rest-bounded ETFE is exact for an LTI system (the
    // smoothing's curvature bias near the resonance is what the 1 % tolerances above allow for).
    let raw = etfe_with(
        &t,
        &x,
        &y,
        &grid,
        EtfeOptions {
            smooth_half_width_hz: 0.0,
            ..EtfeOptions::default()
        },
    )
    .unwrap();
    let (gr, pr) = (raw.gain_at(1.0).unwrap(), raw.phase_at(1.0).unwrap());
    eprintln!(
        "unsmoothed 1 Hz: gain err {:.2e}, phase err {:.2e} deg",
        rel(gr, g1),
        pr - p1
    );
    assert!(rel(gr, g1) < 1e-5 && (pr - p1).abs() < 1e-3);

    let bw = fr.bandwidth(F_REF_HZ, F_MAX_HZ).unwrap();
    let bw_true = analytic_bandwidth(&sys, F_REF_HZ);
    eprintln!("bandwidth {bw:?} vs {bw_true}");
    match bw {
        Bandwidth::Found(f) => assert!(rel(f, bw_true) < 0.01, "bandwidth {f} vs {bw_true}"),
        Bandwidth::Censored(_) => panic!("bandwidth {bw_true} Hz should be found"),
    }

    let res = fr.resonance_ratio(F_REF_HZ, F_MAX_HZ).unwrap();
    let (mut g_pk, mut f_pk) = (0.0, 0.0);
    for i in 0..27_000 {
        let f = F_REF_HZ + i as f64 * 1e-4;
        if sys.h(f).0 > g_pk {
            (g_pk, f_pk) = (sys.h(f).0, f);
        }
    }
    let ratio_true = g_pk / sys.h(F_REF_HZ).0;
    eprintln!("resonance {res:?} vs {ratio_true} at {f_pk}");
    assert!(
        rel(res.ratio, ratio_true) < 0.01,
        "ratio {} vs {ratio_true}",
        res.ratio
    );
    assert!(
        (res.f_peak_hz - f_pk).abs() < 0.03,
        "f_peak {} vs {f_pk}",
        res.f_peak_hz
    );
}

#[test]
fn etfe_bandwidth_censored_for_a_flat_response() {
    let (t, x) = chirp();
    let y: Vec<f64> = x.iter().map(|v| 0.25 * v).collect();
    let fr = etfe(&t, &x, &y, &default_grid_hz()).unwrap();
    assert_eq!(
        fr.bandwidth(F_REF_HZ, F_MAX_HZ).unwrap(),
        Bandwidth::Censored(F_MAX_HZ)
    );
    let r = fr.resonance_ratio(F_REF_HZ, F_MAX_HZ).unwrap();
    assert!((r.ratio - 1.0).abs() < 1e-9);
}

#[test]
fn welch_h1_cross_checks_the_etfe() {
    let sys = SecondOrder::new(1.2, 0.35);
    let (t, x) = chirp();
    let y = sys.simulate(&x);
    let w = welch_h1(&t, &x, &y, WelchOptions::default()).unwrap();
    let b = w.nearest_bin(1.0).unwrap();
    assert!((w.f_hz[b] - 1.0).abs() < 1e-9);
    assert!(w.coherence[b] > 0.9, "coherence {}", w.coherence[b]);
    let h = w.h[b].unwrap();
    let (g1, p1) = sys.h(1.0);
    eprintln!(
        "H1 at 1 Hz: {} ∠{} vs {g1} ∠{p1}, γ² {}",
        h.norm(),
        h.arg().to_degrees(),
        w.coherence[b]
    );
    assert!(rel(h.norm(), g1) < 0.03, "H1 gain {} vs {g1}", h.norm());
    assert!((h.arg().to_degrees() - p1).abs() < 2.0);
}

// ---------------------------------------------------------------- filters

#[test]
fn butterworth_minus_3db_at_cutoff() {
    for order in 1..=8 {
        for fc in [6.0, 10.0, 100.0] {
            let bw = Butterworth::lowpass(order, fc, FS).unwrap();
            let g = bw.response(fc).norm();
            assert!(
                (g - 1.0 / SQRT_2).abs() < 1e-9,
                "order {order} fc {fc}: {g}"
            );
            assert!((bw.response(0.0).norm() - 1.0).abs() < 1e-12);
        }
    }
    // Measured on a filtered sine, after the transient has decayed.
    let bw = Butterworth::lowpass(6, 10.0, FS).unwrap();
    let t = time(10_000);
    let x: Vec<f64> = t.iter().map(|t| (2.0 * PI * 10.0 * t).sin()).collect();
    let y = bw.filter(&x);
    let hm = first_harmonic(&t[5000..], &x[5000..], &y[5000..], 10.0).unwrap();
    assert!((hm.gain - 1.0 / SQRT_2).abs() < 1e-6, "{}", hm.gain);
}

#[test]
fn filtfilt_has_zero_phase() {
    let bw = Butterworth::lowpass(6, 10.0, FS).unwrap();
    let t = time(10_000);
    let x: Vec<f64> = t
        .iter()
        .map(|t| 5.0 + 3.0 * (2.0 * PI * 1.0 * t).sin())
        .collect();
    let y = bw.filtfilt(&x).unwrap();
    let hm = first_harmonic(&t[2000..8000], &x[2000..8000], &y[2000..8000], 1.0).unwrap();
    assert!(hm.phase_deg.abs() < 1e-6, "phase {}", hm.phase_deg);
    let expected = bw.response(1.0).norm_sqr();
    assert!(
        (hm.gain - expected).abs() < 1e-6,
        "gain {} vs |H|² {expected}",
        hm.gain
    );
    // A constant passes unchanged, edges included (steady-state start of each pass).
    let c = bw.filtfilt(&[2.5; 500]).unwrap();
    assert!(c.iter().all(|v| (v - 2.5).abs() < 1e-12));
}

#[test]
fn moving_average_is_centred() {
    let x: Vec<f64> = (0..1000).map(|i| i as f64).collect();
    let m = moving_average_centered(&x, DT, 0.1).unwrap();
    // A line is unchanged away from the ends (the window is symmetric: 101 samples).
    assert!(
        m[100..900]
            .iter()
            .zip(&x[100..900])
            .all(|(a, b)| (a - b).abs() < 1e-9)
    );
}

// ---------------------------------------------------------------- SWD profile

#[test]
fn swd_profile_timing_and_shape() {
    let timing = swd_timing(0.7, 0.5);
    let cos = 3.0 / (4.0 * 0.7) + 0.5 + 1.0 / (4.0 * 0.7);
    assert!((timing.completion_s - cos).abs() < 1e-12);
    assert!((timing.completion_s - 1.928_571_428_6).abs() < 1e-9);
    let a = 120.0;
    for dir in [SteerDirection::Left, SteerDirection::Right] {
        let s = dir.sign();
        let t = time(3000);
        let prof: Vec<(f64, f64)> = t
            .iter()
            .map(|&t| swd_profile(t, a, 0.7, 0.5, dir))
            .collect();
        let swa: Vec<f64> = prof.iter().map(|p| p.0).collect();
        // BOS: |SWA| reaches 5° at asin(5/A)/(2π·0.7) after the start.
        let bos = first_passage(&t, &swa, 0.0, 5.0).unwrap();
        let bos_true = (5.0 / a).asin() / (2.0 * PI * 0.7);
        assert!(
            (bos.t_s - bos_true).abs() < 1e-6,
            "{} vs {bos_true}",
            bos.t_s
        );
        assert!((swd_time_to_level_s(a, 5.0, 0.7).unwrap() - bos_true).abs() < 1e-15);
        assert!(
            s * bos.value_of(&swa).unwrap() > 0.0,
            "first half goes in `dir`"
        );
        // The dwell holds −dir·A for 0.5 s.
        for (&ti, &v) in t.iter().zip(&swa) {
            if ti >= timing.dwell_start_s && ti < timing.dwell_end_s {
                assert_eq!(v, -s * a);
            }
        }
        let (min, max) = swa
            .iter()
            .fold((0.0_f64, 0.0_f64), |(l, h), v| (l.min(*v), h.max(*v)));
        assert!((min + max).abs() < 1e-9 || (max - a).abs() < 1e-6 || (min + a).abs() < 1e-6);
        // Continuous at every boundary; zero after completion; analytic rate = derivative.
        for tb in [
            timing.dwell_start_s,
            timing.dwell_end_s,
            timing.completion_s,
        ] {
            let (l, r) = (
                swd_profile(tb - 1e-9, a, 0.7, 0.5, dir),
                swd_profile(tb + 1e-9, a, 0.7, 0.5, dir),
            );
            assert!((l.0 - r.0).abs() < 1e-5, "jump at {tb}");
        }
        assert_eq!(
            swd_profile(timing.completion_s + 0.1, a, 0.7, 0.5, dir),
            (0.0, 0.0)
        );
        for tau in [0.3, 1.7, 1.9] {
            let fd = (swd_profile(tau + 1e-6, a, 0.7, 0.5, dir).0
                - swd_profile(tau - 1e-6, a, 0.7, 0.5, dir).0)
                / 2e-6;
            assert!(rel(swd_profile(tau, a, 0.7, 0.5, dir).1, fd) < 1e-6);
        }
    }
}

// ---------------------------------------------------------------- FMVSS 126 post-processing

/// Smooth one-sided lobe: raised-cosine rise over [ta, tp] to 1, raised-cosine decay to 0 at tb.
fn lobe(t: f64, ta: f64, tp: f64, tb: f64) -> f64 {
    if t <= ta || t >= tb {
        0.0
    } else if t <= tp {
        0.5 * (1.0 - (PI * (t - ta) / (tp - ta)).cos())
    } else {
        0.5 * (1.0 + (PI * (t - tp) / (tb - tp)).cos())
    }
}

#[test]
fn fmvss_criteria_on_synthetic_traces() {
    let (t0, amp) = (2.0, 100.0);
    let cos_nominal = t0 + swd_timing(0.7, 0.5).completion_s;
    let t = time(8_000);
    for dir in [SteerDirection::Left, SteerDirection::Right] {
        let s = dir.sign();
        // Offsets the zeroing must remove.
        let swa: Vec<f64> = t
            .iter()
            .map(|&ti| swd_profile(ti - t0, amp, 0.7, 0.5, dir).0 + 0.4)
            .collect();
        let (r1, r2) = (20.0, 25.0);
        let (tp2, tb2) = (cos_nominal + 0.1, cos_nominal + 2.1);
        let yaw_true = |ti: f64| {
            s * r1 * lobe(ti, t0, t0 + 0.45, t0 + 1.0) - s * r2 * lobe(ti, t0 + 1.0, tp2, tb2)
        };
        let yaw: Vec<f64> = t.iter().map(|&ti| yaw_true(ti) + 0.3).collect();
        let a_g = 0.8;
        let ay_true = |ti: f64| s * a_g * lobe(ti, t0, t0 + 0.6, t0 + 1.8);
        let ay: Vec<f64> = t.iter().map(|&ti| ay_true(ti) - 0.01).collect();

        let r = fmvss_swd(&t, &swa, &yaw, &ay, dir).unwrap();

        let bos_nominal = t0 + swd_time_to_level_s(amp, 5.0, 0.7).unwrap();
        eprintln!(
            "{dir:?}: BOS {:+.4} s, COS {:+.4} s vs nominal; peak {:.4}; YRR {:.3} / {:.3} %; Y {:.4} m",
            r.t_bos_s - bos_nominal,
            r.t_cos_s - cos_nominal,
            r.peak_yaw_rate_dps,
            r.yrr_1_0_pct,
            r.yrr_1_75_pct,
            r.lateral_displacement_signed_m
        );
        assert!(
            (r.t_bos_s - bos_nominal).abs() < 0.005,
            "BOS {} vs {bos_nominal}",
            r.t_bos_s
        );
        // The 10 Hz zero-phase filter rounds the corner at COS: the filtered SWA crosses zero
        // ~14 ms after the nominal completion.
        assert!(
            (r.t_cos_s - cos_nominal).abs() < 0.02,
            "COS {} vs {cos_nominal}",
            r.t_cos_s
        );
        assert!(
            (r.t_zero_range_s.1 - t0).abs() < 0.05,
            "zeroing ends at {}",
            r.t_zero_range_s.1
        );
        assert!((r.t_zero_range_s.1 - r.t_zero_range_s.0 - 1.0).abs() < 1e-9);
        assert!((r.peak_swa_deg - amp).abs() < 0.5);

        // Second peak: −dir·r2 at tp2 (the 6 Hz filter barely changes a lobe this slow).
        assert!(
            rel(r.peak_yaw_rate_dps, -s * r2) < 0.001,
            "peak {}",
            r.peak_yaw_rate_dps
        );
        let yrr = |dt: f64| 100.0 * yaw_true(r.t_cos_s + dt) / (-s * r2);
        eprintln!("  expected YRR {:.3} / {:.3} %", yrr(1.0), yrr(1.75));
        assert!(
            (r.yrr_1_0_pct - yrr(1.0)).abs() < 0.1,
            "YRR1.0 {} vs {}",
            r.yrr_1_0_pct,
            yrr(1.0)
        );
        assert!(
            (r.yrr_1_75_pct - yrr(1.75)).abs() < 0.1,
            "YRR1.75 {} vs {}",
            r.yrr_1_75_pct,
            yrr(1.75)
        );
        assert!(
            r.yrr_1_0_pct > 30.0 && r.yrr_1_75_pct > 3.0,
            "signed ratios, same sign as the peak"
        );

        // Y(BOS + 1.07) by the Cauchy formula ∫ (t1 − u) a(u) du, Simpson, 1e5 intervals.
        let (ta, tb) = (r.t_bos_s, r.t_bos_s + 1.07);
        let m = 100_000;
        let hstep = (tb - ta) / m as f64;
        let mut acc = 0.0;
        for i in 0..=m {
            let u = ta + i as f64 * hstep;
            let w = if i == 0 || i == m {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            acc += w * (tb - u) * ay_true(u);
        }
        let y_true = acc * hstep / 3.0 * 9.80665;
        eprintln!("  expected Y {:.4} m", s * y_true);
        assert!(
            rel(r.lateral_displacement_signed_m, s * y_true) < 0.001,
            "Y {} vs {}",
            r.lateral_displacement_signed_m,
            s * y_true
        );
        assert!(r.lateral_displacement_signed_m > 0.0);
        assert!(rel(r.lateral_displacement_1_07_m, y_true.abs()) < 0.001);
    }
}

// ---------------------------------------------------------------- refusals (A8)

#[test]
fn refusals_carry_reasons_and_never_panic() {
    // Too few crossings: one cycle only.
    let t = time(5000);
    let x: Vec<f64> = t.iter().map(|t| (2.0 * PI * 0.2 * t).sin()).collect();
    let err = branch_crossings(&x, &x, 0.0).unwrap_err();
    assert!(err.reason.contains("fewer than 3 crossings"), "{err}");
    let err = cycle_window(&t, &x, 0.2, 1, 4).unwrap_err();
    assert!(err.reason.contains("whole cycles"), "{err}");

    // NaN input.
    let mut bad = x.clone();
    bad[1234] = f64::NAN;
    for err in [
        branch_crossings(&bad, &x, 0.0).unwrap_err(),
        branch_gradient(&x, &bad, 0.0, 0.1).unwrap_err(),
        first_harmonic(&t, &bad, &x, 0.2).unwrap_err(),
        etfe(&t, &x, &bad, &default_grid_hz()).unwrap_err(),
        fmvss_swd(&t, &bad, &x, &x, SteerDirection::Left).unwrap_err(),
        Butterworth::lowpass(6, 10.0, FS)
            .unwrap()
            .filtfilt(&bad)
            .unwrap_err(),
    ] {
        assert!(err.reason.contains("non-finite"), "{err}");
    }
    let mut inf_t = t.clone();
    inf_t[10] = f64::INFINITY;
    assert!(first_passage(&inf_t, &x, 0.0, 0.5).is_err());

    // A level not reached.
    let err = first_passage(&t, &x, 0.0, 2.0).unwrap_err();
    assert!(err.reason.contains("level not reached"), "{err}");
    let err = range_gradient(&x, &x, 0.5, 1.5).unwrap_err();
    assert!(err.reason.contains("not reached"), "{err}");
    let err = branch_gradient(&x, &x, 3.0, 0.1).unwrap_err();
    assert!(err.reason.contains("fewer than 4 samples"), "{err}");

    // SWD: a 3° sine-with-dwell never reaches 75 deg/s for 200 ms.
    let t = time(8000);
    let swa: Vec<f64> = t
        .iter()
        .map(|&ti| swd_profile(ti - 2.0, 3.0, 0.7, 0.5, SteerDirection::Left).0)
        .collect();
    let zeros = vec![0.0; t.len()];
    let err = fmvss_swd(&t, &swa, &zeros, &zeros, SteerDirection::Left).unwrap_err();
    assert!(err.reason.contains("75 deg/s"), "{err}");
    // SWD: yaw rate that never reverses → no second peak.
    let swa: Vec<f64> = t
        .iter()
        .map(|&ti| swd_profile(ti - 2.0, 100.0, 0.7, 0.5, SteerDirection::Left).0)
        .collect();
    let err = fmvss_swd(&t, &swa, &zeros, &zeros, SteerDirection::Left).unwrap_err();
    assert!(err.reason.contains("second yaw-rate peak"), "{err}");
    // SWD: the record ends before COS + 1.75 s.
    let yaw: Vec<f64> = t.iter().map(|&ti| -lobe(ti, 3.0, 3.9, 5.9)).collect();
    let n = 5200;
    let err = fmvss_swd(
        &t[..n],
        &swa[..n],
        &yaw[..n],
        &zeros[..n],
        SteerDirection::Left,
    )
    .unwrap_err();
    assert!(err.reason.contains("COS + 1.75"), "{err}");
    // SWD with the wrong initial direction is refused, not misread.
    let err = fmvss_swd(&t, &swa, &yaw, &zeros, SteerDirection::Right).unwrap_err();
    assert!(
        err.reason.contains("against the stated initial direction"),
        "{err}"
    );

    // Unexcited frequency: no first harmonic.
    let t = time(10_000);
    let x: Vec<f64> = t.iter().map(|t| (2.0 * PI * 1.0 * t).sin()).collect();
    let err = first_harmonic(&t, &x, &x, 2.5).unwrap_err();
    assert!(err.reason.contains("no first-harmonic content"), "{err}");
    // Filter design outside Nyquist.
    assert!(Butterworth::lowpass(6, 600.0, FS).is_err());
    // Too short for filtfilt.
    assert!(
        Butterworth::lowpass(6, 10.0, FS)
            .unwrap()
            .filtfilt(&[1.0; 10])
            .is_err()
    );
    // Empty inputs.
    assert!(branch_crossings(&[], &[], 0.0).is_err());
    assert!(ols_slices(&[1.0, 1.0, 1.0], &[1.0, 2.0, 3.0]).is_err());
}
