//! Seeding and vectorized stepping: the same seed gives the same trajectory
//! bit for bit (also across thread counts), different seeds differ, and
//! auto-reset keeps the final observation.

use std::sync::Arc;
use trgail_actor::eval::{BatchPolicy, ScriptedPolicy};
use trgail_actor::{ArmEnv, Task, TaskModel, VecEnv, ACT_DIM, EPISODE_STEPS, OBS_DIM};

/// Observations and rewards of 3 episodes of random actions, as raw bits.
fn trajectory(tm: &Arc<TaskModel>, seed: u64) -> Vec<u32> {
    let mut env = ArmEnv::new(tm.clone(), seed).unwrap();
    let mut policy = ScriptedPolicy::random(tm, seed);
    let mut obs = [0.0f32; OBS_DIM];
    let mut action = [0.0f32; ACT_DIM];
    let mut bits = Vec::new();
    for _ in 0..3 {
        env.reset(&mut obs).unwrap();
        bits.extend(obs.iter().map(|x| x.to_bits()));
        for _ in 0..EPISODE_STEPS {
            policy.act(&obs, &mut action).unwrap();
            let s = env.step(&action, &mut obs).unwrap();
            bits.extend(obs.iter().map(|x| x.to_bits()));
            bits.push(s.dense_reward.to_bits());
            bits.push(s.task_reward.to_bits());
        }
    }
    bits
}

#[test]
fn same_seed_same_trajectory_bit_for_bit() {
    for task in Task::ALL {
        let tm = TaskModel::load(task, None).unwrap();
        let a = trajectory(&tm, 42);
        // A freshly loaded model, too: nothing depends on process state.
        let b = trajectory(&TaskModel::load(task, None).unwrap(), 42);
        assert_eq!(a, b, "{task}");
        let c = trajectory(&tm, 43);
        assert_ne!(a, c, "{task}: different seeds gave the same trajectory");
        // Reset states differ too, not only the actions.
        assert_ne!(a[..OBS_DIM], c[..OBS_DIM], "{task}");
    }
}

fn vec_run(tm: &Arc<TaskModel>, threads: usize) -> (Vec<u32>, Vec<(usize, u32, u64)>) {
    let n = 5;
    let mut venv = VecEnv::new(tm.clone(), n, threads, 7).unwrap();
    assert_eq!(venv.threads(), threads);
    let mut policy = ScriptedPolicy::random(tm, 7);
    let mut obs = venv.reset().unwrap().to_vec();
    let mut actions = vec![0.0; n * ACT_DIM];
    let (mut bits, mut eps) = (Vec::new(), Vec::new());
    for _ in 0..2 * EPISODE_STEPS {
        policy.act(&obs, &mut actions).unwrap();
        let s = venv.step(&actions).unwrap();
        obs.copy_from_slice(s.obs);
        bits.extend(s.obs.iter().chain(s.dense_reward).map(|x| x.to_bits()));
        eps.extend(s.episodes.iter().map(|e| (e.env, e.score, e.ret.to_bits())));
    }
    (bits, eps)
}

#[test]
fn vec_env_is_independent_of_thread_count() {
    let tm = TaskModel::load(Task::Pusher, None).unwrap();
    let one = vec_run(&tm, 1);
    assert_eq!(one.1.len(), 10, "5 envs x 2 episodes");
    assert_eq!(one, vec_run(&tm, 2));
    assert_eq!(one, vec_run(&tm, 3));
}

#[test]
fn auto_reset_keeps_final_observation() {
    let tm = TaskModel::load(Task::Striker, None).unwrap();
    let n = 3;
    let mut venv = VecEnv::new(tm.clone(), n, 2, 1).unwrap();
    venv.reset().unwrap();
    let actions = vec![0.5f32; n * ACT_DIM];
    let mut prev = Vec::new();
    for t in 1..=EPISODE_STEPS {
        let s = venv.step(&actions).unwrap();
        if t < EPISODE_STEPS {
            assert!(s.truncated.iter().all(|&x| !x) && s.episodes.is_empty());
            prev = s.obs.to_vec();
            continue;
        }
        assert!(s.truncated.iter().all(|&x| x));
        assert!(s.terminated.iter().all(|&x| !x));
        assert_eq!(s.episodes.len(), n);
        for e in 0..n {
            let fin = &s.final_obs[e * OBS_DIM..(e + 1) * OBS_DIM];
            let new = &s.obs[e * OBS_DIM..(e + 1) * OBS_DIM];
            // The new episode starts at q = 0; the final obs is the arm after 100 pushes.
            assert!(new[..7].iter().all(|&q| q == 0.0), "{new:?}");
            assert!(fin[..7].iter().any(|&q| q != 0.0));
            // Continuity: the final obs follows on from the previous step's obs.
            let moved: f32 = (0..7).map(|k| (fin[k] - prev[e * OBS_DIM + k]).abs()).sum();
            assert!(moved < 1.0, "{moved}");
            assert_eq!(s.episodes[e].length, EPISODE_STEPS);
        }
    }
    assert!(venv.envs().all(|e| e.t() == 0));
}

#[test]
fn bad_actions_are_rejected() {
    let tm = TaskModel::load(Task::Pusher, None).unwrap();
    let mut venv = VecEnv::new(tm.clone(), 2, 2, 1).unwrap();
    venv.reset().unwrap();
    assert!(venv.step(&[0.0; 3]).is_err());
    let mut a = vec![0.0f32; 2 * ACT_DIM];
    a[9] = f32::NAN;
    let err = venv.step(&a).unwrap_err().to_string();
    assert!(err.contains("NaN"), "{err}");
    // The batch is still usable afterwards.
    assert!(venv.step(&[0.0; 2 * ACT_DIM]).is_ok());
    assert!(VecEnv::new(tm.clone(), 0, 1, 1).is_err());
    assert!(VecEnv::new(tm, 1, 0, 1).is_err());
}

#[test]
fn actions_are_clipped_to_the_control_range() {
    let tm = TaskModel::load(Task::Pusher, None).unwrap();
    let run = |a: f32| {
        let mut env = ArmEnv::new(tm.clone(), 9).unwrap();
        let mut obs = [0.0; OBS_DIM];
        env.reset(&mut obs).unwrap();
        env.step(&[a; ACT_DIM], &mut obs).unwrap();
        (obs.map(f32::to_bits), env.data().ctrl().to_vec())
    };
    let (clipped, ctrl) = run(2.0);
    assert_eq!(ctrl, vec![2.0; ACT_DIM]);
    assert_eq!(run(100.0).0, clipped);
}
