//! Measured data through the real binary (issue 11 items 2 and 3): `measure --mdf` on the
//! fixtures made by asammdf (an independent writer, `tools/make_mdf_fixture.py`) equals
//! `measure --csv` on the same numbers; a logger's names, units and two sample rates come back
//! through a channel mapping; `simulate --mf4` reads back exactly; `correlate` of a simulated
//! "measurement" against its own case is zero for every metric; bad files and mappings are
//! exit 2 with the file, channel or option named.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

fn data(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/measured")
        .join(name)
        .display()
        .to_string()
}

fn epas(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_epas-tuner"))
        .args(args)
        .output()
        .expect("the binary starts")
}

fn json_of(out: &Output, what: &str) -> Value {
    assert_eq!(
        out.status.code(),
        Some(0),
        "{what}: stderr {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{what}: not JSON: {e}"))
}

fn bad_input(out: &Output, what: &str, fragments: &[&str]) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{what}: {stderr}");
    assert!(!stderr.contains("panicked"), "{what}: {stderr}");
    for f in fragments {
        assert!(stderr.contains(f), "{what}: no {f:?} in {stderr}");
    }
}

/// `metrics[]` of a `measure --json` as (id, value).
fn metric_values(v: &Value) -> Vec<(String, Option<f64>)> {
    v["metrics"]
        .as_array()
        .expect("metrics")
        .iter()
        .map(|m| (m["id"].as_str().unwrap().to_owned(), m["value"].as_f64()))
        .collect()
}

/// The fixture's run: OC-100-ay3, a 0.2 Hz weave at 100 km/h.
const WEAVE: [&str; 7] = [
    "--manoeuvre",
    "weave",
    "--freq-hz",
    "0.2",
    "--speed-kph",
    "100",
    "--json",
];

fn weave_args<'a>(input: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec!["measure"];
    args.extend_from_slice(input);
    args.extend(WEAVE);
    args
}

#[test]
fn measure_on_the_mdf_fixture_equals_measure_on_the_csv_of_the_same_numbers() {
    let csv = data("oc100.csv");
    let mdf = data("oc100_same.mf4");
    let from_csv = json_of(&epas(&weave_args(&["--csv", &csv])), "csv");
    let from_mdf = json_of(
        &epas(&weave_args(&[
            "--mdf",
            &mdf,
            "--channel",
            "swa_deg=SteerWhlAg",
            "--channel",
            "swt_nm=SteerWhlTq",
            "--channel",
            "ay_g=AccY",
            "--channel",
            "yaw_rate_dps=YawRate",
            "--channel",
            "speed_kph=VehSpd",
        ])),
        "mdf",
    );
    let (a, b) = (metric_values(&from_csv), metric_values(&from_mdf));
    assert_eq!(a.len(), 14, "{a:?}");
    assert!(
        a.iter().all(|(_, v)| v.is_some()),
        "every weave metric: {a:?}"
    );
    assert_eq!(a, b, "bit for bit");
    assert_eq!(from_mdf["format"], "mdf4");
}

#[test]
fn a_logger_file_in_radians_at_two_rates_comes_back_through_the_mapping_file() {
    let csv = data("oc100.csv");
    let from_csv = metric_values(&json_of(&epas(&weave_args(&["--csv", &csv])), "csv"));
    let map = data("logger_map.json");
    let logger = data("oc100_logger.mf4");
    let from_logger = metric_values(&json_of(
        &epas(&weave_args(&["--mdf", &logger, "--channel-map", &map])),
        "logger",
    ));
    // The 50 Hz inertial channels are interpolated onto the 100 Hz grid: the metrics move by
    // that interpolation only (measured: at most 2.8e-4 relative, conditioned as measured data).
    for ((id, a), (_, b)) in from_csv.iter().zip(&from_logger) {
        let (a, b) = (a.unwrap(), b.unwrap_or(f64::NAN));
        assert!(((b - a) / a).abs() < 1e-3, "{id}: csv {a}, logger {b}");
    }
}

#[test]
fn missing_channels_refuse_only_the_metrics_that_need_them() {
    // Only angle and torque mapped: the file has no `speed_kph` under our name, so the weave
    // metrics that check the speed band are refused, naming the channel; nothing fails.
    let out = epas(&[
        "measure",
        "--mdf",
        &data("oc100_logger.mf4"),
        "--manoeuvre",
        "weave",
        "--channel",
        "swa_deg=SteerWhlAg*57.29577951308232",
        "--channel",
        "swt_nm=SteerWhlTq",
        "--json",
    ]);
    let v = json_of(&out, "partial");
    for m in v["metrics"].as_array().unwrap() {
        assert!(m["value"].is_null(), "{m}");
        assert!(
            m["refused"].as_str().unwrap().contains("`speed_kph`"),
            "{m}"
        );
    }
}

#[test]
fn bad_files_and_mappings_are_exit_2_naming_what_is_wrong() {
    let logger = data("oc100_logger.mf4");
    let csv = data("oc100.csv");
    // `measure --mdf FILE --manoeuvre weave EXTRA…`
    let weave = |file: &str, extra: &[&str]| {
        let mut args = vec!["measure", "--mdf", file, "--manoeuvre", "weave"];
        args.extend(extra);
        epas(&args)
    };
    bad_input(
        &weave(&logger, &[]),
        "unmapped",
        &[
            "oc100_logger.mf4",
            "no channel `swa_deg`",
            "SteerWhlAg, SteerWhlTq, VehSpd, AccY, YawRate",
        ],
    );
    bad_input(
        &weave(&logger, &["--channel", "swa_deg=SteerWhlAg*x"]),
        "bad scale",
        &["--channel", "swa_deg=SteerWhlAg*x", "scale"],
    );
    bad_input(
        &weave(&logger, &["--channel", "t_s=Time*0.001"]),
        "mapped MDF time",
        &["`t_s` cannot be mapped for an MDF4 file"],
    );
    bad_input(
        &weave(&csv, &[]),
        "a CSV as MDF",
        &["oc100.csv", "cannot read as MDF4"],
    );
    bad_input(
        &weave("/nonexistent/x.mf4", &[]),
        "no file",
        &["x.mf4", "no such file"],
    );
    bad_input(
        &epas(&["measure", "--manoeuvre", "weave"]),
        "no input",
        &["--csv", "--mdf"],
    );
}

struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("epas-measured-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }
    fn file(&self, name: &str) -> String {
        self.0.join(name).display().to_string()
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

#[test]
fn correlate_of_simulated_measurements_is_zero_for_every_metric() {
    let dir = TempDir::new("zero");
    let mut args = vec!["correlate".to_owned(), "--json".to_owned()];
    for case in ["OC-100-ay3", "RS-100-L", "FS-100-ay3", "SWD-L-05"] {
        let file = dir.file(&format!("{case}.mf4"));
        let out = epas(&["simulate", "--case", case, "--mf4", &file]);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        args.extend(["--measured".to_owned(), file]);
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let v = json_of(&epas(&args), "correlate");
    let runs = v["runs"].as_array().unwrap();
    let matched: Vec<&str> = runs.iter().map(|r| r["case"].as_str().unwrap()).collect();
    // Each run was recognised and matched to its own case (the SWD one among 11 amplitudes).
    assert_eq!(
        matched,
        ["OC-100-ay3", "RS-100-L", "FS-100-ay3", "SWD-L-05"]
    );
    let mut compared = 0;
    for run in runs {
        for m in run["metrics"].as_array().unwrap() {
            if m["simulated"].is_null() {
                continue;
            }
            assert_eq!(m["simulated"], m["measured"], "{}: {m}", run["case"]);
            assert_eq!(m["difference"].as_f64(), Some(0.0), "{m}");
            compared += 1;
        }
    }
    assert!(compared >= 25, "{compared} metrics compared");
    assert_eq!(v["rms_relative"].as_f64(), Some(0.0));
}

#[test]
fn correlate_recognises_a_decimated_logger_run_and_refuses_a_run_without_a_case() {
    let v = json_of(
        &epas(&["correlate", "--json", "--measured", &data("oc100.csv")]),
        "fixture",
    );
    assert_eq!(v["runs"][0]["case"], "OC-100-ay3");
    // The fixture is the same car at 100 Hz: the metrics agree within the decimation.
    let rms = v["rms_relative"].as_f64().unwrap();
    assert!(rms < 0.02, "RMS {rms}");

    let dir = TempDir::new("nocase");
    let file = dir.file("w70.mf4");
    let out = epas(&[
        "simulate",
        "--manoeuvre",
        "weave",
        "--speed-kph",
        "70",
        "--amplitude-deg",
        "20",
        "--mf4",
        &file,
    ]);
    assert_eq!(out.status.code(), Some(0));
    bad_input(
        &epas(&["correlate", "--measured", &file]),
        "70 km/h",
        &[
            "w70.mf4",
            "no plan case matches a weave at 70.0 km/h",
            "OC-060-ay3",
        ],
    );
    bad_input(
        &epas(&["correlate", "--measured", &format!("{file}=NOPE")]),
        "unknown case",
        &["unknown case `NOPE`", "RS-080-L"],
    );
    // Named explicitly, the run is compared with that case even at another speed.
    let v = json_of(
        &epas(&[
            "correlate",
            "--json",
            "--measured",
            &format!("{file}=OC-080-ay3"),
        ]),
        "named",
    );
    assert_eq!(v["runs"][0]["case"], "OC-080-ay3");
}

#[path = "common/rng.rs"]
mod rng;
use rng::Rng;

#[test]
fn mutated_mdf_files_are_read_or_refused_never_a_panic() {
    let original = std::fs::read(data("oc100_logger.mf4")).unwrap();
    let dir = TempDir::new("mutated");
    let path = dir.0.join("m.mf4");
    use epas_tuner::measured::mapping::ChannelMap;
    let map_path = data("logger_map.json");
    let specs =
        ChannelMap::parse_file_text(&std::fs::read_to_string(&map_path).unwrap(), &map_path)
            .unwrap();
    let map = ChannelMap::new(specs).unwrap();
    assert!(epas_tuner::measured::read_mdf(Path::new(&data("oc100_logger.mf4")), &map).is_ok());
    let mut rng = Rng(0x5EED_0011);
    let (mut read, mut refused) = (0, 0);
    for k in 0..400 {
        let mut bytes = original.clone();
        match k % 4 {
            // A few random bytes anywhere (links, lengths, counts, data).
            0 | 1 => {
                for _ in 0..1 + rng.below(8) {
                    let i = rng.below(bytes.len());
                    bytes[i] = rng.next() as u8;
                }
            }
            // Truncated.
            2 => bytes.truncate(rng.below(bytes.len())),
            // An 8-byte field in the first 4 KiB (the block headers and links) set to extremes.
            _ => {
                let i = rng.below(4096.min(bytes.len() - 8)) & !7;
                let v = [0u64, u64::MAX, 1 << 40, rng.next()][rng.below(4)];
                bytes[i..i + 8].copy_from_slice(&v.to_le_bytes());
            }
        }
        std::fs::write(&path, &bytes).unwrap();
        let result = std::panic::catch_unwind(|| epas_tuner::measured::read_mdf(&path, &map));
        match result {
            Ok(Ok(_)) => read += 1,
            Ok(Err(e)) => {
                assert!(e.to_string().contains("m.mf4"), "{e}");
                refused += 1
            }
            Err(_) => panic!("mutation {k} panicked the MDF4 reader"),
        }
    }
    // Regression: a record count far beyond the file (found by hand after the random runs
    // passed) made the reader allocate 8 TB and abort, or overflow and panic.
    let cg = original
        .windows(4)
        .position(|w| w == b"##CG")
        .expect("a CG block");
    for count in [1u64 << 40, 1 << 62, u64::MAX] {
        let mut bytes = original.clone();
        bytes[cg + 80..cg + 88].copy_from_slice(&count.to_le_bytes());
        std::fs::write(&path, &bytes).unwrap();
        let e = epas_tuner::measured::read_mdf(&path, &map)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("claims") && e.contains("corrupt"),
            "{count}: {e}"
        );
        refused += 1;
    }
    println!("mutated MDF4: {read} read, {refused} refused, 0 panics");
    assert!(read > 0 && refused > 0, "{read} read, {refused} refused");
}
