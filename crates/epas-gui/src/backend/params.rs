//! [`TunableParam`]: the scalar ECU parameters a study or the sensitivity table may vary, with
//! their labels, setup paths, allowed ranges and default study boxes.

use serde::{Deserialize, Serialize};

use epas_core::setup::Setup;
use epas_core::setup::param_table::{self, Param};

/// A scalar ECU parameter that studies and the sensitivity table can vary.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum TunableParam {
    /// Power-law A of BST curve `curve` [N·m/N^B].
    BstA {
        curve: usize,
    },
    /// Power-law B of BST curve `curve` [-].
    BstB {
        curve: usize,
    },
    ActiveReturnGain,
    ActiveDampingGain,
    ActiveDampingFadeTorque,
    ActiveReturnFadeTorque,
    /// Overall multiplier on the friction-compensation table [-].
    FrictionCompensationGain,
    /// Overall multiplier on the inertia-compensation table [-].
    InertiaCompensationGain,
}

impl TunableParam {
    /// Its row of the parameter table ([`epas_core::setup::param_table`]): the label, unit,
    /// GUI range and field, written there once.
    pub fn param(&self) -> Option<&'static Param> {
        param_table::param(&self.path())
    }

    /// Label with unit, naming the curve's speed when there is one.
    pub fn label(&self, setup: &Setup) -> String {
        let speed = |curve: usize| {
            setup.ecu.bst.curves.get(curve).map_or_else(
                || format!("curve {curve}"),
                |c| format!("{:.0} km/h", c.speed_kph),
            )
        };
        match self {
            // The table's unit of A is `-` (its error messages); the power law's is N·m/N^B.
            TunableParam::BstA { curve } => format!("BST A @ {} [N·m/N^B]", speed(*curve)),
            TunableParam::BstB { curve } => format!("BST B @ {} [-]", speed(*curve)),
            scalar => scalar
                .param()
                .map_or_else(|| scalar.path(), Param::label_with_unit),
        }
    }

    /// Current value in `setup` (None when the curve does not exist).
    pub fn get(&self, setup: &Setup) -> Option<f64> {
        let curves = &setup.ecu.bst.curves;
        match self {
            TunableParam::BstA { curve } => curves.get(*curve).map(|c| c.a),
            TunableParam::BstB { curve } => curves.get(*curve).map(|c| c.b),
            scalar => {
                let field = scalar.param()?.field?;
                Some((field.get)(setup))
            }
        }
    }

    /// Writes `value` into `setup`; false when the curve does not exist.
    pub fn set(&self, setup: &mut Setup, value: f64) -> bool {
        let slot = match self {
            TunableParam::BstA { curve } => setup.ecu.bst.curves.get_mut(*curve).map(|c| &mut c.a),
            TunableParam::BstB { curve } => setup.ecu.bst.curves.get_mut(*curve).map(|c| &mut c.b),
            scalar => scalar
                .param()
                .and_then(|p| p.field)
                .map(|field| (field.get_mut)(setup)),
        };
        match slot {
            Some(v) => {
                *v = value;
                true
            }
            None => false,
        }
    }

    /// The allowed range (also the slider range), the parameter table's GUI range; BST A/B
    /// default to the seed paper's box.
    pub fn allowed_range(&self) -> (f64, f64) {
        // Every variant's path has a GUI range in the table (tested).
        self.param().and_then(|p| p.gui_range).unwrap_or((0.0, 1.0))
    }

    /// The stable setup path of the parameter (see `epas_core::setup::load::set_param`).
    pub fn path(&self) -> String {
        match self {
            TunableParam::BstA { curve } => format!("ecu.bst.curves[{curve}].a"),
            TunableParam::BstB { curve } => format!("ecu.bst.curves[{curve}].b"),
            TunableParam::ActiveReturnGain => "ecu.active_return.gain".into(),
            TunableParam::ActiveDampingGain => "ecu.active_damping.gain".into(),
            TunableParam::ActiveDampingFadeTorque => "ecu.active_damping.fade_torque_nm".into(),
            TunableParam::ActiveReturnFadeTorque => "ecu.active_return.fade_torque_nm".into(),
            TunableParam::FrictionCompensationGain => "ecu.friction_compensation.gain".into(),
            TunableParam::InertiaCompensationGain => "ecu.inertia_compensation.gain".into(),
        }
    }

    /// Every parameter that is not on a BST curve, in declaration order.
    pub const SCALARS: [TunableParam; 6] = [
        TunableParam::ActiveReturnGain,
        TunableParam::ActiveDampingGain,
        TunableParam::ActiveDampingFadeTorque,
        TunableParam::ActiveReturnFadeTorque,
        TunableParam::FrictionCompensationGain,
        TunableParam::InertiaCompensationGain,
    ];

    /// The parameter at a stable setup path, if it is one of these.
    pub fn from_path(path: &str) -> Option<Self> {
        if let Some(p) = Self::SCALARS.into_iter().find(|p| p.path() == path) {
            return Some(p);
        }
        let rest = path.strip_prefix("ecu.bst.curves[")?;
        let (index, field) = rest.split_once("].")?;
        // Not a BST curve path (no index): the caller shows the generic label instead.
        let curve = index.parse().ok()?;
        match field {
            "a" => Some(TunableParam::BstA { curve }),
            "b" => Some(TunableParam::BstB { curve }),
            _ => None,
        }
    }

    /// The sweep range of the sensitivity table: the study box (the paper swept each ECU
    /// function from 0, or its minimum, to its maximum allowed value).
    pub fn sensitivity_range(&self) -> (f64, f64) {
        self.default_study_box()
    }

    /// The default study box (the paper's A ∈ [0.1, 0.4], B ∈ [0.25, 0.4]).
    pub fn default_study_box(&self) -> (f64, f64) {
        match self {
            TunableParam::BstA { .. } => (0.1, 0.4),
            TunableParam::BstB { .. } => (0.25, 0.4),
            other => other.allowed_range(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::TunableParam;

    /// Every tunable parameter has its row in the parameter table, with a GUI range (the
    /// allowed range's fallback is never used) and, for a scalar, its field.
    #[test]
    fn every_tunable_parameter_has_its_table_row() {
        let curve = [
            TunableParam::BstA { curve: 2 },
            TunableParam::BstB { curve: 2 },
        ];
        for p in curve.into_iter().chain(TunableParam::SCALARS) {
            let row = p.param().unwrap_or_else(|| panic!("{p:?}: no table row"));
            assert!(row.gui_range.is_some(), "{p:?}: no GUI range");
            let indexed = matches!(p, TunableParam::BstA { .. } | TunableParam::BstB { .. });
            assert_eq!(row.field.is_some(), !indexed, "{p:?}");
        }
        assert_eq!(TunableParam::ActiveDampingGain.allowed_range(), (0.0, 3.0));
        assert_eq!(
            TunableParam::FrictionCompensationGain.allowed_range(),
            (0.0, 2.0)
        );
        assert_eq!(TunableParam::BstA { curve: 0 }.allowed_range(), (0.05, 1.0));
    }
}
