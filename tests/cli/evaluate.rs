//! `evaluate` and `cases` as a script reads them: the JSON contract of docs/architecture.md §3
//! (keys, metric order, realism count, cases), the `--out` file, the default table and the
//! case list.

use std::collections::BTreeSet;

use serde_json::Value;

use crate::bin::{assert_ok, epas, text};
use crate::evaluate_json;
use crate::metric_ids::METRIC_IDS;

fn keys(v: &Value) -> BTreeSet<&str> {
    v.as_object()
        .unwrap_or_else(|| panic!("not an object: {v}"))
        .keys()
        .map(String::as_str)
        .collect()
}

fn set(names: &[&'static str]) -> BTreeSet<&'static str> {
    names.iter().copied().collect()
}

#[test]
fn evaluate_json_follows_the_contract() {
    let (stdout, _) = evaluate_json();
    // The whole of stdout is one JSON object.
    let v: Value = serde_json::from_str(stdout).expect("stdout is exactly one JSON value");
    assert_eq!(
        keys(&v),
        set(&["preset", "cost", "metrics", "cases", "realism", "timing"])
    );
    assert_eq!(v["preset"], "MidSedan-1800");
    let cost = v["cost"]
        .as_f64()
        .expect("cost is a number for the default car");
    assert!(cost.is_finite() && cost > 0.0, "{cost}");
    assert_eq!(keys(&v["timing"]), set(&["wall_ms"]));
    assert!(v["timing"]["wall_ms"].as_f64().is_some_and(|ms| ms > 0.0));

    let metrics = v["metrics"].as_array().expect("metrics is an array");
    let ids: Vec<&str> = metrics.iter().map(|m| m["id"].as_str().unwrap()).collect();
    assert_eq!(ids, METRIC_IDS);
    let metric_keys = set(&[
        "id", "name", "unit", "value", "censored", "refused", "target", "within",
    ]);
    for m in metrics {
        let id = m["id"].as_str().unwrap();
        // `details` (extra named figures) appears only where a metric has some.
        let mut present = keys(m);
        if present.remove("details") {
            assert!(
                m["details"].as_object().is_some_and(|d| !d.is_empty()),
                "{id}: {m}"
            );
        }
        assert_eq!(present, metric_keys, "{id}");
        // Only a bandwidth beyond the analysed band is censored, and then only "above".
        assert!(
            m["censored"].is_null() || (id == "R10" && m["censored"] == "above"),
            "{id}: {m}"
        );
        assert!(m["name"].as_str().is_some_and(|s| !s.is_empty()), "{id}");
        assert!(m["unit"].is_string(), "{id}");
        assert!(m["value"].is_number() || m["value"].is_null(), "{id}");
        assert!(m["refused"].is_string() || m["refused"].is_null(), "{id}");
        assert!(
            m["value"].is_null() != m["refused"].is_null(),
            "{id}: exactly one of value/refused: {m}"
        );
        assert!(m["within"].is_boolean() || m["within"].is_null(), "{id}");
        if m["target"].is_null() {
            assert!(m["within"].is_null(), "{id}");
        } else {
            assert_eq!(keys(&m["target"]), set(&["min", "max"]), "{id}");
            // A one-sided target has null on its open side, never both.
            let (lo, hi) = (&m["target"]["min"], &m["target"]["max"]);
            assert!(lo.is_number() || lo.is_null(), "{id}: {}", m["target"]);
            assert!(hi.is_number() || hi.is_null(), "{id}: {}", m["target"]);
            assert!(!(lo.is_null() && hi.is_null()), "{id}: {}", m["target"]);
            if let (Some(lo), Some(hi)) = (lo.as_f64(), hi.as_f64()) {
                assert!(lo < hi, "{id}: {}", m["target"]);
            }
        }
    }
    for id in ["T1", "T9", "T10"] {
        let m = &metrics[METRIC_IDS.iter().position(|x| *x == id).unwrap()];
        assert!(m["value"].is_number(), "{id}: {m}");
    }

    // The realism count over the 30 counted metrics (E2, E3 are informational).
    let r = &v["realism"];
    assert_eq!(
        keys(r),
        set(&["inside", "counted", "outside", "undecided", "refused"])
    );
    assert_eq!(r["counted"], 30);
    let outside = r["outside"].as_array().expect("outside is an array");
    for o in outside {
        assert_eq!(keys(o), set(&["id", "value", "unit", "min", "max"]), "{o}");
        let (v, lo, hi) = (o["value"].as_f64(), o["min"].as_f64(), o["max"].as_f64());
        assert!(v < lo || v > hi, "{o}");
    }
    let refused = r["refused"].as_array().expect("refused is an array");
    let undecided = r["undecided"].as_array().expect("undecided is an array");
    assert_eq!(
        r["inside"]
            .as_u64()
            .map(|n| n as usize + outside.len() + undecided.len() + refused.len()),
        Some(30)
    );

    let cases = v["cases"].as_array().expect("cases is an array");
    assert_eq!(cases.len(), 46);
    for c in cases {
        assert_eq!(
            keys(c),
            set(&["id", "manoeuvre", "speed_kph", "ok", "error", "smoothness"]),
            "{c}"
        );
        assert!(c["id"].is_string() && c["manoeuvre"].is_string(), "{c}");
        assert!(c["speed_kph"].as_f64().is_some_and(|s| s > 0.0), "{c}");
        assert_eq!(c["ok"], true, "{c}");
        assert!(c["error"].is_null(), "{c}");
    }
    let manoeuvres: BTreeSet<&str> = cases
        .iter()
        .map(|c| c["manoeuvre"].as_str().unwrap())
        .collect();
    assert_eq!(
        manoeuvres,
        set(&["ramp_steer", "frequency_sweep", "weave", "sine_with_dwell"])
    );
}

#[test]
fn evaluate_out_writes_the_same_json() {
    let (stdout, written) = evaluate_json();
    let printed: Value = serde_json::from_str(stdout).unwrap();
    let file: Value = serde_json::from_str(written).expect("the --out file is JSON");
    assert_eq!(printed, file);
}

#[test]
fn evaluate_prints_a_table_by_default() {
    let out = epas(&["evaluate"]);
    assert_ok(&out, "evaluate");
    let stdout = text(&out.stdout);
    for id in METRIC_IDS {
        assert!(
            stdout.lines().any(|l| l.starts_with(&format!("{id:<4} "))),
            "no row for {id}:\n{stdout}"
        );
    }
    assert!(stdout.contains("46 cases, 46 ok"), "{stdout}");
    assert!(stdout.contains("cost J = "), "{stdout}");
    assert!(
        stdout
            .lines()
            .any(|l| l.starts_with("realism: ") && l.contains("/30 inside")),
        "{stdout}"
    );
}

#[test]
fn cases_lists_the_46_cases() {
    let out = epas(&["cases"]);
    assert_ok(&out, "cases");
    let stdout = text(&out.stdout);
    let lines: Vec<&str> = stdout.lines().collect();
    assert!(lines[0].starts_with("id "), "{stdout}");
    assert_eq!(lines.last(), Some(&"46 cases"), "{stdout}");
    let ids: Vec<&str> = lines[1..lines.len() - 1]
        .iter()
        .map(|l| l.split_whitespace().next().unwrap())
        .collect();
    assert_eq!(ids.len(), 46, "{stdout}");
    assert_eq!(ids.iter().collect::<BTreeSet<_>>().len(), 46, "unique ids");
    assert_eq!(ids[0], "RS-080-L");
    assert_eq!(ids[45], "SWD-R-11");
    for id in [
        "RS-100-R",
        "FS-100-ay3",
        "OC-100-ay3",
        "OC-100-ay4",
        "SWD-L-01",
    ] {
        assert!(ids.contains(&id), "{id}");
    }
}
