//! The sim target: short simulations of mutated presets that validate; a validated preset the
//! model refuses, or a successful run with a value that is not finite, is a finding.

use std::sync::mpsc;
use std::time::Instant;

use epas_tuner::evaluation::Cancel;
use epas_tuner::manoeuvre::inputs::{Hold, Weave};
use epas_tuner::sim::Trace;
use epas_tuner::sim::engine::{Model, RackLoad, RunSpec, SimError, SteerInput, simulate};

use super::guard::{guarded, variant};
use super::json_tree::J;
use super::preset::{check_preset, mutated_preset};
use super::rng::Rng;
use super::stats::{Config, Stats, Target};

pub(super) fn run_sim(base: &J, rng: &mut Rng, stats: &mut Stats, cfg: &Config, index: u64) {
    // Mutate until the preset validates (most mild mutations do), at most 50 tries.
    let mut found = None;
    for _ in 0..50 {
        let text = mutated_preset(base, rng, true);
        if let Some(setup) = check_preset(&text, stats, cfg, Target::Sim, index) {
            found = Some((text, setup));
            break;
        }
    }
    let Some((text, setup)) = found else {
        stats.class("no valid mutation in 50 tries");
        return;
    };
    let any_speed = rng.range(0.1, 250.0);
    let speed = *rng.pick(&[100.0, 100.0, 0.1, 30.0, 250.0, any_speed]);
    let any_amp = rng.range(-720.0, 720.0);
    let amp = *rng.pick(&[5.0, -20.0, 90.0, 720.0, -720.0, 0.0, any_amp]);
    let weave = rng.chance(0.3);
    let mut spec = RunSpec::at_speed(speed);
    spec.record_interval_s = Some(0.01);
    if rng.chance(0.1) {
        spec.assist = false;
    }
    if rng.chance(0.1) {
        spec.rack_load = RackLoad::Spring {
            stiffness_n_per_m: 1e5,
        };
    }
    let cancel = Cancel::default();
    spec.cancel = Some(cancel.clone());
    let mut input: Box<dyn SteerInput> = if weave {
        // The OC-100-ay3 weave shortened: 2 cycles at 2 Hz after a 0.3 s settle.
        Box::new(Weave {
            amplitude_deg: amp.clamp(-30.0, 30.0),
            freq_hz: 2.0,
            cycles: 2,
            fade_in_cycles: 1,
            settle_s: 0.3,
        })
    } else {
        Box::new(Hold::new(amp, rng.range(1.2, 2.0)))
    };
    // A watchdog cancels a run that takes too long (a legal but very small step, say).
    let (done, wait) = mpsc::channel::<()>();
    let limit = cfg.sim_limit;
    let watchdog = {
        let cancel = cancel.clone();
        std::thread::spawn(move || {
            if wait.recv_timeout(limit).is_err() {
                cancel.cancel();
            }
        })
    };
    stats.sims += 1;
    let started = Instant::now();
    let outcome = guarded(|| -> Result<Result<Trace, SimError>, String> {
        let model = Model::new(&setup, None).map_err(|e| {
            // "tyres.front: tyre `…`: PKY1 = 5 is invalid: …" → "Tyre PKY1".
            let text = e.to_string();
            let key = text
                .split("`: ")
                .nth(1)
                .and_then(|r| r.split(' ').next())
                .unwrap_or("");
            format!("{} {key}", variant(&e))
        })?;
        Ok(simulate(&model, &spec, input.as_mut()))
    });
    let _ = done.send(());
    let _ = watchdog.join();
    match outcome {
        // Validation promises a usable preset: one the model refuses is a bug.
        Ok(Err(model_error)) => stats.finding(
            cfg,
            Target::Sim,
            index,
            "validated-preset-without-model",
            &model_error,
            &text,
        ),
        Ok(Ok(Ok(trace))) => {
            let bad = trace
                .channels()
                .iter()
                .find(|c| c.data.iter().any(|v| !v.is_finite()));
            if let Some(c) = bad {
                stats.finding(
                    cfg,
                    Target::Sim,
                    index,
                    "non-finite-trace",
                    &format!("channel {} is not finite in a run that succeeded", c.name),
                    &text,
                );
            } else if trace.is_empty() {
                stats.finding(cfg, Target::Sim, index, "empty-trace", "no samples", &text);
            }
            stats.class("ran");
        }
        Ok(Ok(Err(SimError::Diverged { state, why, .. }))) => {
            stats.class(format!("diverged: {state} {why}"));
        }
        Ok(Ok(Err(SimError::Cancelled))) => stats.class(format!(
            "slow: cancelled after {:.0} s",
            started.elapsed().as_secs_f64()
        )),
        Ok(Ok(Err(e))) => stats.class(variant(&e)),
        Err(p) => stats.finding(cfg, Target::Sim, index, "panic", &p, &text),
    }
}
