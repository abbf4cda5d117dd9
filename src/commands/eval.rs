//! `trgail eval`: score a saved policy.

use super::{load_task, print_json};
use crate::cli::EvalArgs;
use crate::policy_file;
use crate::run::evaluate::{evaluate, EvalPlan};
use anyhow::Context;
use std::collections::BTreeMap;
use trgail_learner::Ppo;
use trgail_proto::{Header, PolicySnapshot};

/// Loads a policy from a policy file or a checkpoint directory.
pub fn load_policy(path: &std::path::Path) -> anyhow::Result<PolicySnapshot> {
    Ok(load_policy_with_meta(path)?.0)
}

/// Like [`load_policy`], also returning a policy file's extra metadata
/// (`task`, `eval`, ...; empty for a checkpoint directory).
pub fn load_policy_with_meta(path: &std::path::Path) -> anyhow::Result<(PolicySnapshot, BTreeMap<String, String>)> {
    let header = Header::new("eval", "eval", 0);
    if path.is_dir() {
        let (ppo, _) = Ppo::load_checkpoint(path).with_context(|| format!("cannot load checkpoint {}", path.display()))?;
        return Ok((ppo.snapshot(header)?, BTreeMap::new()));
    }
    policy_file::load(path, header)
}

/// Runs the evaluation and prints it.
pub fn run(args: &EvalArgs) -> anyhow::Result<()> {
    let tm = load_task(&args.task)?;
    let snap = load_policy(&args.policy)?;
    let plan = EvalPlan { episodes: args.episodes, seed: args.seed, stochastic: args.stochastic, envs: args.envs, threads: args.threads };
    let r = evaluate(&tm, &snap, plan)?;
    if args.json {
        let mut v = serde_json::to_value(&r)?;
        v["task"] = tm.task.name().into();
        v["policy"] = args.policy.display().to_string().into();
        v["policy_version"] = snap.version.into();
        v["deterministic"] = (!args.stochastic).into();
        return print_json(&v);
    }
    println!(
        "{} on {}: mean score {:.2} ± {:.2}, success rate {:.2}, mean return {:.2} ({} episodes, {})",
        args.policy.display(),
        tm.task,
        r.mean_score,
        r.std_score,
        r.success_rate,
        r.mean_return,
        r.episodes,
        if args.stochastic { "sampled actions" } else { "mean action" }
    );
    Ok(())
}
