//! Parameter access by stable path (`ecu.bst.curves[5].a`, `ecu.active_damping.gain`) for the
//! optimiser and the GUI: through the JSON tree, so every field is reachable and every write is
//! validated.

use serde_json::Value;

use super::load::SetupError;
use super::params::Setup;
use super::validate::{validate, validation_problems};

/// One step of a parameter path.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Step {
    Key(String),
    Index(usize),
}

/// Splits `ecu.bst.curves[5].a` into keys and indices.
pub(crate) fn parse_param_path(path: &str) -> Result<Vec<Step>, SetupError> {
    let bad = |why: &str| SetupError::Param {
        path: path.to_owned(),
        problem: format!(
            "malformed path ({why}); expected keys joined by '.' with optional [index], e.g. `ecu.bst.curves[5].a`"
        ),
    };
    let mut steps = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if key.is_empty() || key.contains(']') {
            return Err(bad("empty or malformed key"));
        }
        steps.push(Step::Key(key.to_owned()));
        while !rest.is_empty() {
            let Some(close) = rest.find(']') else {
                return Err(bad("unclosed '['"));
            };
            let digits = &rest[1..close];
            let index = digits
                .parse::<usize>()
                .map_err(|_| bad("index is not a non-negative integer"))?;
            steps.push(Step::Index(index));
            rest = &rest[close + 1..];
            if !rest.is_empty() && !rest.starts_with('[') {
                return Err(bad("text after ']'"));
            }
        }
    }
    Ok(steps)
}

fn describe(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "a list",
        Value::Object(_) => "an object",
    }
}

/// Follows the path in a JSON tree; the error names the first step that does not exist.
fn walk<'v>(root: &'v mut Value, path: &str, steps: &[Step]) -> Result<&'v mut Value, SetupError> {
    let mut here = root;
    let mut walked = String::new();
    for step in steps {
        let err = |problem: String| SetupError::Param {
            path: path.to_owned(),
            problem,
        };
        let place = if walked.is_empty() {
            "the setup".to_owned()
        } else {
            format!("`{walked}`")
        };
        here = match (step, here) {
            (Step::Key(k), Value::Object(map)) => {
                if !map.contains_key(k) {
                    let mut keys: Vec<&str> = map.keys().map(String::as_str).collect();
                    keys.sort_unstable();
                    return Err(err(format!(
                        "no field `{k}` in {place} (fields: {})",
                        keys.join(", ")
                    )));
                }
                match map.get_mut(k) {
                    Some(v) => v,
                    None => return Err(err(format!("no field `{k}` in {place}"))),
                }
            }
            (Step::Index(i), Value::Array(items)) => {
                let len = items.len();
                match items.get_mut(*i) {
                    Some(v) => v,
                    None => {
                        return Err(err(format!(
                            "index {i} out of range: {place} has {len} elements"
                        )));
                    }
                }
            }
            (Step::Key(k), other) => {
                return Err(err(format!(
                    "{place} is {}, not an object, so it has no field `{k}`",
                    describe(other)
                )));
            }
            (Step::Index(i), other) => {
                return Err(err(format!(
                    "{place} is {}, not a list, so it has no index [{i}]",
                    describe(other)
                )));
            }
        };
        match step {
            Step::Key(k) if walked.is_empty() => walked.push_str(k),
            Step::Key(k) => {
                walked.push('.');
                walked.push_str(k);
            }
            Step::Index(i) => walked.push_str(&format!("[{i}]")),
        }
    }
    Ok(here)
}

fn to_tree(setup: &Setup) -> Result<Value, SetupError> {
    serde_json::to_value(setup).map_err(|e| SetupError::Param {
        path: String::new(),
        problem: format!("the setup cannot be represented as JSON: {e}"),
    })
}

/// The number at a stable path, e.g. `ecu.bst.curves[5].a`, `tyres.front.coefficients.PKY1`.
pub fn get_param(setup: &Setup, path: &str) -> Result<f64, SetupError> {
    let steps = parse_param_path(path)?;
    let mut tree = to_tree(setup)?;
    let leaf = walk(&mut tree, path, &steps)?;
    match leaf {
        Value::Number(n) => n.as_f64().ok_or_else(|| SetupError::Param {
            path: path.to_owned(),
            problem: "the number cannot be read as f64".to_owned(),
        }),
        other => Err(SetupError::Param {
            path: path.to_owned(),
            problem: format!("not a number: it is {}", describe(other)),
        }),
    }
}

/// A copy of the setup with the number at `path` replaced, validated. Integer fields (e.g.
/// `cycles`) accept only whole non-negative values. The input setup must be valid: a NaN
/// elsewhere could not survive the round trip through JSON.
pub fn set_param(setup: &Setup, path: &str, value: f64) -> Result<Setup, SetupError> {
    let err = |problem: String| SetupError::Param {
        path: path.to_owned(),
        problem,
    };
    if !value.is_finite() {
        return Err(err(format!(
            "the new value must be a finite number, got {value}"
        )));
    }
    let steps = parse_param_path(path)?;
    validate(setup)?;
    let mut tree = to_tree(setup)?;
    let leaf = walk(&mut tree, path, &steps)?;
    let Value::Number(old) = leaf else {
        return Err(err(format!("not a number: it is {}", describe(leaf))));
    };
    let new = if old.is_u64() || old.is_i64() {
        // serde wrote an integer, so the field is an integer type.
        if value.fract() != 0.0 || value < 0.0 || value > u32::MAX as f64 {
            return Err(err(format!(
                "an integer field needs a whole number >= 0, got {value}"
            )));
        }
        serde_json::Number::from(value as u64)
    } else {
        serde_json::Number::from_f64(value).ok_or_else(|| err(format!("cannot store {value}")))?
    };
    *leaf = Value::Number(new);
    let edited: Setup = serde_json::from_value(tree)
        .map_err(|e| err(format!("the new value does not fit: {e}")))?;
    let problems = validation_problems(&edited);
    if problems.is_empty() {
        Ok(edited)
    } else {
        Err(SetupError::Invalid {
            file: format!("setup after setting `{path}` = {value}"),
            problems,
        })
    }
}
