//! [`SuccessEpisodes`]: the agent's own episodes that achieved the task, cut out of its rollout
//! fragments, so the discriminator can count them as expert behaviour (`disc.success_share`).
//!
//! An actor's environments run on from one fragment to the next, so an episode can start in
//! one fragment and end in a later one. Open episodes are kept per (sender, environment) and
//! closed at the step whose `terminated || truncated` flag is set; a closed episode in which
//! any step had a task reward above 0 is handed back whole (every (obs, action) row, in order).
//!
//! Fragments of one sender are taken in the order they arrive. A fragment lost in between
//! would splice the two halves of different episodes into one; both halves are still the
//! agent's own rows of the same policy, so that costs only a slightly mislabelled episode. The
//! state is bounded: an episode longer than [`MAX_EPISODE_ROWS`] is dropped unjudged, and
//! when the open rows of all streams pass [`MAX_OPEN_ROWS`] every open episode is dropped.

use std::collections::HashMap;
use trgail_proto::RolloutFragment;

/// Longest episode judged: an open episode that grows past this is dropped (every task here
/// ends after 100 steps).
pub const MAX_EPISODE_ROWS: usize = 1000;

/// Most (obs, action) rows held in open episodes over all senders and environments.
pub const MAX_OPEN_ROWS: usize = 1 << 21;

/// One environment's episode so far.
#[derive(Debug, Default, Clone)]
struct Open {
    obs: Vec<f32>,
    act: Vec<f32>,
    rows: usize,
    achieved: bool,
    /// Grew past [`MAX_EPISODE_ROWS`]: its remaining rows are skipped until it ends.
    overlong: bool,
}

/// One sender's environments.
#[derive(Debug, Default)]
struct Stream {
    n_envs: u32,
    obs_dim: u32,
    act_dim: u32,
    envs: Vec<Open>,
}

/// A finished episode that achieved the task: its rows, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct SuccessEpisode {
    /// `rows × obs_dim` observations.
    pub obs: Vec<f32>,
    /// `rows × act_dim` actions, as the agent sampled them.
    pub act: Vec<f32>,
    /// Steps in the episode (as far as this service saw it).
    pub rows: usize,
}

/// Assembles episodes from fragments and keeps the successful ones (see the module docs).
#[derive(Debug, Default)]
pub struct SuccessEpisodes {
    streams: HashMap<String, Stream>,
    open_rows: usize,
    /// Episodes closed so far.
    pub finished: u64,
    /// Of those, episodes that achieved the task.
    pub achieved: u64,
}

impl SuccessEpisodes {
    /// Feeds one fragment (its shapes already checked) and returns the episodes it closed that
    /// achieved the task. A sender whose fragment dimensions change starts afresh.
    pub fn feed(&mut self, f: &RolloutFragment) -> Vec<SuccessEpisode> {
        let (n_envs, steps) = (f.n_envs as usize, f.steps as usize);
        let stream = self.streams.entry(f.header.sender.clone()).or_default();
        if (stream.n_envs, stream.obs_dim, stream.act_dim) != (f.n_envs, f.obs_dim, f.act_dim) {
            self.open_rows -= stream.envs.iter().map(|o| o.rows).sum::<usize>();
            *stream = Stream {
                n_envs: f.n_envs,
                obs_dim: f.obs_dim,
                act_dim: f.act_dim,
                envs: vec![Open::default(); n_envs],
            };
        }
        let mut done = Vec::new();
        for t in 0..steps {
            for (e, open) in stream.envs.iter_mut().enumerate() {
                let (Some(i), Some(obs), Some(act)) = (f.flat_index(t, e), f.obs_at(t, e), f.action_at(t, e)) else {
                    continue;
                };
                if open.rows >= MAX_EPISODE_ROWS && !open.overlong {
                    self.open_rows -= open.rows;
                    *open = Open { overlong: true, ..Open::default() };
                }
                if !open.overlong {
                    open.obs.extend_from_slice(obs);
                    open.act.extend_from_slice(act);
                    open.rows += 1;
                    self.open_rows += 1;
                    open.achieved |= f.task_reward.get(i).is_some_and(|&r| r > 0.0);
                }
                if f.is_done(i) {
                    let closed = std::mem::take(open);
                    self.open_rows -= closed.rows;
                    if closed.overlong {
                        continue;
                    }
                    self.finished += 1;
                    if closed.achieved {
                        self.achieved += 1;
                        done.push(SuccessEpisode { obs: closed.obs, act: closed.act, rows: closed.rows });
                    }
                }
            }
        }
        if self.open_rows > MAX_OPEN_ROWS {
            tracing::warn!(
                rows = self.open_rows,
                "more than {MAX_OPEN_ROWS} rows in open episodes: dropping them all"
            );
            self.streams.clear();
            self.open_rows = 0;
        }
        done
    }

    /// Rows held in open episodes.
    pub fn open_rows(&self) -> usize {
        self.open_rows
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use trgail_proto::Header;

    /// A fragment of `steps × n_envs` rows from `sender`: obs row value = `start + t` (so rows
    /// can be traced), an episode end every `episode` steps counted from `start`, and a task
    /// reward at the steps listed in `hits` (as (t, e)).
    fn fragment(sender: &str, n_envs: u32, steps: u32, start: usize, episode: usize, hits: &[(usize, usize)]) -> RolloutFragment {
        let n = (n_envs * steps) as usize;
        let mut task_reward = vec![0.0; n];
        for &(t, e) in hits {
            task_reward[t * n_envs as usize + e] = 1.0;
        }
        let truncated = (0..n).map(|i| (start + i / n_envs as usize + 1).is_multiple_of(episode)).collect();
        RolloutFragment {
            header: Header::new("r", sender, 0),
            policy_version: 0,
            n_envs,
            steps,
            obs_dim: 1,
            act_dim: 1,
            obs: (0..n).map(|i| (start + i / n_envs as usize) as f32).collect(),
            action: vec![0.5; n],
            logp: vec![0.0; n],
            task_reward,
            dense_reward: vec![0.0; n],
            terminated: vec![false; n],
            truncated,
            final_obs_index: vec![],
            final_obs: vec![],
            next_obs: vec![0.0; n_envs as usize],
        }
    }

    #[test]
    fn an_episode_across_two_fragments_is_kept_whole_when_it_hit() {
        let mut s = SuccessEpisodes::default();
        // Episodes of 4 steps over fragments of 6: steps 0-3 | 4-5 + 6-7 | 8-11.
        assert!(s.feed(&fragment("a", 2, 6, 0, 4, &[])).is_empty());
        assert_eq!(s.open_rows(), 4);
        // env 1 hits at global step 7 (t = 1 of the second fragment): its episode 4-7 counts.
        let got = s.feed(&fragment("a", 2, 6, 6, 4, &[(1, 1)]));
        assert_eq!(got.len(), 1);
        assert_eq!(got[0].rows, 4);
        assert_eq!(got[0].obs, vec![4.0, 5.0, 6.0, 7.0]);
        assert_eq!((s.finished, s.achieved), (6, 1));
        assert_eq!(s.open_rows(), 0);
    }

    #[test]
    fn senders_are_kept_apart_and_a_shape_change_starts_afresh() {
        let mut s = SuccessEpisodes::default();
        s.feed(&fragment("a", 1, 2, 0, 4, &[(0, 0)]));
        // Another sender's end of episode does not close a's.
        assert!(s.feed(&fragment("b", 1, 4, 0, 4, &[])).is_empty());
        assert_eq!(s.open_rows(), 2);
        // a comes back with two environments: its hit half-episode is dropped, not spliced.
        assert!(s.feed(&fragment("a", 2, 2, 2, 4, &[])).is_empty());
        assert_eq!((s.finished, s.achieved), (3, 0));
    }

    #[test]
    fn an_overlong_episode_is_dropped_unjudged() {
        let mut s = SuccessEpisodes::default();
        let long = MAX_EPISODE_ROWS + 5;
        let got = s.feed(&fragment("a", 1, long as u32, 0, long, &[(0, 0)]));
        assert!(got.is_empty());
        assert_eq!((s.finished, s.open_rows()), (0, 0));
        // The next episode is judged again.
        let got = s.feed(&fragment("a", 1, 3, 0, 3, &[(2, 0)]));
        assert_eq!(got.len(), 1);
    }
}
