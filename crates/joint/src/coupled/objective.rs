//! The coupled objective, eqs. 10/11 normalized: its value term by term
//! and its Euclidean gradient.
//!
//! $$f(A_1, \dots, A_N) = \sum_s p\big(A_s^\top\tilde\Lambda_s A_s\big)
//! + \mu\sum_{e = (s,t)} \big\lVert (\alpha_e P\bar\Phi_s A_s - \beta_e Q\bar\Phi_t A_t) V_e\big\rVert_F^2,$$
//!
//! the penalty $p$ of eq. 9 or 11 (`penalty.rs`) per shape and the coupling
//! term of eq. 10 (`coupling_term.rs`) per coupling; the gradient is the sum
//! of theirs (METHOD.md §3), each written into the factors of its shapes.

use faer::Mat;

use super::coupling_term::coupling;
use super::penalty::penalty;
use super::problem::{CoupledProblem, two_mut};

/// The weighted terms of the objective at a point.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectiveTerms {
    /// Per shape, the (scaled) off-diagonality penalty.
    pub penalties: Vec<f64>,
    /// Per coupling, the (scaled) coupling term including $\mu$.
    pub couplings: Vec<f64>,
}

impl ObjectiveTerms {
    /// The objective, the sum of all terms.
    pub fn total(&self) -> f64 {
        self.penalties.iter().sum::<f64>() + self.couplings.iter().sum::<f64>()
    }
}

impl CoupledProblem {
    /// The individual weighted terms at `x` (one $k'_s\times k$ matrix per shape).
    ///
    /// # Panics
    ///
    /// If `x` does not match [`CoupledProblem::manifold`].
    pub fn terms(&self, x: &[Mat<f64>]) -> ObjectiveTerms {
        assert_eq!(x.len(), self.evals.len());
        self.work.with(
            || self.new_work(),
            |w| {
                let penalties = self
                    .evals
                    .iter()
                    .zip(x)
                    .zip(&mut w.penalties)
                    .map(|((ev, a), pw)| penalty(self.penalty, ev, a.as_ref(), 1.0, None, pw))
                    .collect();
                let couplings = self
                    .edges
                    .iter()
                    .zip(&mut w.residuals)
                    .map(|(e, res)| {
                        self.mu
                            * coupling(
                                e.rows_source.as_ref(),
                                x[e.source].as_ref(),
                                e.rows_target.as_ref(),
                                x[e.target].as_ref(),
                                e.v2.as_deref(),
                                0.0,
                                None,
                                res,
                            )
                    })
                    .collect();
                ObjectiveTerms {
                    penalties,
                    couplings,
                }
            },
        )
    }

    /// The objective and its Euclidean gradient at `x`, written into `grad`
    /// (overwritten): [`Cost::value_and_gradient`](crate::Cost::value_and_gradient).
    ///
    /// # Panics
    ///
    /// If `x` or `grad` does not match [`CoupledProblem::manifold`].
    pub(super) fn objective_and_gradient(&self, x: &[Mat<f64>], grad: &mut [Mat<f64>]) -> f64 {
        assert_eq!(x.len(), self.evals.len());
        assert_eq!(grad.len(), self.evals.len());
        self.work.with(
            || self.new_work(),
            |w| {
                let mut value = 0.0;
                for (((ev, a), g), pw) in self
                    .evals
                    .iter()
                    .zip(x)
                    .zip(grad.iter_mut())
                    .zip(&mut w.penalties)
                {
                    g.as_mut().fill(0.0);
                    value += penalty(self.penalty, ev, a.as_ref(), 1.0, Some(g), pw);
                }
                for (e, res) in self.edges.iter().zip(&mut w.residuals) {
                    // Two distinct indices (validated), so split the slice.
                    let (gs, gt) = two_mut(grad, e.source, e.target);
                    value += self.mu
                        * coupling(
                            e.rows_source.as_ref(),
                            x[e.source].as_ref(),
                            e.rows_target.as_ref(),
                            x[e.target].as_ref(),
                            e.v2.as_deref(),
                            self.mu,
                            Some((gs, gt)),
                            res,
                        );
                }
                value
            },
        )
    }
}
