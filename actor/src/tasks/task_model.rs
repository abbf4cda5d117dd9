//! `TaskModel`: a loaded MuJoCo model bound to a task by element names.
//!
//! Everything the environment touches (observation, rewards, reset) is found
//! here by name, so any MJCF file with the task's body and joint names works
//! (TASKS.md §10), e.g. Gymnasium's `pusher.xml` for the Pusher task.

use super::{Task, ACT_DIM, ARM_JOINTS};
use crate::mujoco::{Data, JointType, Model, ObjKind};
use crate::EnvError;
use std::path::Path;
use std::sync::Arc;

/// How the task's goal is positioned at reset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GoalPlacement {
    /// A mocap body: pose written directly, never moved by physics (our Striker).
    Mocap {
        /// Mocap index.
        mocap: usize,
    },
    /// A free joint: position and orientation written into qpos (gym's Striker).
    Free {
        /// First qpos index of the free joint.
        qpos: usize,
        /// First dof index.
        dof: usize,
    },
    /// Two slide joints `goal_slidex`/`goal_slidey` (Pusher, Thrower); yaw is not settable.
    Slides {
        /// qpos index of `goal_slidex`.
        x: usize,
        /// qpos index of `goal_slidey`.
        y: usize,
        /// World xy of the goal body with both slides at 0.
        base: [f64; 2],
    },
}

/// A model plus the indices the task needs, shared read-only by all envs.
#[derive(Debug)]
pub struct TaskModel {
    /// The task this model is bound to.
    pub task: Task,
    /// The compiled model.
    pub model: Arc<Model>,
    /// qpos index of each arm joint, in [`ARM_JOINTS`] order.
    pub arm_qpos: [usize; ACT_DIM],
    /// dof index of each arm joint.
    pub arm_dof: [usize; ACT_DIM],
    /// Actuator (ctrl index) driving each arm joint.
    pub arm_actuator: [usize; ACT_DIM],
    /// Lower control limit per action component.
    pub ctrl_lo: [f64; ACT_DIM],
    /// Upper control limit per action component.
    pub ctrl_hi: [f64; ACT_DIM],
    /// Body ids of hand, object and goal.
    pub hand: usize,
    /// Object body id.
    pub object: usize,
    /// Goal body id.
    pub goal: usize,
    /// qpos indices of `obj_slidex`, `obj_slidey` (Pusher, Striker).
    pub object_slides: Option<[usize; 2]>,
    /// World xy of the object body with its slides at 0 (Pusher, Striker).
    pub object_base: Option<[f64; 2]>,
    /// How the goal is placed.
    pub goal_placement: GoalPlacement,
    /// Geom ids of the Thrower ball and box floor plate, when the model names them.
    pub ball_floor_geoms: Option<[usize; 2]>,
}

impl TaskModel {
    /// The world xy that the reset's draw offsets (TASKS.md §6) are taken from: Pusher's
    /// object and Thrower's goal with their slides at 0; Striker's goal is drawn in world
    /// coordinates (0, 0).
    pub fn start_base(&self) -> [f64; 2] {
        match (self.task, self.goal_placement) {
            (Task::Pusher, _) => self.object_base.unwrap_or([0.0; 2]),
            (Task::Thrower, GoalPlacement::Slides { base, .. }) => base,
            _ => [0.0; 2],
        }
    }

    /// Loads the task's embedded model, or the MJCF file at `path`.
    pub fn load(task: Task, path: Option<&Path>) -> Result<Arc<TaskModel>, EnvError> {
        let model = match path {
            Some(p) => Model::from_file(p)?,
            None => Model::from_xml_str(&format!("{}.xml", task.name()), task.embedded_xml())?,
        };
        Ok(Arc::new(Self::bind(task, Arc::new(model))?))
    }

    /// Binds an already loaded model to `task`, resolving every name it needs.
    pub fn bind(task: Task, model: Arc<Model>) -> Result<TaskModel, EnvError> {
        let b = Binder { task, model: &model };
        let mut arm_qpos = [0; ACT_DIM];
        let mut arm_dof = [0; ACT_DIM];
        let mut arm_actuator = [0; ACT_DIM];
        let mut ctrl_lo = [0.0; ACT_DIM];
        let mut ctrl_hi = [0.0; ACT_DIM];
        for (k, name) in ARM_JOINTS.iter().enumerate() {
            let j = b.joint_of_type(name, JointType::Hinge)?;
            arm_qpos[k] = model.jnt_qposadr(j);
            arm_dof[k] = model.jnt_dofadr(j);
            let act = (0..model.nu())
                .find(|&a| model.actuator_joint(a) == Some(j))
                .ok_or_else(|| b.bad(format!("no actuator drives joint {name:?}")))?;
            let [lo, hi] = model
                .actuator_ctrlrange(act)
                .ok_or_else(|| b.bad(format!("the actuator of {name:?} has no ctrlrange")))?;
            arm_actuator[k] = act;
            ctrl_lo[k] = lo;
            ctrl_hi[k] = hi;
        }
        let hand = b.id(ObjKind::Body, task.hand_body())?;
        let object = b.id(ObjKind::Body, task.object_body())?;
        let goal = b.id(ObjKind::Body, "goal")?;
        let object_slides = match task {
            Task::Pusher | Task::Striker => Some([
                model.jnt_qposadr(b.joint_of_type("obj_slidex", JointType::Slide)?),
                model.jnt_qposadr(b.joint_of_type("obj_slidey", JointType::Slide)?),
            ]),
            Task::Thrower => {
                let joints = model.body_joints(object);
                if joints.len() != 1 || model.jnt_type(joints.start) != JointType::Free {
                    return Err(b.bad("the ball body needs exactly one free joint".into()));
                }
                None
            }
        };
        let goal_placement = b.goal_placement(goal)?;
        let object_base = object_slides.map(|slides| b.body_xy_at_zero(object, &slides)).transpose()?;
        if task != Task::Striker && !matches!(goal_placement, GoalPlacement::Slides { .. }) {
            return Err(b.bad("the goal needs slide joints goal_slidex and goal_slidey".into()));
        }
        let ball_floor_geoms = match task {
            Task::Thrower => match (model.id(ObjKind::Geom, "ball"), model.id(ObjKind::Geom, "goal_floor")) {
                (Some(ball), Some(floor)) => Some([ball, floor]),
                _ => None,
            },
            _ => None,
        };
        Ok(TaskModel {
            task,
            model: model.clone(),
            arm_qpos,
            arm_dof,
            arm_actuator,
            ctrl_lo,
            ctrl_hi,
            hand,
            object,
            goal,
            object_slides,
            object_base,
            goal_placement,
            ball_floor_geoms,
        })
    }

    /// Clips one action component to its control range.
    pub fn clip(&self, k: usize, a: f64) -> f64 {
        a.clamp(self.ctrl_lo[k], self.ctrl_hi[k])
    }
}

/// Name resolution with errors that name the model, task and missing element.
struct Binder<'a> {
    task: Task,
    model: &'a Arc<Model>,
}

impl Binder<'_> {
    fn id(&self, kind: ObjKind, name: &str) -> Result<usize, EnvError> {
        self.model.id(kind, name).ok_or_else(|| EnvError::MissingName {
            model: self.model.source().to_string(),
            task: self.task.name(),
            kind: kind.as_str(),
            name: name.to_string(),
        })
    }

    fn joint_of_type(&self, name: &str, want: JointType) -> Result<usize, EnvError> {
        let j = self.id(ObjKind::Joint, name)?;
        let got = self.model.jnt_type(j);
        if got != want {
            return Err(self.bad(format!("joint {name:?} is {got:?}, expected {want:?}")));
        }
        Ok(j)
    }

    fn bad(&self, reason: String) -> EnvError {
        EnvError::BadModel {
            model: self.model.source().to_string(),
            task: self.task.name(),
            reason,
        }
    }

    fn goal_placement(&self, goal: usize) -> Result<GoalPlacement, EnvError> {
        let m = self.model;
        if let Some(mocap) = m.body_mocap(goal) {
            return Ok(GoalPlacement::Mocap { mocap });
        }
        let joints = m.body_joints(goal);
        if joints.len() == 1 && m.jnt_type(joints.start) == JointType::Free {
            let j = joints.start;
            return Ok(GoalPlacement::Free {
                qpos: m.jnt_qposadr(j),
                dof: m.jnt_dofadr(j),
            });
        }
        let (Some(jx), Some(jy)) = (m.id(ObjKind::Joint, "goal_slidex"), m.id(ObjKind::Joint, "goal_slidey"))
        else {
            return Err(self.bad(
                "the goal body must be a mocap body, have a free joint, or have slide joints goal_slidex and goal_slidey"
                    .into(),
            ));
        };
        let slides = [m.jnt_qposadr(jx), m.jnt_qposadr(jy)];
        Ok(GoalPlacement::Slides {
            x: slides[0],
            y: slides[1],
            base: self.body_xy_at_zero(goal, &slides)?,
        })
    }

    /// World xy of `body` with the slide joints at qpos indices `slides` at zero: one
    /// kinematics pass at qpos0.
    fn body_xy_at_zero(&self, body: usize, slides: &[usize; 2]) -> Result<[f64; 2], EnvError> {
        let mut data = Data::new(self.model.clone())?;
        for &q in slides {
            data.qpos_mut()[q] = 0.0;
        }
        data.kinematics()?;
        let p = data.xpos(body);
        Ok([p[0], p[1]])
    }
}
