//! The documented bounds of every user-supplied number that has a physical or practical limit:
//! one table, used by preset validation, the CLI and the engine, so a value is refused before
//! anything is allocated or run on it (README "Input limits").

/// Vehicle speed [km/h]: no passenger-car test runs faster.
pub const MAX_SPEED_KPH: f64 = 250.0;
/// Steering-wheel angle or amplitude [deg]: two turns, beyond any rack's lock.
pub const MAX_SWA_DEG: f64 = 720.0;
/// Steering rate [deg/s]: faster than any steering robot (≈ 1500 °/s).
pub const MAX_SWA_RATE_DPS: f64 = 2000.0;
/// Lowest steering rate of a ramp [deg/s]: slower never reaches a test angle within
/// [`MAX_RUN_S`].
pub const MIN_SWA_RATE_DPS: f64 = 0.1;
/// Drive frequencies of weaves, sweeps and SWD [Hz]: below 0.01 Hz one cycle outlasts a run;
/// above 20 Hz the 1 kHz ECU resolves a cycle with fewer than 50 samples and no driver steers.
pub const MIN_FREQ_HZ: f64 = 0.01;
/// See [`MIN_FREQ_HZ`].
pub const MAX_FREQ_HZ: f64 = 20.0;
/// Simulated length of one run [s], and of any duration field in a preset.
pub const MAX_RUN_S: f64 = 600.0;
/// Smallest plant step [s]: 100 steps per 1 ms ECU tick.
pub const MIN_STEP_S: f64 = 1e-5;
/// Counts (cycles, steps, points) [-].
pub const MAX_COUNT: usize = 1_000_000;
/// Lateral acceleration targets and stops [g]: no road tyre reaches more.
pub const MAX_AY_G: f64 = 1.5;
/// Most SWD runs one series may expand to (and most multipliers a seed series may list). The
/// FMVSS 126 series of a real car is 9–20 runs (A ≈ 15–40°); more means an "A" no car has, and
/// the expansion must not run away on it.
pub const MAX_SWD_RUNS: usize = 200;
/// Memory one recorded trace may take [bytes]: checked before it is allocated.
pub const MAX_TRACE_BYTES: u64 = 2 << 30;

/// `lo ≤ v ≤ hi` (or `lo < v ≤ hi` when `lo_open`) for a finite `v`.
pub fn in_range(v: f64, lo: f64, lo_open: bool, hi: f64) -> bool {
    let above_lo = if lo_open { v > lo } else { v >= lo };
    v.is_finite() && above_lo && v <= hi
}

/// How a range reads in an error message: `0 < value ≤ 250 km/h`.
pub fn range_text(lo: f64, lo_open: bool, hi: f64, unit: &str) -> String {
    let op = if lo_open { "<" } else { "≤" };
    format!("{lo} {op} value ≤ {hi} {unit}")
}

/// `lo ≤ v ≤ hi` for a finite `v` (a NaN is never within).
pub fn within(v: f64, lo: f64, hi: f64) -> bool {
    in_range(v, lo, false, hi)
}

/// The upper bound of a parameter field (`ecu.bst.curves[3].a` matches `ecu.bst.curves[].a`):
/// `(largest magnitude, unit)`, or `None` for a field without one. The bounds are the
/// parameter table's ([`param_table`](super::param_table)).
pub fn param_max(path: &str) -> Option<(f64, &'static str)> {
    super::param_table::param(path).and_then(|p| p.max.map(|hi| (hi, p.unit)))
}
