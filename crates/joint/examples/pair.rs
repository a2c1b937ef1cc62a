//! Couples two shared meshes end to end (mesh → (W, D) → eigenbasis →
//! coupled basis) and prints the paper's diagnostics, for checking the
//! defaults on real data:
//!
//! `cargo run --release -p cqhb-joint --example pair -- MESH_A MESH_B [PAIRS|identity] [L] [lbfgs|tr|gd]`
//!
//! With `identity` (default), vertex i ↔ vertex i (poses of one
//! connectivity, e.g. `cat-lion/cat-reference.obj cat-lion/cat-01.obj`) and
//! `L` (default 40) evenly spaced vertices couple the bases; otherwise PAIRS
//! is a 0-based `i j` file (e.g. `cat-lion/markers-55.txt`). Paths are
//! relative to the shared data folder. k = 20, k' = 40 as in the paper.
#![allow(clippy::print_stdout, clippy::unwrap_used)]

use cqhb_joint::{CoupleParams, Coupling, JointError, ShapeSpectrum, couple};
#[path = "../benches/problems/mod.rs"]
mod problems;

use problems::eigs;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let data = cqhb_testdata::data_dir().expect("no shared data");
    let (a, b) = (data.join(&args[0]), data.join(&args[1]));
    let (k, k_prime) = (20, 40);
    let (ea, eb) = (eigs(&a, k_prime), eigs(&b, k_prime));
    let (pa, pb): (Vec<usize>, Vec<usize>) = match args.get(2).map(String::as_str) {
        None | Some("identity") => {
            let l: usize = args.get(3).map_or(40, |s| s.parse().unwrap());
            let n = ea.vectors.nrows();
            let idx: Vec<usize> = (0..l).map(|i| i * n / l).collect();
            (idx.clone(), idx)
        }
        Some(file) => {
            let pairs = cqhb_mesh::corr::read_pairs(
                data.join(file),
                cqhb_mesh::corr::IndexBase::Zero,
                [None, None],
            )
            .unwrap();
            pairs.iter().map(|p| (p[0] as usize, p[1] as usize)).unzip()
        }
    };
    let shapes = [
        ShapeSpectrum::new(ea.values.clone()),
        ShapeSpectrum::new(eb.values.clone()),
    ];
    let coupling =
        Coupling::from_correspondences(0, 1, ea.vectors.as_ref(), &pa, eb.vectors.as_ref(), &pb)
            .unwrap();
    let mut params = CoupleParams::new(k);
    params.optimizer.method = match args.get(4).map(String::as_str) {
        None | Some("lbfgs") => cqhb_joint::optimize::Method::Lbfgs,
        Some("tr") => cqhb_joint::optimize::Method::TrustRegion,
        Some("gd") => cqhb_joint::optimize::Method::GradientDescent,
        Some(m) => panic!("unknown method {m}"),
    };
    let start = std::time::Instant::now();
    let info = match couple(&shapes, &[coupling], &params) {
        Ok((_, info)) => info,
        Err(JointError::NotConverged { info, .. }) => {
            println!("(not converged within the budget; best point reported)");
            *info
        }
        Err(e) => panic!("{e}"),
    };
    println!(
        "{} points, optimize {:.3} s, {} iterations, {} Hessian products, {:?}",
        pa.len(),
        start.elapsed().as_secs_f64(),
        info.optimizer.iterations,
        info.optimizer.hessian_products,
        info.optimizer.stop_reason
    );
    println!(
        "off/diag ratio   before {:?} after {:?}",
        info.initial_off_diagonal_ratio, info.off_diagonal_ratio
    );
    println!(
        "coupling residual before {:?} after {:?}",
        info.initial_coupling_residual, info.coupling_residual
    );
}
