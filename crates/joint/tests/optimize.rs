//! The optimizer on its own: a Brockett cost with a known minimum, monotone
//! objective traces, stop reasons and the non-convergence error.

#![allow(clippy::unwrap_used)] // Tests may unwrap.
mod common;

use common::{gaussian, stiefel};
use cqhb_joint::Cost;
use cqhb_joint::manifold::{Retraction, Stiefel, StiefelProduct};
use cqhb_joint::optimize::{Method, OptimizeError, Params, StopReason, minimize};
use cqhb_mesh::synthetic::Rng;
use faer::{Mat, Side};

/// Brockett cost $f(A) = \operatorname{tr}(A^\top C A N)$, $N = \operatorname{diag}(p, \dots, 1)$:
/// minimized by the eigenvectors of the $p$ smallest eigenvalues of $C$,
/// with minimum $\sum_i N_{ii}\lambda_i$ (largest weight on the smallest).
struct Brockett {
    c: Mat<f64>,
    n: Vec<f64>,
}

impl Cost for Brockett {
    fn value(&self, x: &[Mat<f64>]) -> f64 {
        let a = &x[0];
        let ca = &self.c * a;
        (0..a.ncols())
            .map(|j| self.n[j] * (0..a.nrows()).map(|i| a[(i, j)] * ca[(i, j)]).sum::<f64>())
            .sum()
    }

    fn value_and_gradient(&self, x: &[Mat<f64>], grad: &mut [Mat<f64>]) -> f64 {
        let a = &x[0];
        let ca = &self.c * a;
        grad[0] = Mat::from_fn(a.nrows(), a.ncols(), |i, j| 2.0 * self.n[j] * ca[(i, j)]);
        self.value(x)
    }
}

fn brockett(seed: u64, n: usize, p: usize) -> (Brockett, f64, Vec<Mat<f64>>, StiefelProduct) {
    let mut rng = Rng::new(seed);
    let g = gaussian(&mut rng, n, n);
    let c = Mat::from_fn(n, n, |i, j| g[(i, j)] + g[(j, i)]);
    let evals = c.self_adjoint_eigenvalues(Side::Lower).unwrap();
    let weights: Vec<f64> = (0..p).map(|j| (p - j) as f64).collect();
    let fmin = (0..p).map(|j| weights[j] * evals[j]).sum();
    let x0 = vec![stiefel(&mut rng, n, p)];
    let m = StiefelProduct::new(vec![Stiefel::new(n, p).unwrap()]);
    (Brockett { c, n: weights }, fmin, x0, m)
}

fn assert_monotone(trace: &[f64]) {
    for w in trace.windows(2) {
        assert!(w[1] <= w[0], "objective increased: {} -> {}", w[0], w[1]);
    }
}

#[test]
fn lbfgs_finds_the_brockett_minimum() {
    for seed in 0..5 {
        let (cost, fmin, x0, m) = brockett(seed, 20, 5);
        for retraction in [Retraction::Qr, Retraction::Polar] {
            let params = Params {
                retraction,
                gradient_rel_tolerance: 1e-9,
                stall_tolerance: 1e-15,
                ..Params::default()
            };
            let (x, info) = minimize(&cost, &m, x0.clone(), &params).unwrap();
            // Tolerance 1e-9 is below the floor for some seeds: a stall is fine.
            assert!(info.stop_reason.is_success());
            assert!(
                (cost.value(&x) - fmin).abs() < 1e-11 * fmin.abs(),
                "seed {seed}"
            );
            assert!(info.feasibility_error < 1e-12);
            assert_monotone(&info.objective_trace);
            assert_eq!(info.objective_trace.len(), info.iterations + 1);
            assert!(info.final_gradient_norm <= 1e-5 * info.gradient_norm_trace[0]);
        }
    }
}

#[test]
fn gradient_descent_finds_the_brockett_minimum_more_slowly() {
    let (cost, fmin, x0, m) = brockett(11, 20, 5);
    let lbfgs = minimize(&cost, &m, x0.clone(), &Params::default())
        .unwrap()
        .1;
    let params = Params {
        method: Method::GradientDescent,
        max_iterations: 100_000,
        gradient_rel_tolerance: 1e-6,
        ..Params::default()
    };
    let (x, gd) = minimize(&cost, &m, x0, &params).unwrap();
    assert!((cost.value(&x) - fmin).abs() < 1e-6 * fmin.abs());
    assert_monotone(&gd.objective_trace);
    assert!(
        gd.iterations > lbfgs.iterations,
        "GD {} vs L-BFGS {}",
        gd.iterations,
        lbfgs.iterations
    );
}

#[test]
fn budget_exhaustion_is_an_error_with_the_best_point() {
    let (cost, _, x0, m) = brockett(3, 20, 5);
    let f0 = cost.value(&x0);
    let params = Params {
        max_iterations: 3,
        ..Params::default()
    };
    match minimize(&cost, &m, x0, &params) {
        Err(OptimizeError::NotConverged { best, info }) => {
            assert_eq!(info.stop_reason, StopReason::MaxIterations);
            assert_eq!(info.iterations, 3);
            assert!(m.feasibility_error(&best) < 1e-12);
            assert!(cost.value(&best) < f0);
            assert_eq!(cost.value(&best), info.final_objective);
        }
        other => panic!("expected NotConverged, got {other:?}"),
    }
}

#[test]
fn bad_starts_and_params_are_rejected() {
    let (cost, _, x0, m) = brockett(4, 6, 2);
    let off = vec![Mat::from_fn(6, 2, |i, j| x0[0][(i, j)] * 1.1)];
    assert!(matches!(
        minimize(&cost, &m, off, &Params::default()),
        Err(OptimizeError::InfeasibleStart { factor: 0, .. })
    ));
    assert!(matches!(
        minimize(&cost, &m, vec![Mat::zeros(5, 2)], &Params::default()),
        Err(OptimizeError::Manifold(_))
    ));
    let mut p = Params::default();
    p.line_search.armijo = 1.5;
    assert!(matches!(
        minimize(&cost, &m, x0, &p),
        Err(OptimizeError::InvalidParams(_))
    ));
}

#[test]
fn runs_are_bitwise_deterministic() {
    let (cost, _, x0, m) = brockett(5, 15, 4);
    let (a, ia) = minimize(&cost, &m, x0.clone(), &Params::default()).unwrap();
    let (b, ib) = minimize(&cost, &m, x0, &Params::default()).unwrap();
    assert_eq!(a, b);
    assert_eq!(ia.objective_trace, ib.objective_trace);
}
