//! The journal of `cqhb similarity`: each finished pair's result, appended
//! as it finishes, so that a killed run restarted with the same `--out`
//! and the same inputs and parameters computes only the pairs it had not
//! finished.
//!
//! # Where
//! `--out DIR` an existing folder: `DIR/.cqhb-similarity-journal`; else the
//! hidden sibling `.NAME.cqhb-similarity-journal` beside `DIR` (its parent
//! created when missing). Not in the staging folder ([`crate::staging`]),
//! which exists only while the result is written and which SIGINT and
//! SIGTERM remove: the journal outlives any interruption (SIGKILL
//! included) and is removed once the result is committed. A run that
//! fails keeps it.
//!
//! # Format
//! A header of 48 bytes (the magic `CQHB-JOURNAL v1\0`, then the run's key,
//! 32 bytes: a hash of the meshes, landmarks, parameters and shard), then
//! records of 49 bytes, little-endian: `i`, `j` (u64), $d_{ij}$ (f64),
//! converged (u8), optimizer seconds (f64), and the first 8 bytes of the
//! BLAKE3 hash of the 41 bytes before. Values are stored as their bits,
//! so a resumed run's matrix is bit-identical to an uninterrupted one.
//!
//! # Reading
//! A journal with another key (other inputs or parameters) or a damaged
//! header is discarded, with a note. Records are kept when their checksum
//! holds, their pair is one of this run's and its value is finite; a record
//! cut short by a kill, the only damage an append can suffer, is dropped.
//! The kept records are written back (the file is rewritten in place, so a
//! torn tail never misaligns later appends) and the run appends to it.
//! The file is locked (`File::try_lock`) while a run uses it: a second run
//! on the same `--out` fails at once, naming the journal, instead of
//! mixing its pairs into the first one's.

use std::collections::HashMap;
use std::fs::File;
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use anyhow::{Context, Result};
use cqhb_apps::similarity::PairResult;

const MAGIC: &[u8; 16] = b"CQHB-JOURNAL v1\0";
const HEADER: usize = 48;
const RECORD: usize = 49;

/// An open journal, appended to from the pair threads.
#[derive(Debug)]
pub struct Journal {
    path: PathBuf,
    file: Mutex<File>,
}

/// Where the journal of `--out dir` is (see the [module docs](self)).
pub fn path_of(dir: &Path) -> Result<PathBuf> {
    if dir.is_dir() {
        return Ok(dir.join(".cqhb-similarity-journal"));
    }
    let name = dir
        .file_name()
        .and_then(|n| n.to_str())
        .ok_or_else(|| crate::input_error!("--out {}: not a folder name", dir.display()))?;
    let parent = match dir.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    Ok(parent.join(format!(".{name}.cqhb-similarity-journal")))
}

impl Journal {
    /// Opens (or creates) the journal at `path` for the run `key` whose
    /// pairs are `pairs`; returns it with the results it already holds (in
    /// no particular order) and a note when an earlier journal was
    /// discarded.
    ///
    /// # Errors
    /// When the file cannot be created, read, locked (another run holds
    /// it) or rewritten, naming it.
    pub fn open(
        path: &Path,
        key: &[u8; 32],
        pairs: &[(usize, usize)],
    ) -> Result<(Self, Vec<PairResult>, Option<String>)> {
        if let Some(parent) = path.parent()
            && !parent.as_os_str().is_empty()
        {
            std::fs::create_dir_all(parent).map_err(|e| io_error(parent, e))?;
        }
        let mut file = File::options()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(path)
            .map_err(|e| io_error(path, e))?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(crate::input_error!(
                    "{}: locked by another cqhb similarity run on the same --out; wait for it or use another --out",
                    path.display()
                ));
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(io_error(path, e)),
        }
        let mut bytes = Vec::new();
        file.read_to_end(&mut bytes)
            .map_err(|e| io_error(path, e))?;
        let (kept, note) = parse(&bytes, key, pairs);
        let note = note.map(|why| format!("{}: {why}; starting afresh", path.display()));
        let mut out = Vec::with_capacity(HEADER + RECORD * kept.len());
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(key);
        for r in &kept {
            out.extend_from_slice(&record(r));
        }
        if out != bytes {
            file.set_len(0)
                .and_then(|()| file.seek(SeekFrom::Start(0)))
                .and_then(|_| file.write_all(&out))
                .map_err(|e| io_error(path, e))?;
        }
        file.seek(SeekFrom::End(0)).map_err(|e| io_error(path, e))?;
        Ok((
            Journal {
                path: path.to_path_buf(),
                file: Mutex::new(file),
            },
            kept,
            note,
        ))
    }

    /// Appends one finished pair (one `write`, so a kill leaves it whole
    /// or cut short, never half of two).
    ///
    /// # Errors
    /// When the write fails, naming the journal.
    pub fn append(&self, r: &PairResult) -> Result<()> {
        let mut f = self
            .file
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        f.write_all(&record(r))
            .map_err(|e| io_error(&self.path, e))
            .context("cannot journal a finished pair")
    }

    /// Removes the journal (the result is committed).
    ///
    /// # Errors
    /// When it cannot be removed, naming it.
    pub fn remove(self) -> Result<()> {
        let Journal { path, file } = self;
        drop(file);
        match std::fs::remove_file(&path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(io_error(&path, e)),
            _ => Ok(()),
        }
    }
}

/// The bytes of one record.
fn record(r: &PairResult) -> [u8; RECORD] {
    let mut b = [0u8; RECORD];
    b[0..8].copy_from_slice(&(r.i as u64).to_le_bytes());
    b[8..16].copy_from_slice(&(r.j as u64).to_le_bytes());
    b[16..24].copy_from_slice(&r.dissimilarity.to_bits().to_le_bytes());
    b[24] = u8::from(r.converged);
    b[25..33].copy_from_slice(&r.optimize_seconds.to_bits().to_le_bytes());
    let sum = blake3::hash(&b[..41]);
    b[41..49].copy_from_slice(&sum.as_bytes()[..8]);
    b
}

/// The valid records of the journal `bytes` of run `key` with pairs
/// `pairs`, each pair once, and why the journal was discarded, if it was.
fn parse(
    bytes: &[u8],
    key: &[u8; 32],
    pairs: &[(usize, usize)],
) -> (Vec<PairResult>, Option<String>) {
    if bytes.is_empty() {
        return (Vec::new(), None);
    }
    if bytes.len() < HEADER || &bytes[..16] != MAGIC {
        return (Vec::new(), Some("not a journal of this version".into()));
    }
    if &bytes[16..48] != key {
        return (
            Vec::new(),
            Some("the journal of a run with other meshes, landmarks or parameters".into()),
        );
    }
    let wanted: HashMap<(usize, usize), ()> = pairs.iter().map(|&p| (p, ())).collect();
    let mut seen = HashMap::new();
    let mut kept = Vec::new();
    for b in bytes[HEADER..].chunks_exact(RECORD) {
        if blake3::hash(&b[..41]).as_bytes()[..8] != b[41..49] {
            continue;
        }
        let u = |at: usize| {
            let mut w = [0u8; 8];
            w.copy_from_slice(&b[at..at + 8]);
            u64::from_le_bytes(w)
        };
        let (Ok(i), Ok(j)) = (usize::try_from(u(0)), usize::try_from(u(8))) else {
            continue;
        };
        let r = PairResult {
            i,
            j,
            dissimilarity: f64::from_bits(u(16)),
            converged: b[24] != 0,
            optimize_seconds: f64::from_bits(u(25)),
        };
        if wanted.contains_key(&(i, j))
            && r.dissimilarity.is_finite()
            && seen.insert((i, j), ()).is_none()
        {
            kept.push(r);
        }
    }
    (kept, None)
}

fn io_error(path: &Path, source: std::io::Error) -> anyhow::Error {
    cqhb_mesh::Error::Io {
        path: path.to_path_buf(),
        source,
    }
    .into()
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    fn r(i: usize, j: usize, d: f64) -> PairResult {
        PairResult {
            i,
            j,
            dissimilarity: d,
            converged: i != 0,
            optimize_seconds: 0.5,
        }
    }

    #[test]
    fn keeps_whole_records_of_its_own_run() {
        let dir = std::env::temp_dir().join(format!("cqhb-journal-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let path = dir.join("j");
        let pairs = [(0, 1), (0, 2), (1, 2)];
        let key = [3u8; 32];
        let (j, done, note) = Journal::open(&path, &key, &pairs).unwrap();
        assert!(done.is_empty() && note.is_none());
        j.append(&r(0, 2, 0.25)).unwrap();
        j.append(&r(1, 2, 0.125)).unwrap();
        drop(j);
        // A kill in the middle of a third record.
        let mut bytes = std::fs::read(&path).unwrap();
        bytes.extend_from_slice(&record(&r(0, 1, 1.0))[..20]);
        std::fs::write(&path, &bytes).unwrap();
        let (j, done, note) = Journal::open(&path, &key, &pairs).unwrap();
        assert!(note.is_none());
        assert_eq!(done, vec![r(0, 2, 0.25), r(1, 2, 0.125)]);
        // The torn tail is gone, so the next record is readable.
        j.append(&r(0, 1, 1.0)).unwrap();
        drop(j);
        let (_, done, _) = Journal::open(&path, &key, &pairs).unwrap();
        assert_eq!(done.len(), 3);
        // A flipped bit drops that record only.
        let mut bytes = std::fs::read(&path).unwrap();
        bytes[HEADER + RECORD + 17] ^= 1;
        std::fs::write(&path, &bytes).unwrap();
        let (_, done, _) = Journal::open(&path, &key, &pairs).unwrap();
        assert_eq!(done, vec![r(0, 2, 0.25), r(0, 1, 1.0)]);
        // Another run's journal is discarded, with a note.
        let (j, done, note) = Journal::open(&path, &[4u8; 32], &pairs).unwrap();
        assert!(done.is_empty());
        assert!(note.unwrap().contains("other meshes"));
        // Locked while open.
        let e = Journal::open(&path, &[4u8; 32], &pairs).unwrap_err();
        assert!(e.to_string().contains("locked"), "{e}");
        j.remove().unwrap();
        assert!(!path.exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
