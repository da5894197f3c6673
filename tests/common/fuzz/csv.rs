//! The CSV mutations behind the csv target and `measure` in the cli target: measured-looking
//! runs (simulated ones of the default car and synthetic shapes), then mutated as numbers,
//! header and text.

use epas_tuner::manoeuvre::inputs::Weave;
use epas_tuner::metrics::swd_profile::SWD_FREQ_HZ;
use epas_tuner::sim::ch;
use epas_tuner::sim::engine::{Model, RunSpec, SteerInput, simulate};

use super::preset::mutate_text;
use super::rng::Rng;

#[derive(Debug, Clone, Copy)]
enum Shape {
    Weave,
    Ramp,
    Sweep,
    Swd,
    Noise,
    Constant,
}

/// Column names and rows of a run.
type Table = (Vec<String>, Vec<Vec<f64>>);

/// Real runs of the default car (simulated once per process): an on-centre weave like
/// OC-100-ay3 (100 Hz), a sine with dwell (200 Hz), a frequency sweep like FS-100-ay3 and a
/// ramp like RS-100 (100 Hz), so that every extraction gets data it accepts (the A8 checks
/// refuse synthetic sweeps and ramps whose speed is not held) and the mutations start from
/// there, not only from the synthetic shapes.
fn simulated_bases() -> &'static [Table] {
    use epas_tuner::manoeuvre::inputs::{Ramp, SineWithDwell, Sweep};
    use epas_tuner::setup::load::default_setup;
    static BASES: std::sync::OnceLock<Vec<Table>> = std::sync::OnceLock::new();
    BASES.get_or_init(|| {
        let setup = default_setup().expect("the default preset loads");
        let model = Model::new(&setup, None).expect("the default car builds");
        let mut inputs: Vec<Box<dyn SteerInput>> = vec![
            Box::new(Weave {
                amplitude_deg: 15.0,
                freq_hz: 0.2,
                cycles: 6,
                fade_in_cycles: 1,
                settle_s: 3.0,
            }),
            Box::new(SineWithDwell {
                amplitude_deg: 40.0,
                sign: 1.0,
                freq_hz: SWD_FREQ_HZ,
                dwell_s: 0.5,
                // The FMVSS zeroing range needs 1 s before the steer starts.
                settle_s: 1.5,
                after_s: 3.0,
            }),
            // Shorter than FS-100-ay3's 90 s to keep the set-up quick; same band and ay level.
            Box::new(
                Sweep {
                    amplitude_deg: 12.0,
                    start_hz: 0.2,
                    end_hz: 4.0,
                    sweep_s: 30.0,
                    taper_s: 2.0,
                    settle_s: 3.0,
                    rest_s: 3.0,
                }
                .input(),
            ),
            // RS-100: 13.5 °/s from a 3 s straight to 0.55 g, held 1 s.
            Box::new(Ramp::new(1.0, 13.5, 3.0, 0.55, 180.0, 1.0)),
        ];
        inputs
            .iter_mut()
            // The SWD block needs at least 200 Hz.
            .zip([(100.0, 0.01), (80.0, 0.005), (100.0, 0.01), (100.0, 0.01)])
            .filter_map(|(input, (speed, interval))| {
                let mut spec = RunSpec::at_speed(speed);
                spec.record_interval_s = Some(interval);
                let trace = simulate(&model, &spec, input.as_mut()).ok()?;
                let names = trace.channels().iter().map(|c| c.name.clone()).collect();
                let rows = (0..trace.len())
                    .map(|i| trace.channels().iter().map(|c| c.data[i]).collect())
                    .collect();
                Some((names, rows))
            })
            .collect()
    })
}

/// A measured-looking run of one manoeuvre, then mutated as text.
pub fn mutated_csv(rng: &mut Rng) -> String {
    mutated_csv_hinted(rng).0
}

/// [`mutated_csv`] and, for a real simulated run, the manoeuvre it is (0 weave, 1 ramp, 2 sweep, 3 SWD), so
/// that the extraction is mostly the one that fits.
pub(super) fn mutated_csv_hinted(rng: &mut Rng) -> (String, Option<usize>) {
    let mut hint = None;
    let run = Synthetic {
        shape: *rng.pick(&[
            Shape::Weave,
            Shape::Ramp,
            Shape::Sweep,
            Shape::Swd,
            Shape::Noise,
            Shape::Constant,
        ]),
        rows: *rng.pick(&[0_usize, 1, 2, 9, 10, 11, 50, 400, 1000, 2000]),
        dt: *rng.pick(&[0.01, 0.01, 0.005, 0.001, 0.1, 1.0, 1e-9, 1e6]),
        t0: *rng.pick(&[0.0, 0.0, 3.0, -5.0, 1e9]),
        freq: *rng.pick(&[0.2, 0.5, 1.0, 2.0]),
        amp: *rng.pick(&[5.0, 20.0, 90.0, 700.0, 1e300]),
        speed: *rng.pick(&[100.0, 80.0, 0.0, 300.0]),
    };
    let mut names: Vec<String> = ch::REQUIRED.iter().map(|s| s.to_string()).collect();
    if rng.chance(0.2) {
        names.push(ch::RIM_TORQUE_NM.to_owned());
    }
    let mut data: Vec<Vec<f64>> = Vec::with_capacity(run.rows);
    let real = simulated_bases();
    let synthetic_rows = if !real.is_empty() && rng.chance(0.5) {
        let which = rng.below(real.len());
        let (n, d) = &real[which];
        // The extraction that fits: 0 weave, 3 SWD, 2 sweep, 1 ramp.
        hint = Some([0, 3, 2, 1][which]);
        names = n.clone();
        let keep = *rng.pick(&[d.len(), d.len(), d.len() / 2, 500, 10]);
        data.extend(d.iter().take(keep).cloned());
        0
    } else {
        run.rows
    };
    for i in 0..synthetic_rows {
        data.push(run.row(i, rng, names.len()));
    }
    mutate_rows(&mut data, rng, hint.is_some());
    let mut text = csv_text(&mut names, &data, rng);
    if rng.chance(0.1) {
        mutate_text(&mut text, rng);
    }
    if rng.chance(0.02) {
        text.clear();
    }
    (text, hint)
}

/// A synthetic run: a steering-wheel angle of one shape, and the channels of a linear car
/// with a friction-like torque that answer it.
struct Synthetic {
    shape: Shape,
    rows: usize,
    dt: f64,
    t0: f64,
    freq: f64,
    amp: f64,
    speed: f64,
}

impl Synthetic {
    /// Row `i`: the channels of `ch::REQUIRED` in order, and the rim torque when `columns`
    /// has room for it.
    fn row(&self, i: usize, rng: &mut Rng, columns: usize) -> Vec<f64> {
        let (amp, freq, dt) = (self.amp, self.freq, self.dt);
        let t = self.t0 + i as f64 * dt;
        let tau = i as f64 * dt;
        let (swa, rate) = match self.shape {
            Shape::Weave => {
                let w = 2.0 * std::f64::consts::PI * freq;
                (amp * (w * tau).sin(), amp * w * (w * tau).cos())
            }
            Shape::Ramp => {
                let s = (tau - 1.0).max(0.0);
                (amp.min(13.5 * s), if s > 0.0 { 13.5 } else { 0.0 })
            }
            Shape::Sweep => {
                let f = 0.2 + 3.8 * tau / (self.rows as f64 * dt).max(1e-9);
                let ph = 2.0 * std::f64::consts::PI * f * tau;
                (amp * ph.sin(), amp * ph.cos())
            }
            Shape::Swd => {
                let s = tau - 1.0;
                let w = 2.0 * std::f64::consts::PI * SWD_FREQ_HZ;
                let a = if s <= 0.0 {
                    0.0
                } else if s < 0.75 / SWD_FREQ_HZ {
                    amp * (w * s).sin()
                } else if s < 0.75 / SWD_FREQ_HZ + 0.5 {
                    -amp
                } else {
                    0.0
                };
                (a, 0.0)
            }
            Shape::Noise => (rng.range(-amp, amp), rng.range(-amp, amp)),
            Shape::Constant => (amp, 0.0),
        };
        let ay = 0.004 * swa;
        let swt = 0.1 * swa + 1.0 * (rate / 5.0).tanh() + 0.05 * rng.range(-1.0, 1.0);
        let mut row = vec![
            t,
            swa,
            swt,
            ay,
            0.3 * swa,
            self.speed,
            2.5 * ay,
            -0.5 * ay,
            0.15 * swa,
            3.0 * swt,
        ];
        if columns > row.len() {
            row.push(swt * 1.01);
        }
        row
    }
}

/// Structural mutations on the numbers: a repeated time, rows swapped or dropped, an extreme
/// value, the whole run reversed. A real run (`hinted`) is mostly left intact.
fn mutate_rows(data: &mut Vec<Vec<f64>>, rng: &mut Rng, hinted: bool) {
    let n = if hinted && rng.chance(0.6) {
        0
    } else {
        rng.below(3)
    };
    for _ in 0..n {
        if data.is_empty() {
            break;
        }
        let r = rng.below(data.len());
        match rng.below(5) {
            0 => {
                let row = data[r].clone();
                data.insert(r, row); // repeated time
            }
            1 => {
                let s = rng.below(data.len());
                data.swap(r, s);
            }
            2 => {
                data.remove(r);
            }
            3 => {
                let c = rng.below(data[r].len());
                data[r][c] = *rng.pick(&[1e300, -1e300, 0.0, -0.0, 5e-324, f64::MAX]);
            }
            _ => data.reverse(),
        }
    }
}

/// The run as CSV text, with header mutations (a column renamed, dropped or given twice), an
/// odd separator or line ending, and now and then a cell that is not a number.
fn csv_text(names: &mut [String], data: &[Vec<f64>], rng: &mut Rng) -> String {
    let mut drop_col = None;
    if rng.chance(0.15) {
        let c = rng.below(names.len());
        match rng.below(4) {
            0 => names[c] = names[c].to_uppercase(),
            1 => drop_col = Some(c),
            2 => names[c] = names[(c + 1) % names.len()].clone(),
            _ => names[c] = format!(" {} ", names[c]),
        }
    }
    let sep = if rng.chance(0.05) { ";" } else { "," };
    let eol = if rng.chance(0.2) { "\r\n" } else { "\n" };
    let keep = |k: usize| drop_col != Some(k);
    let mut text = String::new();
    let header: Vec<&str> = names
        .iter()
        .enumerate()
        .filter(|(k, _)| keep(*k))
        .map(|(_, s)| s.as_str())
        .collect();
    text.push_str(&header.join(sep));
    text.push_str(eol);
    let cell_bad = rng.chance(0.3);
    for row in data {
        let mut cells: Vec<String> = row
            .iter()
            .enumerate()
            .filter(|(k, _)| keep(*k))
            .map(|(_, v)| format!("{v:.9}"))
            .collect();
        if cell_bad && rng.chance(0.01) && !cells.is_empty() {
            let c = rng.below(cells.len());
            cells[c] = rng
                .pick(&[
                    "NaN", "nan", "inf", "-inf", "", " ", "1e400", "-0", "1e-400", "0x10", "1,5",
                    "+5", ".5", "5.", "1_000", "１", "\"1\"",
                ])
                .to_string();
        }
        text.push_str(&cells.join(sep));
        text.push_str(eol);
    }
    text
}
