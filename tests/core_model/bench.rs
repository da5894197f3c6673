//! docs/model.md §9.3 steering bench: the rack on a spring (no car), where the series
//! stiffness, the Coulomb hysteresis, the boost and power-law assist equilibria, the natural
//! frequency and the energy balance have closed forms.

use epas_tuner::manoeuvre::inputs::Hold;
use epas_tuner::setup::{BstForm, Setup};
use epas_tuner::sim::Trace;
use epas_tuner::sim::engine::{Feedback, Model, SteerInput, simulate};

use crate::{bench, col, frictionless, last, lossless, sedan};

/// A slow triangle of SWA: 0 → +amp → −amp → +amp at `rate_dps`.
struct Triangle {
    amp_deg: f64,
    rate_dps: f64,
}

impl SteerInput for Triangle {
    fn sample(&mut self, t: f64, _: &Feedback) -> (f64, f64) {
        let q = self.amp_deg / self.rate_dps; // quarter period
        let phase = t % (4.0 * q);
        let (deg, rate) = if phase < q {
            (self.rate_dps * phase, self.rate_dps)
        } else if phase < 3.0 * q {
            (self.amp_deg - self.rate_dps * (phase - q), -self.rate_dps)
        } else {
            (
                -self.amp_deg + self.rate_dps * (phase - 3.0 * q),
                self.rate_dps,
            )
        };
        (deg.to_radians(), rate.to_radians())
    }
    fn finished(&self, t: f64) -> bool {
        t >= self.max_duration_s()
    }
    fn max_duration_s(&self) -> f64 {
        9.0 * self.amp_deg / self.rate_dps
    }
}

fn ols_slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

/// The bench (k_r = 30 kN/m, no assist) steered through the ±20° triangle at 2°/s.
fn slow_triangle(model: &Model) -> Trace {
    let mut input = Triangle {
        amp_deg: 20.0,
        rate_dps: 2.0,
    };
    simulate(model, &bench(30_000.0, false), &mut input).expect("runs")
}

#[test]
fn bench_quasi_static_slope_is_the_series_stiffness() {
    let model = Model::new(&frictionless(sedan()), None).expect("model");
    let trace = slow_triangle(&model);
    let swa: Vec<f64> = col(&trace, "swa_deg")
        .iter()
        .map(|d| d.to_radians())
        .collect();
    let slope = ols_slope(&swa, col(&trace, "swt_nm"));
    // 1/(1/k_tb + 1/(k_r r_p²)) = 2.174 N m/rad for k_r = 30 kN/m.
    assert!((slope - 2.174).abs() < 0.005, "slope {slope:.4} N m/rad");
}

#[test]
fn bench_hysteresis_width_is_twice_coulomb_times_pinion_radius() {
    let mut s = sedan();
    s.steering.friction.static_n = s.steering.friction.coulomb_n; // pure Coulomb level
    let model = Model::new(&s, None).expect("model");
    let trace = slow_triangle(&model);
    // Torque difference between loading and unloading branches at equal rack position x = 0:
    // T = r_p (k_r x ± F_c), so ΔT = 2 F_c r_p = 4.297 N m for 250 N.
    let x = col(&trace, "rack_pos_mm");
    let swt = col(&trace, "swt_nm");
    let t = col(&trace, "t_s");
    let (mut up, mut down) = (Vec::new(), Vec::new());
    for i in 1..x.len() {
        if t[i] < 10.0 || (x[i - 1] < 0.0) == (x[i] < 0.0) {
            continue;
        }
        let f = -x[i - 1] / (x[i] - x[i - 1]);
        let torque = swt[i - 1] + f * (swt[i] - swt[i - 1]);
        if x[i] > x[i - 1] {
            up.push(torque)
        } else {
            down.push(torque)
        }
    }
    assert!(
        !up.is_empty() && !down.is_empty(),
        "crossings up {} down {}",
        up.len(),
        down.len()
    );
    let width =
        up.iter().sum::<f64>() / up.len() as f64 - down.iter().sum::<f64>() / down.len() as f64;
    let expected = 2.0 * 250.0 * model.steering.pinion_radius_m;
    assert!((expected - 4.297).abs() < 1e-3);
    assert!(
        (width - expected).abs() < 0.02 * expected,
        "ΔT {width:.4} vs {expected:.4}"
    );
}

#[test]
fn bench_boost_inversion_matches_model_md_table() {
    // Boost law A·(T − T0)^2, T0 = 0.2: equilibrium T + A(T − T0)² = T_load (pinion).
    let table = [
        (2.0, [1.077, 1.032, 0.655]),
        (5.0, [1.826, 1.729, 0.986]),
        (10.0, [2.671, 2.513, 1.353]),
        (20.0, [3.867, 3.620, 1.870]),
        (60.0, [6.855, 6.388, 3.157]),
    ];
    for (col_idx, a) in [1.2, 1.4, 6.5].into_iter().enumerate() {
        let mut s = frictionless(sedan());
        s.ecu.bst.form = BstForm::Boost;
        for c in &mut s.ecu.bst.curves {
            c.a = a;
            c.b = 2.0;
            c.t0_nm = 0.2;
        }
        s.ecu.active_return.gain = 0.0;
        s.ecu.active_damping.gain = 0.0;
        let model = Model::new(&s, None).expect("model");
        let r_p = model.steering.pinion_radius_m;
        let k_r = 30_000.0;
        for (load, expected) in table {
            // Spring preload via SWA: hold the input where the pinion load reaches `load`.
            // T_load = r_p k_r x; θ = x/r_p + T/k_tb.
            let x = load / (r_p * k_r);
            let theta =
                x / r_p + expected[col_idx] / model.steering.torsion_bar_stiffness_nm_per_rad;
            let mut hold = Hold::new(theta.to_degrees(), 6.0);
            hold.transition_s = 2.0;
            let trace = simulate(&model, &bench(k_r, true), &mut hold).expect("runs");
            let swt = last(&trace, "swt_nm");
            let load_now = r_p * k_r * last(&trace, "rack_pos_mm") * 1e-3;
            // Solve the exact equilibrium at the load actually reached.
            let want = {
                let (mut lo, mut hi) = (0.0, load_now);
                for _ in 0..100 {
                    let mid = 0.5 * (lo + hi);
                    let f = mid + a * (mid - 0.2_f64).max(0.0).powi(2) - load_now;
                    if f > 0.0 { hi = mid } else { lo = mid }
                }
                0.5 * (lo + hi)
            };
            assert!(
                (load_now / load - 1.0).abs() < 0.02,
                "A={a}: load {load_now:.3} vs {load}"
            );
            assert!(
                (swt - want).abs() < 0.005 * want.max(1.0),
                "A={a} load {load}: SWT {swt:.4} vs {want:.4}"
            );
            assert!(
                (want - expected[col_idx]).abs() < 0.02 * expected[col_idx],
                "table value"
            );
        }
    }
}

/// Holds the bench (spring-loaded rack, no friction, no return/damping) at the input angle
/// that the BST equilibrium `r_p·k_r·x = T + r_p·F_assist(T)` puts at SWT `t_nm`, and returns
/// the settled SWT.
fn bench_equilibrium_swt(s: &Setup, t_nm: f64, assist_force_n: f64) -> f64 {
    let model = Model::new(s, None).expect("model");
    let r_p = model.steering.pinion_radius_m;
    let k_r = 30_000.0;
    let x = (t_nm / r_p + assist_force_n) / k_r;
    let theta = x / r_p + t_nm / model.steering.torsion_bar_stiffness_nm_per_rad;
    let mut hold = Hold::new(theta.to_degrees(), 6.0);
    hold.transition_s = 2.0;
    let trace = simulate(&model, &bench(k_r, true), &mut hold).expect("runs");
    last(&trace, "swt_nm")
}

/// The bench settles at SWT `t_nm` (within 0.5 %) where the assist force is `assist_force_n`.
fn assert_settles_at(s: &Setup, t_nm: f64, assist_force_n: f64, what: &str) {
    let swt = bench_equilibrium_swt(s, t_nm, assist_force_n);
    assert!(
        (swt - t_nm).abs() < 0.005 * t_nm,
        "{what}: settled SWT {swt} vs {t_nm}"
    );
}

fn paper_bst(form: BstForm) -> Setup {
    let mut s = frictionless(sedan());
    s.ecu.active_return.gain = 0.0;
    s.ecu.active_damping.gain = 0.0;
    s.ecu.bst.form = form;
    for c in &mut s.ecu.bst.curves {
        c.a = 0.2864;
        c.b = 0.3421;
    }
    s
}

#[test]
fn power_law_bst_is_the_seed_figure_6_assist_force_for_the_torque() {
    // docs/model.md §4.5 (revised): F_assist = (|T|/A)^(1/B): 39 N at 1 N m, 290 N at 2 N m,
    // 950 N at 3 N m, 4.3 kN at 5 N m at the paper's start point.
    let s = paper_bst(BstForm::PowerLaw);
    for (t_nm, approx_n) in [(1.0, 39.0), (2.0, 290.0), (3.0, 950.0), (5.0, 4300.0)] {
        let force = (t_nm / 0.2864_f64).powf(1.0 / 0.3421);
        assert!(
            (force - approx_n).abs() < 0.03 * approx_n,
            "{force} N at {t_nm}"
        );
        assert_settles_at(&s, t_nm, force, &format!("T {t_nm} N m"));
    }
}

#[test]
fn power_law_total_bst_realises_seed_eq5_driver_torque() {
    // The earlier reading, kept as `power_law_total`: T = A·F_total^B, the assist supplies the
    // rest, so there is none until r_p·F_total exceeds T.
    let s = paper_bst(BstForm::PowerLawTotal);
    let r_p = Model::new(&s, None)
        .expect("model")
        .steering
        .pinion_radius_m;
    for total_n in [960.0_f64, 4300.0] {
        let t_nm = 0.2864 * total_n.powf(0.3421);
        let assist_n = total_n - t_nm / r_p;
        assert_settles_at(&s, t_nm, assist_n, &format!("F {total_n} N"));
    }
}

#[test]
fn bench_natural_frequency_is_4_93_hz() {
    let model = Model::new(&lossless(sedan()), None).expect("model");
    let mut hold = Hold::new(5.0, 4.0);
    hold.transition_s = 0.01;
    let trace = simulate(&model, &bench(0.0, false), &mut hold).expect("runs");
    let t = col(&trace, "t_s");
    let swt = col(&trace, "swt_nm");
    // Zero crossings of the torsion-bar torque oscillation after the input has settled.
    let mut crossings = Vec::new();
    for i in 1..t.len() {
        if t[i] > 1.2 && (swt[i - 1] < 0.0) != (swt[i] < 0.0) {
            crossings.push(t[i - 1] + swt[i - 1] / (swt[i - 1] - swt[i]) * (t[i] - t[i - 1]));
        }
    }
    let n = crossings.len();
    assert!(n >= 10, "{n} crossings");
    let f = (n - 1) as f64 / 2.0 / (crossings[n - 1] - crossings[0]);
    let expected = (model.steering.torsion_bar_stiffness_nm_per_rad
        / (model.steering.pinion_radius_m.powi(2) * model.steering.equivalent_mass_kg))
        .sqrt()
        / (2.0 * std::f64::consts::PI);
    assert!((expected - 4.93).abs() < 0.01, "closed form {expected}");
    assert!(
        (f / expected - 1.0).abs() < 0.005,
        "{f:.4} Hz vs {expected:.4}"
    );
}

fn bench_energy(model: &Model, trace: &Trace, k_r: f64) -> Vec<f64> {
    let x: Vec<f64> = col(trace, "rack_pos_mm").iter().map(|v| v * 1e-3).collect();
    let swt = col(trace, "swt_nm");
    let dt = trace.dt_s();
    let k_tb = model.steering.torsion_bar_stiffness_nm_per_rad;
    (1..x.len())
        .map(|i| {
            let v = (x[i] - x[i - 1]) / dt;
            0.5 * model.steering.equivalent_mass_kg * v * v
                + 0.5 * swt[i] * swt[i] / k_tb
                + 0.5 * k_r * x[i] * x[i]
        })
        .collect()
}

#[test]
fn bench_energy_is_conserved_without_losses_and_decays_with_damping() {
    let k_r = 30_000.0;
    let model = Model::new(&lossless(sedan()), None).expect("model");
    let mut hold = Hold::new(10.0, 6.0);
    hold.transition_s = 0.01;
    let trace = simulate(&model, &bench(k_r, false), &mut hold).expect("runs");
    let t = col(&trace, "t_s");
    let e: Vec<f64> = bench_energy(&model, &trace, k_r)
        .into_iter()
        .enumerate()
        .filter(|(i, _)| t[i + 1] > 1.2)
        .map(|(_, e)| e)
        .collect();
    let (lo, hi) = e
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(*v), b.max(*v)));
    let mean = e.iter().sum::<f64>() / e.len() as f64;
    assert!(
        (hi - lo) / mean < 0.05,
        "bounded oscillation of energy: {lo}..{hi}"
    );
    let first = e[..500].iter().sum::<f64>() / 500.0;
    let lastm = e[e.len() - 500..].iter().sum::<f64>() / 500.0;
    assert!(
        (lastm / first - 1.0).abs() < 0.01,
        "no drift: {first} → {lastm}"
    );

    // With damping on, the energy only goes down (sampled once per period to skip the exchange).
    let model = Model::new(&frictionless(sedan()), None).expect("model");
    let trace = simulate(&model, &bench(k_r, false), &mut hold).expect("runs");
    let e = bench_energy(&model, &trace, k_r);
    let period = (1.0 / 4.93 / trace.dt_s()) as usize;
    let start = (1.25 / trace.dt_s()) as usize;
    let samples: Vec<f64> = e[start..]
        .chunks(period)
        .map(|c| c.iter().sum::<f64>() / c.len() as f64)
        .collect();
    assert!(
        samples.windows(2).all(|w| w[1] <= w[0] + 1e-9),
        "monotone decay {samples:?}"
    );
}
