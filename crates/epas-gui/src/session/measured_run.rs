//! The open measured run (File → Open measurement…): read and matched to a plan case on a
//! helper thread, then compared with the newest evaluation of its case each time a pass
//! arrives (never per frame), re-matched when the evaluated test plan changes. The reading,
//! matching and comparing themselves are [`crate::measurement`]'s.

use std::path::Path;
use std::sync::Arc;

use epas_core::setup::{Setup, TestPlan};

use super::Session;
use crate::measurement::{JobAnswer, LoadedMeasurement, ShownCorrelation};
use crate::plot_data::PreparedEvaluation;

/// The open measured run and its correlation with the latest evaluation of its case.
pub(super) struct OpenMeasurement {
    loaded: Arc<LoadedMeasurement>,
    correlation: Option<ShownCorrelation>,
    /// Why there is no up-to-date correlation (the case failed, or matches no plan case).
    problem: Option<String>,
    /// The plan a re-match was asked for: not asked again while that plan is evaluated.
    rematch_for: Option<TestPlan>,
    /// The setup whose comparison is running on the helper thread.
    comparing_for: Option<Arc<Setup>>,
}

impl OpenMeasurement {
    fn new(loaded: LoadedMeasurement) -> Self {
        Self {
            loaded: Arc::new(loaded),
            correlation: None,
            problem: None,
            rematch_for: None,
            comparing_for: None,
        }
    }

    /// Marks the shown correlation as the previous run's.
    fn mark_stale(&mut self) {
        if let Some(c) = &mut self.correlation {
            c.stale = true;
        }
    }
}

/// The same setup: the same shared value, or equal.
fn same_setup(a: &Arc<Setup>, b: &Arc<Setup>) -> bool {
    Arc::ptr_eq(a, b) || a == b
}

impl Session {
    /// The open measured run, once read and matched to a plan case.
    pub fn measurement(&self) -> Option<&LoadedMeasurement> {
        self.measurement.as_ref().map(|m| m.loaded.as_ref())
    }

    /// The open measurement's correlation with the latest evaluation of its case.
    pub fn correlation(&self) -> Option<&ShownCorrelation> {
        self.measurement
            .as_ref()
            .and_then(|m| m.correlation.as_ref())
    }

    /// Why the open measurement has no up-to-date correlation.
    pub fn measurement_problem(&self) -> Option<&str> {
        self.measurement.as_ref().and_then(|m| m.problem.as_deref())
    }

    /// True while a measured file is being read and matched.
    pub fn is_loading_measurement(&self) -> bool {
        self.measurement_jobs.is_loading() || self.pending_measurement.is_some()
    }

    /// True while the open measurement is being compared with a new evaluation.
    pub fn is_correlating(&self) -> bool {
        self.measurement_jobs.is_comparing()
    }

    /// Opens a measured run (CSV, or MDF4 by its extension `.mf4`/`.mdf`), read and matched to
    /// a plan case on a helper thread. When it arrives it replaces the open one and is compared
    /// with the latest evaluation of its case; an error (unreadable file, missing channel, no
    /// matching case) goes to the messages and the open measurement stays.
    pub fn open_measurement(&mut self, path: &Path) {
        if !self.started {
            // Before the start there is no window to wake when it arrives.
            self.pending_measurement = Some(path.to_path_buf());
            return;
        }
        self.measurement_jobs
            .open(path, self.setup.test_plan.clone(), self.repaint.clone());
    }

    /// Closes the measured run (and forgets one still being read).
    pub fn close_measurement(&mut self) {
        self.measurement_jobs.cancel_load();
        self.measurement_jobs.cancel_compare();
        self.pending_measurement = None;
        if let Some(open) = self.measurement.take() {
            self.messages
                .info(format!("Closed the measurement {}.", open.loaded.label));
        }
    }

    /// Picks up the measurement helper threads' answers.
    pub fn poll_measurement(&mut self) {
        for answer in self.measurement_jobs.poll() {
            match answer {
                JobAnswer::Loaded { result, rematch } => {
                    self.on_measurement_loaded(result, rematch)
                }
                JobAnswer::Correlated { result } => self.on_correlated(result),
            }
        }
    }

    fn on_measurement_loaded(&mut self, result: Result<LoadedMeasurement, String>, rematch: bool) {
        match result {
            Ok(loaded) => {
                let verb = if rematch { "Re-matched" } else { "Opened" };
                let plotted =
                    loaded.plots.hysteresis.is_some() || loaded.plots.ramp_swt_vs_ay.is_some();
                self.messages.info(format!(
                    "{verb} the measurement {}: case {} ({}).",
                    loaded.label,
                    loaded.case_id(),
                    if plotted {
                        "drawn over its plot, compared in the correlation table"
                    } else {
                        "not a plotted case: compared in the correlation table"
                    }
                ));
                // A comparison of the previous run is of no use now.
                self.measurement_jobs.cancel_compare();
                self.measurement = Some(OpenMeasurement::new(loaded));
                self.refresh_correlation();
            }
            Err(e) if !rematch => {
                self.messages
                    .error(format!("Could not open the measurement: {e}"));
            }
            Err(e) => {
                let label = self
                    .measurement
                    .as_ref()
                    .map_or_else(String::new, |m| format!(" {}", m.loaded.label));
                self.messages.error(format!(
                    "The measurement{label} matches no case of the evaluated test plan: {e}"
                ));
                if let Some(open) = &mut self.measurement {
                    open.correlation = None;
                    open.problem = Some(e);
                }
            }
        }
    }

    fn on_correlated(&mut self, result: Result<ShownCorrelation, String>) {
        let newest = self.results.latest_pass.as_ref().map(|r| r.setup.clone());
        let Some(open) = &mut self.measurement else {
            return;
        };
        open.comparing_for = None;
        match result {
            Ok(mut c) => {
                c.stale = newest.is_some_and(|n| !same_setup(&c.setup, &n));
                open.correlation = Some(c);
            }
            Err(why) => {
                open.mark_stale();
                open.problem = Some(why);
            }
        }
    }

    /// Compares the open measurement with the newest evaluation that has its case: the latest
    /// pass, else the latest full evaluation (the table then says it is the previous run's).
    /// Runs when a pass or a measurement arrives, never per frame; the comparison itself runs
    /// on a helper thread. When the evaluated test plan is not the one the run was matched
    /// with, the run is re-matched in the background first.
    pub(super) fn refresh_correlation(&mut self) {
        let Some(open) = &mut self.measurement else {
            return;
        };
        let mut sources: Vec<&PreparedEvaluation> = Vec::new();
        for r in [
            self.results.latest_pass.as_ref(),
            self.results.full.as_ref(),
        ]
        .into_iter()
        .flatten()
        {
            if !sources
                .iter()
                .any(|s| Arc::ptr_eq(&s.evaluation, &r.evaluation))
            {
                sources.push(r);
            }
        }
        let Some(newest) = sources.first().copied() else {
            return;
        };
        if newest.setup.test_plan != open.loaded.plan {
            if open.rematch_for.as_ref() != Some(&newest.setup.test_plan) {
                open.rematch_for = Some(newest.setup.test_plan.clone());
                self.measurement_jobs.rematch(
                    &open.loaded,
                    newest.setup.test_plan.clone(),
                    self.repaint.clone(),
                );
            }
            open.mark_stale();
            return;
        }
        let newest_is_full = self
            .results
            .full
            .as_ref()
            .is_some_and(|f| Arc::ptr_eq(&f.evaluation, &newest.evaluation));
        open.problem = missing_case_problem(&open.loaded, newest, newest_is_full);
        let Some(source) = sources.into_iter().find(|r| has_case(&open.loaded, r)) else {
            open.mark_stale();
            return;
        };
        let stale = !same_setup(&source.setup, &newest.setup);
        if let Some(c) = &mut open.correlation
            && same_setup(&c.setup, &source.setup)
        {
            // Already compared with this setup's run of the case.
            c.stale = stale;
            return;
        }
        open.mark_stale();
        if open
            .comparing_for
            .as_ref()
            .is_some_and(|p| same_setup(p, &source.setup))
        {
            return;
        }
        open.comparing_for = Some(source.setup.clone());
        self.measurement_jobs.correlate(
            open.loaded.clone(),
            source.evaluation.clone(),
            source.setup.clone(),
            self.repaint.clone(),
        );
    }
}

/// True when `r` evaluated the plan the run was matched with and has a trace of its case.
fn has_case(loaded: &LoadedMeasurement, r: &PreparedEvaluation) -> bool {
    r.setup.test_plan == loaded.plan
        && r.evaluation
            .cases
            .iter()
            .any(|c| c.trace.is_some() && loaded.candidates.iter().any(|k| k.id == c.id))
}

/// Why the newest evaluation cannot be compared: a full evaluation without a trace of the
/// case failed it (say why). A quick pass without it just does not run it; the table waits
/// for the full pass.
fn missing_case_problem(
    loaded: &LoadedMeasurement,
    newest: &PreparedEvaluation,
    newest_is_full: bool,
) -> Option<String> {
    (newest_is_full && !has_case(loaded, newest)).then(|| {
        let ids: Vec<&str> = loaded.candidates.iter().map(|c| c.id.as_str()).collect();
        let why = newest
            .evaluation
            .cases
            .iter()
            .filter(|c| ids.contains(&c.id.as_str()))
            .find_map(|c| c.error.clone())
            .unwrap_or_else(|| "it did not run".to_owned());
        format!("The simulated case {} has no trace: {why}", ids.join(", "))
    })
}
