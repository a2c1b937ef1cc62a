//! The built-in example pair of `cqhb demo`: two non-isometric shapes with a
//! known correspondence, generated here (no data files).
//!
//! Shape 0 is an ellipsoid with semi-axes $(1, 0.8, 0.6)$; shape 1 a sphere
//! with six smooth Gaussian bumps, its vertices shuffled by a seeded
//! permutation. Both come from one icosphere, so the ground truth is known
//! exactly (the permutation), but nothing in the pipeline may use it: the
//! shapes are far from isometric (bumps stretch the metric by up to ~30 %),
//! and their eigenbases disagree the way real shapes' do — the sphere's
//! $(2l+1)$-fold eigenspaces split differently on the two shapes, so
//! separately computed eigenfunctions come out rotated and reordered.

use cqhb_mesh::TriMesh;
use cqhb_mesh::synthetic::{BumpyParams, Rng, bumpy_sphere, ellipsoid};

use crate::error::AppsError;

use crate::sample::farthest_points;

/// The demo pair and its ground truth.
#[derive(Debug, Clone)]
pub struct DemoPair {
    /// Shape 0 (ellipsoid) and shape 1 (bumpy sphere, shuffled vertices).
    pub meshes: [TriMesh; 2],
    /// Ground truth `p2p_10`: for each vertex of shape 1 its vertex on shape 0.
    pub p2p_10: Vec<usize>,
    /// Ground truth `p2p_01`: for each vertex of shape 0 its vertex on shape 1.
    pub p2p_01: Vec<usize>,
}

/// Icosphere subdivision level of the default demo (2,562 vertices per shape).
pub const DEFAULT_LEVEL: u32 = 4;
/// Seed of the bump directions and of the permutation.
pub const SEED: u64 = 2013;

/// Builds the demo pair at an icosphere level (4: 2,562 vertices).
///
/// # Errors
/// [`AppsError::Synthetic`] for a level the generators refuse.
pub fn demo_pair(level: u32) -> Result<DemoPair, AppsError> {
    let shape0 = ellipsoid(level, [1.0, 0.8, 0.6])?;
    let bumpy = bumpy_sphere(level, &BumpyParams::random(6, 0.3, 0.5, SEED))?;
    let n = bumpy.n_vertices();
    // new vertex i of shape 1 is old vertex perm[i] (= vertex perm[i] of shape 0)
    let mut perm: Vec<usize> = (0..n).collect();
    Rng::new(SEED).shuffle(&mut perm);
    let mut inverse = vec![0usize; n];
    for (i, &p) in perm.iter().enumerate() {
        inverse[p] = i;
    }
    let positions: Vec<[f64; 3]> = perm.iter().map(|&p| bumpy.positions()[p]).collect();
    let triangles: Vec<[u32; 3]> = bumpy
        .triangles()
        .iter()
        .map(|t| t.map(|v| inverse[v as usize] as u32))
        .collect();
    let shape1 = TriMesh::new(positions, triangles)?;
    Ok(DemoPair {
        meshes: [shape0, shape1],
        p2p_10: perm,
        p2p_01: inverse,
    })
}

impl DemoPair {
    /// `count` correspondences `[vertex of 0, vertex of 1]`, spread over
    /// shape 0 by farthest-point sampling from vertex 0 and mapped by the
    /// ground truth.
    pub fn correspondences(&self, count: usize) -> Vec<[u32; 2]> {
        let m0 = &self.meshes[0];
        let all: Vec<usize> = (0..m0.n_vertices()).collect();
        farthest_points(m0.positions(), &all, 0, count)
            .into_iter()
            .map(|v| [v as u32, self.p2p_01[v] as u32])
            .collect()
    }
}
