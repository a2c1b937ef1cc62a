//! Geodesic distances on MESH_1 from every ground-truth vertex, computed
//! once per MESH_1 and reused by every method and every pair that lands on
//! it.

use std::collections::HashMap;

use anyhow::{Context, Result};
use cqhb_apps::SpectralBasis;
use cqhb_apps::geodesic::{HeatGeodesics, HeatParams};
use cqhb_mesh::TriMesh;
use faer::Mat;

/// How the distances are computed, for the report.
pub const DESCRIPTION: &str = "heat method (Crane et al. 2013, t = h², cotangent Laplacian, lumped mass) on MESH_1 from each true vertex";

/// Distances from a set of source vertices of MESH_1 to all its vertices,
/// scaled by 1/√area.
pub struct TruthDistances {
    column: HashMap<u32, usize>,
    /// n × sources, already divided by √area.
    d: Mat<f64>,
}

impl TruthDistances {
    pub fn new(mesh: &TriMesh, basis: &SpectralBasis, sources: &[u32]) -> Result<Self> {
        let mut unique: Vec<u32> = sources.to_vec();
        unique.sort_unstable();
        unique.dedup();
        let geo = HeatGeodesics::new(mesh, &basis.laplacian, &HeatParams::default())?;
        let src: Vec<usize> = unique.iter().map(|&s| s as usize).collect();
        let mut d = geo.distances(&src)?;
        let scale = 1.0 / basis.laplacian.mass.total().sqrt();
        for j in 0..d.ncols() {
            for i in 0..d.nrows() {
                d[(i, j)] *= scale;
            }
        }
        let column = unique.iter().enumerate().map(|(j, &s)| (s, j)).collect();
        Ok(Self { column, d })
    }

    /// Per truth row `[t, x]`: $d_1(\text{p2p}_{21}(x), t)/\sqrt{A_1}$.
    pub fn errors(&self, p2p_21: &[usize], truth: &[[u32; 2]]) -> Result<Vec<f64>> {
        truth
            .iter()
            .map(|&[t, x]| {
                let col = *self.column.get(&t).context("truth vertex without distances")?;
                let v = *p2p_21
                    .get(x as usize)
                    .with_context(|| format!("p2p_21 has no entry for vertex {x}"))?;
                anyhow::ensure!(v < self.d.nrows(), "p2p_21[{x}] = {v} is not a vertex");
                Ok(self.d[(v, col)])
            })
            .collect()
    }
}
