//! Products $\mathrm{St}(n_1, p_1) \times \dots \times \mathrm{St}(n_N, p_N)$.
//!
//! A point is a slice of matrices, one per factor; tangent vectors likewise.
//! Every operation acts factor-wise; the metric is the sum of the factor
//! metrics, $\langle\xi,\eta\rangle = \sum_s \operatorname{tr}(\xi_s^\top\eta_s)$.

use faer::Mat;

use super::{ManifoldError, Retraction, Stiefel};

/// A product of Stiefel manifolds.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StiefelProduct {
    factors: Vec<Stiefel>,
}

impl StiefelProduct {
    /// The product of `factors` (at least one).
    pub fn new(factors: Vec<Stiefel>) -> Self {
        Self { factors }
    }

    /// The factors.
    pub fn factors(&self) -> &[Stiefel] {
        &self.factors
    }

    /// Number of factors $N$.
    pub fn len(&self) -> usize {
        self.factors.len()
    }

    /// Whether there are no factors.
    pub fn is_empty(&self) -> bool {
        self.factors.is_empty()
    }

    /// Total manifold dimension.
    pub fn dimension(&self) -> usize {
        self.factors.iter().map(Stiefel::dimension).sum()
    }

    /// Checks that `x` has one matrix of the right shape per factor.
    ///
    /// # Errors
    ///
    /// [`ManifoldError::ShapeMismatch`] (a wrong count is reported as a
    /// mismatch of the first missing or extra factor, with 0 × 0 for a
    /// missing one).
    pub fn check_point(&self, x: &[Mat<f64>]) -> Result<(), ManifoldError> {
        for (i, f) in self.factors.iter().enumerate() {
            match x.get(i) {
                Some(m) => f.check_shape(m.as_ref())?,
                None => {
                    return Err(ManifoldError::ShapeMismatch {
                        expected_rows: f.rows(),
                        expected_cols: f.cols(),
                        rows: 0,
                        cols: 0,
                    });
                }
            }
        }
        if let Some(m) = x.get(self.factors.len()) {
            return Err(ManifoldError::ShapeMismatch {
                expected_rows: 0,
                expected_cols: 0,
                rows: m.nrows(),
                cols: m.ncols(),
            });
        }
        Ok(())
    }

    /// The largest $\lVert A_s^\top A_s - I\rVert_F$ over the factors.
    pub fn feasibility_error(&self, x: &[Mat<f64>]) -> f64 {
        self.factors
            .iter()
            .zip(x)
            .map(|(f, a)| f.feasibility_error(a.as_ref()))
            .fold(0.0, f64::max)
    }

    /// Factor-wise tangent projection $\Pi_{A_s}(G_s)$.
    pub fn project(&self, x: &[Mat<f64>], g: &[Mat<f64>]) -> Vec<Mat<f64>> {
        self.factors
            .iter()
            .zip(x.iter().zip(g))
            .map(|(f, (a, g))| f.project(a.as_ref(), g.as_ref()))
            .collect()
    }

    /// The product metric $\sum_s \operatorname{tr}(\xi_s^\top \eta_s)$.
    pub fn inner(&self, xi: &[Mat<f64>], eta: &[Mat<f64>]) -> f64 {
        xi.iter()
            .zip(eta)
            .map(|(a, b)| crate::kernels::linalg::inner(a.as_ref(), b.as_ref()))
            .sum()
    }

    /// The norm $\sqrt{\langle\xi,\xi\rangle}$.
    pub fn norm(&self, xi: &[Mat<f64>]) -> f64 {
        self.inner(xi, xi).sqrt()
    }

    /// Factor-wise vector transport by projection onto the tangent space at `x_new`.
    pub fn transport(&self, x_new: &[Mat<f64>], xi: &[Mat<f64>]) -> Vec<Mat<f64>> {
        self.project(x_new, xi)
    }

    /// Factor-wise retraction $R_{A_s}(t\xi_s)$.
    ///
    /// # Errors
    ///
    /// The first factor's [`ManifoldError`].
    pub fn retract(
        &self,
        x: &[Mat<f64>],
        xi: &[Mat<f64>],
        t: f64,
        retraction: Retraction,
    ) -> Result<Vec<Mat<f64>>, ManifoldError> {
        self.factors
            .iter()
            .zip(x.iter().zip(xi))
            .map(|(f, (a, d))| f.retract(a.as_ref(), d.as_ref(), t, retraction))
            .collect()
    }
}
