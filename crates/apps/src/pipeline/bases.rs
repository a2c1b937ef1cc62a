//! The eigenbases of several meshes, computed concurrently.

use cqhb_lanczos::Progress;
use cqhb_mesh::TriMesh;

use super::basis::{BasisParams, SpectralBasis};
use crate::error::AppsError;

/// The eigenbases of `meshes` ([`SpectralBasis::compute`]), up to `threads`
/// at a time (each solve itself sequential), in order. `progress(shape,
/// p)` is called from the solving threads as each eigensolve advances.
/// Results are the same for any `threads`.
///
/// # Errors
/// The first failing shape's [`AppsError::Laplacian`] or
/// [`AppsError::Eigen`] (by index in `meshes`).
///
/// # Panics
/// Re-raises a panic of a solving thread.
pub fn compute_bases(
    meshes: &[&TriMesh],
    params: &BasisParams,
    threads: usize,
    progress: &(dyn Fn(usize, &Progress) + Sync),
) -> Result<Vec<SpectralBasis>, AppsError> {
    let threads = threads.max(1);
    let mut out = Vec::with_capacity(meshes.len());
    for (chunk_index, chunk) in meshes.chunks(threads).enumerate() {
        let results: Vec<_> = std::thread::scope(|scope| {
            let handles: Vec<_> = chunk
                .iter()
                .enumerate()
                .map(|(c, mesh)| {
                    let shape = chunk_index * threads + c;
                    scope.spawn(move || {
                        SpectralBasis::compute_with_progress(mesh, params, shape, &mut |p| {
                            progress(shape, p)
                        })
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
                .collect()
        });
        for r in results {
            out.push(r?);
        }
    }
    Ok(out)
}
