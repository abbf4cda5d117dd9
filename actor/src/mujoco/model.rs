//! `Model`: an owned, immutable `mjModel`.

use super::{drain_warning, ensure_handlers, ffi, last_error, MjError, LOAD_LOCK};
use std::ffi::CString;
use std::os::raw::c_char;
use std::path::Path;
use std::ptr::NonNull;

/// Kinds of named MuJoCo objects that can be looked up by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObjKind {
    /// A body.
    Body,
    /// A joint.
    Joint,
    /// A geom.
    Geom,
    /// An actuator.
    Actuator,
}

impl ObjKind {
    fn raw(self) -> i32 {
        match self {
            ObjKind::Body => ffi::MJOBJ_BODY,
            ObjKind::Joint => ffi::MJOBJ_JOINT,
            ObjKind::Geom => ffi::MJOBJ_GEOM,
            ObjKind::Actuator => ffi::MJOBJ_ACTUATOR,
        }
    }

    /// Lower-case name, for messages.
    pub fn as_str(self) -> &'static str {
        match self {
            ObjKind::Body => "body",
            ObjKind::Joint => "joint",
            ObjKind::Geom => "geom",
            ObjKind::Actuator => "actuator",
        }
    }
}

/// MuJoCo joint types (`mjtJoint`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointType {
    /// 7 qpos (position + quaternion), 6 dofs.
    Free,
    /// 4 qpos (quaternion), 3 dofs.
    Ball,
    /// 1 qpos, 1 dof, translation.
    Slide,
    /// 1 qpos, 1 dof, rotation.
    Hinge,
}

/// A compiled MuJoCo model. Immutable after loading.
pub struct Model {
    raw: NonNull<ffi::MjModel>,
    info: ffi::ModelInfo,
    source: String,
}

// SAFETY: after loading, the wrapper never mutates the mjModel: every MuJoCo
// call that receives it takes `const mjModel*`, and MuJoCo's simulation
// functions only read the model. Concurrent reads from several threads (one
// mjData each) are MuJoCo's documented multi-threading pattern. The pointers
// in `info` point into the model and live exactly as long as it.
unsafe impl Send for Model {}
// SAFETY: see above; shared references only ever read the model.
unsafe impl Sync for Model {}

impl Model {
    /// Loads and compiles an MJCF file.
    pub fn from_file(path: &Path) -> Result<Model, MjError> {
        if let Err(e) = std::fs::metadata(path) {
            return Err(MjError::Io {
                path: path.to_path_buf(),
                reason: e.to_string(),
            });
        }
        let cpath = CString::new(path.to_string_lossy().as_bytes())
            .map_err(|_| MjError::Nul(path.display().to_string()))?;
        let name = path.display().to_string();
        Self::load(name, |err, len, out| {
            // SAFETY: all pointers are valid for the call; `err` holds `len` bytes.
            unsafe { ffi::trg_load_xml_file(cpath.as_ptr(), err, len, out) }
        })
    }

    /// Compiles an MJCF document held in memory (through MuJoCo's VFS, no temp file).
    /// `name` identifies the model in messages and must end in `.xml`.
    pub fn from_xml_str(name: &str, xml: &str) -> Result<Model, MjError> {
        let cname = CString::new(name).map_err(|_| MjError::Nul(name.to_string()))?;
        let len = i32::try_from(xml.len()).map_err(|_| MjError::Load {
            source_name: name.to_string(),
            message: "model text larger than 2 GiB".into(),
        })?;
        Self::load(name.to_string(), |err, errlen, out| {
            // SAFETY: `xml` is valid for `len` bytes (the shim copies them);
            // the other pointers are valid for the call.
            unsafe {
                ffi::trg_load_xml_string(
                    cname.as_ptr(),
                    xml.as_ptr() as *const c_char,
                    len,
                    err,
                    errlen,
                    out,
                )
            }
        })
    }

    fn load(
        source: String,
        call: impl FnOnce(*mut c_char, i32, *mut *mut ffi::MjModel) -> i32,
    ) -> Result<Model, MjError> {
        ensure_handlers();
        let _guard = LOAD_LOCK.lock().unwrap_or_else(|p| p.into_inner());
        let mut err = vec![0 as c_char; 1000];
        let mut out: *mut ffi::MjModel = std::ptr::null_mut();
        let rc = call(err.as_mut_ptr(), err.len() as i32, &mut out);
        drain_warning();
        let message = if rc != 0 {
            Some(one_line(&last_error()))
        } else if out.is_null() {
            // SAFETY: MuJoCo NUL-terminates the error buffer it fills.
            let text = unsafe { std::ffi::CStr::from_ptr(err.as_ptr()) };
            Some(one_line(&text.to_string_lossy()))
        } else {
            None
        };
        let raw = match (message, NonNull::new(out)) {
            (None, Some(raw)) => raw,
            (message, _) => {
                return Err(MjError::Load {
                    source_name: source,
                    message: message
                        .filter(|m| !m.is_empty())
                        .unwrap_or_else(|| "unknown error".into()),
                })
            }
        };
        let mut info = std::mem::MaybeUninit::<ffi::ModelInfo>::uninit();
        // SAFETY: `raw` is a valid model; the shim fills every field of `info`.
        let info = unsafe {
            ffi::trg_model_info(raw.as_ptr(), info.as_mut_ptr());
            info.assume_init()
        };
        Ok(Model { raw, info, source })
    }

    pub(super) fn raw(&self) -> *const ffi::MjModel {
        self.raw.as_ptr()
    }

    /// Where the model came from (path or embedded name).
    pub fn source(&self) -> &str {
        &self.source
    }

    /// Number of generalized coordinates.
    pub fn nq(&self) -> usize {
        self.info.nq as usize
    }
    /// Number of degrees of freedom.
    pub fn nv(&self) -> usize {
        self.info.nv as usize
    }
    /// Number of actuators (= control inputs).
    pub fn nu(&self) -> usize {
        self.info.nu as usize
    }
    /// Number of bodies, the world body included.
    pub fn nbody(&self) -> usize {
        self.info.nbody as usize
    }
    /// Number of joints.
    pub fn njnt(&self) -> usize {
        self.info.njnt as usize
    }
    /// Number of geoms.
    pub fn ngeom(&self) -> usize {
        self.info.ngeom as usize
    }
    /// Number of mocap bodies.
    pub fn nmocap(&self) -> usize {
        self.info.nmocap as usize
    }
    /// Simulation timestep in seconds.
    pub fn timestep(&self) -> f64 {
        self.info.timestep
    }
    /// Gravity vector, m/s².
    pub fn gravity(&self) -> [f64; 3] {
        let g = slice(self.info.gravity, 3);
        [g[0], g[1], g[2]]
    }

    /// Id of a named object, or `None` if the model has no such name.
    pub fn id(&self, kind: ObjKind, name: &str) -> Option<usize> {
        let cname = CString::new(name).ok()?;
        // SAFETY: the model is valid and `cname` is NUL-terminated.
        let id = unsafe { ffi::trg_name2id(self.raw(), kind.raw(), cname.as_ptr()) };
        usize::try_from(id).ok()
    }

    /// Control range `[lo, hi]` of actuator `i`, or `None` if it is not ctrl-limited.
    pub fn actuator_ctrlrange(&self, i: usize) -> Option<[f64; 2]> {
        let limited = slice(self.info.actuator_ctrllimited, self.nu())[i] != 0;
        let r = slice(self.info.actuator_ctrlrange, 2 * self.nu());
        limited.then(|| [r[2 * i], r[2 * i + 1]])
    }

    /// The joint actuator `i` drives, if its transmission is a joint.
    pub fn actuator_joint(&self, i: usize) -> Option<usize> {
        let id = slice(self.info.actuator_trnid, 2 * self.nu())[2 * i];
        usize::try_from(id).ok().filter(|&j| j < self.njnt())
    }

    /// Type of joint `j`.
    pub fn jnt_type(&self, j: usize) -> JointType {
        match slice(self.info.jnt_type, self.njnt())[j] {
            0 => JointType::Free,
            1 => JointType::Ball,
            2 => JointType::Slide,
            _ => JointType::Hinge,
        }
    }
    /// First qpos index of joint `j`.
    pub fn jnt_qposadr(&self, j: usize) -> usize {
        slice(self.info.jnt_qposadr, self.njnt())[j] as usize
    }
    /// First dof index of joint `j`.
    pub fn jnt_dofadr(&self, j: usize) -> usize {
        slice(self.info.jnt_dofadr, self.njnt())[j] as usize
    }
    /// Body that joint `j` moves.
    pub fn jnt_body(&self, j: usize) -> usize {
        slice(self.info.jnt_bodyid, self.njnt())[j] as usize
    }
    /// Range `[lo, hi]` of joint `j`, or `None` if it is unlimited.
    pub fn jnt_range(&self, j: usize) -> Option<[f64; 2]> {
        let limited = slice(self.info.jnt_limited, self.njnt())[j] != 0;
        let r = slice(self.info.jnt_range, 2 * self.njnt());
        limited.then(|| [r[2 * j], r[2 * j + 1]])
    }
    /// Mocap index of body `b`, if it is a mocap body.
    pub fn body_mocap(&self, b: usize) -> Option<usize> {
        usize::try_from(slice(self.info.body_mocapid, self.nbody())[b]).ok()
    }
    /// Joints of body `b`, as a range of joint ids.
    pub fn body_joints(&self, b: usize) -> std::ops::Range<usize> {
        let adr = slice(self.info.body_jntadr, self.nbody())[b];
        let num = slice(self.info.body_jntnum, self.nbody())[b];
        if adr < 0 || num <= 0 {
            return 0..0;
        }
        adr as usize..(adr + num) as usize
    }
    /// Mass of body `b` in kg.
    pub fn body_mass(&self, b: usize) -> f64 {
        slice(self.info.body_mass, self.nbody())[b]
    }
    /// Body that geom `g` belongs to.
    pub fn geom_body(&self, g: usize) -> usize {
        slice(self.info.geom_bodyid, self.ngeom())[g] as usize
    }
}

impl Drop for Model {
    fn drop(&mut self) {
        // SAFETY: we own the model; every Data holds an Arc<Model>, so none outlives it.
        unsafe { ffi::trg_delete_model(self.raw.as_ptr()) };
    }
}

impl std::fmt::Debug for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Model")
            .field("source", &self.source)
            .field("nq", &self.nq())
            .field("nv", &self.nv())
            .field("nu", &self.nu())
            .finish()
    }
}

/// MuJoCo's load messages span lines ("Error: ...\nObject name = ..."): join them.
fn one_line(msg: &str) -> String {
    msg.lines().map(str::trim).filter(|l| !l.is_empty()).collect::<Vec<_>>().join("; ")
}

/// A slice over a model-owned array of `n` elements (empty when `n == 0`,
/// where MuJoCo may hand out NULL).
fn slice<'a, T>(ptr: *const T, n: usize) -> &'a [T] {
    if n == 0 || ptr.is_null() {
        return &[];
    }
    // SAFETY: the shim returns pointers to model arrays of exactly the sizes
    // the callers pass (taken from the same model); they live as long as the
    // model, and callers only use the slice while borrowing the model.
    unsafe { std::slice::from_raw_parts(ptr, n) }
}
