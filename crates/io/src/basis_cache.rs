//! A folder of cached eigenbases: one file per mesh and parameter set,
//! named by a key that hashes both, so that a basis is computed once and
//! reused by every later run (and every shard of a run) on the same mesh.
//!
//! # The key
//! [`Key::new`] is the BLAKE3 hash of, each length-prefixed: a format tag,
//! the version of this crate, the mesh file's bytes, the parsed mesh
//! (positions and triangles, so that a `.gltf` file's external buffers
//! count too), and the `Debug` forms of the Laplacian's and the
//! eigensolver's parameters. `Debug` lists every field, so a parameter
//! added later enters the key without anyone remembering to add it, and
//! Rust prints an `f64` in its shortest form that reads back to the same
//! bits. Two runs share an entry only when everything that determines the
//! basis is equal; anything else (another release, another tolerance or
//! seed) is a different key, a miss, never a wrong basis.
//!
//! # An entry
//! `KEY.basis` (the key in hex), little-endian:
//!
//! | bytes | content |
//! | --- | --- |
//! | 16 | magic `CQHB-BASIS v1\0\0\0` |
//! | 32 | the key |
//! | 8, 8, 8 | $n$, $k$, the number $s$ of shifts |
//! | 1 | the solver ([`Method`]: 0 dense, 1 Lanczos, 2 slicing) |
//! | $8k$ | the eigenvalues, ascending |
//! | $8k$ | each pair's backward error |
//! | $8s$ | the shifts |
//! | $8nk$ | the eigenvectors, column by column |
//! | 32 | the BLAKE3 hash of everything before |
//!
//! [`decode`] checks every part (the length before anything is allocated,
//! the magic, the key, $n$ and $k$ against what the caller expects, the
//! checksum, finite values in ascending order): a truncated, corrupt or
//! misplaced entry is an error naming what is wrong, never a basis. The
//! entry is written by [`cqhb_mesh::io::write_atomic`], so a reader sees a
//! complete entry or none, and two processes writing the same entry at
//! once (shards on a shared folder) write the same bytes.

use std::path::{Path, PathBuf};

use cqhb_lanczos::{Eigen, Info, Method};
use cqhb_mesh::TriMesh;
use faer::Mat;

use crate::error::Error;

/// The first bytes of every entry.
const MAGIC: &[u8; 16] = b"CQHB-BASIS v1\0\0\0";

/// The extension of the entries.
pub const EXTENSION: &str = "basis";

/// Bytes before the arrays: magic, key, three counts, the method.
const HEADER: usize = 16 + 32 + 3 * 8 + 1;

/// The key of one mesh's eigenbasis (see the [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Key([u8; 32]);

impl Key {
    /// The key of the basis of the mesh read from `file_bytes` as `mesh`,
    /// with the Laplacian `laplacian` and the eigensolver `eigs`.
    pub fn new(
        file_bytes: &[u8],
        mesh: &TriMesh,
        laplacian: &cqhb_laplacian::Params,
        eigs: &cqhb_lanczos::Params,
    ) -> Self {
        let mut h = blake3::Hasher::new();
        let mut part = |bytes: &[u8]| {
            h.update(&(bytes.len() as u64).to_le_bytes());
            h.update(bytes);
        };
        part(b"cqhb eigenbasis");
        part(env!("CARGO_PKG_VERSION").as_bytes());
        part(file_bytes);
        let positions: Vec<u8> = mesh
            .positions()
            .iter()
            .flat_map(|p| p.iter().flat_map(|c| c.to_le_bytes()))
            .collect();
        part(&positions);
        let triangles: Vec<u8> = mesh
            .triangles()
            .iter()
            .flat_map(|t| t.iter().flat_map(|v| v.to_le_bytes()))
            .collect();
        part(&triangles);
        part(format!("{laplacian:?}").as_bytes());
        part(format!("{eigs:?}").as_bytes());
        Key(*h.finalize().as_bytes())
    }

    /// The key in lower-case hex (64 digits).
    pub fn hex(&self) -> String {
        self.0.iter().map(|b| format!("{b:02x}")).collect()
    }

    /// The entry's path in the cache folder `dir`: `dir/KEY.basis`.
    pub fn path_in(&self, dir: &Path) -> PathBuf {
        dir.join(format!("{}.{EXTENSION}", self.hex()))
    }
}

/// The bytes of the entry of `eigen` under `key`.
pub fn encode(key: &Key, eigen: &Eigen) -> Vec<u8> {
    let (n, k) = (eigen.vectors.nrows(), eigen.vectors.ncols());
    let shifts = &eigen.info.shifts;
    let mut out = Vec::with_capacity(HEADER + 8 * (2 * k + shifts.len() + n * k) + 32);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&key.0);
    for c in [n, k, shifts.len()] {
        out.extend_from_slice(&(c as u64).to_le_bytes());
    }
    out.push(match eigen.info.method {
        Method::Dense => 0,
        Method::Lanczos => 1,
        Method::Slicing => 2,
    });
    let residual = |i: usize| eigen.info.residuals.get(i).copied().unwrap_or(f64::NAN);
    for v in &eigen.values {
        out.extend_from_slice(&v.to_le_bytes());
    }
    for i in 0..k {
        out.extend_from_slice(&residual(i).to_le_bytes());
    }
    for s in shifts {
        out.extend_from_slice(&s.to_le_bytes());
    }
    for j in 0..k {
        for x in eigen.vectors.col(j).iter() {
            out.extend_from_slice(&x.to_le_bytes());
        }
    }
    let sum = *blake3::hash(&out).as_bytes();
    out.extend_from_slice(&sum);
    out
}

/// The eigenbasis in `bytes`, an entry that must be under `key` and hold
/// `k` eigenpairs of a mesh of `n` vertices. Its [`Info`] carries the
/// method, shifts, size and residuals of the solve that made it; the
/// counters and timings are zero (no solve ran).
///
/// # Errors
/// [`Error::Cache`] saying what is wrong: a wrong length (a truncated
/// file), magic, key, size or checksum, or a non-finite or unordered value.
pub fn decode(bytes: &[u8], key: &Key, n: usize, k: usize) -> Result<Eigen, Error> {
    let bad = |why: String| Error::Cache(why);
    if bytes.len() < HEADER + 32 {
        return Err(bad(format!("{} bytes, shorter than a header", bytes.len())));
    }
    if &bytes[..16] != MAGIC {
        return Err(bad("not a cqhb basis cache entry (wrong magic)".into()));
    }
    if bytes[16..48] != key.0 {
        return Err(bad("the entry's key is not its file name's".into()));
    }
    let count = |at: usize| {
        let mut b = [0u8; 8];
        b.copy_from_slice(&bytes[at..at + 8]);
        u64::from_le_bytes(b)
    };
    let (en, ek, es) = (count(48), count(56), count(64));
    if en != n as u64 || ek != k as u64 {
        return Err(bad(format!(
            "holds {ek} eigenpairs of {en} vertices, expected {k} of {n}"
        )));
    }
    // n and k are the caller's, so this cannot overflow for a real mesh;
    // `es` is the file's and is checked against the length.
    let fixed = HEADER + 8 * (2 * k + n * k) + 32;
    let expected = (bytes.len() >= fixed && es <= ((bytes.len() - fixed) / 8) as u64)
        .then(|| fixed + 8 * es as usize);
    if expected != Some(bytes.len()) {
        return Err(bad(format!(
            "{} bytes, expected {} (truncated or padded)",
            bytes.len(),
            fixed.saturating_add(8 * es as usize)
        )));
    }
    let body = bytes.len() - 32;
    if blake3::hash(&bytes[..body]).as_bytes() != &bytes[body..] {
        return Err(bad("checksum mismatch (the file is corrupt)".into()));
    }
    let method = match bytes[72] {
        0 => Method::Dense,
        1 => Method::Lanczos,
        2 => Method::Slicing,
        m => return Err(bad(format!("unknown solver {m}"))),
    };
    let mut at = HEADER;
    let mut take = |count: usize| -> Vec<f64> {
        let v = bytes[at..at + 8 * count]
            .chunks_exact(8)
            .map(|c| {
                let mut b = [0u8; 8];
                b.copy_from_slice(c);
                f64::from_le_bytes(b)
            })
            .collect();
        at += 8 * count;
        v
    };
    let values = take(k);
    let residuals = take(k);
    let shifts = take(es as usize);
    let vectors = take(n * k);
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Err(bad(format!("eigenvalue {i} is not finite")));
    }
    if let Some(i) = values.windows(2).position(|w| w[1] < w[0]) {
        return Err(bad(format!("eigenvalues {i} and {} out of order", i + 1)));
    }
    if let Some(i) = vectors.iter().position(|v| !v.is_finite()) {
        return Err(bad(format!(
            "eigenvector {} has a non-finite entry at vertex {}",
            i / n.max(1),
            i % n.max(1)
        )));
    }
    let vectors = Mat::from_fn(n, k, |i, j| vectors[j * n + i]);
    let info = Info {
        method,
        n,
        shifts,
        iterations: 0,
        restarts: 0,
        solves: 0,
        factorizations: 0,
        factor_len: 0,
        inertia: Default::default(),
        inertia_checks: Vec::new(),
        residuals,
        block_size: 0,
        max_basis: 0,
        factor_seconds: 0.0,
        solve_seconds: 0.0,
        total_seconds: 0.0,
        profile: Default::default(),
    };
    Ok(Eigen {
        values,
        vectors,
        info,
    })
}

/// The entry of `key` in the cache folder `dir`, if there is one ([`decode`]).
///
/// # Errors
/// [`Error::InFile`] naming the entry, around [`decode`]'s error or an I/O
/// error other than a missing file.
pub fn read(dir: &Path, key: &Key, n: usize, k: usize) -> Result<Option<Eigen>, Error> {
    let path = key.path_in(dir);
    let bytes = match std::fs::read(&path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(source) => return Err(Error::Io { path, source }),
    };
    decode(&bytes, key, n, k)
        .map(Some)
        .map_err(|e| e.in_file(path))
}

/// Writes the entry of `eigen` under `key` into `dir` (created when
/// missing), atomically; returns its path.
///
/// # Errors
/// [`Error::Io`] or [`Error::Write`] naming the folder or file.
pub fn write(dir: &Path, key: &Key, eigen: &Eigen) -> Result<PathBuf, Error> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let path = key.path_in(dir);
    cqhb_mesh::io::write_atomic(&path, &encode(key, eigen))?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    fn sample() -> (Key, Eigen, TriMesh) {
        let mesh = cqhb_mesh::synthetic::icosphere(1).unwrap();
        let params = cqhb_lanczos::Params::with_k(4);
        let key = Key::new(b"file", &mesh, &Default::default(), &params);
        let n = mesh.n_vertices();
        let info = decode_info_template(n);
        let eigen = Eigen {
            values: vec![0.0, 1.5, 1.5, 2.0],
            vectors: Mat::from_fn(n, 4, |i, j| (i * 4 + j) as f64 * 0.25 - 3.0),
            info,
        };
        (key, eigen, mesh)
    }

    fn decode_info_template(n: usize) -> Info {
        Info {
            method: Method::Lanczos,
            n,
            shifts: vec![-1e-4],
            iterations: 3,
            restarts: 1,
            solves: 10,
            factorizations: 2,
            factor_len: 99,
            inertia: Default::default(),
            inertia_checks: Vec::new(),
            residuals: vec![1e-12, 2e-12, 3e-12, 4e-12],
            block_size: 8,
            max_basis: 16,
            factor_seconds: 0.1,
            solve_seconds: 0.2,
            total_seconds: 0.3,
            profile: Default::default(),
        }
    }

    #[test]
    fn round_trip_is_exact() {
        let (key, eigen, mesh) = sample();
        let bytes = encode(&key, &eigen);
        let back = decode(&bytes, &key, mesh.n_vertices(), 4).unwrap();
        assert_eq!(back.values, eigen.values);
        assert_eq!(back.vectors, eigen.vectors);
        assert_eq!(back.info.residuals, eigen.info.residuals);
        assert_eq!(back.info.shifts, eigen.info.shifts);
        assert_eq!(back.info.method, Method::Lanczos);
    }

    #[test]
    fn every_parameter_and_byte_enters_the_key() {
        let (key, _, mesh) = sample();
        let lap = cqhb_laplacian::Params::default();
        let eigs = cqhb_lanczos::Params::with_k(4);
        assert_eq!(Key::new(b"file", &mesh, &lap, &eigs), key);
        assert_ne!(Key::new(b"filf", &mesh, &lap, &eigs), key);
        let other = cqhb_lanczos::Params {
            tolerance: 1e-9,
            ..eigs.clone()
        };
        assert_ne!(Key::new(b"file", &mesh, &lap, &other), key);
        let seed = cqhb_lanczos::Params {
            seed: 1,
            ..eigs.clone()
        };
        assert_ne!(Key::new(b"file", &mesh, &lap, &seed), key);
        let mass = cqhb_laplacian::Params {
            mass: cqhb_laplacian::MassKind::Voronoi,
            ..lap
        };
        assert_ne!(Key::new(b"file", &mesh, &mass, &eigs), key);
        assert_ne!(
            Key::new(b"file", &mesh, &lap, &cqhb_lanczos::Params::with_k(5)),
            key
        );
    }

    #[test]
    fn damaged_entries_are_refused() {
        let (key, eigen, mesh) = sample();
        let n = mesh.n_vertices();
        let bytes = encode(&key, &eigen);
        let err = |b: &[u8], n: usize, k: usize| decode(b, &key, n, k).unwrap_err().to_string();
        for cut in [0, 10, HEADER, bytes.len() / 2, bytes.len() - 1] {
            assert!(err(&bytes[..cut], n, 4).contains("bytes"), "cut at {cut}");
        }
        let mut flipped = bytes.clone();
        flipped[HEADER + 100] ^= 1;
        assert!(err(&flipped, n, 4).contains("checksum"));
        assert!(err(&bytes, n + 1, 4).contains("expected 4 of"));
        assert!(err(&bytes, n, 3).contains("expected 3 of"));
        let other = Key([7; 32]);
        assert!(
            decode(&bytes, &other, n, 4)
                .unwrap_err()
                .to_string()
                .contains("key")
        );
        let mut magic = bytes.clone();
        magic[0] = b'X';
        assert!(err(&magic, n, 4).contains("magic"));
        // A non-finite vector entry under a valid checksum.
        let mut nan = eigen.clone();
        nan.vectors[(5, 2)] = f64::NAN;
        let e = err(&encode(&key, &nan), n, 4);
        assert!(e.contains("eigenvector 2") && e.contains("vertex 5"), "{e}");
        let mut unordered = eigen;
        unordered.values.swap(0, 3);
        assert!(err(&encode(&key, &unordered), n, 4).contains("out of order"));
    }
}
