//! Start states taken from demonstrations (`demo_starts`).
//!
//! GAIL matches the agent's state-action occupancy to the expert's, which assumes both start
//! from the same distribution. K demonstrations show only K draws of the task's randomized
//! body (Pusher's object, Striker's and Thrower's goal), so a discriminator can tell an agent
//! episode from an expert one by where the goal was put, which the agent cannot change, and
//! then stops rewarding the behaviour itself. A [`StartPool`] starts a fraction of the
//! episodes from those K draws, so the agent's and the expert's start distributions agree
//! there; the rest keep the task's own random starts.

use super::{Task, TaskModel, ACT_DIM};
use crate::EnvError;
use rand::Rng;

/// Where, in world xy, `task` draws its randomized body at reset: the reset's draw ranges
/// ([`super::reset::draw_ranges`]) about `base` ([`super::TaskModel::start_base`]), with a
/// millimetre of slack for float32 observations: ([x lo, x hi], [y lo, y hi]).
fn region(task: Task, base: [f64; 2]) -> ([f64; 2], [f64; 2]) {
    const SLACK: f64 = 1e-3;
    let (x, y) = super::reset::draw_ranges(task);
    let widen = |r: [f64; 2], b: f64| [b + r[0] - SLACK, b + r[1] + SLACK];
    (widen(x, base[0]), widen(y, base[1]))
}

impl Task {
    /// The world xy of the body this task randomizes at reset, read from an observation:
    /// the object (Pusher) or the goal (Striker, Thrower). `obs`: [23].
    pub fn start_xy(self, obs: &[f32]) -> [f64; 2] {
        // Observation layout: 7 angles, 7 velocities, hand xyz, object xyz, goal xyz.
        let body = match self {
            Task::Pusher => 1,
            Task::Striker | Task::Thrower => 2,
        };
        let at = 2 * ACT_DIM + 3 * body;
        [obs[at] as f64, obs[at + 1] as f64]
    }
}

/// The start draws of some demonstrations, and the fraction of episodes that use them.
#[derive(Debug, Clone, PartialEq)]
pub struct StartPool {
    xy: Vec<[f64; 2]>,
    fraction: f64,
}

impl StartPool {
    /// A pool of `tm`'s task's start draws read from the first observation of each
    /// demonstration (`firsts`), used by `fraction` (0..=1) of the episodes. Refuses an
    /// empty set, a non-finite or out-of-range fraction, and a draw outside the task's reset
    /// region (demonstrations of another model or task).
    pub fn from_first_observations<'a>(
        tm: &TaskModel,
        firsts: impl IntoIterator<Item = &'a [f32]>,
        fraction: f64,
    ) -> Result<StartPool, EnvError> {
        StartPool::with_region(tm.task, tm.start_base(), firsts, fraction)
    }

    /// [`Self::from_first_observations`] with the task and its [`TaskModel::start_base`]
    /// given directly.
    fn with_region<'a>(
        task: Task,
        base: [f64; 2],
        firsts: impl IntoIterator<Item = &'a [f32]>,
        fraction: f64,
    ) -> Result<StartPool, EnvError> {
        if !(0.0..=1.0).contains(&fraction) {
            return Err(EnvError::BadConfig(format!("demo_starts must be a fraction in 0..=1, got {fraction}")));
        }
        let (rx, ry) = region(task, base);
        let mut xy = Vec::new();
        for (i, obs) in firsts.into_iter().enumerate() {
            if obs.len() < 2 * ACT_DIM + 9 {
                return Err(EnvError::BadConfig(format!("demonstration {i}: first observation has {} values", obs.len())));
            }
            let p = task.start_xy(obs);
            let inside = |v: f64, r: [f64; 2]| v.is_finite() && (r[0]..=r[1]).contains(&v);
            if !inside(p[0], rx) || !inside(p[1], ry) {
                return Err(EnvError::BadConfig(format!(
                    "demonstration {i} starts with its {} at ({:.3}, {:.3}), outside {task}'s reset region x {rx:.3?}, y {ry:.3?}",
                    if task == Task::Pusher { "object" } else { "goal" },
                    p[0],
                    p[1]
                )));
            }
            xy.push(p);
        }
        if xy.is_empty() {
            return Err(EnvError::BadConfig("demo_starts needs at least one demonstration".into()));
        }
        Ok(StartPool { xy, fraction })
    }

    /// The draws in the pool.
    pub fn draws(&self) -> &[[f64; 2]] {
        &self.xy
    }

    /// For one reset: one of the pool's draws, uniformly, with probability `fraction`;
    /// `None` for a fresh random start.
    pub fn pick(&self, rng: &mut impl Rng) -> Option<[f64; 2]> {
        if rng.random::<f64>() < self.fraction {
            Some(self.xy[rng.random_range(0..self.xy.len())])
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// The shipped models' [`TaskModel::start_base`] (checked against the real models in
    /// `actor/tests/tasks.rs`).
    fn base(task: Task) -> [f64; 2] {
        match task {
            Task::Pusher => [0.45, -0.05],
            Task::Striker => [0.0, 0.0],
            Task::Thrower => [0.575, 0.5],
        }
    }

    fn obs_with(task: Task, xy: [f32; 2]) -> Vec<f32> {
        let mut o = vec![0.0f32; 23];
        let at = if task == Task::Pusher { 17 } else { 20 };
        o[at] = xy[0];
        o[at + 1] = xy[1];
        o
    }

    #[test]
    fn pool_picks_its_draws_at_its_fraction() {
        let obs = [obs_with(Task::Thrower, [0.3, 0.25]), obs_with(Task::Thrower, [0.8, 0.7])];
        let pool = StartPool::with_region(Task::Thrower, base(Task::Thrower), obs.iter().map(|o| o.as_slice()), 0.25).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let picks: Vec<_> = (0..4000).map(|_| pool.pick(&mut rng)).collect();
        let used = picks.iter().flatten().count() as f64 / 4000.0;
        assert!((used - 0.25).abs() < 0.03, "{used}");
        for p in picks.iter().flatten() {
            assert!(pool.draws().contains(p), "{p:?}");
        }
        assert!(picks.iter().flatten().any(|p| p[0] < 0.5) && picks.iter().flatten().any(|p| p[0] > 0.5));
    }

    #[test]
    fn bad_pools_are_refused_with_the_reason() {
        let ok = obs_with(Task::Striker, [0.4, 0.5]);
        let err = |fraction: f64, obs: &[Vec<f32>]| {
            StartPool::with_region(Task::Striker, base(Task::Striker), obs.iter().map(|o| o.as_slice()), fraction)
                .unwrap_err()
                .to_string()
        };
        assert!(err(1.5, std::slice::from_ref(&ok)).contains("0..=1"));
        assert!(err(f64::NAN, std::slice::from_ref(&ok)).contains("0..=1"));
        assert!(err(0.5, &[]).contains("at least one"));
        assert!(err(0.5, &[obs_with(Task::Striker, [0.4, f32::NAN])]).contains("outside striker's reset region"));
        assert!(err(0.5, &[obs_with(Task::Striker, [2.0, 0.5])]).contains("goal at (2.000, 0.500)"));
        assert!(err(0.5, &[vec![0.0; 5]]).contains("5 values"));
    }
}
