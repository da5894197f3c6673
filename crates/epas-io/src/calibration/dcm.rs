//! The DCM 2.0 file syntax ("KONSERVIERUNG_FORMAT 2.0", ETAS/ASAM): the blocks this tool
//! reads and writes (FESTWERT, KENNLINIE, KENNFELD), the FUNKTIONEN list, a writer and a
//! lenient parser. Nothing here knows what a characteristic means; units are kept as text
//! with their line numbers so that [`super::mapping`] can check them and point at the line.
//!
//! The parser is lenient where real files differ: value lists wrapped over several `WERT` /
//! `ST/X` lines, comment lines (`*`, `!`, `.`), blank lines, CRLF, Latin-1 bytes (a file that
//! is not UTF-8 is read as Latin-1, the encoding INCA writes), quoted or unquoted names, an
//! optional `KONSERVIERUNG_FORMAT 2.0` line, keywords it has no use for (DISPLAYNAME, VAR, …)
//! and block types it does not read (FESTWERTEBLOCK, GRUPPENKENNFELD, …), which become
//! [`Note`]s. It is strict where a lenient reading would silently change a calibration:
//! sizes that disagree with the header, numbers that do not parse, a block without `END`.

use std::borrow::Cow;
use std::fmt::Write as _;

use super::CalibrationError;

/// The block types this tool reads and writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BlockKind {
    /// A scalar (`FESTWERT`).
    Festwert,
    /// A curve over one axis (`KENNLINIE`).
    Kennlinie,
    /// A map over two axes (`KENNFELD`).
    Kennfeld,
}

impl BlockKind {
    /// The DCM keyword.
    pub fn keyword(self) -> &'static str {
        match self {
            BlockKind::Festwert => "FESTWERT",
            BlockKind::Kennlinie => "KENNLINIE",
            BlockKind::Kennfeld => "KENNFELD",
        }
    }
}

/// The values of one block, axes included.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    /// `FESTWERT … WERT v`.
    Scalar(f64),
    /// `FESTWERT … TEXT "t"` (read, never applied: every gain of this tool is a number).
    Text(String),
    /// `KENNLINIE`: `w[i]` at `x[i]`.
    Curve { x: Vec<f64>, w: Vec<f64> },
    /// `KENNFELD`: `w[j][i]` at `(x[i], y[j])`, one row per `ST/Y`.
    Map {
        x: Vec<f64>,
        y: Vec<f64>,
        w: Vec<Vec<f64>>,
    },
}

impl Values {
    /// The block type these values are written as.
    pub fn kind(&self) -> BlockKind {
        match self {
            Values::Scalar(_) | Values::Text(_) => BlockKind::Festwert,
            Values::Curve { .. } => BlockKind::Kennlinie,
            Values::Map { .. } => BlockKind::Kennfeld,
        }
    }

    /// "17 × 7", "5 points", "1 value": the size for reports.
    pub fn size_text(&self) -> String {
        match self {
            Values::Scalar(_) | Values::Text(_) => "1 value".to_owned(),
            Values::Curve { x, .. } => format!("{} points", x.len()),
            Values::Map { x, y, .. } => format!("{} × {}", x.len(), y.len()),
        }
    }
}

/// A unit (`EINHEIT_X/_Y/_W`) as written, and the line it was read from (0: not from a file).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Unit {
    pub text: String,
    pub line: usize,
}

impl Unit {
    /// A unit to write.
    pub fn new(text: &str) -> Self {
        Self {
            text: text.to_owned(),
            line: 0,
        }
    }
}

/// One characteristic.
#[derive(Debug, Clone, PartialEq)]
pub struct Block {
    pub name: String,
    /// `LANGNAME`: the description.
    pub long_name: String,
    /// `FUNKTION`: the ECU functions the characteristic belongs to.
    pub functions: Vec<String>,
    pub unit_x: Option<Unit>,
    pub unit_y: Option<Unit>,
    pub unit_w: Option<Unit>,
    pub values: Values,
    /// Line of the block's header (0 for a block not read from a file).
    pub line: usize,
    /// Line of a `TEXT` or `ST_TX` entry in a curve or map: such a block has text where this
    /// tool needs numbers, so it may be reported but not applied.
    pub text_line: Option<usize>,
}

/// One `FKT` entry of the FUNKTIONEN block.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Function {
    pub name: String,
    pub version: String,
    pub long_name: String,
}

/// Something the parser read past: a block type or keyword it does not use.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Note {
    pub line: usize,
    pub text: String,
}

/// A DCM file: header comments, functions, characteristics, and (when parsed) the notes.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DcmFile {
    /// Comment lines before `KONSERVIERUNG_FORMAT`, without the `*`.
    pub comments: Vec<String>,
    pub functions: Vec<Function>,
    pub blocks: Vec<Block>,
    /// What the parser skipped, in file order (empty for a file to write).
    pub notes: Vec<Note>,
}

// ---------------------------------------------------------------------------------------------
// Writing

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

// ---------------------------------------------------------------------------------------------
// Parsing

/// Block types of DCM 2.0 this tool does not read: skipped to their `END`, with a note.
const SKIPPED_BLOCKS: &[&str] = &[
    "FESTWERTEBLOCK",
    "FESTKENNLINIE",
    "GRUPPENKENNLINIE",
    "FESTKENNFELD",
    "GRUPPENKENNFELD",
    "STUETZSTELLENVERTEILUNG",
    "TEXTSTRING",
    "VARIANTENKODIERUNG",
];

/// Keywords that start something at the top level: met inside a block, they mean the block's
/// `END` is missing.
fn is_top_level_keyword(k: &str) -> bool {
    matches!(
        k,
        "FESTWERT" | "KENNLINIE" | "KENNFELD" | "FUNKTIONEN" | "MODULKOPF" | "KONSERVIERUNG_FORMAT"
    ) || SKIPPED_BLOCKS.contains(&k)
}

/// Reads a DCM file's bytes; `file` names it in errors. UTF-8 is taken as UTF-8 (a byte-order
/// mark is dropped); anything else is decoded as Latin-1, where every byte is a character.
pub fn parse_dcm(bytes: &[u8], file: &str) -> Result<DcmFile, CalibrationError> {
    let text: Cow<str> = match std::str::from_utf8(bytes) {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => Cow::Owned(bytes.iter().map(|&b| char::from(b)).collect()),
    };
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    let mut p = Parser {
        lines: text.lines().collect(),
        pos: 0,
        file,
        notes: Vec::new(),
    };
    p.file_contents()
}

struct Parser<'a> {
    lines: Vec<&'a str>,
    /// Index of the next line to read.
    pos: usize,
    file: &'a str,
    /// What was read past, in file order.
    notes: Vec<Note>,
}

/// One meaningful line: its number, its keyword and the text after the keyword.
#[derive(Clone, Copy)]
struct Line<'a> {
    number: usize,
    keyword: &'a str,
    rest: &'a str,
}

fn is_comment(line: &str) -> bool {
    line.starts_with(['*', '!', '.'])
}

impl<'a> Parser<'a> {
    fn error(&self, line: usize, message: impl Into<String>) -> CalibrationError {
        CalibrationError::Syntax {
            file: self.file.to_owned(),
            line,
            message: message.into(),
        }
    }

    /// The next line that is neither blank nor a comment; header comments are returned to
    /// the caller through `comments` when given.
    fn next_line(&mut self, mut comments: Option<&mut Vec<String>>) -> Option<Line<'a>> {
        while self.pos < self.lines.len() {
            let number = self.pos + 1;
            let line = self.lines[self.pos].trim();
            self.pos += 1;
            if line.is_empty() {
                continue;
            }
            if is_comment(line) {
                if let Some(c) = comments.as_deref_mut() {
                    c.push(line[1..].trim().to_owned());
                }
                continue;
            }
            let (keyword, rest) = line
                .split_once(char::is_whitespace)
                .map_or((line, ""), |(k, r)| (k, r.trim()));
            return Some(Line {
                number,
                keyword,
                rest,
            });
        }
        None
    }

    /// The number of the file's last line, for "ended before END" errors.
    fn last_line(&self) -> usize {
        self.lines.len().max(1)
    }

    fn file_contents(&mut self) -> Result<DcmFile, CalibrationError> {
        let mut dcm = DcmFile::default();
        let mut header = Vec::new();
        let mut seen_content = false;
        loop {
            let comments = (!seen_content).then_some(&mut header);
            let Some(line) = self.next_line(comments) else {
                break;
            };
            seen_content = true;
            match line.keyword {
                "KONSERVIERUNG_FORMAT" => {
                    if line.rest.parse::<f64>().ok() != Some(2.0) {
                        return Err(self.error(
                            line.number,
                            format!(
                                "expected `KONSERVIERUNG_FORMAT 2.0` (the DCM version this tool reads), found `KONSERVIERUNG_FORMAT {}`",
                                shorten(line.rest)
                            ),
                        ));
                    }
                }
                "FUNKTIONEN" => dcm.functions.extend(self.functions(line)?),
                "MODULKOPF" => self.notes.push(Note {
                    line: line.number,
                    text: format!("MODULKOPF {} (module header, not read)", line.rest),
                }),
                "FESTWERT" => dcm.blocks.push(self.block(line, BlockKind::Festwert)?),
                "KENNLINIE" => dcm.blocks.push(self.block(line, BlockKind::Kennlinie)?),
                "KENNFELD" => dcm.blocks.push(self.block(line, BlockKind::Kennfeld)?),
                k if SKIPPED_BLOCKS.contains(&k) => {
                    self.skip_block(line)?;
                    let name = tokens(line.rest).into_iter().next().unwrap_or_default();
                    self.notes.push(Note {
                        line: line.number,
                        text: format!("{k} {name} skipped (a block type this tool does not read)"),
                    });
                }
                "END" => {
                    return Err(self.error(line.number, "found `END` outside of any block"));
                }
                other => {
                    return Err(self.error(
                        line.number,
                        format!(
                            "expected a DCM block (FESTWERT, KENNLINIE, KENNFELD, FUNKTIONEN, …) or a comment, found `{}`",
                            shorten(other)
                        ),
                    ));
                }
            }
        }
        dcm.comments = header;
        dcm.notes = std::mem::take(&mut self.notes);
        Ok(dcm)
    }

    fn truncated(&self, start: Line<'_>, name: &str, found: Option<Line<'_>>) -> CalibrationError {
        let what = if name.is_empty() {
            format!("`{}` (line {})", start.keyword, start.number)
        } else {
            format!("{} {name} (line {})", start.keyword, start.number)
        };
        match found {
            Some(l) => self.error(
                l.number,
                format!("expected `END` of {what}, found `{}`", l.keyword),
            ),
            None => self.error(
                self.last_line(),
                format!("expected `END` of {what}, found the end of the file"),
            ),
        }
    }

    fn functions(&mut self, start: Line<'a>) -> Result<Vec<Function>, CalibrationError> {
        let mut out = Vec::new();
        loop {
            let line = self.next_line(None);
            match line {
                Some(l) if l.keyword == "END" => return Ok(out),
                Some(l) if l.keyword == "FKT" => {
                    let mut t = tokens(l.rest).into_iter();
                    let Some(name) = t.next() else {
                        return Err(self.error(l.number, "expected `FKT NAME`, found no name"));
                    };
                    out.push(Function {
                        name,
                        version: t.next().unwrap_or_default(),
                        long_name: t.next().unwrap_or_default(),
                    });
                }
                Some(l) if !is_top_level_keyword(l.keyword) => {
                    return Err(self.error(
                        l.number,
                        format!(
                            "expected `FKT` or `END` in FUNKTIONEN (line {}), found `{}`",
                            start.number,
                            shorten(l.keyword)
                        ),
                    ));
                }
                other => return Err(self.truncated(start, "", other)),
            }
        }
    }

    fn skip_block(&mut self, start: Line<'a>) -> Result<(), CalibrationError> {
        let name = tokens(start.rest).into_iter().next().unwrap_or_default();
        loop {
            match self.next_line(None) {
                Some(l) if l.keyword == "END" => return Ok(()),
                Some(l) if !is_top_level_keyword(l.keyword) => {}
                other => return Err(self.truncated(start, &name, other)),
            }
        }
    }

    /// A whole-number size from a block header.
    fn size(
        &self,
        line: Line<'_>,
        token: Option<&String>,
        what: &str,
    ) -> Result<usize, CalibrationError> {
        let found = token.map_or_else(|| "nothing".to_owned(), |t| format!("`{}`", shorten(t)));
        token
            .and_then(|t| t.parse::<usize>().ok())
            .filter(|&n| n >= 1)
            .ok_or_else(|| {
                self.error(
                    line.number,
                    format!(
                        "expected `{} NAME{}` with the number of {what} (a whole number ≥ 1), found {found}",
                        line.keyword,
                        match line.keyword {
                            "KENNLINIE" => " NX",
                            _ => " NX NY",
                        }
                    ),
                )
            })
    }

    /// The numbers after a value keyword; `block` ("KENNLINIE NAME") names the block.
    fn numbers(&self, line: Line<'_>, block: &str) -> Result<Vec<f64>, CalibrationError> {
        line.rest
            .split_whitespace()
            .map(|t| {
                t.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| {
                        self.error(
                            line.number,
                            format!(
                                "expected a finite number after `{}` in {block}, found `{}`",
                                line.keyword,
                                shorten(t)
                            ),
                        )
                    })
            })
            .collect()
    }

    fn block(&mut self, start: Line<'a>, kind: BlockKind) -> Result<Block, CalibrationError> {
        let header = tokens(start.rest);
        let Some(name) = header.first().cloned() else {
            return Err(self.error(
                start.number,
                format!("expected `{} NAME`, found no name", start.keyword),
            ));
        };
        let (nx, ny) = match kind {
            BlockKind::Festwert => (1, 1),
            BlockKind::Kennlinie => (self.size(start, header.get(1), "X points")?, 1),
            BlockKind::Kennfeld => (
                self.size(start, header.get(1), "X points")?,
                self.size(start, header.get(2), "Y points")?,
            ),
        };
        let expected_tokens = match kind {
            BlockKind::Festwert => 1,
            BlockKind::Kennlinie => 2,
            BlockKind::Kennfeld => 3,
        };
        if header.len() > expected_tokens {
            return Err(self.error(
                start.number,
                format!(
                    "expected `{}` to end after {} item(s), found `{}`",
                    start.keyword,
                    expected_tokens,
                    shorten(&header[expected_tokens])
                ),
            ));
        }
        let mut b = Block {
            name,
            long_name: String::new(),
            functions: Vec::new(),
            unit_x: None,
            unit_y: None,
            unit_w: None,
            values: Values::Scalar(0.0),
            line: start.number,
            text_line: None,
        };
        let what = format!("{} {}", start.keyword, b.name);
        let mut x: Vec<f64> = Vec::new();
        let mut x_line = 0;
        let mut w: Vec<f64> = Vec::new();
        let mut w_lines: Vec<usize> = Vec::new();
        let mut text: Option<String> = None;
        // KENNFELD rows: (y, line of its ST/Y, values).
        let mut rows: Vec<(f64, usize, Vec<f64>)> = Vec::new();
        let end = loop {
            let Some(l) = self.next_line(None) else {
                return Err(self.truncated(start, &b.name, None));
            };
            match l.keyword {
                "END" => break l,
                "LANGNAME" => b.long_name = unquote(l.rest),
                "FUNKTION" => b.functions.extend(tokens(l.rest)),
                // A display name and variant criteria change nothing in the values.
                "DISPLAYNAME" => {}
                "VAR" => self.notes.push(Note {
                    line: l.number,
                    text: format!(
                        "VAR {} in {} ignored (variant criteria are not read; the values apply as given)",
                        l.rest, b.name
                    ),
                }),
                "EINHEIT_X" | "EINHEIT_Y" | "EINHEIT_W" => {
                    let unit = Some(Unit {
                        text: unquote(l.rest),
                        line: l.number,
                    });
                    match l.keyword {
                        "EINHEIT_X" => b.unit_x = unit,
                        "EINHEIT_Y" => b.unit_y = unit,
                        _ => b.unit_w = unit,
                    }
                }
                "TEXT" => {
                    b.text_line.get_or_insert(l.number);
                    text = Some(unquote(l.rest));
                }
                "ST_TX/X" | "ST_TX/Y" => {
                    b.text_line.get_or_insert(l.number);
                }
                "WERT" => {
                    let values = self.numbers(l, &what)?;
                    if kind == BlockKind::Kennfeld {
                        let Some(row) = rows.last_mut() else {
                            return Err(self.error(
                                l.number,
                                format!("expected `ST/Y` before the first `WERT` of KENNFELD {}", b.name),
                            ));
                        };
                        row.2.extend(values);
                    } else {
                        w_lines.extend(std::iter::repeat_n(l.number, values.len()));
                        w.extend(values);
                    }
                }
                "ST/X" if kind != BlockKind::Festwert => {
                    if x_line == 0 {
                        x_line = l.number;
                    }
                    x.extend(self.numbers(l, &what)?);
                }
                "ST/Y" if kind == BlockKind::Kennfeld => {
                    let values = self.numbers(l, &what)?;
                    if values.len() != 1 {
                        return Err(self.error(
                            l.number,
                            format!(
                                "expected one value after `ST/Y` (one row at a time), found {}",
                                values.len()
                            ),
                        ));
                    }
                    rows.push((values[0], l.number, Vec::new()));
                }
                "ST/X" | "ST/Y" => {
                    return Err(self.error(
                        l.number,
                        format!("`{}` has no place in {} {}", l.keyword, start.keyword, b.name),
                    ));
                }
                k if is_top_level_keyword(k) => {
                    return Err(self.truncated(start, &b.name, Some(l)));
                }
                other => {
                    // Keywords of later DCM revisions or of one vendor: nothing to read here.
                    if other.starts_with(|c: char| c.is_ascii_alphabetic()) {
                        self.notes.push(Note {
                            line: l.number,
                            text: format!("`{}` in {} skipped (a keyword this tool does not read)", shorten(other), b.name),
                        });
                    } else {
                        return Err(self.error(
                            l.number,
                            format!(
                                "expected a keyword (WERT, ST/X, ST/Y, EINHEIT_W, …) in {} {}, found `{}`",
                                start.keyword,
                                b.name,
                                shorten(other)
                            ),
                        ));
                    }
                }
            }
        };
        b.values = self.finish_values(
            &b,
            kind,
            (nx, ny),
            (x, x_line),
            (w, w_lines),
            rows,
            text,
            end,
        )?;
        Ok(b)
    }

    /// Checks the counts against the header and builds the values.
    #[allow(clippy::too_many_arguments)]
    fn finish_values(
        &self,
        b: &Block,
        kind: BlockKind,
        (nx, ny): (usize, usize),
        (x, x_line): (Vec<f64>, usize),
        (w, w_lines): (Vec<f64>, Vec<usize>),
        rows: Vec<(f64, usize, Vec<f64>)>,
        text: Option<String>,
        end: Line<'_>,
    ) -> Result<Values, CalibrationError> {
        let what = format!("{} {}", kind.keyword(), b.name);
        let count_error = |line: usize, found: usize, expected: usize, of: &str| {
            self.error(
                line,
                format!(
                    "{what}: expected {expected} {of} as declared at line {}, found {found}",
                    b.line
                ),
            )
        };
        match kind {
            BlockKind::Festwert => match (w.len(), text) {
                (1, _) => Ok(Values::Scalar(w[0])),
                (0, Some(t)) => Ok(Values::Text(t)),
                (0, None) => Err(self.error(
                    end.number,
                    format!("{what}: expected a `WERT` (or `TEXT`) before `END`, found none"),
                )),
                (_, _) => Err(self.error(
                    w_lines[1],
                    format!("{what}: expected one value after `WERT`, found {}", w.len()),
                )),
            },
            // A text axis has no numbers to count; the block is reported, not applied.
            _ if b.text_line.is_some() => Ok(match kind {
                BlockKind::Kennlinie => Values::Curve { x, w },
                _ => Values::Map {
                    x,
                    y: rows.iter().map(|r| r.0).collect(),
                    w: rows.into_iter().map(|r| r.2).collect(),
                },
            }),
            BlockKind::Kennlinie => {
                if x.len() != nx {
                    let line = if x_line == 0 { end.number } else { x_line };
                    return Err(count_error(line, x.len(), nx, "ST/X values"));
                }
                if w.len() != nx {
                    let line = w_lines.first().copied().unwrap_or(end.number);
                    return Err(count_error(line, w.len(), nx, "WERT values"));
                }
                Ok(Values::Curve { x, w })
            }
            BlockKind::Kennfeld => {
                if x.len() != nx {
                    let line = if x_line == 0 { end.number } else { x_line };
                    return Err(count_error(line, x.len(), nx, "ST/X values"));
                }
                if rows.len() != ny {
                    let line = rows.get(ny).map_or(end.number, |r| r.1);
                    return Err(count_error(line, rows.len(), ny, "rows (ST/Y)"));
                }
                for (y, line, row) in &rows {
                    if row.len() != nx {
                        return Err(count_error(
                            *line,
                            row.len(),
                            nx,
                            &format!("WERT values in the row ST/Y {y}"),
                        ));
                    }
                }
                Ok(Values::Map {
                    x,
                    y: rows.iter().map(|r| r.0).collect(),
                    w: rows.into_iter().map(|r| r.2).collect(),
                })
            }
        }
    }
}

/// Whitespace-separated tokens; a `"…"` string is one token without its quotes (an
/// unterminated one runs to the end of the line).
fn tokens(s: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut chars = s.chars().peekable();
    while let Some(&c) = chars.peek() {
        if c.is_whitespace() {
            chars.next();
        } else if c == '"' {
            chars.next();
            let mut t = String::new();
            for c in chars.by_ref() {
                if c == '"' {
                    break;
                }
                t.push(c);
            }
            out.push(t);
        } else {
            let mut t = String::new();
            while let Some(&c) = chars.peek() {
                if c.is_whitespace() || c == '"' {
                    break;
                }
                t.push(c);
                chars.next();
            }
            out.push(t);
        }
    }
    out
}

/// The text of a string entry: one pair of surrounding quotes removed, if there is one.
fn unquote(s: &str) -> String {
    let s = s.trim();
    let inner = s.strip_prefix('"').unwrap_or(s);
    inner.strip_suffix('"').unwrap_or(inner).to_owned()
}

/// Input echoed into a message, cut so that a binary file does not flood the terminal.
fn shorten(s: &str) -> String {
    const MAX: usize = 40;
    if s.chars().count() <= MAX {
        s.to_owned()
    } else {
        format!("{}…", s.chars().take(MAX).collect::<String>())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<DcmFile, CalibrationError> {
        parse_dcm(text.as_bytes(), "t.dcm")
    }

    fn err(text: &str) -> String {
        parse(text).unwrap_err().to_string()
    }

    fn sample() -> DcmFile {
        DcmFile {
            comments: vec!["written by a test".into()],
            functions: vec![Function {
                name: "F".into(),
                version: String::new(),
                long_name: "a function".into(),
            }],
            blocks: vec![
                Block {
                    name: "G_C".into(),
                    long_name: "a gain".into(),
                    functions: vec!["F".into()],
                    unit_x: None,
                    unit_y: None,
                    unit_w: Some(Unit::new("-")),
                    values: Values::Scalar(0.1 + 0.2),
                    line: 0,
                    text_line: None,
                },
                Block {
                    name: "M_MAP".into(),
                    long_name: "a map".into(),
                    functions: vec!["F".into()],
                    unit_x: Some(Unit::new("Nm")),
                    unit_y: Some(Unit::new("km/h")),
                    unit_w: Some(Unit::new("Nm")),
                    values: Values::Map {
                        x: (0..8).map(|i| f64::from(i) / 3.0).collect(),
                        y: vec![0.0, 1e-7],
                        w: vec![
                            vec![1.0 / 7.0; 8],
                            vec![-0.0, 1e300, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0],
                        ],
                    },
                    line: 0,
                    text_line: None,
                },
            ],
            notes: Vec::new(),
        }
    }

    #[test]
    fn written_values_read_back_bit_for_bit() {
        let file = sample();
        let text = write_dcm(&file);
        assert!(text.is_ascii());
        let back = parse(&text).unwrap();
        assert_eq!(back.functions, file.functions);
        assert_eq!(back.comments, file.comments);
        for (a, b) in back.blocks.iter().zip(&file.blocks) {
            assert_eq!(a.values, b.values);
            assert_eq!(a.name, b.name);
            assert_eq!(a.long_name, b.long_name);
            assert_eq!(
                a.unit_w.as_ref().map(|u| &u.text),
                b.unit_w.as_ref().map(|u| &u.text)
            );
        }
        // 8 X values wrap onto two ST/X lines.
        assert_eq!(text.matches("ST/X").count(), 2, "{text}");
    }

    #[test]
    fn latin1_crlf_comments_and_wrapped_values() {
        let mut bytes =
            b"! comment\r\n* another\r\nKENNLINIE C 3\r\n  . a dot comment\r\n".to_vec();
        bytes.extend(b"  EINHEIT_X \"\xB0\"\r\n  FUNKTION \"F1\" F2\r\n  ST/X 1\r\n  ST/X 2 3\r\n");
        bytes.extend(b"  WERT 4 5\r\n\r\n  WERT 6\r\n  DISPLAYNAME c\r\n  VAR v=1\r\nEND\r\n");
        let f = parse_dcm(&bytes, "l.dcm").unwrap();
        let b = &f.blocks[0];
        assert_eq!(b.unit_x.as_ref().unwrap().text, "°");
        assert_eq!(b.unit_x.as_ref().unwrap().line, 5);
        assert_eq!(b.functions, ["F1", "F2"]);
        assert_eq!(
            b.values,
            Values::Curve {
                x: vec![1.0, 2.0, 3.0],
                w: vec![4.0, 5.0, 6.0]
            }
        );
        assert_eq!(f.comments, ["comment", "another"]);
    }

    #[test]
    fn sizes_numbers_and_ends_are_checked_with_the_line() {
        let e = err("KENNLINIE C 3\n ST/X 1 2 3\n WERT 1 2\nEND\n");
        assert!(
            e.starts_with(
                "t.dcm: line 3: KENNLINIE C: expected 3 WERT values as declared at line 1, found 2"
            ),
            "{e}"
        );
        let e = err("KENNFELD M 2 2\n ST/X 1 2\n ST/Y 0\n WERT 1 2\n ST/Y 1\n WERT 1\nEND\n");
        assert!(
            e.contains("line 5: KENNFELD M: expected 2 WERT values in the row ST/Y 1"),
            "{e}"
        );
        let e = err("KENNFELD M 2 2\n ST/X 1 2\n ST/Y 0\n WERT 1 2\nEND\n");
        assert!(
            e.contains("line 5: KENNFELD M: expected 2 rows (ST/Y) as declared at line 1, found 1"),
            "{e}"
        );
        let e = err("FESTWERT G\n WERT 1,5\nEND\n");
        assert!(
            e.contains("line 2: expected a finite number after `WERT` in FESTWERT G, found `1,5`"),
            "{e}"
        );
        let e = err("FESTWERT G\n WERT nan\nEND\n");
        assert!(e.contains("found `nan`"), "{e}");
        let e = err("FESTWERT G\n WERT 1\nKENNLINIE C 1\n ST/X 1\n WERT 1\nEND\n");
        assert!(
            e.contains("line 3: expected `END` of FESTWERT G (line 1), found `KENNLINIE`"),
            "{e}"
        );
        let e = err("FESTWERT G\n WERT 1\n");
        assert!(
            e.contains("line 2: expected `END` of FESTWERT G (line 1), found the end of the file"),
            "{e}"
        );
        let e = err("KENNFELD M 2\nEND\n");
        assert!(e.contains("line 1: expected `KENNFELD NAME NX NY`"), "{e}");
        let e = err("KONSERVIERUNG_FORMAT 1.0\n");
        assert!(
            e.contains("line 1: expected `KONSERVIERUNG_FORMAT 2.0`"),
            "{e}"
        );
        let e = err("{\"format\": 1}\n");
        assert!(e.contains("line 1: expected a DCM block"), "{e}");
        let e = err("KENNFELD M 1 1\n ST/X 1\n WERT 1\nEND\n");
        assert!(
            e.contains("line 3: expected `ST/Y` before the first `WERT`"),
            "{e}"
        );
    }

    #[test]
    fn other_block_types_are_skipped_with_a_note() {
        let text = "KONSERVIERUNG_FORMAT 2.0\nMODULKOPF x y\nFESTWERTEBLOCK B 2 @ 2\n WERT 1 2\n WERT 3 4\nEND\n\
                    GRUPPENKENNFELD GM 1 1\n*SSTX D\n ST/X 1\n ST/Y 1\n WERT 1\nEND\nFESTWERT G\n TEXT \"on\"\nEND\n";
        let f = parse(text).unwrap();
        let notes: Vec<usize> = f.notes.iter().map(|n| n.line).collect();
        assert_eq!(notes, [2, 3, 7]);
        assert!(f.notes[1].text.contains("FESTWERTEBLOCK B skipped"));
        assert_eq!(f.blocks[0].values, Values::Text("on".into()));
        let e = err("GRUPPENKENNFELD GM 1 1\n ST/X 1\n");
        assert!(
            e.contains("expected `END` of GRUPPENKENNFELD GM (line 1)"),
            "{e}"
        );
    }
}
