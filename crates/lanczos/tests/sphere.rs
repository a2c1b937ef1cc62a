//! The unit icosphere: eigenvalues $l(l+1)$ with multiplicity $2l+1$.
#![allow(clippy::needless_range_loop, clippy::print_stderr, clippy::unwrap_used)]

mod common;

use cqhb_lanczos::{Params, solve};
use cqhb_mesh::synthetic::{icosphere, jitter_tangential};

/// Groups ascending values into clusters of the exact spectrum l(l+1).
fn cluster_counts(values: &[f64], lmax: usize) -> Vec<usize> {
    let mut counts = vec![0; lmax + 1];
    for &v in values {
        // nearest l
        let l = (0..=lmax)
            .min_by(|&a, &b| {
                let ea = (v - (a * (a + 1)) as f64).abs();
                let eb = (v - (b * (b + 1)) as f64).abs();
                ea.total_cmp(&eb)
            })
            .unwrap();
        counts[l] += 1;
    }
    counts
}

#[test]
fn icosphere_every_copy_found_and_error_shrinks() {
    // k = 49 = 1 + 3 + ... + 13: clusters l = 0..6 exactly.
    let k = 49;
    let mut errs = Vec::new();
    for level in [3u32, 4, 5] {
        let mesh = icosphere(level).unwrap();
        let lap = common::laplacian(&mesh);
        let p = common::pencil(&lap);
        let params = Params {
            k,
            dense_threshold: 0,
            ..Params::default()
        };
        let eig = solve(&p, &params).unwrap();
        common::check_eigen(&p, &eig, 1e-10);
        let counts = cluster_counts(&eig.values, 6);
        assert_eq!(
            counts,
            vec![1, 3, 5, 7, 9, 11, 13],
            "level {level}: {:?}",
            eig.values
        );
        let err = eig
            .values
            .iter()
            .zip(
                counts
                    .iter()
                    .enumerate()
                    .flat_map(|(l, &c)| std::iter::repeat_n(l, c)),
            )
            .map(|(v, l)| (v - (l * (l + 1)) as f64).abs() / ((l * (l + 1)) as f64).max(1.0))
            .fold(0.0f64, f64::max);
        eprintln!(
            "level {level}: max relative error {err:e}, info {:?}",
            eig.info
        );
        errs.push(err);
    }
    // O(h²): each level halves h, so the error drops by about 4.
    assert!(
        errs[1] < errs[0] / 3.0 && errs[2] < errs[1] / 3.0,
        "{errs:?}"
    );
}

#[test]
fn jittered_sphere_split_multiplicities_all_found() {
    let mesh = jitter_tangential(&icosphere(4).unwrap(), 0.1, 7).unwrap();
    let lap = common::laplacian(&mesh);
    let p = common::pencil(&lap);
    let k = 36;
    let params = Params {
        k,
        dense_threshold: 0,
        ..Params::default()
    };
    let eig = solve(&p, &params).unwrap();
    common::check_eigen(&p, &eig, 1e-10);
    assert_eq!(cluster_counts(&eig.values, 5), vec![1, 3, 5, 7, 9, 11]);
    // Inertia between the found eigenvalues: exactly j below the midpoint
    // of values j−1 and j.
    for j in [1, 4, 9, 16, 25, 35] {
        let s = 0.5 * (eig.values[j - 1] + eig.values[j]);
        assert_eq!(cqhb_lanczos::count_below(&p, s).unwrap(), j, "below {s}");
    }
}
