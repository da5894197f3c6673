//! `epas-tuner batch`: evaluates every line of a JSON Lines input and appends one result line
//! per input to the output as each finishes. Owns the files: reading the input lazily,
//! resuming an output a killed run left (its ids are skipped, a torn last line is cut off),
//! reporting bad lines with their line number, and the progress.

use std::collections::HashSet;
use std::fs::{File, OpenOptions};
use std::io::{BufRead as _, BufReader, Write as _};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::{Context as _, anyhow};
use clap::Args;

use epas_tuner::batch::{BatchContext, Job, Record, for_each_concurrent, parse_line, record_ids};
use epas_tuner::evaluation::{Channels, EvalOptions};

use super::shared::{ThreadsArg, base_dir, load, size_pool};
use super::{CliResult, Failure, bad, progress, runtime};

/// Evaluate many setups: one JSON line per setup in, one result line per setup out,
/// appended as each finishes. Lines are `{"id": "...", "set": {"PATH": number, ...}}`
/// (parameter paths patched on --preset) or `{"id": "...", "preset": {...}}` (a whole
/// preset). Rerun with the same --out to resume: ids already there are skipped.
#[derive(Debug, Args)]
#[command(
    after_help = "Example:\n  epas-tuner batch --preset presets/sedan.json --in doe.jsonl --out doe.results.jsonl --threads 2"
)]
pub(super) struct BatchArgs {
    /// The setups, JSON Lines.
    #[arg(long = "in", value_name = "FILE.jsonl")]
    input: PathBuf,
    /// The results, JSON Lines: `{"id", "cost", "metrics": {"T1": value|null, ...},
    /// "censored", "refused", "failed_cases", "error"}`, in the order they finish.
    #[arg(long, value_name = "FILE.jsonl")]
    out: PathBuf,
    /// The base preset that `set` lines patch (default: the embedded one).
    #[arg(long)]
    preset: Option<PathBuf>,
    #[command(flatten)]
    threads: ThreadsArg,
}

impl BatchArgs {
    pub(super) fn run(self) -> CliResult {
        let (input, out, preset) = (
            self.input.as_path(),
            self.out.as_path(),
            self.preset.as_deref(),
        );
        let threads = self.threads.count()?;
        if same_file(input, out) {
            return Err(bad(anyhow!(
                "--out {}: the same file as --in; results go to a file of their own",
                out.display()
            )));
        }
        let base = load(preset)?;
        let (done_ids, resumed) = resume(out)?;
        let to_run = count_jobs(input, &done_ids)?;
        let mut output = OpenOptions::new()
            .create(true)
            .append(true)
            .open(out)
            .with_context(|| format!("{}: cannot open for appending", out.display()))
            .map_err(runtime)?;
        size_pool(threads)?;

        let context = BatchContext {
            base,
            // A batch writes metrics and costs, no trace.
            options: EvalOptions {
                base_dir: base_dir(preset),
                channels: Channels::Required,
                ..EvalOptions::default()
            },
            preset_dir: base_dir(Some(input)),
            input_label: input.display().to_string(),
        };
        let bar = progress::Progress::new("batch", to_run as u64, "evaluations");
        if resumed > 0 {
            progress::note(&format!(
                "batch: {resumed} ids already in {}, skipped",
                out.display()
            ));
        }

        let bad_lines = AtomicUsize::new(0);
        let skipped = AtomicUsize::new(0);
        let reader = BufReader::new(
            File::open(input)
                .with_context(|| format!("{}: cannot read", input.display()))
                .map_err(bad)?,
        );
        let seen: Mutex<HashSet<String>> = Mutex::new(HashSet::new());
        let jobs = read_jobs(reader, input, &done_ids, &seen, &bad_lines, &skipped);

        let started = Instant::now();
        let appended = run_jobs(&context, jobs, threads, &mut output, out, &bar, &bad_lines);
        bar.finish();
        let (written, with_error) = appended.map_err(runtime)?;
        output
            .sync_all()
            .with_context(|| format!("{}: cannot sync", out.display()))
            .map_err(runtime)?;
        let wall_s = started.elapsed().as_secs_f64();
        let bad_count = bad_lines.load(Ordering::Relaxed);
        progress::note(&format!(
            "batch: {written} evaluated ({with_error} with an error), {} already done, {}; \
             {wall_s:.1} s, {:.2} evaluations/s on {threads} threads",
            skipped.load(Ordering::Relaxed),
            counted(bad_count, "bad line", "bad lines"),
            if wall_s > 0.0 {
                written as f64 / wall_s
            } else {
                0.0
            }
        ));
        if bad_count > 0 {
            return Err(bad(anyhow!(
                "{}: {} not be read (listed above); every other line has its result in {}",
                input.display(),
                counted(bad_count, "line could", "lines could"),
                out.display()
            )));
        }
        Ok(())
    }
}

/// Runs the jobs, `threads` at a time, and appends each result to `output` (the file `out`)
/// as it comes, stepping the bar: the count of lines written and of those with an error, or
/// the first failed write, which cancels the rest.
fn run_jobs(
    context: &BatchContext,
    jobs: impl Iterator<Item = Job> + Send,
    threads: usize,
    output: &mut File,
    out: &Path,
    bar: &progress::Progress,
    bad_lines: &AtomicUsize,
) -> anyhow::Result<(usize, usize)> {
    let (mut written, mut with_error) = (0usize, 0usize);
    let mut write_failure: Option<anyhow::Error> = None;
    let cancel = context.options.cancel.clone();
    let work = |job: Job| context.run(&job);
    for_each_concurrent(jobs, threads, &work, &mut |result| {
        let record: Record = match result {
            Ok(r) => r,
            // Only a failed write cancels; that failure is reported by the caller.
            Err(_) => return,
        };
        if write_failure.is_some() {
            return;
        }
        // One write of the whole line: a kill leaves whole lines, or a torn last one that a
        // resume cuts off.
        let mut line = record.to_line();
        line.push('\n');
        if let Err(e) = output.write_all(line.as_bytes()) {
            write_failure = Some(anyhow::Error::new(e).context(format!(
                "{}: cannot append the result of `{}`",
                out.display(),
                record.id
            )));
            cancel.cancel();
            return;
        }
        written += 1;
        let detail = match &record.error {
            Some(_) => {
                with_error += 1;
                format!("{} error", record.id)
            }
            None => record.id.clone(),
        };
        bar.set(
            (written + bad_lines.load(Ordering::Relaxed)) as u64,
            &detail,
        );
    });
    match write_failure {
        Some(e) => Err(e),
        None => Ok((written, with_error)),
    }
}

/// `n` with its noun in the singular or the plural: "1 bad line", "2 bad lines".
fn counted(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// The input's lines as jobs, read as they are needed. A line that cannot be read (not UTF-8,
/// not JSON, no id, an id seen before) is reported with its number and counted; ids already in
/// the output are skipped.
fn read_jobs<'a>(
    reader: BufReader<File>,
    input: &'a Path,
    done_ids: &'a HashSet<String>,
    seen: &'a Mutex<HashSet<String>>,
    bad_lines: &'a AtomicUsize,
    skipped: &'a AtomicUsize,
) -> impl Iterator<Item = Job> + Send + 'a {
    let report = move |line: usize, why: &str| {
        bad_lines.fetch_add(1, Ordering::Relaxed);
        // On stderr even with --quiet: it is an error of the input, not progress.
        eprintln!("error: {}:{line}: {why}", input.display());
    };
    reader
        .split(b'\n')
        .enumerate()
        .filter_map(move |(k, bytes)| {
            let line = k + 1;
            let bytes = match bytes {
                Ok(b) => b,
                Err(e) => {
                    report(line, &format!("cannot read: {e}"));
                    return None;
                }
            };
            let Ok(text) = String::from_utf8(bytes) else {
                report(line, "not UTF-8 text");
                return None;
            };
            match parse_line(line, &text) {
                Ok(None) => None,
                Err(e) => {
                    report(line, &e.to_string());
                    None
                }
                Ok(Some(job)) => {
                    if done_ids.contains(&job.id) {
                        skipped.fetch_add(1, Ordering::Relaxed);
                        return None;
                    }
                    // A poisoned set only means a reader panicked; its data is still whole.
                    let mut seen = seen.lock().unwrap_or_else(|p| p.into_inner());
                    if !seen.insert(job.id.clone()) {
                        report(
                            line,
                            &format!("`id` {:?} is used by an earlier line", job.id),
                        );
                        return None;
                    }
                    Some(job)
                }
            }
        })
}

/// The lines of the input a run will report on: every non-blank line whose id is not in the
/// output yet (bad lines count: each is one step of progress, reported as it is met).
fn count_jobs(input: &Path, done_ids: &HashSet<String>) -> Result<usize, Failure> {
    let file = File::open(input)
        .with_context(|| format!("--in {}: cannot read", input.display()))
        .map_err(bad)?;
    let mut n = 0;
    for (k, bytes) in BufReader::new(file).split(b'\n').enumerate() {
        let bytes = bytes
            .with_context(|| format!("--in {}: cannot read", input.display()))
            .map_err(bad)?;
        let text = String::from_utf8_lossy(&bytes);
        match parse_line(k + 1, &text) {
            Ok(None) => {}
            Ok(Some(job)) if done_ids.contains(&job.id) => {}
            _ => n += 1,
        }
    }
    Ok(n)
}

/// The ids an earlier run already wrote to `out`, after cutting off a torn last line; and how
/// many there are.
fn resume(out: &Path) -> Result<(HashSet<String>, usize), Failure> {
    let text = match std::fs::read(out) {
        Ok(bytes) => bytes,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok((HashSet::new(), 0)),
        Err(e) => {
            return Err(runtime(
                anyhow::Error::new(e).context(format!("--out {}: cannot read", out.display())),
            ));
        }
    };
    // Only a torn last line can be cut mid-character; the complete lines are UTF-8.
    let complete_len = text.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let complete = std::str::from_utf8(&text[..complete_len])
        .map_err(|e| bad(anyhow!("--out {}: not UTF-8 text ({e})", out.display())))?;
    let ids = record_ids(complete).map_err(|e| {
        bad(anyhow!(
            "--out {}: {e}; is it a batch output?",
            out.display()
        ))
    })?;
    if complete_len < text.len() {
        let file = OpenOptions::new()
            .write(true)
            .open(out)
            .with_context(|| format!("--out {}: cannot open", out.display()))
            .map_err(runtime)?;
        file.set_len(complete_len as u64)
            .with_context(|| format!("--out {}: cannot cut off the torn last line", out.display()))
            .map_err(runtime)?;
        progress::note(&format!(
            "batch: {}: cut off a torn last line ({} bytes) that a killed run left",
            out.display(),
            text.len() - complete_len
        ));
    }
    let count = ids.len();
    Ok((ids.into_iter().collect(), count))
}

/// Whether two paths name one existing file (a missing output is never the input).
fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::counted;

    #[test]
    fn counts_take_the_singular_only_for_one() {
        assert_eq!(counted(0, "bad line", "bad lines"), "0 bad lines");
        assert_eq!(counted(1, "bad line", "bad lines"), "1 bad line");
        assert_eq!(counted(2, "line could", "lines could"), "2 lines could");
    }
}
