//! Stable mutation fuzzing of every mesh and correspondence reader, run by
//! `cargo test`: each case takes a seed of `fuzz/corpus/<target>/` (the
//! cargo-fuzz corpus), applies random structure-unaware mutations
//! (`cqhb_testdata::fuzz`) and requires the reader to return `Ok` or `Err`
//! without panicking, within a second, and on `Ok` a mesh whose indices
//! name vertices and whose coordinates are finite (index lists: within the
//! bound given). The real fuzzers (`fuzz/fuzz_targets/`) check the same.
//!
//! Deterministic (fixed proptest seed); `CQHB_FUZZ_CASES` sets the case
//! count of each test.

#![allow(clippy::unwrap_used)] // Tests unwrap: a failure is the assertion.

use cqhb_mesh::corr::{IndexBase, parse_index_list, parse_pairs};
use cqhb_mesh::io::{gltf, read_bytes};
use cqhb_mesh::{Format, TriMesh};
use cqhb_testdata::fuzz::{apply, arb_mutations, config, corpus, timed};
use proptest::prelude::*;

/// Cases per test by default: the nine tests take about 5 s on two shared
/// cores (a million cases each, about 50 s, found nothing more).
const CASES: u32 = 100_000;

fn check_mesh(mesh: &TriMesh) -> Result<(), TestCaseError> {
    let n = mesh.n_vertices();
    prop_assert!(n > 0 && mesh.n_triangles() > 0);
    prop_assert!(mesh.triangles().iter().flatten().all(|&i| (i as usize) < n));
    prop_assert!(mesh.positions().iter().flatten().all(|x| x.is_finite()));
    Ok(())
}

/// One case of the mesh reader of `format` on seed `which` of `target`.
fn mesh_case(
    target: &str,
    format: Format,
    which: prop::sample::Index,
    muts: &[cqhb_testdata::fuzz::Mutation],
) -> Result<(), TestCaseError> {
    let seeds = corpus(target);
    let bytes = apply(seeds[which.index(seeds.len())].1.clone(), muts, &seeds);
    let read = timed(target, &bytes, |b| match format {
        Format::Gltf | Format::Glb => gltf::read(b, None),
        _ => read_bytes(b, format),
    });
    if let Ok(mesh) = read {
        check_mesh(&mesh)?;
    }
    Ok(())
}

/// An index base and an optional vertex count, as the callers pass them.
fn arb_base_bound() -> impl Strategy<Value = (IndexBase, Option<usize>)> {
    (
        prop_oneof![Just(IndexBase::Zero), Just(IndexBase::One)],
        prop::option::of(0usize..8),
    )
}

proptest! {
    #![proptest_config(config(CASES))]

    #[test]
    fn off(which in any::<prop::sample::Index>(), muts in arb_mutations()) {
        mesh_case("off", Format::Off, which, &muts)?;
    }

    #[test]
    fn obj(which in any::<prop::sample::Index>(), muts in arb_mutations()) {
        mesh_case("obj", Format::Obj, which, &muts)?;
    }

    #[test]
    fn ply(which in any::<prop::sample::Index>(), muts in arb_mutations()) {
        mesh_case("ply", Format::Ply, which, &muts)?;
    }

    #[test]
    fn stl(which in any::<prop::sample::Index>(), muts in arb_mutations()) {
        mesh_case("stl", Format::Stl, which, &muts)?;
    }

    #[test]
    fn gltf(which in any::<prop::sample::Index>(), muts in arb_mutations()) {
        mesh_case("gltf", Format::Gltf, which, &muts)?;
    }

    #[test]
    fn glb(which in any::<prop::sample::Index>(), muts in arb_mutations()) {
        mesh_case("glb", Format::Glb, which, &muts)?;
    }

    #[test]
    fn index_list(
        which in any::<prop::sample::Index>(),
        muts in arb_mutations(),
        (base, bound) in arb_base_bound(),
    ) {
        let seeds = corpus("index_list");
        let bytes = apply(seeds[which.index(seeds.len())].1.clone(), &muts, &seeds);
        let read = timed("index_list", &bytes, |b| parse_index_list(b, base, bound, "vts"));
        if let Ok(list) = read {
            prop_assert!(!list.is_empty());
            if let Some(n) = bound {
                prop_assert!(list.iter().all(|&i| (i as usize) < n));
            }
        }
    }

    #[test]
    fn pairs(
        which in any::<prop::sample::Index>(),
        muts in arb_mutations(),
        (base, first) in arb_base_bound(),
        second in prop::option::of(0usize..8),
    ) {
        let seeds = corpus("pairs");
        let bytes = apply(seeds[which.index(seeds.len())].1.clone(), &muts, &seeds);
        let read = timed("pairs", &bytes, |b| parse_pairs(b, base, [first, second]));
        if let Ok(pairs) = read {
            prop_assert!(!pairs.is_empty());
            for [i, j] in pairs {
                prop_assert!(first.is_none_or(|n| (i as usize) < n));
                prop_assert!(second.is_none_or(|n| (j as usize) < n));
            }
        }
    }
}

/// Every seed as it is (no mutation) is read within the time limit, and the
/// valid ones keep the invariants: the corpus itself is a regression suite.
#[test]
fn seeds_as_they_are() {
    for (target, format) in [
        ("off", Format::Off),
        ("obj", Format::Obj),
        ("ply", Format::Ply),
        ("stl", Format::Stl),
        ("gltf", Format::Gltf),
        ("glb", Format::Glb),
    ] {
        for (name, bytes) in corpus(target).iter() {
            if let Ok(mesh) = timed(name, bytes, |b| read_bytes(b, format)) {
                check_mesh(&mesh).unwrap();
            }
        }
    }
}
