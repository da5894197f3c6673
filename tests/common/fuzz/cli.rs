//! The cli target: a random command line run by the real binary with a time limit; a signal,
//! an exit code outside 0/1/2, a panic message, a failure without an error, or `--json`
//! output that is not JSON is a finding.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use super::cli_args::{CliFiles, cli_args};
use super::rng::Rng;
use super::stats::{Config, Stats, Target};

pub(super) fn run_cli(
    bin: &Path,
    files: &CliFiles,
    rng: &mut Rng,
    stats: &mut Stats,
    cfg: &Config,
    index: u64,
) {
    use std::os::unix::process::ExitStatusExt as _;
    let args = cli_args(rng, files, index);
    let shown: Vec<String> = args
        .iter()
        .map(|a| format!("{:?}", a.to_string_lossy()))
        .collect();
    let shown = format!("epas-tuner {}", shown.join(" "));
    let stdout_path = files.dir.join("stdout.txt");
    let stderr_path = files.dir.join("stderr.txt");
    let (Ok(stdout), Ok(stderr)) = (
        std::fs::File::create(&stdout_path),
        std::fs::File::create(&stderr_path),
    ) else {
        stats.class("harness: cannot create output files");
        return;
    };
    let sub = args
        .first()
        .map(|a| a.to_string_lossy().into_owned())
        .unwrap_or_default();
    let sub = if sub.is_empty() {
        "(none)".to_owned()
    } else {
        sub
    };
    let mut child = match Command::new(bin)
        .args(&args)
        .current_dir(&files.dir)
        .stdin(Stdio::null())
        .stdout(stdout)
        .stderr(stderr)
        .spawn()
    {
        Ok(c) => c,
        Err(e) => {
            stats.class(format!("harness: cannot start the binary: {e}"));
            return;
        }
    };
    let deadline = Instant::now() + cfg.cli_timeout;
    let status = loop {
        match child.try_wait() {
            Ok(Some(s)) => break Some(s),
            Ok(None) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(5)),
            _ => {
                let _ = child.kill();
                let _ = child.wait();
                break None;
            }
        }
    };
    let Some(status) = status else {
        stats.class(format!(
            "{sub}: timeout (killed after {:?})",
            cfg.cli_timeout
        ));
        return;
    };
    let err = std::fs::read_to_string(&stderr_path).unwrap_or_default();
    let out = std::fs::read_to_string(&stdout_path).unwrap_or_default();
    let report = format!(
        "{shown}\n--- exit {status:?}\n--- stderr ---\n{err}\n--- stdout (start) ---\n{}",
        out.chars().take(2000).collect::<String>()
    );
    match (status.code(), status.signal()) {
        (_, Some(sig)) => {
            stats.finding(
                cfg,
                Target::Cli,
                index,
                "signal",
                &format!("signal {sig}"),
                &report,
            );
        }
        (Some(code), _) if !(0..=2).contains(&code) => {
            stats.finding(
                cfg,
                Target::Cli,
                index,
                "exit-code",
                &format!("exit {code}"),
                &report,
            );
        }
        (Some(code), _) => {
            if err.contains("panicked") || err.contains("RUST_BACKTRACE") {
                stats.finding(cfg, Target::Cli, index, "panic", &err, &report);
            } else if code != 0 && !err.contains("error") {
                stats.finding(cfg, Target::Cli, index, "silent-failure", &err, &report);
            } else if code == 0
                && args.iter().any(|a| a == "--json")
                && !out.trim().is_empty()
                && serde_json::from_str::<serde_json::Value>(&out).is_err()
            {
                stats.finding(cfg, Target::Cli, index, "json-not-json", "stdout", &report);
            }
            stats.class(format!("{sub}: exit {code}"));
        }
        (None, None) => stats.class(format!("{sub}: no exit status")),
    }
    // The run's own files: the folder stays small over thousands of runs.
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
