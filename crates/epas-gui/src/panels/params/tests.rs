//! The parameter panel's maths: the BST plot against the seed's Figure 6 and the ECU, the
//! motor limit, and the tunable gains' paths and ranges.

use epas_core::setup::{BstCurve, BstForm};

use super::bst::{
    BST_PLOT_MAX_SWT_NM, BST_PLOT_SAMPLES, bst_force_points_kn, clip_at_ceiling, curve_assist_nm,
    motor_rack_force_limit_n, power_law_assist_nm,
};
use crate::backend::TunableParam;

fn power_law_curve(a: f64, b: f64) -> BstCurve {
    BstCurve {
        speed_kph: 100.0,
        a,
        b,
        t0_nm: 0.0,
        torsion_bar_torque_nm: Vec::new(),
        assist_nm: Vec::new(),
    }
}

fn relative_error(value: f64, expected: f64) -> f64 {
    ((value - expected) / expected).abs()
}

/// The force of the plot at an SWT that is one of its samples.
fn plotted_kn(points: &[[f64; 2]], swt: f64) -> f64 {
    points
        .iter()
        .find(|p| (p[0] - swt).abs() < 1e-12)
        .map_or(f64::NAN, |p| p[1])
}

#[test]
fn bst_plot_is_the_seed_figure_6_power_law_in_kn() {
    // Seed Figure 6 at the start point: F_assist = (T/A)^(1/B).
    let (a, b) = (0.2864, 0.3421);
    let r_p = 0.054 / std::f64::consts::TAU;
    let points = bst_force_points_kn(&power_law_curve(a, b), BstForm::PowerLaw, r_p);
    assert_eq!(points.len(), BST_PLOT_SAMPLES + 1);
    assert_eq!(points.first().map(|p| p[0]), Some(0.0));
    assert_eq!(points.last().map(|p| p[0]), Some(BST_PLOT_MAX_SWT_NM));
    assert_eq!(points[0][1], 0.0);
    for (swt, roughly_n) in [(1.0, 38.7), (2.0, 290.0), (3.0, 960.0), (5.0, 4270.0)] {
        let exact_n = (swt / a).powf(1.0 / b);
        let plotted = plotted_kn(&points, swt);
        assert!(
            relative_error(plotted, exact_n / 1000.0) < 1e-9,
            "{swt} N·m: plotted {plotted} kN, formula {exact_n} N"
        );
        assert!(
            relative_error(exact_n, roughly_n) < 0.02,
            "{swt} N·m: {exact_n} N against the seed's ≈ {roughly_n} N"
        );
    }
    assert!(points.windows(2).all(|w| w[1][1] >= w[0][1]), "monotone");
    assert_eq!(power_law_assist_nm(0.0, b, 3.0, r_p), 0.0);
}

#[test]
fn bst_plot_of_the_total_force_reading_subtracts_the_driver_share() {
    // power_law_total: A·F^B is the driver torque for the total rack force, the assist
    // supplies the rest: F_assist = (T/A)^(1/B) − T/r_p, never below 0.
    let (a, b) = (0.2864, 0.3421);
    let r_p = 0.054 / std::f64::consts::TAU;
    let points = bst_force_points_kn(&power_law_curve(a, b), BstForm::PowerLawTotal, r_p);
    for swt in [1.0, 3.0, 5.0] {
        let expected_n = ((swt / a).powf(1.0 / b) - swt / r_p).max(0.0);
        let plotted = plotted_kn(&points, swt) * 1000.0;
        assert!(
            (plotted - expected_n).abs() <= 1e-9 * expected_n.max(1.0),
            "{swt} N·m: plotted {plotted} N, expected {expected_n} N"
        );
    }
    assert_eq!(plotted_kn(&points, 1.0), 0.0, "no assist near centre");
}

#[test]
fn bst_plot_of_a_table_is_its_assist_over_the_pinion_radius() {
    let curve = BstCurve {
        speed_kph: 0.0,
        a: 0.0,
        b: 0.0,
        t0_nm: 0.0,
        torsion_bar_torque_nm: vec![0.0, 1.0, 2.33],
        assist_nm: vec![0.0, 2.0, 6.0],
    };
    let r_p = 0.01;
    let points = bst_force_points_kn(&curve, BstForm::Table, r_p);
    // The table's own corner at 2.33 N·m is a plotted point.
    assert!((plotted_kn(&points, 2.33) - 6.0 / r_p / 1000.0).abs() < 1e-12);
    assert!((plotted_kn(&points, 0.5) - 1.0 / r_p / 1000.0).abs() < 1e-12);
    assert!(points.windows(2).all(|w| w[1][0] > w[0][0]), "sorted SWT");
    assert_eq!(points.last().map(|p| p[0]), Some(BST_PLOT_MAX_SWT_NM));
}

#[test]
fn bst_plot_of_the_boost_law() {
    let curve = BstCurve {
        speed_kph: 0.0,
        a: 2.0,
        b: 2.0,
        t0_nm: 1.0,
        torsion_bar_torque_nm: Vec::new(),
        assist_nm: Vec::new(),
    };
    let r_p = 0.01;
    let points = bst_force_points_kn(&curve, BstForm::Boost, r_p);
    // assist = A·max(T − T0, 0)^B = 2·(3 − 1)² = 8 N·m at 3 N·m.
    assert!((plotted_kn(&points, 3.0) - 8.0 / r_p / 1000.0).abs() < 1e-9);
    assert_eq!(plotted_kn(&points, 0.5), 0.0);
}

#[test]
fn curves_leave_the_plot_at_the_ceiling() {
    let points = [[0.0, 0.0], [1.0, 5.0], [2.0, 15.0], [3.0, 40.0]];
    let clipped = clip_at_ceiling(&points, 10.0);
    assert_eq!(clipped.len(), 3);
    assert!((clipped[2].x - 1.5).abs() < 1e-12 && clipped[2].y == 10.0);
    assert_eq!(clip_at_ceiling(&points, f64::INFINITY).len(), 4);
}

#[test]
fn motor_limit_of_the_default_car_is_about_12_kn() {
    let setup = crate::backend::default_setup().expect("embedded preset");
    let limit = motor_rack_force_limit_n(&setup.steering, &setup.ecu.motor);
    // 5 N·m · 2π · 2.7 / 7 mm = 12.1 kN.
    assert!((limit - 12_117.6).abs() < 1.0, "{limit}");
}

#[test]
fn table_interpolates_and_extrapolates_like_the_ecu() {
    let curve = BstCurve {
        speed_kph: 0.0,
        a: 0.0,
        b: 0.0,
        t0_nm: 0.0,
        torsion_bar_torque_nm: vec![0.0, 1.0, 2.0],
        assist_nm: vec![0.0, 2.0, 6.0],
    };
    assert_eq!(curve_assist_nm(&curve, BstForm::Table, 1.5, 0.01), 4.0);
    assert_eq!(curve_assist_nm(&curve, BstForm::Table, -1.5, 0.01), 4.0);
    // Beyond the last point the ECU continues with the last slope (the motor limit caps it).
    assert_eq!(curve_assist_nm(&curve, BstForm::Table, 9.0, 0.01), 34.0);
}

#[test]
fn new_gains_have_paths_and_ranges() {
    let mut setup = crate::backend::default_setup().expect("embedded preset");
    for (param, path) in [
        (
            TunableParam::FrictionCompensationGain,
            "ecu.friction_compensation.gain",
        ),
        (
            TunableParam::InertiaCompensationGain,
            "ecu.inertia_compensation.gain",
        ),
    ] {
        assert_eq!(param.path(), path);
        assert_eq!(TunableParam::from_path(path), Some(param));
        assert_eq!(param.allowed_range(), (0.0, 2.0));
        assert!(param.set(&mut setup, 1.5));
        assert_eq!(param.get(&setup), Some(1.5));
        assert_eq!(
            epas_core::setup::load::get_param(&setup, path).ok(),
            Some(1.5)
        );
    }
    assert_eq!(
        TunableParam::from_path("ecu.bst.curves[5].b"),
        Some(TunableParam::BstB { curve: 5 })
    );
    assert_eq!(TunableParam::from_path("ecu.bst.curves[5].t0_nm"), None);
}
