//! Between crates the compiler keeps the layers (docs/architecture.md §2): `epas-core` has no
//! dependency on `epas-optimise`, `epas-io` or `epas-gui`, so it cannot name them. Inside
//! `epas-core` the modules are layers too, lowest first: `setup` ← `model` ← `sim` ← `metrics`
//! ← `manoeuvre` ← `evaluation` ← `plot_data`. They share one crate so the per-step calls
//! between model and engine inline; this test keeps their direction by reading the sources and
//! failing on any `crate::` path (or `use`) from a module to one above it.

use std::path::{Path, PathBuf};

/// The core's modules, lowest first; each may name only those before it.
const CORE_LAYERS: &[&str] = &[
    "setup",
    "model",
    "sim",
    "metrics",
    "manoeuvre",
    "evaluation",
    "plot_data",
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
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("crates/epas-core/src");
    let mut violations = Vec::new();
    let mut checked = 0;
    for (rank, layer) in CORE_LAYERS.iter().enumerate() {
        let upper = &CORE_LAYERS[rank + 1..];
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
                for up in upper {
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

/// `cargo tree -p KRATE -e EDGES`, offline, one crate name a line.
fn cargo_tree(krate: &str, edges: &str) -> std::process::Output {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    std::process::Command::new(cargo)
        .args([
            "tree",
            "--offline",
            "-p",
            krate,
            "-e",
            edges,
            "--prefix",
            "none",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo tree runs")
}

/// The headless crates build without the GUI stack: `cargo tree` of each names no egui,
/// eframe, wgpu or winit (docs/architecture.md §2). CI builds the core with nothing else.
#[test]
fn headless_crates_have_no_gui_in_their_tree() {
    for krate in ["epas-core", "epas-optimise", "epas-io"] {
        let out = cargo_tree(krate, "normal,build");
        assert!(
            out.status.success(),
            "cargo tree -p {krate}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let tree = String::from_utf8_lossy(&out.stdout);
        assert!(tree.contains(krate), "{krate}: empty tree");
        for gui in ["egui", "eframe", "wgpu", "winit"] {
            let hits: Vec<&str> = tree.lines().filter(|l| l.starts_with(gui)).collect();
            assert!(hits.is_empty(), "{krate} depends on {gui}: {hits:?}");
        }
    }
    // The check can fail: the GUI crate's tree does hold egui.
    let out = cargo_tree("epas-gui", "normal");
    assert!(
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .any(|l| l.starts_with("egui "))
    );
}
