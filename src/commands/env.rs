//! `trgail env info` and `trgail env rollout`.

use super::{load_task, print_json};
use crate::cli::{EnvInfoArgs, RolloutArgs, ScriptedKind};
use serde_json::json;
use trgail_actor::eval::{run_episodes, ScriptedPolicy};
use trgail_actor::tasks::ARM_JOINTS;
use trgail_actor::{ACT_DIM, EPISODE_STEPS, FRAME_SKIP, OBS_DIM};

/// `trgail env info`: dimensions, timing and ranges of a task's model.
pub fn info(args: &EnvInfoArgs) -> anyhow::Result<()> {
    let tm = load_task(&args.task)?;
    let m = &tm.model;
    let joints: Vec<_> = ARM_JOINTS
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let range = m
                .id(trgail_actor::mujoco::ObjKind::Joint, name)
                .and_then(|j| m.jnt_range(j));
            json!({ "joint": name, "range": range, "ctrl_range": [tm.ctrl_lo[k], tm.ctrl_hi[k]] })
        })
        .collect();
    let v = json!({
        "task": tm.task.name(),
        "model": m.source(),
        "obs_dim": OBS_DIM,
        "act_dim": ACT_DIM,
        "episode_steps": EPISODE_STEPS,
        "frame_skip": FRAME_SKIP,
        "timestep": m.timestep(),
        "control_dt": m.timestep() * FRAME_SKIP as f64,
        "gravity": m.gravity(),
        "nq": m.nq(),
        "nv": m.nv(),
        "nu": m.nu(),
        "arm": joints,
    });
    if args.json {
        return print_json(&v);
    }
    println!("task          {}", tm.task);
    println!("model         {}", m.source());
    println!("obs_dim       {OBS_DIM}  (7 joint angles, 7 joint velocities, hand xyz, object xyz, goal xyz)");
    println!("act_dim       {ACT_DIM}  (joint torques, clipped to the control range)");
    println!("episode       {EPISODE_STEPS} steps x frame skip {FRAME_SKIP} x timestep {} s", m.timestep());
    println!("gravity       {:?}", m.gravity());
    println!("sizes         nq {}  nv {}  nu {}", m.nq(), m.nv(), m.nu());
    println!("{:<24} {:>22} {:>16}", "joint", "range (rad)", "ctrl range");
    for (k, j) in joints.iter().enumerate() {
        let r = j["range"]
            .as_array()
            .map(|r| format!("[{:.4}, {:.4}]", r[0].as_f64().unwrap_or(0.0), r[1].as_f64().unwrap_or(0.0)))
            .unwrap_or_else(|| "unlimited".into());
        println!(
            "{:<24} {:>22} {:>16}",
            ARM_JOINTS[k],
            r,
            format!("[{}, {}]", tm.ctrl_lo[k], tm.ctrl_hi[k])
        );
    }
    Ok(())
}

/// `trgail env rollout`: episodes of a scripted policy, with score and return.
pub fn rollout(args: &RolloutArgs) -> anyhow::Result<()> {
    let tm = load_task(&args.task)?;
    let mut policy = match args.policy {
        ScriptedKind::Zero => ScriptedPolicy::Zero,
        ScriptedKind::Random => ScriptedPolicy::random(&tm, args.seed),
    };
    let episodes = run_episodes(
        tm.clone(),
        &mut policy,
        args.episodes as usize,
        args.envs as usize,
        args.threads as usize,
        args.seed,
    )?;
    let n = episodes.len() as f64;
    let mean_score = episodes.iter().map(|e| e.score as f64).sum::<f64>() / n;
    let mean_return = episodes.iter().map(|e| e.ret).sum::<f64>() / n;
    if args.json {
        let list: Vec<_> = episodes
            .iter()
            .enumerate()
            .map(|(i, e)| json!({ "episode": i, "score": e.score, "return": e.ret, "length": e.length }))
            .collect();
        return print_json(&json!({
            "task": tm.task.name(),
            "policy": format!("{:?}", args.policy).to_lowercase(),
            "seed": args.seed,
            "episodes": list,
            "mean_score": mean_score,
            "mean_return": mean_return,
        }));
    }
    println!("{:>7} {:>6} {:>12}", "episode", "score", "return");
    for (i, e) in episodes.iter().enumerate() {
        println!("{i:>7} {:>6} {:>12.3}", e.score, e.ret);
    }
    println!("mean score {mean_score:.2}  mean return {mean_return:.3}  ({} episodes)", episodes.len());
    Ok(())
}
