//! Factorization and multi-right-hand-side solve timings:
//! `cargo run --release -p cqhb-lanczos --example solve_rhs -- MESH [WIDTH [REPS [ORDERING]]]`.
//!
//! `MESH` is an icosphere level or a mesh path; `ORDERING` is `amd`
//! (default) or `natural`, and with `--features nested-dissection` also
//! `nd`, `ls` or `nd:leaf=128,imb=20,...` (see `examples/common/mod.rs`). Prints the factor length, the minimum
//! symbolic (ordering included) and numeric factorization times over
//! `REPS` repetitions, and the minimum solve times, the crate's
//! interleaved solve alternated with faer's (checked equal to 1e-12).
#![allow(clippy::print_stdout, clippy::unwrap_used)]

mod common;

use cqhb_lanczos::{Factorization, MassMatrix, Pencil};
use faer::{Mat, Par};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mesh = args.first().map_or("6", String::as_str);
    let (lap, d) = common::laplacian(mesh).unwrap();
    let p = Pencil::new(lap.stiffness.as_ref(), MassMatrix::Diagonal(&d)).unwrap();
    // Optional: one width and a repetition count (for `perf stat`).
    let only: Option<usize> = args.get(1).map(|a| a.parse().unwrap());
    let reps: usize = args.get(2).map_or(15, |a| a.parse().unwrap());
    let ordering = common::ordering(args.get(3).map_or("amd", String::as_str)).unwrap();
    let fact_reps = reps.clamp(1, 5);
    let mut sym = f64::INFINITY;
    let mut num = f64::INFINITY;
    let mut f = Factorization::new(&p, -1e-3, ordering, Par::Seq).unwrap();
    for r in 0..fact_reps {
        if r > 0 {
            f = Factorization::new(&p, -1e-3, ordering, Par::Seq).unwrap();
        }
        sym = sym.min(f.symbolic_seconds());
        num = num.min(f.numeric_seconds());
    }
    for _ in 0..fact_reps {
        f.refactor(&p, -1e-3).unwrap();
        num = num.min(f.numeric_seconds());
    }
    let n = p.n();
    println!(
        "n={n} ordering={ordering:?} factor_len={} symbolic={sym:.4}s numeric={num:.4}s",
        f.factor_len()
    );
    let widths = match only {
        Some(w) => vec![w],
        None => vec![1, 4, 8, 12, 16, 24, 32, 48],
    };
    for rhs in widths {
        let mut x = Mat::<f64>::from_fn(n, rhs, |i, j| ((i * 7 + j * 13) % 17) as f64);
        let x0 = x.clone();
        // Alternate the crate's solve and faer's reference; the minimum
        // over repetitions is robust to other load.
        let (mut ours, mut faers) = (f64::INFINITY, f64::INFINITY);
        for _ in 0..reps {
            x.copy_from(&x0);
            let t = std::time::Instant::now();
            f.solve_in_place(x.as_mut());
            ours = ours.min(t.elapsed().as_secs_f64());
            let mut y = x0.clone();
            let t = std::time::Instant::now();
            f.solve_in_place_reference(y.as_mut());
            faers = faers.min(t.elapsed().as_secs_f64());
            let diff = (&x - &y).norm_max() / y.norm_max();
            assert!(diff < 1e-12, "solves differ by {diff:e}");
        }
        println!(
            "rhs={rhs:3} min solve={:.2} ms (faer {:.2} ms)  per vector={:.3} ms",
            ours * 1e3,
            faers * 1e3,
            ours * 1e3 / rhs as f64
        );
    }
}
