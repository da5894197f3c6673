//! Reference checks of the simulation core (docs/model.md §9): closed-form bicycle results in linear
//! mode, the steering bench, assist-loop stability, symmetry, convergence and determinism.

use epas_tuner::manoeuvre::inputs::{Hold, Weave};
use epas_tuner::model::ecu::{EcuInputs, EcuOutput};
use epas_tuner::setup::{BstForm, Setup, SteeringModel, TyreForceModel};
use epas_tuner::sim::Trace;
use epas_tuner::sim::engine::{Feedback, Model, RackLoad, RunSpec, SimError, SteerInput, simulate};

fn sedan() -> Setup {
    epas_tuner::setup::load::default_setup().expect("embedded preset is valid")
}

fn col<'a>(trace: &'a Trace, name: &str) -> &'a [f64] {
    trace.get(name).unwrap_or_else(|| panic!("channel {name}"))
}

fn last(trace: &Trace, name: &str) -> f64 {
    *col(trace, name).last().expect("samples")
}

// ---------------------------------------------------------------------------------------------
// docs/model.md §9.2 linear single-track references

struct Bicycle {
    m: f64,
    iz: f64,
    a: f64,
    b: f64,
    cf: f64,
    cr: f64,
}

impl Bicycle {
    fn l(&self) -> f64 {
        self.a + self.b
    }
    fn understeer(&self) -> f64 {
        self.m / self.l() * (self.b / self.cf - self.a / self.cr)
    }
    fn yaw_gain(&self, v: f64) -> f64 {
        v / (self.l() + self.understeer() * v * v)
    }
    fn wn_zeta(&self, v: f64) -> (f64, f64) {
        let (m, iz, a, b, cf, cr, l) =
            (self.m, self.iz, self.a, self.b, self.cf, self.cr, self.l());
        let wn2 = (cf * cr * l * l + m * v * v * (b * cr - a * cf)) / (m * iz * v * v);
        let two_zw = (m * (a * a * cf + b * b * cr) + iz * (cf + cr)) / (m * iz * v);
        let wn = wn2.sqrt();
        (wn, two_zw / (2.0 * wn))
    }
}

fn linear_setup(compliance: bool) -> Setup {
    let mut s = sedan();
    s.options.tyre_model = TyreForceModel::Linear;
    s.options.load_transfer = false;
    s.options.relaxation = false;
    s.options.steering_model = SteeringModel::Rigid;
    s.options.compliance_steer = compliance;
    s
}

fn bicycle_of(model: &Model, compliance: bool) -> Bicycle {
    let k = model.static_cornering_stiffness();
    let v = &model.vehicle;
    let (mut cf, mut cr) = (2.0 * k[0].abs(), 2.0 * k[2].abs());
    if compliance {
        cf /= 1.0 + k[0].abs() * v.compliance_front_rad_per_n;
        cr /= 1.0 - k[2].abs() * v.compliance_rear_rad_per_n;
    }
    Bicycle {
        m: v.mass_kg,
        iz: v.yaw_inertia_kgm2,
        a: v.a_m,
        b: v.b_m,
        cf,
        cr,
    }
}

/// Fits r[k] = −a1 r[k−1] − a2 r[k−2] + c on the free response after the input has settled
/// (exact for an LTI system under constant input) and returns the continuous ωn and ζ.
fn fit_second_order(t: &[f64], r: &[f64], from_s: f64, to_s: f64, spacing: usize) -> (f64, f64) {
    let idx: Vec<usize> = (0..t.len())
        .filter(|&i| t[i] >= from_s && t[i] <= to_s)
        .step_by(spacing)
        .collect();
    let dt = t[idx[1]] - t[idx[0]];
    // Normal equations for [a1, a2, c].
    let mut ata = [[0.0; 3]; 3];
    let mut atb = [0.0; 3];
    for w in idx.windows(3) {
        let row = [-r[w[1]], -r[w[0]], 1.0];
        for i in 0..3 {
            for j in 0..3 {
                ata[i][j] += row[i] * row[j];
            }
            atb[i] += row[i] * r[w[2]];
        }
    }
    let m = nalgebra::Matrix3::from_fn(|i, j| ata[i][j]);
    let sol = m
        .lu()
        .solve(&nalgebra::Vector3::from(atb))
        .expect("well-posed fit");
    let (a1, a2) = (sol[0], sol[1]);
    // Poles of z² + a1 z + a2: complex pair or two real poles.
    let disc = a1 * a1 - 4.0 * a2;
    if disc < 0.0 {
        let re = -a1 / 2.0;
        let im = (-disc).sqrt() / 2.0;
        let z_abs = (re * re + im * im).sqrt();
        let s_re = z_abs.ln() / dt;
        let s_im = im.atan2(re) / dt;
        let wn = (s_re * s_re + s_im * s_im).sqrt();
        (wn, -s_re / wn)
    } else {
        let z1 = (-a1 + disc.sqrt()) / 2.0;
        let z2 = (-a1 - disc.sqrt()) / 2.0;
        let (s1, s2) = (z1.ln() / dt, z2.ln() / dt);
        let wn = (s1 * s2).sqrt();
        (wn, -(s1 + s2) / (2.0 * wn))
    }
}

fn check_linear_mode(compliance: bool) {
    let setup = linear_setup(compliance);
    let model = Model::new(&setup, None).expect("model");
    let bike = bicycle_of(&model, compliance);
    let ratio = model.steering.overall_ratio;
    for speed_kph in [80.0, 100.0] {
        let v = speed_kph / 3.6;
        let swa_deg = 2.0;
        let trace = simulate(
            &model,
            &RunSpec::at_speed(speed_kph),
            &mut Hold::new(swa_deg, 8.0),
        )
        .expect("runs");
        let delta = swa_deg.to_radians() / ratio;
        let gain = last(&trace, "yaw_rate_dps").to_radians() / delta;
        let expected = bike.yaw_gain(v);
        assert!(
            (gain / expected - 1.0).abs() < 0.01,
            "{speed_kph} km/h: r/δ {gain:.4} vs {expected:.4}"
        );

        let t = col(&trace, "t_s");
        let r = col(&trace, "yaw_rate_dps");
        let (wn, zeta) = fit_second_order(t, r, 1.3, 4.0, 10);
        let (wn_ref, zeta_ref) = bike.wn_zeta(v);
        assert!(
            (wn / wn_ref - 1.0).abs() < 0.01,
            "{speed_kph} km/h: ωn {wn:.4} vs {wn_ref:.4}"
        );
        assert!(
            (zeta / zeta_ref - 1.0).abs() < 0.01,
            "{speed_kph} km/h: ζ {zeta:.4} vs {zeta_ref:.4}"
        );
    }
}

#[test]
fn linear_mode_matches_the_bicycle_model_tyres_only() {
    check_linear_mode(false);
}

#[test]
fn linear_mode_matches_the_bicycle_model_with_compliance_steer() {
    check_linear_mode(true);
}

#[test]
fn default_car_static_stiffness_matches_model_md() {
    let model = Model::new(&sedan(), None).expect("model");
    let k = model.static_cornering_stiffness();
    // docs/model.md §9.2: C_f = 175 507, C_r = 141 775 N/rad per axle.
    assert!(
        (2.0 * k[0].abs() / 175_507.0 - 1.0).abs() < 2e-3,
        "C_f = {}",
        2.0 * k[0].abs()
    );
    assert!(
        (2.0 * k[2].abs() / 141_775.0 - 1.0).abs() < 2e-3,
        "C_r = {}",
        2.0 * k[2].abs()
    );
}

// ---------------------------------------------------------------------------------------------
// docs/model.md §9.3 steering bench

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

fn bench(stiffness_n_per_m: f64, assist: bool) -> RunSpec {
    RunSpec {
        rack_load: RackLoad::Spring { stiffness_n_per_m },
        assist,
        ..RunSpec::at_speed(100.0)
    }
}

fn frictionless(mut s: Setup) -> Setup {
    let f = &mut s.steering.friction;
    f.coulomb_n = 0.0;
    f.static_n = 0.0;
    f.viscous_ns_per_m = 0.0;
    s
}

fn ols_slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

#[test]
fn bench_quasi_static_slope_is_the_series_stiffness() {
    let model = Model::new(&frictionless(sedan()), None).expect("model");
    let trace = simulate(
        &model,
        &bench(30_000.0, false),
        &mut Triangle {
            amp_deg: 20.0,
            rate_dps: 2.0,
        },
    )
    .expect("runs");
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
    let trace = simulate(
        &model,
        &bench(30_000.0, false),
        &mut Triangle {
            amp_deg: 20.0,
            rate_dps: 2.0,
        },
    )
    .expect("runs");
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
        let swt = bench_equilibrium_swt(&s, t_nm, force);
        assert!(
            (swt - t_nm).abs() < 0.005 * t_nm,
            "T {t_nm} N m: settled SWT {swt}"
        );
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
        let swt = bench_equilibrium_swt(&s, t_nm, assist_n);
        assert!(
            (swt - t_nm).abs() < 0.005 * t_nm,
            "F {total_n} N: SWT {swt} vs {t_nm}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Friction and inertia compensation (docs/model.md §4.5 item 5)

/// Ticks a fresh ECU of `s` at 100 km/h for `n` ms with the steering-wheel estimate
/// θ_s(t) = θ_p(t) (no twist change) and a constant torsion-bar torque; returns the last output.
fn tick_ecu(s: &Setup, torque_nm: f64, n: usize, pinion_rad: impl Fn(f64) -> f64) -> EcuOutput {
    let model = Model::new(s, None).expect("model");
    let mut ecu = model.ecu();
    let mut out = EcuOutput::default();
    for k in 0..n {
        let t = k as f64 * 1e-3;
        out = ecu.tick(&EcuInputs {
            torque_nm,
            pinion_angle_rad: pinion_rad(t),
            pinion_rate_rad_s: 0.0,
            speed_mps: 100.0 / 3.6,
        });
    }
    out
}

#[test]
fn friction_compensation_has_the_sign_of_the_steering_rate_and_its_documented_magnitude() {
    let s = sedan();
    let fc = &s.ecu.friction_compensation;
    let t0 = epas_tuner::model::util::interp_clamped(
        &fc.speeds_kph.iter().map(|v| v / 3.6).collect::<Vec<_>>(),
        &fc.torque_nm,
        100.0 / 3.6,
    );
    assert!(t0 > 0.0, "the default car compensates friction at 100 km/h");
    let rate = 0.25; // rad/s, a 14 deg/s ramp
    let expect = t0 * (rate / fc.rate_scale_rad_s).tanh();
    let left = tick_ecu(&s, 0.0, 500, |t| rate * t);
    let right = tick_ecu(&s, 0.0, 500, |t| -rate * t);
    assert!(
        (left.friction_comp_nm - expect).abs() < 1e-6 * expect,
        "{} vs {expect}",
        left.friction_comp_nm
    );
    assert_eq!(right.friction_comp_nm, -left.friction_comp_nm);
    // Held still it is exactly zero: nothing is pushed that the driver does not steer.
    let held = tick_ecu(&s, 1.0, 500, |_| 0.1);
    assert_eq!(held.friction_comp_nm, 0.0);
}

#[test]
fn friction_compensation_fades_with_hands_on_torque_and_scales_with_the_bst_factor() {
    let mut s = sedan();
    let rate = 0.25;
    let free = tick_ecu(&s, 0.0, 500, |t| rate * t).friction_comp_nm;
    let fade = s.ecu.friction_compensation.fade_torque_nm;
    let at_fade = tick_ecu(&s, fade, 500, |t| rate * t).friction_comp_nm;
    assert!(
        (at_fade - 0.5 * free).abs() < 1e-9,
        "{at_fade} vs half of {free}"
    );
    // The compensation belongs to the assist path: BST x 0 turns it off, BST x 2 doubles it
    // up to its output limit.
    s.ecu.bst.gain = 0.0;
    assert_eq!(tick_ecu(&s, 0.0, 500, |t| rate * t).friction_comp_nm, 0.0);
    s.ecu.bst.gain = 2.0;
    let doubled = tick_ecu(&s, 0.0, 500, |t| rate * t).friction_comp_nm;
    let tanh = (rate / s.ecu.friction_compensation.rate_scale_rad_s).tanh();
    let limit = s.ecu.friction_compensation.max_torque_nm;
    let expect = (2.0 * free / tanh).min(limit) * tanh;
    assert!((doubled - expect).abs() < 1e-9, "{doubled} vs {expect}");
    s.ecu.friction_compensation.gain = 10.0;
    let capped = tick_ecu(&s, 0.0, 500, |t| rate * t).friction_comp_nm;
    assert!(
        (capped - limit * tanh).abs() < 1e-9,
        "{capped} vs limit {limit}"
    );
}

#[test]
fn inertia_compensation_is_the_inertia_times_the_steering_acceleration() {
    let s = sedan();
    let ic = &s.ecu.inertia_compensation;
    let j = epas_tuner::model::util::interp_clamped(
        &ic.speeds_kph.iter().map(|v| v / 3.6).collect::<Vec<_>>(),
        &ic.inertia_kgm2,
        100.0 / 3.6,
    );
    let alpha = 3.0; // rad/s²
    let out = tick_ecu(&s, 0.0, 1500, |t| 0.5 * alpha * t * t);
    assert!(
        (out.inertia_comp_nm - j * alpha).abs() < 1e-3 * j * alpha,
        "{} vs {}",
        out.inertia_comp_nm,
        j * alpha
    );
    let reversed = tick_ecu(&s, 0.0, 1500, |t| -0.5 * alpha * t * t);
    assert!((reversed.inertia_comp_nm + out.inertia_comp_nm).abs() < 1e-12);
}

#[test]
fn compensation_cannot_limit_cycle_at_zero_rack_friction() {
    // With no friction to compensate, twice the default compensation on a held and on a
    // weaving wheel must settle: the compensations follow the driver's steering, not the rack.
    let mut s = frictionless(sedan());
    s.ecu.friction_compensation.gain = 2.0;
    s.ecu.inertia_compensation.gain = 2.0;
    let model = Model::new(&s, None).expect("model");
    let trace =
        simulate(&model, &RunSpec::at_speed(100.0), &mut Hold::new(20.0, 6.0)).expect("stable");
    let swt = col(&trace, "swt_nm");
    let tail = &swt[swt.len() - 1000..];
    let (lo, hi) = tail
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(*v), b.max(*v)));
    assert!(
        hi - lo < 0.01,
        "held: SWT spread {:.4} N m in the last second",
        hi - lo
    );

    let trace = simulate(&model, &RunSpec::at_speed(100.0), &mut weave(10.0)).expect("runs");
    let t = col(&trace, "t_s");
    let swt = col(&trace, "swt_nm");
    let start = t.iter().position(|&x| x >= 6.0).expect("long enough");
    let end = t.iter().position(|&x| x >= 21.0).unwrap_or(t.len());
    let per_cycle =
        epas_tuner::metrics::smoothness::extrema_per_cycle(&t[start..end], &swt[start..end], 0.2)
            .expect("checkable")
            .per_cycle;
    assert!(
        per_cycle <= 2.5,
        "weave at zero friction: {per_cycle} extrema per cycle"
    );
}

#[test]
fn bench_natural_frequency_is_4_93_hz() {
    let mut s = frictionless(sedan());
    s.steering.rack_damping_ns_per_m = 0.0;
    s.steering.motor_damping_nms_per_rad = 0.0;
    s.steering.torsion_bar_damping_nms_per_rad = 0.0;
    let model = Model::new(&s, None).expect("model");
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
    let mut s = frictionless(sedan());
    s.steering.rack_damping_ns_per_m = 0.0;
    s.steering.motor_damping_nms_per_rad = 0.0;
    s.steering.torsion_bar_damping_nms_per_rad = 0.0;
    let model = Model::new(&s, None).expect("model");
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

// ---------------------------------------------------------------------------------------------
// docs/model.md §6.3 / §9.4 assist-loop stability

#[test]
fn assist_loop_diverges_without_compensator_and_is_stable_with_it() {
    let mut s = sedan();
    s.steering.friction.coulomb_n = 1.0;
    s.steering.friction.static_n = 1.0;
    s.ecu.compensator.enabled = false;
    let model = Model::new(&s, None).expect("model");
    let result = simulate(&model, &RunSpec::at_speed(100.0), &mut Hold::new(20.0, 6.0));
    match result {
        Err(SimError::Diverged { state, t_s, .. }) => assert!(t_s > 1.0 && !state.is_empty()),
        other => panic!("expected divergence, got {:?}", other.map(|t| t.len())),
    }

    s.ecu.compensator.enabled = true;
    let model = Model::new(&s, None).expect("model");
    let trace =
        simulate(&model, &RunSpec::at_speed(100.0), &mut Hold::new(20.0, 6.0)).expect("stable");
    let swt = col(&trace, "swt_nm");
    let tail = &swt[swt.len() - 1000..];
    let (lo, hi) = tail
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(*v), b.max(*v)));
    assert!(
        hi - lo < 0.01,
        "settled: SWT spread {:.4} N m in the last second",
        hi - lo
    );
}

// ---------------------------------------------------------------------------------------------
// Symmetry, convergence, determinism

fn weave(amp: f64) -> Weave {
    Weave {
        amplitude_deg: amp,
        freq_hz: 0.2,
        cycles: 4,
        fade_in_cycles: 1,
        settle_s: 1.0,
    }
}

#[test]
fn mirrored_input_gives_mirrored_torque_and_yaw() {
    let model = Model::new(&sedan(), None).expect("model");
    let left = simulate(&model, &RunSpec::at_speed(100.0), &mut weave(12.0)).expect("runs");
    let right = simulate(&model, &RunSpec::at_speed(100.0), &mut weave(-12.0)).expect("runs");
    for name in ["swt_nm", "yaw_rate_dps", "ay_g", "rack_pos_mm"] {
        let (l, r) = (col(&left, name), col(&right, name));
        let scale = l.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let worst = l
            .iter()
            .zip(r)
            .fold(0.0_f64, |m, (a, b)| m.max((a + b).abs()));
        assert!(
            worst <= 1e-9 * scale,
            "{name}: asymmetry {worst:e} of {scale}"
        );
    }
}

/// SWT at the SWA zero crossings (mean magnitude), the on-centre torque level.
fn swt_at_zero_swa(trace: &Trace) -> f64 {
    let (t, swa, swt) = (
        col(trace, "t_s"),
        col(trace, "swa_deg"),
        col(trace, "swt_nm"),
    );
    let mut values = Vec::new();
    for i in 1..swa.len() {
        if t[i] > 6.0 && (swa[i - 1] < 0.0) != (swa[i] < 0.0) {
            let f = swa[i - 1] / (swa[i - 1] - swa[i]);
            values.push((swt[i - 1] + f * (swt[i] - swt[i - 1])).abs());
        }
    }
    values.iter().sum::<f64>() / values.len() as f64
}

#[test]
fn halving_the_step_changes_on_centre_torque_by_less_than_half_a_percent() {
    let coarse = sedan();
    let mut fine = sedan();
    fine.options.step_s = 0.0005;
    let a = simulate(
        &Model::new(&coarse, None).expect("model"),
        &RunSpec::at_speed(100.0),
        &mut weave(12.0),
    )
    .expect("runs");
    let b = simulate(
        &Model::new(&fine, None).expect("model"),
        &RunSpec::at_speed(100.0),
        &mut weave(12.0),
    )
    .expect("runs");
    let (ta, tb) = (swt_at_zero_swa(&a), swt_at_zero_swa(&b));
    assert!(ta > 0.1, "on-centre torque {ta}");
    assert!(
        ((ta - tb) / tb).abs() < 0.005,
        "h=1 ms {ta:.5} vs h=0.5 ms {tb:.5}"
    );
    assert!((a.dt_s() - b.dt_s()).abs() < 1e-12, "both record at 1 kHz");
}

#[test]
fn two_runs_are_bit_identical() {
    let model = Model::new(&sedan(), None).expect("model");
    let a = simulate(&model, &RunSpec::at_speed(100.0), &mut weave(12.0)).expect("runs");
    let b = simulate(&model, &RunSpec::at_speed(100.0), &mut weave(12.0)).expect("runs");
    assert_eq!(a, b);
}

#[test]
fn a_preset_can_take_its_tyres_from_a_tir_file() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("presets/tyres");
    let mut s = sedan();
    let file = dir.join("Sedan_Pac02Tire.tir").display().to_string();
    s.tyres.front = epas_tuner::setup::TyreSource::TirFile(file.clone());
    s.tyres.rear = epas_tuner::setup::TyreSource::TirFile(file);
    let model = Model::new(&s, None).expect("the .tir file loads");
    // The Chrono copy has LFZO = 0.81, so its cornering stiffness differs from the inline set.
    let inline = Model::new(&sedan(), None)
        .expect("model")
        .static_cornering_stiffness()[0];
    let from_file = model.static_cornering_stiffness()[0];
    assert!(
        from_file < 0.0 && (from_file / inline - 1.0).abs() > 0.01,
        "{from_file} vs {inline}"
    );
    let trace =
        simulate(&model, &RunSpec::at_speed(100.0), &mut Hold::new(10.0, 4.0)).expect("runs");
    assert!(last(&trace, "ay_g") > 0.1);

    s.tyres.front = epas_tuner::setup::TyreSource::TirFile("no/such/file.tir".into());
    let err = Model::new(&s, None)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(
        err.contains("tyres.front") && err.contains("no/such/file.tir"),
        "{err}"
    );
}

#[test]
fn a_preset_beside_the_shipped_tyres_loads_them_by_relative_path() {
    // What a user writes in a preset saved in presets/: the path is resolved against the
    // preset's folder, and the file ships with the repository.
    let presets = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("presets");
    let mut s = sedan();
    let relative = epas_tuner::setup::TyreSource::TirFile("tyres/Sedan_Pac02Tire.tir".into());
    s.tyres.front = relative.clone();
    s.tyres.rear = relative;
    let model = Model::new(&s, Some(&presets)).expect("the shipped .tir loads from presets/");
    assert!(model.static_cornering_stiffness()[0] < 0.0);
    assert!(
        Model::new(&s, None).is_err(),
        "without the preset's folder the relative path must not resolve by accident"
    );
}

#[test]
fn a_run_too_long_for_memory_is_refused_before_its_trace_is_allocated() {
    // 1e7 s at 1 kHz would be 1e10 samples × 17 channels: an allocator abort, not an error,
    // unless the engine sizes the trace first.
    let model = Model::new(&sedan(), None).expect("model");
    match simulate(&model, &RunSpec::at_speed(100.0), &mut Hold::new(10.0, 1e7)) {
        Err(SimError::TooLong {
            duration_s, max_s, ..
        }) => assert!(duration_s >= 1e7 && max_s == 600.0),
        other => panic!("expected a refusal, got {:?}", other.map(|t| t.len())),
    }
}
