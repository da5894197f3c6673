//! Fuzzing on stable Rust (issue 10 item 6), shared by the full run (`examples/fuzz.rs`) and the
//! short deterministic slice of `cargo test` (`tests/fuzz_slice.rs`).
//!
//! A seeded RNG, mutators for presets, `.tir` files, CSV traces and CLI argument vectors, and
//! one driver per target that pushes each input through the real entry points under
//! `catch_unwind`. A driver counts panics, broken invariants ("bugs" that are not panics: an
//! error that does not name its file, a validated preset that does not load again after a
//! save, a metric value that is not finite, an exit code outside 0/1/2) and the distinct
//! outcome classes, so a run shows what it reached, not only that nothing broke.
//!
//! Every input is a pure function of (seed, target, index): a finding of a long run is
//! replayed alone with `--replay INDEX`, and the file written for it holds the input.

// Each includer (the example, the test) uses a different part of this module.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, Once, mpsc};
use std::time::{Duration, Instant};

use epas_tuner::evaluation::{Cancel, report_metrics};
use epas_tuner::manoeuvre::inputs::{Hold, Weave};
use epas_tuner::metrics::catalogue::{
    SwdRun, SweepEstimator, ramp_metrics, reference_angle_metric, swd_metrics, sweep_metrics,
    weave_metrics,
};
use epas_tuner::metrics::smoothness::{SmoothnessSpec, check_case};
use epas_tuner::metrics::swd_profile::{SWD_FREQ_HZ, SteerDirection};
use epas_tuner::model::tyre::MfTyre;
use epas_tuner::setup::load::{DEFAULT_PRESET_JSON, SetupError, parse_setup, validate};
use epas_tuner::setup::tir::parse_tir;
use epas_tuner::sim::engine::{Model, RackLoad, RunSpec, SimError, SteerInput, simulate};
use epas_tuner::sim::{Trace, ch};

/// The two public tyre files of the repository, the seeds of the `.tir` mutations.
pub const TIR_SEEDS: [&str; 2] = [
    include_str!("../../presets/tyres/Sedan_Pac02Tire.tir"),
    include_str!("../../presets/tyres/PacejkaBook_Defaults.tir"),
];

// ---------------------------------------------------------------------------------------------
// Random numbers

/// SplitMix64: tiny, fast, good enough to pick mutations, and the same on every platform.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (`n` > 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1_u64 << 53) as f64
    }

    pub fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }

    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    pub fn pick<'a, T>(&mut self, xs: &'a [T]) -> &'a T {
        &xs[self.below(xs.len())]
    }
}

// ---------------------------------------------------------------------------------------------
// Targets, statistics, findings

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Target {
    Preset,
    Tir,
    Csv,
    Sim,
    Cli,
}

impl Target {
    pub const ALL: [Target; 5] = [
        Target::Preset,
        Target::Tir,
        Target::Csv,
        Target::Sim,
        Target::Cli,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Target::Preset => "preset",
            Target::Tir => "tir",
            Target::Csv => "csv",
            Target::Sim => "sim",
            Target::Cli => "cli",
        }
    }

    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|t| t.name() == s)
    }

    /// Inputs of a full run (README "Fuzzing"): enough for ≥ 100 000 presets through parse and
    /// validation and ≥ 2 000 simulations, in a few minutes on one slow core.
    pub fn default_inputs(self) -> u64 {
        match self {
            Target::Preset => 100_000,
            Target::Tir => 50_000,
            Target::Csv => 5_000,
            Target::Sim => 2_000,
            Target::Cli => 600,
        }
    }
}

/// The generator of input `index` of `target`: independent of every other input.
pub fn input_rng(seed: u64, target: Target, index: u64) -> Rng {
    let mut rng = Rng::new(
        seed ^ (target as u64 + 1).wrapping_mul(0xA076_1D64_78BD_642F)
            ^ index.wrapping_mul(0xE703_7ED1_A0B4_28DB),
    );
    rng.next_u64();
    rng
}

/// Where the inputs go and how long a single one may take.
#[derive(Debug, Clone)]
pub struct Config {
    pub seed: u64,
    /// Findings (panics, broken invariants) are written here, one file each.
    pub out_dir: PathBuf,
    /// The `epas-tuner` binary for the CLI target.
    pub bin: Option<PathBuf>,
    /// Wall time after which a CLI run is killed (counted as `timeout`, not a bug).
    pub cli_timeout: Duration,
    /// Wall time after which a simulation is cancelled (counted as `slow`, not a bug).
    pub sim_limit: Duration,
}

/// What one target's run did.
#[derive(Debug, Default, Clone)]
pub struct Stats {
    pub inputs: u64,
    /// Presets that went through `parse_setup` (parse and validation), all targets.
    pub parsed: u64,
    /// Simulations run (sim target).
    pub sims: u64,
    pub panics: u64,
    /// Broken invariants that are not panics.
    pub bugs: u64,
    pub classes: BTreeMap<String, u64>,
    pub elapsed_s: f64,
    /// Files written for findings.
    pub findings: Vec<PathBuf>,
}

impl Stats {
    fn class(&mut self, c: impl Into<String>) {
        *self.classes.entry(c.into()).or_default() += 1;
    }

    /// Records a panic or a broken invariant with the input that caused it.
    fn finding(
        &mut self,
        cfg: &Config,
        target: Target,
        index: u64,
        kind: &str,
        detail: &str,
        input: &str,
    ) {
        if kind == "panic" {
            self.panics += 1;
        } else {
            self.bugs += 1;
        }
        self.class(format!("BUG {kind}"));
        let _ = std::fs::create_dir_all(&cfg.out_dir);
        let path = cfg.out_dir.join(format!(
            "{}-{kind}-seed{}-{index}.txt",
            target.name(),
            cfg.seed
        ));
        let text = format!(
            "target {} seed {} index {index}: {kind}\n{detail}\n--- input ---\n{input}",
            target.name(),
            cfg.seed
        );
        if std::fs::write(&path, text).is_ok() {
            eprintln!("finding: {}", path.display());
            self.findings.push(path);
        }
    }

    /// One line per target: inputs, time, panics, bugs, then the outcome classes.
    pub fn report(&self, target: Target) -> String {
        let mut s = format!(
            "{:<7} inputs {:>7}  time {:>7.1} s  panics {}  bugs {}",
            target.name(),
            self.inputs,
            self.elapsed_s,
            self.panics,
            self.bugs
        );
        if self.parsed > 0 {
            let _ = write!(s, "  parse+validate {}", self.parsed);
        }
        if self.sims > 0 {
            let _ = write!(s, "  simulations {}", self.sims);
        }
        let _ = write!(s, "\n        {} outcome classes:", self.classes.len());
        for (c, n) in &self.classes {
            let _ = write!(s, "\n          {n:>7}  {c}");
        }
        s
    }
}

// ---------------------------------------------------------------------------------------------
// Panic capture

static CATCHING: AtomicBool = AtomicBool::new(false);
static LAST_PANIC: Mutex<Option<String>> = Mutex::new(None);

/// Runs `f`, returning a panic as its message and location. While a fuzz input runs, the panic
/// hook records instead of printing (a finding goes to a file); any other panic of the process
/// (another test) still prints as usual.
pub fn guarded<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    static HOOK: Once = Once::new();
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if CATCHING.load(Ordering::Relaxed) {
                let text = format!("{info}");
                if let Ok(mut last) = LAST_PANIC.lock() {
                    *last = Some(text);
                }
            } else {
                previous(info);
            }
        }));
    });
    CATCHING.store(true, Ordering::Relaxed);
    let result = catch_unwind(AssertUnwindSafe(f));
    CATCHING.store(false, Ordering::Relaxed);
    result.map_err(|payload| {
        let recorded = LAST_PANIC.lock().ok().and_then(|mut l| l.take());
        recorded.unwrap_or_else(|| {
            payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "panic without a message".to_owned())
        })
    })
}

/// The variant name of an error's `Debug` form, the outcome class of an error.
fn variant(e: &impl std::fmt::Debug) -> String {
    let d = format!("{e:?}");
    d.split([' ', '(', '{']).next().unwrap_or("").to_owned()
}

// ---------------------------------------------------------------------------------------------
// JSON mutation: a tree that keeps key order, duplicate keys and the text of every number, so
// a mutation can write what serde_json::Value cannot (1e400, -0, `NaN`, a key twice).

#[derive(Debug, Clone)]
pub enum J {
    /// A number or literal (or any raw text put in by a mutation).
    Raw(String),
    /// A string, its inner text as written (escapes kept).
    Str(String),
    Arr(Vec<J>),
    /// Keys as written inside their quotes.
    Obj(Vec<(String, J)>),
}

/// Parses well-formed JSON (only the repository's own files) into a [`J`] tree.
pub fn parse_tree(text: &str) -> J {
    fn skip(b: &[u8], i: &mut usize) {
        while *i < b.len() && b[*i].is_ascii_whitespace() {
            *i += 1;
        }
    }
    fn string(s: &str, i: &mut usize) -> String {
        let b = s.as_bytes();
        let start = *i + 1;
        let mut k = start;
        while b[k] != b'"' {
            k += if b[k] == b'\\' { 2 } else { 1 };
        }
        *i = k + 1;
        s[start..k].to_owned()
    }
    fn value(s: &str, i: &mut usize) -> J {
        let b = s.as_bytes();
        skip(b, i);
        match b[*i] {
            b'{' => {
                *i += 1;
                let mut v = Vec::new();
                loop {
                    skip(b, i);
                    if b[*i] == b'}' {
                        *i += 1;
                        return J::Obj(v);
                    }
                    if b[*i] == b',' {
                        *i += 1;
                        skip(b, i);
                    }
                    let key = string(s, i);
                    skip(b, i);
                    *i += 1; // ':'
                    let val = value(s, i);
                    v.push((key, val));
                    skip(b, i);
                    if b[*i] == b',' {
                        *i += 1;
                    }
                }
            }
            b'[' => {
                *i += 1;
                let mut v = Vec::new();
                loop {
                    skip(b, i);
                    if b[*i] == b']' {
                        *i += 1;
                        return J::Arr(v);
                    }
                    v.push(value(s, i));
                    skip(b, i);
                    if b[*i] == b',' {
                        *i += 1;
                    }
                }
            }
            b'"' => J::Str(string(s, i)),
            _ => {
                let start = *i;
                while *i < b.len() && !b",]} \n\r\t".contains(&b[*i]) {
                    *i += 1;
                }
                J::Raw(s[start..*i].to_owned())
            }
        }
    }
    let mut i = 0;
    value(text, &mut i)
}

/// The tree as JSON text, pretty or compact.
pub fn write_tree(j: &J, pretty: bool) -> String {
    fn go(j: &J, out: &mut String, pretty: bool, depth: usize) {
        let nl = |out: &mut String, d: usize| {
            if pretty {
                out.push('\n');
                for _ in 0..d {
                    out.push_str("  ");
                }
            }
        };
        match j {
            J::Raw(r) => out.push_str(r),
            J::Str(s) => {
                out.push('"');
                out.push_str(s);
                out.push('"');
            }
            J::Arr(v) => {
                out.push('[');
                for (k, x) in v.iter().enumerate() {
                    if k > 0 {
                        out.push(',');
                    }
                    nl(out, depth + 1);
                    go(x, out, pretty, depth + 1);
                }
                if !v.is_empty() {
                    nl(out, depth);
                }
                out.push(']');
            }
            J::Obj(v) => {
                out.push('{');
                for (k, (key, x)) in v.iter().enumerate() {
                    if k > 0 {
                        out.push(',');
                    }
                    nl(out, depth + 1);
                    out.push('"');
                    out.push_str(key);
                    out.push_str(if pretty { "\": " } else { "\":" });
                    go(x, out, pretty, depth + 1);
                }
                if !v.is_empty() {
                    nl(out, depth);
                }
                out.push('}');
            }
        }
    }
    let mut out = String::new();
    go(j, &mut out, pretty, 0);
    out
}

fn children(j: &J) -> usize {
    match j {
        J::Arr(v) => v.len(),
        J::Obj(v) => v.len(),
        _ => 0,
    }
}

/// A random node: from the root, stop with probability `stop` at each container.
fn descend<'a>(mut cur: &'a mut J, rng: &mut Rng, stop: f64) -> &'a mut J {
    loop {
        let n = children(cur);
        if n == 0 || rng.chance(stop) {
            return cur;
        }
        let i = rng.below(n);
        cur = match cur {
            J::Arr(v) => &mut v[i],
            J::Obj(v) => &mut v[i].1,
            _ => return cur,
        };
    }
}

/// A random container (object or array) with at least one element.
fn descend_container<'a>(mut cur: &'a mut J, rng: &mut Rng, stop: f64) -> &'a mut J {
    loop {
        let n = children(cur);
        let i = rng.below(n.max(1));
        let child_is_container = match &*cur {
            J::Arr(v) => v.get(i).is_some_and(|c| children(c) > 0),
            J::Obj(v) => v.get(i).is_some_and(|c| children(&c.1) > 0),
            _ => false,
        };
        if !child_is_container || rng.chance(stop) {
            return cur;
        }
        cur = match cur {
            J::Arr(v) => &mut v[i],
            J::Obj(v) => &mut v[i].1,
            _ => return cur,
        };
    }
}

/// Numbers and values a careless or hostile file holds instead of the expected one.
const JSON_EXTREMES: &[&str] = &[
    "1e308",
    "-1e308",
    "0",
    "-0",
    "-0.0",
    "1e-308",
    "5e-324",
    "-5e-324",
    "1e309",
    "-1e400",
    "18446744073709551615",
    "18446744073709551616",
    "-9223372036854775809",
    "4294967295",
    "4294967296",
    "123456789012345678901234567890",
    "1.7976931348623157e308",
    "-1",
    "0.5",
    "1.5",
    "1000000",
    "1000001",
    "\"NaN\"",
    "\"nan\"",
    "\"inf\"",
    "\"-Infinity\"",
    "\"1e3\"",
    "\"\"",
    "\"\\u0000\"",
    "\"\\ud800\"",
    "null",
    "true",
    "false",
    "[]",
    "{}",
    "[1, 2, 3]",
    "[null]",
    "{\"x\": 1}",
    "NaN",
    "Infinity",
    "-",
    "01",
    "1.",
    ".5",
    "+1",
    "0x10",
];

/// Extreme numbers only (valid JSON numbers; some beyond f64 or u64).
const NUMBER_EXTREMES: &[&str] = &[
    "1e308",
    "-1e308",
    "0",
    "-0",
    "-0.0",
    "1e-308",
    "5e-324",
    "18446744073709551615",
    "4294967296",
    "1e309",
    "-1",
    "0.5",
    "1000000",
    "1000001",
    "1e15",
];

/// Mild scale factors: mostly keep a preset valid, so the simulation gets odd but legal cars.
const MILD_FACTORS: &[f64] = &[0.0, 0.5, 0.8, 0.9, 1.1, 1.25, 2.0, 5.0, -1.0, 1e-3, 1e3];

fn scale_raw(raw: &str, factor: f64) -> Option<String> {
    let v: f64 = raw.parse().ok()?;
    let w = v * factor;
    let integer = !raw.contains(['.', 'e', 'E']);
    Some(if integer && w.fract() == 0.0 && w.abs() < 9e15 {
        format!("{}", w as i64)
    } else {
        format!("{w:e}")
    })
}

/// One structural or value mutation of the tree.
fn mutate_tree(root: &mut J, rng: &mut Rng) {
    let snapshot = if rng.chance(0.05) {
        Some(root.clone())
    } else {
        None
    };
    match rng.below(12) {
        // A number replaced by an extreme number: still the right type, so it reaches the
        // validation rather than the schema.
        0 | 1 => {
            let node = descend(root, rng, 0.0);
            if let J::Raw(r) = node
                && r.parse::<f64>().is_ok()
            {
                *r = rng.pick(NUMBER_EXTREMES).to_string();
            }
        }
        // Replace a leaf (or a whole subtree) by anything.
        2 | 3 => {
            let node = descend(root, rng, 0.02);
            *node = J::Raw(rng.pick(JSON_EXTREMES).to_string());
        }
        // Scale a number.
        4 | 5 => {
            let node = descend(root, rng, 0.0);
            if let J::Raw(r) = node
                && let Some(s) = scale_raw(r, *rng.pick(MILD_FACTORS))
            {
                *r = s;
            }
        }
        // Drop, duplicate, rename or reorder a key; resize, reverse or pad an array.
        6..=8 => {
            let node = descend_container(root, rng, 0.3);
            match node {
                J::Obj(v) if !v.is_empty() => {
                    let i = rng.below(v.len());
                    match rng.below(6) {
                        0 | 1 => {
                            v.remove(i);
                        }
                        2 => {
                            let e = v[i].clone();
                            let at = rng.below(v.len() + 1);
                            v.insert(at, e);
                        }
                        3 => {
                            let suffix = *rng.pick(&["_x", "", " ", "S"]);
                            v[i].0 = if suffix.is_empty() {
                                v[i].0.to_uppercase()
                            } else {
                                format!("{}{suffix}", v[i].0)
                            };
                        }
                        4 => {
                            let j = rng.below(v.len());
                            v.swap(i, j);
                        }
                        _ => {
                            let e = v.remove(i);
                            v.insert(0, e);
                        }
                    }
                }
                J::Arr(v) if !v.is_empty() => match rng.below(6) {
                    0 => v.clear(),
                    1 => v.truncate(1),
                    2 => {
                        v.pop();
                    }
                    3 => {
                        let last = v[v.len() - 1].clone();
                        let k = *rng.pick(&[1_usize, 2, 10, 300]);
                        v.extend(std::iter::repeat_n(last, k));
                    }
                    4 => v.reverse(),
                    _ => {
                        let at = rng.below(v.len() + 1);
                        v.insert(at, J::Raw(rng.pick(JSON_EXTREMES).to_string()));
                    }
                },
                _ => {}
            }
        }
        // Deep nesting, around serde_json's recursion limit of 128 and far beyond it.
        9 => {
            let depth = *rng.pick(&[64_usize, 127, 128, 129, 5000]);
            let node = descend(root, rng, 0.1);
            *node = J::Raw(format!("{}{}", "[".repeat(depth), "]".repeat(depth)));
        }
        // A subtree moved to another place: right syntax, wrong shape.
        _ => {
            let mut donor = root.clone();
            let piece = descend(&mut donor, rng, 0.3).clone();
            *descend(root, rng, 0.1) = piece;
        }
    }
    if let Some(s) = snapshot {
        // Occasionally restore: the text mutations below then act on the intact preset.
        *root = s;
    }
}

/// Mutations of the text itself: truncation, stray characters, line endings, a BOM.
fn mutate_text(text: &mut String, rng: &mut Rng) {
    let boundary = |t: &str, rng: &mut Rng| {
        let mut i = rng.below(t.len() + 1);
        while !t.is_char_boundary(i) {
            i -= 1;
        }
        i
    };
    match rng.below(7) {
        0 => {
            let i = boundary(text, rng);
            text.truncate(i);
        }
        1 => {
            let i = boundary(text, rng);
            let c = *rng.pick(&['{', '}', '[', ']', ',', ':', '"', '\\', '-', 'e', '\0', 'é']);
            text.insert(i, c);
        }
        2 => {
            let i = boundary(text, rng);
            if let Some(c) = text[i..].chars().next() {
                text.replace_range(i..i + c.len_utf8(), "");
            }
        }
        3 => *text = text.replace('\n', "\r\n"),
        4 => text.insert(0, '\u{feff}'),
        5 => {
            let tail: &[&str] = &["}", " ", "\n{}", ",", "\0"];
            let piece = rng.pick(tail);
            text.push_str(piece);
        }
        _ => {
            let a = boundary(text, rng);
            let b = boundary(text, rng);
            let (a, b) = (a.min(b), a.max(b).min(a + 200));
            let mut b = b;
            while !text.is_char_boundary(b) {
                b -= 1;
            }
            let piece = text[a..b].to_owned();
            text.insert_str(a, &piece);
        }
    }
}

/// A mutated preset. `mild`: only a few scaled numbers, so that it often still validates.
pub fn mutated_preset(base: &J, rng: &mut Rng, mild: bool) -> String {
    let mut tree = base.clone();
    if mild {
        for _ in 0..1 + rng.below(3) {
            let node = descend(&mut tree, rng, 0.0);
            if let J::Raw(r) = node
                && let Some(s) = scale_raw(r, *rng.pick(MILD_FACTORS))
            {
                *r = s;
            }
        }
        return write_tree(&tree, rng.chance(0.5));
    }
    let n = 1 + rng.below(4);
    for _ in 0..n {
        mutate_tree(&mut tree, rng);
    }
    let mut text = write_tree(&tree, rng.chance(0.5));
    if rng.chance(0.15) {
        mutate_text(&mut text, rng);
    }
    text
}

/// Checks of one preset text: no panic, every error names the file, a preset that validates
/// still validates (`validate`) and loads again from its saved (serialized) form.
fn check_preset(
    text: &str,
    stats: &mut Stats,
    cfg: &Config,
    target: Target,
    index: u64,
) -> Option<epas_tuner::setup::Setup> {
    const LABEL: &str = "fuzz-preset.json";
    stats.parsed += 1;
    let result = match guarded(|| parse_setup(text, LABEL)) {
        Ok(r) => r,
        Err(p) => {
            stats.finding(cfg, target, index, "panic", &p, text);
            return None;
        }
    };
    match result {
        Ok(setup) => {
            let again = guarded(|| {
                validate(&setup).map_err(|e| e.to_string())?;
                let saved = serde_json::to_string_pretty(&setup).map_err(|e| e.to_string())?;
                parse_setup(&saved, LABEL)
                    .map(|_| ())
                    .map_err(|e| format!("{e}\n--- saved ---\n{saved}"))
            });
            match again {
                Ok(Ok(())) => {
                    stats.class("valid");
                    Some(setup)
                }
                Ok(Err(e)) => {
                    stats.finding(cfg, target, index, "no-round-trip", &e, text);
                    None
                }
                Err(p) => {
                    stats.finding(cfg, target, index, "panic", &p, text);
                    None
                }
            }
        }
        Err(e) => {
            let message = e.to_string();
            if !message.contains(LABEL) {
                stats.finding(cfg, target, index, "error-without-file", &message, text);
            }
            stats.class(match &e {
                SetupError::Invalid { problems, .. } => {
                    // The first problem's top-level section: which validator answered.
                    let section = problems
                        .first()
                        .map(|p| p.path.split(['.', '[']).next().unwrap_or("").to_owned())
                        .unwrap_or_default();
                    format!("Invalid ({section})")
                }
                other => variant(other),
            });
            None
        }
    }
}

fn preset_base() -> J {
    parse_tree(DEFAULT_PRESET_JSON)
}

// ---------------------------------------------------------------------------------------------
// .tir mutation

const TIR_VALUES: &[&str] = &[
    "1e308",
    "-1e308",
    "0",
    "-0",
    "1e-308",
    "5e-324",
    "1D400",
    "1e400",
    "-1d-400",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "''",
    "'text'",
    "'unterminated",
    "\"x\"",
    "1.0.0",
    "1e",
    "D",
    "--1",
    "61",
    "62",
    "5",
    "52",
    "'PAC2002'",
    "'MF61'",
    "'mm'",
    "'meter'",
    "",
    "1 2",
    "=",
    "$",
    "!x",
];

/// A mutated `.tir` text.
pub fn mutated_tir(rng: &mut Rng) -> String {
    let base = *rng.pick(&TIR_SEEDS);
    let mut lines: Vec<String> = base.lines().map(str::to_owned).collect();
    let n = 1 + rng.below(4);
    for _ in 0..n {
        if lines.is_empty() {
            lines.push(String::new());
        }
        let i = rng.below(lines.len());
        match rng.below(10) {
            // A value replaced.
            0..=3 => {
                if let Some((key, _)) = lines[i].split_once('=') {
                    lines[i] = format!("{key}= {}", rng.pick(TIR_VALUES));
                }
            }
            // A number scaled (keeps most files convertible, so the tyre model gets them).
            4 => {
                if let Some((key, rest)) = lines[i].split_once('=') {
                    let value = rest.split(['$', '!']).next().unwrap_or("").trim();
                    if let Ok(v) = value.parse::<f64>() {
                        lines[i] = format!("{key}= {:e}", v * rng.pick(MILD_FACTORS));
                    }
                }
            }
            5 => {
                lines.remove(i);
            }
            6 => {
                let l = lines[i].clone();
                lines.insert(rng.below(lines.len() + 1), l);
            }
            7 => {
                let junk = *rng.pick(&[
                    "[",
                    "[]",
                    "[A",
                    "[[X]]",
                    "[UNITS]",
                    "LENGTH = 'mm'",
                    "= 5",
                    "{",
                    "FITTYP = 61",
                    "FITTYP = 'x'",
                    "PROPERTY_FILE_FORMAT = 'PAC2002'",
                    "FNOMIN = 0",
                    "LFZO = -1",
                    "PKY1 = 5",
                    "\u{0}",
                    "é = 1",
                ]);
                lines.insert(i, junk.to_owned());
            }
            8 => lines[i] = lines[i].to_lowercase(),
            _ => {
                let l = &mut lines[i];
                let mut k = rng.below(l.len() + 1);
                while !l.is_char_boundary(k) {
                    k -= 1;
                }
                l.insert(
                    k,
                    *rng.pick(&['\'', '"', '$', '!', '=', '[', ']', 'é', '\t']),
                );
            }
        }
    }
    let sep = if rng.chance(0.2) { "\r\n" } else { "\n" };
    let mut text = lines.join(sep);
    if rng.chance(0.05) {
        text.insert(0, '\u{feff}');
    }
    if rng.chance(0.05) {
        let mut k = rng.below(text.len() + 1);
        while !text.is_char_boundary(k) {
            k -= 1;
        }
        text.truncate(k);
    }
    text
}

fn run_tir(text: &str, stats: &mut Stats, cfg: &Config, index: u64) {
    const LABEL: &str = "fuzz.tir";
    let outcome = guarded(|| -> Result<String, String> {
        let file = parse_tir(text, LABEL).map_err(|e| format!("E{}\n{e}", variant(&e)))?;
        let c = file
            .to_coefficients()
            .map_err(|e| format!("E{}\n{e}", variant(&e)))?;
        let tyre = match MfTyre::new(&c) {
            Ok(t) => t,
            Err(e) => return Ok(format!("tyre refused: {}", variant(&e))),
        };
        let mut finite = true;
        for fz in [1.0, 0.5 * c.fnomin, c.fnomin, 3.0 * c.fnomin] {
            for slip in [0.0, 0.02, -0.1, 1.0, -30.0] {
                let f = tyre.forces(fz, slip);
                finite &= f.fy_n.is_finite() && f.mz_nm.is_finite();
            }
            finite &= tyre.relaxation_length_m(fz).is_finite() || !fz.is_finite();
        }
        Ok(if finite {
            "tyre ok, forces finite".to_owned()
        } else {
            "tyre ok, forces not finite (the engine reports the divergence)".to_owned()
        })
    });
    match outcome {
        Ok(Ok(class)) => stats.class(class),
        Ok(Err(e)) => {
            let (class, message) = e.split_once('\n').unwrap_or((&e, ""));
            if !message.contains(LABEL) {
                stats.finding(cfg, Target::Tir, index, "error-without-file", message, text);
            }
            stats.class(format!("error {}", &class[1..]));
        }
        Err(p) => stats.finding(cfg, Target::Tir, index, "panic", &p, text),
    }
}

// ---------------------------------------------------------------------------------------------
// CSV traces

#[derive(Debug, Clone, Copy)]
enum Shape {
    Weave,
    Ramp,
    Sweep,
    Swd,
    Noise,
    Constant,
}

/// Column names and rows of a run.
type Table = (Vec<String>, Vec<Vec<f64>>);

/// Real runs of the default car (simulated once per process): an on-centre weave like
/// OC-100-ay3 (100 Hz), a sine with dwell (200 Hz), a frequency sweep like FS-100-ay3 and a
/// ramp like RS-100 (100 Hz), so that every extraction gets data it accepts (the A8 checks
/// refuse synthetic sweeps and ramps whose speed is not held) and the mutations start from
/// there, not only from the synthetic shapes.
fn simulated_bases() -> &'static [Table] {
    use epas_tuner::manoeuvre::inputs::{Ramp, SineWithDwell, Sweep};
    use epas_tuner::setup::load::default_setup;
    static BASES: std::sync::OnceLock<Vec<Table>> = std::sync::OnceLock::new();
    BASES.get_or_init(|| {
        let setup = default_setup().expect("the default preset loads");
        let model = Model::new(&setup, None).expect("the default car builds");
        let mut inputs: Vec<Box<dyn SteerInput>> = vec![
            Box::new(Weave {
                amplitude_deg: 15.0,
                freq_hz: 0.2,
                cycles: 6,
                fade_in_cycles: 1,
                settle_s: 3.0,
            }),
            Box::new(SineWithDwell {
                amplitude_deg: 40.0,
                sign: 1.0,
                freq_hz: SWD_FREQ_HZ,
                dwell_s: 0.5,
                // The FMVSS zeroing range needs 1 s before the steer starts.
                settle_s: 1.5,
                after_s: 3.0,
            }),
            // Shorter than FS-100-ay3's 90 s to keep the set-up quick; same band and ay level.
            Box::new(
                Sweep {
                    amplitude_deg: 12.0,
                    start_hz: 0.2,
                    end_hz: 4.0,
                    sweep_s: 30.0,
                    taper_s: 2.0,
                    settle_s: 3.0,
                    rest_s: 3.0,
                }
                .input(),
            ),
            // RS-100: 13.5 °/s from a 3 s straight to 0.55 g, held 1 s.
            Box::new(Ramp::new(1.0, 13.5, 3.0, 0.55, 180.0, 1.0)),
        ];
        inputs
            .iter_mut()
            // The SWD block needs at least 200 Hz.
            .zip([(100.0, 0.01), (80.0, 0.005), (100.0, 0.01), (100.0, 0.01)])
            .filter_map(|(input, (speed, interval))| {
                let mut spec = RunSpec::at_speed(speed);
                spec.record_interval_s = Some(interval);
                let trace = simulate(&model, &spec, input.as_mut()).ok()?;
                let names = trace.channels().iter().map(|c| c.name.clone()).collect();
                let rows = (0..trace.len())
                    .map(|i| trace.channels().iter().map(|c| c.data[i]).collect())
                    .collect();
                Some((names, rows))
            })
            .collect()
    })
}

/// A measured-looking run of one manoeuvre, then mutated as text.
pub fn mutated_csv(rng: &mut Rng) -> String {
    mutated_csv_hinted(rng).0
}

/// [`mutated_csv`] and, for a real simulated run, the manoeuvre it is (0 weave, 1 ramp, 2 sweep, 3 SWD), so
/// that the extraction is mostly the one that fits.
fn mutated_csv_hinted(rng: &mut Rng) -> (String, Option<usize>) {
    let mut hint = None;
    let shape = *rng.pick(&[
        Shape::Weave,
        Shape::Ramp,
        Shape::Sweep,
        Shape::Swd,
        Shape::Noise,
        Shape::Constant,
    ]);
    let rows = *rng.pick(&[0_usize, 1, 2, 9, 10, 11, 50, 400, 1000, 2000]);
    let dt = *rng.pick(&[0.01, 0.01, 0.005, 0.001, 0.1, 1.0, 1e-9, 1e6]);
    let t0 = *rng.pick(&[0.0, 0.0, 3.0, -5.0, 1e9]);
    let freq = *rng.pick(&[0.2, 0.5, 1.0, 2.0]);
    let amp = *rng.pick(&[5.0, 20.0, 90.0, 700.0, 1e300]);
    let speed = *rng.pick(&[100.0, 80.0, 0.0, 300.0]);
    let mut names: Vec<String> = ch::REQUIRED.iter().map(|s| s.to_string()).collect();
    if rng.chance(0.2) {
        names.push(ch::RIM_TORQUE_NM.to_owned());
    }
    let mut data: Vec<Vec<f64>> = Vec::with_capacity(rows);
    let real = simulated_bases();
    let synthetic_rows = if !real.is_empty() && rng.chance(0.5) {
        let which = rng.below(real.len());
        let (n, d) = &real[which];
        // The extraction that fits: 0 weave, 3 SWD, 2 sweep, 1 ramp.
        hint = Some([0, 3, 2, 1][which]);
        names = n.clone();
        let keep = *rng.pick(&[d.len(), d.len(), d.len() / 2, 500, 10]);
        data.extend(d.iter().take(keep).cloned());
        0
    } else {
        rows
    };
    for i in 0..synthetic_rows {
        let t = t0 + i as f64 * dt;
        let tau = i as f64 * dt;
        let (swa, rate) = match shape {
            Shape::Weave => {
                let w = 2.0 * std::f64::consts::PI * freq;
                (amp * (w * tau).sin(), amp * w * (w * tau).cos())
            }
            Shape::Ramp => {
                let s = (tau - 1.0).max(0.0);
                (amp.min(13.5 * s), if s > 0.0 { 13.5 } else { 0.0 })
            }
            Shape::Sweep => {
                let f = 0.2 + 3.8 * tau / (rows as f64 * dt).max(1e-9);
                let ph = 2.0 * std::f64::consts::PI * f * tau;
                (amp * ph.sin(), amp * ph.cos())
            }
            Shape::Swd => {
                let s = tau - 1.0;
                let w = 2.0 * std::f64::consts::PI * SWD_FREQ_HZ;
                let a = if s <= 0.0 {
                    0.0
                } else if s < 0.75 / SWD_FREQ_HZ {
                    amp * (w * s).sin()
                } else if s < 0.75 / SWD_FREQ_HZ + 0.5 {
                    -amp
                } else {
                    0.0
                };
                (a, 0.0)
            }
            Shape::Noise => (rng.range(-amp, amp), rng.range(-amp, amp)),
            Shape::Constant => (amp, 0.0),
        };
        let ay = 0.004 * swa;
        let swt = 0.1 * swa + 1.0 * (rate / 5.0).tanh() + 0.05 * rng.range(-1.0, 1.0);
        let mut row = vec![
            t,
            swa,
            swt,
            ay,
            0.3 * swa,
            speed,
            2.5 * ay,
            -0.5 * ay,
            0.15 * swa,
            3.0 * swt,
        ];
        if names.len() > row.len() {
            row.push(swt * 1.01);
        }
        data.push(row);
    }
    // Structural mutations on the numbers.
    let n = if hint.is_some() && rng.chance(0.6) {
        0
    } else {
        rng.below(3)
    };
    for _ in 0..n {
        if data.is_empty() {
            break;
        }
        let r = rng.below(data.len());
        match rng.below(5) {
            0 => {
                let row = data[r].clone();
                data.insert(r, row); // repeated time
            }
            1 => {
                let s = rng.below(data.len());
                data.swap(r, s);
            }
            2 => {
                data.remove(r);
            }
            3 => {
                let c = rng.below(data[r].len());
                data[r][c] = *rng.pick(&[1e300, -1e300, 0.0, -0.0, 5e-324, f64::MAX]);
            }
            _ => data.reverse(),
        }
    }
    // Header mutations: a column renamed, dropped or given twice.
    let mut drop_col = None;
    if rng.chance(0.15) {
        let c = rng.below(names.len());
        match rng.below(4) {
            0 => names[c] = names[c].to_uppercase(),
            1 => drop_col = Some(c),
            2 => names[c] = names[(c + 1) % names.len()].clone(),
            _ => names[c] = format!(" {} ", names[c]),
        }
    }
    let sep = if rng.chance(0.05) { ";" } else { "," };
    let eol = if rng.chance(0.2) { "\r\n" } else { "\n" };
    let keep = |k: usize| drop_col != Some(k);
    let mut text = String::new();
    let header: Vec<&str> = names
        .iter()
        .enumerate()
        .filter(|(k, _)| keep(*k))
        .map(|(_, s)| s.as_str())
        .collect();
    text.push_str(&header.join(sep));
    text.push_str(eol);
    let cell_bad = rng.chance(0.3);
    for row in &data {
        let mut cells: Vec<String> = row
            .iter()
            .enumerate()
            .filter(|(k, _)| keep(*k))
            .map(|(_, v)| format!("{v:.9}"))
            .collect();
        if cell_bad && rng.chance(0.01) && !cells.is_empty() {
            let c = rng.below(cells.len());
            cells[c] = rng
                .pick(&[
                    "NaN", "nan", "inf", "-inf", "", " ", "1e400", "-0", "1e-400", "0x10", "1,5",
                    "+5", ".5", "5.", "1_000", "１", "\"1\"",
                ])
                .to_string();
        }
        text.push_str(&cells.join(sep));
        text.push_str(eol);
    }
    if rng.chance(0.1) {
        mutate_text(&mut text, rng);
    }
    if rng.chance(0.02) {
        text.clear();
    }
    (text, hint)
}

/// Parses a CSV as `measure` does and runs the metric extraction `measure` runs on it.
fn run_csv(
    text: &str,
    hint: Option<usize>,
    rng: &mut Rng,
    stats: &mut Stats,
    cfg: &Config,
    index: u64,
) {
    const LABEL: &str = "fuzz.csv";
    // One in 16 goes through the file reader itself; the rest through the same parser in
    // memory, which keeps the run fast.
    let via_file = index.is_multiple_of(16);
    let manoeuvre = match hint {
        Some(m) if rng.chance(0.8) => m,
        _ => rng.below(4),
    };
    let any_freq = rng.range(0.01, 20.0);
    let mut freq_hz = *rng.pick(&[0.2, 0.2, 0.2, 0.5, 1.0, 0.01, 20.0, any_freq]);
    let sweep_end_hz = *rng.pick(&[4.0, 0.01, 20.0]);
    let mut speed_kph = *rng.pick(&[None, Some(100.0), Some(80.0), Some(250.0), Some(1e-9)]);
    // A real run mostly gets the options it was made with, so that its extraction reaches the
    // metric code (the A8 speed checks refuse a wrong --speed-kph before it).
    if hint.is_some() && rng.chance(0.6) {
        freq_hz = 0.2;
        speed_kph = None;
    }
    let deadband = *rng.pick(&[1.0, 0.5, 1e-9, 20.0]);
    let path = cfg
        .out_dir
        .join(format!("csv-input-{}.csv", std::process::id()));
    if via_file {
        let _ = std::fs::create_dir_all(&cfg.out_dir);
        let _ = std::fs::write(&path, text);
    }
    let outcome = guarded(|| -> Result<(String, Vec<String>), String> {
        let trace = if via_file {
            Trace::read_csv(&path, &ch::REQUIRED)
        } else {
            Trace::from_csv_str(text, LABEL)
                .and_then(|t| t.require(&ch::REQUIRED, LABEL).map(|()| t))
        }
        .map_err(|e| format!("E{}\n{e}", variant(&e)))?;
        let sign = trace
            .get(ch::SWA_DEG)
            .and_then(|s| s.iter().find(|v| v.abs() > 5.0))
            .map_or(1.0, |v| v.signum());
        let options = epas_tuner::setup::MetricOptions {
            deadband_torque_nm: deadband,
            ..Default::default()
        };
        let (name, spec, extracted) = match manoeuvre {
            0 => (
                "weave",
                SmoothnessSpec::Weave { freq_hz },
                weave_metrics(&trace, freq_hz, speed_kph, None),
            ),
            1 => {
                let mut v = ramp_metrics(&[&trace], &options, speed_kph);
                v.push(reference_angle_metric(&[&trace]));
                ("ramp", SmoothnessSpec::Ramp, v)
            }
            2 => (
                "sweep",
                SmoothnessSpec::Sweep {
                    end_hz: sweep_end_hz,
                },
                sweep_metrics(&trace, SweepEstimator::WelchH1, speed_kph),
            ),
            _ => (
                "swd",
                SmoothnessSpec::SineWithDwell {
                    freq_hz: SWD_FREQ_HZ,
                    direction: if sign >= 0.0 {
                        SteerDirection::Left
                    } else {
                        SteerDirection::Right
                    },
                },
                swd_metrics(&[SwdRun {
                    trace: &trace,
                    sign,
                    multiplier: None,
                }]),
            ),
        };
        let smooth = check_case(spec, &trace);
        // The contract is what `measure` reports: `report_metrics` turns a non-finite block
        // result into a refusal, so every row is a finite value or a refusal with a reason.
        let map = extracted.iter().cloned().collect();
        let rows = report_metrics(&map, &Default::default());
        let mut broken = Vec::new();
        let mut values = 0;
        for (id, _) in &extracted {
            let Some(row) = rows.iter().find(|r| r.id == *id) else {
                broken.push(format!("metric {id} is not in the report"));
                continue;
            };
            match (row.value, &row.refused) {
                (Some(v), None) if v.is_finite() => values += 1,
                (None, Some(reason)) if !reason.is_empty() => {}
                other => broken.push(format!("metric {id}: {other:?}")),
            }
        }
        // A figure that is not a number must fail the check, never pass it.
        for c in &smooth.checks {
            if c.passed && !c.value.is_finite() {
                broken.push(format!("smoothness figure passed: {}", c.describe()));
            }
        }
        Ok((
            format!(
                "{name}: {values}/{} values, smoothness {:?}",
                extracted.len(),
                smooth.status
            ),
            broken,
        ))
    });
    match outcome {
        Ok(Ok((class, broken))) => {
            if !broken.is_empty() {
                stats.finding(
                    cfg,
                    Target::Csv,
                    index,
                    "non-finite-metric",
                    &broken.join("\n"),
                    text,
                );
            }
            stats.class(class);
        }
        Ok(Err(e)) => {
            let (class, message) = e.split_once('\n').unwrap_or((&e, ""));
            let label = if via_file {
                path.display().to_string()
            } else {
                LABEL.to_owned()
            };
            if !message.contains(&label) {
                stats.finding(cfg, Target::Csv, index, "error-without-file", message, text);
            }
            stats.class(format!("error {}", &class[1..]));
        }
        Err(p) => stats.finding(cfg, Target::Csv, index, "panic", &p, text),
    }
    if via_file {
        let _ = std::fs::remove_file(&path);
    }
}

// ---------------------------------------------------------------------------------------------
// Short simulations of mutated presets that validate

fn run_sim(base: &J, rng: &mut Rng, stats: &mut Stats, cfg: &Config, index: u64) {
    // Mutate until the preset validates (most mild mutations do), at most 50 tries.
    let mut found = None;
    for _ in 0..50 {
        let text = mutated_preset(base, rng, true);
        if let Some(setup) = check_preset(&text, stats, cfg, Target::Sim, index) {
            found = Some((text, setup));
            break;
        }
    }
    let Some((text, setup)) = found else {
        stats.class("no valid mutation in 50 tries");
        return;
    };
    let any_speed = rng.range(0.1, 250.0);
    let speed = *rng.pick(&[100.0, 100.0, 0.1, 30.0, 250.0, any_speed]);
    let any_amp = rng.range(-720.0, 720.0);
    let amp = *rng.pick(&[5.0, -20.0, 90.0, 720.0, -720.0, 0.0, any_amp]);
    let weave = rng.chance(0.3);
    let mut spec = RunSpec::at_speed(speed);
    spec.record_interval_s = Some(0.01);
    if rng.chance(0.1) {
        spec.assist = false;
    }
    if rng.chance(0.1) {
        spec.rack_load = RackLoad::Spring {
            stiffness_n_per_m: 1e5,
        };
    }
    let cancel = Cancel::default();
    spec.cancel = Some(cancel.clone());
    let mut input: Box<dyn SteerInput> = if weave {
        // The OC-100-ay3 weave shortened: 2 cycles at 2 Hz after a 0.3 s settle.
        Box::new(Weave {
            amplitude_deg: amp.clamp(-30.0, 30.0),
            freq_hz: 2.0,
            cycles: 2,
            fade_in_cycles: 1,
            settle_s: 0.3,
        })
    } else {
        Box::new(Hold::new(amp, rng.range(1.2, 2.0)))
    };
    // A watchdog cancels a run that takes too long (a legal but very small step, say).
    let (done, wait) = mpsc::channel::<()>();
    let limit = cfg.sim_limit;
    let watchdog = {
        let cancel = cancel.clone();
        std::thread::spawn(move || {
            if wait.recv_timeout(limit).is_err() {
                cancel.cancel();
            }
        })
    };
    stats.sims += 1;
    let started = Instant::now();
    let outcome = guarded(|| -> Result<Result<Trace, SimError>, String> {
        let model = Model::new(&setup, None).map_err(|e| {
            // "tyres.front: tyre `…`: PKY1 = 5 is invalid: …" → "Tyre PKY1".
            let text = e.to_string();
            let key = text
                .split("`: ")
                .nth(1)
                .and_then(|r| r.split(' ').next())
                .unwrap_or("");
            format!("{} {key}", variant(&e))
        })?;
        Ok(simulate(&model, &spec, input.as_mut()))
    });
    let _ = done.send(());
    let _ = watchdog.join();
    match outcome {
        // Validation promises a usable preset: one the model refuses is a bug.
        Ok(Err(model_error)) => stats.finding(
            cfg,
            Target::Sim,
            index,
            "validated-preset-without-model",
            &model_error,
            &text,
        ),
        Ok(Ok(Ok(trace))) => {
            let bad = trace
                .channels()
                .iter()
                .find(|c| c.data.iter().any(|v| !v.is_finite()));
            if let Some(c) = bad {
                stats.finding(
                    cfg,
                    Target::Sim,
                    index,
                    "non-finite-trace",
                    &format!("channel {} is not finite in a run that succeeded", c.name),
                    &text,
                );
            } else if trace.is_empty() {
                stats.finding(cfg, Target::Sim, index, "empty-trace", "no samples", &text);
            }
            stats.class("ran");
        }
        Ok(Ok(Err(SimError::Diverged { state, why, .. }))) => {
            stats.class(format!("diverged: {state} {why}"));
        }
        Ok(Ok(Err(SimError::Cancelled))) => stats.class(format!(
            "slow: cancelled after {:.0} s",
            started.elapsed().as_secs_f64()
        )),
        Ok(Ok(Err(e))) => stats.class(variant(&e)),
        Err(p) => stats.finding(cfg, Target::Sim, index, "panic", &p, &text),
    }
}

// ---------------------------------------------------------------------------------------------
// The command line, against the real binary

/// Files the CLI inputs point at, in a scratch folder removed at the end.
struct CliFiles {
    dir: PathBuf,
}

impl CliFiles {
    fn new(cfg: &Config) -> Self {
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

    fn path(&self, name: &str) -> String {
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

/// One random argument vector and the files it needs; `None` arguments are non-UTF-8.
fn cli_args(rng: &mut Rng, files: &CliFiles, index: u64) -> Vec<std::ffi::OsString> {
    use std::ffi::OsString;
    let out = |rng: &mut Rng| -> String {
        match rng.below(6) {
            0 => files.path("a-directory"),
            1 => "/nonexistent/dir/out.json".to_owned(),
            2 => String::new(),
            3 => files.path("a-directory/"),
            _ => files.path(&format!("out-{index}.json")),
        }
    };
    // The mutated input files of this run.
    let mut_preset = files.path(&format!("preset-{index}.json"));
    let mut_csv = files.path(&format!("trace-{index}.csv"));
    let mutated = |rng: &mut Rng| -> String {
        let _ = std::fs::write(files.dir.join("mutated.tir"), mutated_tir(rng));
        let mild = rng.chance(0.5);
        let _ = std::fs::write(&mut_preset, mutated_preset(&preset_base(), rng, mild));
        mut_preset.clone()
    };
    let preset = |rng: &mut Rng, heavy: bool| -> String {
        // A command that runs whole evaluations gets a valid preset rarely: those time out.
        let valid = if heavy { 0.05 } else { 0.3 };
        if rng.chance(valid) {
            return files.path(if rng.chance(0.5) {
                "valid.json"
            } else {
                "tir.json"
            });
        }
        match rng.below(6) {
            0 => files.path("empty.json"),
            1 => files.path("a-directory"),
            2 => files.path("missing.json"),
            3 => "/dev/null".to_owned(),
            _ => mutated(rng),
        }
    };
    // A spec or study file with one to three tree mutations.
    let mutated_json = |rng: &mut Rng, base: &str, name: &str| -> String {
        let mut tree = parse_tree(base);
        for _ in 0..1 + rng.below(3) {
            mutate_tree(&mut tree, rng);
        }
        let p = files.path(&format!("{name}-{index}.json"));
        let _ = std::fs::write(&p, write_tree(&tree, false));
        p
    };
    let mut a: Vec<String> = Vec::new();
    let sub = rng.below(12);
    match sub {
        0 => {
            a.push("evaluate".into());
            if rng.chance(0.9) {
                a.extend(["--preset".into(), preset(rng, true)]);
            }
            if rng.chance(0.5) {
                a.push("--json".into());
            }
            if rng.chance(0.5) {
                a.extend(["--out".into(), out(rng)]);
            }
        }
        1 => {
            a.push("cases".into());
            if rng.chance(0.8) {
                a.extend(["--preset".into(), preset(rng, false)]);
            }
        }
        2..=4 => {
            a.push("simulate".into());
            if rng.chance(0.7) {
                a.extend(["--preset".into(), preset(rng, false)]);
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
                &mut a,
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
                    files.path(&format!("sim-{index}.csv"))
                } else {
                    out(rng)
                };
                a.extend(["--csv".into(), csv]);
            }
        }
        5..=7 => {
            a.push("measure".into());
            if rng.chance(0.9) {
                let csv = if rng.chance(0.85) {
                    let _ = std::fs::write(&mut_csv, mutated_csv(rng));
                    mut_csv.clone()
                } else {
                    out(rng)
                };
                a.extend(["--csv".into(), csv]);
            }
            if rng.chance(0.9) {
                let m = *rng.pick(&["weave", "ramp", "sweep", "swd", "hold", ""]);
                a.extend(["--manoeuvre".into(), m.into()]);
            }
            numeric_options(
                rng,
                &mut a,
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
        8 => {
            a.push("sensitivity".into());
            if rng.chance(0.8) {
                a.extend(["--preset".into(), preset(rng, true)]);
            }
            if rng.chance(0.7) {
                let spec = match rng.below(4) {
                    0 => files.path("spec.json"),
                    1 => files.path("bad-study.json"),
                    2 => files.path("missing.json"),
                    _ => mutated_json(rng, CLI_SPEC, "spec"),
                };
                a.extend(["--spec".into(), spec]);
            }
            if rng.chance(0.6) {
                a.extend(["--steps".into(), cli_number(rng)]);
            }
            if rng.chance(0.5) {
                a.push("--json".into());
            }
        }
        9 => {
            a.push("optimise".into());
            if rng.chance(0.6) {
                a.extend(["--preset".into(), preset(rng, false)]);
            }
            if rng.chance(0.95) {
                let study = match rng.below(4) {
                    0 => files.path("study.json"),
                    1 => files.path("bad-study.json"),
                    2 => files.path("empty.json"),
                    _ => mutated_json(rng, CLI_STUDY, "study"),
                };
                a.extend(["--study".into(), study]);
            }
            if rng.chance(0.9) {
                a.extend(["--out".into(), out(rng)]);
            }
            if rng.chance(0.5) {
                a.push("--json".into());
            }
        }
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
    // Noise: an unknown option, a repeated one, a stray positional, `--opt=value` forms.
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
    let mut args: Vec<OsString> = a.into_iter().map(OsString::from).collect();
    if rng.chance(0.02) {
        use std::os::unix::ffi::OsStringExt as _;
        args.push(OsString::from_vec(vec![b'-', b'-', 0xff, 0xfe]));
    }
    args
}

fn run_cli(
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

// ---------------------------------------------------------------------------------------------
// Drivers

/// Runs `inputs` inputs of `target` (or only input `replay`), single-threaded.
pub fn run_target(target: Target, cfg: &Config, inputs: u64, replay: Option<u64>) -> Stats {
    let mut stats = Stats::default();
    let started = Instant::now();
    let base = preset_base();
    let files = (target == Target::Cli).then(|| CliFiles::new(cfg));
    let bin = cfg.bin.clone();
    let indices: Box<dyn Iterator<Item = u64>> = match replay {
        Some(i) => Box::new(std::iter::once(i)),
        None => Box::new(0..inputs),
    };
    for index in indices {
        let mut rng = input_rng(cfg.seed, target, index);
        stats.inputs += 1;
        match target {
            Target::Preset => {
                // One in 8 is mild, so valid presets (and their round trip) are covered too.
                let text = mutated_preset(&base, &mut rng, index % 8 == 0);
                check_preset(&text, &mut stats, cfg, target, index);
            }
            Target::Tir => {
                let text = mutated_tir(&mut rng);
                run_tir(&text, &mut stats, cfg, index);
            }
            Target::Csv => {
                let (text, hint) = mutated_csv_hinted(&mut rng);
                run_csv(&text, hint, &mut rng, &mut stats, cfg, index);
            }
            Target::Sim => run_sim(&base, &mut rng, &mut stats, cfg, index),
            Target::Cli => {
                let (Some(bin), Some(files)) = (&bin, &files) else {
                    stats.class("skipped: no binary");
                    continue;
                };
                run_cli(bin, files, &mut rng, &mut stats, cfg, index);
            }
        }
    }
    stats.elapsed_s = started.elapsed().as_secs_f64();
    stats
}
