//! Band-wise computation (paper §3): many coupled functions from small problems.
//!
//! The first $k$ eigenvectors are split into $k/k''$ non-overlapping bands of
//! $k''$ consecutive eigenvectors; band $b$ ($0$-based) couples
//! $\phi_{bk''+1}, \dots, \phi_{(b+1)k''}$ of every shape with the matching
//! eigenvalues, as a square problem ($k' = k = k''$ within the band). The
//! $A_s$ of the bands are assembled block-diagonally into one
//! $k'_s\times k$ matrix (zero rows beyond $k$), still with
//! $A_s^\top A_s = I_k$. The paper asks for $k'' > l$ — coupling rows give
//! $lk''$ equations per band — and for $k$ a multiple of $k''$.

use faer::Mat;

use crate::coupled::{CoupleInfo, CoupleParams, Coupling, ShapeSpectrum, couple};
use crate::error::JointError;

/// Solves the coupled problem band by band; `params.k` is the total $k$,
/// which must be a multiple of `band_size` $k''$. Frequency weights are
/// sliced per band. Returns one $k'_s\times k$ matrix per shape and one
/// [`CoupleInfo`] per band.
///
/// # Errors
///
/// [`JointError::InvalidParams`] when `band_size` is $0$ or does not divide
/// $k$; the first failing band's error otherwise (a non-converged band
/// reports its own best point, not the assembled one).
pub fn couple_bands(
    shapes: &[ShapeSpectrum],
    couplings: &[Coupling],
    band_size: usize,
    params: &CoupleParams,
) -> Result<(Vec<Mat<f64>>, Vec<CoupleInfo>), JointError> {
    let k = params.k;
    if band_size == 0 || !k.is_multiple_of(band_size) {
        return Err(JointError::InvalidParams(
            "band_size must be positive and divide k",
        ));
    }
    crate::coupled::CoupledProblem::with_params(shapes, couplings, params)?;
    let mut x: Vec<Mat<f64>> = shapes.iter().map(|s| Mat::zeros(s.k_prime(), k)).collect();
    let mut infos = Vec::with_capacity(k / band_size);
    let mut band_params = *params;
    band_params.k = band_size;
    for band in 0..k / band_size {
        let lo = band * band_size;
        let band_shapes: Vec<ShapeSpectrum> = shapes
            .iter()
            .map(|s| ShapeSpectrum::new(s.evals[lo..lo + band_size].to_vec()))
            .collect();
        let band_couplings: Vec<Coupling> = couplings
            .iter()
            .map(|c| Coupling {
                source: c.source,
                target: c.target,
                rows_source: c.rows_source.subcols(lo, band_size).to_owned(),
                rows_target: c.rows_target.subcols(lo, band_size).to_owned(),
                weights: c.weights.as_ref().map(|w| w[lo..lo + band_size].to_vec()),
            })
            .collect();
        let (xb, info) = couple(&band_shapes, &band_couplings, &band_params)?;
        for (a, ab) in x.iter_mut().zip(&xb) {
            a.as_mut()
                .submatrix_mut(lo, lo, band_size, band_size)
                .copy_from(ab.as_ref());
        }
        infos.push(info);
    }
    Ok((x, infos))
}
