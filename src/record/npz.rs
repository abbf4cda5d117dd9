//! A minimal numpy `.npz` writer (for `trgail export`): a ZIP archive of
//! uncompressed ("stored") members, each a `.npy` file of format 1.0.
//!
//! `.npy` 1.0: `\x93NUMPY`, bytes `1 0`, a little-endian `u16` header length,
//! then the header, a Python dict literal such as
//! `{'descr': '<f4', 'fortran_order': False, 'shape': (N, 23), }` padded with
//! spaces and ended by `\n` so that the data starts at a multiple of 64
//! bytes; then the raw C-order little-endian data.
//!
//! Limits: no ZIP64, so each member and the whole archive must stay under
//! 4 GiB and there can be at most 65535 members (an error otherwise).

use anyhow::{bail, Context};
use std::io::{BufWriter, Write};
use std::path::Path;

/// CRC-32 (IEEE 802.3, as ZIP uses it) of `data`.
pub fn crc32(data: &[u8]) -> u32 {
    static TABLE: std::sync::OnceLock<[u32; 256]> = std::sync::OnceLock::new();
    let table = TABLE.get_or_init(|| {
        let mut t = [0u32; 256];
        for (i, slot) in t.iter_mut().enumerate() {
            let mut c = i as u32;
            for _ in 0..8 {
                c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
            }
            *slot = c;
        }
        t
    });
    let mut crc = !0u32;
    for &b in data {
        crc = table[((crc ^ b as u32) & 0xFF) as usize] ^ (crc >> 8);
    }
    !crc
}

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

struct Entry {
    name: String,
    crc: u32,
    size: u32,
    offset: u32,
}

/// Writes an `.npz` archive member by member.
pub struct NpzWriter<W: Write> {
    w: W,
    offset: u64,
    entries: Vec<Entry>,
}

/// DOS date/time fields: 1980-01-01 00:00.
const DOS_TIME: u16 = 0;
const DOS_DATE: u16 = (1 << 5) | 1;

impl NpzWriter<BufWriter<std::fs::File>> {
    /// Creates the archive file at `path` (and its directory).
    pub fn create(path: &Path) -> anyhow::Result<Self> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).with_context(|| format!("create {}", dir.display()))?;
        }
        let f = std::fs::File::create(path).with_context(|| format!("create {}", path.display()))?;
        Ok(NpzWriter::new(BufWriter::with_capacity(1 << 20, f)))
    }
}

impl<W: Write> NpzWriter<W> {
    /// An archive written to `w`.
    pub fn new(w: W) -> Self {
        NpzWriter {
            w,
            offset: 0,
            entries: Vec::new(),
        }
    }

    fn put(&mut self, b: &[u8]) -> anyhow::Result<()> {
        self.w.write_all(b).context("write the .npz archive")?;
        self.offset += b.len() as u64;
        Ok(())
    }

    /// Adds the array `name` (stored as `name.npy`, loaded by numpy as `name`).
    pub fn add(&mut self, name: &str, descr: &str, shape: &[usize], data: &[u8]) -> anyhow::Result<()> {
        let file_name = format!("{name}.npy");
        let npy = npy_bytes(descr, shape, data);
        let Ok(size) = u32::try_from(npy.len()) else {
            bail!("array {name} is too large for a .npz without ZIP64 ({} bytes)", npy.len());
        };
        let Ok(offset) = u32::try_from(self.offset) else {
            bail!(".npz archive too large without ZIP64");
        };
        if self.entries.len() >= u16::MAX as usize {
            bail!("too many arrays for one .npz");
        }
        let crc = crc32(&npy);
        let mut h = Vec::with_capacity(30 + file_name.len());
        h.extend_from_slice(&0x0403_4b50u32.to_le_bytes()); // local file header
        h.extend_from_slice(&20u16.to_le_bytes()); // version needed
        h.extend_from_slice(&0u16.to_le_bytes()); // flags
        h.extend_from_slice(&0u16.to_le_bytes()); // method: stored
        h.extend_from_slice(&DOS_TIME.to_le_bytes());
        h.extend_from_slice(&DOS_DATE.to_le_bytes());
        h.extend_from_slice(&crc.to_le_bytes());
        h.extend_from_slice(&size.to_le_bytes()); // compressed
        h.extend_from_slice(&size.to_le_bytes()); // uncompressed
        h.extend_from_slice(&(file_name.len() as u16).to_le_bytes());
        h.extend_from_slice(&0u16.to_le_bytes()); // extra length
        h.extend_from_slice(file_name.as_bytes());
        self.put(&h)?;
        self.put(&npy)?;
        self.entries.push(Entry {
            name: file_name,
            crc,
            size,
            offset,
        });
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

    /// Writes the central directory and end record; returns the writer.
    pub fn finish(mut self) -> anyhow::Result<W> {
        let Ok(cd_start) = u32::try_from(self.offset) else {
            bail!(".npz archive too large without ZIP64");
        };
        let entries = std::mem::take(&mut self.entries);
        for e in &entries {
            let mut h = Vec::with_capacity(46 + e.name.len());
            h.extend_from_slice(&0x0201_4b50u32.to_le_bytes()); // central directory header
            h.extend_from_slice(&20u16.to_le_bytes()); // version made by
            h.extend_from_slice(&20u16.to_le_bytes()); // version needed
            h.extend_from_slice(&0u16.to_le_bytes()); // flags
            h.extend_from_slice(&0u16.to_le_bytes()); // stored
            h.extend_from_slice(&DOS_TIME.to_le_bytes());
            h.extend_from_slice(&DOS_DATE.to_le_bytes());
            h.extend_from_slice(&e.crc.to_le_bytes());
            h.extend_from_slice(&e.size.to_le_bytes());
            h.extend_from_slice(&e.size.to_le_bytes());
            h.extend_from_slice(&(e.name.len() as u16).to_le_bytes());
            h.extend_from_slice(&0u16.to_le_bytes()); // extra
            h.extend_from_slice(&0u16.to_le_bytes()); // comment
            h.extend_from_slice(&0u16.to_le_bytes()); // disk number
            h.extend_from_slice(&0u16.to_le_bytes()); // internal attributes
            h.extend_from_slice(&0u32.to_le_bytes()); // external attributes
            h.extend_from_slice(&e.offset.to_le_bytes());
            h.extend_from_slice(e.name.as_bytes());
            self.put(&h)?;
        }
        let Ok(cd_size) = u32::try_from(self.offset - cd_start as u64) else {
            bail!(".npz archive too large without ZIP64");
        };
        if u32::try_from(self.offset).is_err() {
            bail!(".npz archive too large without ZIP64");
        }
        let n = entries.len() as u16;
        let mut h = Vec::with_capacity(22);
        h.extend_from_slice(&0x0605_4b50u32.to_le_bytes()); // end of central directory
        h.extend_from_slice(&0u16.to_le_bytes()); // this disk
        h.extend_from_slice(&0u16.to_le_bytes()); // disk with the directory
        h.extend_from_slice(&n.to_le_bytes());
        h.extend_from_slice(&n.to_le_bytes());
        h.extend_from_slice(&cd_size.to_le_bytes());
        h.extend_from_slice(&cd_start.to_le_bytes());
        h.extend_from_slice(&0u16.to_le_bytes()); // comment length
        self.put(&h)?;
        self.w.flush().context("write the .npz archive")?;
        Ok(self.w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_matches_the_check_value() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
    }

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
