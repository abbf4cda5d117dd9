//! Choosing the policy a run reports as its best, on episodes of its own.
//!
//! The learner keeps two candidates: the snapshot whose training episodes scored best (a noisy
//! pick: those episodes sample actions, and under a wide σ their score says little about the
//! mean action's) and the final policy. Each is scored deterministically on *selection*
//! episodes, whose seeds differ from the reporting evaluation's, and the higher one is the
//! run's best policy. Its reported score then comes from the reporting episodes, which played
//! no part in the choice, so taking the better of two does not bias it upward.

use super::evaluate::{evaluate, EvalPlan, EvalResult};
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
    /// Its mean score on the reporting episodes (every candidate is reported, so a run shows
    /// what the choice gained or cost).
    pub report_score: f64,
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

/// Scores each `(name, snapshot)` on `episodes` deterministic episodes from
/// `run_seed + SELECTION_SEED_OFFSET` and picks the highest mean score (the earlier candidate
/// on a tie), then evaluates every candidate on as many reporting episodes from
/// `run_seed + REPORT_SEED_OFFSET`. Returns the choice and the reporting evaluations, in the
/// candidates' order.
pub fn select(
    tm: &Arc<TaskModel>,
    candidates: &[(&'static str, &PolicySnapshot)],
    episodes: usize,
    run_seed: u64,
) -> anyhow::Result<(Selection, Vec<EvalResult>)> {
    let snaps: Vec<&PolicySnapshot> = candidates.iter().map(|&(_, snap)| snap).collect();
    let seed = run_seed + SELECTION_SEED_OFFSET;
    let selection_evals = evaluate_each(tm, &snaps, EvalPlan::deterministic(episodes, seed))?;
    let reports = evaluate_each(tm, &snaps, EvalPlan::deterministic(episodes, run_seed + REPORT_SEED_OFFSET))?;
    let scored: Vec<Candidate> = candidates
        .iter()
        .zip(selection_evals.iter().zip(&reports))
        .map(|(&(name, snap), (sel, rep))| Candidate {
            name,
            version: snap.version,
            selection_score: sel.mean_score,
            report_score: rep.mean_score,
        })
        .collect();
    let chosen = best_index(&scored).ok_or_else(|| anyhow::anyhow!("no candidate policy to select from"))?;
    Ok((Selection { episodes, seed, candidates: scored, chosen }, reports))
}

/// Evaluates each snapshot with `plan`; a snapshot with the version of one evaluated before
/// is not run again.
fn evaluate_each(tm: &Arc<TaskModel>, snaps: &[&PolicySnapshot], plan: EvalPlan) -> anyhow::Result<Vec<EvalResult>> {
    let mut evals: Vec<EvalResult> = Vec::with_capacity(snaps.len());
    for (i, snap) in snaps.iter().enumerate() {
        let earlier = snaps[..i].iter().position(|s| s.version == snap.version);
        let eval = match earlier {
            Some(j) => evals[j].clone(),
            None => evaluate(tm, snap, plan)?,
        };
        evals.push(eval);
    }
    Ok(evals)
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
        Candidate { name, version, selection_score, report_score: selection_score }
    }

    #[test]
    fn the_higher_selection_score_wins_and_a_tie_keeps_the_first() {
        assert_eq!(best_index(&[]), None);
        assert_eq!(best_index(&[cand(TRAINING_BEST, 3, 40.0), cand(FINAL, 9, 52.5)]), Some(1));
        assert_eq!(best_index(&[cand(TRAINING_BEST, 3, 61.0), cand(FINAL, 9, 52.5)]), Some(0));
        assert_eq!(best_index(&[cand(TRAINING_BEST, 3, 50.0), cand(FINAL, 9, 50.0)]), Some(0));
    }
}
