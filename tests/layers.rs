//! The dependency arrows of DESIGN.md §2 point down: `evaluation` → `manoeuvre` → `metrics` →
//! `sim` → `model` → `setup`, `batch` → `evaluation`, and `calibration` → `model` → `setup`.
//! A lower layer that names an upper one in a `crate::` path (or a `use`) breaks the
//! layering; this test reads the sources and fails on any such reference.

use std::path::{Path, PathBuf};

/// Each lower layer and the modules it must never reach into.
const FORBIDDEN: &[(&str, &[&str])] = &[
    (
        "setup",
        &[
            "plot_data",
            "report",
            "check",
            "model",
            "sim",
            "metrics",
            "manoeuvre",
            "evaluation",
            "optimise",
            "gui",
            "batch",
        ],
    ),
    (
        "model",
        &[
            "plot_data",
            "report",
            "check",
            "sim",
            "metrics",
            "manoeuvre",
            "evaluation",
            "optimise",
            "gui",
            "batch",
        ],
    ),
    (
        "sim",
        &[
            "plot_data",
            "report",
            "check",
            "metrics",
            "manoeuvre",
            "evaluation",
            "optimise",
            "gui",
            "batch",
            "measured",
            "correlation",
        ],
    ),
    (
        "metrics",
        &[
            "plot_data",
            "report",
            "check",
            "manoeuvre",
            "evaluation",
            "optimise",
            "gui",
            "batch",
        ],
    ),
    (
        "manoeuvre",
        &[
            "plot_data",
            "report",
            "check",
            "evaluation",
            "optimise",
            "gui",
            "batch",
            "correlation",
        ],
    ),
    (
        "measured",
        &[
            "plot_data",
            "report",
            "check",
            "metrics",
            "manoeuvre",
            "evaluation",
            "optimise",
            "gui",
            "batch",
            "correlation",
        ],
    ),
    (
        "evaluation",
        &[
            "plot_data",
            "report",
            "check",
            "optimise",
            "gui",
            "batch",
            "correlation",
        ],
    ),
    (
        "correlation",
        &["plot_data", "report", "check", "optimise", "gui", "batch"],
    ),
    (
        "calibration",
        &[
            "plot_data",
            "report",
            "check",
            "sim",
            "metrics",
            "manoeuvre",
            "evaluation",
            "optimise",
            "gui",
            "batch",
            "measured",
            "correlation",
        ],
    ),
    (
        "batch",
        &[
            "plot_data",
            "report",
            "check",
            "optimise",
            "gui",
            "correlation",
        ],
    ),
];

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let entries = std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    for entry in entries {
        let path = entry.expect("directory entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn no_lower_layer_imports_an_upper_one() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut violations = Vec::new();
    let mut checked = 0;
    for (layer, upper) in FORBIDDEN {
        let mut files = Vec::new();
        // A layer is a folder or, for a one-file module, `src/{layer}.rs`.
        let file = src.join(format!("{layer}.rs"));
        if file.is_file() {
            files.push(file);
        } else {
            rust_files(&src.join(layer), &mut files);
        }
        assert!(!files.is_empty(), "no sources found for layer {layer}");
        for file in files {
            let text = std::fs::read_to_string(&file).expect("readable source");
            checked += 1;
            for (n, line) in text.lines().enumerate() {
                // Doc comments may name an upper layer when they explain who calls them.
                if line.trim_start().starts_with("//") {
                    continue;
                }
                for up in *upper {
                    if line.contains(&format!("crate::{up}::"))
                        || line.contains(&format!("crate::{up};"))
                    {
                        violations.push(format!("{}:{}: {}", file.display(), n + 1, line.trim()));
                    }
                }
            }
        }
    }
    assert!(checked > 20, "only {checked} files checked");
    assert!(
        violations.is_empty(),
        "upward imports:\n{}",
        violations.join("\n")
    );
}
