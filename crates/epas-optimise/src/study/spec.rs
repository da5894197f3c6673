//! The study file: what a study is told to do ([`StudySpec`]), as data read from and written
//! to JSON. [`StudyOptions`] holds what every kind of study says alike (seed, guard, robust
//! tuning, batch); the file keeps those keys at the top level of each study, next to its own.

use serde::{Deserialize, Serialize};

use super::three_step::default_next_max;
use super::{RobustSpec, StudyError};
use crate::space::{PAPER_BST_CURVE, ParamSpec, global_candidate_space, tuning_bst_space};

/// One metric of a cost function with its weight ω.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricWeight {
    pub id: String,
    #[serde(default = "one")]
    pub weight: f64,
}

fn one() -> f64 {
    1.0
}

/// Guard metrics: the study may not push a metric out of its target that was within it at the
/// start. In JSON `"guard": {"enabled": true}`; absent = enabled, so older study files get it.
///
/// The guard set is fixed once per study: the start setup is evaluated on the whole plan, and
/// every metric with a target (the preset's `targets`) that is within it there is guarded,
/// except the study's own metrics. The study's evaluations run only the case groups of its own
/// metrics, so guards read from those groups are checked on every candidate for free. The
/// others are checked lazily: only a candidate whose cost would become the step's new best is
/// re-evaluated on the missing groups. A candidate that loses a guard (outside its target, or
/// refused) is told to EGO as J + Σ e over the lost guards (e the normalised excursion of
/// docs/metrics.md §7, [`epas_core::setup::Target::excursion`]; 1.0 for a refused one) and
/// never becomes the best, so a step's best is always guard-feasible. These checks are extra
/// evaluations outside the budget; the eq. 7 finite differences are not guarded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GuardSpec {
    #[serde(default = "enabled")]
    pub enabled: bool,
}

impl Default for GuardSpec {
    fn default() -> Self {
        Self { enabled: true }
    }
}

fn enabled() -> bool {
    true
}

/// Points per EGO round after the initial design when a study file does not say. 1, not 2:
/// on the paper's three-step process a batch of 2 loses outcome (README, "Studies": with the
/// multi and global steps at 2 the final cost was worse on each of seeds 1–4, with Kriging
/// believer and constant-liar fantasies alike), so 2 is an opt-in.
pub const DEFAULT_BATCH: usize = 1;

/// The allowed `batch` values (points per round after the initial design, which is one round
/// of its own): more than this gains nothing on the machines the tool targets and leaves EGO
/// proposing mostly on fantasies.
pub const BATCH_RANGE: std::ops::RangeInclusive<usize> = 1..=8;

fn default_batch() -> usize {
    DEFAULT_BATCH
}

/// `batch` of a study file, checked against [`BATCH_RANGE`].
pub(super) fn check_batch(batch: usize) -> Result<usize, StudyError> {
    if BATCH_RANGE.contains(&batch) {
        Ok(batch)
    } else {
        Err(StudyError::Invalid(format!(
            "batch = {batch}: the points evaluated together per EGO round after the initial design must be {}–{}",
            BATCH_RANGE.start(),
            BATCH_RANGE.end()
        )))
    }
}

/// What every kind of study says alike. In a study file these are keys of the study itself
/// (`"seed": 1, "guard": {...}, "robust": {...}, "batch": 2`), each optional.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyOptions {
    /// The EGO seed (default 0); the three-step process derives each step's seed from it.
    pub seed: u64,
    /// Guard metrics (default: on); the guard set excludes the study's own metrics.
    pub guard: GuardSpec,
    /// Robust tuning: minimise a quantile of J over vehicle variants (default: off, J of the
    /// nominal car). In the three-step process it applies to every EGO step, not to the eq. 7
    /// weights, which stay nominal.
    pub robust: Option<RobustSpec>,
    /// Points EGO proposes per round (in every step), evaluated in parallel ([`BATCH_RANGE`],
    /// default [`DEFAULT_BATCH`]).
    pub batch: usize,
}

impl Default for StudyOptions {
    /// What a study file that names none of them gets.
    fn default() -> Self {
        Self {
            seed: 0,
            guard: GuardSpec::default(),
            robust: None,
            batch: DEFAULT_BATCH,
        }
    }
}

/// Declares the study specs: each as written, plus `pub options: StudyOptions`, and its file
/// form in `mod file` with the spec's own fields and then the keys of [`StudyOptions`] at the
/// same level, unknown keys refused, converted both ways.
///
/// Why not `#[serde(flatten)]`: serde cannot refuse unknown keys of a struct that flattens
/// another (`deny_unknown_fields` does not work with `flatten`), and its flattened messages
/// differ. The file forms are the structs the specs were before [`StudyOptions`], under the
/// same names (serde's messages name them: "expected struct ThreeStepSpec with 14 elements"),
/// so study files read and write, and fail, exactly as before. The keys of [`StudyOptions`],
/// their defaults and their order are spelled out once, here.
macro_rules! study_specs {
    ($(
        $(#[$spec_attr:meta])*
        pub struct $spec:ident {
            $(
                $(#[doc = $doc:literal])*
                $(#[serde($($serde:tt)*)])*
                pub $field:ident : $ty:ty,
            )*
        }
    )*) => {
        $(
            $(#[$spec_attr])*
            #[derive(Debug, Clone, PartialEq)]
            pub struct $spec {
                $( $(#[doc = $doc])* pub $field: $ty, )*
                /// Seed, guard, robust tuning and batch (keys of the study itself in its file).
                pub options: StudyOptions,
            }

            impl From<file::$spec> for $spec {
                fn from(f: file::$spec) -> Self {
                    Self {
                        $( $field: f.$field, )*
                        options: StudyOptions {
                            seed: f.seed,
                            guard: f.guard,
                            robust: f.robust,
                            batch: f.batch,
                        },
                    }
                }
            }

            impl From<$spec> for file::$spec {
                fn from(s: $spec) -> Self {
                    let StudyOptions { seed, guard, robust, batch } = s.options;
                    Self { $( $field: s.$field, )* seed, guard, robust, batch }
                }
            }

            // What `#[serde(from = "…", into = "…")]` would generate: those take the type as a
            // string literal, which a macro cannot build from `$spec`.
            impl Serialize for $spec {
                fn serialize<S>(&self, serializer: S) -> Result<S::Ok, S::Error>
                where
                    S: serde::Serializer,
                {
                    file::$spec::from(self.clone()).serialize(serializer)
                }
            }

            impl<'de> Deserialize<'de> for $spec {
                fn deserialize<D>(deserializer: D) -> Result<Self, D::Error>
                where
                    D: serde::Deserializer<'de>,
                {
                    file::$spec::deserialize(deserializer).map(Self::from)
                }
            }
        )*

        /// The specs as their files spell them (see `study_specs!`).
        mod file {
            use super::*;
            $(
                #[derive(Clone, Serialize, Deserialize)]
                #[serde(deny_unknown_fields)]
                pub struct $spec {
                    $( $(#[serde($($serde)*)])* pub $field: $ty, )*
                    #[serde(default)]
                    pub seed: u64,
                    #[serde(default)]
                    pub guard: GuardSpec,
                    #[serde(default, skip_serializing_if = "Option::is_none")]
                    pub robust: Option<RobustSpec>,
                    #[serde(default = "default_batch")]
                    pub batch: usize,
                }
            )*
        }
    };
}

study_specs! {
    /// One EGO optimisation: parameters, weighted metrics, evaluation budget.
    pub struct OptimisationSpec {
        #[serde(default)]
        pub name: String,
        pub params: Vec<ParamSpec>,
        pub metrics: Vec<MetricWeight>,
        /// Evaluations in all, initial design included (guard checks come on top).
        pub budget: usize,
    }

    /// The seed's three-step process.
    pub struct ThreeStepSpec {
        /// The metrics (seed: torque deadband T9, torque build-up T10, friction feel T1).
        pub metrics: Vec<String>,
        /// The BST parameters of steps i–ii (seed: A and B of curve V5).
        pub bst: Vec<ParamSpec>,
        /// Index in `bst` of the parameter the eq. 7 weights differentiate by (seed: A).
        pub weight_param: usize,
        /// Relative finite-difference step of eq. 7, as a fraction of that parameter's range.
        pub weight_step: f64,
        /// The "next" parameter(s) of the global step, when the study fixes them (the seed's
        /// own run: active damping). Empty = chosen from `next_candidates` by their effect.
        #[serde(default)]
        pub next: Vec<ParamSpec>,
        /// When `next` is empty: the parameters the global step chooses from, by a
        /// one-at-a-time sensitivity table at the multi step's optimum (see
        /// [`GlobalChoice`](super::GlobalChoice)).
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        pub next_candidates: Vec<ParamSpec>,
        /// At most this many of `next_candidates` are chosen (1–3, default 3).
        #[serde(default = "default_next_max")]
        pub next_max: usize,
        pub budget_single: usize,
        pub budget_multi: usize,
        pub budget_global: usize,
    }
}

impl ThreeStepSpec {
    /// The paper's process on T9, T10, T1 over (A, B) of V5 in [`tuning_bst_space`], then the
    /// global step over the ECU gains of [`global_candidate_space`] that move the metrics
    /// still outside the most. 80 evaluations a single step: the wider box's feasible valley
    /// (A falls as B rises) is narrow; 24 left the T1 and T10 single steps outside, 60 the T1
    /// step 0.0007 N·m outside.
    pub fn paper() -> Self {
        Self {
            metrics: vec!["T9".into(), "T10".into(), "T1".into()],
            bst: tuning_bst_space(PAPER_BST_CURVE),
            weight_param: 0,
            weight_step: 0.02,
            next: Vec::new(),
            next_candidates: global_candidate_space(),
            next_max: default_next_max(),
            budget_single: 80,
            budget_multi: 45,
            budget_global: 30,
            options: StudyOptions {
                seed: 1,
                ..StudyOptions::default()
            },
        }
    }
}

/// A study file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum StudySpec {
    Optimisation(OptimisationSpec),
    ThreeStep(ThreeStepSpec),
}

impl StudySpec {
    /// Seed, guard, robust tuning and batch of either kind.
    pub fn options(&self) -> &StudyOptions {
        match self {
            StudySpec::Optimisation(o) => &o.options,
            StudySpec::ThreeStep(t) => &t.options,
        }
    }
}
