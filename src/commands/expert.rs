//! `trgail expert record`: demonstrations from an expert policy.

use super::eval::load_policy_with_meta;
use super::load_task;
use crate::cli::ExpertRecordArgs;
use crate::demos;
use trgail_actor::eval::{BatchPolicy, SnapshotPolicy};
use trgail_actor::{VecEnv, ACT_DIM, OBS_DIM};
use trgail_nets::InferencePolicy;
use trgail_proto::{ExpertBatch, Header};

/// One env's trajectory in progress.
#[derive(Default)]
struct Track {
    obs: Vec<f32>,
    action: Vec<f32>,
    task_reward: Vec<f32>,
    dense_reward: Vec<f32>,
}

/// Records `--episodes` trajectories (the expert's mean action, or sampled actions with
/// `--stochastic`, their noise scaled by `--std-scale`; with `--successes-only` only
/// episodes that achieve the task) and writes them to `--out`.
pub fn record(args: &ExpertRecordArgs) -> anyhow::Result<()> {
    let tm = load_task(&args.task)?;
    let (snap, extra) = load_policy_with_meta(&args.policy)?;
    // The expert's own score: its 100-episode evaluation if the policy file carries one.
    let evaluated = extra
        .get("eval")
        .and_then(|e| serde_json::from_str::<serde_json::Value>(e).ok())
        .and_then(|e| e["mean_score"].as_f64());
    let expert = InferencePolicy::from_snapshot(&snap)?.with_std_scaled(args.std_scale)?;
    let mut policy = SnapshotPolicy::new(expert, !args.stochastic, args.seed);
    let n = args.episodes.clamp(1, 16);
    let mut venv = VecEnv::new(tm.clone(), n, 2.min(n), args.seed)?;
    let mut obs = venv.reset()?.to_vec();
    let mut actions = vec![0.0f32; n * ACT_DIM];
    let mut tracks: Vec<Track> = (0..n).map(|_| Track::default()).collect();
    let mut done: Vec<(u32, Track)> = Vec::new();
    let run = "demos";
    let max_drawn = args.episodes.saturating_mul(20);
    let mut drawn = 0usize;
    while done.len() < args.episodes {
        if drawn >= max_drawn {
            anyhow::bail!(
                "--successes-only: {} of {drawn} episodes achieved the task, {} wanted; \
                 record fewer --episodes, or use a stronger expert",
                done.len(),
                args.episodes
            );
        }
        policy.act(&obs, &mut actions)?;
        let step = venv.step(&actions)?;
        for (e, t) in tracks.iter_mut().enumerate() {
            t.obs.extend_from_slice(&obs[e * OBS_DIM..(e + 1) * OBS_DIM]);
            t.action.extend_from_slice(&actions[e * ACT_DIM..(e + 1) * ACT_DIM]);
            t.task_reward.push(step.task_reward[e]);
            t.dense_reward.push(step.dense_reward[e]);
        }
        let mut ended: Vec<_> = step.episodes.iter().map(|ep| (ep.env, ep.score)).collect();
        ended.sort();
        obs.copy_from_slice(step.obs);
        for (e, score) in ended {
            let track = std::mem::take(&mut tracks[e]);
            drawn += 1;
            if !(args.successes_only && score == 0) {
                done.push((score, track));
            }
        }
    }
    let discarded = drawn - done.len();
    done.truncate(args.episodes);
    let mean = done.iter().map(|(s, _)| *s as f64).sum::<f64>() / done.len() as f64;
    let expert_score = evaluated.unwrap_or(mean);
    let batches: Vec<ExpertBatch> = done
        .into_iter()
        .enumerate()
        .map(|(i, (score, t))| ExpertBatch {
            header: Header::new(run, "expert", i as u64),
            task: tm.task.name().to_string(),
            obs_dim: OBS_DIM as u32,
            act_dim: ACT_DIM as u32,
            steps: t.task_reward.len() as u32,
            obs: t.obs,
            action: t.action,
            task_reward: t.task_reward,
            dense_reward: t.dense_reward,
            episode_starts: vec![0],
            episode_scores: vec![score],
            expert_score: expert_score as f32,
        })
        .collect();
    demos::write(&args.out, run, &batches)?;
    println!(
        "{}",
        serde_json::json!({
            "out": args.out.display().to_string(),
            "task": tm.task.name(),
            "trajectories": batches.len(),
            "mean_score": mean,
            "expert_score": expert_score,
            "stochastic": args.stochastic,
            "std_scale": args.std_scale,
            "successes_only": args.successes_only,
            "discarded": discarded,
            "scores": batches.iter().map(|b| b.episode_scores[0]).collect::<Vec<_>>(),
        })
    );
    Ok(())
}
