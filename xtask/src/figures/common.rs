//! Helpers shared by the figures: reading the shared meshes, eigenbases,
//! coupling, rendering panels.

use std::path::Path;

use anyhow::{Context, Result};
use cqhb_apps::sample::farthest_points;
use cqhb_apps::{BasisParams, Correspondence, CoupledBases, SpectralBasis, couple_bases};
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

pub fn shape(data: &Path, rel: &str, k_prime: usize) -> Result<Shape> {
    let mesh = cqhb_mesh::read_path(data.join(rel), None).with_context(|| rel.to_string())?;
    let basis = SpectralBasis::compute(&mesh, &BasisParams::new(k_prime), 0)
        .with_context(|| format!("{rel}: eigenbasis"))?;
    let name = Path::new(rel)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    Ok(Shape { name, mesh, basis })
}

/// TOSCA shapes of `folder` (`tosca-iso` or `tosca-noniso`) with their
/// ground-truth lists (`corres/NAME.vts`, 1-based, line-aligned across shapes).
pub fn tosca(
    data: &Path,
    folder: &str,
    names: &[&str],
    k_prime: usize,
) -> Result<(Vec<Shape>, Vec<Vec<u32>>)> {
    let mut shapes = Vec::new();
    let mut lists = Vec::new();
    for name in names {
        let s = shape(data, &format!("{folder}/{name}.off"), k_prime)?;
        lists.push(cqhb_mesh::corr::read_index_list(
            data.join(format!("{folder}/corres/{name}.vts")),
            cqhb_mesh::corr::IndexBase::One,
            Some(s.mesh.n_vertices()),
        )?);
        shapes.push(s);
    }
    Ok((shapes, lists))
}

/// `count` rows of line-aligned ground-truth lists, spread by farthest-point
/// sampling of `list`'s vertices on `mesh`.
pub fn spread_rows(list: &[u32], mesh: &TriMesh, count: usize) -> Vec<usize> {
    let cand: Vec<usize> = list.iter().map(|&v| v as usize).collect();
    farthest_points(mesh.positions(), &cand, cand[0], count)
        .into_iter()
        .filter_map(|v| cand.iter().position(|c| *c == v))
        .collect()
}

/// `count` of `pairs` spread by farthest-point sampling on the first shape.
pub fn spread(pairs: &[[u32; 2]], first: &TriMesh, count: usize) -> Vec<[u32; 2]> {
    let cand: Vec<usize> = pairs.iter().map(|p| p[0] as usize).collect();
    farthest_points(first.positions(), &cand, cand[0], count)
        .into_iter()
        .filter_map(|v| pairs.iter().find(|p| p[0] as usize == v).copied())
        .collect()
}

/// Couples shapes along `edges` (`(i, j, pairs)`), k coupled functions.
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
