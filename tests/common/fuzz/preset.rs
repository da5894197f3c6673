//! The preset target: structural, value and text mutations of the default preset, and the
//! checks each one must pass (no panic, an error that names the file, a valid preset that
//! validates again and loads from its saved form).

use super::guard::{guarded, variant};
use super::json_tree::write_tree;
use super::json_tree::{J, descend, descend_container, parse_tree};
use super::rng::Rng;
use super::stats::{Config, Stats, Target};
use epas_tuner::setup::load::{DEFAULT_PRESET_JSON, SetupError, parse_setup, validate};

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
pub(super) const MILD_FACTORS: &[f64] = &[0.0, 0.5, 0.8, 0.9, 1.1, 1.25, 2.0, 5.0, -1.0, 1e-3, 1e3];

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
pub(super) fn mutate_tree(root: &mut J, rng: &mut Rng) {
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
pub(super) fn mutate_text(text: &mut String, rng: &mut Rng) {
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
pub(super) fn check_preset(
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

pub(super) fn preset_base() -> J {
    parse_tree(DEFAULT_PRESET_JSON)
}
