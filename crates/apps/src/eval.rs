//! Evaluation of point-to-point maps against ground truth: geodesic errors
//! normalized by $\sqrt{\text{area}}$ of the shape the map lands on (Kim,
//! Lipman, Funkhouser 2011's protocol) and cumulative error curves.
//!
//! Distances come from the heat method ([`HeatGeodesics`]) with one source
//! per ground-truth point, in batches: never an $n\times n$ matrix.

use crate::error::AppsError;
use crate::geodesic::HeatGeodesics;

/// Sources per batch of geodesic solves.
const BATCH: usize = 64;

/// For each ground-truth pair `[t, x]` (vertex `t` of shape 1 is the true
/// image of vertex `x` of shape 2), the error
/// $d_1(\text{p2p}_{21}(x), t) / \sqrt{A_1}$, with $d_1$ the geodesic
/// distance on shape 1 (`geo_1`) and $A_1$ its total area (`area_1`).
/// A point matched onto another connected component than its true image
/// has error `f64::INFINITY` (no path joins them); [`mean`] of such errors
/// is infinite, [`cumulative_curve`] counts them above every threshold.
///
/// # Errors
/// [`AppsError::VertexOutOfRange`] for a pair past the end of either shape
/// or a map entry past the end of shape 1.
pub fn geodesic_errors(
    geo_1: &HeatGeodesics,
    area_1: f64,
    p2p_21: &[usize],
    truth: &[[u32; 2]],
) -> Result<Vec<f64>, AppsError> {
    let n1 = geo_1.mass().len();
    for (r, p) in truth.iter().enumerate() {
        let (t, x) = (p[0] as usize, p[1] as usize);
        let bad = if t >= n1 {
            Some((0, t, n1))
        } else if x >= p2p_21.len() {
            Some((1, x, p2p_21.len()))
        } else if p2p_21[x] >= n1 {
            Some((0, p2p_21[x], n1))
        } else {
            None
        };
        if let Some((shape, vertex, n_vertices)) = bad {
            return Err(AppsError::VertexOutOfRange {
                coupling: 0,
                pair: r,
                shape,
                vertex,
                n_vertices,
            });
        }
    }
    if !(area_1 > 0.0 && area_1.is_finite()) {
        return Err(AppsError::InvalidParameter {
            name: "area_1",
            reason: format!("{area_1} must be finite and positive"),
        });
    }
    let scale = 1.0 / area_1.sqrt();
    let mut out = Vec::with_capacity(truth.len());
    for chunk in truth.chunks(BATCH) {
        let sources: Vec<usize> = chunk.iter().map(|p| p[0] as usize).collect();
        let d = geo_1.distances(&sources)?;
        for (j, p) in chunk.iter().enumerate() {
            out.push(d[(p2p_21[p[1] as usize], j)] * scale);
        }
    }
    Ok(out)
}

/// The fraction of `errors` at or below each threshold (the cumulative
/// curves of the functional-maps literature, thresholds typically 0 to 0.25).
pub fn cumulative_curve(errors: &[f64], thresholds: &[f64]) -> Vec<f64> {
    let mut sorted = errors.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len().max(1) as f64;
    thresholds
        .iter()
        .map(|t| sorted.partition_point(|e| e <= t) as f64 / n)
        .collect()
}

/// `count` thresholds evenly spaced in $[0, \text{max}]$.
pub fn thresholds(max: f64, count: usize) -> Vec<f64> {
    match count {
        0 => Vec::new(),
        1 => vec![max],
        _ => (0..count)
            .map(|i| max * i as f64 / (count - 1) as f64)
            .collect(),
    }
}

/// The mean of `errors` (0 for none).
pub fn mean(errors: &[f64]) -> f64 {
    if errors.is_empty() {
        0.0
    } else {
        errors.iter().sum::<f64>() / errors.len() as f64
    }
}
