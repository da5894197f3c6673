//! `simulate`: the CSV it writes (the required columns at 1 kHz) and the manoeuvres it runs
//! (a case of the plan, a weave, a hold and a ramp) doing what their options ask.

use std::fs;

use crate::bin::assert_ok;
use crate::{TempDir, oc_100_csv, simulate};

/// The columns every CSV must have (docs/architecture.md §3).
const REQUIRED_COLUMNS: [&str; 10] = [
    "t_s",
    "swa_deg",
    "swt_nm",
    "ay_g",
    "yaw_rate_dps",
    "speed_kph",
    "roll_deg",
    "sideslip_deg",
    "rack_pos_mm",
    "assist_torque_nm",
];

/// A CSV as columns by header name.
struct Csv {
    header: Vec<String>,
    columns: Vec<Vec<f64>>,
}

impl Csv {
    fn parse(text: &str) -> Self {
        let mut lines = text.lines();
        let header: Vec<String> = lines
            .next()
            .expect("a header row")
            .split(',')
            .map(|s| s.trim().to_string())
            .collect();
        let mut columns = vec![Vec::new(); header.len()];
        for (n, line) in lines.enumerate() {
            let cells: Vec<&str> = line.split(',').collect();
            assert_eq!(cells.len(), header.len(), "row {} length", n + 2);
            for (k, c) in cells.iter().enumerate() {
                let v: f64 = c
                    .trim()
                    .parse()
                    .unwrap_or_else(|_| panic!("line {}: {c}", n + 2));
                assert!(v.is_finite(), "line {}: {c}", n + 2);
                columns[k].push(v);
            }
        }
        Csv { header, columns }
    }

    fn col(&self, name: &str) -> &[f64] {
        let k = self
            .header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.header));
        &self.columns[k]
    }

    fn assert_required_columns_at_1_khz(&self) {
        for c in REQUIRED_COLUMNS {
            assert!(
                self.header.iter().any(|h| h == c),
                "missing {c}: {:?}",
                self.header
            );
        }
        let t = self.col("t_s");
        assert!(t.len() > 1000, "{} samples", t.len());
        assert_eq!(t[0], 0.0);
        for w in t.windows(2) {
            assert!(
                (w[1] - w[0] - 0.001).abs() < 1e-9,
                "step {} -> {}",
                w[0],
                w[1]
            );
        }
    }
}

/// `simulate ARGS --csv DIR/NAME`, which must succeed (`what` names it) and write the
/// required columns at 1 kHz.
fn simulated_csv(dir: &TempDir, name: &str, args: &[&str], what: &str) -> Csv {
    let (out, file) = simulate(dir, name, args);
    assert_ok(&out, what);
    let csv = Csv::parse(&fs::read_to_string(&file).unwrap());
    csv.assert_required_columns_at_1_khz();
    csv
}

#[test]
fn simulate_a_case_writes_the_required_columns_at_1_khz() {
    let csv = Csv::parse(oc_100_csv());
    csv.assert_required_columns_at_1_khz();
    // Settle, 6 weave cycles at 0.2 Hz: more than 30 s.
    assert!(csv.col("t_s").len() > 30_000, "{}", csv.col("t_s").len());
    let speed = csv.col("speed_kph");
    assert!(
        speed.iter().all(|v| (v - 100.0).abs() < 1.0),
        "held at 100 km/h"
    );
    // The weave is sized for 0.2 g.
    let peak = csv.col("ay_g").iter().fold(0.0f64, |m, a| m.max(a.abs()));
    assert!((peak - 0.2).abs() < 0.2 * 0.15, "peak ay {peak}");
}

/// Index and value of the first sample whose magnitude exceeds `eps`.
fn first_move(x: &[f64], eps: f64) -> (usize, f64) {
    x.iter()
        .copied()
        .enumerate()
        .find(|(_, v)| v.abs() > eps)
        .expect("the signal moves")
}

#[test]
fn simulate_weave_with_a_negative_amplitude_steers_right_first() {
    let dir = TempDir::new("cli", "weave");
    let csv = simulated_csv(
        &dir,
        "weave.csv",
        &[
            "--manoeuvre",
            "weave",
            "--speed-kph",
            "100",
            "--amplitude-deg",
            "-10",
        ],
        "simulate weave",
    );
    let swa = csv.col("swa_deg");
    let (i_swa, first_swa) = first_move(swa, 1e-6);
    assert!(
        first_swa < 0.0,
        "first SWA move {first_swa} at sample {i_swa}"
    );
    let (i_yaw, first_yaw) = first_move(csv.col("yaw_rate_dps"), 1e-6);
    assert!(
        first_yaw < 0.0,
        "first yaw-rate move {first_yaw} at sample {i_yaw}"
    );
    assert!(i_yaw >= i_swa, "the car yaws only after the wheel moves");
    let (lo, hi) = swa
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), v| (l.min(*v), h.max(*v)));
    assert!(
        (lo + 10.0).abs() < 0.05 && (hi - 10.0).abs() < 0.05,
        "SWA {lo}..{hi}"
    );
    let speed = csv.col("speed_kph");
    assert!(speed.iter().all(|v| (v - 100.0).abs() < 1.0));
}

#[test]
fn simulate_hold_and_ramp_reach_the_requested_angle() {
    let dir = TempDir::new("cli", "hold-ramp");
    let csv = simulated_csv(
        &dir,
        "hold.csv",
        &[
            "--manoeuvre",
            "hold",
            "--speed-kph",
            "80",
            "--amplitude-deg",
            "20",
            "--duration-s",
            "4",
        ],
        "simulate hold",
    );
    let t = csv.col("t_s");
    assert!(
        (t[t.len() - 1] - 4.0).abs() < 0.01,
        "hold lasts 4 s: {}",
        t[t.len() - 1]
    );
    let swa = csv.col("swa_deg");
    assert!(
        (swa[swa.len() - 1] - 20.0).abs() < 1e-6,
        "{}",
        swa[swa.len() - 1]
    );
    assert!(csv.col("ay_g")[t.len() - 1] > 0.05, "a left turn");
    assert!(csv.col("yaw_rate_dps")[t.len() - 1] > 0.0, "a left turn");

    let csv = simulated_csv(
        &dir,
        "ramp.csv",
        &[
            "--manoeuvre",
            "ramp",
            "--speed-kph",
            "100",
            "--amplitude-deg",
            "30",
            "--rate-dps",
            "15",
        ],
        "simulate ramp",
    );
    let swa = csv.col("swa_deg");
    assert!(
        swa.windows(2).all(|w| w[1] >= w[0] - 1e-9),
        "a ramp never steers back"
    );
    assert!(
        (swa[swa.len() - 1] - 30.0).abs() < 1e-6,
        "{}",
        swa[swa.len() - 1]
    );
    // 15 deg/s: 10 % to 90 % of 30 deg takes 1.6 s.
    let t = csv.col("t_s");
    let at = |deg: f64| t[swa.iter().position(|v| *v >= deg).unwrap()];
    assert!(
        (at(27.0) - at(3.0) - 1.6).abs() < 0.01,
        "{} .. {}",
        at(3.0),
        at(27.0)
    );
    let ay = csv.col("ay_g");
    assert!(ay[ay.len() - 1] > 0.1, "ay {}", ay[ay.len() - 1]);
}
