//! Fig. 1: eigenfunctions φ₁…φ₆ of cat and lion computed separately, and the
//! coupled functions (55 markers).

use std::path::Path;

use anyhow::Result;
use cqhb_mesh::corr::{IndexBase, read_pairs};
use cqhb_render::Camera;
use cqhb_render::layout::Grid;
use serde_json::json;

use super::common::{Runs, agreement, column, couple, lion2cat, mesh_panel, shape};
use super::params::{AGREEMENT, FIG1_FUNCTIONS, K, K_PRIME};
use super::{Check, Figure, Options};

pub fn run(data: &Path, o: &Options) -> Result<Figure> {
    let (cat, lion) = (
        shape(data, "cat-lion/cat-reference.obj", K_PRIME)?,
        shape(data, "cat-lion/lion-reference.obj", K_PRIME)?,
    );
    let pairs = read_pairs(
        data.join("cat-lion/markers-55.txt"),
        IndexBase::Zero,
        [Some(cat.mesh.n_vertices()), Some(lion.mesh.n_vertices())],
    )?;
    let mut runs = Runs::default();
    let c = couple(&[&cat, &lion], vec![(0, 1, pairs.clone())], K, &mut runs)?;
    // The dense lion→cat map (independent of the 55 coupling markers) carries
    // each cat function onto the lion.
    let lion2cat = lion2cat(data, &cat.mesh, &lion.mesh)?;
    let map: Vec<[usize; 2]> = lion2cat.iter().enumerate().map(|(l, &c)| [c, l]).collect();
    let r = |a, b| -> Vec<f64> {
        (1..=FIG1_FUNCTIONS)
            .map(|j| agreement(a, b, &map, j))
            .collect()
    };
    let r_eig = r(cat.basis.vectors(), lion.basis.vectors());
    let r_cpl = r(c.bases[0].as_ref(), c.bases[1].as_ref());
    let agreeing = |v: &[f64]| v.iter().filter(|&&x| x >= AGREEMENT).count();
    let fmt = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.2}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let size = if o.quick { (150, 150) } else { (220, 220) };
    let cam = Camera::front_y_up();
    let mut panels = Vec::new();
    for (label, phis) in [
        ("eig", [cat.basis.vectors(), lion.basis.vectors()]),
        ("coupled", [c.bases[0].as_ref(), c.bases[1].as_ref()]),
    ] {
        for (s, phi) in [&cat, &lion].iter().zip(phis) {
            for j in 1..=FIG1_FUNCTIONS {
                panels.push(mesh_panel(
                    &s.mesh,
                    &column(phi, j),
                    &cam,
                    size,
                    format!("{} {label} {j}", short(&s.name)),
                )?);
            }
        }
    }
    let png = o.out.join("fig1.png");
    Grid::new(FIG1_FUNCTIONS, size.0, size.1)
        .compose(&panels)?
        .save_png(&png)?;
    Ok(Figure {
        number: 1,
        title: "Eigenfunctions of cat and lion vs coupled functions".into(),
        png,
        parameters: json!({"k": K, "k_prime": K_PRIME, "correspondences": "cat-lion/markers-55.txt (55)"}),
        numbers: json!({
            "agreement": {"laplacian": r_eig, "coupled": r_cpl},
            "off_diag_ratio": c.info.off_diagonal_ratio,
            "coupling_residual": {"before": c.info.initial_coupling_residual, "after": c.info.coupling_residual},
        }),
        paper: "visual only".into(),
        criterion: format!(
            "agreement of function j = correlation of the cat's function j carried by lion2cat with the lion's, over the lion's vertices; agree when ≥ {AGREEMENT}; holds when every check passes, does not hold when none does"
        ),
        checks: vec![
            Check::new(
                agreeing(&r_cpl) == FIG1_FUNCTIONS,
                format!(
                    "coupled functions 1–{FIG1_FUNCTIONS} agree: {} of {FIG1_FUNCTIONS} (r = {})",
                    agreeing(&r_cpl),
                    fmt(&r_cpl)
                ),
            ),
            Check::new(
                agreeing(&r_eig) < FIG1_FUNCTIONS,
                format!(
                    "separate eigenfunctions 1–{FIG1_FUNCTIONS} do not all agree: {} of {FIG1_FUNCTIONS} agree (r = {})",
                    agreeing(&r_eig),
                    fmt(&r_eig)
                ),
            ),
        ],
        claim: format!(
            "the coupled functions of cat and lion agree in {} of {FIG1_FUNCTIONS} (separate eigenfunctions: {} of {FIG1_FUNCTIONS}), at off/diag ratios {:.3} / {:.3}.",
            agreeing(&r_cpl),
            agreeing(&r_eig),
            c.info.off_diagonal_ratio[0],
            c.info.off_diagonal_ratio[1]
        ),
        optimizations: runs,
    })
}

/// `cat-reference` → `cat`.
fn short(name: &str) -> &str {
    name.split('-').next().unwrap_or(name)
}
