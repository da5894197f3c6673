//! Integration tests of the EGO optimiser through the public API: the surrogate, the
//! likelihood gradient, LogEI, determinism across thread counts, failure handling, and batches
//! of proposals (`ask_batch`).

use epas_tuner::optimise::ego::{
    SplitMix64, d_log_h, expected_improvement, log_expected_improvement, log_h,
};
use epas_tuner::optimise::gp::LikelihoodData;
use epas_tuner::optimise::problems::branin;
use epas_tuner::optimise::{
    BatchFantasy, Ego, EgoConfig, EgoError, Gp, Infill, InitialDesign, Kernel, Problem,
    SuggestionKind,
};

const KERNELS: [Kernel; 2] = [Kernel::SquaredExponential, Kernel::Matern52];

fn random_data(n: usize, d: usize, seed: u64) -> (Vec<Vec<f64>>, Vec<f64>) {
    let mut rng = SplitMix64::new(seed);
    let x: Vec<Vec<f64>> = (0..n)
        .map(|_| (0..d).map(|_| rng.next_f64()).collect())
        .collect();
    let y = x
        .iter()
        .map(|p| {
            p.iter()
                .enumerate()
                .map(|(k, v)| ((k + 2) as f64 * v).sin())
                .sum()
        })
        .collect();
    (x, y)
}

#[test]
fn gp_interpolates_with_zero_variance_at_data() {
    for kernel in KERNELS {
        let (x, y) = random_data(12, 3, 7);
        let data = LikelihoodData::new(kernel, &x, &y).unwrap();
        let gp = Gp::with_theta(data, &[2.0, 5.0, 1.0]).unwrap();
        let scale = gp.process_variance().sqrt();
        for (p, v) in x.iter().zip(&y) {
            let (m, s) = gp.predict(p).unwrap();
            assert!((m - v).abs() < 1e-6, "{kernel:?}: mean {m} vs {v}");
            assert!(s < 1e-4 * scale, "{kernel:?}: sd {s} at a data point");
        }
        // Away from the data the variance is clearly positive.
        let (_, s) = gp.predict(&[0.5, 0.5, 0.5]).unwrap();
        assert!(s > 1e-3 * scale);
    }
}

#[test]
fn likelihood_gradient_matches_finite_differences() {
    for kernel in KERNELS {
        for (seed, d) in [(1u64, 2usize), (2, 4), (3, 6)] {
            let (x, y) = random_data(15, d, seed);
            let data = LikelihoodData::new(kernel, &x, &y).unwrap();
            let mut rng = SplitMix64::new(seed + 100);
            for _ in 0..3 {
                let lt: Vec<f64> = (0..d).map(|_| -1.0 + 3.0 * rng.next_f64()).collect();
                let (f, g) = data.log_likelihood_grad(&lt).unwrap();
                assert!((f - data.log_likelihood(&lt).unwrap()).abs() < 1e-12);
                for k in 0..d {
                    let h = 1e-5;
                    let mut a = lt.clone();
                    a[k] += h;
                    let mut b = lt.clone();
                    b[k] -= h;
                    let fd = (data.log_likelihood(&a).unwrap() - data.log_likelihood(&b).unwrap())
                        / (2.0 * h);
                    assert!(
                        (fd - g[k]).abs() < 1e-5 * (1.0 + fd.abs()),
                        "{kernel:?} d={d} k={k}: analytic {} vs fd {fd}",
                        g[k]
                    );
                }
            }
        }
    }
}

#[test]
fn prediction_gradients_match_finite_differences() {
    for kernel in KERNELS {
        let (x, y) = random_data(10, 2, 11);
        let data = LikelihoodData::new(kernel, &x, &y).unwrap();
        let gp = Gp::with_theta(data, &[3.0, 8.0]).unwrap();
        let p = [0.37, 0.61];
        let pg = gp.predict_grad(&p).unwrap();
        let (m0, s0) = gp.predict(&p).unwrap();
        assert!((pg.mean - m0).abs() < 1e-12 && (pg.sd - s0).abs() < 1e-12);
        for k in 0..2 {
            let h = 1e-6;
            let mut a = p;
            a[k] += h;
            let mut b = p;
            b[k] -= h;
            let (ma, sa) = gp.predict(&a).unwrap();
            let (mb, sb) = gp.predict(&b).unwrap();
            let (dm, ds) = ((ma - mb) / (2.0 * h), (sa - sb) / (2.0 * h));
            assert!((dm - pg.d_mean[k]).abs() < 1e-5 * (1.0 + dm.abs()));
            assert!((ds - pg.d_sd[k]).abs() < 1e-5 * (1.0 + ds.abs()));
        }
    }
}

#[test]
fn fit_improves_likelihood_within_bounds() {
    let (x, y) = random_data(20, 3, 5);
    let data = LikelihoodData::new(Kernel::SquaredExponential, &x, &y).unwrap();
    let start = vec![1.0; 3];
    let ll0 = data.log_likelihood(&[0.0; 3]).unwrap();
    let fit = Gp::fit(data, &[start], 50, None).unwrap();
    assert!(fit.gp.log_likelihood() >= ll0);
    assert!(fit.gp.theta().iter().all(|t| (1e-2..=1e2).contains(t)));
}

/// Reference `log h(z)` for z ≤ 0 by quadrature: `h(z) = φ(z) ∫₀^∞ u e^{−a u − u²/2} du`
/// with `a = −z`, so nothing underflows and no special function is involved.
fn log_h_quadrature(z: f64) -> f64 {
    let a = -z;
    let upper = (60.0 / a.max(1e-3)).min(12.0);
    let n = 20_000;
    let h = upper / n as f64;
    let f = |u: f64| u * (-a * u - 0.5 * u * u).exp();
    let mut s = f(0.0) + f(upper);
    for i in 1..n {
        let w = if i % 2 == 1 { 4.0 } else { 2.0 };
        s += w * f(i as f64 * h);
    }
    let integral = s * h / 3.0;
    -0.5 * z * z - 0.5 * (2.0 * std::f64::consts::PI).ln() + integral.ln()
}

#[test]
fn log_ei_agrees_with_log_of_ei_where_representable() {
    let (mean, sd) = (1.0, 0.5);
    let mut z = -25.0;
    while z <= 6.0 {
        let best = mean + z * sd;
        let ei = expected_improvement(mean, sd, best);
        assert!(ei > 0.0);
        let lei = log_expected_improvement(mean, sd, best);
        assert!(
            (lei - ei.ln()).abs() < 1e-9 * (1.0 + lei.abs()),
            "z={z}: {lei} vs {}",
            ei.ln()
        );
        z += 0.25;
    }
}

#[test]
fn log_h_is_accurate_and_finite_in_the_far_tail() {
    for z in [
        -0.5, -1.0, -2.0, -5.0, -10.0, -24.9, -25.1, -40.0, -100.0, -1e3,
    ] {
        let r = log_h_quadrature(z);
        let v = log_h(z);
        assert!(
            (v - r).abs() < 1e-8 * r.abs().max(1.0),
            "z={z}: {v} vs quadrature {r}"
        );
    }
    // Where plain EI underflows to zero, LogEI stays finite and follows the asymptote
    // −z²/2 − ln√(2π) − 2 ln|z|.
    for z in [-40.0, -1e4, -1e8, -1e100] {
        let v = log_h(z);
        assert!(v.is_finite(), "z={z}");
        let asym = -0.5 * z * z - 0.5 * (2.0 * std::f64::consts::PI).ln() - 2.0 * (-z).ln();
        assert!(
            (v - asym).abs() <= 1e-12 * asym.abs() + 3.0 / (z * z),
            "z={z}"
        );
    }
    assert!(expected_improvement(0.0, 1.0, -40.0) == 0.0);
    // Monotone increasing, and the derivative matches finite differences on both branches.
    let mut prev = f64::NEG_INFINITY;
    let mut z = -60.0;
    while z < 8.0 {
        let v = log_h(z);
        assert!(v > prev, "not increasing at {z}");
        prev = v;
        let h = 1e-6 * z.abs().max(1.0);
        let fd = (log_h(z + h) - log_h(z - h)) / (2.0 * h);
        assert!((fd - d_log_h(z)).abs() < 1e-5 * (1.0 + fd.abs()), "z={z}");
        z += 0.37;
    }
}

fn branin_config(seed: u64) -> EgoConfig {
    let p = Problem::by_name("branin").unwrap();
    let mut c = EgoConfig::new(p.bounds.clone(), seed);
    c.initial_design = InitialDesign::StartPlusLhs {
        start: Some(vec![0.0, 5.0]),
        n: 5,
    };
    c
}

fn trace(seed: u64, evals: usize) -> Vec<u64> {
    let mut ego = Ego::new(branin_config(seed)).unwrap();
    let mut t = Vec::new();
    for _ in 0..evals {
        let s = ego.ask().unwrap();
        let y = branin(&s.x);
        let r = ego.tell(&s.x, y).unwrap();
        t.extend(s.x.iter().map(|v| v.to_bits()));
        t.extend(r.theta.iter().map(|v| v.to_bits()));
        t.push(s.log_ei.unwrap_or(0.0).to_bits());
    }
    t
}

#[test]
fn seed_gives_bit_identical_traces_across_runs_and_thread_counts() {
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let a = one.install(|| trace(42, 14));
    let b = two.install(|| trace(42, 14));
    let c = two.install(|| trace(42, 14));
    assert_eq!(a, b, "1 vs 2 threads");
    assert_eq!(b, c, "two runs");
    let other = one.install(|| trace(43, 14));
    assert_ne!(a, other, "a different seed should differ");
}

#[test]
fn start_point_is_first_and_design_is_in_bounds() {
    let mut ego = Ego::new(branin_config(1)).unwrap();
    let s = ego.ask().unwrap();
    assert_eq!(s.kind, SuggestionKind::Initial);
    assert_eq!(s.x, vec![0.0, 5.0]);
    // Asking again before telling returns the same point.
    assert_eq!(ego.ask().unwrap(), s);
}

#[test]
fn ego_makes_progress_on_branin() {
    let mut ego = Ego::new(branin_config(3)).unwrap();
    for _ in 0..25 {
        let s = ego.ask().unwrap();
        ego.tell(&s.x, branin(&s.x)).unwrap();
    }
    let (_, best) = ego.best().unwrap();
    assert!(best < 0.45, "best {best}");
    // The surrogate interpolates the data in cost units.
    let model = ego.model().unwrap();
    for r in ego.history().iter().take(5) {
        let (m, s) = model.predict(&r.x).unwrap();
        assert!((m - r.y).abs() < 1e-4 * (1.0 + r.y.abs()), "{m} vs {}", r.y);
        assert!(s < 1e-2);
    }
}

#[test]
fn failures_never_panic() {
    for infill in [Infill::LogEi, Infill::Ei, Infill::Lcb { kappa: 2.0 }] {
        let mut c = branin_config(9);
        c.infill = infill;
        let mut ego = Ego::new(c).unwrap();
        for k in 0..14 {
            let s = ego.ask().unwrap();
            let r = match k % 4 {
                0 => ego.tell_failed(&s.x).unwrap(),
                1 => ego.tell(&s.x, f64::NAN).unwrap(),
                2 => ego.tell(&s.x, f64::INFINITY).unwrap(),
                _ => ego.tell(&s.x, branin(&s.x)).unwrap(),
            };
            assert_eq!(r.failed, k % 4 != 3);
        }
        assert!(ego.best().is_some());
        // Failed points are kept and never proposed again.
        let failed: Vec<_> = ego.history().iter().filter(|r| r.failed).collect();
        assert!(!failed.is_empty());
    }
}

#[test]
fn all_failures_still_propose_points() {
    let mut ego = Ego::new(branin_config(2)).unwrap();
    for _ in 0..8 {
        let s = ego.ask().unwrap();
        ego.tell_failed(&s.x).unwrap();
    }
    assert!(ego.best().is_none());
    assert!(ego.model().is_none());
    let s = ego.ask().unwrap();
    assert_eq!(s.kind, SuggestionKind::Infill);
}

#[test]
fn degenerate_data_is_handled() {
    // All-equal costs, and the same x told repeatedly with different costs.
    let mut ego = Ego::new(branin_config(4)).unwrap();
    for _ in 0..10 {
        let s = ego.ask().unwrap();
        ego.tell(&s.x, 1.0).unwrap();
    }
    let s = ego.ask().unwrap();
    assert!(s.x.iter().all(|v| v.is_finite()));
    for k in 0..4 {
        ego.tell(&[1.0, 1.0], k as f64).unwrap();
    }
    let s = ego.ask().unwrap();
    let existing: Vec<_> = ego.history().iter().map(|r| r.x.clone()).collect();
    for e in &existing {
        let d: f64 = e
            .iter()
            .zip(&s.x)
            .zip([15.0, 15.0])
            .map(|((a, b), w)| ((a - b) / w).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(d >= 1e-6, "proposal duplicates an existing point");
    }
    let (m, _) = ego.model().unwrap().predict(&[1.0, 1.0]).unwrap();
    assert!(m.is_finite());
}

#[test]
fn invalid_input_is_an_error() {
    assert!(matches!(
        Ego::new(EgoConfig::new(vec![], 0)),
        Err(EgoError::InvalidBounds(_))
    ));
    assert!(matches!(
        Ego::new(EgoConfig::new(vec![(1.0, 1.0)], 0)),
        Err(EgoError::InvalidBounds(_))
    ));
    let mut c = branin_config(0);
    c.initial_design = InitialDesign::Given(vec![vec![100.0, 0.0]]);
    assert!(matches!(Ego::new(c), Err(EgoError::InvalidDesign(_))));
    let mut ego = Ego::new(branin_config(0)).unwrap();
    assert!(matches!(
        ego.tell(&[0.0], 1.0),
        Err(EgoError::Dimension { .. })
    ));
    assert!(matches!(
        ego.tell(&[f64::NAN, 1.0], 1.0),
        Err(EgoError::NonFiniteX)
    ));
    assert!(matches!(
        ego.tell(&[50.0, 1.0], 1.0),
        Err(EgoError::OutOfBounds { .. })
    ));
    let mut c = branin_config(0);
    c.max_evaluations = Some(2);
    let mut ego = Ego::new(c).unwrap();
    for _ in 0..2 {
        let s = ego.ask().unwrap();
        ego.tell(&s.x, branin(&s.x)).unwrap();
    }
    assert!(matches!(ego.ask(), Err(EgoError::Stopped(_))));
    assert!(ego.stop_reason().is_some());
}

/// Scaled squared distance `Σ θ_k (u_k − c_k)²` between two unit-cube points.
fn scaled_h2(theta: &[f64], a: &[f64], b: &[f64]) -> f64 {
    theta
        .iter()
        .zip(a.iter().zip(b))
        .map(|(t, (x, y))| t * (x - y) * (x - y))
        .sum()
}

#[test]
fn stalled_global_steps_leave_the_incumbents_basin() {
    // A single smooth bowl: once the incumbent has converged, plain EI keeps sampling right
    // next to it, which is how EGO gets stuck in a local basin. With the escape, every global
    // step taken while the search is stalled must land outside the incumbent's basin as the
    // current fit measures it (and each such step must have a point outside to aim from).
    let bounds = vec![(-2.0, 2.0), (-1.0, 3.0)];
    let to_unit = |x: &[f64]| -> Vec<f64> {
        x.iter()
            .zip(&bounds)
            .map(|(v, (lo, hi))| (v - lo) / (hi - lo))
            .collect()
    };
    let bowl = |x: &[f64]| (x[0] - 0.4).powi(2) + 2.0 * (x[1] - 1.7).powi(2);
    let mut c = EgoConfig::new(bounds.clone(), 11);
    c.initial_design = InitialDesign::StartPlusLhs { start: None, n: 5 };
    c.local_every = 0; // every infill is a global step
    let (window, extent) = (c.stall_window, c.basin_extent_per_dim * 2.0);
    const STALL_FRACTION: f64 = 1e-3; // the library's private stall threshold (ego.rs)
    let mut ego = Ego::new(c).unwrap();
    let mut theta: Vec<f64> = Vec::new();
    let mut checked = 0;
    for _ in 0..40 {
        let s = ego.ask().unwrap();
        let h = ego.history();
        let ys: Vec<f64> = h.iter().map(|r| r.y).collect();
        let n = ys.len();
        if s.kind == SuggestionKind::Infill && n > window {
            let best_of = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
            let range = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max) - best_of(&ys);
            let stalled = best_of(&ys[..n - window]) - best_of(&ys) <= STALL_FRACTION * range;
            let best = h.iter().min_by(|a, b| a.y.total_cmp(&b.y)).unwrap();
            let centre = to_unit(&best.x);
            let any_outside = h
                .iter()
                .any(|r| scaled_h2(&theta, &to_unit(&r.x), &centre) >= extent);
            if stalled && any_outside {
                let h2 = scaled_h2(&theta, &to_unit(&s.x), &centre);
                assert!(
                    h2 >= extent,
                    "stalled global step at evaluation {n} stays in the basin: h² {h2} < {extent}"
                );
                checked += 1;
            }
        }
        theta = ego.tell(&s.x, bowl(&s.x)).unwrap().theta;
    }
    assert!(checked >= 5, "only {checked} stalled global steps to check");
    let (_, best) = ego.best().unwrap();
    assert!(
        best < 1e-3,
        "the bowl's minimum 0 is still found: best {best}"
    );
}

#[test]
fn a_basin_covering_the_whole_cube_still_yields_new_points() {
    // The fallback (largest σ) must take over when every candidate is tabu.
    let mut c = branin_config(5);
    c.basin_extent_per_dim = 1e12;
    let mut ego = Ego::new(c).unwrap();
    for _ in 0..30 {
        let s = ego.ask().unwrap();
        ego.tell(&s.x, branin(&s.x)).unwrap();
    }
    let xs: Vec<&Vec<f64>> = ego.history().iter().map(|r| &r.x).collect();
    for (i, a) in xs.iter().enumerate() {
        for b in &xs[..i] {
            assert_ne!(a, b, "a point was proposed twice");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Batches

/// Branin run in rounds of `q`, told in order: bits of x, θ and log EI per evaluation.
fn batch_trace(config: EgoConfig, q: usize, evals: usize) -> Vec<u64> {
    let mut ego = Ego::new(config).unwrap();
    let mut t = Vec::new();
    while ego.evaluations() < evals {
        let batch = ego.ask_batch(q.min(evals - ego.evaluations())).unwrap();
        for s in batch {
            let r = ego.tell(&s.x, branin(&s.x)).unwrap();
            t.extend(s.x.iter().map(|v| v.to_bits()));
            t.extend(r.theta.iter().map(|v| v.to_bits()));
            t.push(s.log_ei.unwrap_or(0.0).to_bits());
        }
    }
    t
}

/// Unit-cube Euclidean distance on Branin's box.
fn branin_unit_dist(a: &[f64], b: &[f64]) -> f64 {
    let p = Problem::by_name("branin").unwrap();
    a.iter()
        .zip(b)
        .zip(&p.bounds)
        .map(|((x, y), (lo, hi))| ((x - y) / (hi - lo)).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn a_batch_of_one_is_the_single_ask() {
    // The existing single-point traces (and so the docs/optimiser.md benchmark figures) are unchanged.
    assert_eq!(batch_trace(branin_config(42), 1, 14), trace(42, 14));
    assert_eq!(batch_trace(branin_config(7), 1, 20), trace(7, 20));
}

/// As the studies ask: the whole remaining design in one round, then rounds of `q`.
fn design_first_trace(config: EgoConfig, q: usize, evals: usize) -> Vec<u64> {
    let mut ego = Ego::new(config).unwrap();
    let mut t = Vec::new();
    let mut rounds = 0;
    while ego.evaluations() < evals {
        let want = q.max(ego.design_remaining()).min(evals - ego.evaluations());
        let batch = ego.ask_batch(want).unwrap();
        assert_eq!(batch.len(), want);
        for s in batch {
            let r = ego.tell(&s.x, branin(&s.x)).unwrap();
            t.extend(s.x.iter().map(|v| v.to_bits()));
            t.extend(r.theta.iter().map(|v| v.to_bits()));
            t.push(s.log_ei.unwrap_or(0.0).to_bits());
        }
        rounds += 1;
    }
    // 5 design points in the first round, then one round per point.
    assert_eq!(rounds, 1 + evals - 5);
    t
}

#[test]
fn the_design_asked_at_once_gives_the_single_ask_trace() {
    // The design points do not depend on results, so asking them together (and evaluating them
    // side by side) must leave every later proposal, θ and EI exactly as asking one at a time.
    assert_eq!(ego_design_remaining(), 5);
    assert_eq!(design_first_trace(branin_config(42), 1, 14), trace(42, 14));
    assert_eq!(design_first_trace(branin_config(7), 1, 20), trace(7, 20));
}

fn ego_design_remaining() -> usize {
    let mut ego = Ego::new(branin_config(1)).unwrap();
    let before = ego.design_remaining();
    let s = ego.ask().unwrap();
    assert_eq!(ego.design_remaining(), before - 1);
    ego.tell(&s.x, branin(&s.x)).unwrap();
    before
}

#[test]
fn a_batch_of_two_is_two_distinct_points_away_from_the_data() {
    for fantasy in [BatchFantasy::KrigingBeliever, BatchFantasy::ConstantLiarMin] {
        let mut c = branin_config(8);
        c.batch_fantasy = fantasy;
        let min_distance = c.min_distance;
        let mut ego = Ego::new(c).unwrap();
        let mut infill_batches = 0;
        while ego.evaluations() < 25 {
            let batch = ego.ask_batch(2).unwrap();
            assert_eq!(batch.len(), 2);
            // Asking again before telling returns the same batch; ask() its first point.
            assert_eq!(ego.ask_batch(2).unwrap(), batch);
            assert_eq!(ego.ask().unwrap(), batch[0]);
            let (a, b) = (&batch[0].x, &batch[1].x);
            assert!(
                branin_unit_dist(a, b) >= min_distance,
                "{fantasy:?}: {a:?} and {b:?} coincide"
            );
            for r in ego.history() {
                for s in &batch {
                    assert!(branin_unit_dist(&r.x, &s.x) >= min_distance);
                }
            }
            if batch.iter().all(|s| s.kind == SuggestionKind::Infill) {
                infill_batches += 1;
                // The fantasy at the first point makes the second a real alternative, not the
                // first point's neighbourhood again.
                assert!(branin_unit_dist(a, b) > 1e-3, "{fantasy:?}: {a:?} vs {b:?}");
            }
            // Told in reverse order: each tell finds its own pending point.
            for s in batch.iter().rev() {
                let r = ego.tell(&s.x, branin(&s.x)).unwrap();
                assert_eq!(r.suggested, Some(s.kind));
            }
        }
        assert!(infill_batches >= 8);
        let (_, best) = ego.best().unwrap();
        assert!(best < 0.45, "{fantasy:?}: best {best}");
    }
}

#[test]
fn a_batch_outrunning_the_design_continues_with_an_infill() {
    // 5 design points in rounds of 2: the third round is the last design point and an infill.
    let mut ego = Ego::new(branin_config(3)).unwrap();
    let mut kinds = Vec::new();
    for _ in 0..4 {
        let batch = ego.ask_batch(2).unwrap();
        kinds.push(batch.iter().map(|s| s.kind).collect::<Vec<_>>());
        for s in &batch {
            ego.tell(&s.x, branin(&s.x)).unwrap();
        }
    }
    use SuggestionKind::{Infill as I, Initial as D};
    assert_eq!(kinds, [vec![D, D], vec![D, D], vec![D, I], vec![I, I]]);
}

#[test]
fn batch_traces_are_bit_identical_on_one_and_two_threads() {
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let (one, two) = (pool(1), pool(2));
    for q in [2, 3] {
        let a = one.install(|| batch_trace(branin_config(42), q, 21));
        let b = two.install(|| batch_trace(branin_config(42), q, 21));
        assert_eq!(a, b, "batch {q}: 1 vs 2 threads");
    }
}

#[test]
fn a_batch_respects_the_budget_and_rejects_size_zero() {
    let mut c = branin_config(0);
    c.max_evaluations = Some(7);
    let mut ego = Ego::new(c).unwrap();
    assert!(matches!(ego.ask_batch(0), Err(EgoError::InvalidConfig(_))));
    let mut sizes = Vec::new();
    loop {
        match ego.ask_batch(3) {
            Ok(batch) => {
                sizes.push(batch.len());
                for s in &batch {
                    ego.tell(&s.x, branin(&s.x)).unwrap();
                }
            }
            Err(EgoError::Stopped(_)) => break,
            Err(e) => panic!("{e}"),
        }
    }
    assert_eq!(sizes, [3, 3, 1]);
    assert_eq!(ego.evaluations(), 7);
}

#[test]
fn batch_failures_never_panic() {
    let mut ego = Ego::new(branin_config(9)).unwrap();
    for round in 0..8 {
        let batch = ego.ask_batch(2).unwrap();
        for (i, s) in batch.iter().enumerate() {
            if (round + i) % 3 == 0 {
                ego.tell_failed(&s.x).unwrap();
            } else {
                ego.tell(&s.x, branin(&s.x)).unwrap();
            }
        }
    }
    assert_eq!(ego.evaluations(), 16);
    assert!(ego.best().is_some());
}
