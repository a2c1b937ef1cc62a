//! How well the coupled problem's preconditioner models the Riemannian
//! Hessian at the converged point of a real pair: the spectrum of the
//! preconditioned Hessian in an orthonormal basis of the tangent space, and
//! the preconditioned CG steps to reduce a fixed right-hand side by 0.2,
//! 0.05 and 0.01 (what the trust region's inner solver pays in its local
//! phase), for
//!
//! - `none`: no preconditioner;
//! - `P0`: the problem's preconditioner (`preconditioner.rs`: penalty
//!   curvature of the eigenbasis, coupling exact, column by column);
//! - `rotated`: a candidate built at the point — per shape the basis
//!   $[A_s, A_s^\perp]$, the diagonal of the true Riemannian Hessian in that
//!   basis (penalty and $-\xi\operatorname{sym}(A^\top\nabla f)$ terms, a
//!   floor of $10^{-3}$ of its mean) plus the coupling, exact, column by column.
//!
//! `cargo run --release -p cqhb-joint --example spectrum -- [MESH_A MESH_B PAIRS]`
//! (paths relative to the shared data folder, or absolute; PAIRS a 0-based
//! `i j` file; default cat-reference ↔ lion-reference with the 55 markers).
//! Dense and slow (a few seconds): a measuring tool, not a code path.
#![allow(
    clippy::print_stdout,
    clippy::unwrap_used,
    clippy::needless_range_loop,
    missing_docs
)]

#[path = "../benches/problems/mod.rs"]
mod problems;

use cqhb_joint::{Cost, CoupleParams, CoupledProblem, JointError, couple};
use faer::{Mat, Side};

fn flat(x: &[Mat<f64>]) -> Vec<f64> {
    let mut v = Vec::new();
    for m in x {
        for j in 0..m.ncols() {
            v.extend_from_slice(m.col_as_slice(j));
        }
    }
    v
}

fn mats(v: &[f64], like: &[Mat<f64>]) -> Vec<Mat<f64>> {
    let mut o = 0;
    like.iter()
        .map(|m| {
            let r = Mat::from_fn(m.nrows(), m.ncols(), |i, j| v[o + j * m.nrows() + i]);
            o += m.nrows() * m.ncols();
            r
        })
        .collect()
}

/// Spectrum of $L^\top H L$ with $LL^\top$ = `kinv` (tangent coordinates).
fn spectrum(label: &str, h: &Mat<f64>, kinv: &Mat<f64>) {
    let l = kinv.llt(Side::Lower).unwrap().L().to_owned();
    let m = l.transpose() * h * &l;
    let m = Mat::from_fn(m.nrows(), m.ncols(), |i, j| 0.5 * (m[(i, j)] + m[(j, i)]));
    let e = m.self_adjoint_eigen(Side::Lower).unwrap();
    let s: Vec<f64> = (0..m.nrows()).map(|i| e.S()[i]).collect();
    let n = s.len();
    let negative = s.iter().filter(|v| **v <= 0.0).count();
    let pos: Vec<f64> = s.iter().copied().filter(|v| *v > 0.0).collect();
    let q = |f: f64| pos[((pos.len() - 1) as f64 * f) as usize];
    println!(
        "{label:>8}: dim {n}, {negative} <= 0, min {:.2e} q01 {:.2e} q10 {:.2e} q50 {:.2e} q90 {:.2e} q99 {:.2e} max {:.2e}",
        s[0],
        q(0.01),
        q(0.1),
        q(0.5),
        q(0.9),
        q(0.99),
        s[n - 1]
    );
}

/// Preconditioned CG steps on $Hy = b$ until $\lVert r\rVert \le$ `tol` $\lVert b\rVert$.
fn pcg(h: &Mat<f64>, m: &Mat<f64>, b: &[f64], tol: f64) -> usize {
    let n = b.len();
    let mv = |a: &Mat<f64>, v: &[f64]| -> Vec<f64> {
        (0..n)
            .map(|i| (0..n).map(|j| a[(i, j)] * v[j]).sum())
            .collect()
    };
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let mut r = b.to_vec();
    let r0 = dot(&r, &r).sqrt();
    let mut p = mv(m, &r);
    let mut zr = dot(&p, &r);
    for it in 1..=5000 {
        let hp = mv(h, &p);
        let alpha = zr / dot(&p, &hp);
        for i in 0..n {
            r[i] -= alpha * hp[i];
        }
        if dot(&r, &r).sqrt() <= tol * r0 {
            return it;
        }
        let z = mv(m, &r);
        let zr_new = dot(&z, &r);
        let beta = zr_new / zr;
        zr = zr_new;
        for i in 0..n {
            p[i] = z[i] + beta * p[i];
        }
    }
    usize::MAX
}

fn main() {
    let data = cqhb_testdata::data_dir().expect("no shared data ($CQHB_DATA or ../shared/data)");
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (a, b, pairs) = match args.as_slice() {
        [a, b, p] => (a.as_str(), b.as_str(), p.as_str()),
        _ => (
            "cat-lion/cat-reference.obj",
            "cat-lion/lion-reference.obj",
            "cat-lion/markers-55.txt",
        ),
    };
    let (shapes, c) = problems::real_problem(&data, a, b, pairs);
    let params = CoupleParams::new(problems::K);
    let x = match couple(&shapes, &c, &params) {
        Ok((x, _)) => x,
        Err(JointError::NotConverged { best, .. }) => best,
        Err(e) => panic!("{e}"),
    };
    let problem = CoupledProblem::with_params(&shapes, &c, &params).unwrap();
    let k = problems::K;
    let kps = [x[0].nrows(), x[1].nrows()];
    let offs = [0, kps[0] * k];
    let n = (kps[0] + kps[1]) * k;
    // S_s = sym(A_sᵀ ∇_s f).
    let mut g: Vec<Mat<f64>> = x.iter().map(|m| Mat::zeros(m.nrows(), m.ncols())).collect();
    problem.value_and_gradient(&x, &mut g);
    let sym: Vec<Mat<f64>> = x
        .iter()
        .zip(&g)
        .map(|(a, g)| {
            let m = a.transpose() * g;
            Mat::from_fn(k, k, |i, j| 0.5 * (m[(i, j)] + m[(j, i)]))
        })
        .collect();
    // Per shape W_s = [A_s, A_s⊥]; tangent basis U: A(e_i e_jᵀ − e_j e_iᵀ)/√2 and A⊥ e_a e_jᵀ.
    let ws: Vec<Mat<f64>> = x
        .iter()
        .map(|a| {
            let q = a.qr().compute_Q();
            Mat::from_fn(a.nrows(), a.nrows(), |r, cc| {
                if cc < k { a[(r, cc)] } else { q[(r, cc)] }
            })
        })
        .collect();
    let mut cols: Vec<Vec<f64>> = Vec::new();
    // (shape, row of the rotated basis, column) → basis vector.
    let mut index = std::collections::HashMap::new();
    for (s, w) in ws.iter().enumerate() {
        let kp = kps[s];
        let push = |cols: &mut Vec<Vec<f64>>, entries: &[(usize, usize, f64)]| {
            let mut v = vec![0.0; n];
            for &(row, col, c) in entries {
                for i in 0..kp {
                    v[offs[s] + col * kp + i] += c * w[(i, row)];
                }
            }
            cols.push(v);
        };
        let h = std::f64::consts::FRAC_1_SQRT_2;
        for i in 0..k {
            for j in i + 1..k {
                index.insert((s, i, j), cols.len());
                index.insert((s, j, i), cols.len());
                push(&mut cols, &[(i, j, h), (j, i, -h)]);
            }
        }
        for row in k..kp {
            for j in 0..k {
                index.insert((s, row, j), cols.len());
                push(&mut cols, &[(row, j, 1.0)]);
            }
        }
    }
    let t = cols.len();
    let u = Mat::from_fn(n, t, |i, j| cols[j][i]);
    // The Riemannian Hessian Uᵀ(∇²f U − U S) (Uᵀ projects).
    let mut hr = Mat::<f64>::zeros(n, n);
    for c0 in 0..n {
        let mut e = vec![0.0; n];
        e[c0] = 1.0;
        let mut out: Vec<Mat<f64>> = x.iter().map(|m| Mat::zeros(m.nrows(), m.ncols())).collect();
        problem.hessian_vector(&x, &mats(&e, &x), &mut out);
        for (r, v) in flat(&out).into_iter().enumerate() {
            hr[(r, c0)] = v;
        }
    }
    for s in 0..2 {
        for j in 0..k {
            for m in 0..k {
                for i in 0..kps[s] {
                    hr[(offs[s] + j * kps[s] + i, offs[s] + m * kps[s] + i)] -= sym[s][(m, j)];
                }
            }
        }
    }
    let ht = u.transpose() * &hr * &u;
    let ht = Mat::from_fn(t, t, |i, j| 0.5 * (ht[(i, j)] + ht[(j, i)]));
    // P0 in ambient coordinates, then in tangent ones.
    let mut p0 = Mat::<f64>::zeros(n, n);
    for c0 in 0..n {
        let mut e = vec![0.0; n];
        e[c0] = 1.0;
        problem.precondition_flat(&x, &mut [&mut e]);
        for (r, v) in e.into_iter().enumerate() {
            p0[(r, c0)] = v;
        }
    }
    let p0 = Mat::from_fn(n, n, |i, j| 0.5 * (p0[(i, j)] + p0[(j, i)]));
    let kinv0 = u.transpose() * &p0 * &u;
    // The candidate: per column j, W(E'_j + 2μ J'ᵀJ')⁻¹Wᵀ with J' = [R_s W_s, −R_t W_t].
    let scales = problem.row_scales()[0];
    let jr = {
        let js = Mat::from_fn(c[0].rows_source.nrows(), kps[0], |i, j| {
            scales[0] * c[0].rows_source[(i, j)]
        });
        let jt = Mat::from_fn(c[0].rows_target.nrows(), kps[1], |i, j| {
            -scales[1] * c[0].rows_target[(i, j)]
        });
        let (a, b) = (&js * &ws[0], &jt * &ws[1]);
        Mat::from_fn(js.nrows(), kps[0] + kps[1], |i, j| {
            if j < kps[0] {
                a[(i, j)]
            } else {
                b[(i, j - kps[0])]
            }
        })
    };
    let nb = kps[0] + kps[1];
    let hc = (jr.transpose() * &jr) * faer::Scale(2.0 * problem.mu());
    let wb = Mat::from_fn(nb, nb, |r, cc| match (r < kps[0], cc < kps[0]) {
        (true, true) => ws[0][(r, cc)],
        (false, false) => ws[1][(r - kps[0], cc - kps[0])],
        _ => 0.0,
    });
    let mut p4 = Mat::<f64>::zeros(n, n);
    for j in 0..k {
        let loc = |s: usize, i: usize| if s == 0 { i } else { kps[0] + i };
        let mut diag = vec![f64::NAN; nb];
        for s in 0..2 {
            for i in (0..kps[s]).filter(|&i| i != j) {
                let tc = index[&(s, i, j)];
                let (li, lj) = (loc(s, i), loc(s, j));
                let coupling = if i < k {
                    0.5 * (hc[(li, li)] + hc[(lj, lj)])
                } else {
                    hc[(li, li)]
                };
                diag[li] = ht[(tc, tc)] - coupling;
            }
        }
        let mean = diag
            .iter()
            .filter(|v| v.is_finite())
            .map(|v| v.abs())
            .sum::<f64>()
            / nb as f64;
        let mut kj = hc.clone();
        for (l, d) in diag.iter().enumerate() {
            kj[(l, l)] += if d.is_finite() {
                d.max(1e-3 * mean)
            } else {
                mean
            };
        }
        let inv = faer::linalg::solvers::DenseSolveCore::inverse(&kj.llt(Side::Lower).unwrap());
        let pj = &wb * &inv * wb.transpose();
        let id: Vec<usize> = (0..2)
            .flat_map(|s| (0..kps[s]).map(move |i| offs[s] + j * kps[s] + i))
            .collect();
        for a in 0..nb {
            for b in 0..nb {
                p4[(id[a], id[b])] = pj[(a, b)];
            }
        }
    }
    let kinv4 = u.transpose() * &p4 * &u;
    let identity = Mat::<f64>::identity(t, t);
    for (label, m) in [("none", &identity), ("P0", &kinv0), ("rotated", &kinv4)] {
        spectrum(label, &ht, m);
    }
    // A fixed right-hand side (deterministic, entries in [-1/2, 1/2)).
    let mut state = 1u64;
    let rhs: Vec<f64> = (0..t)
        .map(|_| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        })
        .collect();
    for tol in [0.2, 0.05, 0.01] {
        println!(
            "PCG steps to {tol}: none {}, P0 {}, rotated {}",
            pcg(&ht, &identity, &rhs, tol),
            pcg(&ht, &kinv0, &rhs, tol),
            pcg(&ht, &kinv4, &rhs, tol)
        );
    }
}
