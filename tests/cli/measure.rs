//! `measure` on a CSV: the simulated weave gives back what `evaluate` computes, and a missing
//! column or a cell that is not a number is named with its file, line and column.

use std::ffi::OsStr;
use std::fs;
use std::path::Path;
use std::process::Output;

use serde_json::Value;

use crate::bin::{assert_bad_input, assert_ok, epas, text};
use crate::metric_ids::WEAVE_METRICS;
use crate::{TempDir, evaluate_json, oc_100_csv};

/// `measure --csv FILE --manoeuvre MANOEUVRE EXTRA...`.
fn measure(file: &Path, manoeuvre: &str, extra: &[&str]) -> Output {
    let mut args: Vec<&OsStr> = vec![
        "measure".as_ref(),
        "--csv".as_ref(),
        file.as_os_str(),
        "--manoeuvre".as_ref(),
        manoeuvre.as_ref(),
    ];
    args.extend(extra.iter().map(OsStr::new));
    epas(&args)
}

/// Writes the simulated weave's first `rows` data rows to `file` with one column renamed in
/// the header (`from` and `to` include the comma after the name).
fn write_renamed_column(file: &Path, (from, to): (&str, &str), rows: usize) {
    let mut lines = oc_100_csv().lines();
    let header = lines.next().unwrap().replace(from, to);
    let body: Vec<&str> = lines.take(rows).collect();
    fs::write(file, format!("{header}\n{}\n", body.join("\n"))).unwrap();
}

#[test]
fn measure_on_the_simulated_weave_reproduces_evaluate() {
    let dir = TempDir::new("cli", "measure");
    let file = dir.path("oc.csv");
    fs::write(&file, oc_100_csv()).unwrap();
    let out = measure(&file, "weave", &["--speed-kph", "100", "--json"]);
    assert_ok(&out, "measure");
    let measured: Value = serde_json::from_str(&text(&out.stdout)).expect("one JSON object");
    let rows = measured["metrics"].as_array().expect("metrics");
    let ids: Vec<&str> = rows.iter().map(|m| m["id"].as_str().unwrap()).collect();
    assert_eq!(ids, WEAVE_METRICS);

    let (stdout, _) = evaluate_json();
    let evaluated: Value = serde_json::from_str(stdout).unwrap();
    let reference = |id: &str| -> f64 {
        evaluated["metrics"]
            .as_array()
            .unwrap()
            .iter()
            .find(|m| m["id"] == id)
            .and_then(|m| m["value"].as_f64())
            .unwrap_or_else(|| panic!("evaluate has no value for {id}"))
    };
    // `measure` conditions a run as measured data (docs/metrics.md 2.3): this simulated run starts
    // at rest with no offsets, so only the 10 Hz zero-phase low-pass acts, and it rounds the
    // friction corners of the loop a little (seen: up to 6.5e-4 relative, T7). Unconditioned,
    // the two agreed within 1e-8 (the CSV's 9 decimals); 1e-3 still catches any difference in
    // the extraction itself, which moves these metrics by percent.
    let mut worst = (0.0f64, "");
    for row in rows {
        let id = row["id"].as_str().unwrap();
        let v = row["value"]
            .as_f64()
            .unwrap_or_else(|| panic!("{id} refused: {}", row["refused"]));
        let r = reference(id);
        let rel = ((v - r) / r).abs();
        println!("{id}: evaluate {r:.12}, measure {v:.12}, relative {rel:.2e}");
        if rel > worst.0 {
            worst = (rel, id);
        }
        let tolerance = 1e-3;
        assert!(
            rel <= tolerance,
            "{id}: measure {v} vs evaluate {r} (relative {rel:.2e})"
        );
    }
    println!("worst relative difference {:.2e} ({})", worst.0, worst.1);
}

#[test]
fn measure_names_a_missing_column() {
    let dir = TempDir::new("cli", "missing-column");
    // A required channel (the torque) missing: bad input naming it, the header and the fix.
    let file = dir.path("no-swt.csv");
    write_renamed_column(&file, ("swt_nm,", "steer_tq,"), 200);
    let out = measure(&file, "weave", &[]);
    let name = file.display().to_string();
    assert_bad_input(
        &out,
        "missing column",
        &[
            &name,
            "no channel `swt_nm`",
            "steer_tq",
            "--channel swt_nm=NAME",
        ],
    );
    // An optional one (ay) missing: the run is measured and the metrics that need ay are
    // refused, naming it.
    let file = dir.path("no-ay.csv");
    write_renamed_column(&file, ("ay_g,", "lat_acc_g,"), usize::MAX);
    let out = measure(&file, "weave", &["--json"]);
    assert_ok(&out, "optional column missing");
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let t1 = &v["metrics"][0];
    assert_eq!(t1["id"], "T1");
    assert!(
        t1["refused"].as_str().unwrap_or("").contains("`ay_g`"),
        "{t1}"
    );
}

#[test]
fn measure_names_the_line_and_column_of_a_non_numeric_cell() {
    let dir = TempDir::new("cli", "bad-cell");
    let file = dir.path("bad-cell.csv");
    let mut lines: Vec<String> = oc_100_csv().lines().take(200).map(String::from).collect();
    // File line 5 (header is line 1), third column swt_nm.
    let mut cells: Vec<&str> = lines[4].split(',').collect();
    cells[2] = "n/a";
    lines[4] = cells.join(",");
    fs::write(&file, lines.join("\n") + "\n").unwrap();
    let out = measure(&file, "ramp", &[]);
    let name = file.display().to_string();
    assert_bad_input(
        &out,
        "non-numeric cell",
        &[
            &format!("{name}:5:"),
            "column `swt_nm`",
            "`n/a` is not a number",
        ],
    );
}
