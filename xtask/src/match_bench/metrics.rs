//! The leaderboard's measures of a set of geodesic errors (fractions of
//! √area of MESH_1).

use serde::Serialize;

/// Errors above this are gross (a point matched to the wrong part).
pub const GROSS: f64 = 0.25;
/// Thresholds of the cumulative curve: 0 to [`GROSS`] in 51 steps.
pub const CURVE_POINTS: usize = 51;

#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub rows: usize,
    pub mean: f64,
    pub median: f64,
    /// Fraction of rows with error > [`GROSS`].
    pub gross: f64,
    /// Area under the cumulative curve on [0, GROSS], divided by GROSS
    /// (1 = every error 0).
    pub auc: f64,
}

pub fn summarize(errors: &[f64]) -> Summary {
    let mut sorted = errors.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    let mean = if n == 0 {
        0.0
    } else {
        sorted.iter().sum::<f64>() / n as f64
    };
    let median = match n {
        0 => 0.0,
        _ if n % 2 == 1 => sorted[n / 2],
        _ => 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]),
    };
    let gross = sorted.iter().filter(|e| **e > GROSS).count() as f64 / n.max(1) as f64;
    let curve = curve(&sorted);
    // trapezoid over the evenly spaced thresholds, normalized to [0, 1]
    let auc =
        curve.windows(2).map(|w| 0.5 * (w[0] + w[1])).sum::<f64>() / (CURVE_POINTS - 1) as f64;
    Summary {
        rows: n,
        mean,
        median,
        gross,
        auc,
    }
}

/// The cumulative curve of `sorted` (ascending) at [`thresholds`].
pub fn curve(sorted: &[f64]) -> Vec<f64> {
    thresholds()
        .iter()
        .map(|t| sorted.partition_point(|e| e <= t) as f64 / sorted.len().max(1) as f64)
        .collect()
}

pub fn thresholds() -> Vec<f64> {
    (0..CURVE_POINTS)
        .map(|i| GROSS * i as f64 / (CURVE_POINTS - 1) as f64)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn perfect_and_uniform() {
        let s = summarize(&[0.0; 10]);
        assert_eq!((s.mean, s.median, s.gross), (0.0, 0.0, 0.0));
        assert!((s.auc - 1.0).abs() < 1e-12);
        // errors uniform on [0, 0.5]: half gross, AUC = mean of t/0.5 over [0, 0.25]/0.25 = 0.25
        let e: Vec<f64> = (0..100_000).map(|i| 0.5 * (i as f64 + 0.5) / 1e5).collect();
        let s = summarize(&e);
        assert!((s.gross - 0.5).abs() < 1e-4);
        assert!((s.auc - 0.25).abs() < 1e-3, "{}", s.auc);
        assert!((s.median - 0.25).abs() < 1e-4);
    }
}
