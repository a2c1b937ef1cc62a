//! Shape-DNA (Reuter, Wolter, Peinecke, *Laplace–Beltrami spectra as
//! "Shape-DNA" of surfaces and solids*, CAD 2006): a shape's signature is
//! the beginning of its Laplace–Beltrami spectrum, compared by Euclidean
//! distance. It needs no correspondences — the baseline that similarity
//! from joint diagonalization (the paper's Fig. 9) should beat.
//!
//! Convention: the eigenvalues $0 = \lambda_1 \le \lambda_2 \le \dots$ of
//! $W\phi = \lambda D\phi$ (units 1/length²) are multiplied by the total
//! area $A = \mathbf 1^\top D\mathbf 1$, which is the spectrum of the mesh
//! scaled to unit area ($\lambda$ scales as $s^{-2}$, $A$ as $s^2$), so the
//! signature is scale invariant. The first eigenvalue (zero on a connected
//! mesh) carries no shape information and is dropped: the signature of
//! length $m$ is $(A\lambda_2, \dots, A\lambda_{m+1})$.

use faer::Mat;

use crate::error::AppsError;

/// The Shape-DNA signature of length `count`: eigenvalues 2 … `count + 1`
/// (1-based; the zero eigenvalue dropped) of `eigenvalues` (ascending),
/// times the total `area`.
///
/// # Errors
/// [`AppsError::InvalidParameter`] when fewer than `count + 1` eigenvalues
/// are given, `count` is 0, the area is not positive and finite, or an
/// eigenvalue is not finite.
pub fn shape_dna(eigenvalues: &[f64], area: f64, count: usize) -> Result<Vec<f64>, AppsError> {
    if count == 0 || eigenvalues.len() < count + 1 {
        return Err(AppsError::InvalidParameter {
            name: "count",
            reason: format!(
                "Shape-DNA of {count} eigenvalues needs {} (the first, zero, is dropped); {} given",
                count + 1,
                eigenvalues.len()
            ),
        });
    }
    if !(area.is_finite() && area > 0.0) {
        return Err(AppsError::InvalidParameter {
            name: "area",
            reason: format!("{area}: the total area must be positive and finite"),
        });
    }
    let values = &eigenvalues[1..=count];
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Err(AppsError::InvalidParameter {
            name: "eigenvalues",
            reason: format!("eigenvalue {} is {}", i + 1, values[i]),
        });
    }
    Ok(values.iter().map(|v| v * area).collect())
}

/// The symmetric $N\times N$ matrix of Euclidean distances between the
/// signatures (zero diagonal).
///
/// # Errors
/// [`AppsError::InvalidParameter`] when the signatures differ in length.
pub fn shape_dna_distances(signatures: &[Vec<f64>]) -> Result<Mat<f64>, AppsError> {
    let n = signatures.len();
    if let Some(s) = signatures
        .iter()
        .position(|s| s.len() != signatures[0].len())
    {
        return Err(AppsError::InvalidParameter {
            name: "signatures",
            reason: format!(
                "signature {s} has {} values, signature 0 has {}",
                signatures[s].len(),
                signatures[0].len()
            ),
        });
    }
    let mut d = Mat::zeros(n, n);
    for i in 0..n {
        for j in i + 1..n {
            let e = signatures[i]
                .iter()
                .zip(&signatures[j])
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt();
            d[(i, j)] = e;
            d[(j, i)] = e;
        }
    }
    Ok(d)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// The zero eigenvalue is dropped and the rest scaled by the area.
    #[test]
    fn drops_the_zero_eigenvalue_and_scales_by_area() {
        let dna = shape_dna(&[0.0, 1.0, 2.5, 4.0], 2.0, 2).unwrap();
        assert_eq!(dna, vec![2.0, 5.0]);
    }

    /// A mesh scaled by s has eigenvalues / s² and area · s²: same signature.
    #[test]
    fn scale_invariant() {
        let (values, area, s) = ([0.0, 3.0, 7.0], 0.5, 3.0);
        let scaled: Vec<f64> = values.iter().map(|v| v / (s * s)).collect();
        let a = shape_dna(&values, area, 2).unwrap();
        let b = shape_dna(&scaled, area * s * s, 2).unwrap();
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() <= 1e-12 * x.abs());
        }
    }

    #[test]
    fn rejects_short_spectra_and_bad_areas() {
        assert!(shape_dna(&[0.0, 1.0], 1.0, 2).is_err());
        assert!(shape_dna(&[0.0, 1.0, 2.0], 0.0, 2).is_err());
        assert!(shape_dna(&[0.0, 1.0, f64::NAN], 1.0, 2).is_err());
        assert!(shape_dna(&[0.0, 1.0], 1.0, 0).is_err());
    }

    /// Distances of (0, 0), (3, 4), (0, 1) by hand: 5, 1, √18.
    #[test]
    fn euclidean_distances() {
        let d = shape_dna_distances(&[vec![0.0, 0.0], vec![3.0, 4.0], vec![0.0, 1.0]]).unwrap();
        assert_eq!(d[(0, 1)], 5.0);
        assert_eq!(d[(1, 0)], 5.0);
        assert_eq!(d[(0, 2)], 1.0);
        assert!((d[(1, 2)] - 18f64.sqrt()).abs() < 1e-15);
        assert_eq!(d[(2, 2)], 0.0);
        assert!(shape_dna_distances(&[vec![0.0], vec![0.0, 1.0]]).is_err());
    }
}
