//! The docs in the repo are the ones the code cites, and the README's layout is the tree's.
//!
//! - Every doc reference in a comment of our Rust sources (like `docs/model.md §6.3b` or the
//!   T9 card of docs/metrics.md) names a file under `docs/` and a heading in it that starts
//!   with that section number or metric id. A section number without a file takes the doc
//!   named last in the same comment block. Naming one of the source specs, which live outside
//!   the repo, is an error: a clone cannot open them.
//! - README.md's layout section names every crate and every top-level folder.

#[path = "common/sources.rs"]
mod sources;

use sources::{root, rust_files};

/// The comment text of a line (from its `//`), when the `//` is outside a string literal.
fn comment_of(line: &str) -> Option<&str> {
    let at = line.find("//")?;
    line[..at]
        .matches('"')
        .count()
        .is_multiple_of(2)
        .then(|| &line[at..])
}

/// One reference found in a comment: the doc file, and the section or card it names.
#[derive(Debug, PartialEq)]
struct DocRef {
    file: String,
    anchor: Option<String>,
}

/// The references in one comment line. `current` is the doc named last in this comment block,
/// which a section number without a file refers to; it is updated as the line names docs.
fn refs_in(comment: &str, current: &mut Option<String>) -> Result<Vec<DocRef>, String> {
    let mut found = Vec::new();
    let bytes: Vec<char> = comment.chars().collect();
    let text: String = bytes.iter().collect();
    let mut i = 0;
    while i < bytes.len() {
        let rest: String = bytes[i..].iter().collect();
        if let Some(after) = rest.strip_prefix("docs/") {
            let name: String = after
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_' || *c == '-')
                .collect();
            if after[name.len()..].starts_with(".md") {
                let file = format!("docs/{name}.md");
                *current = Some(file.clone());
                let tail = &after[name.len() + 3..];
                // `docs/metrics.md T9 card`: a card heading.
                let card: String = tail
                    .strip_prefix(' ')
                    .unwrap_or("")
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric())
                    .collect();
                let is_card = !card.is_empty()
                    && card.starts_with(['T', 'R', 'S', 'E'])
                    && card[1..].chars().all(|c| c.is_ascii_digit())
                    && card.len() > 1
                    && tail[1 + card.len()..].starts_with(" card");
                if is_card {
                    found.push(DocRef {
                        file,
                        anchor: Some(card),
                    });
                } else if !tail.trim_start().starts_with('§') {
                    found.push(DocRef { file, anchor: None });
                }
                i += 5 + name.len() + 3;
                continue;
            }
        }
        if bytes[i] == '§' {
            let section: String = bytes[i + 1..]
                .iter()
                .skip_while(|c| **c == ' ')
                .take_while(|c| c.is_ascii_alphanumeric() || **c == '.')
                .collect::<String>()
                .trim_end_matches('.')
                .to_owned();
            // A standard's own section (`MDF 4.1 §6.10`) is not ours to check.
            let before: String = bytes[..i].iter().collect();
            let external = ["MDF 4.1 ", "ISO ", "FMVSS "]
                .iter()
                .any(|s| before.trim_end().ends_with(s.trim_end()));
            if !external && !section.is_empty() {
                let Some(file) = current.clone() else {
                    return Err(format!(
                        "§{section} names no doc (write docs/<file>.md §{section})"
                    ));
                };
                found.push(DocRef {
                    file,
                    anchor: Some(section),
                });
            }
        }
        i += 1;
    }
    // A spec that lives outside the repo.
    for spec in [
        "MODEL.md",
        "METRICS.md",
        "EGO.md",
        "DESIGN.md",
        "GUI.md",
        "HOUSE.md",
    ] {
        for (at, _) in text.match_indices(spec) {
            if !text[..at].ends_with('/') {
                return Err(format!("{spec} is not in the repo: cite docs/ instead"));
            }
        }
    }
    Ok(found)
}

/// Whether `doc` has a heading that starts with `anchor` (a section number or a card id).
fn has_heading(doc: &str, anchor: &str) -> bool {
    doc.lines().any(|line| {
        let Some(title) = line.trim_start_matches('#').strip_prefix(' ') else {
            return false;
        };
        line.starts_with('#')
            && title.starts_with(anchor)
            && title[anchor.len()..]
                .chars()
                .next()
                .is_none_or(|c| !c.is_ascii_alphanumeric())
    })
}

#[test]
fn every_doc_reference_in_the_code_resolves() {
    let mut files = Vec::new();
    for dir in ["crates", "src", "tests", "examples", "gui-tests"] {
        rust_files(&root().join(dir), &mut files);
    }
    assert!(files.len() > 100, "only {} sources found", files.len());
    let mut problems = Vec::new();
    let mut resolved = 0;
    for path in &files {
        let text = std::fs::read_to_string(path).expect("readable source");
        let mut current: Option<String> = None;
        for (n, line) in text.lines().enumerate() {
            let Some(comment) = comment_of(line) else {
                current = None;
                continue;
            };
            if !line.trim_start().starts_with("//") {
                current = None;
            }
            let at = format!("{}:{}", path.strip_prefix(root()).unwrap().display(), n + 1);
            match refs_in(comment, &mut current) {
                Err(e) => problems.push(format!("{at}: {e}")),
                Ok(refs) => {
                    for r in refs {
                        let Ok(doc) = std::fs::read_to_string(root().join(&r.file)) else {
                            problems.push(format!("{at}: {} does not exist", r.file));
                            continue;
                        };
                        match &r.anchor {
                            Some(a) if !has_heading(&doc, a) => {
                                problems.push(format!("{at}: {} has no heading {a}", r.file))
                            }
                            _ => resolved += 1,
                        }
                    }
                }
            }
        }
    }
    assert!(
        problems.is_empty(),
        "{} bad doc references:\n{}",
        problems.len(),
        problems.join("\n")
    );
    // The code cites the docs a few hundred times; far fewer means the scan broke.
    assert!(resolved > 150, "only {resolved} doc references found");
}

#[test]
fn the_reference_reader_catches_what_it_must() {
    let mut current = None;
    let refs = refs_in("// see docs/model.md §6.3b and §4.4", &mut current).unwrap();
    assert_eq!(
        refs,
        vec![
            DocRef {
                file: "docs/model.md".into(),
                anchor: Some("6.3b".into())
            },
            DocRef {
                file: "docs/model.md".into(),
                anchor: Some("4.4".into())
            },
        ]
    );
    let refs = refs_in("// the docs/metrics.md T9 card.", &mut None).unwrap();
    assert_eq!(refs[0].anchor.as_deref(), Some("T9"));
    assert!(refs_in("// MODEL.md §6.3b", &mut None).is_err());
    assert!(refs_in("// (§2.3)", &mut None).is_err());
    assert!(
        refs_in("// MDF 4.1 §6.10: after the header", &mut None)
            .unwrap()
            .is_empty()
    );
    assert!(has_heading("## 6.3b No limit cycles\n", "6.3b"));
    assert!(!has_heading("## 6.3b No limit cycles\n", "6.3"));
    assert!(has_heading("#### T9 Torque deadband\n", "T9"));
    assert!(!has_heading("#### T10 Torque build-up\n", "T1"));
}

#[test]
fn the_readme_layout_names_every_crate_and_top_level_folder() {
    let readme = std::fs::read_to_string(root().join("README.md")).expect("README.md");
    let start = readme
        .find("## Layout")
        .expect("README.md has a `## Layout` section");
    let section = &readme[start..];
    let section = &section[..section[3..].find("\n## ").map_or(section.len(), |e| e + 3)];
    let mut missing = Vec::new();
    for entry in std::fs::read_dir(root()).expect("repo root") {
        let entry = entry.expect("entry");
        let name = entry.file_name().to_string_lossy().into_owned();
        let listed = section.contains(&format!("{name}/"));
        if entry.path().is_dir() && !name.starts_with('.') && name != "target" && !listed {
            missing.push(format!("folder {name}/"));
        }
    }
    for entry in std::fs::read_dir(root().join("crates")).expect("crates/") {
        let name = entry
            .expect("entry")
            .file_name()
            .to_string_lossy()
            .into_owned();
        if !section.contains(&name) {
            missing.push(format!("crate {name}"));
        }
    }
    assert!(missing.is_empty(), "README.md's layout misses: {missing:?}");
}

/// The source files the docs and the README name exist, so a doc does not send a reader to a file that a
/// refactor moved.
#[test]
fn every_source_file_the_docs_name_exists() {
    let mut missing = Vec::new();
    let mut named = 0;
    let docs = std::fs::read_dir(root().join("docs")).expect("docs/");
    let mut paths: Vec<std::path::PathBuf> = docs.map(|e| e.expect("entry").path()).collect();
    paths.push(root().join("README.md"));
    for path in paths {
        let text = std::fs::read_to_string(&path).expect("readable doc");
        for word in text.split(|c: char| c.is_whitespace() || "`()[],;:'\"*|".contains(c)) {
            let word = word.trim_end_matches('.');
            let is_source = word.ends_with(".rs")
                && ["crates/", "src/", "tests/", "examples/", "gui-tests/"]
                    .iter()
                    .any(|top| word.starts_with(top));
            if is_source {
                named += 1;
                if !root().join(word).is_file() {
                    missing.push(format!("{}: {word}", path.display()));
                }
            }
        }
    }
    assert!(named > 20, "only {named} source files named in docs/");
    assert!(
        missing.is_empty(),
        "docs name files that do not exist:\n{}",
        missing.join("\n")
    );
}
