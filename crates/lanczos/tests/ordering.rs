//! The nested-dissection ordering: valid permutations on random graphs,
//! the same eigenvalues and solves as AMD, disconnected and tiny graphs.
#![allow(clippy::needless_range_loop, clippy::print_stderr, clippy::unwrap_used)]

mod common;

use cqhb_lanczos::{
    Factorization, MassMatrix, NestedDissectionParams, Ordering, Params, Pencil, SeparatorMethod,
    nested_dissection, solve,
};
use cqhb_mesh::synthetic::icosphere;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Par};
use proptest::prelude::*;

fn is_permutation(p: &[usize], n: usize) -> bool {
    let mut sorted = p.to_vec();
    sorted.sort_unstable();
    sorted.iter().copied().eq(0..n)
}

/// Compressed columns of an edge list (one triangle only, duplicates and
/// self loops kept: the ordering must cope).
fn pattern(n: usize, edges: &[(usize, usize)]) -> (Vec<usize>, Vec<usize>) {
    let mut cols = vec![Vec::new(); n];
    for &(i, j) in edges {
        let (i, j) = (i % n, j % n);
        cols[i.min(j)].push(i.max(j));
    }
    let mut col_ptr = vec![0];
    let mut row_idx = Vec::new();
    for c in cols {
        row_idx.extend(c);
        col_ptr.push(row_idx.len());
    }
    (col_ptr, row_idx)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn random_graphs_give_permutations(
        n in 1usize..600,
        edges in proptest::collection::vec((0usize..600, 0usize..600), 0..2000),
        leaf in 1usize..80,
        level_structure in any::<bool>(),
        seed in any::<u64>(),
    ) {
        let (col_ptr, row_idx) = pattern(n, &edges);
        let params = NestedDissectionParams {
            leaf_size: leaf,
            method: if level_structure {
                SeparatorMethod::LevelStructure
            } else {
                SeparatorMethod::Multilevel
            },
            seed,
            ..Default::default()
        };
        let p = nested_dissection(n, &col_ptr, &row_idx, &params).unwrap();
        prop_assert!(is_permutation(&p, n));
        // Deterministic.
        let q = nested_dissection(n, &col_ptr, &row_idx, &params).unwrap();
        prop_assert_eq!(p, q);
    }
}

#[test]
fn eigenvalues_agree_with_amd_on_an_icosphere() {
    let mesh = icosphere(3).unwrap();
    let lap = common::laplacian(&mesh);
    let p = common::pencil(&lap);
    let run = |ordering| {
        let params = Params {
            k: 30,
            dense_threshold: 0,
            ordering,
            ..Params::default()
        };
        solve(&p, &params).unwrap()
    };
    let amd = run(Ordering::Amd);
    for ordering in [
        Ordering::NestedDissection,
        Ordering::NestedDissectionWith(NestedDissectionParams {
            method: SeparatorMethod::LevelStructure,
            leaf_size: 32,
            ..Default::default()
        }),
    ] {
        let nd = run(ordering);
        common::check_eigen(&p, &nd, 1e-10);
        let top = amd.values[29];
        for j in 0..30 {
            let (a, b) = (amd.values[j], nd.values[j]);
            assert!(
                (a - b).abs() <= 1e-10 * a.abs().max(1e-6 * top),
                "{ordering:?} pair {j}: {a} vs {b}"
            );
        }
    }
}

/// Measured (see `Ordering::NestedDissection`): on the 40,962-vertex
/// icosphere nested dissection stores about 21 % less than AMD.
#[test]
fn nested_dissection_factor_is_shorter_on_the_40k_icosphere() {
    let mesh = icosphere(6).unwrap();
    let lap = common::laplacian(&mesh);
    let p = common::pencil(&lap);
    let amd = Factorization::new(&p, -1e-3, Ordering::Amd, Par::Seq).unwrap();
    let nd = Factorization::new(&p, -1e-3, Ordering::NestedDissection, Par::Seq).unwrap();
    eprintln!(
        "factor length: AMD {} ND {}",
        amd.factor_len(),
        nd.factor_len()
    );
    assert!(nd.factor_len() < amd.factor_len());
    assert_eq!(nd.inertia(), amd.inertia());
}

/// A path Laplacian on each of `parts` (sizes), side by side, plus unit
/// masses: a disconnected pencil; size 1 parts are isolated vertices.
fn disconnected_pencil(parts: &[usize]) -> (SparseColMat<usize, f64>, Vec<f64>) {
    let n: usize = parts.iter().sum();
    let mut t = Vec::new();
    let mut off = 0;
    for &m in parts {
        for i in 0..m {
            let deg = if m == 1 || i == 0 || i == m - 1 {
                1.0
            } else {
                2.0
            };
            t.push(Triplet::new(off + i, off + i, deg));
            if i + 1 < m {
                t.push(Triplet::new(off + i, off + i + 1, -1.0));
                t.push(Triplet::new(off + i + 1, off + i, -1.0));
            }
        }
        off += m;
    }
    let a = SparseColMat::try_new_from_triplets(n, n, &t).unwrap();
    (a, vec![1.0; n])
}

/// Disconnected pencils, isolated vertices and tiny ones: the factorization
/// with nested dissection and with AMD solves $(A + B/2) x = y$ to rounding
/// and counts no negative pivot. (For a diagonal-only pencil faer's AMD
/// path reports no flops and picks the simplicial variant despite
/// `FORCE_SUPERNODAL`; its inertia is read from the simplicial factor.)
#[test]
fn disconnected_and_tiny_pencils_solve() {
    let leaf = |leaf_size| {
        Ordering::NestedDissectionWith(NestedDissectionParams {
            leaf_size,
            ..Default::default()
        })
    };
    for parts in [
        vec![1],
        vec![2],
        vec![1, 1],
        vec![5, 1, 1, 7],
        vec![300, 1, 1, 1, 250, 40],
        vec![1; 70],
        vec![1000, 3],
    ] {
        let (a, b) = disconnected_pencil(&parts);
        let p = Pencil::new(a.as_ref(), MassMatrix::Diagonal(&b)).unwrap();
        let n = p.n();
        let rhs = Mat::<f64>::from_fn(n, 9, |i, j| ((i * 7 + j * 3) % 11) as f64 - 5.0);
        for ordering in [Ordering::NestedDissection, leaf(1), leaf(16), Ordering::Amd] {
            let f = Factorization::new(&p, -0.5, ordering, Par::Seq).unwrap();
            assert_eq!(f.inertia().negative, 0, "{parts:?} {ordering:?}");
            assert_eq!(f.inertia().positive, n, "{parts:?} {ordering:?}");
            let mut x = rhs.clone();
            f.solve_in_place(x.as_mut());
            // Residual of (A + B/2) x = rhs.
            let mut r = &a * &x;
            for i in 0..n {
                for j in 0..9 {
                    r[(i, j)] += 0.5 * b[i] * x[(i, j)] - rhs[(i, j)];
                    assert!(r[(i, j)].abs() <= 1e-10, "{parts:?} {ordering:?}");
                }
            }
        }
    }
}
