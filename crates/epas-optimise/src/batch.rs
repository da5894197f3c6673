//! Batch evaluation: many setups, each a patch of parameter paths on a base preset or a whole
//! preset, evaluated with a bounded number in flight so both cores stay busy through the serial
//! phases of each evaluation (pre-events, extraction). Owns the JSON Lines formats (one input
//! line per setup, one result record per input) and the concurrent runner; reading and writing
//! the files, resuming and progress are the CLI's (`epas-tuner batch`).
//!
//! A record holds exactly the numbers `evaluate` reports for the same setup, so a batch and a
//! loop of single evaluations agree bit for bit, on any thread count.

use std::path::PathBuf;
use std::sync::mpsc;

use serde::Serialize;
use serde::ser::SerializeMap as _;
use serde_json::Value;

use epas_core::evaluation::{Censored, EvalError, EvalOptions, Evaluation, evaluate};
use epas_core::setup::Setup;
use epas_core::setup::load::parse_setup;
use epas_core::setup::param_path::{require_used_by_model, set_params};

/// Why an input line could not be read as a job at all (no result can name it).
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum LineError {
    #[error("not valid JSON: {0}")]
    NotJson(String),
    #[error(
        "expected a JSON object `{{\"id\": ..., \"set\": {{...}}}}` or `{{\"id\": ..., \"preset\": {{...}}}}`, found {0}"
    )]
    NotObject(String),
    #[error("`id`: expected a non-empty string, found {0}")]
    BadId(String),
}

/// What one input line asks for.
#[derive(Debug, Clone, PartialEq)]
pub enum JobSpec {
    /// Numbers at parameter paths, applied to the base preset together (`set_params`).
    Set(Vec<(String, f64)>),
    /// A whole preset, as it would be written in a file.
    Preset(Value),
    /// The line names its id but its content is wrong: the result is an error record.
    Invalid(String),
}

/// One setup to evaluate: its id, where it came from, what it asks for.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// 1-based line of the input.
    pub line: usize,
    pub id: String,
    pub spec: JobSpec,
}

/// Reads one input line: `Ok(None)` for a blank line, `Err` for a line without a readable id.
/// A line with an id but wrong content becomes a job whose spec is [`JobSpec::Invalid`], so the
/// output records the problem under its id.
pub fn parse_line(line: usize, text: &str) -> Result<Option<Job>, LineError> {
    if text.trim().is_empty() {
        return Ok(None);
    }
    let value: Value = serde_json::from_str(text).map_err(|e| LineError::NotJson(e.to_string()))?;
    let Value::Object(mut fields) = value else {
        return Err(LineError::NotObject(describe(&value)));
    };
    let id = match fields.remove("id") {
        Some(Value::String(s)) if !s.trim().is_empty() => s,
        Some(other) => return Err(LineError::BadId(describe(&other))),
        None => return Err(LineError::BadId("no `id`".to_owned())),
    };
    let spec = job_spec(fields).unwrap_or_else(JobSpec::Invalid);
    Ok(Some(Job { line, id, spec }))
}

fn job_spec(mut fields: serde_json::Map<String, Value>) -> Result<JobSpec, String> {
    let set = fields.remove("set");
    let preset = fields.remove("preset");
    if let Some(key) = fields.keys().next() {
        return Err(format!(
            "unknown key `{key}`: a line holds `id` and one of `set` or `preset`"
        ));
    }
    match (set, preset) {
        (Some(_), Some(_)) => Err("both `set` and `preset`: give one of them".to_owned()),
        (None, None) => Err("neither `set` nor `preset`: give one of them".to_owned()),
        (None, Some(preset @ Value::Object(_))) => Ok(JobSpec::Preset(preset)),
        (None, Some(other)) => Err(format!(
            "`preset`: expected a preset object, found {}",
            describe(&other)
        )),
        (Some(Value::Object(edits)), None) => {
            let mut out = Vec::with_capacity(edits.len());
            for (path, v) in edits {
                match v.as_f64() {
                    Some(x) => out.push((path, x)),
                    None => {
                        return Err(format!(
                            "`set.{path}`: expected a number, found {}",
                            describe(&v)
                        ));
                    }
                }
            }
            Ok(JobSpec::Set(out))
        }
        (Some(other), None) => Err(format!(
            "`set`: expected an object of parameter paths and numbers, found {}",
            describe(&other)
        )),
    }
}

fn describe(v: &Value) -> String {
    let text = v.to_string();
    if text.chars().count() > 60 {
        format!("{}…", text.chars().take(60).collect::<String>())
    } else {
        text
    }
}

/// What every job of a batch shares.
#[derive(Debug, Clone)]
pub struct BatchContext {
    /// The preset `set` lines patch.
    pub base: Setup,
    /// Options of each evaluation; `base_dir` resolves the base's relative `.tir` paths.
    pub options: EvalOptions,
    /// The folder relative `.tir` paths of whole-preset lines resolve against (the input's).
    pub preset_dir: Option<PathBuf>,
    /// Names the input in messages, e.g. `runs.jsonl`.
    pub input_label: String,
}

impl BatchContext {
    /// The setup a job asks for, or why there is none.
    pub fn setup_of(&self, job: &Job) -> Result<Setup, String> {
        match &job.spec {
            JobSpec::Invalid(why) => Err(why.clone()),
            JobSpec::Set(edits) => {
                for (path, _) in edits {
                    // A path the model ignores would evaluate the base and look like a result.
                    require_used_by_model(&self.base, path).map_err(|e| e.to_string())?;
                }
                let edits: Vec<(&str, f64)> = edits.iter().map(|(p, v)| (p.as_str(), *v)).collect();
                set_params(&self.base, &edits).map_err(|e| e.to_string())
            }
            JobSpec::Preset(tree) => {
                let label = format!("{} line {} `preset`", self.input_label, job.line);
                parse_setup(&tree.to_string(), &label).map_err(|e| e.to_string())
            }
        }
    }

    /// Evaluates one job into its record. `Err` only for a cancelled run, which has no record
    /// (a resumed batch runs it again).
    pub fn run(&self, job: &Job) -> Result<Record, EvalError> {
        let setup = match self.setup_of(job) {
            Ok(s) => s,
            Err(why) => return Ok(Record::failed(&job.id, why)),
        };
        let options = match job.spec {
            JobSpec::Preset(_) => EvalOptions {
                base_dir: self.preset_dir.clone(),
                ..self.options.clone()
            },
            _ => self.options.clone(),
        };
        match evaluate(&setup, &options, &|_| {}) {
            Ok(eval) => Ok(Record::from_evaluation(&job.id, &eval)),
            Err(EvalError::Cancelled) => Err(EvalError::Cancelled),
            Err(e) => Ok(Record::failed(&job.id, e.to_string())),
        }
    }
}

/// The result line of one job. Serialised with its maps in catalogue order:
/// `{"id", "cost", "metrics": {"T1": value|null, ...}, "censored": {...}, "refused": {...},
/// "failed_cases": {...}, "error": null|"..."}`.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    pub id: String,
    pub cost: Option<f64>,
    /// Every metric of the catalogue, in its order; `None` when refused.
    pub metrics: Vec<(String, Option<f64>)>,
    /// `within` of each metric against the setup's targets (not written; studies read it).
    pub within: Vec<(String, Option<bool>)>,
    pub censored: Vec<(String, Censored)>,
    pub refused: Vec<(String, String)>,
    pub failed_cases: Vec<(String, String)>,
    /// Why the setup has no evaluation (bad line content, invalid setup, model error).
    pub error: Option<String>,
}

impl Record {
    pub fn from_evaluation(id: &str, eval: &Evaluation) -> Self {
        Self {
            id: id.to_owned(),
            cost: eval.cost,
            metrics: eval
                .metrics
                .iter()
                .map(|m| (m.id.clone(), m.value))
                .collect(),
            within: eval
                .metrics
                .iter()
                .map(|m| (m.id.clone(), m.within))
                .collect(),
            censored: eval
                .metrics
                .iter()
                .filter_map(|m| Some((m.id.clone(), m.censored?)))
                .collect(),
            refused: eval
                .metrics
                .iter()
                .filter_map(|m| Some((m.id.clone(), m.refused.clone()?)))
                .collect(),
            failed_cases: eval
                .cases
                .iter()
                .filter(|c| !c.ok)
                .map(|c| (c.id.clone(), c.error.clone().unwrap_or_default()))
                .collect(),
            error: None,
        }
    }

    pub fn failed(id: &str, error: impl Into<String>) -> Self {
        Self {
            id: id.to_owned(),
            cost: None,
            metrics: Vec::new(),
            within: Vec::new(),
            censored: Vec::new(),
            refused: Vec::new(),
            failed_cases: Vec::new(),
            error: Some(error.into()),
        }
    }

    /// The record as one line of JSON (no newline).
    pub fn to_line(&self) -> String {
        // Plain data with string keys: serde_json cannot fail on it.
        serde_json::to_string(self).unwrap_or_else(|e| {
            format!(
                "{{\"id\":{},\"error\":\"cannot write the record: {e}\"}}",
                Value::String(self.id.clone())
            )
        })
    }
}

/// A list of pairs written as a JSON object in list order.
struct Ordered<'a, V>(&'a [(String, V)]);

impl<V: Serialize> Serialize for Ordered<'_, V> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut map = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in self.0 {
            map.serialize_entry(k, v)?;
        }
        map.end()
    }
}

impl Serialize for Record {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut map = s.serialize_map(Some(7))?;
        map.serialize_entry("id", &self.id)?;
        map.serialize_entry("cost", &self.cost)?;
        map.serialize_entry("metrics", &Ordered(&self.metrics))?;
        map.serialize_entry("censored", &Ordered(&self.censored))?;
        map.serialize_entry("refused", &Ordered(&self.refused))?;
        map.serialize_entry("failed_cases", &Ordered(&self.failed_cases))?;
        map.serialize_entry("error", &self.error)?;
        map.end()
    }
}

/// The ids of the records in an output's complete lines (each ending in a newline; a resume
/// cuts a torn last line off first). A line that is not a record is an error naming it.
pub fn record_ids(complete_lines: &str) -> Result<Vec<String>, String> {
    let mut ids = Vec::new();
    for (k, line) in complete_lines.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let id = serde_json::from_str::<Value>(line)
            .ok()
            .and_then(|v| v.get("id").and_then(Value::as_str).map(str::to_owned))
            .ok_or_else(|| format!("line {}: not a result record (no string `id`)", k + 1))?;
        ids.push(id);
    }
    Ok(ids)
}

/// Runs `work` on each job with `workers` jobs in flight, handing each result to `on_result`
/// on this thread as it finishes (completion order). Jobs are pulled from `jobs` lazily, so a
/// million-line input never sits in memory. Each `work` call may itself use the rayon pool;
/// the evaluations' serial phases then overlap with each other's parallel ones.
pub fn for_each_concurrent<J, R>(
    jobs: impl Iterator<Item = J> + Send,
    workers: usize,
    work: &(dyn Fn(J) -> R + Sync),
    on_result: &mut dyn FnMut(R),
) where
    J: Send,
    R: Send,
{
    let workers = workers.max(1);
    // A bounded queue: the reader stays at most `workers` jobs ahead.
    let (job_tx, job_rx) = mpsc::sync_channel::<J>(workers);
    let job_rx = std::sync::Mutex::new(job_rx);
    let (result_tx, result_rx) = mpsc::channel::<R>();
    std::thread::scope(|scope| {
        scope.spawn(move || {
            for job in jobs {
                if job_tx.send(job).is_err() {
                    break; // every worker is gone
                }
            }
        });
        for _ in 0..workers {
            let result_tx = result_tx.clone();
            let job_rx = &job_rx;
            scope.spawn(move || {
                loop {
                    // The lock is held only to take the next job; a poisoned lock means another
                    // worker panicked, and the scope re-raises that panic when it ends.
                    let next = match job_rx.lock() {
                        Ok(rx) => rx.recv(),
                        Err(_) => break,
                    };
                    let Ok(job) = next else { break };
                    if result_tx.send(work(job)).is_err() {
                        break;
                    }
                }
            });
        }
        drop(result_tx);
        for r in result_rx {
            on_result(r);
        }
    });
}
