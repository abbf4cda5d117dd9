//! `ArmEnv`: one seeded episode loop of a task over one MuJoCo `Data`.

use crate::mujoco::Data;
use crate::tasks::reward::{self, StrikerMemory, ThrowerMemory};
use crate::tasks::{StartPool, Task, TaskModel, ACT_DIM, EPISODE_STEPS, FRAME_SKIP, OBS_DIM};
use crate::EnvError;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;

/// What one policy step produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome {
    /// 1 when the task condition holds after the step, else 0.
    pub task_reward: f32,
    /// The task's dense reward (TASKS.md §7), after the step.
    pub dense_reward: f32,
    /// The episode ended by reaching a terminal state (never, for these tasks).
    pub terminated: bool,
    /// The episode ended at the step limit.
    pub truncated: bool,
}

impl StepOutcome {
    /// Whether the episode is over.
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// World positions of the three observed bodies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Positions {
    /// Hand body origin.
    pub hand: [f64; 3],
    /// Object (or ball) body origin.
    pub object: [f64; 3],
    /// Goal body origin.
    pub goal: [f64; 3],
}

#[derive(Debug, Clone, Copy)]
enum Memory {
    None,
    Striker(StrikerMemory),
    Thrower(ThrowerMemory),
}

/// One environment: deterministic given its seed and the actions it receives.
#[derive(Debug)]
pub struct ArmEnv {
    tm: Arc<TaskModel>,
    data: Data,
    rng: ChaCha8Rng,
    t: u32,
    memory: Memory,
    warnings: u32,
    starts: Option<Arc<StartPool>>,
}

impl ArmEnv {
    /// A new environment; call [`ArmEnv::reset`] before stepping.
    pub fn new(tm: Arc<TaskModel>, seed: u64) -> Result<ArmEnv, EnvError> {
        let data = Data::new(tm.model.clone())?;
        Ok(ArmEnv {
            tm,
            data,
            rng: ChaCha8Rng::seed_from_u64(seed),
            t: 0,
            memory: Memory::None,
            warnings: 0,
            starts: None,
        })
    }

    /// Starts a fraction of the coming episodes from `pool`'s draws (see [`StartPool`]);
    /// `None`: every episode from the task's own random start (the default).
    pub fn set_starts(&mut self, pool: Option<Arc<StartPool>>) {
        self.starts = pool;
    }

    /// The bound task model.
    pub fn task_model(&self) -> &Arc<TaskModel> {
        &self.tm
    }

    /// Steps taken in the current episode.
    pub fn t(&self) -> u32 {
        self.t
    }

    /// Starts a new episode from a random start state (or a start pool's draw); writes the
    /// first observation. obs: [23] f32.
    pub fn reset(&mut self, obs: &mut [f32]) -> Result<(), EnvError> {
        let drawn = self.starts.as_ref().and_then(|p| p.pick(&mut self.rng));
        crate::tasks::randomize_start(&self.tm, &mut self.data, &mut self.rng, drawn)?;
        self.t = 0;
        self.warnings = 0;
        self.memory = match self.tm.task {
            Task::Pusher => Memory::None,
            Task::Striker => Memory::Striker(StrikerMemory::default()),
            Task::Thrower => Memory::Thrower(ThrowerMemory::default()),
        };
        self.observe(obs);
        Ok(())
    }

    /// Applies `action` (clipped to the control range) for [`FRAME_SKIP`]
    /// MuJoCo steps and writes the next observation. action: [7], obs: [23].
    /// Non-finite action values are an error and leave the state untouched.
    pub fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<StepOutcome, EnvError> {
        if action.len() != ACT_DIM {
            return Err(EnvError::BadAction(format!("expected {ACT_DIM} values, got {}", action.len())));
        }
        if let Some(i) = action.iter().position(|a| !a.is_finite()) {
            return Err(EnvError::BadAction(format!("component {i} is {}", action[i])));
        }
        let mut applied = [0.0f64; ACT_DIM];
        for k in 0..ACT_DIM {
            applied[k] = self.tm.clip(k, action[k] as f64);
            let act = self.tm.arm_actuator[k];
            self.data.ctrl_mut()[act] = applied[k];
        }
        self.data.step(FRAME_SKIP)?;
        // mj_step leaves body positions at the start of its last substep:
        // bring them to the post-step state the observation and rewards use.
        self.data.kinematics()?;
        self.note_warnings();
        self.t += 1;
        let p = self.positions();
        let dense = match &mut self.memory {
            Memory::None => reward::pusher(p.object, p.goal, p.hand, &applied),
            Memory::Striker(m) => reward::striker(m, p.object, p.goal, p.hand, &applied),
            Memory::Thrower(m) => reward::thrower(m, p.object, p.goal, &applied),
        };
        self.observe(obs);
        Ok(StepOutcome {
            task_reward: if self.task_achieved() { 1.0 } else { 0.0 },
            dense_reward: dense as f32,
            terminated: false,
            truncated: self.t >= EPISODE_STEPS,
        })
    }

    /// Whether the task condition (TASKS.md §10) holds in the current state.
    pub fn task_achieved(&self) -> bool {
        let p = self.positions();
        match self.tm.task {
            Task::Pusher | Task::Striker => reward::on_disc(p.object, p.goal),
            Task::Thrower => {
                let on_floor = match self.tm.ball_floor_geoms {
                    Some([ball, floor]) => self.data.has_contact(ball, floor),
                    None => p.object[2] <= reward::FLOOR_REST_HEIGHT,
                };
                reward::in_box(p.object, p.goal, on_floor)
            }
        }
    }

    /// Current world positions of hand, object and goal.
    pub fn positions(&self) -> Positions {
        Positions {
            hand: self.data.xpos(self.tm.hand),
            object: self.data.xpos(self.tm.object),
            goal: self.data.xpos(self.tm.goal),
        }
    }

    /// Writes the current observation: joint angles, joint velocities, hand,
    /// object and goal positions. obs: [23] f32.
    pub fn observe(&self, obs: &mut [f32]) {
        debug_assert_eq!(obs.len(), OBS_DIM);
        let (qpos, qvel) = (self.data.qpos(), self.data.qvel());
        for k in 0..ACT_DIM {
            obs[k] = qpos[self.tm.arm_qpos[k]] as f32;
            obs[ACT_DIM + k] = qvel[self.tm.arm_dof[k]] as f32;
        }
        let p = self.positions();
        for (i, xyz) in [p.hand, p.object, p.goal].iter().enumerate() {
            for c in 0..3 {
                obs[2 * ACT_DIM + 3 * i + c] = xyz[c] as f32;
            }
        }
    }

    /// The simulation state, for inspection.
    pub fn data(&self) -> &Data {
        &self.data
    }

    /// The simulation state, for tests and tools that set up situations by hand.
    /// Call `kinematics()` or `forward()` on it afterwards.
    pub fn data_mut(&mut self) -> &mut Data {
        &mut self.data
    }

    fn note_warnings(&mut self) {
        let total = self.data.warning_total();
        if total > self.warnings {
            tracing::warn!(
                task = self.tm.task.name(),
                step = self.t,
                "MuJoCo raised {} warning(s) (unstable simulation; MuJoCo reset the state)",
                total - self.warnings
            );
            self.warnings = total;
        }
    }
}
