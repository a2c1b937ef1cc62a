//! Timing sweep: `cargo run --release --example sweep -p cqhb-lanczos -- LEVEL K [BLOCK [BASIS]]`.
#![allow(clippy::print_stdout, clippy::unwrap_used)]

use cqhb_lanczos::{MassMatrix, Params, Pencil, solve};
use cqhb_laplacian::{Mass, Params as LapParams, assemble};

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let level = args.first().copied().unwrap_or(5) as u32;
    let k = args.get(1).copied().unwrap_or(50);
    let mesh = cqhb_mesh::synthetic::icosphere(level).unwrap();
    let (lap, _) = assemble(&mesh, &LapParams::default()).unwrap();
    let Mass::Diagonal(d) = &lap.mass else {
        panic!()
    };
    let p = Pencil::new(lap.stiffness.as_ref(), MassMatrix::Diagonal(d)).unwrap();
    let mut params = Params::with_k(k);
    if let Some(b) = args.get(2) {
        if *b > 0 {
            params.block_size = Some(*b);
        }
    }
    if let Some(m) = args.get(3).filter(|m| **m > 0) {
        params.max_basis = Some(*m);
    }
    if let Some(s) = args.get(4) {
        params.slice_size = *s;
        params.slice_threshold = *s;
    }
    for _ in 0..2 {
        let t = std::time::Instant::now();
        let eig = solve(&p, &params).unwrap();
        let i = &eig.info;
        println!(
            "n={} k={k} b={} m={} total={:.3}s factor={:.3}s solve={:.3}s iters={} restarts={} solves={} maxres={:.1e} checks={:?} wall={:.3}",
            i.n,
            i.block_size,
            i.max_basis,
            i.total_seconds,
            i.factor_seconds,
            i.solve_seconds,
            i.iterations,
            i.restarts,
            i.solves,
            i.max_residual(),
            i.inertia_checks
                .iter()
                .map(|c| (c.expected, c.found))
                .collect::<Vec<_>>(),
            t.elapsed().as_secs_f64()
        );
    }
}
