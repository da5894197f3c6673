//! The cli target: a random command line run by the real binary with a time limit; a signal,
//! an exit code outside 0/1/2, a panic message, a failure without an error, or `--json`
//! output that is not JSON is a finding.

use std::ffi::OsString;
use std::os::unix::process::ExitStatusExt as _;
use std::path::Path;
use std::process::{Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use super::cli_args::{CliFiles, cli_args};
use super::rng::Rng;
use super::stats::{Config, Stats, Target};

/// Runs one random command line and classifies how it ended.
pub(super) fn run_cli(
    bin: &Path,
    files: &CliFiles,
    rng: &mut Rng,
    stats: &mut Stats,
    cfg: &Config,
    index: u64,
) {
    let args = cli_args(rng, files, index);
    let shown: Vec<String> = args
        .iter()
        .map(|a| format!("{:?}", a.to_string_lossy()))
        .collect();
    let shown = format!("epas-tuner {}", shown.join(" "));
    let stdout_path = files.dir.join("stdout.txt");
    let stderr_path = files.dir.join("stderr.txt");
    let sub = args
        .first()
        .map(|a| a.to_string_lossy().into_owned())
        .unwrap_or_default();
    let sub = if sub.is_empty() {
        "(none)".to_owned()
    } else {
        sub
    };
    let status = match run_with_timeout(bin, &args, files, cfg.cli_timeout) {
        Ok(Some(status)) => status,
        Ok(None) => {
            stats.class(format!(
                "{sub}: timeout (killed after {:?})",
                cfg.cli_timeout
            ));
            return;
        }
        Err(harness) => {
            stats.class(harness);
            return;
        }
    };
    let err = std::fs::read_to_string(&stderr_path).unwrap_or_default();
    let out = std::fs::read_to_string(&stdout_path).unwrap_or_default();
    let report = format!(
        "{shown}\n--- exit {status:?}\n--- stderr ---\n{err}\n--- stdout (start) ---\n{}",
        out.chars().take(2000).collect::<String>()
    );
    let json = args.iter().any(|a| a == "--json");
    let finding = |stats: &mut Stats, kind: &str, detail: &str| {
        stats.finding(cfg, Target::Cli, index, kind, detail, &report);
    };
    match (status.code(), status.signal()) {
        (_, Some(sig)) => finding(stats, "signal", &format!("signal {sig}")),
        (Some(code), _) if !(0..=2).contains(&code) => {
            finding(stats, "exit-code", &format!("exit {code}"));
        }
        (Some(code), _) => {
            if err.contains("panicked") || err.contains("RUST_BACKTRACE") {
                finding(stats, "panic", &err);
            } else if code != 0 && !err.contains("error") {
                finding(stats, "silent-failure", &err);
            } else if code == 0
                && json
                && !out.trim().is_empty()
                && serde_json::from_str::<serde_json::Value>(&out).is_err()
            {
                finding(stats, "json-not-json", "stdout");
            }
            stats.class(format!("{sub}: exit {code}"));
        }
        (None, None) => stats.class(format!("{sub}: no exit status")),
    }
    remove_input_files(files, index);
}

/// Runs the binary in the scratch folder with stdout and stderr to its two files: the exit
/// status, `None` when it was killed at `timeout`, or the harness's own failure as a class.
fn run_with_timeout(
    bin: &Path,
    args: &[OsString],
    files: &CliFiles,
    timeout: Duration,
) -> Result<Option<ExitStatus>, String> {
    let (Ok(stdout), Ok(stderr)) = (
        std::fs::File::create(files.dir.join("stdout.txt")),
        std::fs::File::create(files.dir.join("stderr.txt")),
    ) else {
        return Err("harness: cannot create output files".to_owned());
    };
    let mut child = Command::new(bin)
        .args(args)
        .current_dir(&files.dir)
        .stdin(Stdio::null())
        .stdout(stdout)
        .stderr(stderr)
        .spawn()
        .map_err(|e| format!("harness: cannot start the binary: {e}"))?;
    let deadline = Instant::now() + timeout;
    loop {
        match child.try_wait() {
            Ok(Some(s)) => return Ok(Some(s)),
            Ok(None) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(5)),
            _ => {
                let _ = child.kill();
                let _ = child.wait();
                return Ok(None);
            }
        }
    }
}

/// The files of one input (its mutated inputs and what it wrote): the folder stays small over
/// thousands of runs.
fn remove_input_files(files: &CliFiles, index: u64) {
    for name in [
        format!("preset-{index}.json"),
        format!("trace-{index}.csv"),
        format!("sim-{index}.csv"),
        format!("out-{index}.json"),
        format!("out-{index}.history.json"),
        format!("spec-{index}.json"),
        format!("study-{index}.json"),
    ] {
        let _ = std::fs::remove_file(files.dir.join(name));
    }
}
