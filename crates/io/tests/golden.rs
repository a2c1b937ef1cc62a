//! Byte-for-byte formats: the files written for hand-made results (every
//! field set, non-finite numbers, a sparse and a lumped mass) equal the
//! committed files in `tests/golden/`, which the writers of cqhb-lanczos
//! and cqhb-laplacian produced before the formats moved into this crate.
#![allow(clippy::unwrap_used)] // Tests unwrap: a failure is the assertion.

mod common;

use std::path::{Path, PathBuf};

use cqhb_lanczos::{Eigen, Inertia, InertiaCheck, Info, Method, Profile};
use cqhb_laplacian::{
    DegenerateFaces, DegeneratePolicy, Info as LapInfo, Laplacian, MassKind, Params, PhaseSeconds,
    assemble,
};
use cqhb_mesh::synthetic::icosphere;

fn golden(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(name)
}

/// Every file of `golden(name)` equals the file of the same name in `dir`,
/// and `dir` holds no other file.
fn assert_same_files(dir: &Path, name: &str) {
    let mut want: Vec<_> = std::fs::read_dir(golden(name))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    let mut got: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    want.sort();
    got.sort();
    assert_eq!(got, want);
    for f in want {
        let (a, b) = (
            std::fs::read(dir.join(&f)).unwrap(),
            std::fs::read(golden(name).join(&f)).unwrap(),
        );
        assert!(
            a == b,
            "{}: differs from tests/golden/{name}:\n{}",
            f.to_string_lossy(),
            String::from_utf8_lossy(&a)
        );
    }
}

/// A 3 × 2 result of spectrum slicing with awkward numbers: a NaN
/// residual and an infinite interval end (both `null` in JSON), a subnormal
/// and a negative zero.
fn eigen() -> Eigen {
    let v = [0.1, -1.0 / 3.0, 1e-300, 2.5e17, -0.0, 7.0];
    Eigen {
        values: vec![1.0 / 3.0, 12345.678e10],
        vectors: faer::Mat::from_fn(3, 2, |i, j| v[i * 2 + j]),
        info: Info {
            method: Method::Slicing,
            n: 3,
            shifts: vec![-1e-4, 0.5],
            iterations: 7,
            restarts: 2,
            solves: 56,
            factorizations: 3,
            factor_len: 9,
            inertia: Inertia {
                negative: 0,
                zero: 0,
                positive: 3,
            },
            inertia_checks: vec![InertiaCheck {
                lo: f64::NEG_INFINITY,
                hi: 0.75,
                expected: 2,
                found: 2,
            }],
            residuals: vec![1.25e-13, f64::NAN],
            block_size: 2,
            max_basis: 3,
            factor_seconds: 0.001234,
            solve_seconds: 1.5,
            total_seconds: 2.0e-7,
            profile: Profile {
                operator_seconds: 0.1,
                orthogonalize_seconds: 0.2,
                restart_seconds: 0.30000000000000004,
                residual_seconds: 0.0,
            },
        },
    }
}

/// The operators of an icosahedron with a report whose every field is set.
fn laplacian(mass: MassKind) -> (Laplacian, LapInfo) {
    let params = Params {
        mass,
        ..Params::default()
    };
    let (lap, _) = assemble(&icosphere(0).unwrap(), &params).unwrap();
    let info = LapInfo {
        n: 12,
        nnz: 72,
        n_faces: 20,
        n_faces_used: 19,
        area: 0.1 + 0.2,
        degenerate: DegenerateFaces {
            repeated_vertex: vec![3],
            collapsed: vec![5, 19],
        },
        mollify_delta: 1e-9,
        mass_kind: mass,
        degenerate_policy: DegeneratePolicy::Skip { epsilon: 1e-6 },
        intrinsic_delaunay: true,
        flips: 4,
        non_delaunay_edges: 1,
        unused_vertices: vec![2, 11],
        assembly_seconds: 0.012,
        phase_seconds: PhaseSeconds {
            classify: 1e-6,
            intrinsic: 0.0,
            pattern: 0.5,
            accumulate: 123.0,
        },
    };
    (lap, info)
}

#[test]
fn eigs_folder_is_byte_identical() {
    let dir = common::temp_dir("golden-eigs");
    cqhb_io::eigs_dir::write(&dir, &eigen()).unwrap();
    assert_same_files(&dir, "eigs");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn laplacian_folder_is_byte_identical() {
    for (mass, name) in [
        (MassKind::Voronoi, "laplacian_lumped"),
        (MassKind::Full, "laplacian_full"),
    ] {
        let dir = common::temp_dir(name);
        let (lap, info) = laplacian(mass);
        cqhb_io::laplacian_dir::write(&dir, &lap, &info).unwrap();
        assert_same_files(&dir, name);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
