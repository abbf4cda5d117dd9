//! Generalized advantage estimation over one fragment-shaped block of `steps × n_envs`
//! transitions, with truncation handled by bootstrapping.
//!
//! ```text
//! δ_t = r_t + γ (1 − terminated_t) V(s'_t) − V(s_t)
//! A_t = δ_t + γ λ (1 − done_t) A_{t+1},   A_T = 0,   returns_t = A_t + V(s_t)
//! ```
//!
//! `s'_t` is the observation step t led to: the episode's final observation when the step
//! ended it (terminated or truncated), else the next observation, and at the block's last step
//! the fragment's `next_obs`. So a truncated step (the 100-step limit) bootstraps with
//! V(final observation) and cuts the trace; a terminated one does not bootstrap at all; the
//! block end bootstraps with V(next_obs) and cuts the trace because no later data exists.

use crate::error::LearnerError;

/// One block of transitions. Arrays are [steps, n_envs] row-major: `(t, e)` at `t * n_envs + e`.
#[derive(Debug, Clone, Copy)]
pub struct Block<'a> {
    /// Steps per environment, T.
    pub steps: usize,
    /// Environments, E.
    pub n_envs: usize,
    /// rewards: [T, E], the (scaled) rewards r_t.
    pub rewards: &'a [f32],
    /// values: [T, E], V(s_t).
    pub values: &'a [f32],
    /// next_values: [T, E], V(s'_t) of the successor observation (see the module doc).
    pub next_values: &'a [f32],
    /// terminated: [T, E], the step ended its episode in a terminal state.
    pub terminated: &'a [bool],
    /// done: [T, E], `terminated || truncated`.
    pub done: &'a [bool],
}

/// Advantages and returns of a [`Block`], same layout.
#[derive(Debug, Clone, PartialEq)]
pub struct Advantages {
    /// advantages: [T, E], A_t.
    pub advantages: Vec<f32>,
    /// returns: [T, E], A_t + V(s_t): the value targets.
    pub returns: Vec<f32>,
}

/// GAE of `block` (see the module doc), in f64 internally. Fails with
/// [`LearnerError::Length`] when an array is not `steps * n_envs` long.
pub fn gae(block: &Block, gamma: f64, lambda: f64) -> Result<Advantages, LearnerError> {
    let (steps, n_envs) = (block.steps, block.n_envs);
    let n = steps * n_envs;
    for (what, len) in [
        ("rewards", block.rewards.len()),
        ("values", block.values.len()),
        ("next_values", block.next_values.len()),
        ("terminated", block.terminated.len()),
        ("done", block.done.len()),
    ] {
        if len != n {
            return Err(LearnerError::Length {
                what,
                got: len,
                expected: n,
            });
        }
    }
    let mut advantages = vec![0.0f32; n];
    let mut returns = vec![0.0f32; n];
    for e in 0..n_envs {
        let mut last_gae = 0.0f64;
        for t in (0..steps).rev() {
            let i = t * n_envs + e;
            let next_non_terminal = if block.terminated[i] { 0.0 } else { 1.0 };
            let next_non_done = if block.done[i] { 0.0 } else { 1.0 };
            let value = f64::from(block.values[i]);
            let delta = f64::from(block.rewards[i])
                + gamma * next_non_terminal * f64::from(block.next_values[i])
                - value;
            last_gae = delta + gamma * lambda * next_non_done * last_gae;
            advantages[i] = last_gae as f32;
            returns[i] = (last_gae + value) as f32;
        }
    }
    Ok(Advantages {
        advantages,
        returns,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    // One env, T = 3, γ = λ = 0.5 (so γλ = 0.25): rewards (1, 2, 3), V(s) (0.5, 1, 1.5).
    const R: [f32; 3] = [1.0, 2.0, 3.0];
    const V: [f32; 3] = [0.5, 1.0, 1.5];

    fn run(next: [f32; 3], terminated: [bool; 3], done: [bool; 3]) -> Advantages {
        let b = Block {
            steps: 3,
            n_envs: 1,
            rewards: &R,
            values: &V,
            next_values: &next,
            terminated: &terminated,
            done: &done,
        };
        gae(&b, 0.5, 0.5).unwrap()
    }

    fn close(a: &[f32], b: &[f64]) {
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert!((f64::from(*x) - y).abs() < 1e-6, "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn no_episode_end_bootstraps_from_next_obs() {
        // V(s') = (1, 1.5, 2): the next states' values, then V(next_obs) = 2.
        // δ2 = 3 + 0.5·2 − 1.5 = 2.5      A2 = 2.5
        // δ1 = 2 + 0.5·1.5 − 1 = 1.75     A1 = 1.75 + 0.25·2.5 = 2.375
        // δ0 = 1 + 0.5·1 − 0.5 = 1        A0 = 1 + 0.25·2.375 = 1.59375
        let a = run([1.0, 1.5, 2.0], [false; 3], [false; 3]);
        close(&a.advantages, &[1.59375, 2.375, 2.5]);
        close(&a.returns, &[2.09375, 3.375, 4.0]);
    }

    #[test]
    fn truncation_in_the_middle_bootstraps_and_cuts_the_trace() {
        // Step 1 truncates: V(s'_1) = V(final obs) = 4 (not V(s_2) = 1.5).
        // δ2 = 2.5                        A2 = 2.5
        // δ1 = 2 + 0.5·4 − 1 = 3          A1 = 3 + 0.25·0·2.5 = 3
        // δ0 = 1                          A0 = 1 + 0.25·3 = 1.75
        let a = run([1.0, 4.0, 2.0], [false; 3], [false, true, false]);
        close(&a.advantages, &[1.75, 3.0, 2.5]);
        close(&a.returns, &[2.25, 4.0, 4.0]);
    }

    #[test]
    fn termination_in_the_middle_does_not_bootstrap() {
        // δ1 = 2 + 0 − 1 = 1, A1 = 1; A0 = 1 + 0.25·1 = 1.25; A2 = 2.5 as before.
        let a = run([1.0, 4.0, 2.0], [false, true, false], [false, true, false]);
        close(&a.advantages, &[1.25, 1.0, 2.5]);
    }

    #[test]
    fn truncation_and_termination_at_the_block_end() {
        // Truncated at t = 2 with V(final obs) = 2: δ2 = 3 + 0.5·2 − 1.5 = 2.5, the same as a
        // block end without an episode end (the trace is cut either way).
        let a = run([1.0, 1.5, 2.0], [false; 3], [false, false, true]);
        close(&a.advantages, &[1.59375, 2.375, 2.5]);
        // Terminated at t = 2: δ2 = 3 − 1.5 = 1.5, A2 = 1.5,
        // A1 = 1.75 + 0.25·1.5 = 2.125, A0 = 1 + 0.25·2.125 = 1.53125.
        let a = run([1.0, 1.5, 2.0], [false, false, true], [false, false, true]);
        close(&a.advantages, &[1.53125, 2.125, 1.5]);
    }

    #[test]
    fn envs_are_independent_in_the_interleaved_layout() {
        // Env 0 = the no-end case, env 1 = the middle truncation, interleaved (t * 2 + e).
        let rewards = [1.0, 1.0, 2.0, 2.0, 3.0, 3.0];
        let values = [0.5, 0.5, 1.0, 1.0, 1.5, 1.5];
        let next = [1.0, 1.0, 1.5, 4.0, 2.0, 2.0];
        let terminated = [false; 6];
        let done = [false, false, false, true, false, false];
        let b = Block {
            steps: 3,
            n_envs: 2,
            rewards: &rewards,
            values: &values,
            next_values: &next,
            terminated: &terminated,
            done: &done,
        };
        let a = gae(&b, 0.5, 0.5).unwrap();
        close(&a.advantages, &[1.59375, 1.75, 2.375, 3.0, 2.5, 2.5]);
        let short = Block {
            values: &values[..5],
            ..b
        };
        assert!(matches!(
            gae(&short, 0.5, 0.5),
            Err(LearnerError::Length { what: "values", .. })
        ));
    }
}
