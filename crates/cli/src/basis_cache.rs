//! Eigenbases computed once and kept in `--cache DIR`
//! ([`cqhb_io::basis_cache`]: one entry per mesh file and parameter set).
//!
//! A hit skips the eigensolve: the mesh's $(W, D)$ is assembled again (a
//! few milliseconds) and the stored eigenpairs, bit for bit those the solver
//! returned, are used with it. A miss is computed (the misses together, one
//! per core, [`compute_bases`]) and written into the cache atomically. An
//! entry that fails its checks (truncated, corrupt, or not the mesh's
//! size) is never used: a warning names the file and what is wrong, and
//! the basis is computed again and the entry replaced. The cache only
//! ever saves time; a run with it writes the same bytes as a run without.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use cqhb_apps::SpectralBasis;
use cqhb_apps::pipeline::{BasisParams, BasisTimings};
use cqhb_io::basis_cache::{self, Key};
use cqhb_mesh::TriMesh;

use crate::cmd_couple::compute_bases;

/// An input mesh, with the hash of its file's bytes.
#[derive(Debug)]
pub struct Input {
    /// The path as given, for messages and reports.
    pub name: String,
    /// The mesh.
    pub mesh: TriMesh,
    /// The file's bytes.
    pub bytes: Vec<u8>,
    /// BLAKE3 of the bytes.
    pub hash: [u8; 32],
}

impl Input {
    /// Reads the mesh file `path` (the format from its extension), keeping
    /// its bytes: the mesh is parsed from the bytes that are hashed.
    ///
    /// # Errors
    /// Unknown format, an unreadable or malformed file, naming it.
    pub fn read(path: &Path) -> Result<Self> {
        let format =
            cqhb_mesh::Format::from_path(path).ok_or_else(|| cqhb_mesh::Error::UnknownFormat {
                path: path.to_path_buf(),
            })?;
        let bytes = cqhb_mesh::io::read_regular_file(path)?;
        let parsed = match format {
            cqhb_mesh::Format::Gltf => cqhb_mesh::io::gltf::read(&bytes, path.parent()),
            f => cqhb_mesh::io::read_bytes(&bytes, f),
        };
        let mesh = parsed.map_err(|e| cqhb_mesh::Error::Parse(e.with_file(path)))?;
        let hash = *blake3::hash(&bytes).as_bytes();
        Ok(Self {
            name: path.display().to_string(),
            mesh,
            bytes,
            hash,
        })
    }
}

/// The eigenbases of `inputs` under `params`, from the cache `cache` where
/// it holds them, computed (and cached) otherwise; in order.
///
/// # Errors
/// A failing assembly or eigensolve, naming the mesh. A cache entry that
/// cannot be read or written is a warning, not an error.
pub fn bases(
    inputs: &[&Input],
    params: &BasisParams,
    cache: Option<&Path>,
    quiet: bool,
) -> Result<Vec<SpectralBasis>> {
    let mut out: Vec<Option<SpectralBasis>> = (0..inputs.len()).map(|_| None).collect();
    let keys: Vec<Key> = inputs
        .iter()
        .map(|m| Key::new(&m.bytes, &m.mesh, &params.laplacian, &params.eigs))
        .collect();
    if let Some(dir) = cache {
        for (slot, (m, key)) in out.iter_mut().zip(inputs.iter().zip(&keys)) {
            match basis_cache::read(dir, key, m.mesh.n_vertices(), params.eigs.k) {
                Ok(Some(eigen)) => {
                    let t0 = Instant::now();
                    let (laplacian, laplacian_info) =
                        cqhb_laplacian::assemble(&m.mesh, &params.laplacian)
                            .with_context(|| m.name.clone())?;
                    *slot = Some(SpectralBasis {
                        laplacian,
                        laplacian_info,
                        eigen,
                        timings: BasisTimings {
                            assembly: t0.elapsed().as_secs_f64(),
                            eigensolve: 0.0,
                        },
                    });
                }
                Ok(None) => {}
                Err(e) => eprintln!(
                    "cqhb: warning: the cached eigenbasis of {}: {e}; computing it again",
                    m.name
                ),
            }
        }
    }
    let missing: Vec<usize> = (0..inputs.len()).filter(|&i| out[i].is_none()).collect();
    if !quiet && cache.is_some() {
        eprintln!(
            "cqhb: eigenbases: {} from the cache, {} to compute",
            inputs.len() - missing.len(),
            missing.len()
        );
    }
    let refs: Vec<(String, &TriMesh)> = missing
        .iter()
        .map(|&i| (inputs[i].name.clone(), &inputs[i].mesh))
        .collect();
    let computed = if refs.is_empty() {
        Vec::new()
    } else {
        compute_bases(&refs, params, quiet)?
    };
    for (&i, b) in missing.iter().zip(computed) {
        if let Some(dir) = cache
            && let Err(e) = basis_cache::write(dir, &keys[i], &b.eigen)
        {
            eprintln!(
                "cqhb: warning: cannot cache the eigenbasis of {}: {e}",
                inputs[i].name
            );
        }
        out[i] = Some(b);
    }
    Ok(out.into_iter().flatten().collect())
}
