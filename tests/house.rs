//! The size rules a newcomer relies on (docs/architecture.md §4): no source file over 800
//! lines and no function over 120, so each file and function can be read as one job. They
//! hold for the product code (crates/, src/, gui-tests/src) and for the integration tests and
//! their helpers (tests/, gui-tests/tests). Generated tables (`*_table.rs`) and pure data
//! tables are exempt, and so is the unit-test code inside the crates: files named `tests.rs`,
//! folders named `tests`, and what follows a file's first `#[cfg(test)]`.

#[path = "common/sources.rs"]
mod sources;

use std::path::{Path, PathBuf};

use sources::{relative, root, rust_files};

const MAX_FILE_LINES: usize = 800;
const MAX_FN_LINES: usize = 120;

/// Pure data tables, which read as a list however long they are: (path, why).
const DATA_TABLES: &[(&str, &str)] = &[];

fn is_generated(path: &Path) -> bool {
    path.file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.ends_with("_table.rs"))
}

fn is_unit_test_path(path: &Path) -> bool {
    path.file_name().is_some_and(|n| n == "tests.rs")
        || path.components().any(|c| c.as_os_str() == "tests")
}

fn is_data_table(path: &Path) -> bool {
    DATA_TABLES.iter().any(|(p, _)| relative(path) == *p)
}

/// The product sources, without generated tables and the crates' unit-test files.
fn product_sources() -> Vec<PathBuf> {
    let mut files = Vec::new();
    for dir in ["crates", "src", "gui-tests/src"] {
        rust_files(&root().join(dir), &mut files);
    }
    files.retain(|p| !is_generated(p) && !is_unit_test_path(p));
    assert!(files.len() > 80, "only {} sources found", files.len());
    files
}

/// The integration tests and their shared helpers (`tests/common`); tests/data holds data
/// files, not Rust.
fn test_sources() -> Vec<PathBuf> {
    let mut files = Vec::new();
    for dir in ["tests", "gui-tests/tests"] {
        rust_files(&root().join(dir), &mut files);
    }
    files.retain(|p| !is_generated(p));
    assert!(files.len() > 40, "only {} test sources found", files.len());
    files
}

/// Every source the rules hold for, data tables left out.
fn sources() -> Vec<PathBuf> {
    let mut files = product_sources();
    files.extend(test_sources());
    files.retain(|p| !is_data_table(p));
    files
}

/// Each line's code with string and char literals and comments removed, for brace counting.
/// A string, plain or raw (`r#"…"#`), may run over several lines.
fn code_lines(text: &str) -> Vec<String> {
    enum In {
        Code,
        Str,
        /// A raw string closed by `"` and this many `#`.
        Raw(usize),
    }
    let ident = |c: char| c.is_alphanumeric() || c == '_';
    let mut state = In::Code;
    let mut lines = Vec::new();
    for line in text.lines() {
        let chars: Vec<char> = line.chars().collect();
        let mut out = String::new();
        let mut i = 0;
        while i < chars.len() {
            let c = chars[i];
            match state {
                In::Str if c == '\\' => i += 1,
                In::Str if c == '"' => state = In::Code,
                In::Raw(hashes)
                    if c == '"'
                        && chars[i + 1..].iter().take_while(|&&h| h == '#').count() >= hashes =>
                {
                    state = In::Code;
                    i += hashes;
                }
                In::Str | In::Raw(_) => {}
                In::Code => match c {
                    '"' => state = In::Str,
                    '/' if chars.get(i + 1) == Some(&'/') => break,
                    // `r"…"`, `r#"…"#` or `br"…"`, not the end of a name like `for`.
                    'r' if (i == 0
                        || !ident(chars[i - 1])
                        || (chars[i - 1] == 'b' && (i == 1 || !ident(chars[i - 2]))))
                        && {
                            let hashes = chars[i + 1..].iter().take_while(|&&h| h == '#').count();
                            chars.get(i + 1 + hashes) == Some(&'"')
                        } =>
                    {
                        let hashes = chars[i + 1..].iter().take_while(|&&h| h == '#').count();
                        state = In::Raw(hashes);
                        i += hashes + 1;
                    }
                    '\'' => {
                        // A char literal ('{', '\n') or a lifetime ('a): skip a literal whole.
                        if chars.get(i + 1) == Some(&'\\') {
                            // The quote, the backslash, the escaped char, up to the closing quote.
                            let rest = chars.get(i + 3..).unwrap_or(&[]);
                            i += 2 + rest.iter().position(|&ch| ch == '\'').map_or(0, |e| e + 1);
                        } else if chars.get(i + 2) == Some(&'\'') {
                            i += 2;
                        }
                    }
                    _ => out.push(c),
                },
            }
            i += 1;
        }
        lines.push(out);
    }
    lines
}

/// The name of the function a line starts, if it does (`pub(crate) fn name`, `const fn`).
fn fn_name(line: &str) -> Option<&str> {
    let mut words = line.split_whitespace().peekable();
    while let Some(w) = words.next() {
        if w == "fn" {
            let name = words.next()?;
            return Some(name.split(['(', '<']).next().unwrap_or(name));
        }
        let modifier = w.starts_with("pub")
            || ["const", "async", "unsafe", "extern", "\"C\"", "default"].contains(&w);
        if !modifier {
            return None;
        }
    }
    None
}

/// (lines, first line, name) of each function with a body, up to the first `#[cfg(test)]`.
fn functions(text: &str) -> Vec<(usize, usize, String)> {
    let lines: Vec<&str> = text.lines().collect();
    let code = code_lines(text);
    let stop = lines
        .iter()
        .position(|l| l.trim_start().starts_with("#[cfg(test)]"))
        .unwrap_or(lines.len());
    let mut found = Vec::new();
    for (start, line) in lines.iter().enumerate().take(stop) {
        let Some(name) = fn_name(line) else {
            continue;
        };
        let mut depth = 0i64;
        let mut opened = false;
        for (end, code) in code.iter().enumerate().take(stop).skip(start) {
            depth += code.matches('{').count() as i64 - code.matches('}').count() as i64;
            opened |= code.contains('{');
            if opened && depth <= 0 {
                found.push((end - start + 1, start + 1, name.to_owned()));
                break;
            }
            if !opened && code.trim_end().ends_with(';') {
                break;
            }
        }
    }
    found
}

#[test]
fn no_source_file_is_over_800_lines() {
    let mut long: Vec<String> = sources()
        .iter()
        .filter_map(|p| {
            let n = std::fs::read_to_string(p)
                .expect("readable")
                .lines()
                .count();
            (n > MAX_FILE_LINES).then(|| format!("{} lines: {}", n, relative(p)))
        })
        .collect();
    long.sort();
    assert!(
        long.is_empty(),
        "over {MAX_FILE_LINES} lines:\n{}",
        long.join("\n")
    );
}

#[test]
fn no_function_is_over_120_lines() {
    let mut long = Vec::new();
    let mut counted = 0;
    for path in sources() {
        let text = std::fs::read_to_string(&path).expect("readable");
        for (n, line, name) in functions(&text) {
            counted += 1;
            if n > MAX_FN_LINES {
                long.push(format!("{n} lines: {}:{line} {name}", relative(&path)));
            }
        }
    }
    assert!(counted > 1500, "only {counted} functions found");
    long.sort();
    assert!(
        long.is_empty(),
        "over {MAX_FN_LINES} lines:\n{}",
        long.join("\n")
    );
}

#[test]
fn the_counter_measures_what_it_must() {
    let text = "pub(crate) fn a() {\n    let s = \"}\";\n    let c = '{';\n}\n\nfn b<'x>(v: &'x str) -> usize {\n    // }\n    v.len()\n}\nfn decl();\nfn c() {\n    let s = r#\"{\n\"}\n\"#;\n    let t = \"{\n\";\n    let u = '\\'';\n}\nfn d() {}\n#[cfg(test)]\nfn after() {\n}\n";
    assert_eq!(
        functions(text),
        vec![
            (4, 1, "a".to_owned()),
            (4, 6, "b".to_owned()),
            (8, 11, "c".to_owned()),
            (1, 19, "d".to_owned()),
        ]
    );
}
