//! The numpy `.npz` writer of `trgail export`: a ZIP archive (the `zip` crate, ZIP64) of
//! uncompressed ("stored") members, each a `.npy` file of format 1.0.
//!
//! `.npy` 1.0: `\x93NUMPY`, bytes `1 0`, a little-endian `u16` header length,
//! then the header, a Python dict literal such as
//! `{'descr': '<f4', 'fortran_order': False, 'shape': (N, 23), }` padded with
//! spaces and ended by `\n` so that the data starts at a multiple of 64
//! bytes; then the raw C-order little-endian data.

use anyhow::Context;
use std::io::{BufWriter, Write};
use std::path::Path;

/// The bytes of a `.npy` (format 1.0) file: `descr` is the numpy dtype
/// string (`<f4`, `|b1`, `<u8`, `<u4`), `shape` the C-order shape, `data`
/// the raw little-endian element bytes.
pub fn npy_bytes(descr: &str, shape: &[usize], data: &[u8]) -> Vec<u8> {
    let shape_str = match shape {
        [n] => format!("({n},)"),
        _ => format!("({})", shape.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ")),
    };
    let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape_str}, }}");
    // magic (6) + version (2) + header length (2) + header + '\n' is a multiple of 64.
    let unpadded = 10 + header.len() + 1;
    let pad = (64 - unpadded % 64) % 64;
    header.push_str(&" ".repeat(pad));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + data.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(data);
    out
}

/// Little-endian bytes of `f32`s.
pub fn f32_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// Little-endian bytes of `u64`s.
pub fn u64_bytes(v: &[u64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// Little-endian bytes of `u32`s.
pub fn u32_bytes(v: &[u32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// Bytes of `bool`s as numpy `|b1` (0 or 1).
pub fn bool_bytes(v: &[bool]) -> Vec<u8> {
    v.iter().map(|&b| u8::from(b)).collect()
}

/// Writes an `.npz` archive member by member (the `zip` crate, members stored uncompressed,
/// each with ZIP64 sizes so arrays and archives over 4 GiB work).
pub struct NpzWriter {
    zip: zip::ZipWriter<BufWriter<std::fs::File>>,
    path: std::path::PathBuf,
}

impl NpzWriter {
    /// Creates the archive file at `path` (and its directory).
    pub fn create(path: &Path) -> anyhow::Result<Self> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).with_context(|| format!("create {}", dir.display()))?;
        }
        let f = std::fs::File::create(path).with_context(|| format!("create {}", path.display()))?;
        Ok(NpzWriter { zip: zip::ZipWriter::new(BufWriter::with_capacity(1 << 20, f)), path: path.to_path_buf() })
    }

    /// Adds the array `name` (stored as `name.npy`, loaded by numpy as `name`).
    pub fn add(&mut self, name: &str, descr: &str, shape: &[usize], data: &[u8]) -> anyhow::Result<()> {
        let options = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Stored)
            .large_file(true);
        let ctx = || format!("write {name}.npy into {}", self.path.display());
        self.zip.start_file(format!("{name}.npy"), options).with_context(ctx)?;
        self.zip.write_all(&npy_bytes(descr, shape, data)).with_context(ctx)?;
        Ok(())
    }

    /// `f32` array (`<f4`).
    pub fn add_f32(&mut self, name: &str, shape: &[usize], v: &[f32]) -> anyhow::Result<()> {
        self.add(name, "<f4", shape, &f32_bytes(v))
    }

    /// `bool` array (`|b1`).
    pub fn add_bool(&mut self, name: &str, v: &[bool]) -> anyhow::Result<()> {
        self.add(name, "|b1", &[v.len()], &bool_bytes(v))
    }

    /// `u64` array (`<u8`).
    pub fn add_u64(&mut self, name: &str, v: &[u64]) -> anyhow::Result<()> {
        self.add(name, "<u8", &[v.len()], &u64_bytes(v))
    }

    /// `u32` array (`<u4`).
    pub fn add_u32(&mut self, name: &str, v: &[u32]) -> anyhow::Result<()> {
        self.add(name, "<u4", &[v.len()], &u32_bytes(v))
    }

    /// Writes the central directory and closes the file.
    pub fn finish(self) -> anyhow::Result<()> {
        let path = self.path.display().to_string();
        let mut w = self.zip.finish().with_context(|| format!("finish {path}"))?;
        w.flush().with_context(|| format!("write {path}"))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn npy_header_is_padded_to_64() {
        let b = npy_bytes("<f4", &[3, 23], &[0u8; 3 * 23 * 4]);
        let hl = u16::from_le_bytes([b[8], b[9]]) as usize;
        assert_eq!((10 + hl) % 64, 0);
        assert_eq!(b[10 + hl - 1], b'\n');
        let h = std::str::from_utf8(&b[10..10 + hl]).unwrap();
        assert!(h.starts_with("{'descr': '<f4', 'fortran_order': False, 'shape': (3, 23), }"));
        let b = npy_bytes("|b1", &[5], &[0u8; 5]);
        let hl = u16::from_le_bytes([b[8], b[9]]) as usize;
        assert!(std::str::from_utf8(&b[10..10 + hl]).unwrap().contains("'shape': (5,)"));
    }
}
