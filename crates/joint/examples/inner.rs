//! Timings of the trust region's building blocks on the bench problem
//! (k = 20, k' = 40, l = 40, random seed 1), best of 8 rounds:
//!
//! - default: `CoupledProblem::new`, one Hessian product, one
//!   preconditioner application and one value-and-gradient at the start;
//! - `CQHB_FULL=1`: a whole `couple` call against `CoupledProblem::new` +
//!   `minimize` and `minimize` on a reused problem (what `examples/count.rs`
//!   times), min and median of 15;
//! - `CQHB_GEMM=1`: faer's `matmul` on the product shapes of the inner step,
//!   with a plain and a transposed left operand.
//!
//! `cargo run --release -p cqhb-joint --example inner`
#![allow(clippy::print_stdout, clippy::unwrap_used)]

#[path = "../benches/problems/mod.rs"]
mod problems;

use std::hint::black_box;
use std::time::Instant;

use cqhb_joint::{Cost, CoupleParams, CoupledProblem};
use problems::K;

fn main() {
    if std::env::var_os("CQHB_FULL").is_some() {
        full();
    } else if std::env::var_os("CQHB_GEMM").is_some() {
        gemm_sizes();
    } else {
        operations();
    }
}

/// Microseconds per call of `f`, best of 8 rounds of `reps` calls.
fn best_us(reps: usize, mut f: impl FnMut()) -> f64 {
    (0..8)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..reps {
                f();
            }
            t.elapsed().as_secs_f64() / reps as f64 * 1e6
        })
        .fold(f64::INFINITY, f64::min)
}

fn operations() {
    let params = CoupleParams::new(K);
    let (shapes, couplings) = problems::random_problem(1);
    let setup = best_us(100, || {
        black_box(CoupledProblem::with_params(&shapes, &couplings, &params).unwrap());
    });
    let problem = CoupledProblem::with_params(&shapes, &couplings, &params).unwrap();
    let x0 = cqhb_joint::init::sign_init(&shapes, &couplings, K, Some(1e-3));
    let n: usize = x0.iter().map(|a| a.nrows() * a.ncols()).sum();
    let v: Vec<f64> = (0..n).map(|i| ((i as f64) * 0.37).sin()).collect();
    let mut out = vec![0.0; n];
    let hessian = best_us(20_000, || {
        problem.hessian_vector_flat(&x0, &v, &mut out);
    });
    let mut z = v.clone();
    let precondition = best_us(20_000, || {
        z.copy_from_slice(&v);
        problem.precondition_flat(&x0, &mut [&mut z]);
    });
    let mut g = x0.clone();
    let gradient = best_us(2_000, || {
        problem.value_and_gradient(&x0, &mut g);
    });
    let init = best_us(100, || {
        black_box(cqhb_joint::init::sign_init(
            &shapes,
            &couplings,
            K,
            Some(1e-3),
        ));
    });
    println!(
        "new {setup:.1} us, sign_init {init:.1} us, hessian {hessian:.2} us, \
         precondition {precondition:.2} us, value+gradient {gradient:.2} us"
    );
}

fn full() {
    let params = CoupleParams::new(K);
    let (shapes, couplings) = problems::random_problem(1);
    let x0 = cqhb_joint::init::sign_init(&shapes, &couplings, K, Some(1e-3));
    let reused = CoupledProblem::with_params(&shapes, &couplings, &params).unwrap();
    let stats = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        (v[0], v[v.len() / 2])
    };
    for round in 0..3 {
        let (mut whole, mut fresh, mut again) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..15 {
            let t = Instant::now();
            let _ = black_box(cqhb_joint::couple(&shapes, &couplings, &params));
            whole.push(t.elapsed().as_secs_f64() * 1e3);
            let t = Instant::now();
            let p = CoupledProblem::with_params(&shapes, &couplings, &params).unwrap();
            let _ = black_box(cqhb_joint::optimize::minimize(
                &p,
                p.manifold(),
                x0.clone(),
                &params.optimizer,
            ));
            fresh.push(t.elapsed().as_secs_f64() * 1e3);
            let t = Instant::now();
            let _ = black_box(cqhb_joint::optimize::minimize(
                &reused,
                reused.manifold(),
                x0.clone(),
                &params.optimizer,
            ));
            again.push(t.elapsed().as_secs_f64() * 1e3);
        }
        let ((w0, w1), (f0, f1), (a0, a1)) =
            (stats(&mut whole), stats(&mut fresh), stats(&mut again));
        println!(
            "round {round}: couple min {w0:.2} median {w1:.2} | new + minimize min {f0:.2} \
             median {f1:.2} | minimize (reused problem) min {a0:.2} median {a1:.2} ms"
        );
    }
}

fn gemm_sizes() {
    use faer::linalg::matmul::matmul;
    use faer::{Accum, Mat, Par};
    for (m, k, n) in [
        (40, 20, 20),
        (20, 40, 20),
        (40, 40, 20),
        (80, 40, 20),
        (40, 80, 20),
        (80, 20, 20),
    ] {
        let a = Mat::<f64>::from_fn(m, k, |i, j| (i as f64 + 0.3 * j as f64).sin());
        let at = Mat::<f64>::from_fn(k, m, |i, j| (j as f64 + 0.3 * i as f64).sin());
        let b = Mat::<f64>::from_fn(k, n, |i, j| (i as f64 * 0.7 + j as f64).cos());
        let mut c = Mat::<f64>::zeros(m, n);
        let plain = best_us(20_000, || {
            matmul(
                c.as_mut(),
                Accum::Add,
                a.as_ref(),
                b.as_ref(),
                1e-9,
                Par::Seq,
            );
        });
        let transposed = best_us(20_000, || {
            matmul(
                c.as_mut(),
                Accum::Add,
                at.as_ref().transpose(),
                b.as_ref(),
                1e-9,
                Par::Seq,
            );
        });
        println!(
            "{m}x{k}x{n}: {plain:.3} us ({:.1} GFLOP/s), transposed left operand {transposed:.3} us",
            2.0 * (m * k * n) as f64 / plain * 1e-3
        );
    }
}
