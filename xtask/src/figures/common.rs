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
