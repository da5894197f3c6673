//! Reading a DCM 2.0 file: the lenient parser of [`super`] (what it tolerates and what it
//! refuses is said there), line by line, keeping each block's line numbers for the messages.

use std::borrow::Cow;

use super::{Block, BlockKind, DcmFile, Function, Note, Unit, Values};
use crate::calibration::CalibrationError;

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

/// What a block's lines gave, before the counts are checked against its header.
#[derive(Default)]
struct BlockBody {
    /// `ST/X` values, and the line of the first `ST/X` (0: none).
    x: Vec<f64>,
    x_line: usize,
    /// `WERT` values of a FESTWERT or KENNLINIE, with the line of each.
    w: Vec<f64>,
    w_lines: Vec<usize>,
    /// The last `TEXT` value.
    text: Option<String>,
    /// KENNFELD rows: (y, line of its ST/Y, values).
    rows: Vec<(f64, usize, Vec<f64>)>,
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

    /// A FESTWERT, KENNLINIE or KENNFELD block from its header line `start` to its `END`.
    fn block(&mut self, start: Line<'a>, kind: BlockKind) -> Result<Block, CalibrationError> {
        let (name, sizes) = self.block_header(start, kind)?;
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
        let mut body = BlockBody::default();
        let end = loop {
            let Some(l) = self.next_line(None) else {
                return Err(self.truncated(start, &b.name, None));
            };
            if l.keyword == "END" {
                break l;
            }
            self.block_entry(start, kind, &what, &mut b, &mut body, l)?;
        };
        b.values = self.finish_values(&b, kind, sizes, body, end)?;
        Ok(b)
    }

    /// The block's name and its declared size (NX, NY; 1 where the kind has no axis), from
    /// the header line; nothing may follow them.
    fn block_header(
        &self,
        start: Line<'_>,
        kind: BlockKind,
    ) -> Result<(String, (usize, usize)), CalibrationError> {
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
        Ok((name, (nx, ny)))
    }

    /// One line `l` inside the block `b` (of `kind`, headed by `start`; `what` is "KEYWORD
    /// NAME"), before its `END`: a description, unit or note goes into `b`, values into `body`.
    fn block_entry(
        &mut self,
        start: Line<'_>,
        kind: BlockKind,
        what: &str,
        b: &mut Block,
        body: &mut BlockBody,
        l: Line<'_>,
    ) -> Result<(), CalibrationError> {
        match l.keyword {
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
                body.text = Some(unquote(l.rest));
            }
            "ST_TX/X" | "ST_TX/Y" => {
                b.text_line.get_or_insert(l.number);
            }
            "WERT" => {
                let values = self.numbers(l, what)?;
                if kind == BlockKind::Kennfeld {
                    let Some(row) = body.rows.last_mut() else {
                        return Err(self.error(
                            l.number,
                            format!("expected `ST/Y` before the first `WERT` of KENNFELD {}", b.name),
                        ));
                    };
                    row.2.extend(values);
                } else {
                    body.w_lines.extend(std::iter::repeat_n(l.number, values.len()));
                    body.w.extend(values);
                }
            }
            "ST/X" if kind != BlockKind::Festwert => {
                if body.x_line == 0 {
                    body.x_line = l.number;
                }
                body.x.extend(self.numbers(l, what)?);
            }
            "ST/Y" if kind == BlockKind::Kennfeld => {
                let values = self.numbers(l, what)?;
                if values.len() != 1 {
                    return Err(self.error(
                        l.number,
                        format!(
                            "expected one value after `ST/Y` (one row at a time), found {}",
                            values.len()
                        ),
                    ));
                }
                body.rows.push((values[0], l.number, Vec::new()));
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
        Ok(())
    }

    /// Checks the counts against the header and builds the values.
    fn finish_values(
        &self,
        b: &Block,
        kind: BlockKind,
        (nx, ny): (usize, usize),
        body: BlockBody,
        end: Line<'_>,
    ) -> Result<Values, CalibrationError> {
        let BlockBody {
            x,
            x_line,
            w,
            w_lines,
            text,
            rows,
        } = body;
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
