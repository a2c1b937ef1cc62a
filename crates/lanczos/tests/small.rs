//! Small and special problems: dense path, errors, disconnected meshes,
//! boundary, agreement with the dense solver, determinism, inertia.
#![allow(clippy::needless_range_loop, clippy::print_stderr, clippy::unwrap_used)]

mod common;

use cqhb_lanczos::{
    EigenError, MassMatrix, Method, Params, Pencil, Shift, count_below, dense_eigen, solve,
};
use cqhb_laplacian::{MassKind, Params as LapParams};
use cqhb_mesh::synthetic::{icosphere, unit_square};
use faer::Par;

fn lanczos(k: usize) -> Params {
    Params {
        k,
        dense_threshold: 0,
        ..Params::default()
    }
}

#[test]
fn dense_path_below_64_vertices() {
    let mesh = icosphere(1).unwrap(); // 42 vertices
    let lap = common::laplacian(&mesh);
    let p = common::pencil(&lap);
    let eig = solve(&p, &Params::with_k(10)).unwrap();
    assert_eq!(eig.info.method, Method::Dense);
    common::check_eigen(&p, &eig, 1e-12);
    assert!(eig.values[0].abs() < 1e-10);
    // Every eigenvalue (k = n) is fine too.
    let all = solve(&p, &Params::with_k(42)).unwrap();
    assert_eq!(all.values.len(), 42);
}

#[test]
fn k_larger_than_n_is_an_error_naming_both() {
    let mesh = icosphere(1).unwrap();
    let lap = common::laplacian(&mesh);
    let p = common::pencil(&lap);
    let e = solve(&p, &Params::with_k(43)).unwrap_err();
    assert_eq!(e, EigenError::TooManyEigenpairs { k: 43, n: 42 });
    assert!(e.to_string().contains("k = 43") && e.to_string().contains("n = 42"));
}

#[test]
fn lanczos_agrees_with_dense_on_small_meshes() {
    for (mesh, kind) in [
        (icosphere(3).unwrap(), MassKind::Barycentric),
        (icosphere(3).unwrap(), MassKind::Full),
        (unit_square(20).unwrap(), MassKind::Voronoi),
    ] {
        let lap = common::laplacian_with(
            &mesh,
            &LapParams {
                mass: kind,
                ..LapParams::default()
            },
        );
        let p = common::pencil(&lap);
        let k = 40;
        let eig = solve(&p, &lanczos(k)).unwrap();
        assert_eq!(eig.info.method, Method::Lanczos);
        common::check_eigen(&p, &eig, 1e-10);
        let (dv, _) = dense_eigen(&p, Par::Seq).unwrap();
        for j in 0..k {
            let rel = (eig.values[j] - dv[j]).abs() / dv[j].abs().max(1.0);
            assert!(
                rel < 1e-9,
                "{kind:?} pair {j}: {} vs {}",
                eig.values[j],
                dv[j]
            );
        }
    }
}

#[test]
fn neumann_unit_square() {
    let mesh = unit_square(48).unwrap();
    let lap = common::laplacian(&mesh);
    let p = common::pencil(&lap);
    let eig = solve(&p, &lanczos(12)).unwrap();
    common::check_eigen(&p, &eig, 1e-10);
    let mut exact: Vec<f64> = (0..6)
        .flat_map(|a| (0..6).map(move |b| std::f64::consts::PI.powi(2) * (a * a + b * b) as f64))
        .collect();
    exact.sort_by(f64::total_cmp);
    for j in 0..12 {
        let rel = (eig.values[j] - exact[j]).abs() / exact[j].max(1.0);
        assert!(rel < 0.02, "pair {j}: {} vs {}", eig.values[j], exact[j]);
    }
    assert!(eig.values[0].abs() < 1e-9);
}

#[test]
fn two_disconnected_spheres_have_two_zero_eigenvalues() {
    let s = icosphere(3).unwrap();
    let mesh = common::concat(&s, &s, [3.0, 0.0, 0.0]);
    let lap = common::laplacian(&mesh);
    let p = common::pencil(&lap);
    // Every eigenvalue is doubled: l = 1 has 6 copies, l = 2 has 10 (more
    // than the block size 8: found through the inertia check and retry).
    let eig = solve(&p, &lanczos(18)).unwrap();
    common::check_eigen(&p, &eig, 1e-10);
    assert!(
        eig.values[0].abs() < 1e-9 && eig.values[1].abs() < 1e-9,
        "{:?}",
        &eig.values[..3]
    );
    assert!(eig.values[2] > 1.0);
    let (dv, _) = dense_eigen(&p, Par::Seq).unwrap();
    for j in 0..18 {
        assert!(
            (eig.values[j] - dv[j]).abs() < 1e-9 * dv[j].abs().max(1.0),
            "pair {j}"
        );
    }
}

#[test]
fn deterministic_bits() {
    let mesh = icosphere(3).unwrap();
    let lap = common::laplacian(&mesh);
    let p = common::pencil(&lap);
    let a = solve(&p, &lanczos(20)).unwrap();
    let b = solve(&p, &lanczos(20)).unwrap();
    assert_eq!(a.values, b.values);
    for j in 0..20 {
        for i in 0..p.n() {
            assert_eq!(a.vectors[(i, j)].to_bits(), b.vectors[(i, j)].to_bits());
        }
    }
}

#[test]
fn tiny_budget_reports_partial_results() {
    let mesh = icosphere(4).unwrap();
    let lap = common::laplacian(&mesh);
    let p = common::pencil(&lap);
    let params = Params {
        max_restarts: 1,
        ..lanczos(60)
    };
    match solve(&p, &params) {
        Err(EigenError::NoConvergence {
            wanted,
            values,
            residuals,
            restarts,
            ..
        }) => {
            assert_eq!(wanted, 60);
            assert_eq!(restarts, 1);
            assert!(values.len() < 60);
            assert_eq!(values.len(), residuals.len());
            assert!(residuals.iter().all(|r| *r <= 1e-10));
            assert!(values.windows(2).all(|w| w[0] <= w[1]));
        }
        other => panic!("expected NoConvergence, got {other:?}"),
    }
}

#[test]
fn inertia_counts_match_found_eigenvalues() {
    let mesh = cqhb_mesh::synthetic::jitter_tangential(&icosphere(3).unwrap(), 0.2, 3).unwrap();
    let lap = common::laplacian(&mesh);
    let p = common::pencil(&lap);
    let eig = solve(&p, &lanczos(30)).unwrap();
    for sigma in [-1.0, 0.5, 3.0, 7.0, 15.0, 25.0] {
        if sigma > eig.values[29] {
            continue;
        }
        let found = eig.values.iter().filter(|&&v| v < sigma).count();
        assert_eq!(count_below(&p, sigma).unwrap(), found, "σ = {sigma}");
    }
}

#[test]
fn interior_shift_returns_nearest_pairs() {
    let mesh = cqhb_mesh::synthetic::jitter_tangential(&icosphere(3).unwrap(), 0.2, 5).unwrap();
    let lap = common::laplacian(&mesh);
    let p = common::pencil(&lap);
    let (dv, _) = dense_eigen(&p, Par::Seq).unwrap();
    let sigma = 0.5 * (dv[20] + dv[21]) + 0.1;
    let params = Params {
        shift: Shift::Value(sigma),
        ..lanczos(10)
    };
    let eig = solve(&p, &params).unwrap();
    common::check_eigen(&p, &eig, 1e-10);
    let mut near: Vec<f64> = dv.clone();
    near.sort_by(|a, b| (a - sigma).abs().total_cmp(&(b - sigma).abs()));
    let mut near: Vec<f64> = near[..10].to_vec();
    near.sort_by(f64::total_cmp);
    for j in 0..10 {
        assert!(
            (eig.values[j] - near[j]).abs() < 1e-9 * near[j].abs().max(1.0),
            "pair {j}"
        );
    }
}

#[test]
fn invalid_inputs_are_rejected() {
    let mesh = icosphere(1).unwrap();
    let lap = common::laplacian(&mesh);
    let cqhb_laplacian::Mass::Diagonal(d) = &lap.mass else {
        panic!()
    };
    let mut bad = d.clone();
    bad[3] = 0.0;
    let e = Pencil::new(lap.stiffness.as_ref(), MassMatrix::Diagonal(&bad)).unwrap_err();
    assert!(e.to_string().contains("B[3,3]"), "{e}");
    let short = &d[..10];
    assert!(Pencil::new(lap.stiffness.as_ref(), MassMatrix::Diagonal(short)).is_err());
    let p = common::pencil(&lap);
    let e = solve(
        &p,
        &Params {
            tolerance: 0.0,
            ..Params::default()
        },
    )
    .unwrap_err();
    assert!(matches!(
        e,
        EigenError::InvalidParameter {
            name: "tolerance",
            ..
        }
    ));
}

#[test]
fn refactor_reuses_symbolic_for_same_connectivity() {
    let a = icosphere(3).unwrap();
    let b = cqhb_mesh::synthetic::ellipsoid(3, [1.0, 2.0, 0.5]).unwrap();
    let la = common::laplacian(&a);
    let lb = common::laplacian(&b);
    let pa = common::pencil(&la);
    let pb = common::pencil(&lb);
    let mut f = cqhb_lanczos::Factorization::new(&pa, -0.1, Default::default(), Par::Seq).unwrap();
    f.refactor(&pb, 1.0).unwrap();
    let fresh = cqhb_lanczos::Factorization::new(&pb, 1.0, Default::default(), Par::Seq).unwrap();
    assert_eq!(f.inertia(), fresh.inertia());
    assert_eq!(f.inertia().negative, count_below(&pb, 1.0).unwrap());
    // Solves agree.
    let rhs = faer::Mat::<f64>::from_fn(pb.n(), 2, |i, j| ((i * 7 + j * 3) % 11) as f64 - 5.0);
    let mut x1 = rhs.clone();
    let mut x2 = rhs.clone();
    f.solve_in_place(x1.as_mut());
    fresh.solve_in_place(x2.as_mut());
    assert!((&x1 - &x2).norm_max() <= 1e-10 * x2.norm_max());
}

#[test]
fn automatic_block_size_follows_k() {
    let b = |k: usize| Params::with_k(k).block();
    assert_eq!(
        (b(10), b(127), b(128), b(191), b(192), b(300)),
        (8, 8, 16, 16, 24, 24)
    );
    // Slicing keeps the smallest block.
    assert_eq!(b(1000), 8);
    let fixed = Params {
        block_size: Some(5),
        ..Params::with_k(200)
    };
    assert_eq!(fixed.block(), 5);
}

#[test]
fn large_k_with_large_block_agrees_with_dense() {
    // k = 200: block 24, local-then-full Gram–Schmidt over a 408-column basis.
    let lap = common::laplacian(&icosphere(4).unwrap());
    let p = common::pencil(&lap);
    let k = 200;
    let eig = solve(&p, &lanczos(k)).unwrap();
    assert_eq!(eig.info.method, Method::Lanczos);
    assert_eq!(eig.info.block_size, 24);
    common::check_eigen(&p, &eig, 1e-10);
    assert!(
        eig.info
            .inertia_checks
            .iter()
            .all(|c| c.expected == c.found)
    );
    let (dv, _) = dense_eigen(&p, Par::Seq).unwrap();
    for j in 0..k {
        let rel = (eig.values[j] - dv[j]).abs() / dv[j].abs().max(1.0);
        assert!(rel < 1e-9, "pair {j}: {} vs {}", eig.values[j], dv[j]);
    }
}
