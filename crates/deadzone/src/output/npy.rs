//! Full-rate columns as NumPy `.npy` files (format version 1.0): one file per signal, a 1-D
//! array of little-endian `f64` (`'<f8'`, C order, shape `(rows,)`), streamed to disk as the
//! run goes.
//!
//! A file is written under a temporary name ([`AtomicFile`]): a fixed 128-byte header
//! (magic `\x93NUMPY`, version 1.0, the header's length, the dictionary padded with spaces to
//! a multiple of 64 bytes and ended by `\n`), then the values. [`NpyColumn::commit`] writes
//! the header again with the number of values written, syncs and renames the file to its
//! final name. A run killed on the way leaves only the temporary file, never a file under the
//! final name that claims a length it does not have.
//!
//! Written by hand rather than with a crate: `npyz`'s `begin_1d` would stream an array of
//! unknown length too (it patches the shape through `Seek`), but this module only ever
//! writes one kind of array, which is some 40 lines, and it keeps the file inside
//! [`AtomicFile`] with no per-value serializer and no new dependency.

use std::io::{Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use super::{AtomicFile, OutputError};

/// The length of the header of every file written here \[bytes\] (a multiple of 64, as
/// NumPy aligns the data).
pub const HEADER_LEN: usize = 128;

/// The header of a 1-D `<f8` array of `rows` values, [`HEADER_LEN`] bytes.
pub fn header(rows: u64) -> [u8; HEADER_LEN] {
    let mut h = [b' '; HEADER_LEN];
    h[..6].copy_from_slice(b"\x93NUMPY");
    h[6] = 1;
    h[7] = 0;
    h[8..10].copy_from_slice(&((HEADER_LEN - 10) as u16).to_le_bytes());
    let dict = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({rows},), }}");
    // At most 20 digits: the dictionary always fits (about 80 bytes of 117).
    h[10..10 + dict.len()].copy_from_slice(dict.as_bytes());
    h[HEADER_LEN - 1] = b'\n';
    h
}

/// The number of values a header made by [`header`] says, or `None` if `bytes` does not
/// start with such a header.
pub fn read_header(bytes: &[u8]) -> Option<u64> {
    if bytes.len() < HEADER_LEN || &bytes[..8] != b"\x93NUMPY\x01\x00" {
        return None;
    }
    if u16::from_le_bytes([bytes[8], bytes[9]]) as usize != HEADER_LEN - 10 {
        return None;
    }
    let dict = std::str::from_utf8(&bytes[10..HEADER_LEN]).ok()?;
    let rest = dict.strip_prefix("{'descr': '<f8', 'fortran_order': False, 'shape': (")?;
    let (rows, rest) = rest.split_once(",), }")?;
    (rest.trim_start_matches(' ') == "\n").then_some(())?;
    rows.parse().ok()
}

/// One column being streamed to `<path>` (see the module).
pub struct NpyColumn {
    file: AtomicFile,
    rows: u64,
}

impl NpyColumn {
    /// Opens the temporary file beside `path` and writes a header for zero values.
    pub fn create(path: &Path) -> Result<Self, OutputError> {
        let mut file = AtomicFile::create(path)?;
        file.writer()
            .write_all(&header(0))
            .map_err(|source| OutputError::Io {
                path: path.to_path_buf(),
                source,
            })?;
        Ok(Self { file, rows: 0 })
    }

    /// Appends a value (buffered).
    #[inline(always)]
    pub fn push(&mut self, v: f64) -> std::io::Result<()> {
        self.rows += 1;
        self.file.writer().write_all(&v.to_le_bytes())
    }

    /// Values written so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Writes the header with the number of values, syncs, and renames the file to its
    /// final name.
    pub fn commit(mut self, path: &Path) -> Result<PathBuf, OutputError> {
        let rows = self.rows;
        let w = self.file.writer();
        w.seek(SeekFrom::Start(0))
            .and_then(|_| w.write_all(&header(rows)))
            .and_then(|()| w.seek(SeekFrom::End(0)).map(|_| ()))
            .map_err(|source| OutputError::Io {
                path: path.to_path_buf(),
                source,
            })?;
        self.file.commit()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The header is NumPy's format 1.0: magic, version, length, a dictionary padded to a
    /// multiple of 64 bytes ending in a newline; it reads back.
    #[test]
    fn header_is_npy_1_0_and_reads_back() {
        for rows in [0u64, 1, 72_001, u64::MAX] {
            let h = header(rows);
            assert_eq!(h.len() % 64, 0);
            assert_eq!(&h[..8], b"\x93NUMPY\x01\x00");
            assert_eq!(u16::from_le_bytes([h[8], h[9]]), 118);
            let text = std::str::from_utf8(&h[10..]).unwrap();
            assert!(text.starts_with(&format!(
                "{{'descr': '<f8', 'fortran_order': False, 'shape': ({rows},), }}"
            )));
            assert!(text.ends_with(" \n"));
            assert_eq!(read_header(&h), Some(rows));
        }
        assert_eq!(read_header(b"\x93NUMPY\x02\x00"), None);
    }

    /// A column appears only when committed, with the values in order and the header's
    /// length patched; dropped without a commit it leaves nothing.
    #[test]
    fn streams_and_patches_the_length() {
        let dir = std::env::temp_dir().join(format!("dz-npy-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let path = dir.join("x1.npy");
        let mut c = NpyColumn::create(&path).unwrap();
        let values = [0.1 + 0.2, -0.0, f64::NAN, 5e-324, 1e300];
        for v in values {
            c.push(v).unwrap();
        }
        assert!(!path.exists(), "no final name before the commit");
        assert_eq!(c.rows(), 5);
        c.commit(&path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(read_header(&bytes), Some(5));
        assert_eq!(bytes.len(), HEADER_LEN + 5 * 8);
        for (i, v) in values.iter().enumerate() {
            let at = HEADER_LEN + 8 * i;
            let got = f64::from_le_bytes(bytes[at..at + 8].try_into().unwrap());
            assert_eq!(got.to_bits(), v.to_bits());
        }
        let other = dir.join("x2.npy");
        let mut c = NpyColumn::create(&other).unwrap();
        c.push(1.0).unwrap();
        drop(c);
        assert!(!other.exists());
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert_eq!(left.len(), 1, "only the committed file: {left:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
