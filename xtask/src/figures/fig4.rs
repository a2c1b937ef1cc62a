//! Fig. 4: Φ̂ᵀWΦ̂ of coupled bases: two horse poses (near-isometric; the
//! paper: elephants), horse ↔ camel with 40 of the 124 markers
//! (non-isometric; the paper: elephant–horse), and four humanoids coupled
//! at once (TOSCA david0, david1, michael0, victoria0; 25 points, k = 15).

use std::path::Path;

use anyhow::Result;
use cqhb_joint::diagnostics::lambda_matrix;
use cqhb_mesh::corr::{IndexBase, read_pairs};
use cqhb_render::layout::Grid;
use serde_json::json;

use super::common::{Shape, couple, matrix_panel, shape, tosca};
use super::params::{
    HUMANOID_K, HUMANOID_POINTS, K, K_PRIME, NEAR_ISOMETRIC_POINTS, NON_ISOMETRIC_POINTS, paper,
};
use super::{Figure, Options};
use cqhb_apps::pipeline::{sample_rows, subsample};

pub fn run(data: &Path, o: &Options) -> Result<Figure> {
    let size = if o.quick { (240, 220) } else { (300, 280) };
    let mut panels = Vec::new();
    let mut numbers = serde_json::Map::new();
    let mut push = |label: &str,
                    shapes: &[&Shape],
                    c: &cqhb_apps::CoupledBases,
                    panels: &mut Vec<_>|
     -> Result<()> {
        for (i, s) in shapes.iter().enumerate() {
            let m = lambda_matrix(s.basis.values(), c.coefficients[i].as_ref());
            panels.push(matrix_panel(
                &m,
                size,
                format!(
                    "{} {:.3}",
                    s.name.trim_end_matches("-reference"),
                    c.info.off_diagonal_ratio[i]
                ),
            )?);
        }
        numbers.insert(label.into(), json!(c.info.off_diagonal_ratio));
        Ok(())
    };
    let (h0, h1, camel) = (
        shape(data, "horse-camel/horse-reference.obj", K_PRIME)?,
        shape(data, "horse-camel/horse-01.obj", K_PRIME)?,
        shape(data, "horse-camel/camel-reference.obj", K_PRIME)?,
    );
    let n = h0.mesh.n_vertices() as u32;
    let identity: Vec<[u32; 2]> = (0..n).map(|v| [v, v]).collect();
    let c = couple(
        &[&h0, &h1],
        vec![(0, 1, subsample(&identity, &h0.mesh, NEAR_ISOMETRIC_POINTS))],
        K,
    )?;
    push("near_isometric", &[&h0, &h1], &c, &mut panels)?;
    let markers = read_pairs(
        data.join("horse-camel/markers-124.txt"),
        IndexBase::Zero,
        [Some(h0.mesh.n_vertices()), Some(camel.mesh.n_vertices())],
    )?;
    let c = couple(
        &[&h0, &camel],
        vec![(0, 1, subsample(&markers, &h0.mesh, NON_ISOMETRIC_POINTS))],
        K,
    )?;
    push("non_isometric", &[&h0, &camel], &c, &mut panels)?;
    let names = ["david0", "david1", "michael0", "victoria0"];
    let (humans, lists) = tosca(data, "tosca-iso", &names, K_PRIME)?;
    let row_index = sample_rows(&lists[0], &humans[0].mesh, HUMANOID_POINTS);
    let edges = (1..humans.len())
        .map(|j| {
            (
                0,
                j,
                row_index
                    .iter()
                    .map(|&r| [lists[0][r], lists[j][r]])
                    .collect(),
            )
        })
        .collect();
    let refs: Vec<&Shape> = humans.iter().collect();
    let c = couple(&refs, edges, HUMANOID_K)?;
    push("humanoids", &refs, &c, &mut panels)?;
    let png = o.out.join("fig4.png");
    Grid::new(4, size.0, size.1)
        .compose(&panels)?
        .save_png(&png)?;
    let near = numbers["near_isometric"].clone();
    let non = numbers["non_isometric"].clone();
    let f = |v: &serde_json::Value, i: usize| v[i].as_f64().unwrap_or(f64::NAN);
    let claim = format!(
        "Partly: near-isometric poses diagonalize to {:.3}/{:.3} (paper 0.02/0.018) and the non-isometric pair is less diagonal ({:.3}/{:.3}), but far more diagonal than the paper's 0.44/0.49 — our μ is normalized (μ = 1 dimensionless), which weighs diagonality more than the paper's unstated μ did.",
        f(&near, 0),
        f(&near, 1),
        f(&non, 0),
        f(&non, 1)
    );
    Ok(Figure {
        number: 4,
        title: "Φ̂ᵀWΦ̂ of coupled bases: near-isometric, non-isometric, four humanoids".into(),
        png,
        parameters: json!({"k": K, "k_prime": K_PRIME, "near_isometric": "horse-reference ↔ horse-01, 40 points", "non_isometric": "horse ↔ camel, 40 of markers-124", "humanoids": {"shapes": names, "points": HUMANOID_POINTS, "k": HUMANOID_K, "graph": "star around david0"}}),
        numbers: serde_json::Value::Object(numbers),
        paper: format!(
            "near-isometric {:?}, non-isometric {:?}, humanoids {:?}…",
            paper::FIG4_NEAR_ISOMETRIC,
            paper::FIG4_NON_ISOMETRIC,
            paper::FIG4_HUMANOIDS
        ),
        claim,
    })
}
