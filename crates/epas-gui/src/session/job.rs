//! [`Job`]: one piece of background work (a study, a sensitivity table, a robustness run) on
//! its own thread, with a cancel flag the work checks, its progress and then its result over a
//! channel, polled from the UI thread without blocking. A panic in the work becomes an error
//! result naming the job, so a failing job never takes the app down.

use std::panic::AssertUnwindSafe;
use std::sync::mpsc::{self, Receiver, TryRecvError};

use epas_core::evaluation::Cancel;

use super::repaint::Repaint;
use super::worker::panic_message;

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
