//! The trust-region method: the exact Hessian-vector product against
//! central differences of the gradient, and convergence (monotone
//! objective) on random, near-isometric and four-shape coupled problems.

#![allow(clippy::unwrap_used)] // Tests may unwrap.
mod common;

use common::{block_evals, block_orthogonal, gaussian, mul, random_evals, stiefel};
use cqhb_joint::optimize::Method;
use cqhb_joint::{
    Cost, CoupleParams, CoupledProblem, Coupling, CouplingScaling, EigenvalueScaling, Penalty,
    ShapeSpectrum, couple,
};
use cqhb_mesh::synthetic::Rng;
use faer::Mat;

fn assert_monotone(trace: &[f64]) {
    for w in trace.windows(2) {
        assert!(w[1] <= w[0], "objective increased: {} -> {}", w[0], w[1]);
    }
}

fn zeros(x: &[Mat<f64>]) -> Vec<Mat<f64>> {
    x.iter().map(|a| Mat::zeros(a.nrows(), a.ncols())).collect()
}

/// ‖H_fd ξ − Hξ‖ / ‖Hξ‖ with central differences of the Euclidean gradient.
fn hessian_fd_error(cost: &impl Cost, x: &[Mat<f64>], xi: &[Mat<f64>]) -> f64 {
    let mut h = zeros(x);
    assert!(cost.hessian_vector(x, xi, &mut h));
    let t = 1e-5;
    let shifted = |s: f64| -> Vec<Mat<f64>> {
        x.iter()
            .zip(xi)
            .map(|(a, d)| Mat::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)] + s * d[(i, j)]))
            .collect()
    };
    let (mut gp, mut gm) = (zeros(x), zeros(x));
    cost.value_and_gradient(&shifted(t), &mut gp);
    cost.value_and_gradient(&shifted(-t), &mut gm);
    let (mut num, mut den) = (0.0, 0.0);
    for s in 0..x.len() {
        for j in 0..x[s].ncols() {
            for i in 0..x[s].nrows() {
                let fd = (gp[s][(i, j)] - gm[s][(i, j)]) / (2.0 * t);
                num += (fd - h[s][(i, j)]).powi(2);
                den += h[s][(i, j)].powi(2);
            }
        }
    }
    (num / den).sqrt()
}

#[test]
fn hessian_vector_matches_finite_differences() {
    for seed in 0..6 {
        let mut rng = Rng::new(500 + seed);
        let (kp, k, l) = (9 + seed as usize, 5, 7);
        let shapes: Vec<ShapeSpectrum> = (0..3)
            .map(|_| ShapeSpectrum::new(random_evals(&mut rng, kp)))
            .collect();
        let mut c0 = Coupling::new(0, 1, gaussian(&mut rng, l, kp), gaussian(&mut rng, l, kp));
        c0.weights = Some((0..k).map(|j| 1.0 / (1.0 + j as f64)).collect());
        let c1 = Coupling::new(2, 1, gaussian(&mut rng, l, kp), gaussian(&mut rng, l, kp));
        for penalty in [Penalty::Ordered, Penalty::Off] {
            for (es, cs) in [
                (EigenvalueScaling::Largest, CouplingScaling::Energy),
                (EigenvalueScaling::Raw, CouplingScaling::Raw),
            ] {
                let problem = CoupledProblem::new(
                    &shapes,
                    &[c0.clone(), c1.clone()],
                    k,
                    0.7,
                    penalty,
                    es,
                    cs,
                )
                .unwrap();
                // Off-manifold points too: the Euclidean Hessian is ambient.
                let x: Vec<Mat<f64>> = (0..3).map(|_| gaussian(&mut rng, kp, k)).collect();
                let xi: Vec<Mat<f64>> = (0..3).map(|_| gaussian(&mut rng, kp, k)).collect();
                let err = hessian_fd_error(&problem, &x, &xi);
                assert!(err < 1e-6, "seed {seed} {penalty:?} {es:?}: {err:e}");
                let x: Vec<Mat<f64>> = (0..3).map(|_| stiefel(&mut rng, kp, k)).collect();
                let err = hessian_fd_error(&problem, &x, &xi);
                assert!(err < 1e-6, "seed {seed} {penalty:?} {es:?} on St: {err:e}");
            }
        }
    }
}

fn tr(k: usize) -> CoupleParams {
    let mut p = CoupleParams::new(k);
    p.optimizer.method = Method::TrustRegion;
    p
}

/// Trust region and L-BFGS reach the same minimum on random problems
/// (unrelated rows, the optimum a compromise far from the start).
#[test]
fn trust_region_converges_on_random_problems() {
    let (kp, k, l) = (20, 10, 20);
    for seed in 0..3 {
        let mut rng = Rng::new(900 + seed);
        let shapes = [
            ShapeSpectrum::new(random_evals(&mut rng, kp)),
            ShapeSpectrum::new(random_evals(&mut rng, kp)),
        ];
        let couplings = [Coupling::new(
            0,
            1,
            gaussian(&mut rng, l, kp),
            gaussian(&mut rng, l, kp),
        )];
        for precondition in [true, false] {
            let mut p = tr(k);
            p.optimizer.precondition = precondition;
            let (x, info) = couple(&shapes, &couplings, &p).unwrap();
            let o = &info.optimizer;
            assert!(o.stop_reason.is_success(), "{:?}", o.stop_reason);
            assert_monotone(&o.objective_trace);
            assert!(o.hessian_products > 0);
            assert!(o.feasibility_error < 1e-12);
            assert!(x.iter().all(|a| common::orth_error(a) < 1e-12));
            let mut lbfgs = CoupleParams::new(k);
            lbfgs.optimizer.method = Method::Lbfgs;
            let (_, lb) = couple(&shapes, &couplings, &lbfgs).unwrap();
            let (f, g) = (o.final_objective, lb.optimizer.final_objective);
            assert!(f <= g * (1.0 + 1e-6), "seed {seed}: TR {f} vs L-BFGS {g}");
            assert!(o.iterations < lb.optimizer.iterations);
        }
    }
}

/// Shape 1's rows are shape 0's rotated inside nearly degenerate
/// eigenspaces (splits 1e-4) plus 5 % noise; four shapes likewise.
#[test]
fn trust_region_converges_on_near_isometric_and_four_shape_problems() {
    let blocks = [1, 3, 5, 3];
    let kp: usize = blocks.iter().sum();
    let (k, l) = (8, 14);
    let mut rng = Rng::new(77);
    let evals: Vec<f64> = block_evals(&blocks)
        .iter()
        .map(|v| v * (1.0 + 1e-4 * rng.uniform()))
        .collect();
    let mut evals = evals;
    evals.sort_by(f64::total_cmp);
    let rows0 = gaussian(&mut rng, l, kp);
    let rows: Vec<Mat<f64>> = (0..4)
        .map(|i| {
            if i == 0 {
                rows0.clone()
            } else {
                let r = mul(&rows0, &block_orthogonal(&mut rng, &blocks));
                let noise = gaussian(&mut rng, l, kp);
                Mat::from_fn(l, kp, |a, b| r[(a, b)] + 0.05 * noise[(a, b)])
            }
        })
        .collect();
    for n in [2, 4] {
        let shapes: Vec<ShapeSpectrum> =
            (0..n).map(|_| ShapeSpectrum::new(evals.clone())).collect();
        let edges: &[(usize, usize)] = if n == 2 {
            &[(0, 1)]
        } else {
            &[(0, 1), (1, 2), (2, 3), (3, 0), (0, 2)]
        };
        let couplings: Vec<Coupling> = edges
            .iter()
            .map(|&(s, t)| Coupling::new(s, t, rows[s].clone(), rows[t].clone()))
            .collect();
        let (_, info) = couple(&shapes, &couplings, &tr(k)).unwrap();
        let o = &info.optimizer;
        assert!(
            o.stop_reason.is_success(),
            "{n} shapes: {:?}",
            o.stop_reason
        );
        assert_monotone(&o.objective_trace);
        for (e, r) in info.coupling_residual.iter().enumerate() {
            assert!(*r <= info.initial_coupling_residual[e] * 1.0001 + 1e-12);
        }
        assert!(
            info.off_diagonal_ratio.iter().all(|&q| q < 0.05),
            "{info:?}"
        );
        let mut lbfgs = CoupleParams::new(k);
        lbfgs.optimizer.method = Method::Lbfgs;
        let (_, lb) = match couple(&shapes, &couplings, &lbfgs) {
            Ok(r) => r,
            Err(cqhb_joint::JointError::NotConverged { best, info }) => (best, *info),
            Err(e) => panic!("{e}"),
        };
        let (f, g) = (o.final_objective, lb.optimizer.final_objective);
        assert!(f <= g * (1.0 + 1e-6), "{n} shapes: TR {f} vs L-BFGS {g}");
    }
}
