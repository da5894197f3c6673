//! The `.tir` target: mutations of the two public tyre files and the conversion to a tyre
//! model, whose forces must be finite or whose error must name the file.

use super::guard::{guarded, variant};
use super::preset::MILD_FACTORS;
use super::rng::Rng;
use super::stats::{Config, Stats, Target};
use epas_tuner::model::tyre::MfTyre;
use epas_tuner::setup::tir::parse_tir;

/// The two public tyre files of the repository, the seeds of the `.tir` mutations.
pub const TIR_SEEDS: [&str; 2] = [
    include_str!("../../../presets/tyres/Sedan_Pac02Tire.tir"),
    include_str!("../../../presets/tyres/PacejkaBook_Defaults.tir"),
];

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

pub(super) fn run_tir(text: &str, stats: &mut Stats, cfg: &Config, index: u64) {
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
