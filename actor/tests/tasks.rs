//! The three tasks on real MuJoCo: dimensions and ranges (TASKS.md §2),
//! task achievement (§8/§10), Striker's fixed goal, Thrower's basket.
#![allow(clippy::approx_constant)] // joint ranges are TASKS.md numbers, not π/6

use trgail_actor::mujoco::ObjKind;
use trgail_actor::tasks::ARM_JOINTS;
use trgail_actor::{ArmEnv, Task, TaskModel, ACT_DIM, OBS_DIM};

fn env(task: Task, seed: u64) -> (ArmEnv, [f32; OBS_DIM]) {
    let tm = TaskModel::load(task, None).expect("embedded model loads");
    let mut env = ArmEnv::new(tm, seed).unwrap();
    let mut obs = [0.0; OBS_DIM];
    env.reset(&mut obs).unwrap();
    (env, obs)
}

fn qpos_adr(env: &ArmEnv, joint: &str) -> usize {
    let m = &env.task_model().model;
    m.jnt_qposadr(m.id(ObjKind::Joint, joint).unwrap_or_else(|| panic!("joint {joint}")))
}

fn dof_adr(env: &ArmEnv, joint: &str) -> usize {
    let m = &env.task_model().model;
    m.jnt_dofadr(m.id(ObjKind::Joint, joint).unwrap())
}

#[test]
fn dims_and_ranges_match_tasks_md() {
    let pusher_striker_ranges = [
        [-2.2854, 1.714602],
        [-0.5236, 1.3963],
        [-1.5, 1.7],
        [-2.3213, 0.0],
        [-1.5, 1.5],
        [-1.094, 0.0],
        [-1.5, 1.5],
    ];
    let thrower_ranges = [
        [-0.4854, 1.214602],
        [-0.5236, 0.7963],
        [-1.5, 1.7],
        [-0.7, 0.7],
        [-1.5, 1.5],
        [-1.0, 1.0],
        [0.0, 2.25],
    ];
    let cases = [
        (Task::Pusher, (11, 11), pusher_striker_ranges, [2.0; 7], 0.0),
        (Task::Striker, (9, 9), pusher_striker_ranges, [3.0; 7], 0.0),
        (Task::Thrower, (16, 15), thrower_ranges, [10.0, 10.0, 10.0, 10.0, 15.0, 15.0, 15.0], -9.81),
    ];
    for (task, (nq, nv), ranges, ctrl, gz) in cases {
        let tm = TaskModel::load(task, None).unwrap();
        let m = &tm.model;
        assert_eq!((m.nq(), m.nv(), m.nu()), (nq, nv, ACT_DIM), "{task}");
        assert_eq!(m.timestep(), 0.01, "{task}");
        assert_eq!(m.gravity(), [0.0, 0.0, gz], "{task}");
        for (k, name) in ARM_JOINTS.iter().enumerate() {
            let j = m.id(ObjKind::Joint, name).unwrap();
            let r = m.jnt_range(j).expect("limited");
            assert!((r[0] - ranges[k][0]).abs() < 1e-5 && (r[1] - ranges[k][1]).abs() < 1e-5, "{task} {name} {r:?}");
            assert_eq!([tm.ctrl_lo[k], tm.ctrl_hi[k]], [-ctrl[k], ctrl[k]], "{task} {name}");
            // The arm comes first: observation index k is qpos k.
            assert_eq!(tm.arm_qpos[k], k);
        }
        let (_, obs) = env(task, 0);
        assert_eq!(obs.len(), OBS_DIM);
        // At reset the arm is at q = 0 and the hand at the wrist centre (§2, §4).
        assert!(obs[..7].iter().all(|&q| q == 0.0));
        let wrist = if task == Task::Thrower { [0.5, -0.7226, 0.2967] } else { [0.821, -0.6, 0.0] };
        for c in 0..3 {
            assert!((obs[14 + c] as f64 - wrist[c]).abs() < 1e-3, "{task} hand {:?}", &obs[14..17]);
        }
    }
}

#[test]
fn pusher_object_on_goal_gives_task_reward() {
    for (offset, expect) in [(0.0, 1.0), (0.07, 1.0), (0.09, 0.0), (0.2, 0.0)] {
        let (mut env, mut obs) = env(Task::Pusher, 3);
        // Goal fixed at (0.45, -0.05); the object's slides are offsets from (0.45, -0.05).
        let (sx, sy) = (qpos_adr(&env, "obj_slidex"), qpos_adr(&env, "obj_slidey"));
        env.data_mut().qpos_mut()[sx] = offset;
        env.data_mut().qpos_mut()[sy] = 0.0;
        env.data_mut().forward().unwrap();
        let s = env.step(&[0.0; 7], &mut obs).unwrap();
        assert_eq!(s.task_reward, expect, "offset {offset}: obs {:?}", &obs[17..23]);
    }
    // Exactly at the disc radius boundary, without stepping.
    let (mut env, _) = env(Task::Pusher, 3);
    let (sx, sy) = (qpos_adr(&env, "obj_slidex"), qpos_adr(&env, "obj_slidey"));
    env.data_mut().qpos_mut()[sy] = 0.0;
    env.data_mut().qpos_mut()[sx] = 0.0799;
    env.data_mut().kinematics().unwrap();
    assert!(env.task_achieved());
    env.data_mut().qpos_mut()[sx] = 0.0801;
    env.data_mut().kinematics().unwrap();
    assert!(!env.task_achieved());
}

#[test]
fn striker_ball_on_goal_gives_task_reward() {
    for (dist, expect) in [(0.0, 1.0), (0.06, 1.0), (0.1, 0.0), (0.3, 0.0)] {
        let (mut env, mut obs) = env(Task::Striker, 11);
        let g = env.positions().goal;
        let b = env.positions().object;
        // Offset toward the ball's start: the open side of the fence.
        let (dx, dy) = (b[0] - g[0], b[1] - g[1]);
        let n = (dx * dx + dy * dy).sqrt();
        let (sx, sy) = (qpos_adr(&env, "obj_slidex"), qpos_adr(&env, "obj_slidey"));
        // The ball body sits at world (0, 0) with zero slides.
        env.data_mut().qpos_mut()[sx] = g[0] + dist * dx / n;
        env.data_mut().qpos_mut()[sy] = g[1] + dist * dy / n;
        env.data_mut().forward().unwrap();
        let s = env.step(&[0.0; 7], &mut obs).unwrap();
        assert_eq!(s.task_reward, expect, "distance {dist}");
    }
}

#[test]
fn thrower_ball_on_box_floor_not_on_table() {
    // (dx, z): on the box floor; on the table just beside the box; held above the floor.
    for (dx, z, expect) in [(0.0, -0.289, 1.0), (0.03, -0.289, 1.0), (0.13, -0.292, 0.0), (0.0, -0.15, 0.0)] {
        let (mut env, mut obs) = env(Task::Thrower, 5);
        let g = env.positions().goal;
        let (q, v) = (qpos_adr(&env, "ball_free"), dof_adr(&env, "ball_free"));
        let d = env.data_mut();
        d.qpos_mut()[q..q + 7].copy_from_slice(&[g[0] + dx, g[1], z, 1.0, 0.0, 0.0, 0.0]);
        d.qvel_mut()[v..v + 6].fill(0.0);
        d.forward().unwrap();
        let s = env.step(&[0.0; 7], &mut obs).unwrap();
        let ball = env.positions().object;
        assert_eq!(s.task_reward, expect, "dx {dx} z {z}: ball now {ball:?}, goal {g:?}");
        if expect == 0.0 && z < -0.2 {
            // Resting on the table: the height alone nearly matches the box floor.
            assert!((ball[2] + 0.2934).abs() < 0.003, "{ball:?}");
        }
    }
}

#[test]
fn striker_goal_stays_fixed() {
    let (mut env, mut obs) = env(Task::Striker, 2);
    let goal0 = env.positions().goal;
    let obs_goal0 = obs[20..23].to_vec();
    for _ in 0..100 {
        env.step(&[0.0; 7], &mut obs).unwrap();
        assert_eq!(env.positions().goal, goal0);
        assert_eq!(&obs[20..23], &obs_goal0[..]);
    }
    // Striking hard does not move it either.
    for i in 0..99 {
        let a = if i % 20 < 10 { [3.0; 7] } else { [-3.0; 7] };
        env.step(&a, &mut obs).unwrap();
        assert_eq!(env.positions().goal, goal0);
    }
}

#[test]
fn thrower_ball_settles_into_basket() {
    let (mut env, mut obs) = env(Task::Thrower, 4);
    let mut max_speed_late = 0.0f64;
    for t in 0..100 {
        env.step(&[0.0; 7], &mut obs).unwrap();
        let (ball, hand) = (env.positions().object, env.positions().hand);
        // The ball stays in the basket, which hangs below the wrist.
        assert!(ball[2] > 0.15 && ball[2] < 0.29, "t {t}: ball {ball:?}");
        let d = ((ball[0] - hand[0]).powi(2) + (ball[1] - hand[1]).powi(2) + (ball[2] - hand[2]).powi(2)).sqrt();
        assert!(d < 0.2, "t {t}: ball {ball:?} hand {hand:?}");
        if t >= 20 {
            let v = env.data().qvel();
            let q = dof_adr(&env, "ball_free");
            max_speed_late = max_speed_late.max((v[q].powi(2) + v[q + 1].powi(2) + v[q + 2].powi(2)).sqrt());
        }
    }
    // Settled: it slides slowly in the frictionless basket, it does not bounce out.
    assert!(max_speed_late < 0.5, "{max_speed_late}");
    assert!(!env.task_achieved());
}

/// The start pool's region check and the reset's draws agree: 300 fresh random starts of each
/// task all pass it, and the models' bases are the ones TASKS.md §6 states.
#[test]
fn random_starts_lie_in_the_start_pools_region() {
    use trgail_actor::tasks::StartPool;
    let nominal = |task| match task {
        Task::Pusher => [0.45, -0.05],
        Task::Striker => [0.0, 0.0],
        Task::Thrower => [0.575, 0.5],
    };
    for task in Task::ALL {
        let (mut e, _) = env(task, 11);
        let base = e.task_model().start_base();
        assert!((base[0] - nominal(task)[0]).abs() < 1e-9 && (base[1] - nominal(task)[1]).abs() < 1e-9, "{task}: base {base:?}");
        let mut obs = [0.0f32; OBS_DIM];
        let starts: Vec<[f32; OBS_DIM]> = (0..300).map(|_| {
            e.reset(&mut obs).unwrap();
            obs
        }).collect();
        StartPool::from_first_observations(e.task_model(), starts.iter().map(|o| o.as_slice()), 1.0)
            .unwrap_or_else(|err| panic!("{task}: {err}"));
    }
}

/// A start pool puts every task's randomized body (Pusher's object, the others' goal) where a
/// demonstration's first observation had it, with the rest of the state as a fresh reset;
/// without a pool the same seed gives the same random starts as before.
#[test]
fn demo_starts_reproduce_the_demonstrations_start_draws() {
    use std::sync::Arc;
    use trgail_actor::tasks::StartPool;
    for task in Task::ALL {
        let demos: Vec<[f32; OBS_DIM]> = (0..3).map(|s| env(task, 100 + s).1).collect();
        let (mut e, plain) = env(task, 7);
        let pool = StartPool::from_first_observations(e.task_model(), demos.iter().map(|o| o.as_slice()), 1.0).unwrap();
        let mut replay = ArmEnv::new(e.task_model().clone(), 7).unwrap();
        let mut obs = [0.0f32; OBS_DIM];
        replay.reset(&mut obs).unwrap();
        assert_eq!(obs, plain, "{task}: a start pool changed nothing yet");
        replay.set_starts(Some(Arc::new(pool.clone())));
        let mut seen = std::collections::HashSet::new();
        for _ in 0..30 {
            replay.reset(&mut obs).unwrap();
            let xy = task.start_xy(&obs);
            let i = demos.iter().position(|d| {
                let want = task.start_xy(d);
                (want[0] - xy[0]).abs() < 1e-6 && (want[1] - xy[1]).abs() < 1e-6
            });
            let i = i.unwrap_or_else(|| panic!("{task}: start {xy:?} is none of the demos'"));
            // The fixed parts of the start (goal or object, arm pose) are the demo's too.
            for k in (0..7).chain(14..OBS_DIM) {
                assert!((obs[k] - demos[i][k]).abs() < 1e-5, "{task}: obs[{k}] {} vs {}", obs[k], demos[i][k]);
            }
            seen.insert(i);
        }
        assert_eq!(seen.len(), 3, "{task}: the pool's draws are all used");
        e.reset(&mut obs).unwrap();
        assert!(demos.iter().all(|d| task.start_xy(d) != task.start_xy(&obs)), "{task}: the poolless env kept random starts");
    }
}
