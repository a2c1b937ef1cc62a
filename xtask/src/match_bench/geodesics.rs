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
pub const DESCRIPTION: &str = "exact polyhedral geodesics on MESH_1 from each true vertex (MMP, Surazhsky et al. 2005, via pygeodesic: `xtask/python/exact_geodesics.py`, cached in `target/match-bench-cache`)";

/// Distances from a set of source vertices of MESH_1 to all its vertices,
/// scaled by 1/√area.
pub struct TruthDistances {
    column: HashMap<u32, usize>,
    /// n × sources, already divided by √area.
    d: Mat<f64>,
}

impl TruthDistances {
    /// Exact (MMP) distances from `sources`, read from the cache
    /// `target/match-bench-cache/FOLDER/NAME.npy` or computed into it by
    /// `xtask/python/exact_geodesics.py`.
    pub fn exact(
        python: &std::path::Path,
        path: &std::path::Path,
        folder: &str,
        basis: &SpectralBasis,
        sources: &[u32],
    ) -> Result<Self> {
        let mut unique: Vec<u32> = sources.to_vec();
        unique.sort_unstable();
        unique.dedup();
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let dir = cqhb_testdata::workspace_root()
            .join("target/match-bench-cache")
            .join(folder);
        std::fs::create_dir_all(&dir)?;
        let list = dir.join(format!("{name}.sources.txt"));
        let npy = dir.join(format!("{name}.npy"));
        let text: String = unique.iter().map(|s| format!("{s}\n")).collect();
        let fresh = std::fs::read_to_string(&list).is_ok_and(|t| t == text) && npy.exists();
        if !fresh {
            println!(
                "exact geodesics on {} from {} vertices (once; cached)",
                path.display(),
                unique.len()
            );
            let _ = std::fs::remove_file(&npy);
            std::fs::write(&list, &text)?;
            run_exact(python, path, &list, &npy)?;
        }
        let bytes = std::fs::read(&npy).with_context(|| npy.display().to_string())?;
        let (shape, d) =
            cqhb_io::npy::decode(&bytes).context("cached distances: not a float64 array")?;
        let n = basis.n();
        anyhow::ensure!(
            shape == [unique.len(), n],
            "{}: shape {shape:?}, expected [{}, {n}]",
            npy.display(),
            unique.len()
        );
        let scale = 1.0 / basis.laplacian.mass.total().sqrt();
        let d = Mat::from_fn(n, unique.len(), |v, j| d[j * n + v] * scale);
        let column = unique.iter().enumerate().map(|(j, &s)| (s, j)).collect();
        Ok(Self { column, d })
    }

    /// The distance (÷ √area) from `source` (one of the sources) to `v`.
    fn distance(&self, source: u32, v: usize) -> Option<f64> {
        self.column.get(&source).map(|&j| self.d[(v, j)])
    }

    /// Per truth row `[t, x]`: $d_1(\text{p2p}_{21}(x), t)/\sqrt{A_1}$.
    pub fn errors(&self, p2p_21: &[usize], truth: &[[u32; 2]]) -> Result<Vec<f64>> {
        truth
            .iter()
            .map(|&[t, x]| {
                let col = *self
                    .column
                    .get(&t)
                    .context("truth vertex without distances")?;
                let v = *p2p_21
                    .get(x as usize)
                    .with_context(|| format!("p2p_21 has no entry for vertex {x}"))?;
                anyhow::ensure!(v < self.d.nrows(), "p2p_21[{x}] = {v} is not a vertex");
                Ok(self.d[(v, col)])
            })
            .collect()
    }
}

/// How far the heat-method distances are from exact polyhedral ones
/// (MMP, `xtask/python/exact_geodesics.py`) on one mesh, in units of √area.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Validation {
    pub mesh: String,
    pub sources: usize,
    /// Mean |heat − exact| over all (source, vertex) pairs.
    pub mean_abs: f64,
    /// The same over pairs with exact distance ≤ 0.25 (the errors the
    /// leaderboard's curve shows).
    pub mean_abs_near: f64,
    /// Mean |heat − exact| / exact over pairs with exact distance ≥ 0.05.
    pub mean_relative: f64,
    /// Largest |heat − exact|.
    pub max_abs: f64,
}

/// Compares the heat method with exact distances from `count` spread
/// sources of `path`'s mesh (the Python venv's `pygeodesic`, cached under
/// `heat-check/FOLDER` apart from the scoring distances).
pub fn validate(
    python: &std::path::Path,
    path: &std::path::Path,
    folder: &str,
    mesh: &TriMesh,
    basis: &SpectralBasis,
    count: usize,
) -> Result<Validation> {
    let n = mesh.n_vertices();
    let sources: Vec<usize> = (0..count).map(|i| i * n / count).collect();
    let as_u32: Vec<u32> = sources.iter().map(|&v| v as u32).collect();
    let exact = TruthDistances::exact(
        python,
        path,
        &format!("heat-check/{folder}"),
        basis,
        &as_u32,
    )?;
    let geo = HeatGeodesics::new(mesh, &basis.laplacian, &HeatParams::default())?;
    let heat = geo.distances(&sources)?;
    let scale = 1.0 / basis.laplacian.mass.total().sqrt();
    let (mut sum, mut near, mut near_n, mut rel, mut rel_n, mut max) =
        (0.0, 0.0, 0usize, 0.0, 0usize, 0.0f64);
    for (s, &source) in as_u32.iter().enumerate() {
        for v in 0..n {
            let e = exact.distance(source, v).context("validation source")?;
            let h = heat[(v, s)] * scale;
            if !e.is_finite() {
                continue;
            }
            let d = (h - e).abs();
            sum += d;
            max = max.max(d);
            if e <= 0.25 {
                near += d;
                near_n += 1;
            }
            if e >= 0.05 {
                rel += d / e;
                rel_n += 1;
            }
        }
    }
    Ok(Validation {
        mesh: path
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default(),
        sources: count,
        mean_abs: sum / (count * n) as f64,
        mean_abs_near: near / near_n.max(1) as f64,
        mean_relative: rel / rel_n.max(1) as f64,
        max_abs: max,
    })
}

/// `xtask/python/exact_geodesics.py MESH SOURCES OUT` in the venv.
fn run_exact(
    python: &std::path::Path,
    mesh: &std::path::Path,
    sources: &std::path::Path,
    out: &std::path::Path,
) -> Result<()> {
    let script = cqhb_testdata::workspace_root().join("xtask/python/exact_geodesics.py");
    let status = std::process::Command::new(python)
        .arg(&script)
        .arg(mesh)
        .arg(sources)
        .arg(out)
        .stderr(std::process::Stdio::null())
        .status()
        .with_context(|| script.display().to_string())?;
    anyhow::ensure!(status.success(), "{} failed: {status}", script.display());
    Ok(())
}
