//! [`TunableParam`]: the scalar ECU parameters a study or the sensitivity table may vary, with
//! their labels, setup paths, allowed ranges and default study boxes.

use serde::{Deserialize, Serialize};

use epas_core::setup::Setup;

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
    /// Label with unit, naming the curve's speed when there is one.
    pub fn label(&self, setup: &Setup) -> String {
        let speed = |curve: usize| {
            setup.ecu.bst.curves.get(curve).map_or_else(
                || format!("curve {curve}"),
                |c| format!("{:.0} km/h", c.speed_kph),
            )
        };
        match self {
            TunableParam::BstA { curve } => format!("BST A @ {} [N·m/N^B]", speed(*curve)),
            TunableParam::BstB { curve } => format!("BST B @ {} [-]", speed(*curve)),
            TunableParam::ActiveReturnGain => "Active return gain [-]".into(),
            TunableParam::ActiveDampingGain => "Active damping gain [-]".into(),
            TunableParam::ActiveDampingFadeTorque => "Active damping fade torque [N·m]".into(),
            TunableParam::ActiveReturnFadeTorque => "Active return fade torque [N·m]".into(),
            TunableParam::FrictionCompensationGain => "Friction compensation gain [-]".into(),
            TunableParam::InertiaCompensationGain => "Inertia compensation gain [-]".into(),
        }
    }

    /// Current value in `setup` (None when the curve does not exist).
    pub fn get(&self, setup: &Setup) -> Option<f64> {
        let ecu = &setup.ecu;
        match self {
            TunableParam::BstA { curve } => ecu.bst.curves.get(*curve).map(|c| c.a),
            TunableParam::BstB { curve } => ecu.bst.curves.get(*curve).map(|c| c.b),
            TunableParam::ActiveReturnGain => Some(ecu.active_return.gain),
            TunableParam::ActiveDampingGain => Some(ecu.active_damping.gain),
            TunableParam::ActiveDampingFadeTorque => Some(ecu.active_damping.fade_torque_nm),
            TunableParam::ActiveReturnFadeTorque => Some(ecu.active_return.fade_torque_nm),
            TunableParam::FrictionCompensationGain => Some(ecu.friction_compensation.gain),
            TunableParam::InertiaCompensationGain => Some(ecu.inertia_compensation.gain),
        }
    }

    /// Writes `value` into `setup`; false when the curve does not exist.
    pub fn set(&self, setup: &mut Setup, value: f64) -> bool {
        let ecu = &mut setup.ecu;
        let slot = match self {
            TunableParam::BstA { curve } => ecu.bst.curves.get_mut(*curve).map(|c| &mut c.a),
            TunableParam::BstB { curve } => ecu.bst.curves.get_mut(*curve).map(|c| &mut c.b),
            TunableParam::ActiveReturnGain => Some(&mut ecu.active_return.gain),
            TunableParam::ActiveDampingGain => Some(&mut ecu.active_damping.gain),
            TunableParam::ActiveDampingFadeTorque => Some(&mut ecu.active_damping.fade_torque_nm),
            TunableParam::ActiveReturnFadeTorque => Some(&mut ecu.active_return.fade_torque_nm),
            TunableParam::FrictionCompensationGain => Some(&mut ecu.friction_compensation.gain),
            TunableParam::InertiaCompensationGain => Some(&mut ecu.inertia_compensation.gain),
        };
        match slot {
            Some(v) => {
                *v = value;
                true
            }
            None => false,
        }
    }

    /// The allowed range (also the slider range); BST A/B default to the seed paper's box.
    pub fn allowed_range(&self) -> (f64, f64) {
        match self {
            TunableParam::BstA { .. } => (0.05, 1.0),
            TunableParam::BstB { .. } => (0.1, 0.9),
            TunableParam::ActiveReturnGain | TunableParam::ActiveDampingGain => (0.0, 3.0),
            TunableParam::FrictionCompensationGain | TunableParam::InertiaCompensationGain => {
                (0.0, 2.0)
            }
            TunableParam::ActiveDampingFadeTorque | TunableParam::ActiveReturnFadeTorque => {
                (0.2, 6.0)
            }
        }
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

    /// The parameter at a stable setup path, if it is one of these.
    pub fn from_path(path: &str) -> Option<Self> {
        const SCALARS: [TunableParam; 6] = [
            TunableParam::ActiveReturnGain,
            TunableParam::ActiveDampingGain,
            TunableParam::ActiveDampingFadeTorque,
            TunableParam::ActiveReturnFadeTorque,
            TunableParam::FrictionCompensationGain,
            TunableParam::InertiaCompensationGain,
        ];
        if let Some(p) = SCALARS.into_iter().find(|p| p.path() == path) {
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
