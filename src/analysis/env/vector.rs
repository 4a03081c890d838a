//! Many environments stepped together, in parallel on a thread pool of its own: each
//! robot's step depends on its own state only, so the results are the same whatever the
//! thread count, and equal to the single environments' with the same seeds.
//!
//! Autoreset follows Gymnasium's next-step mode: the step after an episode ends resets
//! that environment (its action ignored) and returns the new episode's first
//! observation, with reward 0 and neither flag set.

use rayon::prelude::*;

use crate::analysis::env::{Env, EnvConfig, StepReport};
use crate::error::InputError;

/// The results of one vector step (or reset), environment by environment.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Batch {
    /// `n * obs_len` observations, environment by environment.
    pub obs: Vec<f32>,
    /// Rewards.
    pub reward: Vec<f64>,
    /// Episode ended (exit, wedged, fault).
    pub terminated: Vec<bool>,
    /// Time limit reached.
    pub truncated: Vec<bool>,
    /// Each environment's report.
    pub reports: Vec<StepReport>,
}

/// `n` environments with the same settings.
pub struct VecEnv {
    envs: Vec<Env>,
    needs_reset: Vec<bool>,
    pool: rayon::ThreadPool,
    obs_len: usize,
}

impl VecEnv {
    /// `n` environments of `cfg`, stepped on `threads` threads (0: one per core).
    pub fn new(cfg: EnvConfig, n: usize, threads: usize) -> Result<Self, InputError> {
        if !(1..=100_000).contains(&n) {
            return Err(InputError::Field {
                location: "environment settings".into(),
                field: "num_envs".into(),
                message: format!("{n}: allowed 1 to 100000"),
            });
        }
        let first = Env::new(cfg)?;
        let obs_len = first.obs_len();
        let mut envs = vec![first];
        for _ in 1..n {
            envs.push(Env::new(envs[0].config().clone())?);
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| InputError::Field {
                location: "environment settings".into(),
                field: "threads".into(),
                message: e.to_string(),
            })?;
        Ok(Self {
            envs,
            needs_reset: vec![false; n],
            pool,
            obs_len,
        })
    }

    /// Number of environments.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Whether there are none (never: at least one is made).
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// Length of one observation.
    pub fn obs_len(&self) -> usize {
        self.obs_len
    }

    /// The environments, for pictures.
    pub fn envs(&self) -> &[Env] {
        &self.envs
    }

    /// Resets every environment; with `seed`, environment `i` is seeded `seed + i`.
    pub fn reset(&mut self, seed: Option<u64>) -> Result<Batch, InputError> {
        let seeds: Vec<Option<u64>> = (0..self.envs.len())
            .map(|i| seed.map(|s| s.wrapping_add(i as u64)))
            .collect();
        self.reset_with(&seeds)
    }

    /// Resets environment `i` with `seeds[i]`.
    pub fn reset_each(&mut self, seeds: &[u64]) -> Result<Batch, InputError> {
        if seeds.len() != self.envs.len() {
            return Err(InputError::Field {
                location: "environment reset".into(),
                field: "seed".into(),
                message: format!("{} seeds for {} environments", seeds.len(), self.envs.len()),
            });
        }
        let seeds: Vec<Option<u64>> = seeds.iter().map(|&s| Some(s)).collect();
        self.reset_with(&seeds)
    }

    fn reset_with(&mut self, seeds: &[Option<u64>]) -> Result<Batch, InputError> {
        let out: Vec<_> = self.pool.install(|| {
            self.envs
                .par_iter_mut()
                .zip(seeds.par_iter())
                .map(|(e, s)| e.reset(*s))
                .collect()
        });
        self.needs_reset.iter_mut().for_each(|r| *r = false);
        let mut b = Batch::default();
        for r in out {
            let (obs, report) = r?;
            b.obs.extend_from_slice(&obs);
            b.reward.push(0.0);
            b.terminated.push(false);
            b.truncated.push(false);
            b.reports.push(report);
        }
        Ok(b)
    }

    /// Steps every environment with its action (`n * 3` values, environment by
    /// environment); those whose episode ended at the last step reset instead.
    pub fn step(&mut self, actions: &[f32]) -> Result<Batch, InputError> {
        if actions.len() != 3 * self.envs.len() {
            return Err(InputError::Field {
                location: "environment step".into(),
                field: "actions".into(),
                message: format!(
                    "{} values: expected {} (3 per environment)",
                    actions.len(),
                    3 * self.envs.len()
                ),
            });
        }
        let out: Vec<_> = self.pool.install(|| {
            self.envs
                .par_iter_mut()
                .zip(self.needs_reset.par_iter_mut())
                .zip(actions.par_chunks(3))
                .map(|((e, again), a)| {
                    if *again {
                        *again = false;
                        return e.reset(None).map(|(obs, report)| (obs, 0.0, false, false, report));
                    }
                    let s = e.step([a[0], a[1], a[2]])?;
                    *again = s.terminated || s.truncated;
                    Ok((s.obs, s.reward, s.terminated, s.truncated, s.report))
                })
                .collect()
        });
        let mut b = Batch::default();
        b.obs.reserve(self.obs_len * self.envs.len());
        for r in out {
            let (obs, reward, terminated, truncated, report) = r?;
            b.obs.extend_from_slice(&obs);
            b.reward.push(reward);
            b.terminated.push(terminated);
            b.truncated.push(truncated);
            b.reports.push(report);
        }
        Ok(b)
    }

    /// Ends every recording.
    pub fn close(&mut self) -> Result<(), InputError> {
        self.envs.iter_mut().try_for_each(Env::close)
    }
}
