//! Spectrum slicing: several shifts, merged without duplicates or gaps.
#![allow(clippy::needless_range_loop, clippy::print_stderr, clippy::unwrap_used)]

mod common;

use cqhb_lanczos::{Method, Params, dense_eigen, solve};
use cqhb_mesh::synthetic::{icosphere, jitter_tangential};
use faer::Par;

#[test]
fn slicing_matches_dense() {
    let mesh = jitter_tangential(&icosphere(3).unwrap(), 0.1, 11).unwrap();
    let lap = common::laplacian(&mesh);
    let p = common::pencil(&lap);
    let k = 150;
    let params = Params {
        k,
        dense_threshold: 0,
        slice_threshold: 40,
        slice_size: 40,
        ..Params::default()
    };
    let eig = solve(&p, &params).unwrap();
    assert_eq!(eig.info.method, Method::Slicing);
    assert!(eig.info.shifts.len() >= 3, "{:?}", eig.info.shifts);
    eprintln!(
        "shifts {:?} checks {:?}",
        eig.info.shifts, eig.info.inertia_checks
    );
    common::check_eigen(&p, &eig, 1e-10);
    let (dv, _) = dense_eigen(&p, Par::Seq).unwrap();
    for j in 0..k {
        assert!(
            (eig.values[j] - dv[j]).abs() < 1e-9 * dv[j].abs().max(1.0),
            "pair {j}: {} vs {}",
            eig.values[j],
            dv[j]
        );
    }
}
