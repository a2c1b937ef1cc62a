//! Armijo / weak Wolfe line search along a retraction curve $t \mapsto R_x(td)$.

use faer::Mat;

use super::LineSearchParams;
use crate::Cost;
use crate::manifold::{ManifoldError, Retraction, StiefelProduct};

/// An accepted trial point.
pub(crate) struct Trial {
    /// Step length $t$.
    pub t: f64,
    /// $R_x(td)$.
    pub x: Vec<Mat<f64>>,
    /// $f(R_x(td))$.
    pub f: f64,
    /// Riemannian gradient at the trial point.
    pub grad: Vec<Mat<f64>>,
}

/// Outcome of a line search.
pub(crate) struct Outcome {
    /// The accepted point, if any.
    pub accepted: Option<Trial>,
    /// Cost evaluations used.
    pub evaluations: usize,
}

/// The context of one line search.
pub(crate) struct Search<'a, C: Cost + ?Sized> {
    pub cost: &'a C,
    pub manifold: &'a StiefelProduct,
    pub retraction: Retraction,
    pub params: &'a LineSearchParams,
    /// Use the curvature condition.
    pub wolfe: Option<f64>,
}

impl<C: Cost + ?Sized> Search<'_, C> {
    /// Searches along `d` (tangent at `x`, with `slope` $=\langle\operatorname{grad}
    /// f(x), d\rangle < 0$) from the trial step `t0`.
    ///
    /// A trial is *admissible* when it is finite and satisfies the Armijo
    /// condition, or — when the required decrease $c_1 t |\text{slope}|$ is
    /// below the floating-point resolution $4\epsilon|f(x)|$ of the objective
    /// — when it merely does not increase $f$. Either way an admissible trial
    /// never increases $f$. With the curvature test on, an admissible trial
    /// that also satisfies it is accepted at once; otherwise the bracket
    /// $[lo, hi]$ is expanded (doubling) or bisected, and when the budget
    /// runs out the admissible trial with the lowest $f$ is accepted.
    pub(crate) fn run(
        &self,
        x: &[Mat<f64>],
        f: f64,
        d: &[Mat<f64>],
        slope: f64,
        t0: f64,
        egrad: &mut [Mat<f64>],
    ) -> Result<Outcome, ManifoldError> {
        let c1 = self.params.armijo;
        let resolution = 4.0 * f64::EPSILON * f.abs();
        let mut lo = 0.0_f64;
        let mut hi = f64::INFINITY;
        let mut t = t0;
        let mut best: Option<Trial> = None;
        let mut evaluations = 0;
        while evaluations < self.params.max_evaluations {
            let xt = self.manifold.retract(x, d, t, self.retraction)?;
            let ft = self.cost.value_and_gradient(&xt, egrad);
            evaluations += 1;
            let required = c1 * t * slope;
            let armijo = ft <= f + required || (-required <= resolution && ft <= f);
            let finite =
                ft.is_finite() && egrad.iter().all(|g| crate::linalg::all_finite(g.as_ref()));
            if !(finite && armijo) {
                hi = t;
                t = if lo == 0.0 {
                    self.params.backtrack * t
                } else {
                    0.5 * (lo + hi)
                };
                continue;
            }
            let gt = self.manifold.project(&xt, egrad);
            let trial = Trial {
                t,
                x: xt,
                f: ft,
                grad: gt,
            };
            let Some(c2) = self.wolfe else {
                return Ok(Outcome {
                    accepted: Some(trial),
                    evaluations,
                });
            };
            let dt = self.manifold.transport(&trial.x, d);
            let slope_t = self.manifold.inner(&trial.grad, &dt);
            if slope_t >= c2 * slope {
                return Ok(Outcome {
                    accepted: Some(trial),
                    evaluations,
                });
            }
            lo = t;
            t = if hi.is_finite() {
                0.5 * (lo + hi)
            } else {
                2.0 * t
            };
            if best.as_ref().is_none_or(|b| trial.f <= b.f) {
                best = Some(trial);
            }
        }
        Ok(Outcome {
            accepted: best,
            evaluations,
        })
    }
}
