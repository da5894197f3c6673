//! Random command lines for the cli target: the scratch files they point at, and argument
//! vectors that mix each subcommand's options with edge-case numbers, mutated files and noise.

use std::ffi::OsString;
use std::path::PathBuf;

use epas_tuner::setup::load::DEFAULT_PRESET_JSON;

use super::csv::mutated_csv;
use super::json_tree::{J, parse_tree, write_tree};
use super::preset::{mutate_tree, mutated_preset, preset_base};
use super::rng::Rng;
use super::stats::Config;
use super::tir::{TIR_SEEDS, mutated_tir};

/// Files the CLI inputs point at, in a scratch folder removed at the end.
pub(super) struct CliFiles {
    pub(super) dir: PathBuf,
}

impl CliFiles {
    pub(super) fn new(cfg: &Config) -> Self {
        let dir =
            std::env::temp_dir().join(format!("epas-fuzz-cli-{}-{}", std::process::id(), cfg.seed));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("tyres")).expect("create the CLI scratch folder");
        let w = |name: &str, text: &str| std::fs::write(dir.join(name), text).expect("write");
        w("valid.json", DEFAULT_PRESET_JSON);
        w("tyres/Sedan_Pac02Tire.tir", TIR_SEEDS[0]);
        // A preset whose rear tyre is the mutated .tir of the current input.
        let mut tree = preset_base();
        if let J::Obj(top) = &mut tree
            && let Some((_, J::Obj(tyres))) = top.iter_mut().find(|(k, _)| k == "tyres")
        {
            for (k, v) in tyres.iter_mut() {
                if k == "front" {
                    *v = J::Obj(vec![(
                        "tir_file".into(),
                        J::Str("tyres/Sedan_Pac02Tire.tir".into()),
                    )]);
                } else if k == "rear" {
                    *v = J::Obj(vec![("tir_file".into(), J::Str("mutated.tir".into()))]);
                }
            }
        }
        w("tir.json", &write_tree(&tree, true));
        w("empty.json", "");
        w("study.json", CLI_STUDY);
        w("spec.json", CLI_SPEC);
        w("bad-study.json", r#"{"kind": "nope"}"#);
        std::fs::create_dir_all(dir.join("a-directory")).expect("mkdir");
        CliFiles { dir }
    }

    pub(super) fn path(&self, name: &str) -> String {
        self.dir.join(name).display().to_string()
    }
}

impl Drop for CliFiles {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// A sensitivity spec of two points on one parameter (two whole evaluations).
pub const CLI_SPEC: &str = r#"{"params": [{"path": "ecu.active_damping.gain", "label": "g", "min": 0.5, "max": 1.5}], "steps": 2}"#;

/// A study that finishes in well under a second: one parameter, three evaluations of T9.
pub const CLI_STUDY: &str = r#"{"kind": "optimisation", "name": "tiny", "params": [{"path": "ecu.bst.curves[5].a", "label": "A", "min": 0.2, "max": 0.35}], "metrics": [{"id": "T9"}], "budget": 3, "seed": 1, "guard": {"enabled": false}}"#;

const CLI_NUMBERS: &[&str] = &[
    "0",
    "-0",
    "1",
    "-1",
    "0.5",
    "2",
    "3",
    "100",
    "250",
    "250.0001",
    "720",
    "-720",
    "721",
    "1e308",
    "-1e308",
    "1e-308",
    "5e-324",
    "1e400",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "infinity",
    "abc",
    "",
    "1,5",
    "0x10",
    " 5",
    "600",
    "601",
    "0.01",
    "0.009",
    "20",
    "20.1",
    "0.1",
    "2000",
    "18446744073709551616",
    "-9223372036854775809",
];

/// A number for an option: mostly the listed edge cases, sometimes any value.
fn cli_number(rng: &mut Rng) -> String {
    if rng.chance(0.2) {
        format!("{}", rng.range(-1000.0, 1000.0))
    } else {
        rng.pick(CLI_NUMBERS).to_string()
    }
}

/// Numeric options, each present with its probability; half the values present are sensible
/// ones (`good`), so that runs also succeed and write their files.
fn numeric_options(rng: &mut Rng, a: &mut Vec<String>, table: &[(&str, f64, &[&str])]) {
    for &(opt, p, good) in table {
        if rng.chance(p) {
            let v = if rng.chance(0.5) {
                rng.pick(good).to_string()
            } else {
                cli_number(rng)
            };
            a.extend([opt.to_owned(), v]);
        }
    }
}

/// The files one argument vector points at: the scratch files, and this input's own mutated
/// ones (named after its index, so a run removes them after it).
struct ArgFiles<'a> {
    files: &'a CliFiles,
    index: u64,
}

impl ArgFiles<'_> {
    /// An output path: mostly this input's own, sometimes one that cannot be written.
    fn out(&self, rng: &mut Rng) -> String {
        match rng.below(6) {
            0 => self.files.path("a-directory"),
            1 => "/nonexistent/dir/out.json".to_owned(),
            2 => String::new(),
            3 => self.files.path("a-directory/"),
            _ => self.files.path(&format!("out-{}.json", self.index)),
        }
    }

    /// A freshly mutated preset, whose rear tyre (`tir.json` points at mutated.tir) is a
    /// freshly mutated `.tir` too.
    fn mutated_preset(&self, rng: &mut Rng) -> String {
        let path = self.files.path(&format!("preset-{}.json", self.index));
        let _ = std::fs::write(self.files.dir.join("mutated.tir"), mutated_tir(rng));
        let mild = rng.chance(0.5);
        let _ = std::fs::write(&path, mutated_preset(&preset_base(), rng, mild));
        path
    }

    /// A preset for `--preset`: valid sometimes, else empty, a folder, missing, or mutated.
    fn preset(&self, rng: &mut Rng, heavy: bool) -> String {
        // A command that runs whole evaluations gets a valid preset rarely: those time out.
        let valid = if heavy { 0.05 } else { 0.3 };
        if rng.chance(valid) {
            return self.files.path(if rng.chance(0.5) {
                "valid.json"
            } else {
                "tir.json"
            });
        }
        match rng.below(6) {
            0 => self.files.path("empty.json"),
            1 => self.files.path("a-directory"),
            2 => self.files.path("missing.json"),
            3 => "/dev/null".to_owned(),
            _ => self.mutated_preset(rng),
        }
    }

    /// A spec or study file: one of the three `named` scratch files, or `base` with one to
    /// three tree mutations, written as this input's `{name}-{index}.json`.
    fn spec_or_study(&self, rng: &mut Rng, named: [&str; 3], base: &str, name: &str) -> String {
        match rng.below(4) {
            k @ 0..=2 => self.files.path(named[k]),
            _ => {
                let mut tree = parse_tree(base);
                for _ in 0..1 + rng.below(3) {
                    mutate_tree(&mut tree, rng);
                }
                let p = self.files.path(&format!("{name}-{}.json", self.index));
                let _ = std::fs::write(&p, write_tree(&tree, false));
                p
            }
        }
    }

    /// A CSV for `measure --csv`: mostly this input's freshly mutated run.
    fn measured_csv(&self, rng: &mut Rng) -> String {
        if rng.chance(0.85) {
            let path = self.files.path(&format!("trace-{}.csv", self.index));
            let _ = std::fs::write(&path, mutated_csv(rng));
            path
        } else {
            self.out(rng)
        }
    }
}

/// One random argument vector and the files it needs; `None` arguments are non-UTF-8.
pub(super) fn cli_args(rng: &mut Rng, files: &CliFiles, index: u64) -> Vec<OsString> {
    let inputs = ArgFiles { files, index };
    let mut a: Vec<String> = Vec::new();
    match rng.below(12) {
        0 => evaluate_args(rng, &inputs, &mut a),
        1 => {
            a.push("cases".into());
            if rng.chance(0.8) {
                a.extend(["--preset".into(), inputs.preset(rng, false)]);
            }
        }
        2..=4 => simulate_args(rng, &inputs, &mut a),
        5..=7 => measure_args(rng, &inputs, &mut a),
        8 => sensitivity_args(rng, &inputs, &mut a),
        9 => optimise_args(rng, &inputs, &mut a),
        10 => {
            let words = [
                "gui",
                "help",
                "--help",
                "--version",
                "-V",
                "frobnicate",
                "",
                "-",
                "--",
            ];
            a.push(rng.pick(&words).to_string());
            if rng.chance(0.5) {
                a.push(
                    rng.pick(&["--preset", "simulate", "--help", "x"])
                        .to_string(),
                );
            }
        }
        _ => {}
    }
    add_noise(rng, &mut a);
    let mut args: Vec<OsString> = a.into_iter().map(OsString::from).collect();
    if rng.chance(0.02) {
        use std::os::unix::ffi::OsStringExt as _;
        args.push(OsString::from_vec(vec![b'-', b'-', 0xff, 0xfe]));
    }
    args
}

fn evaluate_args(rng: &mut Rng, inputs: &ArgFiles, a: &mut Vec<String>) {
    a.push("evaluate".into());
    if rng.chance(0.9) {
        a.extend(["--preset".into(), inputs.preset(rng, true)]);
    }
    if rng.chance(0.5) {
        a.push("--json".into());
    }
    if rng.chance(0.5) {
        a.extend(["--out".into(), inputs.out(rng)]);
    }
}

fn simulate_args(rng: &mut Rng, inputs: &ArgFiles, a: &mut Vec<String>) {
    a.push("simulate".into());
    if rng.chance(0.7) {
        a.extend(["--preset".into(), inputs.preset(rng, false)]);
    }
    if rng.chance(0.2) {
        let case = *rng.pick(&["OC-100-ay3", "RS-100-L", "SWD-80-L-1", "nope", ""]);
        a.extend(["--case".into(), case.into()]);
    }
    if rng.chance(0.85) {
        let m = *rng.pick(&["hold", "ramp", "weave", "HOLD", "sweep", ""]);
        a.extend(["--manoeuvre".into(), m.into()]);
    }
    numeric_options(
        rng,
        a,
        &[
            ("--speed-kph", 0.9, &["100", "50", "0.5"][..]),
            ("--amplitude-deg", 0.9, &["10", "-30", "0"]),
            ("--freq-hz", 0.4, &["1", "0.5"]),
            ("--rate-dps", 0.4, &["100", "500"]),
            ("--duration-s", 0.7, &["2", "1.5", "4"]),
        ],
    );
    if rng.chance(0.9) {
        let csv = if rng.chance(0.8) {
            inputs.files.path(&format!("sim-{}.csv", inputs.index))
        } else {
            inputs.out(rng)
        };
        a.extend(["--csv".into(), csv]);
    }
}

fn measure_args(rng: &mut Rng, inputs: &ArgFiles, a: &mut Vec<String>) {
    a.push("measure".into());
    if rng.chance(0.9) {
        a.extend(["--csv".into(), inputs.measured_csv(rng)]);
    }
    if rng.chance(0.9) {
        let m = *rng.pick(&["weave", "ramp", "sweep", "swd", "hold", ""]);
        a.extend(["--manoeuvre".into(), m.into()]);
    }
    numeric_options(
        rng,
        a,
        &[
            ("--speed-kph", 0.4, &["100", "80"][..]),
            ("--freq-hz", 0.4, &["0.2", "1"]),
            ("--sweep-end-hz", 0.3, &["4"]),
            ("--deadband-torque-nm", 0.3, &["1"]),
        ],
    );
    if rng.chance(0.5) {
        a.push("--json".into());
    }
}

fn sensitivity_args(rng: &mut Rng, inputs: &ArgFiles, a: &mut Vec<String>) {
    a.push("sensitivity".into());
    if rng.chance(0.8) {
        a.extend(["--preset".into(), inputs.preset(rng, true)]);
    }
    if rng.chance(0.7) {
        let named = ["spec.json", "bad-study.json", "missing.json"];
        let spec = inputs.spec_or_study(rng, named, CLI_SPEC, "spec");
        a.extend(["--spec".into(), spec]);
    }
    if rng.chance(0.6) {
        a.extend(["--steps".into(), cli_number(rng)]);
    }
    if rng.chance(0.5) {
        a.push("--json".into());
    }
}

fn optimise_args(rng: &mut Rng, inputs: &ArgFiles, a: &mut Vec<String>) {
    a.push("optimise".into());
    if rng.chance(0.6) {
        a.extend(["--preset".into(), inputs.preset(rng, false)]);
    }
    if rng.chance(0.95) {
        let named = ["study.json", "bad-study.json", "empty.json"];
        let study = inputs.spec_or_study(rng, named, CLI_STUDY, "study");
        a.extend(["--study".into(), study]);
    }
    if rng.chance(0.9) {
        a.extend(["--out".into(), inputs.out(rng)]);
    }
    if rng.chance(0.5) {
        a.push("--json".into());
    }
}

/// Noise: an unknown option, a repeated one, a stray positional, `--opt=value` forms.
fn add_noise(rng: &mut Rng, a: &mut Vec<String>) {
    if rng.chance(0.15) && !a.is_empty() {
        let i = 1 + rng.below(a.len());
        let junk = *rng.pick(&[
            "--bogus", "--json", "stray", "--preset", "-x", "--=", "--json=1",
        ]);
        a.insert(i.min(a.len()), junk.into());
    }
    if rng.chance(0.1) && a.len() >= 3 && a[1].starts_with("--") {
        let v = a.remove(2);
        a[1] = format!("{}={v}", a[1]);
    }
}
