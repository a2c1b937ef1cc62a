//! Coupling by corresponding functions ([`Coupling::from_functions`]):
//! delta functions reproduce the point coupling, indicators give it scaled
//! by the mass, sparse and diagonal masses agree, errors name the side.

#![allow(clippy::unwrap_used)] // Tests may unwrap.
mod common;

use common::{gaussian, random_evals};
use cqhb_joint::diagnostics::{coupling_residual, relative_coupling_residual};
use cqhb_joint::{CoupleParams, Coupling, JointError, Mass, ShapeSpectrum, Side, couple};
use cqhb_mesh::synthetic::Rng;
use faer::Mat;
use faer::sparse::{SparseColMat, Triplet};

fn max_diff(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    assert_eq!((a.nrows(), a.ncols()), (b.nrows(), b.ncols()));
    (0..a.ncols())
        .flat_map(|j| (0..a.nrows()).map(move |i| (i, j)))
        .map(|(i, j)| (a[(i, j)] - b[(i, j)]).abs())
        .fold(0.0, f64::max)
}

/// `q` columns: column `c` is `scale(v)` at vertex `v = idx[c]`, zero elsewhere.
fn spikes(n: usize, idx: &[usize], scale: impl Fn(usize) -> f64) -> Mat<f64> {
    Mat::from_fn(
        n,
        idx.len(),
        |i, c| if i == idx[c] { scale(i) } else { 0.0 },
    )
}

#[test]
fn delta_functions_reproduce_the_point_coupling() {
    let mut rng = Rng::new(31);
    let (n0, n1, kp, k) = (60, 50, 12, 8);
    let evecs0 = gaussian(&mut rng, n0, kp);
    let evecs1 = gaussian(&mut rng, n1, kp);
    let d0: Vec<f64> = (0..n0).map(|_| 0.5 + rng.uniform()).collect();
    let d1: Vec<f64> = (0..n1).map(|_| 0.5 + rng.uniform()).collect();
    let idx0: Vec<usize> = (0..15).map(|i| (i * 7) % n0).collect();
    let idx1: Vec<usize> = (0..15).map(|i| (i * 3 + 1) % n1).collect();
    let points =
        Coupling::from_correspondences(0, 1, evecs0.as_ref(), &idx0, evecs1.as_ref(), &idx1)
            .unwrap();
    // f = e_v / d_v: ⟨f, φ⟩_D = φ(v).
    let f = spikes(n0, &idx0, |v| 1.0 / d0[v]);
    let g = spikes(n1, &idx1, |v| 1.0 / d1[v]);
    let functions = Coupling::from_functions(
        0,
        1,
        evecs0.as_ref(),
        Mass::Diagonal(&d0),
        f.as_ref(),
        evecs1.as_ref(),
        Mass::Diagonal(&d1),
        g.as_ref(),
    )
    .unwrap();
    assert!(max_diff(&points.rows_source, &functions.rows_source) < 1e-14);
    assert!(max_diff(&points.rows_target, &functions.rows_target) < 1e-14);

    // The identity case: one shape against itself (same eigenvectors and
    // mass): the separate eigenbases are exactly coupled.
    let shapes = [
        ShapeSpectrum::new(random_evals(&mut rng, kp)),
        ShapeSpectrum::new(random_evals(&mut rng, kp)),
    ];
    let same = Coupling::from_functions(
        0,
        1,
        evecs0.as_ref(),
        Mass::Diagonal(&d0),
        f.as_ref(),
        evecs0.as_ref(),
        Mass::Diagonal(&d0),
        f.as_ref(),
    )
    .unwrap();
    let shapes = [shapes[0].clone(), shapes[0].clone()];
    let (x, info) = couple(&shapes, &[same], &CoupleParams::new(k)).unwrap();
    assert_eq!(info.optimizer.iterations, 0);
    assert_eq!(info.coupling_residual, vec![0.0]);
    assert_eq!(x[0], Mat::<f64>::identity(kp, k));
}

/// Indicators e_v give the point rows times d_v; with a uniform mass the
/// (energy-normalized) coupled problem is the point problem itself.
#[test]
fn indicator_functions_equal_the_point_coupling_scaled_by_the_mass() {
    let mut rng = Rng::new(32);
    let (n, kp, k) = (40, 10, 6);
    let evecs0 = gaussian(&mut rng, n, kp);
    let evecs1 = gaussian(&mut rng, n, kp);
    let idx: Vec<usize> = (0..12).map(|i| (i * 5 + 2) % n).collect();
    let points =
        Coupling::from_correspondences(0, 1, evecs0.as_ref(), &idx, evecs1.as_ref(), &idx).unwrap();
    let d: Vec<f64> = (0..n).map(|_| 0.5 + rng.uniform()).collect();
    let ind = spikes(n, &idx, |_| 1.0);
    let c = Coupling::from_functions(
        0,
        1,
        evecs0.as_ref(),
        Mass::Diagonal(&d),
        ind.as_ref(),
        evecs1.as_ref(),
        Mass::Diagonal(&d),
        ind.as_ref(),
    )
    .unwrap();
    for r in 0..idx.len() {
        for j in 0..kp {
            let want = d[idx[r]] * points.rows_source[(r, j)];
            assert!((c.rows_source[(r, j)] - want).abs() < 1e-14);
        }
    }
    // Uniform mass 1/4: rows scaled by 1/4, which the energy scaling removes.
    let uniform = vec![0.25; n];
    let c = Coupling::from_functions(
        0,
        1,
        evecs0.as_ref(),
        Mass::Diagonal(&uniform),
        ind.as_ref(),
        evecs1.as_ref(),
        Mass::Diagonal(&uniform),
        ind.as_ref(),
    )
    .unwrap();
    let shapes = [
        ShapeSpectrum::new(random_evals(&mut rng, kp)),
        ShapeSpectrum::new(random_evals(&mut rng, kp)),
    ];
    let (xp, ip) = couple(
        &shapes,
        std::slice::from_ref(&points),
        &CoupleParams::new(k),
    )
    .unwrap();
    let (xf, inf) = couple(&shapes, std::slice::from_ref(&c), &CoupleParams::new(k)).unwrap();
    for s in 0..2 {
        assert!(max_diff(&xp[s], &xf[s]) < 1e-10);
    }
    assert!((ip.optimizer.final_objective - inf.optimizer.final_objective).abs() < 1e-12);
    // The residual of the function coupling is the point residual / 4.
    let rp = ip.coupling_residual[0];
    assert!((inf.coupling_residual[0] - 0.25 * rp).abs() < 1e-10 * rp);
    // relative_coupling_residual is scale-free and consistent with coupling_residual.
    let rel = |c: &Coupling| {
        relative_coupling_residual(
            c.rows_source.as_ref(),
            xp[0].as_ref(),
            c.rows_target.as_ref(),
            xp[1].as_ref(),
            None,
        )
    };
    assert!((rel(&points) - rel(&c)).abs() < 1e-12);
    let w: Vec<f64> = (0..k).map(|j| 1.0 / (1.0 + j as f64)).collect();
    let abs = coupling_residual(
        points.rows_source.as_ref(),
        xp[0].as_ref(),
        points.rows_target.as_ref(),
        xp[1].as_ref(),
        Some(&w),
    );
    let fa = &points.rows_source * &xp[0];
    let fb = &points.rows_target * &xp[1];
    let wn = |m: &Mat<f64>| {
        (0..k)
            .map(|j| {
                (0..m.nrows())
                    .map(|i| (w[j] * m[(i, j)]).powi(2))
                    .sum::<f64>()
            })
            .sum::<f64>()
    };
    let scale = (0.5 * (wn(&fa) + wn(&fb))).sqrt();
    let relw = relative_coupling_residual(
        points.rows_source.as_ref(),
        xp[0].as_ref(),
        points.rows_target.as_ref(),
        xp[1].as_ref(),
        Some(&w),
    );
    assert!((relw - abs / scale).abs() < 1e-12 * relw.max(1e-300));
}

#[test]
fn sparse_and_diagonal_masses_agree_and_general_sparse_is_f_t_d_phi() {
    let mut rng = Rng::new(33);
    let (n, kp, q) = (30, 7, 5);
    let evecs = gaussian(&mut rng, n, kp);
    let f = gaussian(&mut rng, n, q);
    let d: Vec<f64> = (0..n).map(|_| 0.5 + rng.uniform()).collect();
    let diag_sparse = SparseColMat::<usize, f64>::try_new_from_triplets(
        n,
        n,
        &(0..n).map(|i| Triplet::new(i, i, d[i])).collect::<Vec<_>>(),
    )
    .unwrap();
    let make = |m: Mass<'_>| {
        Coupling::from_functions(
            0,
            1,
            evecs.as_ref(),
            m,
            f.as_ref(),
            evecs.as_ref(),
            m,
            f.as_ref(),
        )
        .unwrap()
    };
    let a = make(Mass::Diagonal(&d));
    let b = make(Mass::Sparse(diag_sparse.as_ref()));
    assert!(max_diff(&a.rows_source, &b.rows_source) < 1e-13);
    // A tridiagonal symmetric mass against the dense product FᵀDΦ̄.
    let mut triplets = Vec::new();
    let mut dense = Mat::<f64>::zeros(n, n);
    for i in 0..n {
        triplets.push(Triplet::new(i, i, 4.0 + d[i]));
        dense[(i, i)] = 4.0 + d[i];
        if i + 1 < n {
            let v = 0.5 * d[i];
            triplets.push(Triplet::new(i, i + 1, v));
            triplets.push(Triplet::new(i + 1, i, v));
            dense[(i, i + 1)] = v;
            dense[(i + 1, i)] = v;
        }
    }
    let m = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &triplets).unwrap();
    let c = make(Mass::Sparse(m.as_ref()));
    let want = f.transpose() * &dense * &evecs;
    assert_eq!((c.rows_source.nrows(), c.rows_source.ncols()), (q, kp));
    assert!(max_diff(&c.rows_source, &want) < 1e-12);
}

#[test]
fn function_coupling_errors_name_the_side() {
    let mut rng = Rng::new(34);
    let (n, kp) = (20, 6);
    let evecs = gaussian(&mut rng, n, kp);
    let f = gaussian(&mut rng, n, 3);
    let d = vec![1.0; n];
    let short = vec![1.0; n - 1];
    let err = Coupling::from_functions(
        2,
        5,
        evecs.as_ref(),
        Mass::Diagonal(&d),
        f.as_ref(),
        evecs.as_ref(),
        Mass::Diagonal(&short),
        f.as_ref(),
    )
    .unwrap_err();
    match &err {
        JointError::FunctionInput {
            side, shape, what, ..
        } => {
            assert_eq!((*side, *shape), (Side::Target, 5));
            assert!(what.contains("mass"), "{what}");
        }
        e => panic!("{e}"),
    }
    assert!(err.to_string().contains("2 -> 5"), "{err}");
    let mut bad = f.clone();
    bad[(3, 1)] = f64::NAN;
    let err = Coupling::from_functions(
        2,
        5,
        evecs.as_ref(),
        Mass::Diagonal(&d),
        bad.as_ref(),
        evecs.as_ref(),
        Mass::Diagonal(&d),
        f.as_ref(),
    )
    .unwrap_err();
    assert!(
        matches!(&err, JointError::FunctionInput { side: Side::Source, shape: 2, what, .. } if what.contains("(3, 1)")),
        "{err}"
    );
    let g = gaussian(&mut rng, n, 4);
    let err = Coupling::from_functions(
        0,
        1,
        evecs.as_ref(),
        Mass::Diagonal(&d),
        f.as_ref(),
        evecs.as_ref(),
        Mass::Diagonal(&d),
        g.as_ref(),
    )
    .unwrap_err();
    assert!(matches!(err, JointError::FunctionInput { .. }), "{err}");
    let nan_mass = {
        let mut m = d.clone();
        m[7] = f64::INFINITY;
        m
    };
    let err = Coupling::from_functions(
        0,
        1,
        evecs.as_ref(),
        Mass::Diagonal(&nan_mass),
        f.as_ref(),
        evecs.as_ref(),
        Mass::Diagonal(&d),
        f.as_ref(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("mass entry 7"), "{err}");
}
