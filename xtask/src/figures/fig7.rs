//! Fig. 7: human ↔ gorilla functional correspondence (TOSCA non-isometric)
//! from 25 of the 900 ground-truth points, k = 20: the paper's method
//! (eq. 19 in coupled bases) against the standard functional map in
//! Laplacian bases, plus what the paper could not show — geodesic error
//! curves against ground truth, today's regularizers (descriptor
//! commutativity), eq. 18 in coupled bases, and ZoomOut.

use std::path::Path;

use anyhow::Result;
use cqhb_apps::eval::{cumulative_curve, geodesic_errors, mean, thresholds};
use cqhb_apps::fmap::{FmapParams, ZoomOutParams};
use cqhb_apps::geodesic::{HeatGeodesics, HeatParams};
use cqhb_apps::matching::{MatchMethod, MatchParams, Refine, match_meshes};
use cqhb_mesh::corr::pairs_from_lists;
use cqhb_render::layout::{Grid, Panel};
use cqhb_render::plot::{PlotParams, Series, render_plot};
use serde_json::json;

use super::common::{Runs, tosca};
use super::params::{FIG7_K_FINAL, FIG7_POINTS, K};
use super::{Check, Figure, Options};
use cqhb_apps::pipeline::subsample;

/// (label, method, refine, descriptor commutativity)
const METHODS: [(&str, MatchMethod, Refine, f64); 6] = [
    (
        "coupled, eq. 19 (paper)",
        MatchMethod::Coupled,
        Refine::None,
        0.0,
    ),
    (
        "Laplacian, eq. 18 (2012)",
        MatchMethod::Laplacian,
        Refine::None,
        0.0,
    ),
    (
        "Laplacian, eq. 18 + dcomm",
        MatchMethod::Laplacian,
        Refine::None,
        1.0,
    ),
    (
        "coupled, eq. 18 + dcomm",
        MatchMethod::CoupledFull,
        Refine::None,
        1.0,
    ),
    (
        "Laplacian + dcomm + ZoomOut",
        MatchMethod::Laplacian,
        Refine::ZoomOut,
        1.0,
    ),
    (
        "anchored (cqhb match default)",
        MatchMethod::Anchored,
        Refine::None,
        1.0,
    ),
];

pub fn run(data: &Path, o: &Options) -> Result<Figure> {
    let dir = "tosca-noniso";
    let pairs: Vec<(&str, &str)> = if o.quick {
        vec![("8_man_01", "8_gorilla_01")]
    } else {
        vec![
            ("8_man_01", "8_gorilla_01"),
            ("8_man_02", "8_gorilla_02"),
            ("8_man_03", "8_gorilla_03"),
            ("8_man_04", "8_gorilla_01"),
        ]
    };
    let t = thresholds(0.25, 51);
    let mut curves = vec![vec![0.0; t.len()]; METHODS.len()];
    let mut means = vec![Vec::new(); METHODS.len()];
    let mut runs = Runs::default();
    for (man, gorilla) in &pairs {
        // the anchored matcher's final map needs more eigenpairs than the
        // others' ZoomOut; they get the first FIG7_K_FINAL
        let anchored_k = MatchParams::default().anchored.zoomout.k_final;
        let (shapes, lists) = tosca(data, dir, &[man, gorilla], FIG7_K_FINAL.max(anchored_k))?;
        let truth = pairs_from_lists(&lists[0], &lists[1])?;
        let (m, g) = (&shapes[0], &shapes[1]);
        let given = subsample(&truth, &m.mesh, FIG7_POINTS);
        let geo = HeatGeodesics::new(&m.mesh, &m.basis.laplacian, &HeatParams::default())?;
        let area = m.basis.laplacian.mass.total();
        for (i, (_, method, refine, dcomm)) in METHODS.iter().enumerate() {
            let params = MatchParams {
                method: *method,
                refine: *refine,
                k: K,
                fmap: FmapParams {
                    descriptor_commutativity: *dcomm,
                    ..FmapParams::default()
                },
                zoomout: ZoomOutParams {
                    k_final: FIG7_K_FINAL,
                    ..ZoomOutParams::default()
                },
                ..MatchParams::default()
            };
            let r = if *method == MatchMethod::Anchored {
                match_meshes([&m.mesh, &g.mesh], &m.basis, &g.basis, &given, &params)?
            } else {
                let (b1, b2) = (
                    m.basis.truncated(FIG7_K_FINAL),
                    g.basis.truncated(FIG7_K_FINAL),
                );
                match_meshes([&m.mesh, &g.mesh], &b1, &b2, &given, &params)?
            };
            if let Some(c) = &r.coupled {
                runs.record(c);
            }
            let e = geodesic_errors(&geo, area, &r.p2p_21, &truth)?;
            for (c, f) in curves[i].iter_mut().zip(cumulative_curve(&e, &t)) {
                *c += f / pairs.len() as f64;
            }
            means[i].push(mean(&e));
        }
    }
    let series: Vec<Series> = METHODS
        .iter()
        .zip(&curves)
        .map(|((label, ..), c)| {
            Series::new(*label, t.iter().zip(c).map(|(x, y)| [*x, *y]).collect())
        })
        .collect();
    let size = if o.quick { (480, 360) } else { (760, 560) };
    let plot = render_plot(
        &series,
        &PlotParams {
            width: size.0,
            height: size.1,
            title: Some(format!(
                "human ↔ gorilla, {} pair(s), {FIG7_POINTS} points, k = {K}",
                pairs.len()
            )),
            x_label: "geodesic error / sqrt(area)".into(),
            y_label: "fraction of the 900 points".into(),
            x_range: Some((0.0, 0.25)),
            y_range: Some((0.0, 1.0)),
            ..PlotParams::default()
        },
    )?;
    let png = o.out.join("fig7.png");
    Grid::new(1, size.0, size.1)
        .compose(&[Panel::new(plot, String::new())])?
        .save_png(&png)?;
    let avg = |v: &Vec<f64>| v.iter().sum::<f64>() / v.len() as f64;
    let numbers: serde_json::Map<String, serde_json::Value> = METHODS
        .iter()
        .zip(&means)
        .map(|((label, ..), m)| {
            (
                label.to_string(),
                json!({"mean_geodesic_error": avg(m), "per_pair": m}),
            )
        })
        .collect();
    let (paper, old, modern, full, anchored) = (
        avg(&means[0]),
        avg(&means[1]),
        avg(&means[2]),
        avg(&means[3]),
        avg(&means[5]),
    );
    Ok(Figure {
        number: 7,
        title: "Human ↔ gorilla correspondence: coupled vs Laplacian bases, with error curves"
            .into(),
        png,
        parameters: json!({"pairs": pairs, "points": FIG7_POINTS, "k": K, "zoomout_k_final": FIG7_K_FINAL, "descriptors": "landmark heat kernels at 3 scales (anchored: WKS + landmark WKS)", "anchored_k_final": MatchParams::default().anchored.zoomout.k_final}),
        numbers: serde_json::Value::Object(numbers),
        paper: "visual (MSER regions, k = 20): coupled better than Laplacian".into(),
        criterion: "the paper's claim is that coupled bases give better correspondence than Laplacian bases: mean geodesic error (÷ √area, over the 900 ground-truth points) lower in coupled bases, for the paper's pair of methods (eq. 19 coupled vs eq. 18 Laplacian) and for the same solver in both bases (eq. 18 + descriptor commutativity); holds when both pass, partly when one does".into(),
        checks: vec![
            Check::new(paper < old, format!("eq. 19 in coupled bases better than eq. 18 in Laplacian bases: {paper:.3} vs {old:.3}")),
            Check::new(full < modern, format!("eq. 18 + dcomm in coupled bases better than in Laplacian bases: {full:.3} vs {modern:.3}")),
        ],
        claim: format!(
            "mean error {paper:.3} coupled (eq. 19) vs {old:.3} Laplacian (eq. 18); with descriptor commutativity {full:.3} coupled vs {modern:.3} Laplacian; with ZoomOut {:.3}; cqhb match's default, the anchored matcher (no coupled bases; docs/MATCHING.md), {anchored:.3}.",
            avg(&means[4])
        ),
        optimizations: runs,
    })
}
