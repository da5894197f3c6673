//! Crash safety of the files the CLI writes (issue 10 item 7): the real binary is killed with
//! SIGKILL at random moments of `optimise --out FILE` (the tuned preset and FILE.history.json)
//! and of `simulate --csv FILE` (a CSV of several MB), over and over. After every kill each
//! target file must be byte for byte the complete old file or the complete new one, and the
//! only other files may be the hidden temporary files of the atomic save, named so that nothing
//! takes them for the target; a later run in the same folder must still succeed.
//!
//! Half the kills come at a uniformly random moment of the run; the other half wait for the
//! temporary file to appear and then kill within a few hundred microseconds, so the write and
//! rename themselves are hit, not only the computation before them. Deterministic seed.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const KILLS: usize = 20;

/// A study that runs in about half a second: one parameter, five evaluations of T9.
const STUDY: &str = r#"{"kind": "optimisation", "name": "crash", "params": [{"path": "ecu.bst.curves[5].a", "label": "A", "min": 0.2, "max": 0.35}], "metrics": [{"id": "T9"}], "budget": 5, "seed": 1, "guard": {"enabled": false}}"#;

/// The same study with another seed and budget: its output is the "old" file.
const OLD_STUDY: &str = r#"{"kind": "optimisation", "name": "crash", "params": [{"path": "ecu.bst.curves[5].a", "label": "A", "min": 0.2, "max": 0.35}], "metrics": [{"id": "T9"}], "budget": 3, "seed": 2, "guard": {"enabled": false}}"#;

struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("epas-crash-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).expect("create a temp dir");
        TempDir(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = fs::remove_dir_all(&self.0);
    }
}

#[path = "common/rng.rs"]
mod rng;
use rng::Rng;

fn epas(dir: &Path, args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_epas-tuner"));
    c.args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    c
}

/// Runs to the end; returns the wall time.
fn run_ok(dir: &Path, args: &[&str]) -> Duration {
    let started = Instant::now();
    let status = epas(dir, args).status().expect("the binary starts");
    assert!(status.success(), "{args:?}: {status:?}");
    started.elapsed()
}

/// The hidden temporary files of an atomic save of `target` (`.NAME.tmp-…`).
fn is_temp_of(entry: &str, target: &str) -> bool {
    entry.starts_with(&format!(".{target}.tmp-"))
}

/// What a kill left: the state of each target, and the temporary files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum State {
    Old,
    New,
}

fn state_of(path: &Path, old: &[u8], new: &[u8]) -> State {
    let bytes = fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    if bytes == old {
        State::Old
    } else if bytes == new {
        State::New
    } else {
        panic!(
            "{} is neither the old nor the new file ({} bytes; old {}, new {})",
            path.display(),
            bytes.len(),
            old.len(),
            new.len()
        );
    }
}

/// Kills `args` KILLS times; after each kill checks `targets` (name, old bytes, new bytes) and
/// the folder. Returns (kills that hit a running process, states per kill, temp files seen).
fn kill_repeatedly(
    dir: &Path,
    args: &[&str],
    targets: &[(&str, &[u8], &[u8])],
    keep: &[&str],
    full_run: Duration,
    rng: &mut Rng,
) -> (usize, Vec<Vec<State>>, usize) {
    let mut killed = 0;
    let mut states = Vec::new();
    let mut temps_seen = 0;
    for k in 0..KILLS {
        for (name, old, _) in targets {
            fs::write(dir.join(name), old).expect("restore the old file");
        }
        let mut child = epas(dir, args).spawn().expect("the binary starts");
        if k % 2 == 0 {
            // Anywhere in the run, up to a little after its usual end.
            let at = full_run.mul_f64(1.2 * rng.unit());
            std::thread::sleep(at);
        } else {
            // As soon as a temporary file appears, plus up to 300 µs.
            let deadline = Instant::now() + full_run * 3;
            let appeared = loop {
                let any_temp = fs::read_dir(dir).into_iter().flatten().flatten().any(|e| {
                    let n = e.file_name().to_string_lossy().into_owned();
                    targets.iter().any(|(t, _, _)| is_temp_of(&n, t))
                });
                if any_temp || Instant::now() > deadline {
                    break any_temp;
                }
                if child.try_wait().ok().flatten().is_some() {
                    break false;
                }
            };
            if appeared {
                std::thread::sleep(Duration::from_micros((300.0 * rng.unit()) as u64));
            }
        }
        // `Child::kill` is SIGKILL on Unix: no destructor, no cleanup in the process runs.
        if child.try_wait().ok().flatten().is_none() {
            child.kill().expect("kill");
            killed += 1;
        }
        child.wait().expect("reap");
        let mut per_kill = Vec::new();
        for (name, old, new) in targets {
            per_kill.push(state_of(&dir.join(name), old, new));
        }
        states.push(per_kill);
        for e in fs::read_dir(dir).expect("list").flatten() {
            let n = e.file_name().to_string_lossy().into_owned();
            if keep.contains(&n.as_str()) || targets.iter().any(|(t, _, _)| *t == n) {
                continue;
            }
            assert!(
                targets.iter().any(|(t, _, _)| is_temp_of(&n, t)),
                "kill {k}: stray file {n:?} that is not a hidden temporary of a target"
            );
            temps_seen += 1;
            // Left by a killed process, which cannot clean up; removed here so the next
            // kill's files are told apart (the last iteration's stay for the re-run check).
            if k + 1 < KILLS {
                let _ = fs::remove_file(e.path());
            }
        }
    }
    (killed, states, temps_seen)
}

#[test]
fn a_killed_optimise_leaves_the_old_or_the_new_preset_and_history_never_a_partial_one() {
    let started = Instant::now();
    let dir = TempDir::new("optimise");
    let d = &dir.0;
    fs::write(d.join("study.json"), STUDY).unwrap();
    fs::write(d.join("old-study.json"), OLD_STUDY).unwrap();
    let args_new = ["optimise", "--study", "study.json", "--out", "tuned.json"];
    let args_old = [
        "optimise",
        "--study",
        "old-study.json",
        "--out",
        "tuned.json",
    ];
    run_ok(d, &args_old);
    let old_preset = fs::read(d.join("tuned.json")).unwrap();
    let old_history = fs::read(d.join("tuned.history.json")).unwrap();
    let full_run = run_ok(d, &args_new);
    let new_preset = fs::read(d.join("tuned.json")).unwrap();
    let new_history = fs::read(d.join("tuned.history.json")).unwrap();
    assert_ne!(old_preset, new_preset, "the two studies tune differently");
    assert_ne!(old_history, new_history);
    // The new files are the complete result: a preset that loads, a history that parses.
    epas_tuner::setup::load::parse_setup(std::str::from_utf8(&new_preset).unwrap(), "new")
        .expect("the tuned preset loads");
    let history: serde_json::Value = serde_json::from_slice(&new_history).unwrap();
    assert_eq!(history["evaluations"], 5);

    let mut rng = Rng(0x5EED_0007);
    let (killed, states, temps) = kill_repeatedly(
        d,
        &args_new,
        &[
            ("tuned.json", &old_preset, &new_preset),
            ("tuned.history.json", &old_history, &new_history),
        ],
        &["study.json", "old-study.json"],
        full_run,
        &mut rng,
    );
    let count = |p: State, h: State| states.iter().filter(|s| s[..] == [p, h]).count();
    let (oo, no, nn, on) = (
        count(State::Old, State::Old),
        count(State::New, State::Old),
        count(State::New, State::New),
        count(State::Old, State::New),
    );
    println!(
        "optimise: {KILLS} kills ({killed} while running; run {full_run:?}): preset/history \
         old/old {oo}, old/new {on}, new/new {nn}; {temps} temporary files left"
    );
    // The history is saved before the preset, so a new preset never sits beside an old history
    // (which would describe another run); a new history beside the old preset holds the tuned
    // setup in full.
    assert_eq!(no, 0, "new preset with an old history");
    assert!(killed >= KILLS / 2, "most kills hit a running process");
    assert!(oo > 0, "some kills came before the save");
    // A later run in the same folder, leftovers included, writes the complete new files.
    run_ok(d, &args_new);
    assert_eq!(fs::read(d.join("tuned.json")).unwrap(), new_preset);
    assert_eq!(fs::read(d.join("tuned.history.json")).unwrap(), new_history);
    println!("optimise kill test: {:?}", started.elapsed());
}

#[test]
fn a_killed_simulate_leaves_the_old_or_the_new_csv_never_a_partial_one() {
    let started = Instant::now();
    let dir = TempDir::new("simulate");
    let d = &dir.0;
    let sim = |amp: &'static str, duration: &'static str| {
        [
            "simulate",
            "--manoeuvre",
            "hold",
            "--speed-kph",
            "100",
            "--amplitude-deg",
            amp,
            "--duration-s",
            duration,
            "--csv",
            "run.csv",
        ]
    };
    let old_args = sim("5", "1");
    let new_args = sim("20", "20");
    run_ok(d, &old_args);
    let old_csv = fs::read(d.join("run.csv")).unwrap();
    let full_run = run_ok(d, &new_args);
    let new_csv = fs::read(d.join("run.csv")).unwrap();
    // 20 s at 1 kHz: 20 000 rows of 17 columns, several MB, so the write takes a while.
    let rows = new_csv.iter().filter(|&&b| b == b'\n').count();
    assert_eq!(rows, 1 + 20_000, "header and 20 000 samples");
    assert!(new_csv.len() > 2_000_000, "{} bytes", new_csv.len());

    let mut rng = Rng(0x5EED_0008);
    let (killed, states, temps) = kill_repeatedly(
        d,
        &new_args,
        &[("run.csv", &old_csv, &new_csv)],
        &[],
        full_run,
        &mut rng,
    );
    let old = states.iter().filter(|s| s[0] == State::Old).count();
    println!(
        "simulate: {KILLS} kills ({killed} while running; run {full_run:?}): old {old}, new {}; \
         {temps} temporary files left",
        KILLS - old
    );
    assert!(killed >= KILLS / 2, "most kills hit a running process");
    assert!(old > 0, "some kills came before the rename");
    run_ok(d, &new_args);
    assert_eq!(fs::read(d.join("run.csv")).unwrap(), new_csv);
    println!("simulate kill test: {:?}", started.elapsed());
}
