//! docs/model.md §9.2 linear single-track references: in linear mode the simulated car has
//! the closed-form bicycle model's yaw gain, natural frequency and damping, with and without
//! compliance steer, and the default car's axle cornering stiffnesses.

use epas_tuner::manoeuvre::inputs::Hold;
use epas_tuner::setup::{Setup, SteeringModel, TyreForceModel};
use epas_tuner::sim::engine::{Model, RunSpec, simulate};

use crate::{col, last, sedan};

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
