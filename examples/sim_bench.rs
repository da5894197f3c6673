//! Benchmark of the simulation core (docs/architecture.md §5): the median cost of one 1 ms step of the
//! full plant + ECU, and of a 30 s on-centre weave at 100 km/h, on one thread.
//!
//! `cargo run --release --example sim_bench [-- --runs N]`

use std::time::Instant;

mod bench_util;
use bench_util::{count_arg, median};

use epas_tuner::manoeuvre::inputs::Weave;
use epas_tuner::setup::Setup;
use epas_tuner::sim::engine::{Model, RunSpec, simulate};

/// CPU time (user + system) this thread has used [s], from /proc (10 ms ticks), so time spent
/// waiting for a core on a shared machine is not counted. `None` off Linux.
fn thread_cpu_s() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
    // Fields after the parenthesised command name: state is field 3, utime 14, stime 15.
    let rest = text.rsplit_once(')')?.1;
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let utime: f64 = fields.get(11)?.parse().ok()?;
    let stime: f64 = fields.get(12)?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

fn main() -> anyhow::Result<()> {
    let runs = count_arg("--runs")?.unwrap_or(21);
    let setup: Setup = epas_tuner::setup::load::default_setup()?;
    let model = Model::new(&setup, None)?;
    let spec = RunSpec::at_speed(100.0);
    let mut times = Vec::with_capacity(runs);
    let cpu_start = thread_cpu_s();
    let mut samples = 0;
    for _ in 0..runs {
        // 6 cycles at 0.2 Hz = 30 s of weave (plus 0.5 s at rest), the nominal amplitude.
        let mut input = Weave {
            amplitude_deg: 13.6,
            freq_hz: 0.2,
            cycles: 6,
            fade_in_cycles: 1,
            settle_s: 0.0,
        };
        let start = Instant::now();
        let trace = simulate(&model, &spec, &mut input)?;
        times.push(start.elapsed().as_secs_f64());
        samples = trace.len();
    }
    let weave_s = median(times);
    let steps = samples as f64 * setup.options.record_interval_s / setup.options.step_s;
    println!(
        "30 s weave at 100 km/h: median {:.2} ms over {runs} runs ({} steps)",
        weave_s * 1e3,
        steps
    );
    println!(
        "one 1 ms step (plant + 4 tyres + steering + ECU, recording included): median {:.3} µs",
        weave_s / steps * 1e6
    );
    if let (Some(a), Some(b)) = (cpu_start, thread_cpu_s()) {
        let cpu_s = (b - a) / runs as f64;
        println!(
            "  mean CPU time of this thread (excludes waiting for a core): weave {:.2} ms, step {:.3} µs",
            cpu_s * 1e3,
            cpu_s / steps * 1e6
        );
    }
    Ok(())
}
