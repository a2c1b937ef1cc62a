//! Spectra against analytic truth: the Neumann Laplacian of the unit square
//! ($\pi^2 (m^2 + n^2)$, converging as $O(h^2)$) and of the unit sphere
//! ($l(l+1)$ with multiplicity $2l + 1$).
#![allow(clippy::unwrap_used)] // Tests unwrap: a failure is the assertion.

mod common;

use std::f64::consts::PI;

use common::*;
use cqhb_laplacian::{MassKind, Params, assemble};
use cqhb_mesh::synthetic::{icosphere, unit_square};

/// The first `k` exact Neumann eigenvalues of the unit square.
fn square_spectrum(k: usize) -> Vec<f64> {
    let mut v: Vec<f64> = (0..10)
        .flat_map(|m| (0..10).map(move |n| PI * PI * (m * m + n * n) as f64))
        .collect();
    v.sort_by(f64::total_cmp);
    v.truncate(k);
    v
}

fn square_errors(n: usize, kind: MassKind) -> Vec<f64> {
    let mesh = unit_square(n).unwrap();
    let params = Params {
        mass: kind,
        ..Params::default()
    };
    let (lap, _) = assemble(&mesh, &params).unwrap();
    let ev = generalized_eigenvalues(&lap.stiffness, lap.mass.diagonal().unwrap());
    let exact = square_spectrum(10);
    assert!(ev[0].abs() < 1e-9, "λ_1 = {}", ev[0]);
    (1..10)
        .map(|k| (ev[k] - exact[k]).abs() / exact[k])
        .collect()
}

#[test]
fn neumann_spectrum_of_the_unit_square_converges_quadratically() {
    // Exact: 0, π², π², 2π², 4π², 4π², 5π², 5π², 8π², 9π².
    let e8 = square_errors(8, MassKind::Barycentric);
    let e16 = square_errors(16, MassKind::Barycentric);
    let e32 = square_errors(32, MassKind::Barycentric);
    for k in 0..9 {
        assert!(
            e32[k] < 0.02,
            "eigenvalue {}: relative error {}",
            k + 2,
            e32[k]
        );
        // Halving h divides the error by about 4.
        let (r1, r2) = (e8[k] / e16[k], e16[k] / e32[k]);
        assert!(
            r1 > 3.0 && r2 > 3.3,
            "eigenvalue {}: ratios {r1} and {r2}",
            k + 2
        );
    }
    // The same with the mixed Voronoi mass (every triangle is right-angled,
    // so the two lumpings differ only at the boundary).
    let v32 = square_errors(32, MassKind::Voronoi);
    assert!(v32.iter().all(|&e| e < 0.02), "{v32:?}");
}

#[test]
fn spectrum_of_the_unit_sphere() {
    let mesh = icosphere(3).unwrap();
    let (lap, _) = assemble(&mesh, &Params::default()).unwrap();
    let ev = generalized_eigenvalues(&lap.stiffness, lap.mass.diagonal().unwrap());
    assert!(ev[0].abs() < 1e-10);
    // l = 1: 2 (×3), l = 2: 6 (×5), l = 3: 12 (×7).
    let mut k = 1;
    for l in 1..=3usize {
        let exact = (l * (l + 1)) as f64;
        for _ in 0..(2 * l + 1) {
            assert!(
                (ev[k] - exact).abs() < 0.02 * exact,
                "λ_{k} = {} vs {exact}",
                ev[k]
            );
            k += 1;
        }
    }
}
