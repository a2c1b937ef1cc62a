//! The pipeline mesh → (W, D) → eigenbasis → coupled basis → functional
//! map, against known truth: identity maps, permuted copies, the demo's
//! ground truth and the shared data's correspondences.

#![allow(clippy::unwrap_used)]

use cqhb_apps::demo::demo_pair;
use cqhb_apps::fmap::{fmap_from_p2p, off_diagonal_ratio};
use cqhb_apps::sample::farthest_points;
use cqhb_apps::{AppsError, BasisParams, Correspondence, SpectralBasis, couple_bases};
use cqhb_joint::CoupleParams;
use cqhb_mesh::TriMesh;
use cqhb_mesh::corr::{IndexBase, read_dense_map};
use cqhb_testdata::data_or_skip;
use faer::Mat;
use proptest::prelude::*;
use proptest::test_runner::{FileFailurePersistence, RngSeed};

fn max_abs_diff_from_identity(c: &Mat<f64>) -> f64 {
    let mut worst: f64 = 0.0;
    for j in 0..c.ncols() {
        for i in 0..c.nrows() {
            let target = if i == j { 1.0 } else { 0.0 };
            worst = worst.max((c[(i, j)] - target).abs());
        }
    }
    worst
}

#[test]
fn fmap_of_the_identity_in_one_basis_is_the_identity() {
    let mesh = cqhb_mesh::synthetic::ellipsoid(3, [1.0, 0.7, 0.5]).unwrap();
    let b = SpectralBasis::compute(&mesh, &BasisParams::new(12), 0).unwrap();
    let id: Vec<usize> = (0..b.n()).collect();
    let c = fmap_from_p2p(b.vectors(), b.vectors(), &b.laplacian.mass, &id).unwrap();
    assert!(max_abs_diff_from_identity(&c) < 1e-10);
    assert!(off_diagonal_ratio(c.as_ref()) < 1e-10);
}

#[test]
fn fmap_checks_sizes_and_indices() {
    let mesh = cqhb_mesh::synthetic::icosphere(1).unwrap();
    let b = SpectralBasis::compute(&mesh, &BasisParams::new(5), 0).unwrap();
    let short = vec![0; b.n() - 1];
    assert!(matches!(
        fmap_from_p2p(b.vectors(), b.vectors(), &b.laplacian.mass, &short),
        Err(AppsError::InvalidParameter { .. })
    ));
    let mut bad: Vec<usize> = (0..b.n()).collect();
    bad[7] = b.n();
    assert!(matches!(
        fmap_from_p2p(b.vectors(), b.vectors(), &b.laplacian.mass, &bad),
        Err(AppsError::VertexOutOfRange { pair: 7, .. })
    ));
}

#[test]
fn demo_ground_truth_maps_each_vertex_to_the_same_direction() {
    let pair = demo_pair(2).unwrap();
    let [m0, m1] = &pair.meshes;
    assert_eq!(m0.n_vertices(), m1.n_vertices());
    let dir = |p: [f64; 3]| {
        let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        [p[0] / r, p[1] / r, p[2] / r]
    };
    // Shape 0 is the ellipsoid: undo its axes to get the sphere direction.
    let sphere0 = |p: [f64; 3]| dir([p[0], p[1] / 0.8, p[2] / 0.6]);
    for (v1, &v0) in pair.p2p_10.iter().enumerate() {
        let (a, b) = (sphere0(m0.positions()[v0]), dir(m1.positions()[v1]));
        let d = (a[0] - b[0]).abs() + (a[1] - b[1]).abs() + (a[2] - b[2]).abs();
        assert!(d < 1e-12, "vertex {v1} of shape 1");
        assert_eq!(pair.p2p_01[v0], v1);
    }
    // The permutation is not the identity.
    assert!(
        pair.p2p_10
            .iter()
            .enumerate()
            .filter(|(i, v)| i == *v)
            .count()
            < 10
    );
    // Correspondences: distinct, consistent with the ground truth.
    let c = pair.correspondences(15);
    assert_eq!(c.len(), 15);
    for [a, b] in &c {
        assert_eq!(pair.p2p_10[*b as usize], *a as usize);
    }
}

fn config() -> ProptestConfig {
    ProptestConfig {
        rng_seed: RngSeed::Fixed(0x0c0f_fee5_2013),
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct(
            "proptest-regressions/pipeline.txt",
        ))),
        ..ProptestConfig::with_cases(64)
    }
}

proptest! {
    #![proptest_config(config())]
    /// Farthest-point samples are distinct candidates, start first, and
    /// each new one is at least as far from the earlier ones as any later one.
    #[test]
    fn farthest_points_are_distinct_and_spread(
        pts in proptest::collection::vec(proptest::array::uniform3(-1.0f64..1.0), 1..60),
        count in 0usize..70,
    ) {
        let cand: Vec<usize> = (0..pts.len()).collect();
        let out = farthest_points(&pts, &cand, 0, count);
        prop_assert!(out.len() <= count.min(pts.len()));
        if count > 0 { prop_assert_eq!(out[0], 0); }
        let mut seen = std::collections::HashSet::new();
        for v in &out { prop_assert!(seen.insert(*v)); }
        let d = |a: usize, b: usize| (0..3).map(|i| (pts[a][i] - pts[b][i]).powi(2)).sum::<f64>();
        let gap = |k: usize, v: usize| out[..k].iter().map(|&u| d(u, v)).fold(f64::INFINITY, f64::min);
        for k in 1..out.len() {
            let chosen = gap(k, out[k]);
            for &later in &out[k + 1..] {
                prop_assert!(gap(k, later) <= chosen);
            }
        }
    }
}

/// A mesh against a vertex-permuted copy of itself: with the permutation as
/// correspondence, the coupled bases agree exactly and the map is ± I.
#[test]
fn a_permuted_copy_couples_to_a_diagonal_map() {
    let pair = demo_pair(3).unwrap();
    let m1 = &pair.meshes[1];
    // shape 1 against itself with vertices back in icosphere order
    let positions: Vec<[f64; 3]> = pair.p2p_01.iter().map(|&v| m1.positions()[v]).collect();
    let triangles: Vec<[u32; 3]> = m1
        .triangles()
        .iter()
        .map(|t| t.map(|v| pair.p2p_10[v as usize] as u32))
        .collect();
    let copy = TriMesh::new(positions, triangles).unwrap();
    let p = BasisParams::new(30);
    let (b1, b2) = (
        SpectralBasis::compute(m1, &p, 0).unwrap(),
        SpectralBasis::compute(&copy, &p, 1).unwrap(),
    );
    // vertex v of the copy is vertex p2p_01[v] of m1
    let p2p_21: Vec<usize> = pair.p2p_01.clone();
    let samples = farthest_points(
        copy.positions(),
        &(0..copy.n_vertices()).collect::<Vec<_>>(),
        0,
        30,
    );
    let corr = Correspondence {
        source: 0,
        target: 1,
        pairs: samples
            .iter()
            .map(|&v| [p2p_21[v] as u32, v as u32])
            .collect(),
    };
    let c = couple_bases(&[&b1, &b2], &[corr], &CoupleParams::new(15), false).unwrap();
    assert!(
        c.info.coupling_residual[0] < 1e-6,
        "{:?}",
        c.info.coupling_residual
    );
    let fmap = fmap_from_p2p(
        c.bases[0].as_ref(),
        c.bases[1].as_ref(),
        &b2.laplacian.mass,
        &p2p_21,
    )
    .unwrap();
    assert!(off_diagonal_ratio(fmap.as_ref()) < 1e-6);
}

/// `fmap_01` of the true map, in the first k eigenfunctions and in the k
/// coupled functions: (eigenbases ratio, coupled ratio).
fn fmap_ratios(
    b0: &SpectralBasis,
    b1: &SpectralBasis,
    p2p_10: &[usize],
    pairs: Vec<[u32; 2]>,
    k: usize,
) -> (f64, f64, Vec<f64>) {
    let corr = Correspondence {
        source: 0,
        target: 1,
        pairs,
    };
    let c = couple_bases(&[b0, b1], &[corr], &CoupleParams::new(k), true).unwrap();
    let mass = &b1.laplacian.mass;
    let eig = fmap_from_p2p(
        b0.vectors().subcols(0, k),
        b1.vectors().subcols(0, k),
        mass,
        p2p_10,
    )
    .unwrap();
    let cpl = fmap_from_p2p(c.bases[0].as_ref(), c.bases[1].as_ref(), mass, p2p_10).unwrap();
    (
        off_diagonal_ratio(eig.as_ref()),
        off_diagonal_ratio(cpl.as_ref()),
        c.info.off_diagonal_ratio.clone(),
    )
}

/// Two poses of one connectivity: the functional map of the identity is
/// measurably more diagonal in coupled bases than in the eigenbases, and
/// the coupled bases stay nearly diagonalizing (paper: ~0.02 for near-isometric pairs).
#[test]
fn cat_poses_fmap_is_more_diagonal_in_coupled_bases() {
    let data = data_or_skip!();
    let read = |f: &str| cqhb_mesh::read_path(data.join("cat-lion").join(f), None).unwrap();
    let (m0, m1) = (read("cat-reference.obj"), read("cat-01.obj"));
    let p = BasisParams::new(40);
    let (b0, b1) = (
        SpectralBasis::compute(&m0, &p, 0).unwrap(),
        SpectralBasis::compute(&m1, &p, 1).unwrap(),
    );
    let all: Vec<usize> = (0..m0.n_vertices()).collect();
    let pairs = farthest_points(m0.positions(), &all, 0, 40)
        .into_iter()
        .map(|v| [v as u32; 2])
        .collect();
    let (eig, cpl, ratios) = fmap_ratios(&b0, &b1, &all, pairs, 20);
    println!(
        "cat-reference ↔ cat-01: fmap off/diag eigenbases {eig:.3}, coupled {cpl:.3}; Φ̂ᵀWΦ̂ ratios {ratios:?}"
    );
    assert!(cpl < 0.2 * eig, "{cpl} vs {eig}");
    assert!(ratios.iter().all(|r| *r < 0.05), "{ratios:?}");
}

/// Cat ↔ lion coupled by the 55 markers; the dense approximate lion → cat map
/// (`lion2cat.txt`) is the reference for the functional map.
#[test]
fn cat_lion_fmap_is_more_diagonal_in_coupled_bases() {
    let data = data_or_skip!();
    let dir = data.join("cat-lion");
    let (m0, m1) = (
        cqhb_mesh::read_path(dir.join("cat-reference.obj"), None).unwrap(),
        cqhb_mesh::read_path(dir.join("lion-reference.obj"), None).unwrap(),
    );
    let p2p_10: Vec<usize> = read_dense_map(
        dir.join("lion2cat.txt"),
        IndexBase::Zero,
        m1.n_vertices(),
        m0.n_vertices(),
    )
    .unwrap()
    .into_iter()
    .map(|v| v as usize)
    .collect();
    let pairs = cqhb_mesh::corr::read_pairs(
        dir.join("markers-55.txt"),
        IndexBase::Zero,
        [Some(m0.n_vertices()), Some(m1.n_vertices())],
    )
    .unwrap();
    let p = BasisParams::new(40);
    let (b0, b1) = (
        SpectralBasis::compute(&m0, &p, 0).unwrap(),
        SpectralBasis::compute(&m1, &p, 1).unwrap(),
    );
    let (eig, cpl, ratios) = fmap_ratios(&b0, &b1, &p2p_10, pairs, 20);
    println!(
        "cat ↔ lion (55 markers): fmap off/diag eigenbases {eig:.3}, coupled {cpl:.3}; Φ̂ᵀWΦ̂ ratios {ratios:?}"
    );
    assert!(cpl < 0.3 * eig, "{cpl} vs {eig}");
    assert!(ratios.iter().all(|r| *r < 0.1), "{ratios:?}");
}
