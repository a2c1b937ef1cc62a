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

/// Couples shapes along `edges` (`(i, j, pairs)`), k coupled functions
/// ([`couple_bases`], the paper's problem with the default parameters).
pub fn couple(
    shapes: &[&Shape],
    edges: Vec<(usize, usize, Vec<[u32; 2]>)>,
    k: usize,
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
    Ok(couple_bases(&bases, &corr, &CoupleParams::new(k), true)?)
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
