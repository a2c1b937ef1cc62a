//! Figs. 5 and 6: sensitivity of coupling to correspondence error. Ten
//! coupling points between two poses of a human (TOSCA david0 ↔ david1),
//! each target moved to a vertex at geodesic distance e × diameter from
//! the true one (seeded), e = 0, 1, 3, 6, 15 %: the off/diag ratio
//! (Fig. 5) and the coupled functions at 15 % (Fig. 6).

use std::path::Path;

use anyhow::Result;
use cqhb_apps::geodesic::{HeatGeodesics, HeatParams, geodesic_diameter};
use cqhb_mesh::corr::pairs_from_lists;
use cqhb_mesh::synthetic::Rng;
use cqhb_render::Camera;
use cqhb_render::layout::{Grid, Panel};
use cqhb_render::plot::{PlotParams, Series, render_plot};
use serde_json::json;

use super::common::{Runs, Shape, agreement, column, couple, mesh_panel, tosca};
use super::params::{AGREEMENT, FIG5_ERRORS, FIG5_POINTS, K, K_PRIME, PAPER_FACTOR, paper_fig5};
use super::{Check, Figure, Options};
use cqhb_apps::pipeline::subsample;

/// The two humans, the ten true correspondences and all of them.
type Setup = (Shape, Shape, Vec<[u32; 2]>, Vec<[u32; 2]>);

fn setup(data: &Path) -> Result<Setup> {
    let (shapes, lists) = tosca(data, "tosca-iso", &["david0", "david1"], K_PRIME)?;
    let truth = pairs_from_lists(&lists[0], &lists[1])?;
    let [a, b]: [Shape; 2] = shapes
        .try_into()
        .map_err(|_| anyhow::anyhow!("two shapes expected"))?;
    let pts = subsample(&truth, &a.mesh, FIG5_POINTS);
    Ok((a, b, pts, truth))
}

/// `pairs` with each target moved to a vertex at distance ≈ `error` ×
/// diameter (the candidate within ±10 % of it picked by a seeded draw; the
/// nearest distance when none is).
fn perturb(
    geo: &HeatGeodesics,
    diameter: f64,
    pairs: &[[u32; 2]],
    error: f64,
    seed: u64,
) -> Result<Vec<[u32; 2]>> {
    if error == 0.0 {
        return Ok(pairs.to_vec());
    }
    let targets: Vec<usize> = pairs.iter().map(|p| p[1] as usize).collect();
    let d = geo.distances(&targets)?;
    let want = error * diameter;
    let mut rng = Rng::new(seed);
    Ok(pairs
        .iter()
        .enumerate()
        .map(|(j, p)| {
            let near: Vec<usize> = (0..d.nrows())
                .filter(|&v| (d[(v, j)] - want).abs() <= 0.1 * want)
                .collect();
            let v = if near.is_empty() {
                (0..d.nrows())
                    .min_by(|&a, &b| {
                        (d[(a, j)] - want)
                            .abs()
                            .total_cmp(&(d[(b, j)] - want).abs())
                    })
                    .unwrap_or(p[1] as usize)
            } else {
                near[rng.below(near.len() as u64) as usize]
            };
            [p[0], v as u32]
        })
        .collect())
}

pub fn run(data: &Path, o: &Options) -> Result<Figure> {
    let (a, b, pts, _) = setup(data)?;
    let geo = HeatGeodesics::new(&b.mesh, &b.basis.laplacian, &HeatParams::default())?;
    let diameter = geodesic_diameter(&geo, 4)?;
    let mut ratios = Vec::new();
    let mut runs = Runs::default();
    for (i, &e) in FIG5_ERRORS.iter().enumerate() {
        let pairs = perturb(&geo, diameter, &pts, e, 5 + i as u64)?;
        let c = couple(&[&a, &b], vec![(0, 1, pairs)], K, &mut runs)?;
        ratios.push(c.info.off_diagonal_ratio.clone());
    }
    let ours = |s: usize| -> Vec<[f64; 2]> {
        FIG5_ERRORS
            .iter()
            .zip(&ratios)
            .map(|(e, r)| [100.0 * e, r[s]])
            .collect()
    };
    let paper: Vec<[f64; 2]> = FIG5_ERRORS[1..]
        .iter()
        .zip(paper_fig5::RATIOS)
        .map(|(e, r)| [100.0 * e, r])
        .collect();
    let size = if o.quick { (480, 360) } else { (640, 480) };
    let plot = render_plot(
        &[
            Series::new("david0 (ours)", ours(0)),
            Series::new("david1 (ours)", ours(1)),
            Series::new("paper, first shape", paper),
        ],
        &PlotParams {
            width: size.0,
            height: size.1,
            title: Some(format!("{FIG5_POINTS} coupling points with error, k = {K}")),
            x_label: "correspondence error (% of geodesic diameter)".into(),
            y_label: "off/diag ratio".into(),
            y_range: Some((0.0, 0.2)),
            ..PlotParams::default()
        },
    )?;
    let png = o.out.join("fig5.png");
    Grid::new(1, size.0, size.1)
        .compose(&[Panel::new(plot, String::new())])?
        .save_png(&png)?;
    let first: Vec<f64> = ratios.iter().map(|r| r[0]).collect();
    let rising = |s: usize| ratios.windows(2).filter(|w| w[1][s] >= w[0][s]).count();
    let steps = ratios.len() - 1;
    let within: Vec<bool> = first[1..]
        .iter()
        .zip(paper_fig5::RATIOS)
        .map(|(o, p)| *o <= PAPER_FACTOR * p && p <= PAPER_FACTOR * *o)
        .collect();
    let fmt = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.3}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    Ok(Figure {
        number: 5,
        title: "Sensitivity of coupled bases to correspondence error".into(),
        png,
        parameters: json!({"pair": "tosca-iso david0 ↔ david1", "points": FIG5_POINTS, "errors_of_diameter": FIG5_ERRORS, "k": K, "k_prime": K_PRIME, "diameter": diameter}),
        numbers: json!({"off_diag_ratio": ratios}),
        paper: format!("first shape at 1, 3, 6, 15 %: {:?}", paper_fig5::RATIOS),
        criterion: format!(
            "the paper's claim is graceful degradation: the off/diag ratio rises with the correspondence error at every step, on both shapes; and its numbers: ours within a factor {PAPER_FACTOR} of the first shape's at 1, 3, 6, 15 %; holds when every check passes, does not hold when none does"
        ),
        checks: vec![
            Check::new(
                rising(0) == steps && rising(1) == steps,
                format!(
                    "monotone rise: {} and {} of {steps} steps rise",
                    rising(0),
                    rising(1)
                ),
            ),
            Check::new(
                within.iter().all(|&w| w),
                format!(
                    "within × {PAPER_FACTOR} of the paper at every error: {} of 4 ({} vs {})",
                    within.iter().filter(|&&w| w).count(),
                    fmt(&first[1..]),
                    fmt(&paper_fig5::RATIOS)
                ),
            ),
        ],
        claim: format!(
            "the first shape's ratio goes from {:.3} at 0 % to {:.3} at 15 % (paper {:.3} at 1 % to {:.3}).",
            first[0],
            first[first.len() - 1],
            paper_fig5::RATIOS[0],
            paper_fig5::RATIOS[3]
        ),
        optimizations: runs,
    })
}

/// Fig. 6: coupled functions 1–6 of the two humans from 10 points with 15 % error.
pub fn run_fig6(data: &Path, o: &Options) -> Result<Figure> {
    let (a, b, pts, truth) = setup(data)?;
    let geo = HeatGeodesics::new(&b.mesh, &b.basis.laplacian, &HeatParams::default())?;
    let diameter = geodesic_diameter(&geo, 4)?;
    let e = FIG5_ERRORS[FIG5_ERRORS.len() - 1];
    let pairs = perturb(&geo, diameter, &pts, e, 5 + FIG5_ERRORS.len() as u64 - 1)?;
    let mut runs = Runs::default();
    let c = couple(&[&a, &b], vec![(0, 1, pairs)], K, &mut runs)?;
    let map: Vec<[usize; 2]> = truth
        .iter()
        .map(|p| [p[0] as usize, p[1] as usize])
        .collect();
    let shown = 6;
    let r: Vec<f64> = (1..=shown)
        .map(|j| agreement(c.bases[0].as_ref(), c.bases[1].as_ref(), &map, j))
        .collect();
    // For reference (not a check): the separate eigenfunctions.
    let r_eig: Vec<f64> = (1..=shown)
        .map(|j| agreement(a.basis.vectors(), b.basis.vectors(), &map, j))
        .collect();
    let size = if o.quick { (130, 200) } else { (180, 280) };
    let cam = Camera::front(); // TOSCA meshes are z-up
    let mut panels = Vec::new();
    for (s, phi) in [(&a, c.bases[0].as_ref()), (&b, c.bases[1].as_ref())] {
        for j in 1..=shown {
            panels.push(mesh_panel(
                &s.mesh,
                &column(phi, j),
                &cam,
                size,
                format!("{} {j}", s.name),
            )?);
        }
    }
    let png = o.out.join("fig6.png");
    Grid::new(6, size.0, size.1)
        .compose(&panels)?
        .save_png(&png)?;
    Ok(Figure {
        number: 6,
        title: "Coupled functions of two humans from 10 points with 15 % error".into(),
        png,
        parameters: json!({"pair": "tosca-iso david0 ↔ david1", "points": FIG5_POINTS, "error_of_diameter": e, "k": K}),
        numbers: json!({"off_diag_ratio": c.info.off_diagonal_ratio, "agreement": {"coupled": r, "laplacian": r_eig}}),
        paper: "visual: the coupled functions still agree".into(),
        criterion: format!(
            "agreement of function j = correlation of david0's coupled function j carried by the ground truth (5000 rows) with david1's; one check per function shown, agree when ≥ {AGREEMENT}; holds when all agree, does not hold when none does"
        ),
        checks: r
            .iter()
            .enumerate()
            .map(|(j, &x)| {
                Check::new(
                    x >= AGREEMENT,
                    format!("coupled function {}: r = {x:.3}", j + 1),
                )
            })
            .collect(),
        claim: format!(
            "with 15 % correspondence error, {} of {shown} coupled functions of the two poses agree (separate eigenfunctions: {} of {shown}); off/diag ratios {:.3} / {:.3}.",
            r.iter().filter(|&&x| x >= AGREEMENT).count(),
            r_eig.iter().filter(|&&x| x >= AGREEMENT).count(),
            c.info.off_diagonal_ratio[0],
            c.info.off_diagonal_ratio[1]
        ),
        optimizations: runs,
    })
}
