//! Pose transfer, simultaneous editing and shape similarity against closed
//! forms and the shared data.

#![allow(clippy::unwrap_used)]

use cqhb_apps::editing::{EditParams, displaced, spectral_edit};
use cqhb_apps::pose::{PoseParams, transfer_pose};
use cqhb_apps::sample::farthest_points;
use cqhb_apps::similarity::{SimilarityParams, dissimilarity_matrix, nearest_neighbor_accuracy};
use cqhb_apps::{BasisParams, SpectralBasis};
use cqhb_mesh::corr::{IndexBase, read_index_list};
use cqhb_testdata::data_or_skip;
use faer::Mat;

fn basis(mesh: &cqhb_mesh::TriMesh, k: usize) -> SpectralBasis {
    SpectralBasis::compute(mesh, &BasisParams::new(k), 0).unwrap()
}

#[test]
fn pose_transfer_of_a_shape_onto_itself_returns_it() {
    let mesh = cqhb_mesh::synthetic::bumpy_sphere(3, &Default::default()).unwrap();
    let b = basis(&mesh, 20);
    let x = mesh.positions();
    for first in [0, 1] {
        let params = PoseParams { first, count: 6 };
        let z = transfer_pose(
            x,
            b.vectors(),
            &b.laplacian.mass,
            x,
            b.vectors(),
            &b.laplacian.mass,
            &params,
        )
        .unwrap();
        let err = z
            .iter()
            .zip(x)
            .map(|(a, b)| (0..3).map(|c| (a[c] - b[c]).abs()).fold(0.0, f64::max))
            .fold(0.0, f64::max);
        assert!(err < 1e-12, "{err}");
    }
    assert!(
        transfer_pose(
            x,
            b.vectors(),
            &b.laplacian.mass,
            x,
            b.vectors(),
            &b.laplacian.mass,
            &PoseParams {
                first: 15,
                count: 6
            }
        )
        .is_err()
    );
}

#[test]
fn a_low_frequency_pose_inside_the_basis_transfers_exactly() {
    let mesh = cqhb_mesh::synthetic::ellipsoid(3, [1.0, 0.8, 0.6]).unwrap();
    let b = basis(&mesh, 12);
    let phi = b.vectors();
    // target: the same connectivity with a displacement made of basis functions 1..6
    let x1 = mesh.positions().to_vec();
    let x2: Vec<[f64; 3]> = x1
        .iter()
        .enumerate()
        .map(|(v, p)| {
            [
                p[0] + 0.3 * phi[(v, 2)],
                p[1] - 0.2 * phi[(v, 5)],
                p[2] + 0.1 * phi[(v, 3)],
            ]
        })
        .collect();
    // transferring coefficients 1..6 of x1 onto x2 (same basis) undoes the displacement
    let z = transfer_pose(
        &x1,
        phi,
        &b.laplacian.mass,
        &x2,
        phi,
        &b.laplacian.mass,
        &PoseParams { first: 1, count: 6 },
    )
    .unwrap();
    let err = z
        .iter()
        .zip(&x1)
        .map(|(a, b)| (0..3).map(|c| (a[c] - b[c]).abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max);
    assert!(err < 1e-10, "{err}");
}

#[test]
fn editing_meets_its_anchors_and_one_anchor_gives_a_translation() {
    let mesh = cqhb_mesh::synthetic::bumpy_sphere(3, &Default::default()).unwrap();
    let b = basis(&mesh, 30);
    let k = 20;
    let a = Mat::<f64>::identity(30, k); // the eigenbasis itself: Φ̂ = Φ̄
    let phi = b.vectors().subcols(0, k);
    let all: Vec<usize> = (0..mesh.n_vertices()).collect();
    let anchors = farthest_points(mesh.positions(), &all, 0, 8);
    let disp: Vec<[f64; 3]> = (0..8)
        .map(|i| [0.01 * i as f64, -0.02, if i == 0 { 0.1 } else { 0.0 }])
        .collect();
    let alpha = spectral_edit(
        phi,
        a.as_ref(),
        b.values(),
        &anchors,
        &disp,
        &EditParams::default(),
    )
    .unwrap();
    let moved = displaced(mesh.positions(), phi, alpha.as_ref());
    for (i, &v) in anchors.iter().enumerate() {
        for c in 0..3 {
            let d = moved[v][c] - mesh.positions()[v][c];
            assert!((d - disp[i][c]).abs() < 1e-9, "anchor {i}");
        }
    }
    // One anchor: the constant function costs no energy, so the minimizer is a translation.
    let alpha = spectral_edit(
        phi,
        a.as_ref(),
        b.values(),
        &[7],
        &[[0.1, 0.2, -0.3]],
        &EditParams::default(),
    )
    .unwrap();
    let moved = displaced(mesh.positions(), phi, alpha.as_ref());
    for (p, q) in moved.iter().zip(mesh.positions()) {
        let t = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
        assert!(
            (t[0] - 0.1).abs() < 1e-9 && (t[1] - 0.2).abs() < 1e-9 && (t[2] + 0.3).abs() < 1e-9
        );
    }
    // More anchors than basis functions, and a vertex past the end, are errors.
    let many: Vec<usize> = (0..25).collect();
    assert!(
        spectral_edit(
            phi,
            a.as_ref(),
            b.values(),
            &many,
            &vec![[0.0; 3]; 25],
            &EditParams::default()
        )
        .is_err()
    );
    assert!(
        spectral_edit(
            phi,
            a.as_ref(),
            b.values(),
            &[99_999],
            &[[0.0; 3]],
            &EditParams::default()
        )
        .is_err()
    );
}

/// The four TOSCA shapes of the similarity tests (two classes) and their
/// folder.
const FOUR: [&str; 4] = ["cat0", "cat1", "horse0", "horse5"];

fn four_shapes(data: &std::path::Path) -> (std::path::PathBuf, Vec<cqhb_mesh::TriMesh>) {
    let dir = data.join("tosca-iso");
    let meshes = FOUR
        .iter()
        .map(|n| cqhb_mesh::read_path(dir.join(format!("{n}.off")), None).unwrap())
        .collect();
    (dir, meshes)
}

/// Symmetric with a zero diagonal, and nearest-neighbour class accuracy 1.
fn assert_two_classes(d: &Mat<f64>) {
    for i in 0..4 {
        assert_eq!(d[(i, i)], 0.0);
        for j in 0..4 {
            assert_eq!(d[(i, j)], d[(j, i)]);
        }
    }
    let classes: Vec<String> = ["cat", "cat", "horse", "horse"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    assert_eq!(nearest_neighbor_accuracy(d, &classes), 1.0, "{d:?}");
}

/// Four TOSCA shapes, two classes: the dissimilarity is symmetric with a
/// zero diagonal, and poses of one animal are closer than different animals.
#[test]
fn similarity_shows_the_class_blocks_on_tosca_iso() {
    let data = data_or_skip!();
    let (dir, meshes) = four_shapes(&data);
    let names = FOUR;
    let bases: Vec<SpectralBasis> = meshes.iter().map(|m| basis(m, 40)).collect();
    let landmarks: Vec<Vec<u32>> = names
        .iter()
        .zip(&meshes)
        .map(|(n, m)| {
            read_index_list(
                dir.join("corres").join(format!("{n}.vts")),
                IndexBase::One,
                Some(m.n_vertices()),
            )
            .unwrap()
        })
        .collect();
    let rows_vertices: Vec<usize> = landmarks[0].iter().map(|&v| v as usize).collect();
    let chosen = farthest_points(meshes[0].positions(), &rows_vertices, rows_vertices[0], 25);
    let rows: Vec<usize> = chosen
        .iter()
        .map(|v| rows_vertices.iter().position(|r| r == v).unwrap())
        .collect();
    let refs: Vec<&SpectralBasis> = bases.iter().collect();
    let params = SimilarityParams {
        threads: 2,
        ..SimilarityParams::default()
    };
    let (d, info) = dissimilarity_matrix(&refs, &landmarks, &rows, &params).unwrap();
    println!("{d:?}\nunconverged {:?}", info.unconverged);
    assert_two_classes(&d);
    assert!(
        d[(0, 1)] < d[(0, 2)].min(d[(0, 3)]),
        "cat0: {:?}",
        (d[(0, 1)], d[(0, 2)], d[(0, 3)])
    );
    assert!(d[(2, 3)] < d[(2, 0)].min(d[(2, 1)]), "horse0");
}

/// The same four shapes with no landmarks: every pair coupled from the
/// automatic matcher's correspondences, and still the two classes apart.
#[test]
fn similarity_from_automatic_correspondences_shows_the_class_blocks() {
    use cqhb_apps::similarity::{AutoSimilarity, auto_dissimilarity_matrix_with_progress};
    let data = data_or_skip!();
    let (_, meshes) = four_shapes(&data);
    let bases: Vec<SpectralBasis> = meshes.iter().map(|m| basis(m, 100)).collect();
    let (mesh_refs, refs): (Vec<_>, Vec<_>) = meshes.iter().zip(&bases).unzip();
    let params = SimilarityParams {
        threads: 2,
        ..SimilarityParams::default()
    };
    let (d, _) = auto_dissimilarity_matrix_with_progress(
        &mesh_refs,
        &refs,
        &AutoSimilarity::default(),
        &params,
        &|_, _| {},
    )
    .unwrap();
    assert_two_classes(&d);

    // both ways, the lower ratio: the one-way matrices of the two orders
    // of the shapes, pair by pair (up to the optimizer's tolerance: the
    // reversed order solves the same problem with the shapes swapped)
    let one_way = AutoSimilarity {
        both_directions: false,
        ..AutoSimilarity::default()
    };
    let forward =
        auto_dissimilarity_matrix_with_progress(&mesh_refs, &refs, &one_way, &params, &|_, _| {})
            .unwrap()
            .0;
    let (rev_meshes, rev_refs): (Vec<_>, Vec<_>) =
        mesh_refs.iter().rev().zip(refs.iter().rev()).unzip();
    let backward = auto_dissimilarity_matrix_with_progress(
        &rev_meshes,
        &rev_refs,
        &one_way,
        &params,
        &|_, _| {},
    )
    .unwrap()
    .0;
    for i in 0..4 {
        for j in 0..4 {
            let b = backward[(3 - i, 3 - j)];
            let expected = forward[(i, j)].min(b);
            assert!(
                (d[(i, j)] - expected).abs() <= 1e-4 * expected,
                "({i}, {j}): {} against {expected}",
                d[(i, j)]
            );
        }
    }
}
