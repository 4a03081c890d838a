//! Parallel runs of independent simulations.
//!
//! rayon's `par_iter` splits a list into halves and steals halves of halves: with a few
//! dozen runs of unequal cost, the last run to start may be a long one that leaves the
//! other core idle (in a sweep whose first axis is the ground model, one thread starts on
//! all the expensive runs). [`longest_first`] hands runs out one at a time from a queue
//! sorted by an estimated cost, largest first, so the runs still going at the end are the
//! cheapest. Results depend only on their item, so they are the same on any thread count.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::error::InputError;
use crate::model::Model;
use crate::spec::scene::GroundKind;

/// The most worker threads any command starts (`--threads`).
pub const MAX_THREADS: usize = 256;

/// A pool of `threads` workers (all cores when `None`), bounded by [`MAX_THREADS`].
pub fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool, InputError> {
    let bad = |message: String| InputError::Cli {
        flag: "--threads".into(),
        message,
    };
    let n = match threads {
        None => 0,
        Some(n) if (1..=MAX_THREADS).contains(&n) => n,
        Some(n) => return Err(bad(format!("{n} threads asked for; allowed 1 to {MAX_THREADS}"))),
    };
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .map_err(|e| bad(format!("cannot start {n} threads: {e}")))
}

/// Runs `f` on every item on the current rayon pool, largest `cost` first, each worker
/// taking the next item as it finishes one; returns the results in the items' order.
pub fn longest_first<T, R>(items: &[T], cost: impl Fn(&T) -> f64 + Sync, f: impl Fn(&T) -> R + Sync) -> Vec<R>
where
    T: Sync,
    R: Send,
{
    use rayon::prelude::*;
    let costs: Vec<f64> = items.par_iter().map(&cost).collect();
    let mut order: Vec<usize> = (0..items.len()).collect();
    // Ties keep the items' order (a NaN estimate sorts as the largest).
    order.sort_by(|&a, &b| costs[b].total_cmp(&costs[a]).then(a.cmp(&b)));
    let next = AtomicUsize::new(0);
    let slots: Vec<Mutex<Option<R>>> = items.iter().map(|_| Mutex::new(None)).collect();
    let workers = rayon::current_num_threads().clamp(1, items.len().max(1));
    rayon::scope(|s| {
        for _ in 0..workers {
            s.spawn(|_| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&i) = order.get(k) else { break };
                    let r = f(&items[i]);
                    *slots[i].lock().unwrap_or_else(|p| p.into_inner()) = Some(r);
                }
            });
        }
    });
    slots
        .into_iter()
        .map(|m| {
            m.into_inner()
                .unwrap_or_else(|p| p.into_inner())
                .expect("every item was run (a panic in a run propagates out of the scope)")
        })
        .collect()
}

/// Relative cost of simulating a model: its steps times a per-step weight measured with
/// `cargo bench --bench sim -- steady_turn` (the rapier step and the rest about 1, a
/// 20 x 4 patch about 0.5 more, the lumped model's quadrature about 0.35, a corridor's
/// contact monitor about 0.6). Only the order of the estimates matters.
pub fn cost_estimate(model: &Model) -> f64 {
    let elements = (model.ground.n_l * model.ground.n_b) as f64 / 80.0;
    let ground = match model.ground.kind {
        GroundKind::Patch => 0.5 * elements,
        GroundKind::Lumped => 0.35 * elements,
    };
    let corridor = if model.corridor.is_some() { 0.6 } else { 0.0 };
    model.sim.steps as f64 * (1.0 + ground + corridor)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_come_back_in_item_order_whatever_the_cost_order() {
        let items: Vec<u64> = (0..37).collect();
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        // Cost unrelated to position: every 7th item is expensive.
        let out = pool.install(|| longest_first(&items, |&i| ((i * 7) % 11) as f64, |&i| i * i));
        assert_eq!(out, items.iter().map(|i| i * i).collect::<Vec<_>>());
        let empty: Vec<u64> = Vec::new();
        assert!(longest_first(&empty, |_| 0.0, |&i| i).is_empty());
    }

    #[test]
    fn the_most_expensive_items_start_first() {
        // One worker: the order of execution is exactly the cost order.
        let items: Vec<usize> = vec![3, 9, 1, 9, 5];
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let started = Mutex::new(Vec::new());
        pool.install(|| {
            longest_first(&items, |&c| c as f64, |&c| started.lock().unwrap().push(c));
        });
        assert_eq!(started.into_inner().unwrap(), vec![9, 9, 5, 3, 1]);
    }
}
