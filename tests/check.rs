//! `epas-tuner check`, the CI gate, run as a pipeline runs it: exit 3 on an out-of-target
//! preset and on a regression against a baseline (a preset or a saved report), 0 when it
//! passes, 2 on bad input; the JUnit file read back by an independent XML parser.

#[path = "common/bin.rs"]
mod bin;

use std::fs;
use std::path::Path;
use std::process::Output;

use bin::{TempDir, assert_bad_input, assert_exit, assert_ok, epas, text};
use epas_tuner::setup::load::{default_setup, save_setup_atomic};

/// Exit 3, the verdict on stdout, nothing on stderr.
fn assert_gate_failed(out: &Output, what: &str) -> String {
    assert_exit(out, 3, what);
    let stdout = text(&out.stdout);
    assert!(stdout.contains("check FAILED"), "{what}: {stdout}");
    stdout
}

/// The counts of a JUnit file, read with quick-xml: per suite (name, tests, failures) as its
/// attributes say, and the `<testcase>` and `<failure>` elements actually in it.
fn junit_counts(path: &Path) -> Vec<(String, usize, usize, usize, usize)> {
    use quick_xml::events::Event;
    let xml = fs::read_to_string(path).expect("the JUnit file");
    let mut reader = quick_xml::Reader::from_str(&xml);
    let mut suites = Vec::new();
    let attr = |e: &quick_xml::events::BytesStart<'_>, name: &str| -> String {
        e.attributes()
            .map(|a| a.expect("a well-formed attribute"))
            .find(|a| a.key.as_ref() == name.as_bytes())
            .map(|a| {
                a.normalized_value(quick_xml::XmlVersion::Explicit1_0)
                    .expect("an escaped value")
                    .into_owned()
            })
            .unwrap_or_default()
    };
    loop {
        match reader.read_event().expect("well-formed XML") {
            Event::Start(e) if e.name().as_ref() == b"testsuite" => {
                suites.push((
                    attr(&e, "name"),
                    attr(&e, "tests").parse().expect("tests count"),
                    attr(&e, "failures").parse().expect("failures count"),
                    0,
                    0,
                ));
            }
            Event::Start(e) | Event::Empty(e) if e.name().as_ref() == b"testcase" => {
                suites.last_mut().expect("inside a suite").3 += 1;
            }
            Event::Start(e) | Event::Empty(e) if e.name().as_ref() == b"failure" => {
                suites.last_mut().expect("inside a suite").4 += 1;
            }
            Event::Eof => break,
            _ => {}
        }
    }
    suites
}

fn check(args: &[&str]) -> Output {
    let mut all = vec!["check"];
    all.extend_from_slice(args);
    epas(&all)
}

/// The default car with the gate on metrics it meets: the seed's three tuned metrics (T1, T9,
/// T10, weight 1) are outside their targets on the untuned default car (issue 9), so this
/// preset weights T2 and R3 instead, both inside their targets, and T1/T9/T10 not.
fn passing_preset(dir: &TempDir) -> std::path::PathBuf {
    let mut setup = default_setup().unwrap();
    for (id, weight) in [
        ("T1", 0.0),
        ("T9", 0.0),
        ("T10", 0.0),
        ("T2", 1.0),
        ("R3", 1.0),
    ] {
        setup.targets.get_mut(id).unwrap().weight = weight;
    }
    let path = dir.path("passing.json");
    save_setup_atomic(&setup, &path).unwrap();
    path
}

#[test]
fn the_default_car_fails_the_gate_on_its_three_tuned_metrics_and_junit_says_so() {
    let dir = TempDir::new("check", "default");
    let junit = dir.path("check.xml");
    let out = check(&["--junit", junit.to_str().unwrap()]);
    let stdout = assert_gate_failed(&out, "default car");
    for id in ["FAIL T1 ", "FAIL T9 ", "FAIL T10 "] {
        assert!(stdout.contains(id), "{id}: {stdout}");
    }
    assert!(
        stdout.contains("3 of 32 metrics fail (3 weighted in the cost), 0 of 46 cases fail"),
        "{stdout}"
    );
    let suites = junit_counts(&junit);
    assert_eq!(
        suites,
        [
            ("metrics".to_owned(), 32, 3, 32, 3),
            ("cases".to_owned(), 46, 0, 46, 0)
        ]
    );
}

#[test]
fn the_three_step_tuned_preset_fails_the_gate_on_friction_feel_alone() {
    // presets/sedan_tuned.json is `optimise` on the default preset (tests/optimise.rs checks it
    // is the study's tuned setup, bit for bit). Issue 22 asks `check` to pass on it: blocked,
    // T9 and T10 are within and T1 stays at 1.059 N·m above 0.8–1.0 (README, "Studies").
    let out = check(&["--preset", "presets/sedan_tuned.json"]);
    let stdout = assert_gate_failed(&out, "tuned car");
    assert!(stdout.contains("FAIL T1 "), "{stdout}");
    for id in ["FAIL T9 ", "FAIL T10 "] {
        assert!(!stdout.contains(id), "{id}: {stdout}");
    }
    assert!(
        stdout.contains("1 of 32 metrics fail (3 weighted in the cost), 0 of 46 cases fail"),
        "{stdout}"
    );
}

#[test]
fn a_preset_inside_its_weighted_targets_passes_and_a_regression_against_a_baseline_fails() {
    let dir = TempDir::new("check", "baseline");
    let passing = passing_preset(&dir);
    let junit = dir.path("pass.xml");
    let out = check(&[
        "--preset",
        passing.to_str().unwrap(),
        "--junit",
        junit.to_str().unwrap(),
    ]);
    let stdout = assert_ok(&out, "passing preset");
    assert!(
        stdout.contains("check passed: 0 of 32 metrics fail"),
        "{stdout}"
    );
    assert_eq!(
        junit_counts(&junit),
        [
            ("metrics".to_owned(), 32, 0, 32, 0),
            ("cases".to_owned(), 46, 0, 46, 0)
        ]
    );

    // Against itself, saved as an `evaluate --json` report: no metric moves.
    let report = dir.path("baseline-report.json");
    let saved = epas(&[
        "evaluate",
        "--preset",
        passing.to_str().unwrap(),
        "--json",
        "--out",
        report.to_str().unwrap(),
    ]);
    assert_ok(&saved, "evaluate --out");
    let out = check(&[
        "--preset",
        passing.to_str().unwrap(),
        "--baseline",
        report.to_str().unwrap(),
    ]);
    assert_ok(&out, "against its own report");

    // Twice the active damping moves the loop: a regression against either form of baseline,
    // while every weighted metric is still inside its target.
    let mut changed = epas_tuner::setup::load::load_setup(&passing).unwrap();
    changed.ecu.active_damping.gain *= 2.0;
    let changed_path = dir.path("changed.json");
    save_setup_atomic(&changed, &changed_path).unwrap();
    let junit = dir.path("regression.xml");
    for baseline in [&report, &passing] {
        let out = check(&[
            "--preset",
            changed_path.to_str().unwrap(),
            "--baseline",
            baseline.to_str().unwrap(),
            "--junit",
            junit.to_str().unwrap(),
        ]);
        let stdout = assert_gate_failed(&out, "regression");
        assert!(stdout.contains("from the baseline's"), "{stdout}");
        assert!(stdout.contains("0 of 46 cases fail"), "{stdout}");
        let suites = junit_counts(&junit);
        let failed = suites[0].2;
        assert!(failed >= 1, "{suites:?}");
        assert_eq!(suites[0].4, failed, "{suites:?}");
    }
    // A wide tolerance lets the same change through.
    let out = check(&[
        "--preset",
        changed_path.to_str().unwrap(),
        "--baseline",
        report.to_str().unwrap(),
        "--tolerance-pct",
        "100",
    ]);
    assert_ok(&out, "within a 100 % tolerance");
}

#[test]
fn bad_check_input_is_exit_2_naming_the_option_or_file() {
    let dir = TempDir::new("check", "bad");
    assert_bad_input(
        &check(&["--tolerance-pct", "-1"]),
        "negative tolerance",
        &["--tolerance-pct", "-1"],
    );
    let missing = dir.path("missing.json");
    assert_bad_input(
        &check(&["--baseline", missing.to_str().unwrap()]),
        "missing baseline",
        &["missing.json", "cannot read the baseline"],
    );
    let not_json = dir.path("baseline.txt");
    fs::write(&not_json, "T1 = 1.0\n").unwrap();
    assert_bad_input(
        &check(&["--baseline", not_json.to_str().unwrap()]),
        "not JSON",
        &["baseline.txt", "not JSON"],
    );
    let bad_value = dir.path("bad-value.json");
    fs::write(
        &bad_value,
        r#"{"metrics": [{"id": "T1", "value": "high"}]}"#,
    )
    .unwrap();
    assert_bad_input(
        &check(&["--baseline", bad_value.to_str().unwrap()]),
        "a value that is not a number",
        &["bad-value.json", "metrics[0].value", "\"high\""],
    );
}

#[test]
fn the_report_is_one_self_contained_page_with_six_drawn_plots() {
    let dir = TempDir::new("check", "report");
    let report = dir.path("report");
    let out = check(&["--report", report.to_str().unwrap(), "--quiet"]);
    assert_gate_failed(&out, "default car with a report");
    let page = fs::read_to_string(report.join("index.html")).expect("index.html");
    assert!(page.starts_with("<!DOCTYPE html>"));
    // Self-contained: no scripts, no external files.
    for outside in ["<script", "src=", "href=", "http://www.w3.org/1999"] {
        assert!(
            !page.contains(outside),
            "the page refers outside: {outside}"
        );
    }
    let svgs: Vec<&str> = page.split("<svg ").skip(1).collect();
    assert_eq!(svgs.len(), 6, "hysteresis, bars, three responses, SWD");
    for (i, svg) in svgs.iter().enumerate() {
        assert!(!svg.contains("no data"), "plot {i} has no data");
        // Every plot draws something: a path with at least 20 points, or the bars' 29 dots.
        let drawn = svg
            .split("<path d=\"")
            .skip(1)
            .map(|p| p.split('"').next().unwrap_or("").matches('L').count())
            .max()
            .unwrap_or(0)
            .max(svg.matches("<circle").count());
        assert!(drawn >= 20, "plot {i} draws only {drawn} points");
    }
    // The verdict and the three failing seed metrics are in the page.
    assert!(page.contains("FAILED"));
    for id in ["<td>T1</td>", "<td>T9</td>", "<td>T10</td>"] {
        assert!(page.contains(id), "{id}");
    }
}
