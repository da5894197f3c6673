//! Tests of the plan runner: the shared queue's order, the FMVSS series for an "A".

use std::sync::atomic::Ordering;

use super::{queue_map, swd_multipliers};
use crate::setup::{Direction, SwdSeries, SwdSpec};

fn full_series() -> SwdSpec {
    SwdSpec {
        id: "SWD".into(),
        speed_kph: 80.0,
        freq_hz: 0.7,
        dwell_s: 0.5,
        first_direction: Direction::Left,
        series: SwdSeries::Fmvss126Full,
        multipliers: Vec::new(),
        stop_at_deg: 270.0,
        reference_from: "RS-080".into(),
        settle_s: 2.0,
        after_s: 2.3,
    }
}

/// The second worker must take item 1 while the first is still on item 0: a contiguous split
/// of the slice (what `par_iter` does) would give it item n/2 instead, and item 0 waits for
/// item 1 in vain here. The results come back in item order.
#[test]
fn queue_map_hands_out_items_in_order_and_returns_them_in_order() {
    use std::sync::Mutex;
    use std::time::{Duration, Instant};
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("a pool");
    let started = Mutex::new(Vec::new());
    let items: Vec<usize> = (0..12).collect();
    let item_1_ran_beside_item_0 = std::sync::atomic::AtomicBool::new(false);
    let out = pool.install(|| {
        queue_map(&items, &|&i: &usize| {
            started.lock().expect("not poisoned").push(i);
            if i == 0 {
                let deadline = Instant::now() + Duration::from_secs(10);
                while Instant::now() < deadline {
                    if started.lock().expect("not poisoned").contains(&1) {
                        item_1_ran_beside_item_0.store(true, Ordering::Relaxed);
                        break;
                    }
                    std::thread::sleep(Duration::from_millis(1));
                }
            }
            i * 10
        })
    });
    assert!(item_1_ran_beside_item_0.load(Ordering::Relaxed));
    assert_eq!(out, (0..12).map(|i| i * 10).collect::<Vec<_>>());
    let mut seen = started.into_inner().expect("not poisoned");
    seen.sort_unstable();
    assert_eq!(seen, items, "every item exactly once");
    assert!(queue_map(&[] as &[usize], &|&i: &usize| i).is_empty());
}

#[test]
fn the_full_fmvss_series_steps_by_half_an_a_to_the_final_angle() {
    // A = 27°: 6.5·A = 175.5° < 270°, so the series ends at 270° = 10·A after 1.5…9.5·A.
    let m = swd_multipliers(&full_series(), 27.0).expect("a car's A");
    let expected: Vec<f64> = (0..17)
        .map(|k| 1.5 + 0.5 * k as f64)
        .chain([10.0])
        .collect();
    assert_eq!(m, expected);
    // A = 25°: 10.5·A = 262.5° is the last step below 270° = 10.8·A.
    let m = swd_multipliers(&full_series(), 25.0).expect("a car's A");
    assert_eq!(m.len(), 20);
    assert_eq!(m[18], 10.5);
    assert!((m[19] - 10.8).abs() < 1e-12);
}

#[test]
fn an_a_no_car_has_is_refused_instead_of_looping() {
    for a in [0.0, -5.0, f64::NAN, f64::INFINITY] {
        let e = swd_multipliers(&full_series(), a).expect_err("refused");
        assert!(e.contains("expected a positive angle"), "{a}: {e}");
    }
    // 1e-9° would need 1.35e11 runs: refused by the count, not run.
    let e = swd_multipliers(&full_series(), 1e-9).expect_err("refused");
    assert!(e.contains("at most 200"), "{e}");
}
