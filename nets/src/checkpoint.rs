//! The files of a checkpoint directory, shared by the learner's and the discriminator's
//! checkpoints: atomic writes, reads with the path in every error, a `meta.json` with a format
//! tag checked on load, and safetensors weights checked against their schema.
//!
//! Every file is written to `<name>.tmp` and renamed into place; callers write `meta.json`
//! last, so a crash mid-save leaves the previous `meta.json` and never a torn file.

use std::collections::BTreeMap;
use std::fmt::Debug;
use std::path::{Path, PathBuf};

use candle_core::{Device, Tensor};
use candle_nn::VarMap;
use serde::de::DeserializeOwned;
use serde::Serialize;
use thiserror::Error;

use crate::error::NetError;
use crate::weights::{load_checked, tensors_to_bytes, varmap_to_bytes, F32Tensor};

/// The metadata file of every checkpoint directory.
pub const META_FILE: &str = "meta.json";
/// The optimizer's file (Adam moments `m.<var>`, `v.<var>`).
pub const OPTIMIZER_FILE: &str = "optimizer.safetensors";

/// A checkpoint file could not be read or written, or does not hold what it should. Every
/// variant names the file.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum CheckpointError {
    /// Reading or writing the file or directory failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The IO error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not JSON of the expected shape.
    #[error("{}: {source}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// The JSON error.
        #[source]
        source: serde_json::Error,
    },
    /// The file holds inconsistent state: another format, an invalid config, normalizer or
    /// other state.
    #[error("{}: {reason}", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A safetensors file holds the wrong tensors (names, shapes, dtype, values), or the
    /// tensors could not be turned into bytes or variables.
    #[error("{}: {source}", path.display())]
    Weights {
        /// The file.
        path: PathBuf,
        /// The mismatch.
        #[source]
        source: NetError,
    },
}

impl CheckpointError {
    /// A closure making [`CheckpointError::Corrupt`] for `path`, for `map_err`.
    pub fn corrupt(path: &Path) -> impl Fn(String) -> CheckpointError + '_ {
        move |reason| CheckpointError::Corrupt {
            path: path.to_path_buf(),
            reason,
        }
    }
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> CheckpointError + '_ {
    move |source| CheckpointError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Creates the checkpoint directory `dir` (and its parents) if missing.
pub fn create_dir(dir: &Path) -> Result<(), CheckpointError> {
    std::fs::create_dir_all(dir).map_err(io(dir))
}

/// The bytes of the file at `path`.
pub fn read(path: &Path) -> Result<Vec<u8>, CheckpointError> {
    std::fs::read(path).map_err(io(path))
}

/// Writes `bytes` to `path.tmp`, then renames it to `path`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CheckpointError> {
    let mut tmp: PathBuf = path.to_path_buf();
    tmp.as_mut_os_string().push(".tmp");
    std::fs::write(&tmp, bytes).map_err(io(&tmp))?;
    std::fs::rename(&tmp, path).map_err(io(path))
}

/// `value` as pretty JSON, written atomically to `path`.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), CheckpointError> {
    let json = serde_json::to_vec_pretty(value).map_err(|source| CheckpointError::Json {
        path: path.to_path_buf(),
        source,
    })?;
    write_atomic(path, &json)
}

/// The JSON file at `path`, parsed.
pub fn read_json<T: DeserializeOwned>(path: &Path) -> Result<T, CheckpointError> {
    serde_json::from_slice(&read(path)?).map_err(|source| CheckpointError::Json {
        path: path.to_path_buf(),
        source,
    })
}

/// Reads a `meta.json` whose `format` field must equal `expected`, checking it before the
/// rest is parsed: a checkpoint of another format (whose other fields this build may not
/// know) is refused as such ([`check_format`]'s error), not as malformed JSON.
pub fn read_meta<T: DeserializeOwned, F: Serialize>(
    path: &Path,
    expected: &F,
) -> Result<T, CheckpointError> {
    let json = |source| CheckpointError::Json { path: path.to_path_buf(), source };
    let raw: serde_json::Value = read_json(path)?;
    let want = serde_json::to_value(expected).map_err(json)?;
    match raw.get("format") {
        Some(got) if *got == want => serde_json::from_value(raw).map_err(json),
        got => Err(CheckpointError::Corrupt {
            path: path.to_path_buf(),
            reason: match got {
                Some(got) => format!("format {got}, this build reads {want}"),
                None => format!("no format field, this build reads {want}"),
            },
        }),
    }
}

/// Refuses a `meta.json` (at `path`) whose format tag `got` is not the `expected` one of this
/// build.
pub fn check_format<F: PartialEq + Debug>(
    path: &Path,
    got: &F,
    expected: &F,
) -> Result<(), CheckpointError> {
    if got == expected {
        Ok(())
    } else {
        Err(CheckpointError::Corrupt {
            path: path.to_path_buf(),
            reason: format!("format {got:?}, this build reads {expected:?}"),
        })
    }
}

/// Writes the tensors `tensors` as a safetensors file at `path`, atomically.
pub fn write_tensors(path: &Path, tensors: &[(String, Tensor)]) -> Result<(), CheckpointError> {
    let bytes = tensors_to_bytes(tensors).map_err(weights(path))?;
    write_atomic(path, &bytes)
}

/// Writes every variable of `vars` as a safetensors file at `path`, atomically.
pub fn write_vars(path: &Path, vars: &VarMap) -> Result<(), CheckpointError> {
    let bytes = varmap_to_bytes(vars).map_err(weights(path))?;
    write_atomic(path, &bytes)
}

/// The tensors of the safetensors file at `path`, checked against `expected` (every name
/// present with its shape, nothing else, f32, finite).
pub fn read_tensors(
    path: &Path,
    expected: &[(String, Vec<usize>)],
) -> Result<BTreeMap<String, F32Tensor>, CheckpointError> {
    load_checked(&read(path)?, expected).map_err(weights(path))
}

/// Sets every variable of `vars` from the safetensors file at `path`, checked against
/// `expected`.
pub fn read_vars(
    vars: &mut VarMap,
    path: &Path,
    expected: &[(String, Vec<usize>)],
) -> Result<(), CheckpointError> {
    for (name, t) in read_tensors(path, expected)? {
        let set = Tensor::from_vec(t.data, t.shape, &Device::Cpu)
            .and_then(|value| vars.set_one(&name, &value));
        set.map_err(|e| weights(path)(NetError::candle("restoring a checkpoint variable")(e)))?;
    }
    Ok(())
}

fn weights(path: &Path) -> impl FnOnce(NetError) -> CheckpointError + '_ {
    move |source| CheckpointError::Weights {
        path: path.to_path_buf(),
        source,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("trgail-nets-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        create_dir(&dir).unwrap();
        dir
    }

    #[test]
    fn meta_files_of_another_format_are_refused_before_their_fields_are_read() {
        #[derive(Debug, serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Meta {
            #[allow(dead_code)]
            format: u32,
            #[allow(dead_code)]
            steps: u64,
        }
        let dir = temp_dir("meta");
        let path = dir.join("meta.json");
        write_json(&path, &serde_json::json!({"format": 1, "steps": 5})).unwrap();
        assert_eq!(read_meta::<Meta, _>(&path, &1u32).unwrap().steps, 5);
        // An older format with a field this build does not know: the format is what is wrong.
        write_json(&path, &serde_json::json!({"format": 0, "samples": 5})).unwrap();
        let err = read_meta::<Meta, _>(&path, &1u32).unwrap_err();
        assert_eq!(err.to_string(), format!("{}: format 0, this build reads 1", path.display()));
        write_json(&path, &serde_json::json!({"steps": 5})).unwrap();
        assert!(read_meta::<Meta, _>(&path, &1u32).unwrap_err().to_string().contains("no format field"));
        // The right format with a bad field is a JSON error.
        write_json(&path, &serde_json::json!({"format": 1, "samples": 5})).unwrap();
        assert!(matches!(read_meta::<Meta, _>(&path, &1u32), Err(CheckpointError::Json { .. })));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn writes_are_atomic_and_errors_name_the_file() {
        let dir = temp_dir("atomic");
        let path = dir.join("a.json");
        write_json(&path, &serde_json::json!({"format": 1})).unwrap();
        assert!(!dir.join("a.json.tmp").exists());
        let v: serde_json::Value = read_json(&path).unwrap();
        assert_eq!(v["format"], 1);
        check_format(&path, &1u32, &1u32).unwrap();
        let err = check_format(&path, &2u32, &1u32).unwrap_err();
        assert_eq!(err.to_string(), format!("{}: format 2, this build reads 1", path.display()));
        let missing = dir.join("missing.json");
        assert!(matches!(read_json::<serde_json::Value>(&missing),
            Err(CheckpointError::Io { path, .. }) if path == missing));
        std::fs::write(&path, b"{ not json").unwrap();
        assert!(matches!(read_json::<serde_json::Value>(&path),
            Err(CheckpointError::Json { path: p, .. }) if p == path));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn tensors_roundtrip_and_are_checked() {
        let dir = temp_dir("tensors");
        let path = dir.join("w.safetensors");
        let t = Tensor::from_vec(vec![1.0f32, 2.0, 3.0], 3, &Device::Cpu).unwrap();
        write_tensors(&path, &[("a".to_string(), t)]).unwrap();
        let got = read_tensors(&path, &[("a".to_string(), vec![3])]).unwrap();
        assert_eq!(got["a"].data, [1.0, 2.0, 3.0]);
        assert!(matches!(read_tensors(&path, &[("a".to_string(), vec![4])]),
            Err(CheckpointError::Weights { path: p, source: NetError::Shape { .. } }) if p == path));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
