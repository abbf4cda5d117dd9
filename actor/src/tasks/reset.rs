//! Reset distributions (TASKS.md §6), written into a fresh `Data`.

use super::{GoalPlacement, Task, TaskModel};
use crate::mujoco::Data;
use crate::EnvError;
use rand::Rng;

/// Striker ball start, world xy.
pub const STRIKER_BALL_XY: [f64; 2] = [0.5, -0.175];
/// Goal heights: Pusher/Striker disc body, Thrower box body.
const STRIKER_GOAL_Z: f64 = -0.323;

/// Where each task draws its randomized body at reset (TASKS.md §6), as ([x lo, x hi],
/// [y lo, y hi]) offsets from [`TaskModel::start_base`]: Pusher's object and Thrower's goal
/// from their slides' zero, Striker's goal in world coordinates (base 0). Pusher's object
/// and Striker's goal are redrawn until they are more than 0.17 from the goal / the ball.
pub(super) fn draw_ranges(task: Task) -> ([f64; 2], [f64; 2]) {
    match task {
        Task::Pusher => ([-0.2, 0.2], [-0.3, 0.0]),
        Task::Striker => ([0.15, 0.7], [0.1, 1.0]),
        Task::Thrower => ([-0.3, 0.3], [-0.3, 0.3]),
    }
}

/// A uniform draw from `r` ([lo, hi)).
fn draw(rng: &mut impl Rng, r: [f64; 2]) -> f64 {
    rng.random_range(r[0]..r[1])
}

/// Resets `data` to a random start state of `tm.task` and runs `mj_forward`. With `drawn`,
/// the task's randomized body (see [`Task::start_xy`]) goes to that world xy instead of a
/// fresh draw; the arm's velocity noise is drawn either way.
pub fn randomize(tm: &TaskModel, data: &mut Data, rng: &mut impl Rng, drawn: Option<[f64; 2]>) -> Result<(), EnvError> {
    data.reset()?;
    for &q in &tm.arm_qpos {
        data.qpos_mut()[q] = 0.0;
    }
    let (rx, ry) = draw_ranges(tm.task);
    match tm.task {
        Task::Pusher => {
            let (ux, uy) = match (drawn, tm.object_base) {
                (Some(xy), Some(base)) => (xy[0] - base[0], xy[1] - base[1]),
                _ => loop {
                    let uy = draw(rng, ry);
                    let ux = draw(rng, rx);
                    if (ux * ux + uy * uy).sqrt() > 0.17 {
                        break (ux, uy);
                    }
                },
            };
            set_object_slides(tm, data, ux, uy);
            // The goal stays at its slides' zero (model default after reset).
        }
        Task::Striker => {
            set_object_slides(tm, data, STRIKER_BALL_XY[0], STRIKER_BALL_XY[1]);
            let (gx, gy) = match drawn {
                Some(xy) => (xy[0], xy[1]),
                None => loop {
                    let gx = draw(rng, rx);
                    let gy = draw(rng, ry);
                    if (gx - STRIKER_BALL_XY[0]).hypot(gy - STRIKER_BALL_XY[1]) > 0.17 {
                        break (gx, gy);
                    }
                },
            };
            // Yaw that turns the goal's local +y (the fence) along ball -> goal,
            // so the fence stands behind the goal and its opening faces the ball.
            let yaw = ((STRIKER_BALL_XY[0] - gx) / (gy - STRIKER_BALL_XY[1])).atan();
            place_goal(tm, data, [gx, gy, STRIKER_GOAL_Z], yaw);
        }
        Task::Thrower => {
            if let GoalPlacement::Slides { x, y, base } = tm.goal_placement {
                let (a, b) = match drawn {
                    Some(xy) => (xy[1] - base[1], xy[0] - base[0]),
                    None => (draw(rng, ry), draw(rng, rx)),
                };
                data.qpos_mut()[y] = a;
                data.qpos_mut()[x] = b;
            }
            // The ball keeps the model default pose (just above the basket).
        }
    }
    let noise = tm.task.arm_qvel_noise();
    for &v in &tm.arm_dof {
        data.qvel_mut()[v] = rng.random_range(-noise..noise);
    }
    data.forward()?;
    Ok(())
}

fn set_object_slides(tm: &TaskModel, data: &mut Data, x: f64, y: f64) {
    if let Some([sx, sy]) = tm.object_slides {
        data.qpos_mut()[sx] = x;
        data.qpos_mut()[sy] = y;
    }
}

/// Puts the goal body at world `pos` with rotation `yaw` about z (where the model allows it).
fn place_goal(tm: &TaskModel, data: &mut Data, pos: [f64; 3], yaw: f64) {
    let quat = [(yaw / 2.0).cos(), 0.0, 0.0, (yaw / 2.0).sin()];
    match tm.goal_placement {
        GoalPlacement::Mocap { mocap } => data.set_mocap(mocap, pos, quat),
        GoalPlacement::Free { qpos, dof } => {
            data.qpos_mut()[qpos..qpos + 3].copy_from_slice(&pos);
            data.qpos_mut()[qpos + 3..qpos + 7].copy_from_slice(&quat);
            data.qvel_mut()[dof..dof + 6].fill(0.0);
        }
        GoalPlacement::Slides { x, y, base } => {
            data.qpos_mut()[x] = pos[0] - base[0];
            data.qpos_mut()[y] = pos[1] - base[1];
        }
    }
}
