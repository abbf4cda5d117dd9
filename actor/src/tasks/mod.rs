//! The three arm tasks (Pusher, Striker, Thrower): their embedded models,
//! name bindings, rewards and reset distributions, as ../shared/TASKS.md
//! specifies (its §10 decisions: Gymnasium-style body-origin observations,
//! rewards after the physics step, Striker's goal fixed in place).

mod task_model;
mod reset;
mod starts;
pub mod reward;

pub use task_model::{GoalPlacement, TaskModel};
pub use reset::randomize as randomize_start;
pub use starts::StartPool;

use crate::EnvError;
use std::fmt;
use std::str::FromStr;

/// Observation size of every task: 7 joint angles, 7 joint velocities,
/// hand xyz, object xyz, goal xyz.
pub const OBS_DIM: usize = 23;
/// Action size of every task: 7 joint torques.
pub const ACT_DIM: usize = 7;
/// Policy steps per episode (never terminated early, always truncated here).
pub const EPISODE_STEPS: u32 = 100;
/// MuJoCo steps per policy step.
pub const FRAME_SKIP: u32 = 5;

/// Arm joint names in observation / action order.
pub const ARM_JOINTS: [&str; ACT_DIM] = [
    "r_shoulder_pan_joint",
    "r_shoulder_lift_joint",
    "r_upper_arm_roll_joint",
    "r_elbow_flex_joint",
    "r_forearm_roll_joint",
    "r_wrist_flex_joint",
    "r_wrist_roll_joint",
];

/// One of the three tasks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Task {
    /// Push a cylinder onto a goal disc.
    Pusher,
    /// Strike a ball into a fenced goal.
    Striker,
    /// Throw a ball into a box.
    Thrower,
}

impl Task {
    /// All tasks, in table order.
    pub const ALL: [Task; 3] = [Task::Pusher, Task::Striker, Task::Thrower];

    /// Lower-case name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Task::Pusher => "pusher",
            Task::Striker => "striker",
            Task::Thrower => "thrower",
        }
    }

    /// The project's own MJCF model of this task, embedded in the binary.
    pub fn embedded_xml(self) -> &'static str {
        match self {
            Task::Pusher => include_str!("../../assets/pusher.xml"),
            Task::Striker => include_str!("../../assets/striker.xml"),
            Task::Thrower => include_str!("../../assets/thrower.xml"),
        }
    }

    /// Body whose frame origin is the observation's "hand".
    pub fn hand_body(self) -> &'static str {
        match self {
            Task::Pusher | Task::Striker => "tips_arm",
            Task::Thrower => "r_wrist_roll_link",
        }
    }

    /// Body of the manipulated object.
    pub fn object_body(self) -> &'static str {
        match self {
            Task::Pusher | Task::Striker => "object",
            Task::Thrower => "ball",
        }
    }

    /// Uniform half-width of the arm joint velocity noise at reset.
    pub fn arm_qvel_noise(self) -> f64 {
        match self {
            Task::Striker => 0.1,
            Task::Pusher | Task::Thrower => 0.005,
        }
    }
}

impl fmt::Display for Task {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Task {
    type Err = EnvError;
    fn from_str(s: &str) -> Result<Task, EnvError> {
        Task::ALL
            .into_iter()
            .find(|t| t.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| EnvError::UnknownTask(s.to_string()))
    }
}
