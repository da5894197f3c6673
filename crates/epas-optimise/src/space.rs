//! Parameter spaces: named setup parameters (by their stable path, e.g. `ecu.bst.curves[5].a`)
//! with box bounds and a start value, and how a point of the space is applied to a setup.

use serde::{Deserialize, Serialize};

use epas_core::setup::Setup;
use epas_core::setup::load::{SetupError, get_param, set_params};

/// One optimisation parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParamSpec {
    /// Stable path into the setup, e.g. `ecu.active_damping.gain`.
    pub path: String,
    /// Short label for tables and plots, e.g. "A".
    #[serde(default)]
    pub label: String,
    pub min: f64,
    pub max: f64,
    /// Start point; `None` takes the setup's current value (clamped into the box).
    #[serde(default)]
    pub start: Option<f64>,
}

impl ParamSpec {
    /// A parameter with a label and bounds.
    pub fn new(path: &str, label: &str, min: f64, max: f64, start: Option<f64>) -> Self {
        Self {
            path: path.to_string(),
            label: label.to_string(),
            min,
            max,
            start,
        }
    }

    /// The label, or the path when no label was given.
    pub fn display_name(&self) -> &str {
        if self.label.is_empty() {
            &self.path
        } else {
            &self.label
        }
    }
}

/// The BST curve the seed paper optimised: V5, the 100 km/h curve of the default preset.
pub const PAPER_BST_CURVE: usize = 5;

/// The seed's box (Table 3): A ∈ [0.1, 0.4], B ∈ [0.25, 0.4], start (0.2864, 0.3421), on the
/// power-law BST curve `curve` (driver torque = A·F_rack^B, see README).
pub fn paper_bst_space(curve: usize) -> Vec<ParamSpec> {
    vec![
        ParamSpec::new(
            &format!("ecu.bst.curves[{curve}].a"),
            "A",
            0.1,
            0.4,
            Some(0.2864),
        ),
        ParamSpec::new(
            &format!("ecu.bst.curves[{curve}].b"),
            "B",
            0.25,
            0.4,
            Some(0.3421),
        ),
    ]
}

/// The (A, B) box of the three-step process on our car: the seed's start (0.2864, 0.3421), A
/// ∈ [0.02, 0.4], B ∈ [0.25, 0.7]. The seed's box (B ≤ 0.4, F ∝ T^2.5 or steeper) leaves
/// almost no assist below the rack's breakaway (39 N at 1 N·m from the start point), and on
/// our car its T1 and T10 single optima sit on its B = 0.4 edge. Widened only as far as the
/// physics allows: B ≤ 0.7 keeps the assist progressive (F ∝ T^(1/B), exponent ≥ 1.43: the
/// assist gain still rises with torque, as every production BST's does), and A ≥ 0.02 keeps
/// the motor's 12 kN from being reached below ≈ 14 N·m at B = 0.7 (A·12000^B), so the curve
/// stays inside the drivable torque range. Measured (README, "Studies"): every single optimum
/// of T9, T10 and T1 lies inside this box, none on its edge (B from 0.31 to 0.57), and the
/// multi optimum at B 0.59.
pub fn tuning_bst_space(curve: usize) -> Vec<ParamSpec> {
    let mut space = paper_bst_space(curve);
    space[0].min = 0.02;
    space[1].max = 0.7;
    space
}

/// The overall active-damping gain, the seed's "next parameter" of the global step.
pub fn active_damping_space() -> Vec<ParamSpec> {
    vec![ParamSpec::new(
        "ecu.active_damping.gain",
        "damping gain",
        0.0,
        8.0,
        None,
    )]
}

/// The ECU functions the three-step process may tune in its global step, as the seed chose
/// them (active damping, active return, friction and inertia compensation), each over the
/// Figure-12 range ×0…2 of its overall gain (1 in the default preset).
pub fn global_candidate_space() -> Vec<ParamSpec> {
    [
        ("ecu.active_damping.gain", "damping gain"),
        ("ecu.active_return.gain", "return gain"),
        ("ecu.friction_compensation.gain", "friction comp. gain"),
        ("ecu.inertia_compensation.gain", "inertia comp. gain"),
    ]
    .into_iter()
    .map(|(path, label)| ParamSpec::new(path, label, 0.0, 2.0, None))
    .collect()
}

/// The overall active-return gain.
pub fn active_return_space() -> Vec<ParamSpec> {
    vec![ParamSpec::new(
        "ecu.active_return.gain",
        "return gain",
        0.0,
        4.0,
        None,
    )]
}

/// Checks the bounds and returns the start point (clamped into the box).
pub fn start_point(setup: &Setup, space: &[ParamSpec]) -> Result<Vec<f64>, SetupError> {
    let mut x = Vec::with_capacity(space.len());
    for p in space {
        if !(p.min.is_finite() && p.max.is_finite() && p.min < p.max) {
            return Err(SetupError::Param {
                path: p.path.clone(),
                problem: format!("bounds [{}, {}] are not an interval", p.min, p.max),
            });
        }
        let current = get_param(setup, &p.path)?;
        x.push(p.start.unwrap_or(current).clamp(p.min, p.max));
    }
    Ok(x)
}

/// The setup with the point `x` applied, validated as a whole (parameters that constrain each
/// other, static ≥ Coulomb friction, move together).
pub fn apply(setup: &Setup, space: &[ParamSpec], x: &[f64]) -> Result<Setup, SetupError> {
    let edits: Vec<(&str, f64)> = space
        .iter()
        .map(|p| p.path.as_str())
        .zip(x.iter().copied())
        .collect();
    set_params(setup, &edits)
}
