//! The parallel runs of a plan: [`queue_map`], the shared queue the workers take cases from,
//! and [`Settles`], the straight-ahead start the cases at one speed share.

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use super::RunSpecs;
use super::cases::CaseInfo;
use crate::setup::{CaseGroup, TestPlan};
use crate::sim::engine::{Model, SettledStart, SpeedMode, settle, settle_steps};

/// Maps `f` over `items` on the pool's workers, each taking the next item from one shared queue
/// in the items' order, and returns the results in that order whatever worker ran them. With
/// the items longest first this is the longest-processing-time schedule. A plain `par_iter`
/// is not: it splits the slice into contiguous pieces up front, so one worker ran all eight
/// ramps while the other waited, and one got the sweeps while the other ran the short SWDs
/// and then idled at the end (75 ms of 650 on the default plan).
pub fn queue_map<T: Sync, R: Send>(items: &[T], f: &(dyn Fn(&T) -> R + Sync)) -> Vec<R> {
    let next = AtomicUsize::new(0);
    let workers = rayon::current_num_threads().clamp(1, items.len().max(1));
    let mut done: Vec<(usize, R)> = (0..workers)
        .into_par_iter()
        .with_max_len(1)
        .flat_map_iter(|_| {
            let mut mine = Vec::new();
            loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(item) = items.get(i) else { break };
                mine.push((i, f(item)));
            }
            mine
        })
        .collect();
    done.sort_by_key(|(i, _)| *i);
    done.into_iter().map(|(_, r)| r).collect()
}

/// The shared settles of a plan's runs: per speed, the longest straight-ahead start that every
/// wanted case at that speed begins with (its `settle_s`, and for a sine with dwell the steps
/// before it coasts). A speed whose settle fails has none; its cases then run from rest and
/// report the failure themselves.
pub(super) struct Settles<'m>(Vec<SettledStart<'m>>);

impl<'m> Settles<'m> {
    pub(super) fn new(
        model: &'m Model,
        plan: &TestPlan,
        cases: &[CaseInfo],
        wanted: &[bool],
        specs: &RunSpecs<'_>,
    ) -> Self {
        let h = model.options().step_s;
        let mut per_speed: Vec<(f64, usize)> = Vec::new();
        for c in cases.iter().filter(|c| wanted[c.group_index]) {
            let steps = match &plan.groups[c.group_index] {
                CaseGroup::RampSteer(s) => settle_steps(h, s.settle_s, None),
                CaseGroup::FrequencySweep(s) => settle_steps(h, s.settle_s, None),
                CaseGroup::Weave(s) => settle_steps(h, s.settle_s, None),
                CaseGroup::SineWithDwell(s) => settle_steps(h, s.settle_s, Some(s.settle_s)),
            };
            match per_speed
                .iter_mut()
                .find(|(v, _)| v.to_bits() == c.speed_kph.to_bits())
            {
                Some((_, n)) => *n = (*n).min(steps),
                None => per_speed.push((c.speed_kph, steps)),
            }
        }
        Self(
            per_speed
                .par_iter()
                .filter(|(_, steps)| *steps > 0)
                .filter_map(|&(speed, steps)| {
                    settle(model, &specs.at(speed, SpeedMode::Hold), steps).ok()
                })
                .collect(),
        )
    }

    /// The settle at `speed_kph`, if there is one.
    pub(super) fn at(&self, speed_kph: f64) -> Option<&SettledStart<'m>> {
        self.0
            .iter()
            .find(|s| s.speed_kph().to_bits() == speed_kph.to_bits())
    }
}
