//! The coupled problem end to end: μ = 0, known answers for two and four
//! shapes, the Procrustes limit, eq. 17, normalization, band-wise solves,
//! errors.

#![allow(clippy::unwrap_used)] // Tests may unwrap.
mod common;

use common::{block_evals, block_orthogonal, gaussian, mul, orth_error, random_evals, stiefel};
use cqhb_joint::band::couple_bands;
use cqhb_joint::diagnostics::{
    coupled_basis, coupling_residual, off_diagonal_ratio, relative_coupling_residual,
};
use cqhb_joint::init::{sign_init, spanning_tree};
use cqhb_joint::optimize::{Method, StopReason};
use cqhb_joint::procrustes::procrustes;
use cqhb_joint::{
    CoupleParams, Coupling, Init, JointError, Penalty, ShapeSpectrum, Side, couple, couple_from,
};
use cqhb_mesh::synthetic::Rng;
use faer::Mat;

fn tight(k: usize) -> CoupleParams {
    let mut p = CoupleParams::new(k);
    p.optimizer.gradient_rel_tolerance = 1e-10;
    p.optimizer.stall_tolerance = 1e-15;
    p
}

fn assert_monotone(trace: &[f64]) {
    for w in trace.windows(2) {
        assert!(w[1] <= w[0], "objective increased: {} -> {}", w[0], w[1]);
    }
}

#[test]
fn mu_zero_reproduces_the_eigenbasis_up_to_signs() {
    let mut rng = Rng::new(10);
    let (kp, k, l) = (14, 9, 10);
    let evals = random_evals(&mut rng, kp);
    let shapes = [
        ShapeSpectrum::new(evals.clone()),
        ShapeSpectrum::new(random_evals(&mut rng, kp)),
    ];
    let couplings = [Coupling::new(
        0,
        1,
        gaussian(&mut rng, l, kp),
        gaussian(&mut rng, l, kp),
    )];
    // μ = 0 is degenerate: moving φ_j (j ≤ k) towards φ_i (i > k) changes
    // AᵀΛA only to second order, so the penalty is quartic there and the
    // convergence sublinear; A is accurate to about the fourth root of f.
    let mut params = tight(k);
    params.mu = 0.0;
    params.optimizer.max_iterations = 20_000;
    for seed in 0..3 {
        let mut r = Rng::new(100 + seed);
        let x0 = vec![stiefel(&mut r, kp, k), stiefel(&mut r, kp, k)];
        let (x, info) = couple_from(&shapes, &couplings, &params, x0).unwrap();
        assert_monotone(&info.optimizer.objective_trace);
        assert!(
            info.final_terms.total() < 1e-8,
            "{:e}",
            info.final_terms.total()
        );
        for (s, a) in x.iter().enumerate() {
            // A = signed identity: A_s^T Λ A_s = Λ_k, diagonal.
            for j in 0..k {
                for i in 0..kp {
                    let want = if i == j { 1.0 } else { 0.0 };
                    assert!(
                        (a[(i, j)].abs() - want).abs() < 2e-2,
                        "shape {s} ({i},{j}): {}",
                        a[(i, j)]
                    );
                }
            }
            assert!(
                info.off_diagonal_ratio[s] < 1e-3,
                "{:e}",
                info.off_diagonal_ratio[s]
            );
        }
        // The coupling term is computed, with zero weight.
        assert_eq!(info.final_terms.couplings, vec![0.0]);
        assert!(info.coupling_residual[0] > 0.1);
    }
    // From eq. 17 the start is already optimal.
    let (x, info) = couple(&shapes, &couplings, &params).unwrap();
    assert_eq!(info.optimizer.iterations, 0);
    assert_eq!(x[0], Mat::<f64>::identity(kp, k));
}

/// Shape 1's eigenvectors are shape 0's rotated inside degenerate
/// eigenspaces and sign-flipped: rows₁ = rows₀ · R with R block-orthogonal.
/// The exact answer has zero coupling residual and diagonal AᵀΛA.
#[test]
fn two_shapes_undo_rotations_inside_eigenspaces() {
    let blocks = [1, 2, 3, 2, 4, 1];
    let kp: usize = blocks.iter().sum();
    for (seed, k, l) in [(1, 8, 16), (2, 7, 16), (3, 6, 9), (4, 12, 13)] {
        let mut rng = Rng::new(seed);
        let evals = block_evals(&blocks);
        let rows0 = gaussian(&mut rng, l, kp);
        let r = block_orthogonal(&mut rng, &blocks);
        let rows1 = mul(&rows0, &r);
        let shapes = [
            ShapeSpectrum::new(evals.clone()),
            ShapeSpectrum::new(evals.clone()),
        ];
        let couplings = [Coupling::new(0, 1, rows0.clone(), rows1.clone())];
        let (x, info) = couple(&shapes, &couplings, &tight(k)).unwrap();
        assert_monotone(&info.optimizer.objective_trace);
        let rel = relative_coupling_residual(
            rows0.as_ref(),
            x[0].as_ref(),
            rows1.as_ref(),
            x[1].as_ref(),
            None,
        );
        assert!(
            rel < 1e-6,
            "seed {seed} k={k}: relative residual {rel:e}, {:?}",
            info.optimizer.stop_reason
        );
        for (ratio, a) in info.off_diagonal_ratio.iter().zip(&x) {
            assert!(*ratio < 1e-6, "seed {seed}: ratio {ratio:e}");
            assert!(orth_error(a) < 1e-12);
        }
        // The coupled bases agree at the points: rows₀ A = rows₁ B, i.e. B undoes R.
        let rb = mul(&r, &x[1]);
        assert!(common::dist(&rb, &x[0]) < 1e-5 * (k as f64).sqrt());
        // The optimizer itself finds the answer again from a perturbed start.
        let problem_manifold = cqhb_joint::manifold::StiefelProduct::new(vec![
            cqhb_joint::manifold::Stiefel::new(kp, k).unwrap();
            2
        ]);
        let g = vec![gaussian(&mut rng, kp, k), gaussian(&mut rng, kp, k)];
        let xi = problem_manifold.project(&x, &g);
        let x0 = problem_manifold
            .retract(&x, &xi, 0.05, cqhb_joint::manifold::Retraction::Qr)
            .unwrap();
        let mut params = tight(k);
        params.optimizer.max_iterations = 20_000;
        let (y, info) = couple_from(&shapes, &couplings, &params, x0).unwrap();
        assert!(info.optimizer.iterations > 0);
        assert_monotone(&info.optimizer.objective_trace);
        let rel = relative_coupling_residual(
            rows0.as_ref(),
            y[0].as_ref(),
            rows1.as_ref(),
            y[1].as_ref(),
            None,
        );
        assert!(rel < 1e-5, "seed {seed}: from perturbed start {rel:e}");
        assert!(info.off_diagonal_ratio.iter().all(|&q| q < 1e-5));
    }
}

#[test]
fn four_shapes_at_once() {
    let blocks = [1, 3, 2, 4, 2];
    let kp: usize = blocks.iter().sum();
    let (k, l) = (9, 14);
    let mut rng = Rng::new(44);
    let evals = block_evals(&blocks);
    let rows0 = gaussian(&mut rng, l, kp);
    let rs: Vec<Mat<f64>> = (0..4)
        .map(|i| {
            if i == 0 {
                Mat::identity(kp, kp)
            } else {
                block_orthogonal(&mut rng, &blocks)
            }
        })
        .collect();
    let rows: Vec<Mat<f64>> = rs.iter().map(|r| mul(&rows0, r)).collect();
    let shapes: Vec<ShapeSpectrum> = (0..4).map(|_| ShapeSpectrum::new(evals.clone())).collect();
    // A cycle plus a chord, edges in both orientations.
    let edges = [(0, 1), (2, 1), (2, 3), (3, 0), (0, 2)];
    let couplings: Vec<Coupling> = edges
        .iter()
        .map(|&(s, t)| Coupling::new(s, t, rows[s].clone(), rows[t].clone()))
        .collect();
    let tree = spanning_tree(4, &couplings);
    assert_eq!(tree.len(), 4);
    assert_eq!(tree[0].parent, None);
    let (x, info) = couple(&shapes, &couplings, &tight(k)).unwrap();
    let check = |x: &[Mat<f64>], info: &cqhb_joint::CoupleInfo, tol: f64| {
        assert_monotone(&info.optimizer.objective_trace);
        for (e, &(s, t)) in edges.iter().enumerate() {
            let rel = relative_coupling_residual(
                rows[s].as_ref(),
                x[s].as_ref(),
                rows[t].as_ref(),
                x[t].as_ref(),
                None,
            );
            assert!(rel < tol, "edge {e}: {rel:e}");
        }
        for (ratio, a) in info.off_diagonal_ratio.iter().zip(x) {
            assert!(*ratio < tol);
            assert!(orth_error(a) < 1e-12);
        }
    };
    check(&x, &info, 1e-6);
    // The optimizer on its own: from a perturbed start, all four at once.
    let m =
        cqhb_joint::manifold::StiefelProduct::new(vec![
            cqhb_joint::manifold::Stiefel::new(kp, k)
                .unwrap();
            4
        ]);
    let g: Vec<Mat<f64>> = (0..4).map(|_| gaussian(&mut rng, kp, k)).collect();
    let x0 = m
        .retract(
            &x,
            &m.project(&x, &g),
            0.05,
            cqhb_joint::manifold::Retraction::Qr,
        )
        .unwrap();
    let mut params = tight(k);
    params.optimizer.max_iterations = 20_000;
    let (y, info) = couple_from(&shapes, &couplings, &params, x0).unwrap();
    assert!(info.initial_coupling_residual.iter().all(|&r| r > 1e-3));
    check(&y, &info, 1e-5);
}

/// For $\mu\to\infty$ the optimum approaches the Procrustes solution. With
/// orthonormal rows ($R^\top R = cI$) Procrustes is the exact residual minimizer.
#[test]
fn large_mu_approaches_procrustes() {
    let (kp, k, l) = (12, 6, 30);
    let mut rng = Rng::new(5);
    let rows0 = stiefel(&mut rng, l, kp);
    let o = stiefel(&mut rng, kp, kp);
    let noise = gaussian(&mut rng, l, kp);
    let rows1 = Mat::from_fn(l, kp, |i, j| mul(&rows0, &o)[(i, j)] + 0.3 * noise[(i, j)]);
    let rows1 = rows1.qr().compute_thin_Q();
    let shapes = [
        ShapeSpectrum::new(random_evals(&mut rng, kp)),
        ShapeSpectrum::new(random_evals(&mut rng, kp)),
    ];
    let couplings = [Coupling::new(0, 1, rows0.clone(), rows1.clone())];
    let cqhb_joint::procrustes::Procrustes {
        a: pa,
        b: pb,
        singular_values: sigma,
    } = procrustes(rows0.as_ref(), rows1.as_ref(), k).unwrap();
    assert!(sigma.windows(2).all(|w| w[0] >= w[1]));
    let r_proc = coupling_residual(
        rows0.as_ref(),
        pa.as_ref(),
        rows1.as_ref(),
        pb.as_ref(),
        None,
    );
    // The Procrustes start is the μ → ∞ answer itself.
    let mut gaps = Vec::new();
    for mu in [1.0, 1e1, 1e2, 1e3, 1e4] {
        let mut params = CoupleParams::new(k);
        params.mu = mu;
        params.init = Init::Procrustes;
        params.optimizer.max_iterations = 20_000;
        let (_, info) = couple(&shapes, &couplings, &params).unwrap();
        assert!((info.initial_coupling_residual[0] - r_proc).abs() < 1e-12 * r_proc.max(1.0));
        let r = info.coupling_residual[0];
        assert!(
            r >= r_proc * (1.0 - 1e-9),
            "mu={mu}: {r} < Procrustes {r_proc}"
        );
        gaps.push(r - r_proc);
    }
    assert!(gaps.windows(2).all(|w| w[1] <= w[0] + 1e-9), "{gaps:?}");
    assert!(gaps[0] > 1e-3 * r_proc, "{gaps:?}");
    assert!(gaps[4] < 1e-5 * r_proc, "{gaps:?} vs {r_proc}");
}

#[test]
fn eq17_fixes_sign_flips() {
    let (kp, k, l) = (10, 7, 12);
    let mut rng = Rng::new(6);
    let rows0 = gaussian(&mut rng, l, kp);
    let signs: Vec<f64> = (0..kp)
        .map(|_| if rng.uniform() < 0.5 { -1.0 } else { 1.0 })
        .collect();
    let noise = gaussian(&mut rng, l, kp);
    let rows1 = Mat::from_fn(l, kp, |i, j| signs[j] * rows0[(i, j)] + 0.1 * noise[(i, j)]);
    let rows2 = Mat::from_fn(l, kp, |i, j| -rows1[(i, j)]);
    let shapes: Vec<ShapeSpectrum> = (0..3)
        .map(|_| ShapeSpectrum::new(random_evals(&mut Rng::new(1), kp)))
        .collect();
    // Shape 2 is reached from shape 1 (edge oriented 2 → 1).
    let couplings = [
        Coupling::new(0, 1, rows0, rows1.clone()),
        Coupling::new(2, 1, rows2, rows1),
    ];
    // Distinct eigenvalues: the cluster variant is eq. 17 itself.
    for tol in [None, Some(1e-3)] {
        let x = sign_init(&shapes, &couplings, k, tol);
        assert_eq!(x[0], Mat::<f64>::identity(kp, k));
        for j in 0..k {
            for i in 0..kp {
                let want = if i == j { signs[j] } else { 0.0 };
                assert_eq!(x[1][(i, j)], want);
                assert_eq!(x[2][(i, j)], -want);
            }
        }
    }
}

/// With repeated eigenvalues the cluster rotations of the start undo the
/// rotation exactly; pure eq. 17 (signs only) starts with a large residual.
#[test]
fn cluster_init_undoes_rotations_in_eigenspaces() {
    let blocks = [1, 3, 2, 4];
    let kp: usize = blocks.iter().sum();
    let mut rng = Rng::new(15);
    let rows0 = gaussian(&mut rng, 12, kp);
    let r = block_orthogonal(&mut rng, &blocks);
    let rows1 = mul(&rows0, &r);
    let shapes = [
        ShapeSpectrum::new(block_evals(&blocks)),
        ShapeSpectrum::new(block_evals(&blocks)),
    ];
    let couplings = [Coupling::new(0, 1, rows0.clone(), rows1.clone())];
    let k = 8;
    let res = |x: &[Mat<f64>]| {
        relative_coupling_residual(
            rows0.as_ref(),
            x[0].as_ref(),
            rows1.as_ref(),
            x[1].as_ref(),
            None,
        )
    };
    let clustered = sign_init(&shapes, &couplings, k, Some(1e-3));
    assert!(res(&clustered) < 1e-12);
    assert!(clustered.iter().all(|a| orth_error(a) < 1e-12));
    let signs_only = sign_init(&shapes, &couplings, k, None);
    assert!(res(&signs_only) > 0.1);
}

#[test]
fn default_normalization_is_scale_invariant() {
    // Scaling a mesh by s multiplies λ by 1/s² and D-orthonormal eigenvector
    // values by 1/s; more or fewer points change l. Powers of two keep it exact.
    let (kp, k, l) = (16, 10, 12);
    let mut rng = Rng::new(7);
    let ev0 = random_evals(&mut rng, kp);
    let ev1 = random_evals(&mut rng, kp);
    let rows0 = gaussian(&mut rng, l, kp);
    let rows1 = gaussian(&mut rng, l, kp);
    let solve = |c0: f64, d0: f64, c1: f64, d1: f64| {
        let shapes = [
            ShapeSpectrum::new(ev0.iter().map(|v| c0 * v).collect()),
            ShapeSpectrum::new(ev1.iter().map(|v| c1 * v).collect()),
        ];
        let s0 = Mat::from_fn(l, kp, |i, j| d0 * rows0[(i, j)]);
        let s1 = Mat::from_fn(l, kp, |i, j| d1 * rows1[(i, j)]);
        couple(&shapes, &[Coupling::new(0, 1, s0, s1)], &tight(k)).unwrap()
    };
    let (xa, ia) = solve(1.0, 1.0, 1.0, 1.0);
    let (xb, ib) = solve(1024.0, 0.125, 1.0 / 64.0, 8.0);
    assert_eq!(xa, xb);
    assert_eq!(ia.optimizer.objective_trace, ib.optimizer.objective_trace);
    // Duplicating every correspondence (l → 2l) leaves the normalized problem unchanged.
    let shapes = [
        ShapeSpectrum::new(ev0.clone()),
        ShapeSpectrum::new(ev1.clone()),
    ];
    let dup = |m: &Mat<f64>| Mat::from_fn(2 * l, kp, |i, j| m[(i % l, j)]);
    let (xc, ic) = couple(
        &shapes,
        &[Coupling::new(0, 1, dup(&rows0), dup(&rows1))],
        &tight(k),
    )
    .unwrap();
    let (fa, fc) = (
        ia.optimizer.objective_trace[0],
        ic.optimizer.objective_trace[0],
    );
    assert!((fa - fc).abs() < 1e-13 * fa);
    assert!((ia.optimizer.final_objective - ic.optimizer.final_objective).abs() < 1e-8 * fa);
    for s in 0..2 {
        assert!(common::dist(&xa[s], &xc[s]) < 1e-3);
    }
}

#[test]
fn accepted_steps_never_increase_the_objective() {
    let (kp, k, l) = (20, 12, 15);
    for seed in 0..4 {
        let mut rng = Rng::new(1000 + seed);
        let shapes = [
            ShapeSpectrum::new(random_evals(&mut rng, kp)),
            ShapeSpectrum::new(random_evals(&mut rng, kp)),
        ];
        let mut c = Coupling::new(0, 1, gaussian(&mut rng, l, kp), gaussian(&mut rng, l, kp));
        c.weights = Some((0..k).map(|i| 1.0 / (1.0 + 0.2 * i as f64)).collect());
        for (method, penalty) in [
            (Method::Lbfgs, Penalty::Ordered),
            (Method::Lbfgs, Penalty::Off),
            (Method::GradientDescent, Penalty::Ordered),
        ] {
            let mut params = CoupleParams::new(k);
            params.mu = 10.0;
            params.penalty = penalty;
            params.optimizer.method = method;
            let (x, info) = match couple(&shapes, std::slice::from_ref(&c), &params) {
                Ok(r) => r,
                // l < k' makes these slow; a run out of budget is checked all the same.
                Err(JointError::NotConverged { best, info }) => (best, *info),
                Err(e) => panic!("{method:?} {penalty:?}: {e}"),
            };
            assert_monotone(&info.optimizer.objective_trace);
            assert!(info.final_terms.total() <= info.initial_terms.total());
            assert!(info.optimizer.feasibility_error < 1e-12);
            assert!(x.iter().all(|a| orth_error(a) < 1e-12));
        }
    }
}

#[test]
fn non_convergence_is_an_error_carrying_the_best_point() {
    let (kp, k, l) = (20, 12, 15);
    let mut rng = Rng::new(8);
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
    let mut params = CoupleParams::new(k);
    params.mu = 10.0;
    // Four outer steps of the trust region (the default): here the first
    // two are rejected (the radius shrinks), two are accepted.
    params.optimizer.max_iterations = 4;
    match couple(&shapes, &couplings, &params) {
        Err(JointError::NotConverged { best, info }) => {
            assert_eq!(info.optimizer.stop_reason, StopReason::MaxIterations);
            assert_eq!(best.len(), 2);
            assert!(info.final_terms.total() < info.initial_terms.total());
            assert!(best.iter().all(|a| orth_error(a) < 1e-12));
        }
        other => panic!("expected NotConverged, got {other:?}"),
    }
}

#[test]
fn band_wise_solution_is_block_diagonal_and_coupled() {
    // Bands of 4 aligned with the degenerate blocks.
    let blocks = [1, 3, 2, 2, 4];
    let kp: usize = blocks.iter().sum();
    let mut rng = Rng::new(9);
    let evals = block_evals(&blocks);
    let rows0 = gaussian(&mut rng, 3, kp);
    let r = block_orthogonal(&mut rng, &blocks);
    let rows1 = mul(&rows0, &r);
    let shapes = [ShapeSpectrum::new(evals.clone()), ShapeSpectrum::new(evals)];
    let couplings = [Coupling::new(0, 1, rows0.clone(), rows1.clone())];
    let (x, infos) = couple_bands(&shapes, &couplings, 4, &tight(12)).unwrap();
    assert_eq!(infos.len(), 3);
    for a in &x {
        assert_eq!((a.nrows(), a.ncols()), (12, 12));
        assert!(orth_error(a) < 1e-12);
        for j in 0..12 {
            for i in 0..12 {
                if i / 4 != j / 4 {
                    assert_eq!(a[(i, j)], 0.0);
                }
            }
        }
    }
    let rel = relative_coupling_residual(
        rows0.as_ref(),
        x[0].as_ref(),
        rows1.as_ref(),
        x[1].as_ref(),
        None,
    );
    assert!(rel < 1e-6, "{rel:e}");
    assert!(matches!(
        couple_bands(&shapes, &couplings, 5, &tight(12)),
        Err(JointError::InvalidParams(_))
    ));
}

#[test]
fn diagnostics_match_their_definitions() {
    let mut rng = Rng::new(12);
    let (n, kp, k) = (30, 8, 5);
    let evals = random_evals(&mut rng, kp);
    let a = stiefel(&mut rng, kp, k);
    let m = mul(
        &mul(
            &a.transpose().to_owned(),
            &Mat::from_fn(kp, kp, |i, j| if i == j { evals[i] } else { 0.0 }),
        ),
        &a,
    );
    let (mut off, mut dg) = (0.0, 0.0);
    for j in 0..k {
        for i in 0..k {
            if i == j {
                dg += m[(i, j)].powi(2)
            } else {
                off += m[(i, j)].powi(2)
            }
        }
    }
    assert!((off_diagonal_ratio(&evals, a.as_ref()) - (off / dg).sqrt()).abs() < 1e-14);
    let phi = gaussian(&mut rng, n, kp);
    let basis = coupled_basis(phi.as_ref(), a.as_ref());
    assert_eq!((basis.nrows(), basis.ncols()), (n, k));
    assert!(common::dist(&basis, &mul(&phi, &a)) < 1e-13);
    // Residual with weights: scale column j by v_j.
    let (r0, r1) = (gaussian(&mut rng, 4, kp), gaussian(&mut rng, 4, kp));
    let b = stiefel(&mut rng, kp, k);
    let v: Vec<f64> = (0..k).map(|i| 1.0 + i as f64).collect();
    let e = &mul(&r0, &a) - &mul(&r1, &b);
    let want = Mat::from_fn(4, k, |i, j| e[(i, j)] * v[j]).norm_l2();
    assert!(
        (coupling_residual(r0.as_ref(), a.as_ref(), r1.as_ref(), b.as_ref(), Some(&v)) - want)
            .abs()
            < 1e-13 * want
    );
}

#[test]
fn invalid_input_is_reported_by_index() {
    let mut rng = Rng::new(13);
    let good = ShapeSpectrum::new(random_evals(&mut rng, 6));
    let rows = gaussian(&mut rng, 4, 6);
    let p = CoupleParams::new(3);
    let c = |s, t, a: Mat<f64>, b: Mat<f64>| Coupling::new(s, t, a, b);
    assert!(matches!(couple(&[], &[], &p), Err(JointError::NoShapes)));
    assert!(matches!(
        couple(std::slice::from_ref(&good), &[], &CoupleParams::new(7)),
        Err(JointError::TooFewEigenvalues {
            shape: 0,
            k: 7,
            k_prime: 6
        })
    ));
    let mut bad = good.clone();
    bad.evals[2] = f64::NAN;
    assert!(matches!(
        couple(&[good.clone(), bad], &[], &p),
        Err(JointError::NonFiniteEigenvalue {
            shape: 1,
            index: 2,
            ..
        })
    ));
    let two = [good.clone(), good.clone()];
    assert!(matches!(
        couple(&two, &[c(0, 2, rows.clone(), rows.clone())], &p),
        Err(JointError::ShapeIndex {
            coupling: 0,
            shape: 2,
            ..
        })
    ));
    assert!(matches!(
        couple(&two, &[c(1, 1, rows.clone(), rows.clone())], &p),
        Err(JointError::SelfCoupling { .. })
    ));
    assert!(matches!(
        couple(&two, &[c(0, 1, rows.clone(), gaussian(&mut rng, 4, 5))], &p),
        Err(JointError::CouplingColumns {
            side: Side::Target,
            expected: 6,
            got: 5,
            ..
        })
    ));
    assert!(matches!(
        couple(&two, &[c(0, 1, rows.clone(), gaussian(&mut rng, 3, 6))], &p),
        Err(JointError::CouplingRows { .. })
    ));
    let mut nan = rows.clone();
    nan[(1, 4)] = f64::INFINITY;
    assert!(matches!(
        couple(&two, &[c(0, 1, nan, rows.clone())], &p),
        Err(JointError::NonFiniteCoupling {
            side: Side::Source,
            row: 1,
            col: 4,
            ..
        })
    ));
    let mut w = c(0, 1, rows.clone(), rows.clone());
    w.weights = Some(vec![1.0; 2]);
    assert!(matches!(
        couple(&two, &[w], &p),
        Err(JointError::BadWeights { .. })
    ));
    let mut neg = p;
    neg.mu = -1.0;
    assert!(matches!(
        couple(&two, &[], &neg),
        Err(JointError::InvalidParams(_))
    ));
    assert!(matches!(
        couple(&[ShapeSpectrum::new(vec![0.0; 6])], &[], &p),
        Err(JointError::ZeroSpectrum { shape: 0 })
    ));
    assert!(matches!(
        couple(&two, &[c(0, 1, Mat::zeros(4, 6), Mat::zeros(4, 6))], &p),
        Err(JointError::ZeroCouplingEnergy { coupling: 0 })
    ));
    assert!(matches!(
        couple_from(&two, &[], &p, vec![Mat::identity(6, 3)]),
        Err(JointError::BadStart { .. })
    ));
    let from = Coupling::from_correspondences(0, 1, rows.as_ref(), &[3, 0], rows.as_ref(), &[1, 2])
        .unwrap();
    assert_eq!(from.rows_source[(0, 5)], rows[(3, 5)]);
    assert_eq!(from.rows_target[(1, 0)], rows[(2, 0)]);
    assert!(
        Coupling::from_correspondences(0, 1, rows.as_ref(), &[4], rows.as_ref(), &[0]).is_err()
    );
}

/// A weight so large that the gradient's squared entries overflow (issue
/// #15: `--mu 1e160` came back "converged" after 0 iterations with the
/// uncoupled start): every method refuses the start instead.
#[test]
fn overflowing_mu_is_refused_not_converged() {
    let (kp, k, l) = (12, 6, 30);
    let mut rng = Rng::new(7);
    let rows0 = gaussian(&mut rng, l, kp);
    let rows1 = gaussian(&mut rng, l, kp);
    let shapes = [
        ShapeSpectrum::new(random_evals(&mut rng, kp)),
        ShapeSpectrum::new(random_evals(&mut rng, kp)),
    ];
    let couplings = [Coupling::new(0, 1, rows0, rows1)];
    for method in [
        cqhb_joint::optimize::Method::TrustRegion,
        cqhb_joint::optimize::Method::Lbfgs,
        cqhb_joint::optimize::Method::GradientDescent,
    ] {
        for mu in [1e155, 1e160, 1e300] {
            let mut params = CoupleParams::new(k);
            params.mu = mu;
            params.optimizer.method = method;
            match couple(&shapes, &couplings, &params) {
                Err(cqhb_joint::JointError::Optimize(
                    cqhb_joint::optimize::OptimizeError::NonFiniteStart { value },
                )) => assert!(
                    value.is_finite() && value > 1e150,
                    "{method:?} {mu}: {value}"
                ),
                other => panic!("{method:?}, mu = {mu}: expected NonFiniteStart, got {other:?}"),
            }
        }
    }
    // An ordinary large weight still converges.
    let mut params = CoupleParams::new(k);
    params.mu = 1e6;
    params.optimizer.max_iterations = 20_000;
    assert!(couple(&shapes, &couplings, &params).is_ok());
}

/// Issue #15: a 1 × 1 (or any diagonal) $A^\top\Lambda A$ with a zero
/// diagonal — one coupled function, the constant, on a single triangle —
/// gave an off/diag ratio of NaN; it has no off-diagonal mass, so 0.
#[test]
fn diagonal_matrices_have_zero_ratio_even_with_zero_diagonal() {
    use cqhb_joint::diagnostics::{matrix_off_diagonal_ratio, off_diagonal_ratio};
    let a = Mat::from_fn(3, 1, |i, _| if i == 0 { 1.0 } else { 0.0 });
    assert_eq!(off_diagonal_ratio(&[0.0, 1.0, 3.0], a.as_ref()), 0.0);
    assert_eq!(
        matrix_off_diagonal_ratio(Mat::<f64>::zeros(2, 2).as_ref()),
        0.0
    );
    let m = Mat::from_fn(2, 2, |i, j| if i == j { 0.0 } else { 1.0 });
    assert_eq!(matrix_off_diagonal_ratio(m.as_ref()), f64::INFINITY);
}
