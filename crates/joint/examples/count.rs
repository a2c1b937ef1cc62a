//! Deterministic work counts of one default solve (the trust region;
//! `CQHB_METHOD=lbfgs` for L-BFGS) on the bench problems (k = 20, k' = 40,
//! l = 40): iterations, Hessian products, cost evaluations, preconditioner
//! calls and right-hand sides, and the time per solve and per iteration
//! (best of `CQHB_REPEATS`, default 20, back to back).
//!
//! `cargo run --release -p cqhb-joint --example count`
#![allow(clippy::print_stdout, clippy::unwrap_used)]

#[path = "../benches/problems/mod.rs"]
mod problems;

use std::cell::Cell;
use std::time::Instant;

use cqhb_joint::optimize::{OptimizeError, minimize};
use cqhb_joint::{Cost, CoupleParams, CoupledProblem};
use faer::Mat;
use problems::K;

/// A cost that counts the calls of the one it wraps.
struct Counting<'a> {
    inner: &'a CoupledProblem,
    evaluations: Cell<usize>,
    precondition_calls: Cell<usize>,
    precondition_vectors: Cell<usize>,
}

impl Cost for Counting<'_> {
    fn value(&self, x: &[Mat<f64>]) -> f64 {
        self.inner.value(x)
    }
    fn value_and_gradient(&self, x: &[Mat<f64>], grad: &mut [Mat<f64>]) -> f64 {
        self.evaluations.set(self.evaluations.get() + 1);
        self.inner.value_and_gradient(x, grad)
    }
    fn precondition_flat(&self, x: &[Mat<f64>], vectors: &mut [&mut [f64]]) -> bool {
        self.precondition_calls
            .set(self.precondition_calls.get() + 1);
        self.precondition_vectors
            .set(self.precondition_vectors.get() + vectors.len());
        self.inner.precondition_flat(x, vectors)
    }
    fn precondition(&self, x: &[Mat<f64>], xi: &mut [Mat<f64>]) -> bool {
        self.precondition_calls
            .set(self.precondition_calls.get() + 1);
        self.precondition_vectors
            .set(self.precondition_vectors.get() + 1);
        self.inner.precondition(x, xi)
    }
    fn adapt_preconditioner(&self, x: &[Mat<f64>], egrad: &[Mat<f64>]) -> bool {
        self.inner.adapt_preconditioner(x, egrad)
    }
    fn reset_preconditioner(&self) {
        self.inner.reset_preconditioner();
    }
    fn hessian_vector(&self, x: &[Mat<f64>], xi: &[Mat<f64>], out: &mut [Mat<f64>]) -> bool {
        self.inner.hessian_vector(x, xi, out)
    }
    fn hessian_vector_flat(&self, x: &[Mat<f64>], xi: &[f64], out: &mut [f64]) -> bool {
        self.inner.hessian_vector_flat(x, xi, out)
    }
}

fn main() {
    let repeats: usize = std::env::var("CQHB_REPEATS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20);
    let mut params = CoupleParams::new(K);
    // CQHB_METHOD=lbfgs|tr selects the optimizer; CQHB_KAPPA, CQHB_THETA and
    // CQHB_RADIUS override the trust region's inner stopping rule and initial radius.
    match std::env::var("CQHB_METHOD").as_deref() {
        Ok("tr") => params.optimizer.method = cqhb_joint::optimize::Method::TrustRegion,
        Ok("lbfgs") => params.optimizer.method = cqhb_joint::optimize::Method::Lbfgs,
        _ => {}
    }
    problems::trust_region_from_env(&mut params);
    let cases = problems::named_cases(std::env::var_os("CQHB_NEAR_ISO").is_some());
    for (name, shapes, couplings) in &cases {
        let problem = CoupledProblem::with_params(shapes, couplings, &params).unwrap();
        let x0 = cqhb_joint::init::sign_init(shapes, couplings, K, Some(1e-3));
        let mut best = f64::INFINITY;
        let mut last = None;
        for _ in 0..repeats {
            let counting = Counting {
                inner: &problem,
                evaluations: Cell::new(0),
                precondition_calls: Cell::new(0),
                precondition_vectors: Cell::new(0),
            };
            let t = Instant::now();
            let info = match minimize(&counting, problem.manifold(), x0.clone(), &params.optimizer)
            {
                Ok((_, info)) => info,
                Err(OptimizeError::NotConverged { info, .. }) => *info,
                Err(e) => panic!("{e}"),
            };
            best = best.min(t.elapsed().as_secs_f64());
            last = Some((
                info,
                counting.evaluations.get(),
                counting.precondition_calls.get(),
                counting.precondition_vectors.get(),
            ));
        }
        let (info, ev, pc, pv) = last.unwrap();
        let it = info.iterations.max(1) as f64;
        println!(
            "{name:>11}: {:4} it {:5} Hv {:4} ev {:4} P calls {:4} P rhs ({:.2}/it) fallbacks {} f={:.8e} {:?} {:7.3} ms {:5.1} us/it",
            info.iterations,
            info.hessian_products,
            ev,
            pc,
            pv,
            pv as f64 / it,
            info.steepest_descent_fallbacks,
            info.final_objective,
            info.stop_reason,
            best * 1e3,
            best * 1e6 / it,
        );
    }
}
