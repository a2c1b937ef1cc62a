//! Finite-difference checks of every gradient of METHOD.md §3:
//!
//! - $\nabla_A \lVert M - \Lambda_k\rVert_F^2 = 4\Lambda A(M - \Lambda_k)$ (eq. 11),
//! - $\nabla_A \operatorname{off}(M) = 4\Lambda A(M - \operatorname{Diag} M)$ (eq. 9),
//! - $\nabla_{A,B}\,\mu\lVert(P\bar\Phi A - Q\bar\Psi B)V\rVert_F^2 = \pm 2\mu (\cdot)^\top E V^2$,
//!
//! each alone and all together for three shapes, at random Stiefel points,
//! eigenvalues, eigenvector rows and weights (proptest over seeds and sizes).
//! Central differences entry by entry; relative Frobenius error < 1e-6.

#![allow(clippy::unwrap_used)] // Tests may unwrap.
mod common;

use common::{gaussian, random_evals, stiefel};
use cqhb_joint::manifold::Retraction;
use cqhb_joint::{
    Cost, CoupledProblem, Coupling, CouplingScaling, EigenvalueScaling, Penalty, ShapeSpectrum,
};
use cqhb_mesh::synthetic::Rng;
use faer::Mat;
use proptest::prelude::*;

/// ‖G_fd − G‖_F / ‖G‖_F for the Euclidean gradient of `cost` at `x`.
fn fd_error(cost: &impl Cost, x: &[Mat<f64>]) -> f64 {
    let mut grad: Vec<Mat<f64>> = x.iter().map(|a| Mat::zeros(a.nrows(), a.ncols())).collect();
    let f0 = cost.value_and_gradient(x, &mut grad);
    assert!((f0 - cost.value(x)).abs() <= 1e-12 * f0.abs().max(1.0));
    let h = 1e-5;
    let mut num = 0.0;
    let mut den = 0.0;
    let mut xp = x.to_vec();
    for s in 0..x.len() {
        for j in 0..x[s].ncols() {
            for i in 0..x[s].nrows() {
                let orig = x[s][(i, j)];
                xp[s][(i, j)] = orig + h;
                let fp = cost.value(&xp);
                xp[s][(i, j)] = orig - h;
                let fm = cost.value(&xp);
                xp[s][(i, j)] = orig;
                let fd = (fp - fm) / (2.0 * h);
                num += (fd - grad[s][(i, j)]).powi(2);
                den += grad[s][(i, j)].powi(2);
            }
        }
    }
    // A vanishing gradient (k' = 1, λ = 0) is checked absolutely.
    if den == 0.0 {
        num.sqrt()
    } else {
        (num / den).sqrt()
    }
}

fn penalty_problem(
    seed: u64,
    kp: usize,
    k: usize,
    penalty: Penalty,
    scaling: EigenvalueScaling,
) -> (CoupledProblem, Vec<Mat<f64>>) {
    let mut rng = Rng::new(seed);
    let evals = random_evals(&mut rng, kp)
        .into_iter()
        .map(|v| 3.7 * v + 0.5)
        .collect();
    let shapes = [ShapeSpectrum::new(evals)];
    let p = CoupledProblem::new(
        &shapes,
        &[],
        k,
        1.0,
        penalty,
        scaling,
        CouplingScaling::Energy,
    )
    .unwrap();
    (p, vec![stiefel(&mut rng, kp, k)])
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn ordered_penalty_gradient(seed in any::<u64>(), kp in 1usize..14, kfrac in 0.0..1.0f64) {
        let k = 1 + ((kp - 1) as f64 * kfrac) as usize;
        for scaling in [EigenvalueScaling::Raw, EigenvalueScaling::Largest] {
            let (p, x) = penalty_problem(seed, kp, k, Penalty::Ordered, scaling);
            let e = fd_error(&p, &x);
            prop_assert!(e < 1e-6, "{:?} k'={} k={}: {:e}", scaling, kp, k, e);
        }
    }

    #[test]
    fn off_penalty_gradient(seed in any::<u64>(), kp in 2usize..14, kfrac in 0.0..1.0f64) {
        let k = 2 + ((kp - 2) as f64 * kfrac) as usize;
        let (p, x) = penalty_problem(seed, kp, k, Penalty::Off, EigenvalueScaling::Raw);
        let e = fd_error(&p, &x);
        prop_assert!(e < 1e-6, "k'={} k={}: {:e}", kp, k, e);
    }

    #[test]
    fn coupling_gradient(
        seed in any::<u64>(),
        ks in 1usize..8,
        extra_s in 0usize..5,
        extra_t in 0usize..5,
        l in 1usize..12,
        weighted in any::<bool>(),
        mu in 0.01..100.0f64,
    ) {
        // Zero eigenvalues with raw scaling switch the penalties off, leaving
        // the coupling term alone.
        let mut rng = Rng::new(seed);
        let (kps, kpt) = (ks + extra_s, ks + extra_t);
        let shapes = [ShapeSpectrum::new(vec![0.0; kps]), ShapeSpectrum::new(vec![0.0; kpt])];
        let mut c = Coupling::new(0, 1, gaussian(&mut rng, l, kps), gaussian(&mut rng, l, kpt));
        if weighted {
            c.weights = Some((0..ks).map(|_| rng.uniform_in(0.1, 2.0)).collect());
        }
        for scaling in [CouplingScaling::Raw, CouplingScaling::Energy] {
            let p = CoupledProblem::new(
                &shapes, std::slice::from_ref(&c), ks, mu, Penalty::Ordered,
                EigenvalueScaling::Raw, scaling,
            ).unwrap();
            let x = vec![stiefel(&mut rng, kps, ks), stiefel(&mut rng, kpt, ks)];
            prop_assert!(p.terms(&x).penalties.iter().all(|&v| v == 0.0));
            let e = fd_error(&p, &x);
            prop_assert!(e < 1e-6, "{:?}: {:e}", scaling, e);
        }
    }

    #[test]
    fn full_three_shape_gradient(seed in any::<u64>(), k in 1usize..6, l in 2usize..10, off in any::<bool>()) {
        let mut rng = Rng::new(seed);
        let kps = [k + 2, k + 3, k + 1];
        let shapes: Vec<ShapeSpectrum> =
            kps.iter().map(|&kp| ShapeSpectrum::new(random_evals(&mut rng, kp))).collect();
        let couplings: Vec<Coupling> = [(0, 1), (1, 2), (2, 0)]
            .iter()
            .map(|&(s, t)| {
                let mut c = Coupling::new(s, t, gaussian(&mut rng, l, kps[s]), gaussian(&mut rng, l, kps[t]));
                c.weights = Some((0..k).map(|i| 1.0 / (1.0 + i as f64)).collect());
                c
            })
            .collect();
        let penalty = if off && k > 1 { Penalty::Off } else { Penalty::Ordered };
        let p = CoupledProblem::new(
            &shapes, &couplings, k, 2.5, penalty,
            EigenvalueScaling::Largest, CouplingScaling::Energy,
        ).unwrap();
        let x: Vec<Mat<f64>> = kps.iter().map(|&kp| stiefel(&mut rng, kp, k)).collect();
        let e = fd_error(&p, &x);
        prop_assert!(e < 1e-6, "{:e}", e);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// The flat Hessian product (cached products of the point, stacked
    /// coupling rows, transposed operands) equals the matrix one
    /// (`hessian_vector`, checked against finite differences in
    /// tests/trust_region.rs) at alternating points, so a stale cache shows.
    #[test]
    fn flat_hessian_matches_matrix_hessian(
        seed in any::<u64>(), k in 1usize..7, l in 1usize..12, off in any::<bool>(), weighted in any::<bool>(),
    ) {
        let mut rng = Rng::new(seed);
        let kps = [k + 3, k + 1, k + 5];
        let shapes: Vec<ShapeSpectrum> =
            kps.iter().map(|&kp| ShapeSpectrum::new(random_evals(&mut rng, kp))).collect();
        let couplings: Vec<Coupling> = [(0, 1), (2, 1), (0, 2)]
            .iter()
            .map(|&(s, t)| {
                let mut c = Coupling::new(s, t, gaussian(&mut rng, l, kps[s]), gaussian(&mut rng, l, kps[t]));
                if weighted {
                    c.weights = Some((0..k).map(|i| 0.5 + i as f64).collect());
                }
                c
            })
            .collect();
        let penalty = if off && k > 1 { Penalty::Off } else { Penalty::Ordered };
        let p = CoupledProblem::new(
            &shapes, &couplings, k, 1.7, penalty,
            EigenvalueScaling::Largest, CouplingScaling::Energy,
        ).unwrap();
        let points: Vec<Vec<Mat<f64>>> = (0..2)
            .map(|_| kps.iter().map(|&kp| stiefel(&mut rng, kp, k)).collect())
            .collect();
        for round in 0..4 {
            let x = &points[round % 2];
            let xi: Vec<Mat<f64>> = kps.iter().map(|&kp| gaussian(&mut rng, kp, k)).collect();
            let mut expect: Vec<Mat<f64>> = kps.iter().map(|&kp| Mat::zeros(kp, k)).collect();
            prop_assert!(p.hessian_vector(x, &xi, &mut expect));
            let flat_xi: Vec<f64> = xi.iter().flat_map(|m| (0..k).flat_map(move |j| m.col_as_slice(j).to_vec())).collect();
            let mut out = vec![f64::NAN; flat_xi.len()];
            prop_assert!(p.hessian_vector_flat(x, &flat_xi, &mut out));
            let mut offset = 0;
            for e in &expect {
                let scale = (0..k).flat_map(|j| e.col_as_slice(j).to_vec()).fold(1.0_f64, |m, v| m.max(v.abs()));
                for j in 0..k {
                    for (i, v) in e.col_as_slice(j).iter().enumerate() {
                        let got = out[offset + j * e.nrows() + i];
                        prop_assert!((got - v).abs() <= 1e-12 * scale, "round {}: {} vs {}", round, got, v);
                    }
                }
                offset += e.nrows() * k;
            }
        }
    }
}

/// The Riemannian gradient $\Pi_A(\nabla f)$ gives the derivative along a
/// retraction curve: $\frac{d}{dt} f(R_A(t\xi))|_{t=0} = \langle\operatorname{grad} f, \xi\rangle$.
#[test]
fn riemannian_gradient_along_retraction_curves() {
    let mut rng = Rng::new(77);
    let (k, l) = (5, 8);
    let kps = [9, 7];
    let shapes: Vec<ShapeSpectrum> = kps
        .iter()
        .map(|&kp| ShapeSpectrum::new(random_evals(&mut rng, kp)))
        .collect();
    let couplings = [Coupling::new(
        0,
        1,
        gaussian(&mut rng, l, 9),
        gaussian(&mut rng, l, 7),
    )];
    let p = CoupledProblem::new(
        &shapes,
        &couplings,
        k,
        1.0,
        Penalty::Ordered,
        EigenvalueScaling::Largest,
        CouplingScaling::Energy,
    )
    .unwrap();
    let m = p.manifold();
    let x: Vec<Mat<f64>> = kps.iter().map(|&kp| stiefel(&mut rng, kp, k)).collect();
    let mut eg: Vec<Mat<f64>> = x.iter().map(|a| Mat::zeros(a.nrows(), a.ncols())).collect();
    p.value_and_gradient(&x, &mut eg);
    let grad = m.project(&x, &eg);
    for retraction in [Retraction::Qr, Retraction::Polar] {
        let g: Vec<Mat<f64>> = kps.iter().map(|&kp| gaussian(&mut rng, kp, k)).collect();
        let xi = m.project(&x, &g);
        let h = 1e-5;
        let fp = p.value(&m.retract(&x, &xi, h, retraction).unwrap());
        let fm = p.value(&m.retract(&x, &xi, -h, retraction).unwrap());
        let fd = (fp - fm) / (2.0 * h);
        let an = m.inner(&grad, &xi);
        assert!(
            (fd - an).abs() < 1e-6 * m.norm(&grad) * m.norm(&xi),
            "{retraction:?}: {fd} vs {an}"
        );
    }
}
