//! Property test: random sparse SPD pencils against the dense solver.
#![allow(clippy::needless_range_loop, clippy::unwrap_used)]

mod common;

use cqhb_lanczos::{MassMatrix, Params, Pencil, Shift, dense_eigen, solve};
use faer::Par;
use faer::sparse::{SparseColMat, Triplet};
use proptest::prelude::*;

/// A = MᵀM + shift·I for a random sparse M (a few entries per row), both
/// triangles stored; B a random positive diagonal.
fn pencil_parts(n: usize, seed: u64) -> (SparseColMat<usize, f64>, Vec<f64>) {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut m = vec![vec![0.0; n]; n];
    for row in m.iter_mut() {
        for _ in 0..3 {
            let j = (next() * n as f64) as usize % n;
            row[j] += next() - 0.5;
        }
    }
    let mut t = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let v: f64 = (0..n).map(|r| m[r][i] * m[r][j]).sum();
            let v = if i == j { v + 0.01 } else { v };
            if v != 0.0 {
                t.push(Triplet::new(i, j, v));
            }
        }
    }
    let a = SparseColMat::try_new_from_triplets(n, n, &t).unwrap();
    let b = (0..n).map(|_| 0.5 + next()).collect();
    (a, b)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 6, ..ProptestConfig::default() })]
    #[test]
    fn random_pencils_match_dense(n in 120usize..200, seed in any::<u64>(), k in 3usize..12) {
        let (a, b) = pencil_parts(n, seed);
        let p = Pencil::new(a.as_ref(), MassMatrix::Diagonal(&b)).unwrap();
        let params = Params {
            k,
            dense_threshold: 0,
            block_size: Some(4),
            shift: Shift::Value(0.0),
            ..Params::default()
        };
        let eig = solve(&p, &params).unwrap();
        common::check_eigen(&p, &eig, 1e-10);
        let (dv, _) = dense_eigen(&p, Par::Seq).unwrap();
        for j in 0..k {
            prop_assert!((eig.values[j] - dv[j]).abs() <= 1e-9 * dv[j].abs().max(dv[k].abs()),
                "pair {}: {} vs {}", j, eig.values[j], dv[j]);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]
    /// The interleaved supernodal solve against faer's solve and against
    /// the residual: any width (groups of eight, padded, and the one- and
    /// two-column fallback), definite and indefinite shifts, both orderings.
    #[test]
    fn block_solve_matches_faer_and_the_residual(
        n in 80usize..180,
        seed in any::<u64>(),
        width in 1usize..20,
        sigma in prop_oneof![Just(-0.01), 0.5f64..3.0],
        natural in any::<bool>(),
    ) {
        use cqhb_lanczos::{Factorization, Ordering};
        let (a, b) = pencil_parts(n, seed);
        let p = Pencil::new(a.as_ref(), MassMatrix::Diagonal(&b)).unwrap();
        let ordering = if natural { Ordering::Natural } else { Ordering::Amd };
        let Ok(f) = Factorization::new(&p, sigma, ordering, Par::Seq) else {
            // A shift on an eigenvalue (singular): nothing to compare.
            return Ok(());
        };
        let rhs = faer::Mat::<f64>::from_fn(n, width, |i, j| ((i * 31 + j * 7) % 23) as f64 - 11.0);
        let mut x = rhs.clone();
        let mut y = rhs.clone();
        f.solve_in_place(x.as_mut());
        f.solve_in_place_reference(y.as_mut());
        let scale = y.norm_max();
        prop_assert!((&x - &y).norm_max() <= 1e-10 * scale, "solves differ");
        // With the mass scaling fused: K⁻¹ B rhs.
        let mut z = rhs.clone();
        f.solve_scaled_in_place(z.as_mut(), Some(&b));
        let mut bz = faer::Mat::<f64>::from_fn(n, width, |i, j| b[i] * rhs[(i, j)]);
        f.solve_in_place_reference(bz.as_mut());
        prop_assert!((&z - &bz).norm_max() <= 1e-10 * bz.norm_max(), "scaled solves differ");
        let mut kx = faer::Mat::<f64>::zeros(n, width);
        p.apply_shifted(kx.as_mut(), x.as_ref(), sigma);
        let res = (&kx - &rhs).norm_max() / rhs.norm_max();
        prop_assert!(res <= 1e-8, "residual {res:e}");
    }
}
