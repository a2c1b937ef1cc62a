//! Functional maps, point maps, refinement and evaluation against known
//! truth: exact recovery of planted maps, brute-force nearest neighbours, a
//! mesh against a vertex-permuted copy of itself, zero error for the truth.

#![allow(clippy::unwrap_used)]

use cqhb_apps::demo::demo_pair;
use cqhb_apps::eval::{cumulative_curve, geodesic_errors, mean, thresholds};
use cqhb_apps::fmap::{
    FixedBlock, FmapParams, multiplication_operator, nearest_neighbors, nearest_neighbors_with,
    solve_diagonal_fmap, solve_fmap,
};
use cqhb_apps::geodesic::{HeatGeodesics, HeatParams};
use cqhb_apps::matching::{MatchMethod, MatchParams, Refine, match_meshes, match_shapes};
use cqhb_apps::sample::farthest_points;
use cqhb_apps::{BasisParams, SpectralBasis};
use cqhb_mesh::TriMesh;
use cqhb_mesh::synthetic::Rng;
use faer::Mat;
use proptest::prelude::*;
use proptest::test_runner::{FileFailurePersistence, RngSeed};

fn gaussian(rng: &mut Rng, r: usize, c: usize) -> Mat<f64> {
    Mat::from_fn(r, c, |_, _| rng.normal())
}

fn max_diff(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    let mut m: f64 = 0.0;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            m = m.max((a[(i, j)] - b[(i, j)]).abs());
        }
    }
    m
}

#[test]
fn eq18_recovers_a_planted_map_with_and_without_descriptor_commutativity() {
    let mut rng = Rng::new(7);
    let (k, p) = (6, 15);
    // an orthogonal C (so that Y = C X Cᵀ commutes exactly)
    let c_true = gaussian(&mut rng, k, k)
        .thin_svd()
        .map(|s| s.U() * s.V().transpose())
        .unwrap();
    let a = gaussian(&mut rng, k, p);
    let b = &c_true * &a;
    let evals: Vec<f64> = (0..k).map(|i| i as f64).collect();
    let none = FmapParams {
        laplacian_commutativity: 0.0,
        descriptor_commutativity: 0.0,
        resolvent_gamma: None,
    };
    let c = solve_fmap(a.as_ref(), b.as_ref(), &evals, &evals, &[], &none).unwrap();
    assert!(max_diff(&c, &c_true) < 1e-10);
    let ops: Vec<(Mat<f64>, Mat<f64>)> = (0..3)
        .map(|_| {
            let g = gaussian(&mut rng, k, k);
            let x = &g + g.transpose();
            let y = &c_true * &x * c_true.transpose();
            (x, y)
        })
        .collect();
    let with = FmapParams {
        laplacian_commutativity: 0.0,
        descriptor_commutativity: 1.0,
        resolvent_gamma: None,
    };
    let c = solve_fmap(a.as_ref(), b.as_ref(), &evals, &evals, &ops, &with).unwrap();
    assert!(max_diff(&c, &c_true) < 1e-9);
    // Too few functions and no regularization: an error, not garbage.
    let short = a.subcols(0, 3).to_owned();
    let bs = &c_true * &short;
    assert!(solve_fmap(short.as_ref(), bs.as_ref(), &evals, &evals, &[], &none).is_err());
    // Laplacian commutativity alone determines a diagonal map for distinct eigenvalues.
    let reg = FmapParams::default();
    assert!(solve_fmap(short.as_ref(), bs.as_ref(), &evals, &evals, &[], &reg).is_ok());
}

/// [`FmapParams`]'s energy evaluated term by term, as documented.
fn fmap_energy(
    c: &Mat<f64>,
    a: &Mat<f64>,
    b: &Mat<f64>,
    mask: &Mat<f64>,
    ops: &[(Mat<f64>, Mat<f64>)],
    params: &FmapParams,
) -> f64 {
    let f2 = |m: &Mat<f64>| m.norm_l2().powi(2);
    let mut e = f2(&(c * a - b)) / f2(b);
    let mn = f2(mask).sqrt();
    for i in 0..c.nrows() {
        for j in 0..c.ncols() {
            e += params.laplacian_commutativity * mask[(i, j)] / mn * c[(i, j)].powi(2);
        }
    }
    let sy: f64 = ops.iter().map(|(_, y)| f2(y)).sum();
    for (x, y) in ops {
        e += params.descriptor_commutativity * f2(&(c * x - y * c)) / sy;
    }
    e
}

#[test]
fn eq18_solution_is_the_energy_minimum_with_non_commuting_operators() {
    // k1 ≠ k2, operators that no map commutes with, the resolvent mask: the
    // solve must still return the stationary point of the documented energy.
    let mut rng = Rng::new(11);
    let (k1, k2, p) = (5, 4, 9);
    let a = gaussian(&mut rng, k1, p);
    let b = gaussian(&mut rng, k2, p);
    let ev1: Vec<f64> = (0..k1).map(|i| 0.3 * i as f64).collect();
    let ev2: Vec<f64> = (0..k2).map(|i| 0.35 * i as f64).collect();
    let ops: Vec<(Mat<f64>, Mat<f64>)> = (0..4)
        .map(|_| (gaussian(&mut rng, k1, k1), gaussian(&mut rng, k2, k2)))
        .collect();
    let params = FmapParams {
        laplacian_commutativity: 0.3,
        descriptor_commutativity: 0.7,
        resolvent_gamma: Some(0.5),
    };
    let c = solve_fmap(a.as_ref(), b.as_ref(), &ev1, &ev2, &ops, &params).unwrap();
    // the resolvent mask of the docs, spelled out
    let scale = 0.3 * 4.0f64; // the larger of both spectra's maxima
    let part = |l: f64| {
        let g = (l / scale).sqrt();
        (g / (g * g + 1.0), 1.0 / (g * g + 1.0))
    };
    let mask = Mat::from_fn(k2, k1, |i, j| {
        let ((r1, m1), (r2, m2)) = (part(ev1[j]), part(ev2[i]));
        (r1 - r2).powi(2) + (m1 - m2).powi(2)
    });
    let e0 = fmap_energy(&c, &a, &b, &mask, &ops, &params);
    let h = 1e-5;
    for i in 0..k2 {
        for j in 0..k1 {
            let mut plus = c.clone();
            plus[(i, j)] += h;
            let mut minus = c.clone();
            minus[(i, j)] -= h;
            let ep = fmap_energy(&plus, &a, &b, &mask, &ops, &params);
            let em = fmap_energy(&minus, &a, &b, &mask, &ops, &params);
            let grad = (ep - em) / (2.0 * h);
            assert!(grad.abs() < 1e-7, "∂E/∂C[{i},{j}] = {grad}");
            assert!(ep >= e0 && em >= e0);
        }
    }
}

#[test]
fn eq19_recovers_a_planted_diagonal_map() {
    let mut rng = Rng::new(3);
    let a = gaussian(&mut rng, 5, 9);
    let d = [1.0, -1.0, 0.5, 2.0, -0.25];
    let b = Mat::from_fn(5, 9, |i, j| d[i] * a[(i, j)]);
    let c = solve_diagonal_fmap(a.as_ref(), b.as_ref()).unwrap();
    for i in 0..5 {
        assert!((c[(i, i)] - d[i]).abs() < 1e-12);
    }
}

#[test]
fn multiplication_by_one_is_the_identity() {
    let mesh = cqhb_mesh::synthetic::ellipsoid(2, [1.0, 0.9, 0.8]).unwrap();
    let b = SpectralBasis::compute(&mesh, &BasisParams::new(8), 0).unwrap();
    let mass = b.laplacian.mass.lumped();
    let x = multiplication_operator(b.vectors(), &mass, &vec![1.0; b.n()]);
    assert!(max_diff(&x, &Mat::identity(8, 8)) < 1e-10);
}

fn nn_config() -> ProptestConfig {
    ProptestConfig {
        rng_seed: RngSeed::Fixed(0x005e_ed0f_2013),
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct(
            "proptest-regressions/matching.txt",
        ))),
        ..ProptestConfig::with_cases(48)
    }
}

proptest! {
    #![proptest_config(nn_config())]
    /// The blocked product-based search agrees with a naive scan (up to ties
    /// within rounding).
    #[test]
    fn nearest_neighbors_match_a_naive_scan(seed in 0u64..1000, n in 1usize..700, m in 1usize..600, d in 1usize..8) {
        let mut rng = Rng::new(seed);
        let points = gaussian(&mut rng, n, d);
        let queries = gaussian(&mut rng, m, d);
        let got = nearest_neighbors(points.as_ref(), queries.as_ref());
        let dist = |q: usize, p: usize| (0..d).map(|c| (queries[(q, c)] - points[(p, c)]).powi(2)).sum::<f64>();
        for (q, &g) in got.iter().enumerate() {
            let best = (0..n).map(|p| dist(q, p)).fold(f64::INFINITY, f64::min);
            prop_assert!(dist(q, g) <= best + 1e-9, "query {}", q);
        }
    }

    /// A search with a fixed block is the search in the concatenated
    /// columns, with the block's products stored or (over the limit)
    /// recomputed.
    #[test]
    fn a_fixed_block_searches_the_concatenated_columns(seed in 0u64..1000, n in 1usize..400, m in 1usize..300, d in 1usize..6, c in 1usize..6, stored in proptest::bool::ANY) {
        let mut rng = Rng::new(seed);
        let (p, f_p) = (gaussian(&mut rng, n, d), gaussian(&mut rng, n, c));
        let (q, f_q) = (gaussian(&mut rng, m, d), gaussian(&mut rng, m, c));
        let limit = if stored { usize::MAX } else { 0 };
        let fixed = FixedBlock::with_limit(f_p.as_ref(), f_q.as_ref(), limit);
        let got = nearest_neighbors_with(p.as_ref(), q.as_ref(), &fixed);
        let dist = |i: usize, j: usize| {
            (0..d).map(|a| (q[(i, a)] - p[(j, a)]).powi(2)).sum::<f64>()
                + (0..c).map(|a| (f_q[(i, a)] - f_p[(j, a)]).powi(2)).sum::<f64>()
        };
        for (i, &g) in got.iter().enumerate() {
            let best = (0..n).map(|j| dist(i, j)).fold(f64::INFINITY, f64::min);
            prop_assert!(dist(i, g) <= best + 1e-9, "query {}", i);
        }
    }
}

/// Shape 1 of the demo and a vertex-permuted copy: (mesh, copy, p2p: vertex
/// of the copy → vertex of the mesh).
fn permuted_pair() -> (TriMesh, TriMesh, Vec<usize>) {
    let pair = demo_pair(3).unwrap();
    let m = pair.meshes[1].clone();
    let copy_positions: Vec<[f64; 3]> = pair.p2p_01.iter().map(|&v| m.positions()[v]).collect();
    let copy_triangles: Vec<[u32; 3]> = m
        .triangles()
        .iter()
        .map(|t| t.map(|v| pair.p2p_10[v as usize] as u32))
        .collect();
    let copy = TriMesh::new(copy_positions, copy_triangles).unwrap();
    (m, copy, pair.p2p_01)
}

#[test]
fn a_mesh_against_a_permuted_copy_of_itself_matches_with_zero_error() {
    let (m1, m2, truth_21) = permuted_pair();
    let p = BasisParams::new(60);
    let (b1, b2) = (
        SpectralBasis::compute(&m1, &p, 0).unwrap(),
        SpectralBasis::compute(&m2, &p, 1).unwrap(),
    );
    let all: Vec<usize> = (0..m2.n_vertices()).collect();
    let pairs: Vec<[u32; 2]> = farthest_points(m2.positions(), &all, 0, 25)
        .into_iter()
        .map(|v| [truth_21[v] as u32, v as u32])
        .collect();
    let geo = HeatGeodesics::new(&m1, &b1.laplacian, &HeatParams::default()).unwrap();
    let area = b1.laplacian.mass.total();
    let truth: Vec<[u32; 2]> = (0..m2.n_vertices())
        .step_by(7)
        .map(|v| [truth_21[v] as u32, v as u32])
        .collect();
    for method in [
        MatchMethod::Coupled,
        MatchMethod::Laplacian,
        MatchMethod::CoupledFull,
    ] {
        for refine in [Refine::None, Refine::Icp, Refine::ZoomOut] {
            let params = MatchParams {
                method,
                refine,
                recouple_rounds: usize::from(refine == Refine::None),
                ..MatchParams::default()
            };
            let m = match_shapes(&b1, &b2, &pairs, &params).unwrap();
            let errors = geodesic_errors(&geo, area, &m.p2p_21, &truth).unwrap();
            let exact = m
                .p2p_21
                .iter()
                .zip(&truth_21)
                .filter(|(a, b)| a == b)
                .count();
            println!(
                "{method:?} {refine:?}: mean error {:.2e}, {exact}/{} vertices exact",
                mean(&errors),
                m2.n_vertices()
            );
            assert!(
                mean(&errors) < 0.01,
                "{method:?} {refine:?}: {}",
                mean(&errors)
            );
        }
    }
    // The default (anchored) matcher, which needs the meshes and its
    // k_final = 100 eigenpairs.
    let p = BasisParams::new(MatchParams::default().anchored.zoomout.k_final);
    let (b1, b2) = (
        SpectralBasis::compute(&m1, &p, 0).unwrap(),
        SpectralBasis::compute(&m2, &p, 1).unwrap(),
    );
    let m = match_meshes([&m1, &m2], &b1, &b2, &pairs, &MatchParams::default()).unwrap();
    let errors = geodesic_errors(&geo, area, &m.p2p_21, &truth).unwrap();
    assert!(mean(&errors) < 0.01, "anchored: {}", mean(&errors));
    // More correspondences than become descriptors (MAX_LANDMARKS): all are
    // still honoured, and the work stays bounded.
    let many: Vec<[u32; 2]> = farthest_points(m2.positions(), &all, 0, 120)
        .into_iter()
        .map(|v| [truth_21[v] as u32, v as u32])
        .collect();
    let m = match_meshes([&m1, &m2], &b1, &b2, &many, &MatchParams::default()).unwrap();
    assert!(
        many.iter()
            .all(|p| m.p2p_21[p[1] as usize] == p[0] as usize)
    );
    let errors = geodesic_errors(&geo, area, &m.p2p_21, &truth).unwrap();
    assert!(
        mean(&errors) < 0.01,
        "anchored, 120 pairs: {}",
        mean(&errors)
    );
    // … and refuses a refinement on top, or being called without them.
    let icp = MatchParams {
        refine: Refine::Icp,
        ..MatchParams::default()
    };
    assert!(match_meshes([&m1, &m2], &b1, &b2, &pairs, &icp).is_err());
    assert!(match_shapes(&b1, &b2, &pairs, &MatchParams::default()).is_err());
}

#[test]
fn the_true_map_has_zero_error_and_the_curve_is_monotone() {
    let (m1, _, _) = permuted_pair();
    let (lap, _) = cqhb_laplacian::assemble(&m1, &cqhb_laplacian::Params::default()).unwrap();
    let geo = HeatGeodesics::new(&m1, &lap, &HeatParams::default()).unwrap();
    let id: Vec<usize> = (0..m1.n_vertices()).collect();
    let truth: Vec<[u32; 2]> = (0..m1.n_vertices() as u32)
        .step_by(5)
        .map(|v| [v, v])
        .collect();
    let e = geodesic_errors(&geo, lap.mass.total(), &id, &truth).unwrap();
    assert!(e.iter().all(|x| *x == 0.0));
    // A map shifted to a neighbour has small positive errors.
    let mut shifted = id.clone();
    for t in m1.triangles() {
        for c in 0..3 {
            shifted[t[c] as usize] = t[(c + 1) % 3] as usize;
        }
    }
    let edge = 2.0 * (std::f64::consts::PI / m1.n_triangles() as f64).sqrt(); // ~ edge / √area scale
    let e = geodesic_errors(&geo, lap.mass.total(), &shifted, &truth).unwrap();
    let t = thresholds(0.25, 26);
    let curve = cumulative_curve(&e, &t);
    assert!(curve.windows(2).all(|w| w[0] <= w[1]));
    assert_eq!(*curve.last().unwrap(), 1.0);
    assert!(
        e.iter().all(|x| *x > 0.0 && *x < 2.0 * edge),
        "{:?}",
        &e[..5]
    );
    // Out-of-range truth is an error naming the pair.
    assert!(geodesic_errors(&geo, lap.mass.total(), &id, &[[0, 99_999]]).is_err());
}

/// Descriptors of a vertex-permuted copy are the permuted descriptors
/// (whatever signs and rotations its eigensolve picked), and heat kernels
/// are symmetric.
#[test]
fn descriptors_are_intrinsic_and_heat_kernels_symmetric() {
    use cqhb_apps::descriptors::{hks, hks_default_times, landmark_heat_kernels, wks};
    let (m1, m2, p2p_21) = permuted_pair();
    let p = BasisParams::new(40);
    let (b1, b2) = (
        SpectralBasis::compute(&m1, &p, 0).unwrap(),
        SpectralBasis::compute(&m2, &p, 1).unwrap(),
    );
    let t = hks_default_times(b1.values(), 5);
    assert!(t.windows(2).all(|w| w[0] < w[1]));
    for (d1, d2) in [
        (
            hks(b1.values(), b1.vectors(), &t),
            hks(b2.values(), b2.vectors(), &t),
        ),
        (
            wks(b1.values(), b1.vectors(), 8),
            wks(b2.values(), b2.vectors(), 8),
        ),
    ] {
        let scale = (0..d1.ncols())
            .map(|c| d1[(0, c)].abs())
            .fold(0.0, f64::max);
        for v in 0..m2.n_vertices() {
            for c in 0..d1.ncols() {
                // near-repeated eigenvalues mix inside their clusters: compare loosely
                assert!(
                    (d2[(v, c)] - d1[(p2p_21[v], c)]).abs() < 1e-6 * scale.max(1.0),
                    "vertex {v} column {c}"
                );
            }
        }
    }
    let k = landmark_heat_kernels(b1.values(), b1.vectors(), &[3, 50], &t[2..3]);
    assert!((k[(50, 0)] - k[(3, 1)]).abs() < 1e-12 * k[(3, 0)].abs());
}

/// pyFM's wave kernels: the energies follow its `auto_WKS` formula, the
/// signature is the diagonal of the landmark kernels, the landmark kernels
/// are symmetric, the combined matrix is the two side by side, and the
/// batched multiplication operators equal the one-at-a-time ones.
#[test]
fn wave_kernels_follow_pyfm_and_operators_batch_exactly() {
    use cqhb_apps::descriptors::{
        landmark_wave_kernels, wave_descriptors, wave_energies, wave_kernel_signature,
    };
    use cqhb_apps::fmap::{multiplication_operator, multiplication_operators};
    let (m1, _, _) = permuted_pair();
    let b = SpectralBasis::compute(&m1, &BasisParams::new(30), 0).unwrap();
    let (ev, phi) = (b.values(), b.vectors());
    let (e, sigma) = wave_energies(ev, 12);
    let (lo, hi) = (ev[1].ln(), ev[29].ln());
    let s = 7.0 * (hi - lo) / 12.0;
    assert!((sigma - s).abs() < 1e-12 * s);
    assert!((e[0] - (lo + 2.0 * s)).abs() < 1e-12 && (e[11] - (hi - 2.0 * s)).abs() < 1e-12);
    let points = [3usize, 40, 77];
    let w = wave_kernel_signature(ev, phi, &e, sigma);
    let l = landmark_wave_kernels(ev, phi, &points, &e, sigma);
    let q = e.len();
    let both = wave_descriptors(ev, phi, &points, &e, sigma);
    assert_eq!(both.ncols(), q + l.ncols());
    assert!(max_diff(&both.as_ref().subcols(0, q).to_owned(), &w) < 1e-15);
    assert!(max_diff(&both.as_ref().subcols(q, l.ncols()).to_owned(), &l) < 1e-15);
    for (i, &p) in points.iter().enumerate() {
        for c in 0..q {
            // k_e(p, p) is the signature at p
            assert!((l[(p, i * q + c)] - w[(p, c)]).abs() < 1e-12 * w[(p, c)].abs().max(1e-300));
            for (j, &r) in points.iter().enumerate() {
                // k_e(r, p) = k_e(p, r)
                assert!((l[(r, i * q + c)] - l[(p, j * q + c)]).abs() < 1e-10);
            }
        }
    }
    let mass = b.laplacian.mass.lumped();
    let f = Mat::from_fn(phi.nrows(), 4, |i, j| ((i * (j + 1)) % 7) as f64 - 3.0);
    let batched = multiplication_operators(phi.subcols(0, 8), &mass, f.as_ref());
    for (j, op) in batched.iter().enumerate() {
        let col: Vec<f64> = (0..f.nrows()).map(|i| f[(i, j)]).collect();
        let single = multiplication_operator(phi.subcols(0, 8), &mass, &col);
        assert!(max_diff(op, &single) < 1e-12 * single.norm_l2().max(1.0));
    }
}

/// The automatic matcher, given no points, on a within-class TOSCA pair and
/// on man → gorilla: the geodesic error (heat method, ÷ √area) of its map
/// over every ground-truth row stays at what the leaderboard reports
/// (0.027 and 0.071 with exact geodesics).
#[test]
fn auto_matches_tosca_pairs_without_points() {
    let data = cqhb_testdata::data_or_skip!();
    let read = |set: &str, name: &str| {
        let dir = data.join(set);
        let m = cqhb_mesh::read_path(dir.join(format!("{name}.off")), None).unwrap();
        let v = cqhb_mesh::corr::read_index_list(
            dir.join(format!("corres/{name}.vts")),
            cqhb_mesh::corr::IndexBase::One,
            Some(m.n_vertices()),
        )
        .unwrap();
        (m, v)
    };
    for (set, a, b, bound) in [
        ("tosca-iso", "cat0", "cat1", 0.05),
        ("tosca-noniso", "8_man_01", "8_gorilla_01", 0.10),
    ] {
        let ((m1, v1), (m2, v2)) = (read(set, a), read(set, b));
        let truth = cqhb_mesh::corr::pairs_from_lists(&v1, &v2).unwrap();
        let p = BasisParams::new(100);
        let (b1, b2) = (
            SpectralBasis::compute(&m1, &p, 0).unwrap(),
            SpectralBasis::compute(&m2, &p, 1).unwrap(),
        );
        let params = MatchParams {
            method: MatchMethod::Auto,
            ..MatchParams::default()
        };
        let m = match_meshes([&m1, &m2], &b1, &b2, &[], &params).unwrap();
        let geo = HeatGeodesics::new(&m1, &b1.laplacian, &HeatParams::default()).unwrap();
        let errors = geodesic_errors(&geo, b1.laplacian.mass.total(), &m.p2p_21, &truth).unwrap();
        let e = mean(&errors);
        assert!(e < bound, "{a} → {b}: mean geodesic error {e}");
    }
}
