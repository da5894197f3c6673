//! The GUI's [`Session`] without a window: edits, undo/redo, the dirty state and the debounced
//! autosave (time passed in, so nothing sleeps for the debounce), the generic background
//! [`Job`], and a session that stays usable after a job failed. The evaluations run on the
//! synthetic core of this package.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use epas_tuner::evaluation::Cancel;
use epas_tuner::gui::backend::{
    Backend, StudyOutcome, StudyProgress, StudyRequest, StudyRunner, default_setup,
};
use epas_tuner::gui::persist::{AppPaths, Autosave};
use epas_tuner::gui::session::{AUTOSAVE_DELAY, Job, JobEnd, JobEvent, JobState, Repaint, Session};
use epas_tuner::setup::Setup;
use epas_tuner_gui_tests::{Synthetic, synthetic_friction_feel};

/// Long enough for any background thread here on a loaded machine.
const TIMEOUT: Duration = Duration::from_secs(60);

/// A fresh folder for one test's state and autosave files (never the real home).
fn temp_dir(test: &str) -> PathBuf {
    epas_tuner_gui_tests::test_dir("epas-session-tests", test)
}

fn synthetic_backend() -> Backend {
    Backend::with_evaluate(Synthetic::default().evaluate_fn())
}

fn session_in(dir: &Path, backend: Backend) -> Session {
    Session::new(
        default_setup().expect("embedded preset"),
        None,
        AppPaths::in_dir(dir),
        backend,
    )
}

/// Every bit of a setup, f64s included (Debug prints them exactly, signs of zero too).
fn bits(setup: &Setup) -> String {
    format!("{setup:?}")
}

/// Polls `job` until it ends; all its events in order.
fn run_to_end<T: Send + 'static, P: Send + 'static>(job: &mut Job<T, P>) -> Vec<JobEvent<T, P>> {
    let deadline = Instant::now() + TIMEOUT;
    let mut events = Vec::new();
    while job.is_running() {
        assert!(Instant::now() < deadline, "the job did not end");
        events.extend(job.poll());
        std::thread::sleep(Duration::from_millis(2));
    }
    events
}

/// Polls the session's background work until `done` holds.
fn poll_until(session: &mut Session, what: &str, done: impl Fn(&Session) -> bool) {
    let deadline = Instant::now() + TIMEOUT;
    loop {
        session.poll_background();
        session.poll_measurement();
        if done(session) {
            return;
        }
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn edit_undo_redo_restores_bit_identical_setups() {
    let dir = temp_dir("undo-redo");
    let mut session = session_in(&dir, synthetic_backend());
    let original = session.setup().clone();
    let t0 = Instant::now();
    assert!(session.edit(t0, |s| s.ecu.active_damping.gain = 1.7));
    // A drag: changes within the coalescing time, the pointer down, are one step.
    assert!(session.edit(t0, |s| s.ecu.active_damping.gain = 1.8));
    session.close_undo_step_if_idle(t0 + Duration::from_secs(1), false);
    let first = session.setup().clone();
    assert!(session.edit(t0 + Duration::from_secs(1), |s| {
        s.ecu.bst.curves[0].a = 0.123_456_789_012_345_6;
    }));
    assert!(!session.edit(t0, |_| {}), "no change is no edit");
    let second = session.setup().clone();

    session.undo();
    assert_eq!(bits(session.setup()), bits(&first));
    session.undo();
    assert_eq!(bits(session.setup()), bits(&original));
    assert!(!session.can_undo(), "the drag was one step");
    session.redo();
    assert_eq!(bits(session.setup()), bits(&first));
    session.redo();
    assert_eq!(bits(session.setup()), bits(&second));
    assert!(!session.can_redo());
    assert!(session.setup() == &second);
}

#[test]
fn an_edit_marks_dirty_and_the_autosave_is_written_after_the_debounce() {
    let dir = temp_dir("autosave");
    let paths = AppPaths::in_dir(&dir);
    let mut session = session_in(&dir, synthetic_backend());
    assert!(!session.has_unsaved_changes());
    assert_eq!(session.autosave_if_due(Instant::now()), None, "nothing due");
    let t0 = Instant::now();
    assert!(session.edit(t0, |s| s.ecu.active_return.gain = 0.25));
    assert!(session.has_unsaved_changes());

    let early = t0 + AUTOSAVE_DELAY - Duration::from_millis(400);
    assert_eq!(
        session.autosave_if_due(early),
        Some(Duration::from_millis(400)),
        "the window wakes when it is due"
    );
    assert!(!paths.autosave_file.exists(), "not before the debounce");
    // Another edit moves the deadline.
    let t1 = t0 + Duration::from_millis(1000);
    assert!(session.edit(t1, |s| s.ecu.active_return.gain = 0.3));
    assert!(session.autosave_if_due(t0 + AUTOSAVE_DELAY).is_some());
    assert!(!paths.autosave_file.exists());

    assert_eq!(session.autosave_if_due(t1 + AUTOSAVE_DELAY), None);
    let saved = Autosave::load(&paths.autosave_file).expect("a readable autosave");
    let saved = saved.expect("the autosave was written");
    assert_eq!(saved.preset_path, None);
    assert_eq!(bits(&saved.setup), bits(session.setup()));
    assert_eq!(session.autosave_if_due(t1 + 2 * AUTOSAVE_DELAY), None);

    // Saving the preset: clean again, and the autosave is gone.
    let preset = dir.join("saved.json");
    assert!(session.save_preset_to(&preset));
    assert!(!session.has_unsaved_changes());
    assert!(!paths.autosave_file.exists());

    // A new session on the default setup is offered the autosave of an edited one.
    assert!(session.edit(t1, |s| s.ecu.active_return.gain = 0.35));
    session.autosave_now();
    let next = session_in(&dir, synthetic_backend());
    let offer = next.restore_offer().expect("the autosave is offered");
    assert_eq!(bits(&offer.setup), bits(session.setup()));
}

#[test]
fn a_job_delivers_its_progress_then_its_result() {
    let wakes = Arc::new(AtomicUsize::new(0));
    let counter = wakes.clone();
    let repaint = Repaint::new(move || {
        counter.fetch_add(1, Ordering::SeqCst);
    });
    let mut job = Job::spawn("test", repaint, |_cancel: &Cancel, progress| {
        for done in 1..=3 {
            progress((done, 3));
        }
        Ok(42)
    })
    .expect("the thread starts");
    let events = run_to_end(&mut job);
    let progress: Vec<(usize, usize)> = events
        .iter()
        .filter_map(|e| match e {
            JobEvent::Progress(p) => Some(*p),
            JobEvent::Ended(_) => None,
        })
        .collect();
    assert_eq!(progress, [(1, 3), (2, 3), (3, 3)]);
    assert!(
        matches!(events.last(), Some(JobEvent::Ended(JobEnd::Finished(42)))),
        "{events:?}"
    );
    assert_eq!(job.state(), JobState::Finished);
    assert!(job.poll().is_empty(), "nothing after the end");
    let mut idle: Job<usize> = Job::default();
    assert_eq!(idle.state(), JobState::Idle);
    assert!(!idle.is_running() && idle.poll().is_empty());
    assert_eq!(
        wakes.load(Ordering::SeqCst),
        4,
        "every message wakes the window"
    );
}

#[test]
fn a_stopped_job_ends_cancelled() {
    let mut job: Job<usize> = Job::spawn("test", Repaint::none(), |cancel: &Cancel, progress| {
        let mut rounds = 0;
        while !cancel.is_cancelled() {
            rounds += 1;
            progress((rounds, 0));
            std::thread::sleep(Duration::from_millis(1));
        }
        Ok(rounds)
    })
    .expect("the thread starts");
    assert_eq!(job.state(), JobState::Running);
    job.stop();
    let events = run_to_end(&mut job);
    assert!(
        matches!(
            events.last(),
            Some(JobEvent::Ended(JobEnd::Cancelled(Ok(_))))
        ),
        "{events:?}"
    );
    assert_eq!(job.state(), JobState::Cancelled);
}

#[test]
fn a_job_that_errs_or_panics_reports_an_error() {
    let mut failing: Job<()> = Job::spawn("test", Repaint::none(), |_: &Cancel, _| {
        Err("no convergence".to_string())
    })
    .expect("the thread starts");
    let events = run_to_end(&mut failing);
    assert!(
        matches!(events.last(), Some(JobEvent::Ended(JobEnd::Failed(why))) if why == "no convergence"),
        "{events:?}"
    );
    assert_eq!(failing.state(), JobState::Failed);

    let mut panicking: Job<()> = Job::spawn("test", Repaint::none(), |_: &Cancel, _| {
        panic!("deliberate panic in a job")
    })
    .expect("the thread starts");
    let events = run_to_end(&mut panicking);
    assert!(
        matches!(
            events.last(),
            Some(JobEvent::Ended(JobEnd::Failed(why)))
                if why == "the test worker panicked: deliberate panic in a job"
        ),
        "{events:?}"
    );
    assert_eq!(panicking.state(), JobState::Failed);
}

#[test]
fn a_replaced_job_stops_the_old_one_and_only_the_newest_answers() {
    let (release_tx, release_rx) = std::sync::mpsc::channel::<()>();
    let mut job: Job<&str> = Job::default();
    // The old job waits until released, then answers: too late, it was replaced.
    job.replace("test", Repaint::none(), move |cancel: &Cancel, _| {
        let _ = release_rx.recv_timeout(TIMEOUT);
        Ok(if cancel.is_cancelled() {
            "stopped"
        } else {
            "old"
        })
    });
    job.replace("test", Repaint::none(), |_: &Cancel, _| Ok("new"));
    let _ = release_tx.send(());
    let events = run_to_end(&mut job);
    assert!(
        matches!(
            events.as_slice(),
            [JobEvent::Ended(JobEnd::Finished("new"))]
        ),
        "{events:?}"
    );

    // A forgotten job is idle at once and answers nothing.
    job.replace("test", Repaint::none(), |_: &Cancel, _| Ok("forgotten"));
    job.forget();
    assert_eq!(job.state(), JobState::Idle);
    std::thread::sleep(Duration::from_millis(20));
    assert!(job.poll().is_empty());
}

#[test]
fn poll_latest_keeps_the_last_progress_and_hands_over_the_result() {
    let mut job: Job<usize> = Job::spawn("test", Repaint::none(), |_: &Cancel, progress| {
        for done in 1..=3 {
            progress((done, 3));
        }
        Ok(42)
    })
    .expect("the thread starts");
    let deadline = Instant::now() + TIMEOUT;
    let mut progress = (0, 0);
    let result = loop {
        if let Some(result) = job.poll_latest(&mut progress) {
            break result;
        }
        assert!(Instant::now() < deadline, "the job did not end");
        std::thread::sleep(Duration::from_millis(2));
    };
    assert_eq!(result, Ok(42));
    assert_eq!(progress, (3, 3));
    assert_eq!(job.poll_latest(&mut progress), None);
}

/// A study runner that panics, to see the session survive it.
struct PanickingStudy;

impl StudyRunner for PanickingStudy {
    fn run(
        &self,
        _setup: &Setup,
        _spec: &StudyRequest,
        _cancel: &Cancel,
        _on_progress: &dyn Fn(StudyProgress),
    ) -> Result<StudyOutcome, String> {
        panic!("deliberate panic in the study")
    }
}

#[test]
fn the_session_evaluates_and_stays_usable_after_a_study_panics() {
    let dir = temp_dir("study-panic");
    let mut backend = synthetic_backend();
    backend.study = Arc::new(PanickingStudy);
    let mut session = session_in(&dir, backend);
    session.start(Repaint::none());
    poll_until(&mut session, "the first evaluation", |s| {
        !s.is_evaluating() && s.status().last_wall_ms.is_some()
    });
    let expected = synthetic_friction_feel(session.setup());
    assert_eq!(session.friction_feel(), Some(expected));

    session.start_study();
    assert!(session.optimise().is_running());
    poll_until(&mut session, "the study to fail", |s| {
        !s.optimise().is_running()
    });
    assert!(
        session.messages().all().iter().any(|m| m.text
            == "Optimisation failed: the study worker panicked: deliberate panic in the study"),
        "the failure is reported"
    );
    assert!(session.optimise().outcome.is_none());

    // Still usable: an edit is evaluated, and undone.
    let before = session.setup().clone();
    assert!(session.edit(Instant::now(), |s| s.ecu.active_damping.gain = 2.0));
    poll_until(&mut session, "the edit's evaluation", |s| {
        !s.is_evaluating() && s.evaluated_setup() == Some(s.setup())
    });
    assert_eq!(
        session.friction_feel(),
        Some(synthetic_friction_feel(session.setup()))
    );
    session.undo();
    assert_eq!(bits(session.setup()), bits(&before));
    session.start_study();
    poll_until(&mut session, "the second study to fail", |s| {
        !s.optimise().is_running()
    });
}

#[test]
fn sensitivity_and_robustness_run_as_jobs_of_the_session() {
    let dir = temp_dir("sensitivity-robustness");
    let mut session = session_in(&dir, synthetic_backend());
    session.start(Repaint::none());
    session.start_sensitivity();
    assert!(session.sensitivity().is_running());
    poll_until(&mut session, "the sensitivity table", |s| {
        !s.sensitivity().is_running()
    });
    let table = session.sensitivity().table.as_ref().expect("a table");
    assert_eq!(table.param_labels.len(), 4, "the four ticked parameters");

    session
        .start_robustness(3, Repaint::none())
        .expect("the run starts");
    assert!(session.robustness().is_running());
    poll_until(&mut session, "the robustness run", |s| {
        !s.robustness().is_running()
    });
    let (spread, setup) = session.robustness().spread.as_ref().expect("a spread");
    assert_eq!(spread.samples, 3);
    assert!(setup == session.setup());
    assert!(
        session.start_robustness(1, Repaint::none()).is_err(),
        "too few variants"
    );
}
