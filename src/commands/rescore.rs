//! `trgail rescore`: evaluate every policy snapshot recorded in a log.

use super::print_json;
use crate::cli::RescoreArgs;
use crate::config::TrainConfig;
use crate::logfmt::{model_sha256, schema_name, RunMetadata, RUN_METADATA};
use crate::record::LogReader;
use crate::run::evaluate::{evaluate, EvalPlan};
use crate::run::plot::{write_curve, CurvePoint};
use anyhow::Context;
use serde_json::json;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use trgail_actor::{Task, TaskModel};
use trgail_proto::{decode, Message, PolicySnapshot};

/// Environments each of the two evaluation workers steps side by side. Each holds ~6.5 MB of
/// MuJoCo data, so this bounds rescore's memory whatever `--episodes` is (2 × 5 envs: ~100 MB
/// of a ~130 MB peak), at no cost in speed: a worker steps its envs on one thread.
const ENVS_PER_WORKER: usize = 5;

/// Reads the snapshots, evaluates the chosen ones two at a time, prints and plots.
pub fn run(args: &RescoreArgs) -> anyhow::Result<()> {
    let reader = LogReader::open(&args.file)?;
    let (task, model) = task_of(args, &reader)?;
    let tm = TaskModel::load(task, model.as_deref()).with_context(|| format!("cannot load the {task} model"))?;
    let mut snaps: BTreeMap<u64, PolicySnapshot> = BTreeMap::new();
    let mut bad = 0u64;
    let end = reader.scan(|m| {
        if m.schema == schema_name(PolicySnapshot::NAME) {
            match decode::<PolicySnapshot>(m.data) {
                Ok(s) => {
                    snaps.entry(s.version).or_insert(s);
                }
                Err(e) => {
                    bad += 1;
                    tracing::warn!("skipping a bad snapshot on {}: {e}", m.topic);
                }
            }
        }
    });
    if end.truncated {
        eprintln!("warning: {} is truncated; re-scoring the snapshots before the cut", args.file.display());
    }
    anyhow::ensure!(!snaps.is_empty(), "{} holds no policy snapshots", args.file.display());
    let all: Vec<&PolicySnapshot> = snaps.values().collect();
    let every = args.every as usize;
    let chosen: Vec<&PolicySnapshot> = all
        .iter()
        .enumerate()
        .filter(|(i, _)| i % every == 0 || *i == all.len() - 1)
        .map(|(_, s)| *s)
        .collect();
    // Evaluate in parallel: two workers take snapshots in turn, each on one thread.
    let results = Mutex::new(BTreeMap::new());
    let next = AtomicUsize::new(0);
    let errors = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(snap) = chosen.get(i) else { break };
                let envs = (args.episodes as usize).min(ENVS_PER_WORKER);
                match evaluate(&tm, snap, EvalPlan { envs, threads: 1, ..EvalPlan::deterministic(args.episodes as usize, args.seed) }) {
                    Ok(r) => {
                        results.lock().unwrap_or_else(|p| p.into_inner()).insert(snap.version, (snap.env_steps, r));
                    }
                    Err(e) => errors.lock().unwrap_or_else(|p| p.into_inner()).push(format!("version {}: {e:#}", snap.version)),
                }
            });
        }
    });
    if let Some(e) = errors.into_inner().unwrap_or_default().first() {
        anyhow::bail!("evaluation failed for {e}");
    }
    let results = results.into_inner().unwrap_or_default();
    if let Some(path) = &args.plot {
        let points: Vec<CurvePoint> = results
            .values()
            .map(|(steps, r)| CurvePoint {
                env_steps: *steps,
                score: r.mean_score,
                ret: r.mean_return,
                d_agent: f64::NAN,
                d_expert: f64::NAN,
                d_batch: f64::NAN,
            })
            .collect();
        write_curve(path, &format!("{task}: re-scored snapshots ({} episodes each)", args.episodes), &points)?;
    }
    if args.json {
        let rows: Vec<_> = results
            .iter()
            .map(|(v, (steps, r))| {
                json!({ "policy_version": v, "env_steps": steps, "mean_score": r.mean_score, "std_score": r.std_score,
                        "success_rate": r.success_rate, "mean_return": r.mean_return, "episodes": r.episodes })
            })
            .collect();
        return print_json(&json!(rows));
    }
    println!("{:>8} {:>10} {:>10} {:>8} {:>12}", "version", "env_steps", "mean_score", "success", "mean_return");
    for (v, (steps, r)) in &results {
        println!("{v:>8} {steps:>10} {:>10.2} {:>8.2} {:>12.3}", r.mean_score, r.success_rate, r.mean_return);
    }
    println!(
        "{} of {} snapshots re-scored on {} episodes each{}",
        results.len(),
        snaps.len(),
        args.episodes,
        if bad > 0 { format!("; {bad} unreadable snapshots skipped") } else { String::new() }
    );
    Ok(())
}

/// The task and model: `--task` (and `--model`), else the log's own `trgail.run` metadata
/// (checked against the model's SHA-256), else the `config.toml` of the run directory
/// holding the log.
fn task_of(args: &RescoreArgs, reader: &LogReader) -> anyhow::Result<(Task, Option<std::path::PathBuf>)> {
    if let Some(t) = args.task {
        return Ok((t, args.model.clone()));
    }
    if let Some(m) = reader.metadata(RUN_METADATA)? {
        let meta = RunMetadata::from_map(&m)?;
        let task: Task = meta.task.parse()?;
        let model = args.model.clone().or_else(|| meta.model.as_ref().map(std::path::PathBuf::from));
        let have = model_sha256(task, model.as_deref()).with_context(|| {
            format!("{} was recorded with the model {:?}: pass --model FILE", args.file.display(), meta.model)
        })?;
        if have != meta.model_sha256 {
            anyhow::bail!(
                "{} was recorded with a {task} model of SHA-256 {}, and {} has {have}: pass --model with the model it was trained on",
                args.file.display(),
                meta.model_sha256,
                model.as_ref().map_or_else(|| "this build's embedded model".to_string(), |p| p.display().to_string()),
            );
        }
        return Ok((task, model));
    }
    let cfg_path = args.file.parent().map(|d| d.join("config.toml"));
    match cfg_path.filter(|p| p.exists()) {
        Some(p) => {
            let cfg = TrainConfig::from_file(&p)?;
            Ok((cfg.task.parse()?, args.model.clone().or(cfg.model)))
        }
        None => anyhow::bail!(
            "pass --task: {} has no run metadata and there is no config.toml beside it",
            args.file.display()
        ),
    }
}
