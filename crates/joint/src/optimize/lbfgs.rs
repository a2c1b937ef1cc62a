//! The iteration of [`minimize`]: Riemannian L-BFGS and gradient descent.

use std::collections::VecDeque;
use std::time::Instant;

use faer::Mat;

use super::line_search::Search;
use super::{Info, Method, OptimizeError, Params, StopReason};
use crate::Cost;
use crate::manifold::StiefelProduct;

/// A failed line search counts as a stall when the decrease predicted by the
/// linear model at the first trial step is below this many units of
/// $\epsilon|f|$ (the objective's rounding noise).
const FLOOR_ULPS: f64 = 100.0;

/// A stored curvature pair, kept in the tangent space of the current iterate.
struct Pair {
    s: Vec<Mat<f64>>,
    y: Vec<Mat<f64>>,
    rho: f64,
    /// $\langle s, y\rangle / \langle y, P y\rangle$, the scale of the initial inverse Hessian.
    gamma: f64,
}

/// Minimizes `cost` over `manifold` from `x0` (one matrix per factor).
///
/// Returns the final point and its [`Info`] when a success criterion of
/// [`Params`] is met ([`StopReason::is_success`]).
///
/// # Errors
///
/// - [`OptimizeError::InvalidParams`], [`OptimizeError::Manifold`] (shape
///   mismatch), [`OptimizeError::InfeasibleStart`],
///   [`OptimizeError::NonFiniteStart`] before any iteration;
/// - [`OptimizeError::NotConverged`] with the best point and the
///   diagnostics when the budget runs out or no step can be found.
pub fn minimize<C: Cost + ?Sized>(
    cost: &C,
    manifold: &StiefelProduct,
    x0: Vec<Mat<f64>>,
    params: &Params,
) -> Result<(Vec<Mat<f64>>, Info), OptimizeError> {
    let start = Instant::now();
    params.validate().map_err(OptimizeError::InvalidParams)?;

    manifold.check_point(&x0)?;
    for (factor, (m, a)) in manifold.factors().iter().zip(&x0).enumerate() {
        let error = m.feasibility_error(a.as_ref());
        if error.is_nan() || error > params.feasibility_tolerance {
            return Err(OptimizeError::InfeasibleStart { factor, error });
        }
    }
    if params.method == Method::TrustRegion {
        return super::trust_region::minimize(cost, manifold, x0, params, start);
    }

    let mut x = x0;
    let mut egrad: Vec<Mat<f64>> = x.iter().map(|a| Mat::zeros(a.nrows(), a.ncols())).collect();
    let mut f = cost.value_and_gradient(&x, &mut egrad);
    if !f.is_finite() || !egrad.iter().all(|g| crate::linalg::all_finite(g.as_ref())) {
        return Err(OptimizeError::NonFiniteStart { value: f });
    }
    let mut grad = manifold.project(&x, &egrad);
    let mut gnorm = manifold.norm(&grad);
    let tolerance = params
        .gradient_abs_tolerance
        .max(params.gradient_rel_tolerance * gnorm);

    let mut info = Info {
        iterations: 0,
        evaluations: 1,
        objective_trace: vec![f],
        gradient_norm_trace: vec![gnorm],
        final_objective: f,
        final_gradient_norm: gnorm,
        gradient_tolerance: tolerance,
        steepest_descent_fallbacks: 0,
        hessian_products: 0,
        rejected_steps: 0,
        feasibility_error: 0.0,
        elapsed: start.elapsed(),
        stop_reason: StopReason::MaxIterations,
    };

    let use_lbfgs = params.method == Method::Lbfgs && params.memory > 0;
    let search = Search {
        cost,
        manifold,
        retraction: params.retraction,
        params: &params.line_search,
        wolfe: if use_lbfgs {
            params.line_search.wolfe
        } else {
            None
        },
    };
    let mut memory: VecDeque<Pair> = VecDeque::with_capacity(params.memory);
    // Whether the cost offers a preconditioner (probed on a copy of the gradient).
    let preconditioned = use_lbfgs && params.precondition && {
        let mut probe = grad.clone();
        cost.precondition(&x, &mut probe)
    };
    let mut last_step: Option<f64> = None;

    let reason = loop {
        if gnorm <= tolerance {
            break StopReason::GradientTolerance;
        }
        if info.iterations >= params.max_iterations {
            break StopReason::MaxIterations;
        }
        if params.stall_iterations > 0 && info.iterations >= params.stall_iterations {
            let trace = &info.objective_trace;
            let old = trace[trace.len() - 1 - params.stall_iterations];
            if old - f <= params.stall_tolerance * f.abs() {
                break StopReason::Stalled;
            }
        }

        // Direction: L-BFGS two-loop recursion, or steepest descent.
        let mut direction = None;
        if use_lbfgs && !memory.is_empty() {
            let d = two_loop(cost, manifold, &x, &grad, &memory, preconditioned);
            let slope = manifold.inner(&grad, &d);
            let dnorm = manifold.norm(&d);
            if slope < -1e-12 * gnorm * dnorm && slope.is_finite() {
                direction = Some((d, slope, 1.0));
            } else {
                info.steepest_descent_fallbacks += 1;
                memory.clear();
            }
        }
        let mut searched_quasi_newton = direction.is_some() || preconditioned;
        let first = direction.unwrap_or_else(|| {
            if preconditioned {
                preconditioned_steepest(cost, manifold, &x, &grad)
            } else {
                steepest(&grad, gnorm, last_step, params)
            }
        });
        let (mut d, mut slope, mut t0) = first;
        // Decrease predicted by the linear model at the first trial step.
        let predicted = -slope * t0;

        let accepted = loop {
            let outcome = search.run(&x, f, &d, slope, t0, &mut egrad)?;
            info.evaluations += outcome.evaluations;
            if let Some(trial) = outcome.accepted {
                break Some(trial);
            }
            if !searched_quasi_newton {
                break None;
            }
            // The quasi-Newton direction failed: restart from steepest descent.
            searched_quasi_newton = false;
            info.steepest_descent_fallbacks += 1;
            memory.clear();
            (d, slope, t0) = steepest(&grad, gnorm, last_step, params);
        };
        let Some(trial) = accepted else {
            // At the floating-point floor of f no decrease is measurable:
            // that is a stall, not a failure.
            if predicted <= FLOOR_ULPS * f64::EPSILON * f.abs() {
                break StopReason::Stalled;
            }
            break StopReason::LineSearchFailed;
        };

        if use_lbfgs {
            // Curvature pair in the new tangent space; old pairs transported.
            let mut s = manifold.transport(&trial.x, &d);
            for m in &mut s {
                crate::linalg::scale(m, trial.t);
            }
            let mut y = manifold.transport(&trial.x, &grad);
            for (yi, gi) in y.iter_mut().zip(&trial.grad) {
                crate::linalg::scale(yi, -1.0);
                crate::linalg::axpy(yi, 1.0, gi.as_ref());
            }
            if params.transport_memory {
                for pair in &mut memory {
                    pair.s = manifold.transport(&trial.x, &pair.s);
                    pair.y = manifold.transport(&trial.x, &pair.y);
                    pair.rho = 1.0 / manifold.inner(&pair.s, &pair.y);
                }
                memory.retain(|p| p.rho.is_finite() && p.rho > 0.0);
            }
            let sy = manifold.inner(&s, &y);
            if sy > 1e-10 * manifold.norm(&s) * manifold.norm(&y) {
                let gamma = if preconditioned {
                    let mut py = y.clone();
                    cost.precondition(&trial.x, &mut py);
                    sy / manifold.inner(&y, &py)
                } else {
                    sy / manifold.inner(&y, &y)
                };
                if memory.len() == params.memory {
                    memory.pop_front();
                }
                if gamma.is_finite() && gamma > 0.0 {
                    memory.push_back(Pair {
                        s,
                        y,
                        rho: 1.0 / sy,
                        gamma,
                    });
                }
            }
        }

        last_step = Some(trial.t * manifold.norm(&d));
        x = trial.x;
        f = trial.f;
        grad = trial.grad;
        gnorm = manifold.norm(&grad);
        info.iterations += 1;
        info.objective_trace.push(f);
        info.gradient_norm_trace.push(gnorm);
    };

    info.final_objective = f;
    info.final_gradient_norm = gnorm;
    info.feasibility_error = manifold.feasibility_error(&x);
    info.stop_reason = reason;
    info.elapsed = start.elapsed();
    if reason.is_success() {
        Ok((x, info))
    } else {
        Err(OptimizeError::NotConverged {
            best: x,
            info: Box::new(info),
        })
    }
}

/// Steepest descent $d = -\operatorname{grad} f$ with its slope and first
/// trial step: twice the previous step length, or the configured initial
/// step length on the first iteration, as a multiple of $\lVert d\rVert$.
fn steepest(
    grad: &[Mat<f64>],
    gnorm: f64,
    last_step: Option<f64>,
    params: &Params,
) -> (Vec<Mat<f64>>, f64, f64) {
    let d: Vec<Mat<f64>> = grad
        .iter()
        .map(|g| Mat::from_fn(g.nrows(), g.ncols(), |i, j| -g[(i, j)]))
        .collect();
    let length = match last_step {
        Some(l) => 2.0 * l,
        None => params.line_search.initial_step_length,
    };
    let t0 = length / gnorm;
    (d, -gnorm * gnorm, t0)
}

/// Preconditioned steepest descent $d = -\Pi_x P\,\operatorname{grad} f$, unit first step.
fn preconditioned_steepest<C: Cost + ?Sized>(
    cost: &C,
    manifold: &StiefelProduct,
    x: &[Mat<f64>],
    grad: &[Mat<f64>],
) -> (Vec<Mat<f64>>, f64, f64) {
    let mut pg = grad.to_vec();
    cost.precondition(x, &mut pg);
    let mut d = manifold.project(x, &pg);
    for di in &mut d {
        crate::linalg::scale(di, -1.0);
    }
    let slope = manifold.inner(grad, &d);
    (d, slope, 1.0)
}

/// The L-BFGS two-loop recursion: $d = -H\,\operatorname{grad} f$, with
/// $H_0 = \gamma P$ (preconditioned) or $\gamma I$.
fn two_loop<C: Cost + ?Sized>(
    cost: &C,
    manifold: &StiefelProduct,
    x: &[Mat<f64>],
    grad: &[Mat<f64>],
    memory: &VecDeque<Pair>,
    preconditioned: bool,
) -> Vec<Mat<f64>> {
    let mut q: Vec<Mat<f64>> = grad.to_vec();
    let mut alpha = vec![0.0; memory.len()];
    for (i, pair) in memory.iter().enumerate().rev() {
        let a = pair.rho * manifold.inner(&pair.s, &q);
        alpha[i] = a;
        for (qi, yi) in q.iter_mut().zip(&pair.y) {
            crate::linalg::axpy(qi, -a, yi.as_ref());
        }
    }
    if let Some(last) = memory.back() {
        if preconditioned {
            cost.precondition(x, &mut q);
        }
        for qi in &mut q {
            crate::linalg::scale(qi, last.gamma);
        }
    }
    for (i, pair) in memory.iter().enumerate() {
        let b = pair.rho * manifold.inner(&pair.y, &q);
        for (qi, si) in q.iter_mut().zip(&pair.s) {
            crate::linalg::axpy(qi, alpha[i] - b, si.as_ref());
        }
    }
    let mut d = manifold.project(x, &q);
    for di in &mut d {
        crate::linalg::scale(di, -1.0);
    }
    d
}
