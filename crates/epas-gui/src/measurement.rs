//! A measured run in the GUI (File → Open measurement…): the file is read, matched to a plan
//! case and its plot series prepared in a background job ([`MeasurementJobs`]), once per file;
//! the correlation with the simulated case ([`correlate`]) is recomputed in a background job
//! from each new evaluation's trace of that case (the same per-run extraction on both sides as
//! `epas-tuner correlate`). Free of egui, so it can be unit-tested; the session
//! ([`crate::session`]) keeps the open run.
//!
//! The GUI's seam to `epas_io::measured` and `epas_optimise::correlation`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use epas_core::evaluation::{Evaluation, groups_for_metric};
use epas_core::manoeuvre::plan::CaseInfo;
use epas_core::setup::{Setup, TestPlan};
use epas_core::sim::{Trace, ch};
use epas_io::measured::{self, mapping::ChannelMap};
use epas_optimise::correlation::{
    RunCorrelation, case_params, choose_case, compare, condition_run, find_cases,
};

use crate::plot_data::{PlotData, RAMP_CASE, WEAVE_CASE, weave_hysteresis, xy_series};
use crate::session::job::Job;
use crate::session::repaint::Repaint;

/// The measured values of an open measurement's run, by metric id (only the metrics the bars
/// read from that run's case).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MeasuredMarkers {
    /// The plan case the run was matched to.
    pub case: String,
    pub values: BTreeMap<String, f64>,
}

/// A measured run, read and matched to the plan.
#[derive(Debug, Clone)]
pub struct LoadedMeasurement {
    pub path: PathBuf,
    /// The file name (labels, legends).
    pub label: String,
    pub trace: Arc<Trace>,
    /// The plan the run was matched against.
    pub plan: TestPlan,
    /// The plan cases it may be, best first (several only for a sine-with-dwell series, whose
    /// amplitude only the simulation knows: [`correlate`] picks among them).
    pub candidates: Vec<CaseInfo>,
    /// The measured series the plots draw over the simulated ones, in the simulated runs' own
    /// [`PlotData`]: the hysteresis when the run is the [`WEAVE_CASE`], the ramp plots when it
    /// is the [`RAMP_CASE`]; the other fields stay empty.
    pub plots: PlotData,
}

impl LoadedMeasurement {
    /// The case the run was matched to (the first candidate; for an SWD series the one
    /// [`correlate`] chose is in its result).
    pub fn case_id(&self) -> &str {
        self.candidates.first().map_or("", |c| c.id.as_str())
    }
}

/// Reads `path` (MDF4 by its extension `.mf4`/`.mdf`, else CSV; channels by their own names)
/// and matches it to a case of `plan`. The error is the library's message.
pub fn load(path: &Path, plan: &TestPlan) -> Result<LoadedMeasurement, String> {
    let trace = measured::read_file(path, &ChannelMap::default()).map_err(|e| e.to_string())?;
    prepare(path, Arc::new(trace), plan)
}

/// Matches an already read run to a case of `plan` and prepares its plot series.
pub fn prepare(
    path: &Path,
    trace: Arc<Trace>,
    plan: &TestPlan,
) -> Result<LoadedMeasurement, String> {
    let label = path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    let candidates =
        find_cases(plan, &trace, None, &path.display().to_string()).map_err(|e| e.to_string())?;
    // The overlay shows the run as its metrics see it: offsets removed and sensor noise
    // filtered (docs/metrics.md 2.3). A run that cannot be conditioned is drawn as read; its
    // metrics are refused with the reason in the correlation table.
    let conditioned = candidates
        .first()
        .and_then(|c| condition_run(&trace, c.kind).ok())
        .map(|(t, _)| t);
    let shown: &Trace = conditioned.as_ref().unwrap_or(&trace);
    let mut plots = PlotData::default();
    let name = format!("measured {label}");
    match candidates.first().map(|c| c.id.as_str()) {
        Some(WEAVE_CASE) => match weave_hysteresis(shown, plan, &name) {
            Ok((series, window)) => {
                plots.hysteresis = Some(series);
                plots.hysteresis_window = Some(window);
            }
            Err(why) => plots.hysteresis_refusal = Some(why),
        },
        Some(RAMP_CASE) => {
            plots.ramp_swt_vs_ay = xy_series(shown, ch::AY_G, ch::SWT_NM, &name);
            plots.ramp_swt_vs_swa = xy_series(shown, ch::SWA_DEG, ch::SWT_NM, &name);
        }
        _ => {}
    }
    Ok(LoadedMeasurement {
        path: path.to_path_buf(),
        label,
        trace,
        plan: plan.clone(),
        candidates,
        plots,
    })
}

/// The correlation of a measured run with one evaluation of one setup.
#[derive(Debug, Clone)]
pub struct ShownCorrelation {
    pub run: RunCorrelation,
    /// The plan case group the run belongs to (which bars get a measured marker).
    pub group: String,
    /// The setup whose simulated trace was compared.
    pub setup: Arc<Setup>,
    /// True when a newer evaluation of the working setup arrived without the case (a quick
    /// pass that does not run it): the simulated side is the previous run's until the full pass.
    pub stale: bool,
    /// The measured values the metric bars mark ([`bar_markers`]).
    pub markers: MeasuredMarkers,
}

/// The measured values the metric bars mark: the metrics of the run that the bars read from
/// its case group (a measured weave OC-100-ay3 marks the weave metrics; a run of another weave
/// case marks none, since the bars show OC-100-ay3's).
pub fn bar_markers(run: &RunCorrelation, group: &str) -> MeasuredMarkers {
    let values: BTreeMap<String, f64> = run
        .metrics
        .iter()
        .filter(|m| groups_for_metric(&m.id).iter().any(|g| g == group))
        .filter_map(|m| m.measured.map(|v| (m.id.clone(), v)))
        .collect();
    MeasuredMarkers {
        case: run.case.clone(),
        values,
    }
}

/// Compares `measured` with the simulated trace of its case in `evaluation` (of `setup`): the
/// CLI's `correlate` without its simulation. Err when the evaluation has no trace of any of
/// the candidate cases (not run in this pass, or failed).
pub fn correlate(
    measured: &LoadedMeasurement,
    evaluation: &Evaluation,
    setup: &Arc<Setup>,
) -> Result<ShownCorrelation, String> {
    let simulated: BTreeMap<String, Result<Arc<Trace>, String>> = measured
        .candidates
        .iter()
        .filter_map(|c| {
            let outcome = evaluation.cases.iter().find(|o| o.id == c.id)?;
            let trace = outcome.trace.clone().ok_or_else(|| {
                outcome
                    .error
                    .clone()
                    .unwrap_or_else(|| "no trace".to_owned())
            });
            Some((c.id.clone(), trace))
        })
        .collect();
    if !simulated.values().any(Result::is_ok) {
        let ids: Vec<&str> = measured.candidates.iter().map(|c| c.id.as_str()).collect();
        let why = simulated
            .values()
            .find_map(|r| r.as_ref().err().cloned())
            .map_or_else(
                || "it was not run".to_owned(),
                |e| format!("it failed: {e}"),
            );
        return Err(format!(
            "no simulated trace of {} in this evaluation: {why}",
            ids.join(", ")
        ));
    }
    let case = choose_case(&measured.trace, &measured.candidates, &simulated);
    let Some(Ok(sim)) = simulated.get(&case.id) else {
        return Err(format!("no simulated trace of {}", case.id));
    };
    let params = case_params(&setup.test_plan, case);
    let run = compare(
        &measured.label,
        case,
        &params,
        sim,
        &measured.trace,
        &setup.metric_options,
    );
    Ok(ShownCorrelation {
        markers: bar_markers(&run, &case.group),
        run,
        group: case.group.clone(),
        setup: setup.clone(),
        stale: false,
    })
}

/// What a [`MeasurementJobs`] job answers.
pub enum JobAnswer {
    /// A file read and matched ([`MeasurementJobs::open`]), or an open run matched against
    /// another plan ([`MeasurementJobs::rematch`]).
    Loaded {
        result: Result<LoadedMeasurement, String>,
        rematch: bool,
    },
    /// A correlation with one evaluation ([`MeasurementJobs::correlate`]).
    Correlated {
        result: Result<ShownCorrelation, String>,
    },
}

/// The background [`Job`]s of the measurement: reading and matching files, and the comparisons
/// with each new evaluation (tens of milliseconds for a 1 kHz simulated weave: too long for the
/// UI thread). The newest job of each kind wins ([`Job::replace`]); older answers are dropped.
#[derive(Default)]
pub struct MeasurementJobs {
    /// The file being read or re-matched: the job's own error (a panic, no thread) outside,
    /// the library's answer inside, since a failed re-match reads as a plan mismatch only
    /// when the library said so.
    load: Job<Result<LoadedMeasurement, String>>,
    /// Whether the pending load is a re-match of the open run.
    rematch: bool,
    compare: Job<ShownCorrelation>,
}

/// Names the measurement's threads and their errors.
const WHAT: &str = "measurement";

impl MeasurementJobs {
    /// Reads `path` and matches it against `plan` in the background.
    pub fn open(&mut self, path: &Path, plan: TestPlan, repaint: Repaint) {
        let path = path.to_path_buf();
        self.rematch = false;
        self.load
            .replace(WHAT, repaint, move |_, _| Ok(load(&path, &plan)));
    }

    /// Matches an open run against another `plan` (a preset with another test plan).
    pub fn rematch(&mut self, open: &LoadedMeasurement, plan: TestPlan, repaint: Repaint) {
        let (path, trace) = (open.path.clone(), open.trace.clone());
        self.rematch = true;
        self.load
            .replace(WHAT, repaint, move |_, _| Ok(prepare(&path, trace, &plan)));
    }

    /// Compares `measured` with its case in `evaluation` of `setup` ([`correlate`]).
    pub fn correlate(
        &mut self,
        measured: Arc<LoadedMeasurement>,
        evaluation: Arc<Evaluation>,
        setup: Arc<Setup>,
        repaint: Repaint,
    ) {
        self.compare.replace(WHAT, repaint, move |_, _| {
            correlate(&measured, &evaluation, &setup)
        });
    }

    /// Forgets the pending file (its answer will be dropped).
    pub fn cancel_load(&mut self) {
        self.load.forget();
    }

    /// Forgets the pending comparison (the measurement it was for is gone).
    pub fn cancel_compare(&mut self) {
        self.compare.forget();
    }

    /// True while the newest file has not answered.
    pub fn is_loading(&self) -> bool {
        self.load.is_running()
    }

    /// True while the newest comparison has not answered.
    pub fn is_comparing(&self) -> bool {
        self.compare.is_running()
    }

    /// The answers of the newest jobs that arrived since the last call (a replaced or
    /// forgotten job never answers): a comparison before a file, so that a comparison of the
    /// run a new file replaces is never shown with the new one.
    pub fn poll(&mut self) -> Vec<JobAnswer> {
        let mut out = Vec::new();
        if let Some(result) = self.compare.poll_result() {
            out.push(JobAnswer::Correlated { result });
        }
        if let Some(result) = self.load.poll_result() {
            out.push(match result {
                Ok(result) => JobAnswer::Loaded {
                    result,
                    rematch: self.rematch,
                },
                // The job itself failed: reported as a file that could not be opened.
                Err(why) => JobAnswer::Loaded {
                    result: Err(why),
                    rematch: false,
                },
            });
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot_data::weave_run_evaluation;

    fn fixture() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/measured/oc100.csv")
    }

    fn setup() -> Setup {
        crate::backend::default_setup().expect("embedded preset")
    }

    #[test]
    fn the_fixture_matches_the_weave_and_gets_its_steady_loop() {
        let setup = setup();
        let m = load(&fixture(), &setup.test_plan).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(m.case_id(), WEAVE_CASE);
        assert_eq!(m.label, "oc100.csv");
        let series = m.plots.hysteresis.as_ref().expect("a measured loop");
        assert_eq!(series.name, "measured oc100.csv");
        assert!(series.points.len() > 100, "{}", series.points.len());
        assert!(m.plots.hysteresis_window.is_some_and(|w| w.cycles >= 4));
        assert!(m.plots.ramp_swt_vs_ay.is_none());
    }

    #[test]
    fn the_measurement_against_itself_correlates_at_zero_and_marks_the_weave_bars() {
        let setup = Arc::new(setup());
        let m = load(&fixture(), &setup.test_plan).unwrap_or_else(|e| panic!("{e}"));
        // The "simulated" case is the measured trace itself: every difference is 0.
        let evaluation = weave_run_evaluation(&setup.name, m.trace.clone());
        let shown = correlate(&m, &evaluation, &setup).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(shown.run.case, WEAVE_CASE);
        assert_eq!(shown.run.rms_relative, Some(0.0));
        let markers = &shown.markers;
        assert!(markers.values.contains_key("T1"), "{markers:?}");
        assert!(
            markers
                .values
                .keys()
                .all(|id| groups_for_metric(id) == [WEAVE_CASE])
        );
        // Without the case in the evaluation: a reason, no panic.
        let empty = Evaluation {
            cases: Vec::new(),
            ..evaluation
        };
        let why = correlate(&m, &empty, &setup).err().unwrap_or_default();
        assert!(why.contains(WEAVE_CASE) && why.contains("not run"), "{why}");
    }

    #[test]
    fn a_left_ramp_at_100_gets_the_ramp_series_and_no_loop() {
        // SWA rising from rest to the left: no crossings, so a ramp; 100 km/h, first steer left.
        let n = 2000;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
        let swa: Vec<f64> = t.iter().map(|t| 4.0 * t).collect();
        let ay: Vec<f64> = swa.iter().map(|a| (a / 60.0).min(0.6)).collect();
        let swt: Vec<f64> = ay.iter().map(|a| 0.5 + 3.0 * a).collect();
        let trace = Trace::from_columns(vec![
            (ch::T_S.into(), t),
            (ch::SWA_DEG.into(), swa),
            (ch::SWT_NM.into(), swt),
            (ch::AY_G.into(), ay),
            (ch::SPEED_KPH.into(), vec![100.0; n]),
        ]);
        let setup = setup();
        let m = prepare(Path::new("ramp.csv"), Arc::new(trace), &setup.test_plan)
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(m.case_id(), RAMP_CASE);
        assert!(m.plots.hysteresis.is_none() && m.plots.hysteresis_refusal.is_none());
        let swt_ay = m.plots.ramp_swt_vs_ay.as_ref().expect("SWT over ay");
        assert_eq!(swt_ay.name, "measured ramp.csv");
        assert_eq!(swt_ay.points.len(), n);
        assert!(m.plots.ramp_swt_vs_swa.is_some());
    }

    #[test]
    fn a_bad_file_gives_the_library_message() {
        let setup = setup();
        let missing = Path::new("/nonexistent/run.csv");
        let why = load(missing, &setup.test_plan).err().unwrap_or_default();
        assert!(why.contains("/nonexistent/run.csv"), "{why}");
        // A CSV read as MDF4 by its extension.
        let dir = std::env::temp_dir().join(format!("epas-measurement-{}", std::process::id()));
        let _ = std::fs::create_dir_all(&dir);
        let fake = dir.join("run.mf4");
        let _ = std::fs::copy(fixture(), &fake);
        let why = load(&fake, &setup.test_plan).err().unwrap_or_default();
        assert!(why.contains("cannot read as MDF4"), "{why}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
