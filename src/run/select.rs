//! Choosing the policy a run reports as its best, on episodes of its own.
//!
//! The learner keeps two candidates: the snapshot whose training episodes scored best (a noisy
//! pick: those episodes sample actions, and under a wide σ their score says little about the
//! mean action's) and the final policy. Each is scored deterministically on *selection*
//! episodes, whose seeds differ from the reporting evaluation's, and the higher one is the
//! run's best policy. Its reported score then comes from the reporting episodes, which played
//! no part in the choice, so taking the better of two does not bias it upward.

use super::evaluate::{evaluate, EvalPlan};
use serde::Serialize;
use std::sync::Arc;
use trgail_actor::TaskModel;
use trgail_proto::PolicySnapshot;

/// Offset of the reporting evaluation's episode seeds from the run's seed.
pub const REPORT_SEED_OFFSET: u64 = 1_000_000;
/// Offset of the selection episodes' seeds from the run's seed (apart from the reporting
/// ones for any number of episodes below a million).
pub const SELECTION_SEED_OFFSET: u64 = 2_000_000;

/// The name of the candidate whose training episodes scored best.
pub const TRAINING_BEST: &str = "training_best";
/// The name of the final policy's candidate.
pub const FINAL: &str = "final";

/// One candidate and how it did on the selection episodes.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Candidate {
    /// [`TRAINING_BEST`] or [`FINAL`].
    pub name: &'static str,
    /// Its policy version.
    pub version: u64,
    /// Mean deterministic score on the selection episodes.
    pub selection_score: f64,
    /// Its mean score on the reporting episodes, once the caller has run them (both
    /// candidates are reported, so a run shows what the choice gained or cost).
    pub report_score: Option<f64>,
}

/// What [`select`] decided: summary.json's `selection`.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Selection {
    /// Selection episodes per candidate.
    pub episodes: usize,
    /// Their first seed.
    pub seed: u64,
    /// Every candidate, in the order given.
    pub candidates: Vec<Candidate>,
    /// Index of the chosen one in `candidates`.
    pub chosen: usize,
}

impl Selection {
    /// The chosen candidate.
    pub fn winner(&self) -> &Candidate {
        &self.candidates[self.chosen]
    }
}

/// Scores each `(name, snapshot)` on `episodes` deterministic episodes from
/// `run_seed + SELECTION_SEED_OFFSET` and picks the highest mean score (the earlier candidate
/// on a tie). A snapshot with the version of one scored before is not run again.
pub fn select(
    tm: &Arc<TaskModel>,
    candidates: &[(&'static str, &PolicySnapshot)],
    episodes: usize,
    run_seed: u64,
) -> anyhow::Result<Selection> {
    let seed = run_seed + SELECTION_SEED_OFFSET;
    let mut scored: Vec<Candidate> = Vec::with_capacity(candidates.len());
    for &(name, snap) in candidates {
        let selection_score = match scored.iter().find(|c| c.version == snap.version) {
            Some(same) => same.selection_score,
            None => evaluate(tm, snap, EvalPlan::deterministic(episodes, seed))?.mean_score,
        };
        scored.push(Candidate { name, version: snap.version, selection_score, report_score: None });
    }
    let chosen = best_index(&scored).ok_or_else(|| anyhow::anyhow!("no candidate policy to select from"))?;
    Ok(Selection { episodes, seed, candidates: scored, chosen })
}

/// The index of the highest selection score, the first one on a tie; `None` when empty.
fn best_index(candidates: &[Candidate]) -> Option<usize> {
    let mut best: Option<usize> = None;
    for (i, c) in candidates.iter().enumerate() {
        if best.is_none_or(|b| c.selection_score > candidates[b].selection_score) {
            best = Some(i);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cand(name: &'static str, version: u64, selection_score: f64) -> Candidate {
        Candidate { name, version, selection_score, report_score: None }
    }

    #[test]
    fn the_higher_selection_score_wins_and_a_tie_keeps_the_first() {
        assert_eq!(best_index(&[]), None);
        assert_eq!(best_index(&[cand(TRAINING_BEST, 3, 40.0), cand(FINAL, 9, 52.5)]), Some(1));
        assert_eq!(best_index(&[cand(TRAINING_BEST, 3, 61.0), cand(FINAL, 9, 52.5)]), Some(0));
        assert_eq!(best_index(&[cand(TRAINING_BEST, 3, 50.0), cand(FINAL, 9, 50.0)]), Some(0));
    }
}
