//! Writing a DCM 2.0 file: the header comments, the FUNKTIONEN list and each block, in ASCII.

use std::fmt::Write as _;

use super::{Block, DcmFile, Values};

/// Values per `WERT` / `ST/X` line: short lines diff well and stay readable in an editor.
const VALUES_PER_LINE: usize = 6;

/// The file as DCM 2.0 text. Numbers are written with Rust's shortest round-trip formatting,
/// so a reader that parses them as f64 gets the same bits back. The text is ASCII only (other
/// characters become `?`): INCA and CANape read DCM files as Latin-1, so ASCII is the one
/// encoding every reader agrees on.
pub fn write_dcm(file: &DcmFile) -> String {
    let mut out = String::new();
    for c in &file.comments {
        let _ = writeln!(out, "* {}", ascii_text(c));
    }
    if !file.comments.is_empty() {
        out.push('\n');
    }
    out.push_str("KONSERVIERUNG_FORMAT 2.0\n\n");
    if !file.functions.is_empty() {
        out.push_str("FUNKTIONEN\n");
        for f in &file.functions {
            let _ = writeln!(
                out,
                "   FKT {} \"{}\" \"{}\"",
                ascii_text(&f.name),
                ascii_text(&f.version),
                ascii_text(&f.long_name)
            );
        }
        out.push_str("END\n\n");
    }
    for b in &file.blocks {
        write_block(&mut out, b);
        out.push('\n');
    }
    out
}

fn write_block(out: &mut String, b: &Block) {
    let name = ascii_text(&b.name);
    match &b.values {
        Values::Scalar(_) | Values::Text(_) => {
            let _ = writeln!(out, "FESTWERT {name}");
        }
        Values::Curve { x, .. } => {
            let _ = writeln!(out, "KENNLINIE {name} {}", x.len());
        }
        Values::Map { x, y, .. } => {
            let _ = writeln!(out, "KENNFELD {name} {} {}", x.len(), y.len());
        }
    }
    let _ = writeln!(out, "   LANGNAME \"{}\"", ascii_text(&b.long_name));
    if !b.functions.is_empty() {
        let names: Vec<String> = b.functions.iter().map(|f| ascii_text(f)).collect();
        let _ = writeln!(out, "   FUNKTION {}", names.join(" "));
    }
    for (key, unit) in [
        ("EINHEIT_X", &b.unit_x),
        ("EINHEIT_Y", &b.unit_y),
        ("EINHEIT_W", &b.unit_w),
    ] {
        if let Some(u) = unit {
            let _ = writeln!(out, "   {key} \"{}\"", ascii_text(&u.text));
        }
    }
    match &b.values {
        Values::Scalar(v) => {
            let _ = writeln!(out, "   WERT {v}");
        }
        Values::Text(t) => {
            let _ = writeln!(out, "   TEXT \"{}\"", ascii_text(t));
        }
        Values::Curve { x, w } => {
            write_numbers(out, "ST/X", x);
            write_numbers(out, "WERT", w);
        }
        Values::Map { x, y, w } => {
            write_numbers(out, "ST/X", x);
            for (yj, row) in y.iter().zip(w) {
                let _ = writeln!(out, "   ST/Y {yj}");
                write_numbers(out, "WERT", row);
            }
        }
    }
    out.push_str("END\n");
}

fn write_numbers(out: &mut String, key: &str, xs: &[f64]) {
    for chunk in xs.chunks(VALUES_PER_LINE) {
        let _ = write!(out, "   {key}");
        for v in chunk {
            let _ = write!(out, " {v}");
        }
        out.push('\n');
    }
}

/// Text safe inside a DCM string: ASCII, no quotes or line breaks (neither can be escaped).
fn ascii_text(s: &str) -> String {
    s.chars()
        .map(|c| match c {
            '"' => '\'',
            c if c.is_ascii_control() => ' ',
            c if c.is_ascii() => c,
            _ => '?',
        })
        .collect()
}
