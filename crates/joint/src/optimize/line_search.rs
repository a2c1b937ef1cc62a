//! Armijo / weak Wolfe line search along a retraction curve $t \mapsto R_x(td)$.

use faer::Mat;

use super::LineSearchParams;
use crate::Cost;
use crate::kernels::flat::{self, Layout, Scratch};
use crate::manifold::{ManifoldError, Retraction, StiefelProduct};

/// A point with its objective and (flat) Riemannian gradient.
#[derive(Debug)]
pub(crate) struct Point {
    pub x: Vec<Mat<f64>>,
    pub f: f64,
    pub grad: Vec<f64>,
}

impl Point {
    pub(crate) fn new(layout: &Layout) -> Self {
        Self {
            x: layout.zero_mats(),
            f: f64::INFINITY,
            grad: layout.zeros(),
        }
    }
}

/// The buffers of a line search, allocated once per run.
#[derive(Debug)]
pub(crate) struct Work {
    /// The last accepted trial (after [`Search::run`] returns a step).
    pub trial: Point,
    /// The best admissible trial so far.
    best: Point,
    /// Euclidean gradient of the cost.
    pub egrad: Vec<Mat<f64>>,
    pub scratch: Scratch,
}

impl Work {
    pub(crate) fn new(layout: &Layout) -> Self {
        Self {
            trial: Point::new(layout),
            best: Point::new(layout),
            egrad: layout.zero_mats(),
            scratch: Scratch::new(layout),
        }
    }
}

/// Outcome of a line search.
pub(crate) struct Outcome {
    /// The accepted step length, if any (the point is [`Work::trial`]).
    pub accepted: Option<f64>,
    /// Cost evaluations used.
    pub evaluations: usize,
}

/// The context of one line search.
pub(crate) struct Search<'a, C: Cost + ?Sized> {
    pub cost: &'a C,
    pub manifold: &'a StiefelProduct,
    pub layout: &'a Layout,
    pub retraction: Retraction,
    pub params: &'a LineSearchParams,
    /// Use the curvature condition.
    pub wolfe: Option<f64>,
}

impl<C: Cost + ?Sized> Search<'_, C> {
    /// Evaluates `work.trial` at $R_x(td)$: value and Riemannian gradient.
    /// Returns whether both are finite.
    pub(crate) fn evaluate(
        &self,
        x: &[Mat<f64>],
        d: &[f64],
        t: f64,
        work: &mut Work,
    ) -> Result<bool, ManifoldError> {
        let Work {
            trial,
            egrad,
            scratch,
            ..
        } = work;
        flat::retract(
            self.layout,
            self.manifold,
            x,
            d,
            t,
            self.retraction,
            &mut trial.x,
            scratch,
        )?;
        trial.f = self.cost.value_and_gradient(&trial.x, egrad);
        self.layout.gather(egrad, &mut trial.grad);
        if !(trial.f.is_finite() && flat::all_finite(&trial.grad)) {
            return Ok(false);
        }
        flat::project(self.layout, &trial.x, &mut trial.grad, scratch);
        Ok(true)
    }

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
    ///
    /// The curvature test uses $\langle\operatorname{grad} f(R_x(td)),
    /// \Pi(d)\rangle = \langle\operatorname{grad} f(R_x(td)), d\rangle$
    /// (the projection onto the new tangent space is self-adjoint and the
    /// gradient tangent), so the first trial costs one evaluation and no
    /// transport.
    pub(crate) fn run(
        &self,
        x: &[Mat<f64>],
        f: f64,
        d: &[f64],
        slope: f64,
        t0: f64,
        work: &mut Work,
    ) -> Result<Outcome, ManifoldError> {
        let c1 = self.params.armijo;
        let resolution = 4.0 * f64::EPSILON * f.abs();
        let mut lo = 0.0_f64;
        let mut hi = f64::INFINITY;
        let mut t = t0;
        let mut best: Option<f64> = None;
        let mut evaluations = 0;
        while evaluations < self.params.max_evaluations {
            let finite = self.evaluate(x, d, t, work)?;
            evaluations += 1;
            let ft = work.trial.f;
            let required = c1 * t * slope;
            let armijo = ft <= f + required || (-required <= resolution && ft <= f);
            if !(finite && armijo) {
                hi = t;
                t = if lo == 0.0 {
                    self.params.backtrack * t
                } else {
                    0.5 * (lo + hi)
                };
                continue;
            }
            let Some(c2) = self.wolfe else {
                return Ok(Outcome {
                    accepted: Some(t),
                    evaluations,
                });
            };
            let slope_t = flat::dot(&work.trial.grad, d);
            if slope_t >= c2 * slope {
                return Ok(Outcome {
                    accepted: Some(t),
                    evaluations,
                });
            }
            if best.is_none() || ft <= work.best.f {
                std::mem::swap(&mut work.trial, &mut work.best);
                best = Some(t);
            }
            lo = t;
            t = if hi.is_finite() {
                0.5 * (lo + hi)
            } else {
                2.0 * t
            };
        }
        if best.is_some() {
            std::mem::swap(&mut work.trial, &mut work.best);
        }
        Ok(Outcome {
            accepted: best,
            evaluations,
        })
    }
}
