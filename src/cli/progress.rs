//! Progress of long CLI work, on stderr so stdout stays the result: an `indicatif` bar when
//! stderr is a terminal, one plain line per step when it is a pipe or a file (a CI log reads
//! "sensitivity 3/35 evaluations", never escape codes), nothing with `--quiet`.

use std::io::{IsTerminal as _, Write as _};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// `--quiet`, set once from the command line before any command runs.
static QUIET: AtomicBool = AtomicBool::new(false);

pub(super) fn set_quiet(quiet: bool) {
    QUIET.store(quiet, Ordering::Relaxed);
}

pub(super) fn quiet() -> bool {
    QUIET.load(Ordering::Relaxed)
}

/// A line of progress or a note on stderr, unless `--quiet`. Progress is a courtesy: a closed
/// stderr must not stop the work or lose its result, so a failed write is dropped.
pub(super) fn note(line: &str) {
    if !quiet() {
        let _ = writeln!(std::io::stderr(), "{line}");
    }
}

enum Output {
    Bar(ProgressBar),
    Lines,
    Silent,
}

/// The progress of one piece of work of `total` steps, named `what` (e.g. "evaluations").
pub(super) struct Progress {
    output: Output,
    label: String,
    what: String,
    /// May grow while the work runs (the full FMVSS series knows its length late).
    total: AtomicU64,
}

impl Progress {
    pub(super) fn new(label: &str, total: u64, what: &str) -> Self {
        let output = if quiet() {
            Output::Silent
        } else if std::io::stderr().is_terminal() {
            let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
            // The template is a constant; if indicatif ever refused it, the default style stays.
            if let Ok(style) = ProgressStyle::with_template(
                "{prefix} [{bar:30}] {pos}/{len} {msg} ({elapsed}, about {eta} left)",
            ) {
                bar.set_style(style.progress_chars("=> "));
            }
            bar.set_prefix(label.to_owned());
            bar.set_message(what.to_owned());
            Output::Bar(bar)
        } else {
            Output::Lines
        };
        Self {
            output,
            label: label.to_owned(),
            what: what.to_owned(),
            total: AtomicU64::new(total),
        }
    }

    /// The work turned out to have `total` steps.
    pub(super) fn set_total(&self, total: u64) {
        if self.total.swap(total, Ordering::Relaxed) != total
            && let Output::Bar(bar) = &self.output
        {
            bar.set_length(total);
        }
    }

    /// `done` of the total steps are finished; `detail` follows the count (may be empty).
    pub(super) fn set(&self, done: u64, detail: &str) {
        match &self.output {
            Output::Bar(bar) => {
                bar.set_position(done);
                if detail.is_empty() {
                    bar.set_message(self.what.clone());
                } else {
                    bar.set_message(format!("{} {detail}", self.what));
                }
            }
            Output::Lines => {
                let sep = if detail.is_empty() { "" } else { "  " };
                let _ = writeln!(
                    std::io::stderr(),
                    "{} {done}/{} {}{sep}{detail}",
                    self.label,
                    self.total.load(Ordering::Relaxed),
                    self.what
                );
            }
            Output::Silent => {}
        }
    }

    /// Leaves the bar's final state on the terminal, drawn even if the refresh limit skipped
    /// the last step: full when every step finished, where the work stopped otherwise (the
    /// lines stay as they are).
    pub(super) fn finish(&self) {
        if let Output::Bar(bar) = &self.output {
            if bar.position() >= self.total.load(Ordering::Relaxed) {
                bar.finish();
            } else {
                bar.abandon();
            }
        }
    }
}
