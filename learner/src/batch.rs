//! From rollout fragments to one flat training batch: shape checks, successor observations,
//! the batch's host arrays, and the helpers of the minibatch loop (shuffles, minibatch ranges,
//! explained variance).

use std::ops::Range;

use rand::seq::SliceRandom;
use rand::Rng;
use trgail_nets::gemm::copy_short;
use trgail_nets::{Adam, ObsNormalizer};
use trgail_proto::NetSpec;
use trgail_proto::{Message, RolloutFragment};

use crate::config::PpoConfig;
use crate::error::LearnerError;
use crate::gae::{gae, Block};
use crate::host_nets::HostNets;
use crate::reward_scale::RewardScaler;

/// Checks that every fragment is valid and of the spec's dimensions, and that `rewards` holds
/// one `[steps * n_envs]` vector of finite rewards per fragment. Returns the total number of
/// transitions.
pub fn check_fragments(
    fragments: &[RolloutFragment],
    rewards: &[Vec<f32>],
    spec: &NetSpec,
) -> Result<usize, LearnerError> {
    if rewards.len() != fragments.len() {
        return Err(LearnerError::Length {
            what: "rewards (one vector per fragment)",
            got: rewards.len(),
            expected: fragments.len(),
        });
    }
    let mut total = 0usize;
    for (index, (f, r)) in fragments.iter().zip(rewards).enumerate() {
        f.validate()
            .map_err(|source| LearnerError::InvalidFragment { index, source })?;
        if f.obs_dim != spec.obs_dim || f.act_dim != spec.act_dim {
            return Err(LearnerError::Fragment {
                index,
                reason: format!(
                    "obs_dim {} / act_dim {} differ from the policy's {} / {}",
                    f.obs_dim, f.act_dim, spec.obs_dim, spec.act_dim
                ),
            });
        }
        if r.len() != f.transitions() {
            return Err(LearnerError::Fragment {
                index,
                reason: format!("{} rewards for {} transitions", r.len(), f.transitions()),
            });
        }
        if let Some(i) = r.iter().position(|v| !v.is_finite()) {
            return Err(LearnerError::Fragment {
                index,
                reason: format!("reward {i} is {}", r[i]),
            });
        }
        total += f.transitions();
    }
    Ok(total)
}

/// Where V(s') of a transition comes from: V of another transition's observation (most
/// steps: the next step's, in the batch already), or of one of the rows that are no
/// transition's observation — the final observation where a step ended an episode, the
/// fragment's `next_obs` at its last step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Successor {
    /// Row of the batch's observations.
    Row(usize),
    /// Row of the extra successor observations.
    Extra(usize),
}

/// The successors of fragment `index`'s transitions, whose observations are rows `first..` of
/// the batch, row `t * n_envs + e` for step `(t, e)` (see
/// [`RolloutFragment::successor_obs`]): one [`Successor`] per transition pushed onto
/// `succ`, and the raw successor observations that are no transition's appended to `extra`
/// (their count so far numbering them).
pub fn push_successors(
    f: &RolloutFragment,
    index: usize,
    first: usize,
    extra: &mut Vec<f32>,
    succ: &mut Vec<Successor>,
) -> Result<(), LearnerError> {
    let (steps, n_envs, od) = (f.steps as usize, f.n_envs as usize, f.obs_dim as usize);
    for t in 0..steps {
        for e in 0..n_envs {
            let flat = t * n_envs + e;
            if t + 1 < steps && !f.is_done(flat) {
                succ.push(Successor::Row(first + flat + n_envs));
                continue;
            }
            let row = f.successor_obs(t, e).ok_or_else(|| LearnerError::Fragment {
                index,
                reason: format!("no successor observation for step ({t}, {e})"),
            })?;
            succ.push(Successor::Extra(extra.len() / od.max(1)));
            extra.extend_from_slice(row);
        }
    }
    Ok(())
}

/// done: [steps * n_envs], `terminated || truncated`.
pub fn done_flags(f: &RolloutFragment) -> Vec<bool> {
    f.terminated
        .iter()
        .zip(&f.truncated)
        .map(|(&a, &b)| a || b)
        .collect()
}

/// The flat batch of an update on the host: `obs` [N × obs] (normalized), `actions`
/// [N × act], the rest [N].
pub(crate) struct Batch {
    /// Normalized observations [n × obs_dim] row-major: the networks' input.
    pub obs: Vec<f32>,
    /// The rest on the host, where the loss is computed. Actions, [n × act_dim] row-major.
    pub actions: Vec<f32>,
    /// The behaviour policy's recorded log-probs.
    pub logp: Vec<f32>,
    /// V(s) before the update.
    pub values: Vec<f32>,
    pub returns: Vec<f32>,
    /// Normalized per minibatch after each shuffle.
    pub advantages: Vec<f32>,
    /// Of `values` against `returns`.
    pub explained_variance: f64,
}

/// What building a [`Batch`] needs from the learner.
pub(crate) struct BatchPrep<'a> {
    /// The value network's passes, with its weights in `adam`.
    pub nets: &'a mut HostNets,
    pub adam: &'a Adam,
    pub spec: &'a NetSpec,
    pub cfg: &'a PpoConfig,
    /// The normalizer already updated with the batch's observations.
    pub obs_norm: &'a ObsNormalizer,
}

impl BatchPrep<'_> {
    /// The flat batch of `fragments` (`n` transitions in all, already checked by
    /// [`check_fragments`]): normalized observations, V(s) and V(s') by the value net, scaled
    /// rewards (when `norm_reward`), GAE per fragment.
    pub fn build(
        &mut self,
        fragments: &[RolloutFragment],
        rewards: &[Vec<f32>],
        n: usize,
        scaler: &mut RewardScaler,
    ) -> Result<Batch, LearnerError> {
        let (od, ad) = (self.spec.obs_dim as usize, self.spec.act_dim as usize);
        // Rows 0..n: normalized obs; then the normalized successor obs that are no
        // transition's obs (V(s') of the rest is V of the next step's row: the same input,
        // so the same bits, for half the value passes).
        let mut x = vec![0.0f32; n * od];
        let (mut actions, mut logp) = (Vec::with_capacity(n * ad), Vec::with_capacity(n));
        let (mut extra, mut succ) = (Vec::new(), Vec::with_capacity(n));
        let mut offset = 0;
        for (i, f) in fragments.iter().enumerate() {
            let len = f.transitions() * od;
            self.obs_norm
                .normalize(&f.obs, &mut x[offset..offset + len]);
            push_successors(f, i, offset / od.max(1), &mut extra, &mut succ)?;
            actions.extend_from_slice(&f.action);
            logp.extend_from_slice(&f.logp);
            offset += len;
        }
        x.resize(n * od + extra.len(), 0.0);
        self.obs_norm.normalize(&extra, &mut x[n * od..]);
        let v_all = self.nets.values_of(self.adam, &x);
        x.truncate(n * od);
        let obs = x;
        let values = &v_all[..n];
        let next_values: Vec<f32> = succ
            .iter()
            .map(|s| match *s {
                Successor::Row(r) => v_all[r],
                Successor::Extra(j) => v_all[n + j],
            })
            .collect();

        let (mut advantages, mut returns) = (Vec::with_capacity(n), Vec::with_capacity(n));
        let mut at = 0;
        for (f, r) in fragments.iter().zip(rewards) {
            let t = f.transitions();
            let mut scaled = r.clone();
            let done = done_flags(f);
            if self.cfg.norm_reward {
                scaler.scale(&f.header.sender, f.n_envs as usize, &mut scaled, &done)?;
            }
            let block = Block {
                steps: f.steps as usize,
                n_envs: f.n_envs as usize,
                rewards: &scaled,
                values: &values[at..at + t],
                next_values: &next_values[at..at + t],
                terminated: &f.terminated,
                done: &done,
            };
            let a = gae(&block, self.cfg.gamma, self.cfg.gae_lambda)?;
            advantages.extend_from_slice(&a.advantages);
            returns.extend_from_slice(&a.returns);
            at += t;
        }
        let explained_variance = explained_variance(values, &returns);
        let batch = Batch {
            obs,
            actions,
            logp,
            values: values.to_vec(),
            returns,
            advantages,
            explained_variance,
        };
        Ok(batch)
    }
}

/// A uniformly random permutation of `0..n` (`rand`'s Fisher–Yates shuffle).
pub fn permutation<R: Rng + ?Sized>(n: usize, rng: &mut R) -> Vec<u32> {
    let mut p: Vec<u32> = (0..n as u32).collect();
    p.shuffle(rng);
    p
}

/// The rows of `values` (rows of `width`) in the order of `perm`.
pub(crate) fn gather_rows(values: &[f32], width: usize, perm: &[u32]) -> Vec<f32> {
    if width == 1 {
        // Scalars gathered directly: `extend_from_slice` of one element is a `memcpy` call
        // each (2 % of an update in a profile, for the four per-sample columns).
        return perm.iter().map(|&i| values[i as usize]).collect();
    }
    let mut out = vec![0.0; perm.len() * width];
    for (dst, &i) in out.chunks_exact_mut(width.max(1)).zip(perm) {
        let i = i as usize * width;
        copy_short(dst, &values[i..i + width]);
    }
    out
}

/// `count` contiguous ranges covering `0..n`, sizes differing by at most one (empty ones
/// dropped when `n < count`).
pub fn minibatch_ranges(n: usize, count: usize) -> Vec<Range<usize>> {
    let count = count.max(1);
    (0..count)
        .map(|i| (i * n / count)..((i + 1) * n / count))
        .filter(|r| !r.is_empty())
        .collect()
}

/// `1 − Var(target − pred) / Var(target)`: 1 is perfect, 0 is no better than the mean; NaN
/// when the targets have no variance.
pub fn explained_variance(pred: &[f32], target: &[f32]) -> f64 {
    let var = |xs: &mut dyn Iterator<Item = f64>| {
        let v: Vec<f64> = xs.collect();
        let n = v.len().max(1) as f64;
        let mean = v.iter().sum::<f64>() / n;
        v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n
    };
    let var_y = var(&mut target.iter().map(|&y| f64::from(y)));
    if var_y == 0.0 {
        return f64::NAN;
    }
    let var_res = var(&mut pred
        .iter()
        .zip(target)
        .map(|(&p, &y)| f64::from(y) - f64::from(p)));
    1.0 - var_res / var_y
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// Over random fragments (episodes ending anywhere), placed after other rows of a batch:
    /// every transition's successor is the row that holds what `successor_obs` gives, the next
    /// step's row wherever the step goes on, and an extra row only otherwise.
    #[test]
    fn successors_are_the_next_rows_or_extra_rows_with_the_same_observations() {
        use trgail_proto::FragmentDims;
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        for _ in 0..50 {
            let dims = FragmentDims::random(&mut rng);
            let f = RolloutFragment::random(&mut rng, dims);
            let (od, n_envs, first) = (f.obs_dim as usize, f.n_envs as usize, 3);
            let (mut extra, mut succ) = (vec![0.5; od], vec![Successor::Row(0)]);
            push_successors(&f, 0, first, &mut extra, &mut succ).unwrap();
            assert_eq!(succ.len(), 1 + f.transitions());
            let batch_obs = [vec![0.0; first * od], f.obs.clone()].concat();
            for (flat, s) in succ[1..].iter().enumerate() {
                let (t, e) = (flat / n_envs, flat % n_envs);
                let row = match *s {
                    Successor::Row(r) => {
                        assert_eq!(r, first + flat + n_envs, "({t}, {e}) goes on to the next step's row");
                        &batch_obs[r * od..(r + 1) * od]
                    }
                    Successor::Extra(j) => {
                        assert!(j >= 1 && (f.is_done(flat) || t + 1 == f.steps as usize), "({t}, {e})");
                        &extra[j * od..(j + 1) * od]
                    }
                };
                assert_eq!(Some(row), f.successor_obs(t, e), "({t}, {e})");
            }
        }
        // A fragment whose successor is missing (next_obs cut short) is an error naming it.
        let mut bad = RolloutFragment::random(&mut rng, FragmentDims { n_envs: 2, steps: 2, obs_dim: 3, act_dim: 1 });
        (bad.terminated, bad.truncated) = (vec![false; 4], vec![false; 4]);
        (bad.final_obs_index, bad.final_obs) = (Vec::new(), Vec::new());
        bad.next_obs.truncate(3);
        let err = push_successors(&bad, 4, 0, &mut Vec::new(), &mut Vec::new()).unwrap_err();
        assert!(err.to_string().contains('4') && err.to_string().contains("(1, 1)"), "{err}");
    }

    #[test]
    fn gathered_rows_follow_the_permutation() {
        let values: Vec<f32> = (0..12).map(|v| v as f32).collect();
        let perm = [3u32, 0, 2, 1];
        assert_eq!(gather_rows(&values[..4], 1, &perm), [3.0, 0.0, 2.0, 1.0]);
        assert_eq!(gather_rows(&values, 3, &perm), [9.0, 10.0, 11.0, 0.0, 1.0, 2.0, 6.0, 7.0, 8.0, 3.0, 4.0, 5.0]);
        assert!(gather_rows(&values, 1, &[]).is_empty());
    }

    #[test]
    fn ranges_cover_everything_once() {
        assert_eq!(minibatch_ranges(10, 3), [0..3, 3..6, 6..10]);
        assert_eq!(minibatch_ranges(2, 4), [0..1, 1..2]);
        assert_eq!(
            minibatch_ranges(16384, 32).iter().map(|r| r.len()).max(),
            Some(512)
        );
        let mut p = permutation(100, &mut rand_chacha::ChaCha8Rng::seed_from_u64(0));
        p.sort();
        assert_eq!(p, (0..100).collect::<Vec<u32>>());
    }

    #[test]
    fn explained_variance_by_hand() {
        // target (1, 2, 3, 4): var 1.25; pred (1, 2, 3, 3): residual (0, 0, 0, 1), var 0.1875.
        // 1 − 0.1875 / 1.25 = 0.85
        let ev = explained_variance(&[1.0, 2.0, 3.0, 3.0], &[1.0, 2.0, 3.0, 4.0]);
        assert!((ev - 0.85).abs() < 1e-12);
        assert!(explained_variance(&[0.0; 3], &[2.0; 3]).is_nan());
    }
}
