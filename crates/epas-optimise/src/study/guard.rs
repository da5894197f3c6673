//! The guard of a study ([`super::GuardSpec`]): the guard set, fixed once from the start setup;
//! a step's split of it into guards read for free from the step's own case groups and guards
//! re-checked on other groups; and the guards a point loses, with their penalty.

use super::{GuardMetric, Runner, StudyError};
use epas_core::evaluation::{
    EvalError, EvalOptions, Evaluation, groups_for_metric, groups_for_metrics,
};
use epas_core::setup::{Setup, Target};

/// The penalty of a guard metric that was refused: a refusal is infeasible, never zero
/// (docs/metrics.md §7), and 1.0 is an excursion of a whole range width.
pub const REFUSED_GUARD_PENALTY: f64 = 1.0;

/// The guards `eval` shows lost, with their penalty: Σ e for those outside their target,
/// [`REFUSED_GUARD_PENALTY`] for each refused (or absent) one.
pub(super) fn lost_guards<'g>(
    guards: impl IntoIterator<Item = &'g (String, Target)>,
    eval: Option<&Evaluation>,
) -> (Vec<String>, f64) {
    let mut lost = Vec::new();
    let mut penalty = 0.0;
    for (id, target) in guards {
        let value = eval
            .and_then(|e| e.metrics.iter().find(|m| &m.id == id))
            .and_then(|m| m.value);
        match value {
            Some(v) if target.contains(v) => {}
            Some(v) => {
                lost.push(id.clone());
                penalty += target.excursion(v);
            }
            None => {
                lost.push(id.clone());
                penalty += REFUSED_GUARD_PENALTY;
            }
        }
    }
    (lost, penalty)
}

/// A step's view of the guard set. Guards read from the groups the step runs anyway are
/// checked on every candidate; the rest only on a would-be best, on the groups they need
/// beyond the step's own.
pub(super) struct StepGuards {
    /// Read from the step's own case groups.
    free: Vec<(String, Target)>,
    /// Needing groups the step does not run.
    checked: Vec<(String, Target)>,
    /// The groups `checked` needs beyond the step's own.
    groups: Vec<String>,
}

impl StepGuards {
    /// `guards` split for a step on the metrics `ids`.
    pub(super) fn for_step(guards: &[(String, Target)], ids: &[String]) -> Self {
        let step_groups = groups_for_metrics(ids);
        let (free, checked): (Vec<(String, Target)>, Vec<_>) =
            guards.iter().cloned().partition(|(id, _)| {
                groups_for_metric(id)
                    .iter()
                    .all(|g| step_groups.contains(g))
            });
        let groups: Vec<String> = groups_for_metrics(
            &checked
                .iter()
                .map(|(id, _)| id.as_str())
                .collect::<Vec<_>>(),
        )
        .into_iter()
        .filter(|g| !step_groups.contains(g))
        .collect();
        Self {
            free,
            checked,
            groups,
        }
    }
}

/// The guards a point was found to lose.
#[derive(Default)]
pub(super) struct PointGuards {
    /// Outside their target or refused.
    pub(super) lost: Vec<String>,
    /// Σ e over `lost` (see [`lost_guards`]).
    pub(super) penalty: f64,
    /// Whether the point was re-evaluated on the checked guards' groups.
    pub(super) checked: bool,
}

impl Runner<'_> {
    /// A guard evaluation of `setup`: on `groups`, or the whole plan for `None`.
    pub(super) fn evaluate_for_guards(
        &mut self,
        setup: &Setup,
        groups: Option<Vec<String>>,
    ) -> Result<Evaluation, EvalError> {
        self.evaluations += 1;
        self.guard.evaluations += 1;
        let options = EvalOptions {
            only_groups: groups,
            cancel: self.cancel.clone(),
            ..self.base_options.clone()
        };
        (self.evaluator)(setup, &options, &|_| {})
    }

    /// Fixes the guard set: the start setup on the whole plan; every metric with a target that
    /// is within it there, other than `study_metrics`.
    pub(super) fn init_guards(
        &mut self,
        setup: &Setup,
        study_metrics: &[String],
    ) -> Result<(), StudyError> {
        self.guard.enabled = true;
        let start = match self.evaluate_for_guards(setup, None) {
            Ok(e) => e,
            Err(EvalError::Cancelled) => {
                // The steps see the flag and return at once.
                self.stopped = true;
                return Ok(());
            }
            Err(e) => {
                return Err(StudyError::Guard(format!(
                    "the start setup could not be evaluated: {e}"
                )));
            }
        };
        for m in &start.metrics {
            let Some(target) = setup.targets.get(&m.id) else {
                continue;
            };
            if study_metrics.contains(&m.id) {
                continue;
            }
            match m.value {
                Some(v) if target.contains(v) => {
                    self.guards.push((m.id.clone(), target.clone()));
                    self.guard.metrics.push(GuardMetric {
                        id: m.id.clone(),
                        start_value: v,
                        target_min: target.lower(),
                        target_max: target.upper(),
                    });
                }
                _ => self.guard.outside_at_start.push(m.id.clone()),
            }
        }
        Ok(())
    }

    /// The guards a point loses. `evaluated` is its cost and evaluation at the setup
    /// `candidate` (`None`: it has none, and loses nothing). The free guards are always read;
    /// the checked ones only when the point would become the step's new best (its cost below
    /// `best`) and is not `known_feasible`. `None` when that re-check was cancelled: the
    /// point decides nothing and is not told.
    pub(super) fn point_guards(
        &mut self,
        guards: &StepGuards,
        evaluated: Option<(f64, &Evaluation, &Setup)>,
        best: Option<f64>,
        known_feasible: bool,
    ) -> Option<PointGuards> {
        let mut point = PointGuards::default();
        if let Some((c, e, s)) = evaluated {
            (point.lost, point.penalty) = lost_guards(&guards.free, Some(e));
            let would_be_best = best.is_none_or(|b| c < b);
            if point.lost.is_empty()
                && would_be_best
                && !guards.checked.is_empty()
                && !known_feasible
            {
                point.checked = true;
                let recheck = self.evaluate_for_guards(s, Some(guards.groups.clone()));
                if matches!(recheck, Err(EvalError::Cancelled)) {
                    return None;
                }
                // A failed re-check leaves every checked guard refused.
                (point.lost, point.penalty) = lost_guards(&guards.checked, recheck.ok().as_ref());
            }
        }
        Some(point)
    }
}
