//! `cqhb eval`: geodesic error of a point-to-point map against ground truth.

use anyhow::Result;
use cqhb_apps::eval::{cumulative_curve, geodesic_errors, mean, thresholds};
use cqhb_apps::geodesic::{HeatGeodesics, HeatParams};
use cqhb_mesh::TriMesh;
use serde_json::{Value, json};

use crate::args::EvalArgs;
use crate::cmd_couple::{index_base, read_named, read_pairs_spec};

/// Largest threshold of the cumulative curve (fraction of √area).
const CURVE_MAX: f64 = 0.25;
/// Points of the cumulative curve.
const CURVE_POINTS: usize = 51;

/// Evaluates `p2p_21` against `truth` (`[vertex of 1, vertex of 2]`) on
/// `mesh_1`: mean error, curve and the number of points, as JSON. Points
/// matched onto another connected component than their true image have
/// an infinite error: they are counted as `unreachable_points`, the mean
/// is then `null` (infinite) and `mean_geodesic_error_reachable` is the
/// mean over the others.
pub fn evaluate(mesh_1: &TriMesh, p2p_21: &[usize], truth: &[[u32; 2]]) -> Result<Value> {
    let (lap, _) = cqhb_laplacian::assemble(mesh_1, &cqhb_laplacian::Params::default())?;
    let geo = HeatGeodesics::new(mesh_1, &lap, &HeatParams::default())?;
    let area = lap.mass.total();
    let errors = geodesic_errors(&geo, area, p2p_21, truth)?;
    let reachable: Vec<f64> = errors.iter().copied().filter(|e| e.is_finite()).collect();
    let unreachable = errors.len() - reachable.len();
    let t = thresholds(CURVE_MAX, CURVE_POINTS);
    Ok(json!({
        "points": errors.len(),
        "mean_geodesic_error": (unreachable == 0).then(|| mean(&errors)),
        "unreachable_points": unreachable,
        "mean_geodesic_error_reachable": mean(&reachable),
        "normalization": "geodesic distance on mesh 1 (heat method) / sqrt(area of mesh 1); infinite between connected components",
        "curve": { "thresholds": t, "fraction": cumulative_curve(&errors, &t) },
    }))
}

/// The warning line for an [`evaluate`] report with unreachable points on
/// `mesh_1` (named), or `None`.
pub fn unreachable_warning(report: &Value, mesh_1: &str) -> Option<String> {
    let n = report["unreachable_points"].as_u64().filter(|&n| n > 0)?;
    Some(format!(
        "warning: {n} of {} points are matched onto another connected component of {mesh_1} than their true image (infinite geodesic error)",
        report["points"]
    ))
}

pub fn run(args: EvalArgs) -> Result<()> {
    let m1 = read_named(&args.mesh_1, args.format)?;
    let m2 = read_named(&args.mesh_2, args.format)?;
    let p2p: Vec<usize> = cqhb_mesh::corr::read_dense_map(
        &args.p2p,
        index_base(args.p2p_one_based),
        m2.1.n_vertices(),
        m1.1.n_vertices(),
    )?
    .into_iter()
    .map(|v| v as usize)
    .collect();
    let truth = read_pairs_spec(&args.truth, index_base(args.truth_one_based), [&m1, &m2])?;
    let report = evaluate(&m1.1, &p2p, &truth)?;
    let unreachable = report["unreachable_points"].as_u64().unwrap_or(0);
    if let Some(w) = unreachable_warning(&report, &m1.0) {
        eprintln!("{w}");
        outln!(
            "mean geodesic error inf (× √area of {}) over {} points; {:.4} over the {} on the right component",
            m1.0,
            truth.len(),
            report["mean_geodesic_error_reachable"]
                .as_f64()
                .unwrap_or(f64::NAN),
            truth.len() as u64 - unreachable
        );
    } else {
        outln!(
            "mean geodesic error {:.4} (× √area of {}) over {} points",
            report["mean_geodesic_error"].as_f64().unwrap_or(f64::NAN),
            m1.0,
            truth.len()
        );
    }
    if let Some(path) = &args.json {
        let mut bytes = serde_json::to_vec_pretty(&report)?;
        bytes.push(b'\n');
        cqhb_mesh::io::write_atomic(path, &bytes)?;
    }
    Ok(())
}
