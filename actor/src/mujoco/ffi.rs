//! Raw declarations of the C shim (`csrc/shim.c`). No policy here: the safe
//! wrapper in the parent module is the only user.

use std::os::raw::{c_char, c_int, c_uchar};

/// Opaque `mjModel`.
#[repr(C)]
pub struct MjModel {
    _private: [u8; 0],
}

/// Opaque `mjData`.
#[repr(C)]
pub struct MjData {
    _private: [u8; 0],
}

/// Mirror of the shim's `TrgModelInfo`: sizes and read-only arrays owned by the model.
#[repr(C)]
pub struct ModelInfo {
    pub nq: c_int,
    pub nv: c_int,
    pub nu: c_int,
    pub nbody: c_int,
    pub njnt: c_int,
    pub ngeom: c_int,
    pub nmocap: c_int,
    pub timestep: f64,
    pub gravity: *const f64,
    pub actuator_ctrlrange: *const f64,
    pub actuator_ctrllimited: *const c_uchar,
    pub actuator_trnid: *const c_int,
    pub jnt_type: *const c_int,
    pub jnt_qposadr: *const c_int,
    pub jnt_dofadr: *const c_int,
    pub jnt_bodyid: *const c_int,
    pub jnt_limited: *const c_uchar,
    pub jnt_range: *const f64,
    pub body_mocapid: *const c_int,
    pub body_jntnum: *const c_int,
    pub body_jntadr: *const c_int,
    pub body_mass: *const f64,
    pub geom_bodyid: *const c_int,
}

/// Mirror of the shim's `TrgDataPtrs`: mutable state arrays owned by one `mjData`.
#[repr(C)]
pub struct DataPtrs {
    pub qpos: *mut f64,
    pub qvel: *mut f64,
    pub ctrl: *mut f64,
    pub xpos: *mut f64,
    pub mocap_pos: *mut f64,
    pub mocap_quat: *mut f64,
}

/// `mjtObj` values used with `mj_name2id`.
pub const MJOBJ_BODY: c_int = 1;
/// `mjOBJ_JOINT`.
pub const MJOBJ_JOINT: c_int = 3;
/// `mjOBJ_GEOM`.
pub const MJOBJ_GEOM: c_int = 5;
/// `mjOBJ_ACTUATOR`.
pub const MJOBJ_ACTUATOR: c_int = 19;

extern "C" {
    pub fn trg_install_handlers();
    pub fn trg_last_error() -> *const c_char;
    pub fn trg_take_warning(buf: *mut c_char, n: c_int) -> c_int;
    pub fn trg_load_xml_file(
        path: *const c_char,
        err: *mut c_char,
        errlen: c_int,
        out: *mut *mut MjModel,
    ) -> c_int;
    pub fn trg_load_xml_string(
        name: *const c_char,
        xml: *const c_char,
        len: c_int,
        err: *mut c_char,
        errlen: c_int,
        out: *mut *mut MjModel,
    ) -> c_int;
    pub fn trg_delete_model(m: *mut MjModel);
    pub fn trg_make_data(m: *const MjModel, out: *mut *mut MjData) -> c_int;
    pub fn trg_delete_data(d: *mut MjData);
    pub fn trg_step(m: *const MjModel, d: *mut MjData, nstep: c_int) -> c_int;
    pub fn trg_forward(m: *const MjModel, d: *mut MjData) -> c_int;
    pub fn trg_kinematics(m: *const MjModel, d: *mut MjData) -> c_int;
    pub fn trg_reset(m: *const MjModel, d: *mut MjData) -> c_int;
    pub fn trg_name2id(m: *const MjModel, kind: c_int, name: *const c_char) -> c_int;
    pub fn trg_model_info(m: *const MjModel, out: *mut ModelInfo);
    pub fn trg_data_ptrs(d: *mut MjData, out: *mut DataPtrs);
    pub fn trg_has_contact(d: *const MjData, g1: c_int, g2: c_int) -> c_int;
    pub fn trg_ncon(d: *const MjData) -> c_int;
    pub fn trg_warning_total(d: *const MjData) -> c_int;
}
