//! Fig. 4: Φ̂ᵀWΦ̂ of coupled bases: two horse poses (near-isometric; the
//! paper: elephants), horse ↔ camel with 40 of the 124 markers
//! (non-isometric; the paper: elephant–horse), and four humanoids coupled
//! at once (tosca-noniso 8_man_01 at the centre of a star to 8_man_02,
//! 8_gorilla_01 and 8_gorilla_02; 25 points, k = 15). The humanoids'
//! correspondences are ground-truth rows of tosca-noniso, which (unlike
//! tosca-iso's across classes) correspond across men and gorillas; the
//! similarity fit of each edge's 900 rows is reported as the check.

use std::path::Path;

use anyhow::Result;
use cqhb_joint::diagnostics::lambda_matrix;
use cqhb_mesh::corr::{IndexBase, read_pairs};
use cqhb_render::layout::Grid;
use serde_json::json;

use super::common::{Runs, Shape, couple, matrix_panel, procrustes_fit, shape, tosca};
use super::params::{
    HUMANOID_K, HUMANOID_POINTS, K, K_PRIME, NEAR_ISOMETRIC_POINTS, NON_ISOMETRIC_POINTS,
    PAPER_FACTOR, paper,
};
use super::{Check, Figure, Options};

/// The humanoids: the centre of the star first.
const HUMANOIDS: [&str; 4] = ["8_man_01", "8_man_02", "8_gorilla_01", "8_gorilla_02"];

/// Whether `ours` is within [`PAPER_FACTOR`] of `theirs`.
fn near(ours: f64, theirs: f64) -> bool {
    ours <= PAPER_FACTOR * theirs && theirs <= PAPER_FACTOR * ours
}
use cqhb_apps::pipeline::{sample_rows, subsample};

pub fn run(data: &Path, o: &Options) -> Result<Figure> {
    let size = if o.quick { (240, 220) } else { (300, 280) };
    let mut panels = Vec::new();
    let mut numbers = serde_json::Map::new();
    let mut runs = Runs::default();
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
        &mut runs,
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
        &mut runs,
    )?;
    push("non_isometric", &[&h0, &camel], &c, &mut panels)?;
    let (humans, lists) = tosca(data, "tosca-noniso", &HUMANOIDS, K_PRIME)?;
    // Do the rows correspond? The similarity fit of all rows, per edge.
    let fits: Vec<f64> = (1..humans.len())
        .map(|j| {
            let rows = |s: usize| -> Vec<[f64; 3]> {
                lists[s]
                    .iter()
                    .map(|&v| humans[s].mesh.positions()[v as usize])
                    .collect()
            };
            procrustes_fit(&rows(0), &rows(j))
        })
        .collect();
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
    let c = couple(&refs, edges, HUMANOID_K, &mut runs)?;
    push("humanoids", &refs, &c, &mut panels)?;
    numbers.insert("humanoid_rows_similarity_fit".into(), json!(fits));
    let png = o.out.join("fig4.png");
    Grid::new(4, size.0, size.1)
        .compose(&panels)?
        .save_png(&png)?;
    let f = |key: &str| -> Vec<f64> {
        numbers[key]
            .as_array()
            .map(|a| a.iter().map(|v| v.as_f64().unwrap_or(f64::NAN)).collect())
            .unwrap_or_default()
    };
    let (near_iso, non_iso, humanoids) = (f("near_isometric"), f("non_isometric"), f("humanoids"));
    let fmt = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.3}"))
            .collect::<Vec<_>>()
            .join("/")
    };
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let paper_humanoids = mean(&paper::FIG4_HUMANOIDS);
    let checks = vec![
        Check::new(
            near_iso
                .iter()
                .zip(paper::FIG4_NEAR_ISOMETRIC)
                .all(|(o, p)| near(*o, p)),
            format!(
                "near-isometric within × {PAPER_FACTOR} of the paper: {} vs {:?}",
                fmt(&near_iso),
                paper::FIG4_NEAR_ISOMETRIC
            ),
        ),
        Check::new(
            non_iso
                .iter()
                .zip(paper::FIG4_NON_ISOMETRIC)
                .all(|(o, p)| near(*o, p)),
            format!(
                "non-isometric within × {PAPER_FACTOR} of the paper: {} vs {:?}",
                fmt(&non_iso),
                paper::FIG4_NON_ISOMETRIC
            ),
        ),
        Check::new(
            near(mean(&humanoids), paper_humanoids),
            format!(
                "humanoids' mean within × {PAPER_FACTOR} of the paper's readable values' mean: {:.3} vs {paper_humanoids:.3}",
                mean(&humanoids)
            ),
        ),
        Check::new(
            near_iso.iter().fold(0.0, |a: f64, b| a.max(*b))
                < non_iso.iter().fold(f64::INFINITY, |a: f64, b| a.min(*b)),
            format!(
                "near-isometric pair more diagonal than the non-isometric one: {} vs {}",
                fmt(&near_iso),
                fmt(&non_iso)
            ),
        ),
    ];
    let claim = format!(
        "near-isometric poses diagonalize to {}, the non-isometric pair to {}, the humanoids to {} (their ground-truth rows fit by a similarity transform at {} of the spread: real correspondences); the normalized μ = 1 weighs diagonality against coupling differently from the paper's unstated μ.",
        fmt(&near_iso),
        fmt(&non_iso),
        fmt(&humanoids),
        fmt(&fits)
    );
    Ok(Figure {
        number: 4,
        title: "Φ̂ᵀWΦ̂ of coupled bases: near-isometric, non-isometric, four humanoids".into(),
        png,
        parameters: json!({"k": K, "k_prime": K_PRIME, "near_isometric": "horse-reference ↔ horse-01, 40 points", "non_isometric": "horse ↔ camel, 40 of markers-124", "humanoids": {"shapes": HUMANOIDS, "folder": "tosca-noniso", "correspondences": "25 farthest of the 900 ground-truth rows (corres/*.vts, line-aligned across men and gorillas)", "points": HUMANOID_POINTS, "k": HUMANOID_K, "graph": "star around 8_man_01"}}),
        numbers: serde_json::Value::Object(numbers),
        paper: format!(
            "near-isometric {:?}, non-isometric {:?}, humanoids {:?}…",
            paper::FIG4_NEAR_ISOMETRIC,
            paper::FIG4_NON_ISOMETRIC,
            paper::FIG4_HUMANOIDS
        ),
        criterion: format!(
            "ours within a factor {PAPER_FACTOR} of each number the paper reports, and near-isometric shapes more diagonal than non-isometric ones; holds when every check passes, does not hold when none does"
        ),
        checks,
        claim,
        optimizations: runs,
    })
}
