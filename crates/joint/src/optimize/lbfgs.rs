//! The iteration of [`minimize`]: Riemannian L-BFGS and gradient descent.

use std::collections::VecDeque;
use std::time::Instant;

use faer::Mat;

use super::line_search::{Point, Search, Work};
use super::{Info, Method, OptimizeError, Params, StopReason};
use crate::Cost;
use crate::kernels::flat::{self, Layout, Scratch};
use crate::manifold::StiefelProduct;

/// A stored curvature pair (flat vectors), kept in the tangent space of
/// the iterate where it was formed (or transported, with
/// [`Params::transport_memory`]).
#[derive(Debug)]
struct Pair {
    s: Vec<f64>,
    y: Vec<f64>,
    rho: f64,
    /// $\langle s, y\rangle / \langle y, P y\rangle$, the scale of the
    /// initial inverse Hessian; computed when the pair is first used.
    gamma: Option<f64>,
}

/// The L-BFGS memory: pairs oldest first, and a pool of spare buffers so
/// that no iteration allocates.
#[derive(Debug)]
struct Memory {
    pairs: VecDeque<Pair>,
    spare: Vec<Pair>,
    capacity: usize,
    /// Scratch for $P y$.
    py: Vec<f64>,
}

impl Memory {
    fn new(capacity: usize, layout: &Layout) -> Self {
        // One spare more than the capacity: the newest pair is formed before the oldest is dropped.
        let spare = (0..capacity + 1)
            .map(|_| Pair {
                s: layout.zeros(),
                y: layout.zeros(),
                rho: 0.0,
                gamma: None,
            })
            .collect();
        Self {
            pairs: VecDeque::with_capacity(capacity + 1),
            spare,
            capacity,
            py: layout.zeros(),
        }
    }

    fn clear(&mut self) {
        self.spare.extend(self.pairs.drain(..));
    }

    fn take(&mut self) -> Pair {
        match self.spare.pop() {
            Some(p) => p,
            None => self.pairs.pop_front().unwrap_or_else(|| Pair {
                s: Vec::new(),
                y: Vec::new(),
                rho: 0.0,
                gamma: None,
            }),
        }
    }

    fn push(&mut self, pair: Pair) {
        if self.pairs.len() == self.capacity
            && let Some(old) = self.pairs.pop_front()
        {
            self.spare.push(old);
        }
        self.pairs.push_back(pair);
    }
}

/// A failed line search counts as a stall when the decrease predicted by the
/// linear model at the first trial step is below this many units of
/// $\epsilon|f|$ (the objective's rounding noise).
const FLOOR_ULPS: f64 = 100.0;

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

    let layout = Layout::new(manifold);
    let mut cur = Point::new(&layout);
    cur.x = x0;
    let mut work = Work::new(&layout);
    cur.f = cost.value_and_gradient(&cur.x, &mut work.egrad);
    layout.gather(&work.egrad, &mut cur.grad);
    if !cur.f.is_finite() || !flat::all_finite(&cur.grad) {
        return Err(OptimizeError::NonFiniteStart { value: cur.f });
    }
    flat::project(&layout, &cur.x, &mut cur.grad, &mut work.scratch);
    let mut gnorm = flat::dot(&cur.grad, &cur.grad).sqrt();
    if !gnorm.is_finite() {
        // Finite entries whose squares overflow: no test below could pass honestly.
        return Err(OptimizeError::NonFiniteStart { value: cur.f });
    }
    let tolerance = params
        .gradient_abs_tolerance
        .max(params.gradient_rel_tolerance * gnorm);

    let mut info = Info::start(cur.f, gnorm, tolerance, start);

    let use_lbfgs = params.method == Method::Lbfgs && params.memory > 0;
    let search = Search {
        cost,
        manifold,
        layout: &layout,
        retraction: params.retraction,
        params: &params.line_search,
        wolfe: if use_lbfgs {
            params.line_search.wolfe
        } else {
            None
        },
    };
    let mut memory = Memory::new(if use_lbfgs { params.memory } else { 0 }, &layout);
    let mut d = layout.zeros();
    let mut pg = layout.zeros();
    // Whether the cost offers a preconditioner (probed on a copy of the gradient).
    let preconditioned = use_lbfgs && params.precondition && {
        pg.copy_from_slice(&cur.grad);
        cost.precondition_flat(&cur.x, &mut [&mut pg])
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
            if old - cur.f <= params.stall_tolerance * cur.f.abs() {
                break StopReason::Stalled;
            }
        }

        // Direction: L-BFGS two-loop recursion, or (preconditioned) steepest descent.
        let mut direction = None;
        if use_lbfgs && !memory.pairs.is_empty() {
            two_loop(
                cost,
                &layout,
                &cur,
                &mut memory,
                preconditioned,
                &mut d,
                &mut work.scratch,
            );
            let slope = flat::dot(&cur.grad, &d);
            let dnorm = flat::dot(&d, &d).sqrt();
            if slope < -1e-12 * gnorm * dnorm && slope.is_finite() {
                direction = Some((slope, 1.0));
            } else {
                info.steepest_descent_fallbacks += 1;
                memory.clear();
            }
        }
        let mut searched_quasi_newton = direction.is_some() || preconditioned;
        let (mut slope, mut t0) = match direction {
            Some(dir) => dir,
            None if preconditioned => {
                preconditioned_steepest(cost, &layout, &cur, &mut d, &mut work.scratch)
            }
            None => steepest(&cur.grad, gnorm, last_step, params, &mut d),
        };
        // Decrease predicted by the linear model at the first trial step.
        let predicted = -slope * t0;

        let accepted = loop {
            let outcome = search.run(&cur.x, cur.f, &d, slope, t0, &mut work)?;
            info.evaluations += outcome.evaluations;
            if let Some(t) = outcome.accepted {
                break Some(t);
            }
            if !searched_quasi_newton {
                break None;
            }
            // The quasi-Newton direction failed: restart from steepest descent.
            searched_quasi_newton = false;
            info.steepest_descent_fallbacks += 1;
            memory.clear();
            (slope, t0) = steepest(&cur.grad, gnorm, last_step, params, &mut d);
        };
        let Some(t) = accepted else {
            // At the floating-point floor of f no decrease is measurable:
            // that is a stall, not a failure.
            if predicted <= FLOOR_ULPS * f64::EPSILON * cur.f.abs() {
                break StopReason::Stalled;
            }
            break StopReason::LineSearchFailed;
        };
        let trial = &work.trial;

        if use_lbfgs {
            // Curvature pair in the new tangent space: s = t Π(d), y = grad' − Π(grad).
            let mut pair = memory.take();
            pair.s.clear();
            pair.s.extend_from_slice(&d);
            flat::project(&layout, &trial.x, &mut pair.s, &mut work.scratch);
            flat::scale(&mut pair.s, t);
            pair.y.clear();
            pair.y.extend_from_slice(&cur.grad);
            flat::project(&layout, &trial.x, &mut pair.y, &mut work.scratch);
            for (y, g) in pair.y.iter_mut().zip(&trial.grad) {
                *y = g - *y;
            }
            if params.transport_memory {
                for old in &mut memory.pairs {
                    flat::project(&layout, &trial.x, &mut old.s, &mut work.scratch);
                    flat::project(&layout, &trial.x, &mut old.y, &mut work.scratch);
                    old.rho = 1.0 / flat::dot(&old.s, &old.y);
                    old.gamma = None;
                }
                for _ in 0..memory.pairs.len() {
                    if let Some(p) = memory.pairs.pop_front() {
                        if p.rho.is_finite() && p.rho > 0.0 {
                            memory.pairs.push_back(p);
                        } else {
                            memory.spare.push(p);
                        }
                    }
                }
            }
            let (sy, ss, yy) = flat::dot3(&pair.s, &pair.y);
            if sy > 1e-10 * (ss * yy).sqrt() {
                pair.rho = 1.0 / sy;
                pair.gamma = if preconditioned { None } else { Some(sy / yy) };
                memory.push(pair);
            } else {
                memory.spare.push(pair);
            }
        }

        last_step = Some(t * flat::dot(&d, &d).sqrt());
        std::mem::swap(&mut cur, &mut work.trial);
        gnorm = flat::dot(&cur.grad, &cur.grad).sqrt();
        info.iterations += 1;
        info.objective_trace.push(cur.f);
        info.gradient_norm_trace.push(gnorm);
    };

    info.final_objective = cur.f;
    info.final_gradient_norm = gnorm;
    info.feasibility_error = manifold.feasibility_error(&cur.x);
    info.stop_reason = reason;
    info.elapsed = start.elapsed();
    if reason.is_success() {
        Ok((cur.x, info))
    } else {
        Err(OptimizeError::NotConverged {
            best: cur.x,
            info: Box::new(info),
        })
    }
}

/// Steepest descent `d` $= -\operatorname{grad} f$; returns its slope and
/// first trial step: twice the previous step length, or the configured
/// initial step length on the first iteration, as a multiple of $\lVert d\rVert$.
fn steepest(
    grad: &[f64],
    gnorm: f64,
    last_step: Option<f64>,
    params: &Params,
    d: &mut [f64],
) -> (f64, f64) {
    for (d, g) in d.iter_mut().zip(grad) {
        *d = -g;
    }
    let length = match last_step {
        Some(l) => 2.0 * l,
        None => params.line_search.initial_step_length,
    };
    (-gnorm * gnorm, length / gnorm)
}

/// Preconditioned steepest descent `d` $= -\Pi_x P\,\operatorname{grad} f$;
/// returns its slope and the unit first step.
fn preconditioned_steepest<C: Cost + ?Sized>(
    cost: &C,
    layout: &Layout,
    cur: &Point,
    d: &mut [f64],
    scratch: &mut Scratch,
) -> (f64, f64) {
    d.copy_from_slice(&cur.grad);
    cost.precondition_flat(&cur.x, &mut [&mut *d]);
    flat::project(layout, &cur.x, d, scratch);
    flat::scale(d, -1.0);
    (flat::dot(&cur.grad, d), 1.0)
}

/// The L-BFGS two-loop recursion: `d` $= -\Pi_x H\,\operatorname{grad} f$,
/// with $H_0 = \gamma P$ (preconditioned) or $\gamma I$. With a
/// preconditioner, $P$ is applied to $q$ and (the first time the newest
/// pair is used, for its $\gamma$) to $y$ in one call.
fn two_loop<C: Cost + ?Sized>(
    cost: &C,
    layout: &Layout,
    cur: &Point,
    memory: &mut Memory,
    preconditioned: bool,
    d: &mut [f64],
    scratch: &mut Scratch,
) {
    const MAX_MEMORY_ON_STACK: usize = 64;
    let Memory { pairs, py, .. } = memory;
    let m = pairs.len();
    let mut alpha_stack = [0.0; MAX_MEMORY_ON_STACK];
    let mut alpha_heap = Vec::new();
    let alpha: &mut [f64] = if m <= MAX_MEMORY_ON_STACK {
        &mut alpha_stack[..m]
    } else {
        alpha_heap.resize(m, 0.0);
        &mut alpha_heap
    };
    let q = d;
    q.copy_from_slice(&cur.grad);
    // First loop, each update of q fused with the next pair's dot product.
    if let Some(last) = pairs.back() {
        let mut a = last.rho * flat::dot(&last.s, q);
        for i in (0..m).rev() {
            alpha[i] = a;
            if i > 0 {
                let next = &pairs[i - 1];
                a = next.rho * flat::axpy_dot(q, -alpha[i], &pairs[i].y, &next.s);
            } else {
                flat::axpy(q, -alpha[i], &pairs[i].y);
            }
        }
    }
    if let Some(last) = pairs.back_mut() {
        if preconditioned {
            let gamma = match last.gamma {
                Some(g) => {
                    cost.precondition_flat(&cur.x, &mut [&mut *q]);
                    g
                }
                None => {
                    py.copy_from_slice(&last.y);
                    cost.precondition_flat(&cur.x, &mut [&mut *q, &mut py[..]]);
                    let g = 1.0 / (last.rho * flat::dot(&last.y, py));
                    let g = if g.is_finite() && g > 0.0 { g } else { 1.0 };
                    last.gamma = Some(g);
                    g
                }
            };
            flat::scale(q, gamma);
        } else if let Some(g) = last.gamma {
            flat::scale(q, g);
        }
    }
    // Second loop, fused likewise.
    if let Some(first) = pairs.front() {
        let mut b = first.rho * flat::dot(&first.y, q);
        for i in 0..m {
            if i + 1 < m {
                let next = &pairs[i + 1];
                b = next.rho * flat::axpy_dot(q, alpha[i] - b, &pairs[i].s, &next.y);
            } else {
                flat::axpy(q, alpha[i] - b, &pairs[i].s);
            }
        }
    }
    flat::project(layout, &cur.x, q, scratch);
    flat::scale(q, -1.0);
}
