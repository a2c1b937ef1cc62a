//! The Stiefel manifold: retractions stay on the manifold, the tangent
//! projection is an orthogonal projector.

#![allow(clippy::unwrap_used)] // Tests may unwrap.
mod common;

use common::{gaussian, orth_error, stiefel};
use cqhb_joint::manifold::{Retraction, Stiefel, StiefelProduct};
use cqhb_mesh::synthetic::Rng;
use faer::Mat;

const SIZES: [(usize, usize); 5] = [(1, 1), (5, 1), (7, 7), (40, 20), (60, 15)];

#[test]
fn retraction_keeps_orthonormal_columns() {
    let mut rng = Rng::new(1);
    for (n, p) in SIZES {
        let m = Stiefel::new(n, p).unwrap();
        for retraction in [Retraction::Qr, Retraction::Polar] {
            for &t in &[1e-8, 1e-3, 0.1, 1.0, 10.0, 1e3] {
                let a = stiefel(&mut rng, n, p);
                let xi = m.project(a.as_ref(), gaussian(&mut rng, n, p).as_ref());
                let b = m.retract(a.as_ref(), xi.as_ref(), t, retraction).unwrap();
                let e = orth_error(&b);
                assert!(e < 1e-12, "{retraction:?} {n}x{p} t={t}: {e:e}");
                assert!(m.feasibility_error(b.as_ref()) < 1e-12);
            }
        }
    }
}

#[test]
fn retractions_agree_to_second_order_and_are_centred() {
    let mut rng = Rng::new(2);
    let m = Stiefel::new(30, 10).unwrap();
    let a = stiefel(&mut rng, 30, 10);
    let xi = m.project(a.as_ref(), gaussian(&mut rng, 30, 10).as_ref());
    // R_A(0) = A.
    for r in [Retraction::Qr, Retraction::Polar] {
        let b = m.retract(a.as_ref(), xi.as_ref(), 0.0, r).unwrap();
        assert!(common::dist(&a, &b) < 1e-13);
    }
    // ‖R_A(tξ) − (A + tξ)‖ = O(t²) for both retractions.
    for &t in &[1e-2, 1e-3] {
        for r in [Retraction::Qr, Retraction::Polar] {
            let b = m.retract(a.as_ref(), xi.as_ref(), t, r).unwrap();
            let lin = Mat::from_fn(30, 10, |i, j| a[(i, j)] + t * xi[(i, j)]);
            let d = common::dist(&b, &lin);
            assert!(
                d < 10.0 * t * t * xi.norm_l2().powi(2),
                "{r:?} t={t}: {d:e}"
            );
        }
    }
}

#[test]
fn qr_retraction_has_positive_r_diagonal() {
    // qf(Y) with r_ii > 0 means Qᵀ Y is upper triangular with positive diagonal.
    let mut rng = Rng::new(3);
    let m = Stiefel::new(12, 5).unwrap();
    let a = stiefel(&mut rng, 12, 5);
    let xi = m.project(a.as_ref(), gaussian(&mut rng, 12, 5).as_ref());
    let q = m
        .retract(a.as_ref(), xi.as_ref(), 0.7, Retraction::Qr)
        .unwrap();
    let y = Mat::from_fn(12, 5, |i, j| a[(i, j)] + 0.7 * xi[(i, j)]);
    let r = q.transpose() * &y;
    for j in 0..5 {
        assert!(r[(j, j)] > 0.0);
        for i in j + 1..5 {
            assert!(r[(i, j)].abs() < 1e-12);
        }
    }
}

#[test]
fn projection_is_idempotent_orthogonal_and_tangent() {
    let mut rng = Rng::new(4);
    for (n, p) in SIZES {
        let m = Stiefel::new(n, p).unwrap();
        let a = stiefel(&mut rng, n, p);
        let g = gaussian(&mut rng, n, p);
        let pg = m.project(a.as_ref(), g.as_ref());
        let ppg = m.project(a.as_ref(), pg.as_ref());
        let scale = g.norm_l2();
        assert!(
            common::dist(&pg, &ppg) < 1e-13 * scale,
            "idempotent {n}x{p}"
        );
        // Tangent: Aᵀξ + ξᵀA = 0.
        let s = a.transpose() * &pg;
        let skew = &s + s.transpose();
        assert!(skew.norm_l2() < 1e-13 * scale, "tangent {n}x{p}");
        // Orthogonal: the residual G − ΠG is orthogonal to every tangent vector.
        let eta = m.project(a.as_ref(), gaussian(&mut rng, n, p).as_ref());
        let resid = &g - &pg;
        let ip = m.inner(resid.as_ref(), eta.as_ref());
        assert!(
            ip.abs() <= 1e-12 * scale * eta.norm_l2(),
            "orthogonal {n}x{p}: {ip:e}"
        );
        // Self-adjoint: ⟨ΠG, H⟩ = ⟨G, ΠH⟩.
        let h = gaussian(&mut rng, n, p);
        let ph = m.project(a.as_ref(), h.as_ref());
        let lhs = m.inner(pg.as_ref(), h.as_ref());
        let rhs = m.inner(g.as_ref(), ph.as_ref());
        assert!((lhs - rhs).abs() <= 1e-12 * scale * h.norm_l2());
        // Transport by projection lands in the new tangent space.
        let b = m
            .retract(a.as_ref(), eta.as_ref(), 0.5, Retraction::Qr)
            .unwrap();
        let tr = m.transport(b.as_ref(), pg.as_ref());
        let s = b.transpose() * &tr;
        assert!((&s + s.transpose()).norm_l2() <= 1e-12 * scale);
    }
}

#[test]
fn dimensions_and_errors() {
    assert_eq!(Stiefel::new(40, 20).unwrap().dimension(), 40 * 20 - 210);
    assert_eq!(Stiefel::new(3, 3).unwrap().dimension(), 3);
    assert!(Stiefel::new(3, 4).is_err());
    assert!(Stiefel::new(3, 0).is_err());
    let m = Stiefel::new(4, 2).unwrap();
    assert!(m.check_shape(Mat::<f64>::zeros(4, 3).as_ref()).is_err());
    let nan = Mat::from_fn(4, 2, |_, _| f64::NAN);
    assert!(
        m.retract(m.identity().as_ref(), nan.as_ref(), 1.0, Retraction::Qr)
            .is_err()
    );
}

#[test]
fn product_acts_factorwise() {
    let mut rng = Rng::new(5);
    let p = StiefelProduct::new(vec![
        Stiefel::new(6, 3).unwrap(),
        Stiefel::new(8, 3).unwrap(),
    ]);
    let x = vec![stiefel(&mut rng, 6, 3), stiefel(&mut rng, 8, 3)];
    let g = vec![gaussian(&mut rng, 6, 3), gaussian(&mut rng, 8, 3)];
    let xi = p.project(&x, &g);
    let y = p.retract(&x, &xi, 0.3, Retraction::Qr).unwrap();
    assert!(p.feasibility_error(&y) < 1e-12);
    assert!(p.check_point(&y).is_ok());
    assert!(p.check_point(&y[..1]).is_err());
    let n2 = xi[0].norm_l2().powi(2) + xi[1].norm_l2().powi(2);
    assert!((p.norm(&xi).powi(2) - n2).abs() < 1e-12 * n2);
    assert_eq!(p.dimension(), 18 - 6 + 24 - 6);
}
