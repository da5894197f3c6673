//! The unit spellings accepted on import and the BST map written on export.

use super::export::bst_map;
use super::*;
use crate::calibration::dcm::Values;
use epas_core::model::ecu::curve_assist_nm;
use epas_core::model::steering::SteeringGeometry;
use epas_core::setup::BstForm;
use epas_core::setup::load::default_setup;

#[test]
fn unit_spellings() {
    for ok in ["Nm", "N·m", "N m", "N*m", "N.m", " Nm "] {
        assert!(Quantity::Torque.accepts(ok), "{ok}");
    }
    for bad in ["N", "mNm", "nm", "Nm/deg", "kNm"] {
        assert!(!Quantity::Torque.accepts(bad), "{bad}");
    }
    for ok in ["km/h", "kph", "km / h"] {
        assert!(Quantity::Speed.accepts(ok), "{ok}");
    }
    assert!(!Quantity::Speed.accepts("m/s"));
    for ok in ["Nm/deg", "N·m/°", "N m/deg", "Nm/°"] {
        assert!(Quantity::StiffnessPerDeg.accepts(ok), "{ok}");
    }
    assert!(!Quantity::StiffnessPerDeg.accepts("Nm/rad"));
    for ok in ["Nms/rad", "N·m·s/rad", "N m s/rad", "Nm s/rad"] {
        assert!(Quantity::DampingPerRad.accepts(ok), "{ok}");
    }
    for ok in ["kgm^2", "kg·m²", "kg m^2", "kgm2"] {
        assert!(Quantity::Inertia.accepts(ok), "{ok}");
    }
    for ok in ["-", "1", ""] {
        assert!(Quantity::Factor.accepts(ok), "{ok}");
    }
    assert!(!Quantity::Factor.accepts("%"));
}

#[test]
fn the_power_law_map_has_25_points_up_to_8_nm_and_uses_the_ecu_law() {
    let setup = default_setup().unwrap();
    assert_eq!(setup.ecu.bst.form, BstForm::PowerLaw);
    let Values::Map { x, y, w } = bst_map(&setup).unwrap() else {
        panic!("a map")
    };
    // The grid holds the preset's table breakpoints (0, 0.5, …, 4, 5, 6, 8) already.
    assert_eq!(x.len(), 25, "{x:?}");
    assert_eq!(
        x[..9],
        [0.0, 0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875, 1.0]
    );
    assert_eq!(x[x.len() - 1], 8.0);
    assert_eq!(y.len(), setup.ecu.bst.curves.len());
    let r_p = SteeringGeometry::new(&setup.steering).pinion_radius_m;
    let c = &setup.ecu.bst.curves[5];
    let i = x.iter().position(|&t| t == 2.0).unwrap();
    assert_eq!(w[5][i], curve_assist_nm(c, BstForm::PowerLaw, 2.0, r_p));
    // V5 at 2 N·m: 290 N of rack force (the preset's description).
    assert!((w[5][i] / r_p - 290.0).abs() < 5.0, "{}", w[5][i] / r_p);
}

#[test]
fn differing_table_breakpoints_are_exported_as_their_union_and_stay_exact() {
    let mut setup = default_setup().unwrap();
    setup.ecu.bst.form = BstForm::Table;
    let c0 = &mut setup.ecu.bst.curves[0];
    c0.torsion_bar_torque_nm = vec![0.0, 0.75, 3.0, 8.5];
    c0.assist_nm = vec![0.0, 0.5, 40.0, 900.0];
    let Values::Map { x, w, .. } = bst_map(&setup).unwrap() else {
        panic!("a map")
    };
    assert!(x.contains(&0.75) && x.contains(&8.5) && x.contains(&0.5));
    // Curve 0 keeps its own values at its own breakpoints and interpolates at the others.
    let at = |t: f64| x.iter().position(|&v| v == t).unwrap();
    assert_eq!(w[0][at(3.0)], 40.0);
    assert_eq!(w[0][at(8.5)], 900.0);
    assert!((w[0][at(0.5)] - 0.5 / 0.75 * 0.5).abs() < 1e-15);
    // Curve 1 (breakpoints to 8 N·m) is extrapolated with its last slope at 8.5.
    let c1 = &setup.ecu.bst.curves[1];
    let n = c1.torsion_bar_torque_nm.len();
    let slope = (c1.assist_nm[n - 1] - c1.assist_nm[n - 2])
        / (c1.torsion_bar_torque_nm[n - 1] - c1.torsion_bar_torque_nm[n - 2]);
    assert!((w[1][at(8.5)] - (c1.assist_nm[n - 1] + 0.5 * slope)).abs() < 1e-9);
}

/// Every scalar the DCM file holds takes its `calibration` key from the parameter table, and
/// those keys are the ones `CalibrationNames::characteristics` lists.
#[test]
fn the_gains_keys_come_from_the_parameter_table() {
    let names = epas_core::setup::CalibrationNames::default();
    let keys: Vec<&str> = names.characteristics().iter().map(|(k, _)| *k).collect();
    let mut gains = vec![super::dcm_key("ecu.bst.gain")];
    gains.extend(super::CURVES.iter().map(|c| c.gain_key()));
    assert_eq!(
        gains,
        [
            "bst_gain",
            "active_return_gain",
            "active_damping_gain",
            "friction_compensation_gain",
            "inertia_compensation_gain"
        ]
    );
    for key in gains {
        assert!(keys.contains(&key), "{key} is not a calibration key");
    }
}
