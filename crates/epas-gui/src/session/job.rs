//! [`Job`]: one piece of background work (a study, a sensitivity table, a robustness run, a
//! measured file read and matched, a file dialog) on its own thread, with a cancel flag the
//! work checks, its progress and then its result over a channel, polled from the UI thread
//! without blocking. A panic in the work becomes an error result naming the job
//! ([`panic_message`] gives its text), so a failing job never takes the app down. Where only
//! the newest request matters, [`Job::replace`] stops the old job and forgets its answer.

use std::panic::AssertUnwindSafe;
use std::sync::mpsc::{self, Receiver, TryRecvError};

use epas_core::evaluation::Cancel;

use super::repaint::Repaint;

/// What the job's thread sends: progress while it runs, then its result once.
enum Message<T, P> {
    Progress(P),
    Done(Result<T, String>),
}

/// Where a job is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JobState {
    /// Nothing started yet ([`Job::default`]).
    Idle,
    Running,
    /// The work returned its result.
    Finished,
    /// The work returned an error or panicked.
    Failed,
    /// [`Job::stop`] was asked before the work ended.
    Cancelled,
}

/// How a job ended.
#[derive(Debug)]
pub enum JobEnd<T> {
    Finished(T),
    Failed(String),
    /// Stopped: what the work returned after the stop (a study's best so far, or the error
    /// its cancelled evaluation gave).
    Cancelled(Result<T, String>),
}

impl<T> JobEnd<T> {
    /// What the work returned, stopped or not.
    pub fn into_result(self) -> Result<T, String> {
        match self {
            JobEnd::Finished(value) => Ok(value),
            JobEnd::Failed(why) => Err(why),
            JobEnd::Cancelled(result) => result,
        }
    }

    /// The state the job is in after ending so.
    pub fn state(&self) -> JobState {
        match self {
            JobEnd::Finished(_) => JobState::Finished,
            JobEnd::Failed(_) => JobState::Failed,
            JobEnd::Cancelled(_) => JobState::Cancelled,
        }
    }
}

/// What [`Job::poll`] hands over, in the order the work sent it.
#[derive(Debug)]
pub enum JobEvent<T, P> {
    Progress(P),
    /// The last event of a job.
    Ended(JobEnd<T>),
}

/// A background job producing a `T`, reporting progress as `P` (by default `(done, total)`).
pub struct Job<T, P = (usize, usize)> {
    /// Names the thread (`epas-gui-{what}`) and the job in errors.
    what: &'static str,
    cancel: Cancel,
    rx: Receiver<Message<T, P>>,
    state: JobState,
}

impl<T: Send + 'static, P: Send + 'static> Job<T, P> {
    /// Runs `work(cancel, progress)` on a thread of its own; every progress message and the
    /// result wake `repaint`. Err when no thread could be started.
    pub fn spawn(
        what: &'static str,
        repaint: Repaint,
        work: impl FnOnce(&Cancel, &dyn Fn(P)) -> Result<T, String> + Send + 'static,
    ) -> Result<Self, String> {
        let (tx, rx) = mpsc::channel();
        let cancel = Cancel::default();
        let thread_cancel = cancel.clone();
        std::thread::Builder::new()
            .name(format!("epas-gui-{what}"))
            .spawn(move || {
                let progress = |p: P| {
                    // The app holds the receiver; it is gone only once the window closed, and
                    // then nobody waits for this message.
                    let _ = tx.send(Message::Progress(p));
                    repaint.request();
                };
                let outcome =
                    std::panic::catch_unwind(AssertUnwindSafe(|| work(&thread_cancel, &progress)));
                let result = outcome.unwrap_or_else(|panic| {
                    Err(format!(
                        "the {what} worker panicked: {}",
                        panic_message(panic.as_ref())
                    ))
                });
                // As above: no receiver means no window to show it in.
                let _ = tx.send(Message::Done(result));
                repaint.request();
            })
            .map_err(|e| format!("could not start the {what} thread: {e}"))?;
        Ok(Self {
            what,
            cancel,
            rx,
            state: JobState::Running,
        })
    }

    /// Newest wins: stops this job (its answer is never polled) and runs `work` in its place.
    /// When no thread can be started, the new job ends with that error at the next poll, as if
    /// its work had failed.
    pub fn replace(
        &mut self,
        what: &'static str,
        repaint: Repaint,
        work: impl FnOnce(&Cancel, &dyn Fn(P)) -> Result<T, String> + Send + 'static,
    ) {
        self.forget();
        *self = Self::spawn(what, repaint, work).unwrap_or_else(|why| Self::failed(what, why));
    }

    /// A job that already failed with `why` (delivered by the next poll).
    fn failed(what: &'static str, why: String) -> Self {
        let (tx, rx) = mpsc::channel();
        // The receiver is right here.
        let _ = tx.send(Message::Done(Err(why)));
        Self {
            what,
            cancel: Cancel::default(),
            rx,
            state: JobState::Running,
        }
    }
}

impl<T, P> Default for Job<T, P> {
    /// No job yet: not running, polls nothing, stops nothing.
    fn default() -> Self {
        let (_, rx) = mpsc::channel();
        Self {
            what: "idle",
            cancel: Cancel::default(),
            rx,
            state: JobState::Idle,
        }
    }
}

impl<T, P> Job<T, P> {
    /// Asks the work to stop (it ends at its next check of the cancel flag).
    pub fn stop(&self) {
        self.cancel.cancel();
    }

    /// Stops the job and drops it unpolled: nothing of it arrives any more, and it is
    /// [`JobState::Idle`] again.
    pub fn forget(&mut self) {
        self.stop();
        *self = Self::default();
    }

    /// True until the job's end has been polled.
    pub fn is_running(&self) -> bool {
        self.state == JobState::Running
    }

    pub fn state(&self) -> JobState {
        self.state
    }

    /// What arrived since the last call, without waiting; after [`JobEvent::Ended`] (and
    /// before the start), nothing.
    pub fn poll(&mut self) -> Vec<JobEvent<T, P>> {
        let mut events = Vec::new();
        while self.state == JobState::Running {
            match self.rx.try_recv() {
                Ok(Message::Progress(p)) => events.push(JobEvent::Progress(p)),
                Ok(Message::Done(result)) => events.push(JobEvent::Ended(self.end(result))),
                Err(TryRecvError::Empty) => break,
                // The work is inside catch_unwind, so its thread always sends a result; if it
                // did not, the job must still end.
                Err(TryRecvError::Disconnected) => {
                    let why = format!("the {} thread ended without a result", self.what);
                    events.push(JobEvent::Ended(self.end(Err(why))));
                }
            }
        }
        events
    }

    /// [`Job::poll`] for work that reports no progress: what it returned (stopped or not), once
    /// it ended.
    pub fn poll_result(&mut self) -> Option<Result<T, String>> {
        self.poll().into_iter().find_map(|event| match event {
            JobEvent::Ended(end) => Some(end.into_result()),
            JobEvent::Progress(_) => None,
        })
    }

    /// [`Job::poll`] for work whose progress is a state (a count, not a log): the last progress
    /// that arrived goes to `progress`, and once the job ended, what the work returned (stopped
    /// or not).
    pub fn poll_latest(&mut self, progress: &mut P) -> Option<Result<T, String>> {
        let mut result = None;
        for event in self.poll() {
            match event {
                JobEvent::Progress(p) => *progress = p,
                JobEvent::Ended(end) => result = Some(end.into_result()),
            }
        }
        result
    }

    fn end(&mut self, result: Result<T, String>) -> JobEnd<T> {
        let end = match result {
            result if self.cancel.is_cancelled() => JobEnd::Cancelled(result),
            Ok(value) => JobEnd::Finished(value),
            Err(why) => JobEnd::Failed(why),
        };
        self.state = end.state();
        end
    }
}

/// The text of a caught panic payload.
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic payload".to_string()
    }
}
