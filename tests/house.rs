//! The size rules a newcomer relies on (docs/architecture.md §4): no product source file over
//! 800 lines and no function over 120, so each file and function can be read as one job.
//! Generated tables (`*_table.rs`) and pure data tables are exempt, and so is test code: files
//! named `tests.rs`, folders named `tests`, and what follows a file's first `#[cfg(test)]`.

use std::path::{Path, PathBuf};

const MAX_FILE_LINES: usize = 800;
const MAX_FN_LINES: usize = 120;

/// Pure data tables, which read as a list however long they are: (path, why).
const DATA_TABLES: &[(&str, &str)] = &[];

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn is_test_path(path: &Path) -> bool {
    path.file_name().is_some_and(|n| n == "tests.rs")
        || path.components().any(|c| c.as_os_str() == "tests")
}

fn product_sources(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries {
        let path = entry.expect("directory entry").path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if path.is_dir() && name != "target" && !name.starts_with('.') {
            product_sources(&path, out);
        } else if name.ends_with(".rs") && !name.ends_with("_table.rs") && !is_test_path(&path) {
            out.push(path);
        }
    }
}

fn relative(path: &Path) -> String {
    path.strip_prefix(root())
        .unwrap_or(path)
        .display()
        .to_string()
}

fn is_data_table(path: &Path) -> bool {
    DATA_TABLES.iter().any(|(p, _)| relative(path) == *p)
}

/// A line's code with string and char literals and the comment removed, for brace counting.
fn code_of(line: &str) -> String {
    let mut out = String::new();
    let mut chars = line.chars().peekable();
    let mut in_string = false;
    while let Some(c) = chars.next() {
        match (in_string, c) {
            (true, '\\') => {
                chars.next();
            }
            (true, '"') => in_string = false,
            (true, _) => {}
            (false, '"') => in_string = true,
            (false, '/') if chars.peek() == Some(&'/') => break,
            (false, '\'') => {
                // A char literal ('{', '\n') or a lifetime ('a): skip a literal whole.
                let rest: String = chars.clone().take(3).collect();
                if rest.starts_with('\\') {
                    let end = chars.clone().position(|ch| ch == '\'').unwrap_or(0);
                    for _ in 0..=end {
                        chars.next();
                    }
                } else if rest.chars().nth(1) == Some('\'') {
                    chars.next();
                    chars.next();
                }
            }
            (false, _) => out.push(c),
        }
    }
    out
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
    let stop = lines
        .iter()
        .position(|l| l.trim_start().starts_with("#[cfg(test)]"))
        .unwrap_or(lines.len());
    let mut found = Vec::new();
    for start in 0..stop {
        let Some(name) = fn_name(lines[start]) else {
            continue;
        };
        let mut depth = 0i64;
        let mut opened = false;
        for (end, line) in lines.iter().enumerate().take(stop).skip(start) {
            let code = code_of(line);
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

fn sources() -> Vec<PathBuf> {
    let mut files = Vec::new();
    for dir in ["crates", "src", "gui-tests/src"] {
        product_sources(&root().join(dir), &mut files);
    }
    assert!(files.len() > 80, "only {} sources found", files.len());
    files
}

#[test]
fn no_product_source_file_is_over_800_lines() {
    let mut long: Vec<String> = sources()
        .iter()
        .filter(|p| !is_data_table(p))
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
    for path in sources().iter().filter(|p| !is_data_table(p)) {
        let text = std::fs::read_to_string(path).expect("readable");
        for (n, line, name) in functions(&text) {
            counted += 1;
            if n > MAX_FN_LINES {
                long.push(format!("{n} lines: {}:{line} {name}", relative(path)));
            }
        }
    }
    assert!(counted > 1000, "only {counted} functions found");
    long.sort();
    assert!(
        long.is_empty(),
        "over {MAX_FN_LINES} lines:\n{}",
        long.join("\n")
    );
}

#[test]
fn the_counter_measures_what_it_must() {
    let text = "pub(crate) fn a() {\n    let s = \"}\";\n    let c = '{';\n}\n\nfn b<'x>(v: &'x str) -> usize {\n    // }\n    v.len()\n}\nfn decl();\n#[cfg(test)]\nfn after() {\n}\n";
    assert_eq!(
        functions(text),
        vec![(4, 1, "a".to_owned()), (4, 6, "b".to_owned())]
    );
}
