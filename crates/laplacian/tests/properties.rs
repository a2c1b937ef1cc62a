//! Property tests on seeded random meshes (jittered grids and spheres):
//! bitwise symmetry, W·1 = 0, positive semi-definiteness, ΣD = area, for
//! every mass kind, with and without intrinsic Delaunay flips.
#![allow(clippy::unwrap_used)] // Tests unwrap: a failure is the assertion.

mod common;

use common::*;
use cqhb_laplacian::{MassKind, Params, assemble};
use cqhb_mesh::TriMesh;
use cqhb_mesh::synthetic::{grid, icosphere, jitter, jitter_tangential};
use proptest::prelude::*;
use proptest::test_runner::{FileFailurePersistence, RngSeed};

fn mass_kind() -> impl Strategy<Value = MassKind> {
    prop_oneof![
        Just(MassKind::Barycentric),
        Just(MassKind::Voronoi),
        Just(MassKind::Full)
    ]
}

/// Jittered grids: 2..9 cells a side, any aspect, tangential jitter up to
/// 30 % of the edge length (which can fold triangles: the properties hold
/// regardless).
fn jittered_grid() -> impl Strategy<Value = TriMesh> {
    (2usize..9, 2usize..9, 0.2f64..5.0, 0.0f64..0.3, any::<u64>()).prop_map(
        |(nx, ny, aspect, f, seed)| {
            let g = grid(nx, ny, aspect, 1.0).unwrap();
            jitter_tangential(&g, f, seed).unwrap()
        },
    )
}

/// Spheres of level 0..2 with tangential jitter or with noise off the sphere.
fn jittered_sphere() -> impl Strategy<Value = TriMesh> {
    (0u32..3, 0.0f64..0.3, 0.0f64..0.05, any::<u64>()).prop_map(|(level, f, sigma, seed)| {
        let s = icosphere(level).unwrap();
        let s = jitter_tangential(&s, f, seed).unwrap();
        jitter(&s, sigma, seed ^ 0x5eed).unwrap()
    })
}

fn check(mesh: &TriMesh, kind: MassKind, intrinsic_delaunay: bool) -> Result<(), TestCaseError> {
    let params = Params {
        mass: kind,
        intrinsic_delaunay,
        ..Params::default()
    };
    let (lap, info) = assemble(mesh, &params).map_err(|e| TestCaseError::fail(e.to_string()))?;
    let w = &lap.stiffness;
    assert_bitwise_symmetric(w);
    assert_null_space(w, 1e-12);
    let ev = eigenvalues(&dense(w));
    prop_assert!(ev[0] >= -1e-12 * max_abs(w), "λ_min = {:e}", ev[0]);
    let area = mesh.total_area();
    if info.mollify_delta == 0.0 {
        prop_assert!(
            (lap.mass.total() - area).abs() <= 1e-12 * area,
            "ΣD = {} vs {area}",
            lap.mass.total()
        );
    } else {
        // A (nearly) collapsed face was mollified: the metric's area is a
        // little larger (O(√ε) of that face's size).
        prop_assert!(!info.degenerate.collapsed.is_empty());
        let excess = (lap.mass.total() - area) / area;
        prop_assert!(
            (0.0..1e-3).contains(&excess),
            "ΣD = {} vs {area}",
            lap.mass.total()
        );
    }
    prop_assert!((info.area - lap.mass.total()).abs() == 0.0);
    if let Some(d) = lap.mass.diagonal() {
        prop_assert!(d.iter().all(|&x| x >= 0.0));
    }
    if intrinsic_delaunay {
        prop_assert_eq!(info.non_delaunay_edges, 0);
    }
    Ok(())
}

/// 64 cases (or `$CQHB_PROPTEST_CASES`, for a longer opt-in run) from a
/// fixed seed (reproducible runs); failures are recorded in
/// `proptest-regressions/properties.txt` and replayed first.
fn config() -> ProptestConfig {
    let cases = std::env::var("CQHB_PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(64);
    ProptestConfig {
        rng_seed: RngSeed::Fixed(0x00c0_ffee_1a91_ac1a),
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct(
            "proptest-regressions/properties.txt",
        ))),
        ..ProptestConfig::with_cases(cases)
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn grids_keep_the_invariants(mesh in jittered_grid(), kind in mass_kind(), intrinsic in any::<bool>()) {
        check(&mesh, kind, intrinsic)?;
    }

    #[test]
    fn spheres_keep_the_invariants(mesh in jittered_sphere(), kind in mass_kind(), intrinsic in any::<bool>()) {
        check(&mesh, kind, intrinsic)?;
    }

    /// On closed meshes the intrinsic Delaunay Laplacian has no positive
    /// off-diagonal entry at all.
    #[test]
    fn intrinsic_delaunay_spheres_have_non_positive_off_diagonals(mesh in jittered_sphere()) {
        let params = Params { intrinsic_delaunay: true, ..Params::default() };
        let (lap, _) = assemble(&mesh, &params).unwrap();
        for (&(i, j), &v) in &entries(&lap.stiffness) {
            prop_assert!(i == j || v <= 0.0, "w[{i},{j}] = {v}");
        }
    }
}
