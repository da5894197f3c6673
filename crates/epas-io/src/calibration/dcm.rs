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

mod parse;
mod write;

pub use parse::parse_dcm;
pub use write::write_dcm;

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

#[cfg(test)]
mod tests;
