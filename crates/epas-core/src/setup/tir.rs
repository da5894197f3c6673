//! Reader for tyre property files (`.tir`, MSC ADAMS / TNO MF-Tyre format).
//!
//! This module owns the text format only: sections `[NAME]`, `KEY = value` lines, `$` and `!`
//! comments, quoted strings and the `{...}` tables (`[SHAPE]`), which are skipped. It keeps
//! every key it reads, including the ones the model does not use, so a caller can inspect
//! them. [`TirFile::to_coefficients`] then picks the Magic Formula variant and fills
//! [`MfCoefficients`], checking that the keys the lateral/aligning model cannot do without
//! are present and numeric.
//!
//! Every error names the file (the label given to [`parse_tir`], or the path for
//! [`load_tir`]) and, where it exists, the line, so a user can fix the file without a debugger.

use std::path::Path;

use super::tyre::{MfCoefficients, MfVersion, tir_name};

/// Why a `.tir` file could not be read or converted.
#[derive(Debug, thiserror::Error)]
pub enum TirError {
    #[error("file {file}: cannot read: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    /// A quote opened on a line and not closed on it (typically a truncated file).
    #[error("file {file}, line {line}: unterminated quote in `{text}`")]
    UnterminatedQuote {
        file: String,
        line: usize,
        text: String,
    },
    /// A line starting with `[` that is not a well-formed `[NAME]`.
    #[error("file {file}, line {line}: malformed section header `{text}`")]
    BadSection {
        file: String,
        line: usize,
        text: String,
    },
    /// A `= value` with nothing before the `=`.
    #[error("file {file}, line {line}: no key before `=` in `{text}`")]
    EmptyKey {
        file: String,
        line: usize,
        text: String,
    },
    /// A key the model uses has a value that is not a finite number.
    #[error("file {file}, line {line}: key {key}: expected a finite number, found `{found}`")]
    NotANumber {
        file: String,
        line: usize,
        key: String,
        found: String,
    },
    /// A key the model cannot do without is absent. `section` is where it belongs.
    #[error(
        "file {file}: [{section}] ({}): missing required key {key}",
        describe_section_line(*.section_line)
    )]
    MissingKey {
        file: String,
        key: String,
        section: String,
        /// Line of the section header in the file, `None` if the section itself is absent.
        section_line: Option<usize>,
    },
    /// Neither FITTYP nor PROPERTY_FILE_FORMAT names a Magic Formula variant this model has.
    #[error("file {file}: cannot tell the Magic Formula version: {reason}")]
    UnknownVersion { file: String, reason: String },
    /// The `[UNITS]` section asks for something other than SI; the coefficients would be wrong.
    #[error(
        "file {file}, line {line}: {quantity} = '{found}' is not supported (only SI units: meter, newton, radian, kg, second)"
    )]
    UnsupportedUnit {
        file: String,
        line: usize,
        quantity: String,
        found: String,
    },
}

fn describe_section_line(line: Option<usize>) -> String {
    match line {
        Some(l) => format!("line {l}"),
        None => "section absent".to_owned(),
    }
}

/// A value as written in the file.
#[derive(Debug, Clone, PartialEq)]
pub enum TirValue {
    /// An unquoted value that parses as a finite number (Fortran `D` exponents accepted).
    Number(f64),
    /// A quoted string, quotes removed, inner spaces kept.
    Quoted(String),
    /// An unquoted value that is not a number (kept verbatim, trimmed).
    Bare(String),
}

impl TirValue {
    /// The number, if this value is one.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            TirValue::Number(v) => Some(*v),
            _ => None,
        }
    }

    /// The text of a quoted or bare value; `None` for a number.
    pub fn as_text(&self) -> Option<&str> {
        match self {
            TirValue::Number(_) => None,
            TirValue::Quoted(s) | TirValue::Bare(s) => Some(s),
        }
    }

    /// The value as it would be shown in an error message.
    fn display_text(&self) -> String {
        match self {
            TirValue::Number(v) => v.to_string(),
            TirValue::Quoted(s) => format!("'{s}'"),
            TirValue::Bare(s) => s.clone(),
        }
    }
}

/// One `KEY = value` line.
#[derive(Debug, Clone, PartialEq)]
pub struct TirEntry {
    /// The key as written (case kept).
    pub key: String,
    pub value: TirValue,
    /// 1-based line number.
    pub line: usize,
}

/// One `[NAME]` section and its entries in file order.
#[derive(Debug, Clone, PartialEq)]
pub struct TirSection {
    /// Name without brackets, as written. Entries before the first header go into a section
    /// with an empty name.
    pub name: String,
    /// 1-based line of the header (0 for the implicit leading section).
    pub line: usize,
    pub entries: Vec<TirEntry>,
}

/// A parsed `.tir` file: every section and key in file order, unknown keys included.
#[derive(Debug, Clone, PartialEq)]
pub struct TirFile {
    /// Name used in error messages (the path, for files read from disk).
    pub label: String,
    pub sections: Vec<TirSection>,
}

/// Which section each required key is expected in (used to point at the right place).
const REQUIRED_COMMON: &[(&str, &str)] = &[
    ("FNOMIN", "VERTICAL"),
    ("UNLOADED_RADIUS", "DIMENSION"),
    ("PCY1", "LATERAL_COEFFICIENTS"),
    ("PDY1", "LATERAL_COEFFICIENTS"),
    ("PKY1", "LATERAL_COEFFICIENTS"),
    ("PKY2", "LATERAL_COEFFICIENTS"),
    ("QBZ1", "ALIGNING_COEFFICIENTS"),
    ("QCZ1", "ALIGNING_COEFFICIENTS"),
    ("QDZ1", "ALIGNING_COEFFICIENTS"),
];
/// PAC2002 relaxation comes from PTY1/PTY2 (docs/model.md §3.2).
const REQUIRED_PAC2002: &[(&str, &str)] = &[
    ("PTY1", "LATERAL_COEFFICIENTS"),
    ("PTY2", "LATERAL_COEFFICIENTS"),
];
/// MF 6.x has no PTY*, relaxation comes from the carcass stiffness (docs/model.md §3.4).
const REQUIRED_MF6: &[(&str, &str)] = &[("LATERAL_STIFFNESS", "STRUCTURAL")];

impl TirFile {
    /// All entries in file order, across sections.
    pub fn entries(&self) -> impl Iterator<Item = &TirEntry> {
        self.sections.iter().flat_map(|s| s.entries.iter())
    }

    /// The section with this name (case-insensitive).
    pub fn section(&self, name: &str) -> Option<&TirSection> {
        self.sections
            .iter()
            .find(|s| s.name.eq_ignore_ascii_case(name))
    }

    /// The last entry with this key in any section (case-insensitive). A repeated key
    /// overrides the earlier one, as the conversion does.
    pub fn get(&self, key: &str) -> Option<&TirEntry> {
        self.entries()
            .filter(|e| e.key.eq_ignore_ascii_case(key))
            .last()
    }

    /// The last entry with this key inside one section. Needed for keys that occur in more
    /// than one section with different meanings (`MASS` in `[UNITS]` and `[INERTIA]`).
    pub fn get_in(&self, section: &str, key: &str) -> Option<&TirEntry> {
        self.section(section)?
            .entries
            .iter()
            .rev()
            .find(|e| e.key.eq_ignore_ascii_case(key))
    }

    /// Numeric value of a key, if present and numeric.
    pub fn get_f64(&self, key: &str) -> Option<f64> {
        self.get(key)?.value.as_f64()
    }

    /// Text value of a key (quoted or bare), if present and not a number.
    pub fn get_text(&self, key: &str) -> Option<&str> {
        self.get(key)?.value.as_text()
    }

    /// Entries whose key the Magic Formula model does not use (kept for inspection).
    pub fn unknown_entries(&self) -> impl Iterator<Item = &TirEntry> {
        self.entries().filter(|e| !is_model_key(&e.key))
    }

    /// Converts to Magic Formula coefficients: picks the variant, checks the units, maps
    /// every key the model knows, and fails on a missing required key or a non-numeric value.
    pub fn to_coefficients(&self) -> Result<MfCoefficients, TirError> {
        self.check_units()?;
        let version = self.version()?;

        let mut coeffs = MfCoefficients {
            source: self.label.clone(),
            version,
            ..MfCoefficients::default()
        };
        for entry in self.entries() {
            if !is_model_key(&entry.key) {
                continue;
            }
            let value = entry.value.as_f64().ok_or_else(|| TirError::NotANumber {
                file: self.label.clone(),
                line: entry.line,
                key: entry.key.clone(),
                found: entry.value.display_text(),
            })?;
            // is_model_key guarantees the key is accepted.
            coeffs.set_tir_key(&entry.key, value);
        }

        let specific = match version {
            MfVersion::Pac2002 => REQUIRED_PAC2002,
            MfVersion::Mf61 => REQUIRED_MF6,
        };
        for &(key, section) in REQUIRED_COMMON.iter().chain(specific) {
            if self.get(key).is_none() {
                return Err(TirError::MissingKey {
                    file: self.label.clone(),
                    key: key.to_owned(),
                    section: section.to_owned(),
                    section_line: self.section(section).map(|s| s.line),
                });
            }
        }
        Ok(coeffs)
    }

    /// MF 6.x files say FITTYP = 61/62; PAC2002 files say PROPERTY_FILE_FORMAT = 'PAC2002'
    /// (MF 6.x files often say 'USER' there, so FITTYP wins).
    fn version(&self) -> Result<MfVersion, TirError> {
        let fittyp = self.get("FITTYP");
        if let Some(entry) = fittyp {
            match entry.value.as_f64() {
                Some(v) if v == 61.0 || v == 62.0 => return Ok(MfVersion::Mf61),
                // MF 5.2 has the PAC2002 lateral/aligning equations.
                Some(v) if v == 5.0 || v == 52.0 => return Ok(MfVersion::Pac2002),
                _ => {}
            }
        }
        let format = self.get("PROPERTY_FILE_FORMAT");
        if let Some(text) = format.and_then(|e| e.value.as_text())
            && text.trim().eq_ignore_ascii_case("PAC2002")
        {
            return Ok(MfVersion::Pac2002);
        }
        let found = |e: Option<&TirEntry>| match e {
            Some(e) => format!("{} (line {})", e.value.display_text(), e.line),
            None => "absent".to_owned(),
        };
        Err(TirError::UnknownVersion {
            file: self.label.clone(),
            reason: format!(
                "FITTYP is {}, PROPERTY_FILE_FORMAT is {}; expected FITTYP 61/62 (MF 6.1/6.2), 5/52, or PROPERTY_FILE_FORMAT 'PAC2002'",
                found(fittyp),
                found(format)
            ),
        })
    }

    /// The coefficients are only meaningful in the units they were fitted in; this model is SI.
    fn check_units(&self) -> Result<(), TirError> {
        let Some(units) = self.section("UNITS") else {
            return Ok(());
        };
        const ALLOWED: &[(&str, &[&str])] = &[
            ("LENGTH", &["meter", "metre", "m"]),
            ("FORCE", &["newton", "n"]),
            ("ANGLE", &["radian", "radians", "rad"]),
            ("MASS", &["kg", "kilogram"]),
            ("TIME", &["second", "s", "sec"]),
        ];
        for entry in &units.entries {
            let Some(&(_, allowed)) = ALLOWED
                .iter()
                .find(|(q, _)| q.eq_ignore_ascii_case(&entry.key))
            else {
                continue;
            };
            let text = entry.value.display_text();
            let bare = entry.value.as_text().unwrap_or("").trim();
            if !allowed.iter().any(|a| a.eq_ignore_ascii_case(bare)) {
                return Err(TirError::UnsupportedUnit {
                    file: self.label.clone(),
                    line: entry.line,
                    quantity: entry.key.clone(),
                    found: text.trim_matches('\'').to_owned(),
                });
            }
        }
        Ok(())
    }
}

/// True if `MfCoefficients::set_tir_key` accepts this key.
fn is_model_key(key: &str) -> bool {
    let upper = key.to_ascii_uppercase();
    MfCoefficients::KEYS.iter().any(|k| tir_name(k) == upper)
}

/// Reads and converts a `.tir` file.
pub fn load_tir(path: &Path) -> Result<MfCoefficients, TirError> {
    let label = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| TirError::Io {
        file: label.clone(),
        source,
    })?;
    parse_tir(&text, &label)?.to_coefficients()
}

/// Parses `.tir` text. `label` names the file in error messages.
///
/// Accepts LF and CRLF line endings and a leading byte-order mark. Lines that are neither a
/// section header nor `KEY = value` (table headers `{...}`, bare number rows, stray text) are
/// skipped: they carry nothing the Magic Formula model reads.
pub fn parse_tir(text: &str, label: &str) -> Result<TirFile, TirError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut sections = vec![TirSection {
        name: String::new(),
        line: 0,
        entries: Vec::new(),
    }];

    for (index, raw) in text.lines().enumerate() {
        let line_no = index + 1;
        // `lines()` leaves the '\r' of a CRLF file on the line.
        let raw = raw.strip_suffix('\r').unwrap_or(raw);
        let content = strip_comment(raw).ok_or_else(|| TirError::UnterminatedQuote {
            file: label.to_owned(),
            line: line_no,
            text: raw.trim().to_owned(),
        })?;
        let content = content.trim();
        if content.is_empty() {
            continue;
        }

        if let Some(rest) = content.strip_prefix('[') {
            let name = rest
                .strip_suffix(']')
                .map(str::trim)
                .filter(|n| !n.is_empty() && !n.contains(['[', ']']))
                .ok_or_else(|| TirError::BadSection {
                    file: label.to_owned(),
                    line: line_no,
                    text: content.to_owned(),
                })?;
            sections.push(TirSection {
                name: name.to_owned(),
                line: line_no,
                entries: Vec::new(),
            });
            continue;
        }

        let Some((key, value)) = content.split_once('=') else {
            // `{radial width}` headers and bare number rows of tables such as [SHAPE].
            continue;
        };
        let key = key.trim();
        if key.is_empty() {
            return Err(TirError::EmptyKey {
                file: label.to_owned(),
                line: line_no,
                text: content.to_owned(),
            });
        }
        let entry = TirEntry {
            key: key.to_owned(),
            value: parse_value(value.trim()),
            line: line_no,
        };
        // `sections` starts non-empty and only grows.
        if let Some(section) = sections.last_mut() {
            section.entries.push(entry);
        }
    }

    Ok(TirFile {
        label: label.to_owned(),
        sections,
    })
}

/// The line without its `$` or `!` comment (a comment character inside quotes is text).
/// `None` if a quote is opened and not closed on the line.
fn strip_comment(line: &str) -> Option<&str> {
    let mut open_quote: Option<char> = None;
    for (i, c) in line.char_indices() {
        match open_quote {
            Some(q) if c == q => open_quote = None,
            Some(_) => {}
            None if c == '\'' || c == '"' => open_quote = Some(c),
            None if c == '$' || c == '!' => return Some(&line[..i]),
            None => {}
        }
    }
    match open_quote {
        Some(_) => None,
        None => Some(line),
    }
}

/// Classifies a trimmed value. Quotes were checked to be balanced by `strip_comment`.
fn parse_value(text: &str) -> TirValue {
    for q in ['\'', '"'] {
        if let Some(inner) = text.strip_prefix(q).and_then(|t| t.strip_suffix(q)) {
            return TirValue::Quoted(inner.to_owned());
        }
    }
    match parse_number(text) {
        Some(v) => TirValue::Number(v),
        None => TirValue::Bare(text.to_owned()),
    }
}

/// A finite number; Fortran-style `1.5D-3` is accepted because some fitting tools write it.
/// `inf`/`nan` are rejected: Rust parses them, but no coefficient may be non-finite.
fn parse_number(text: &str) -> Option<f64> {
    if text.is_empty()
        || text
            .chars()
            .any(|c| c.is_ascii_alphabetic() && !"eEdD".contains(c))
    {
        return None;
    }
    let v: f64 = if text.contains(['d', 'D']) {
        text.replace(['d', 'D'], "e").parse().ok()?
    } else {
        text.parse().ok()?
    };
    v.is_finite().then_some(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comments_quotes_and_tables() {
        let text = "[MODEL]\r\nFITTYP = 61 $ version\r\nNAME = 'a $ b ! c' ! trailing\r\n\
                    [SHAPE]\n{radial width}\n 1.0 0.0\n[X]\nA = 1.5D-3\nB = nan\nC = 1 2\n";
        let f = parse_tir(text, "t.tir").unwrap();
        assert_eq!(f.get_f64("fittyp"), Some(61.0));
        assert_eq!(f.get_text("NAME"), Some("a $ b ! c"));
        assert!(f.section("shape").unwrap().entries.is_empty());
        assert_eq!(f.get_f64("A"), Some(1.5e-3));
        assert_eq!(f.get("B").unwrap().value, TirValue::Bare("nan".into()));
        assert_eq!(f.get("C").unwrap().value, TirValue::Bare("1 2".into()));
        assert_eq!(f.get("C").unwrap().line, 10);
    }

    #[test]
    fn unterminated_quote_and_bad_header() {
        let e = parse_tir("[A]\nX = 'abc\n", "f.tir").unwrap_err();
        assert!(
            matches!(e, TirError::UnterminatedQuote { line: 2, .. }),
            "{e}"
        );
        let e = parse_tir("[LATERAL_CO\n", "f.tir").unwrap_err();
        assert!(matches!(e, TirError::BadSection { line: 1, .. }), "{e}");
    }

    #[test]
    fn non_si_units_rejected() {
        let e = parse_tir("[UNITS]\nLENGTH = 'mm'\n", "f.tir")
            .unwrap()
            .to_coefficients()
            .unwrap_err();
        assert!(
            matches!(e, TirError::UnsupportedUnit { line: 2, .. }),
            "{e}"
        );
    }
}
