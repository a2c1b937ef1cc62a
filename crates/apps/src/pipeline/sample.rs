//! Choosing a few well-spread correspondences (the pipeline's rule:
//! farthest-point sampling on the source mesh, [`farthest_points`]).

use cqhb_mesh::TriMesh;

use crate::sample::farthest_points;

/// `count` of `pairs` (`[vertex of source, vertex of target]`) spread over
/// `source` by farthest-point sampling of their source vertices, starting
/// from the first pair, in sampling order (a pair whose source vertex
/// repeats an earlier one's is never chosen twice). Empty for empty `pairs`.
pub fn subsample(pairs: &[[u32; 2]], source: &TriMesh, count: usize) -> Vec<[u32; 2]> {
    let candidates: Vec<usize> = pairs.iter().map(|p| p[0] as usize).collect();
    let Some(&start) = candidates.first() else {
        return Vec::new();
    };
    farthest_points(source.positions(), &candidates, start, count)
        .into_iter()
        .filter_map(|v| pairs.iter().find(|p| p[0] as usize == v).copied())
        .collect()
}

/// `count` rows of a line-aligned landmark list (TOSCA's `.vts`: row $r$ of
/// every shape's list is one point), spread by farthest-point sampling of
/// `list`'s vertices on `mesh` from the first row, in sampling order. Empty
/// for an empty list.
pub fn sample_rows(list: &[u32], mesh: &TriMesh, count: usize) -> Vec<usize> {
    let candidates: Vec<usize> = list.iter().map(|&v| v as usize).collect();
    let Some(&start) = candidates.first() else {
        return Vec::new();
    };
    farthest_points(mesh.positions(), &candidates, start, count)
        .into_iter()
        .filter_map(|v| candidates.iter().position(|c| *c == v))
        .collect()
}
