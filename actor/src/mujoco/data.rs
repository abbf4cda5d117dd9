//! `Data`: one simulation state (`mjData`) over a shared [`Model`].

use super::{check, ffi, MjError, Model};
use std::ptr::NonNull;
use std::sync::Arc;

/// The mutable simulation state of one environment.
///
/// Holds an `Arc<Model>`, so the model outlives every state made from it.
pub struct Data {
    raw: NonNull<ffi::MjData>,
    ptrs: ffi::DataPtrs,
    model: Arc<Model>,
}

// SAFETY: an mjData is a self-contained heap buffer; MuJoCo keeps no
// thread-affine state in it, so moving it (and the pointers into it) to
// another thread is sound. The shared mjModel it reads is Sync (see Model).
// Data is deliberately not Sync: every simulation call mutates the buffer,
// and `&Data` methods read arrays that a concurrent `&mut` call would write.
unsafe impl Send for Data {}

impl Data {
    /// Allocates a state for `model`, at the model's reference configuration.
    pub fn new(model: Arc<Model>) -> Result<Data, MjError> {
        let mut out: *mut ffi::MjData = std::ptr::null_mut();
        // SAFETY: the model is valid; `out` is writable.
        let rc = unsafe { ffi::trg_make_data(model.raw(), &mut out) };
        check(rc, "mj_makeData")?;
        let raw = NonNull::new(out).ok_or_else(|| MjError::Runtime {
            call: "mj_makeData",
            message: "allocation failed".into(),
        })?;
        let mut ptrs = std::mem::MaybeUninit::<ffi::DataPtrs>::uninit();
        // SAFETY: `raw` is valid; the shim fills every field.
        let ptrs = unsafe {
            ffi::trg_data_ptrs(raw.as_ptr(), ptrs.as_mut_ptr());
            ptrs.assume_init()
        };
        Ok(Data { raw, ptrs, model })
    }

    /// The model this state belongs to.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Generalized positions, `[nq]`.
    pub fn qpos(&self) -> &[f64] {
        self.array(self.ptrs.qpos, self.model.nq())
    }
    /// Generalized positions, mutable.
    pub fn qpos_mut(&mut self) -> &mut [f64] {
        self.array_mut(self.ptrs.qpos, self.model.nq())
    }
    /// Generalized velocities, `[nv]`.
    pub fn qvel(&self) -> &[f64] {
        self.array(self.ptrs.qvel, self.model.nv())
    }
    /// Generalized velocities, mutable.
    pub fn qvel_mut(&mut self) -> &mut [f64] {
        self.array_mut(self.ptrs.qvel, self.model.nv())
    }
    /// Controls, `[nu]`.
    pub fn ctrl(&self) -> &[f64] {
        self.array(self.ptrs.ctrl, self.model.nu())
    }
    /// Controls, mutable.
    pub fn ctrl_mut(&mut self) -> &mut [f64] {
        self.array_mut(self.ptrs.ctrl, self.model.nu())
    }
    /// World position of body `b`'s frame origin (as of the last kinematics pass).
    pub fn xpos(&self, b: usize) -> [f64; 3] {
        let x = &self.array(self.ptrs.xpos, 3 * self.model.nbody())[3 * b..3 * b + 3];
        [x[0], x[1], x[2]]
    }
    /// Sets the pose of mocap body `mocap`: position and unit quaternion (w, x, y, z).
    pub fn set_mocap(&mut self, mocap: usize, pos: [f64; 3], quat: [f64; 4]) {
        let n = self.model.nmocap();
        self.array_mut(self.ptrs.mocap_pos, 3 * n)[3 * mocap..3 * mocap + 3].copy_from_slice(&pos);
        self.array_mut(self.ptrs.mocap_quat, 4 * n)[4 * mocap..4 * mocap + 4].copy_from_slice(&quat);
    }

    /// Advances the simulation by `n` timesteps (`mj_step`).
    pub fn step(&mut self, n: u32) -> Result<(), MjError> {
        // SAFETY: model and data are valid and belong together.
        let rc = unsafe { ffi::trg_step(self.model.raw(), self.raw.as_ptr(), n as i32) };
        check(rc, "mj_step")
    }
    /// Full forward dynamics without integration (`mj_forward`).
    pub fn forward(&mut self) -> Result<(), MjError> {
        // SAFETY: as in `step`.
        let rc = unsafe { ffi::trg_forward(self.model.raw(), self.raw.as_ptr()) };
        check(rc, "mj_forward")
    }
    /// Forward kinematics only: updates body positions from `qpos` (`mj_kinematics`).
    pub fn kinematics(&mut self) -> Result<(), MjError> {
        // SAFETY: as in `step`.
        let rc = unsafe { ffi::trg_kinematics(self.model.raw(), self.raw.as_ptr()) };
        check(rc, "mj_kinematics")
    }
    /// Resets the state to the model defaults (`mj_resetData`).
    pub fn reset(&mut self) -> Result<(), MjError> {
        // SAFETY: as in `step`.
        let rc = unsafe { ffi::trg_reset(self.model.raw(), self.raw.as_ptr()) };
        check(rc, "mj_resetData")
    }

    /// Whether the contact list of the last collision pass has a contact between geoms `g1` and `g2`.
    pub fn has_contact(&self, g1: usize, g2: usize) -> bool {
        // SAFETY: data is valid; the shim reads only the first `ncon` contacts.
        unsafe { ffi::trg_has_contact(self.raw.as_ptr(), g1 as i32, g2 as i32) != 0 }
    }
    /// Number of active contacts.
    pub fn ncon(&self) -> usize {
        // SAFETY: data is valid.
        unsafe { ffi::trg_ncon(self.raw.as_ptr()) as usize }
    }
    /// Total number of MuJoCo warnings raised on this state since the last reset
    /// (bad qacc, full contact buffer, ...). MuJoCo resets the state itself on bad numbers.
    pub fn warning_total(&self) -> u32 {
        // SAFETY: data is valid.
        unsafe { ffi::trg_warning_total(self.raw.as_ptr()) as u32 }
    }

    fn array(&self, ptr: *mut f64, n: usize) -> &[f64] {
        if n == 0 || ptr.is_null() {
            return &[];
        }
        // SAFETY: `ptr` points into this mjData's buffer with `n` elements
        // (sizes from the same model); the borrow of self keeps it alive and
        // `&self` excludes concurrent mutation.
        unsafe { std::slice::from_raw_parts(ptr, n) }
    }

    fn array_mut(&mut self, ptr: *mut f64, n: usize) -> &mut [f64] {
        if n == 0 || ptr.is_null() {
            return &mut [];
        }
        // SAFETY: as in `array`; `&mut self` makes the borrow exclusive.
        unsafe { std::slice::from_raw_parts_mut(ptr, n) }
    }
}

impl Drop for Data {
    fn drop(&mut self) {
        // SAFETY: we own the data; the model is still alive (we hold an Arc).
        unsafe { ffi::trg_delete_data(self.raw.as_ptr()) };
    }
}

impl std::fmt::Debug for Data {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Data").field("model", &self.model.source()).finish()
    }
}
