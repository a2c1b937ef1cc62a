//! Compares the optimizers on the synthetic problems of `benches/couple.rs`
//! (k = 20, k' = 40, l = 40): iterations, Hessian products, evaluations,
//! time per solve (best of `REPEATS`), stop reason.
//!
//! `cargo run --release -p cqhb-joint --example methods`
#![allow(clippy::print_stdout, clippy::unwrap_used)]

#[path = "../benches/problems/mod.rs"]
mod problems;

use cqhb_joint::optimize::Method;
use cqhb_joint::{CoupleInfo, CoupleParams, Coupling, JointError, ShapeSpectrum, couple};
use problems::{K, four_shape_problem, near_isometric_problem, random_problem};

const REPEATS: usize = 3;

fn run(shapes: &[ShapeSpectrum], couplings: &[Coupling], params: &CoupleParams) -> CoupleInfo {
    match couple(shapes, couplings, params) {
        Ok((_, info)) => info,
        Err(JointError::NotConverged { info, .. }) => *info,
        Err(e) => panic!("{e}"),
    }
}

fn main() {
    type Maker = fn(u64) -> (Vec<ShapeSpectrum>, Vec<Coupling>);
    for (name, make) in [
        ("random", random_problem as Maker),
        ("near_isometric", near_isometric_problem as Maker),
        ("four_shapes", four_shape_problem as Maker),
    ] {
        for seed in 1..=2 {
            let (shapes, couplings) = make(seed);
            for (label, method, precondition) in [
                ("lbfgs", Method::Lbfgs, true),
                ("lbfgs-noprec", Method::Lbfgs, false),
                ("tr", Method::TrustRegion, true),
                ("tr-noprec", Method::TrustRegion, false),
            ] {
                let mut p = CoupleParams::new(K);
                p.optimizer.method = method;
                p.optimizer.precondition = precondition;
                let mut best = f64::INFINITY;
                let mut info = None;
                for _ in 0..REPEATS {
                    let t = std::time::Instant::now();
                    let i = run(&shapes, &couplings, &p);
                    best = best.min(t.elapsed().as_secs_f64());
                    info = Some(i);
                }
                let info = info.unwrap();
                let o = &info.optimizer;
                println!(
                    "{name:>15} seed {seed} {label:>13}: {:5} it {:6} hv {:5} ev {:8.2} ms  {:?}  f = {:.10e}  |g| = {:.2e} ratio {:.4?}",
                    o.iterations,
                    o.hessian_products,
                    o.evaluations,
                    best * 1e3,
                    o.stop_reason,
                    o.final_objective,
                    o.final_gradient_norm,
                    info.off_diagonal_ratio,
                );
            }
        }
    }
}
