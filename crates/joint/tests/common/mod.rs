//! Seeded random test data shared by the integration tests.
#![allow(dead_code)]

use cqhb_mesh::synthetic::Rng;
use faer::Mat;

/// An `r × c` matrix of standard normal entries.
pub fn gaussian(rng: &mut Rng, r: usize, c: usize) -> Mat<f64> {
    let mut m = Mat::zeros(r, c);
    for j in 0..c {
        for i in 0..r {
            m[(i, j)] = rng.normal();
        }
    }
    m
}

/// A random point of St(n, p): Q of a Gaussian matrix (Haar up to column signs).
pub fn stiefel(rng: &mut Rng, n: usize, p: usize) -> Mat<f64> {
    let g = gaussian(rng, n, p);
    g.qr().compute_thin_Q()
}

/// A random orthogonal matrix with the block structure of `blocks`
/// (consecutive sizes summing to n): each diagonal block a random
/// orthogonal matrix (random determinant), zero elsewhere.
pub fn block_orthogonal(rng: &mut Rng, blocks: &[usize]) -> Mat<f64> {
    let n: usize = blocks.iter().sum();
    let mut o = Mat::zeros(n, n);
    let mut lo = 0;
    for &b in blocks {
        let q = stiefel(rng, b, b);
        let flip = if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
        for j in 0..b {
            for i in 0..b {
                let s = if j == 0 { flip } else { 1.0 };
                o[(lo + i, lo + j)] = s * q[(i, j)];
            }
        }
        lo += b;
    }
    o
}

/// Eigenvalues constant on the blocks: block `i` gets value `i` (so 0 first).
pub fn block_evals(blocks: &[usize]) -> Vec<f64> {
    blocks
        .iter()
        .enumerate()
        .flat_map(|(i, &b)| std::iter::repeat_n(i as f64, b))
        .collect()
}

/// Ascending random eigenvalues, the first 0, spread like a 2-D Laplacian.
pub fn random_evals(rng: &mut Rng, k_prime: usize) -> Vec<f64> {
    let mut v: Vec<f64> = (0..k_prime)
        .map(|i| {
            if i == 0 {
                0.0
            } else {
                i as f64 * (1.0 + 0.5 * rng.uniform())
            }
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v
}

/// `x * y`.
pub fn mul(x: &Mat<f64>, y: &Mat<f64>) -> Mat<f64> {
    x * y
}

/// Frobenius norm of `x - y`.
pub fn dist(x: &Mat<f64>, y: &Mat<f64>) -> f64 {
    (x - y).norm_l2()
}

/// `‖XᵀX − I‖_F`.
pub fn orth_error(x: &Mat<f64>) -> f64 {
    let g = x.transpose() * x;
    dist(&g, &Mat::identity(x.ncols(), x.ncols()))
}
