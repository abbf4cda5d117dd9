//! Safe wrapper over Debian's libmujoco 2.2.2.
//!
//! Binding strategy: a small C shim (`csrc/shim.c`, built with the `cc` crate)
//! rather than bindgen. `mjModel`/`mjData` are large structs; the shim hands
//! out the few sizes and array pointers we need as two POD structs, so no
//! struct layout is mirrored in Rust and no libclang is needed at build time.
//!
//! Errors: MuJoCo's default error handler prints "Press Enter to exit" and
//! calls `exit(1)`. The shim installs its own `mju_user_error` that longjmps
//! back into a guard around every MuJoCo call, so errors arrive here as
//! [`MjError`] and the process keeps running. Warnings are forwarded to
//! `tracing`.
//!
//! This module (with [`ffi`]) is the only place in the crate with `unsafe`.

mod data;
mod error;
mod ffi;
mod model;

pub use data::Data;
pub use error::MjError;
pub use model::{JointType, Model, ObjKind};

use std::ffi::CStr;
use std::sync::{Mutex, Once};

/// Model loading is serialized: MuJoCo 2.2.2's compiler swaps the global
/// error handlers while it runs, which is not thread-safe.
static LOAD_LOCK: Mutex<()> = Mutex::new(());
static HANDLERS: Once = Once::new();

/// Installs the shim's error and warning handlers once per process.
fn ensure_handlers() {
    // SAFETY: sets two global function pointers in libmujoco to functions of
    // the shim; done once, before any other MuJoCo call of this process.
    HANDLERS.call_once(|| unsafe { ffi::trg_install_handlers() });
}

/// The message of the last MuJoCo error on this thread.
fn last_error() -> String {
    // SAFETY: the shim returns a pointer to a NUL-terminated thread-local buffer.
    unsafe { CStr::from_ptr(ffi::trg_last_error()) }
        .to_string_lossy()
        .into_owned()
}

/// Forwards a pending MuJoCo warning of this thread to `tracing`.
fn drain_warning() {
    let mut buf = [0 as std::os::raw::c_char; 1024];
    // SAFETY: the buffer is writable for its full length, which we pass.
    let got = unsafe { ffi::trg_take_warning(buf.as_mut_ptr(), buf.len() as i32) };
    if got != 0 {
        // SAFETY: the shim NUL-terminates what it writes.
        let msg = unsafe { CStr::from_ptr(buf.as_ptr()) }.to_string_lossy();
        tracing::warn!(target: "mujoco", "{msg}");
    }
}

/// Turns a guarded shim call's return code into a `Result`.
fn check(rc: i32, call: &'static str) -> Result<(), MjError> {
    drain_warning();
    if rc == 0 {
        Ok(())
    } else {
        Err(MjError::Runtime {
            call,
            message: last_error(),
        })
    }
}
