//! Helpers shared by the figures: reading the shared meshes and their
//! eigenbases, coupling (all through [`cqhb_apps::pipeline`]), rendering panels.

use std::path::Path;

use anyhow::{Context, Result};
use cqhb_apps::pipeline::{
    self, BasisParams, Correspondence, CoupledBases, SpectralBasis, couple_bases,
};
use cqhb_joint::CoupleParams;
use cqhb_mesh::TriMesh;
use cqhb_render::layout::Panel;
use cqhb_render::{Camera, HeatmapParams, MeshParams, render_heatmap, render_mesh};
use faer::{Mat, MatRef};

/// A shared mesh and its eigenbasis with `k_prime` pairs.
pub struct Shape {
    pub name: String,
    pub mesh: TriMesh,
    pub basis: SpectralBasis,
}

/// The dense ground-truth map `cat-lion/lion2cat.txt`: for each lion
/// vertex, its cat vertex (independent of the coupling markers).
pub fn lion2cat(data: &Path, cat: &TriMesh, lion: &TriMesh) -> Result<Vec<usize>> {
    let map = cqhb_mesh::corr::read_dense_map(
        data.join("cat-lion/lion2cat.txt"),
        cqhb_mesh::corr::IndexBase::Zero,
        lion.n_vertices(),
        cat.n_vertices(),
    )?;
    Ok(map.into_iter().map(|v| v as usize).collect())
}

/// Reads `rel` (relative to the data folder) and computes its eigenbasis.
pub fn shape(data: &Path, rel: &str, k_prime: usize) -> Result<Shape> {
    let mut v = shapes(data, &[rel], k_prime)?;
    Ok(v.remove(0))
}

/// Reads the meshes `rels` and computes their eigenbases, one per core
/// ([`pipeline::compute_bases`]; each solve sequential, so the bases are
/// the same as one by one).
pub fn shapes(data: &Path, rels: &[&str], k_prime: usize) -> Result<Vec<Shape>> {
    let mut meshes = Vec::with_capacity(rels.len());
    for rel in rels {
        meshes.push(cqhb_mesh::read_path(data.join(rel), None).with_context(|| rel.to_string())?);
    }
    let refs: Vec<&TriMesh> = meshes.iter().collect();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let bases = pipeline::compute_bases(&refs, &BasisParams::new(k_prime), threads, &|_, _| {})
        .map_err(|e| {
            let rel = match &e {
                cqhb_apps::AppsError::Eigen { shape, .. }
                | cqhb_apps::AppsError::Laplacian { shape, .. } => rels[*shape],
                _ => "",
            };
            anyhow::Error::new(e).context(format!("{rel}: eigenbasis"))
        })?;
    Ok(rels
        .iter()
        .zip(meshes)
        .zip(bases)
        .map(|((rel, mesh), basis)| Shape {
            name: Path::new(rel)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            mesh,
            basis,
        })
        .collect())
}

/// TOSCA shapes of `folder` (`tosca-iso` or `tosca-noniso`) with their
/// ground-truth lists (`corres/NAME.vts`, 1-based, line-aligned across shapes).
pub fn tosca(
    data: &Path,
    folder: &str,
    names: &[&str],
    k_prime: usize,
) -> Result<(Vec<Shape>, Vec<Vec<u32>>)> {
    let rels: Vec<String> = names.iter().map(|n| format!("{folder}/{n}.off")).collect();
    let rel_refs: Vec<&str> = rels.iter().map(String::as_str).collect();
    let shapes = shapes(data, &rel_refs, k_prime)?;
    let mut lists = Vec::new();
    for (name, s) in names.iter().zip(&shapes) {
        lists.push(cqhb_mesh::corr::read_index_list(
            data.join(format!("{folder}/corres/{name}.vts")),
            cqhb_mesh::corr::IndexBase::One,
            Some(s.mesh.n_vertices()),
        )?);
    }
    Ok((shapes, lists))
}

/// Joint diagonalizations run by a figure, and how many stopped on their
/// iteration budget (their best point is used).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Runs {
    pub total: usize,
    pub unconverged: usize,
}

impl Runs {
    /// Counts the optimizer runs of `c` (one per band; none for the closed form).
    pub fn record(&mut self, c: &CoupledBases) {
        let (runs, failed) = c.optimizer_runs();
        self.total += runs;
        self.unconverged += failed;
    }
}

/// Couples shapes along `edges` (`(i, j, pairs)`), k coupled functions
/// ([`couple_bases`], the paper's problem with the default parameters),
/// counted in `runs`.
pub fn couple(
    shapes: &[&Shape],
    edges: Vec<(usize, usize, Vec<[u32; 2]>)>,
    k: usize,
    runs: &mut Runs,
) -> Result<CoupledBases> {
    let bases: Vec<&SpectralBasis> = shapes.iter().map(|s| &s.basis).collect();
    let corr: Vec<Correspondence> = edges
        .into_iter()
        .map(|(source, target, pairs)| Correspondence {
            source,
            target,
            pairs,
        })
        .collect();
    let c = couple_bases(&bases, &corr, &CoupleParams::new(k), true)?;
    runs.record(&c);
    Ok(c)
}

/// Pearson correlation of column `j` of `phi_1` and of `phi_2` over the
/// corresponding vertices `pairs` (`[vertex of 1, vertex of 2]`): how well
/// function `j` of one shape, carried by the correspondence, is function
/// `j` of the other (1: the same up to scale; its sign says whether they
/// are flipped).
pub fn agreement(
    phi_1: MatRef<'_, f64>,
    phi_2: MatRef<'_, f64>,
    pairs: &[[usize; 2]],
    j: usize,
) -> f64 {
    let a: Vec<f64> = pairs.iter().map(|p| phi_1[(p[0], j)]).collect();
    let b: Vec<f64> = pairs.iter().map(|p| phi_2[(p[1], j)]).collect();
    pearson(&a, &b)
}

/// Pearson correlation of two samples of equal length.
pub fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
    cov / (va * vb).sqrt()
}

/// How well a similarity transform (rotation, scale, translation) maps
/// the points `y` onto their counterparts `x`: $1 - \min\lVert X - sRY -
/// t\rVert^2 / \lVert X - \bar X\rVert^2$, the fraction of $X$'s spread
/// the best fit explains (reflections allowed). Rows of one class of
/// tosca-iso score about 0.8, unrelated rows about 0 (issue #16).
pub fn procrustes_fit(x: &[[f64; 3]], y: &[[f64; 3]]) -> f64 {
    let n = x.len() as f64;
    let centred = |p: &[[f64; 3]]| -> Vec<[f64; 3]> {
        let c: Vec<f64> = (0..3)
            .map(|k| p.iter().map(|q| q[k]).sum::<f64>() / n)
            .collect();
        p.iter()
            .map(|q| [q[0] - c[0], q[1] - c[1], q[2] - c[2]])
            .collect()
    };
    let (xc, yc) = (centred(x), centred(y));
    let norm2 = |p: &[[f64; 3]]| -> f64 { p.iter().flatten().map(|v| v * v).sum() };
    let cross = Mat::<f64>::from_fn(3, 3, |i, j| {
        xc.iter().zip(&yc).map(|(a, b)| a[i] * b[j]).sum()
    });
    // The best fit explains (Σ singular values)² / (‖X‖² ‖Y‖²) of X's spread.
    let Ok(s) = cross.singular_values() else {
        return f64::NAN;
    };
    let sum: f64 = s.iter().sum();
    sum * sum / (norm2(&xc) * norm2(&yc))
}

/// Column `j` of a basis as a field.
pub fn column(phi: MatRef<'_, f64>, j: usize) -> Vec<f64> {
    (0..phi.nrows()).map(|v| phi[(v, j)]).collect()
}

/// A mesh panel of a field.
pub fn mesh_panel(
    mesh: &TriMesh,
    field: &[f64],
    camera: &Camera,
    size: (u32, u32),
    title: String,
) -> Result<Panel> {
    let params = MeshParams {
        width: size.0,
        height: size.1,
        ..MeshParams::default()
    };
    Ok(Panel::new(
        render_mesh(mesh, Some(field), camera, &params)?,
        title,
    ))
}

/// A heat-map panel of a matrix (symmetric colour range around 0).
pub fn matrix_panel(m: &Mat<f64>, size: (u32, u32), title: String) -> Result<Panel> {
    let values: Vec<f64> = (0..m.nrows())
        .flat_map(|r| (0..m.ncols()).map(move |c| m[(r, c)]))
        .collect();
    let params = HeatmapParams {
        width: size.0,
        height: size.1,
        ..HeatmapParams::default()
    };
    Ok(Panel::new(
        render_heatmap(&values, m.nrows(), m.ncols(), &params)?,
        title,
    ))
}
