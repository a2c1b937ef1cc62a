//! Throughput of the factorization's multi-right-hand-side solve:
//! `cargo run --release -p cqhb-lanczos --example solve_rhs -- LEVEL`.
#![allow(clippy::print_stdout, clippy::unwrap_used)]

use cqhb_lanczos::{Factorization, MassMatrix, Pencil};
use cqhb_laplacian::{Mass, Params as LapParams, assemble};
use faer::{Mat, Par};

fn main() {
    let level: u32 = std::env::args().nth(1).map_or(6, |a| a.parse().unwrap());
    let mesh = cqhb_mesh::synthetic::icosphere(level).unwrap();
    let (lap, _) = assemble(&mesh, &LapParams::default()).unwrap();
    let Mass::Diagonal(d) = &lap.mass else {
        panic!()
    };
    let p = Pencil::new(lap.stiffness.as_ref(), MassMatrix::Diagonal(d)).unwrap();
    let f = Factorization::new(&p, -1e-3, Default::default(), Par::Seq).unwrap();
    let n = p.n();
    println!(
        "factor_len={} symbolic={:.4}s numeric={:.4}s",
        f.factor_len(),
        f.symbolic_seconds(),
        f.numeric_seconds()
    );
    println!("factor_len={}", f.factor_len());
    // Optional: one width and a repetition count (for `perf stat`).
    let only: Option<usize> = std::env::args().nth(2).map(|a| a.parse().unwrap());
    let reps: usize = std::env::args().nth(3).map_or(15, |a| a.parse().unwrap());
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
