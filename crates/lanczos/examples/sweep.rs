//! Timing sweep:
//! `cargo run --release --example sweep -p cqhb-lanczos -- MESH K [BLOCK [BASIS [SLICE]]] [ORDERING]`.
//!
//! `MESH` is an icosphere level or a mesh path; `ORDERING` (a trailing
//! non-numeric argument) is `amd` or `natural`, with `--features
//! nested-dissection` also `nd`, `ls` or `nd:leaf=128,...` (see
//! `examples/common/mod.rs`); default: the library's default.
#![allow(clippy::print_stdout, clippy::unwrap_used)]

mod common;

use cqhb_lanczos::{MassMatrix, Params, Pencil, solve};

fn main() {
    let mut raw: Vec<String> = std::env::args().skip(1).collect();
    let mesh = if raw.is_empty() {
        "5".to_string()
    } else {
        raw.remove(0)
    };
    let ordering = match raw.last() {
        Some(a) if a.parse::<usize>().is_err() => {
            let o = common::ordering(a).unwrap();
            raw.pop();
            Some(o)
        }
        _ => None,
    };
    let args: Vec<usize> = raw.iter().map(|a| a.parse().unwrap()).collect();
    let k = args.first().copied().unwrap_or(50);
    let (lap, d) = common::laplacian(&mesh).unwrap();
    let d = &d;
    let p = Pencil::new(lap.stiffness.as_ref(), MassMatrix::Diagonal(d)).unwrap();
    let mut params = Params::with_k(k);
    if let Some(o) = ordering {
        params.ordering = o;
    }
    if let Some(b) = args.get(1)
        && *b > 0
    {
        params.block_size = Some(*b);
    }
    if let Some(m) = args.get(2).filter(|m| **m > 0) {
        params.max_basis = Some(*m);
    }
    if let Some(s) = args.get(3) {
        params.slice_size = *s;
        params.slice_threshold = *s;
    }
    for _ in 0..2 {
        let t = std::time::Instant::now();
        let eig = solve(&p, &params).unwrap();
        let i = &eig.info;
        // max |ΦᵀBΦ − I|
        let bphi = faer::Mat::<f64>::from_fn(eig.vectors.nrows(), eig.vectors.ncols(), |r, c| {
            d[r] * eig.vectors[(r, c)]
        });
        let g = eig.vectors.transpose() * &bphi;
        let mut orth = 0.0f64;
        for r in 0..g.nrows() {
            for c in 0..g.ncols() {
                let e = if r == c { 1.0 } else { 0.0 };
                orth = orth.max((g[(r, c)] - e).abs());
            }
        }
        println!(
            "ordering={:?} n={} k={k} b={} m={} total={:.3}s factor={:.3}s solve={:.3}s [op {:.3} orth {:.3} rr {:.3} res {:.3}] iters={} restarts={} solves={} maxres={:.1e} orth={orth:.1e} checks={:?} wall={:.3}",
            params.ordering,
            i.n,
            i.block_size,
            i.max_basis,
            i.total_seconds,
            i.factor_seconds,
            i.solve_seconds,
            i.profile.operator_seconds,
            i.profile.orthogonalize_seconds,
            i.profile.restart_seconds,
            i.profile.residual_seconds,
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
