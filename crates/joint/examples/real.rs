//! Deterministic counts and optimizer time of the default trust region on
//! four real pairs (issue #16 item 6): cat ↔ lion with the 55 markers,
//! horse ↔ camel with the 124 markers, and the TOSCA pairs david0 ↔ david1
//! and cat0 ↔ dog0 (cross-class) with 25 evenly spaced rows of the `.vts`
//! ground truth; k = 20, k' = 40, the optimizer alone from the eq. 17 start,
//! best of `CQHB_REPEATS` (default 7).
//!
//! `cargo run --release -p cqhb-joint --example real`
#![allow(clippy::print_stdout, clippy::unwrap_used)]

#[path = "../benches/problems/mod.rs"]
mod problems;

use std::time::Instant;

use cqhb_joint::optimize::{OptimizeError, minimize};
use cqhb_joint::{CoupleParams, CoupledProblem, Coupling, ShapeSpectrum};
use problems::{K, KP, eigs, pair_problem};

/// 25 evenly spaced rows of two 1-based `.vts` lists.
fn tosca(data: &std::path::Path, a: &str, b: &str) -> (Vec<ShapeSpectrum>, Vec<Coupling>) {
    let dir = data.join("tosca-iso");
    let read = |n: &str| -> Vec<usize> {
        cqhb_mesh::corr::read_vts(dir.join("corres").join(format!("{n}.vts")), None)
            .unwrap()
            .into_iter()
            .map(|v| v as usize)
            .collect()
    };
    let (va, vb) = (read(a), read(b));
    let rows: Vec<usize> = (0..25).map(|i| i * va.len() / 25).collect();
    let (ea, eb) = (
        eigs(&dir.join(format!("{a}.off")), KP),
        eigs(&dir.join(format!("{b}.off")), KP),
    );
    let pa: Vec<usize> = rows.iter().map(|&r| va[r]).collect();
    let pb: Vec<usize> = rows.iter().map(|&r| vb[r]).collect();
    pair_problem(&ea, &eb, &pa, &pb)
}

fn main() {
    let repeats: usize = std::env::var("CQHB_REPEATS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(7);
    let data = cqhb_testdata::data_dir().expect("no shared data ($CQHB_DATA or ../shared/data)");
    let mut cases = vec![
        (
            "cat-lion",
            problems::real_problem(
                &data,
                "cat-lion/cat-reference.obj",
                "cat-lion/lion-reference.obj",
                "cat-lion/markers-55.txt",
            ),
        ),
        (
            "horse-camel",
            problems::real_problem(
                &data,
                "horse-camel/horse-reference.obj",
                "horse-camel/camel-reference.obj",
                "horse-camel/markers-124.txt",
            ),
        ),
    ];
    cases.push(("david", tosca(&data, "david0", "david1")));
    cases.push(("cat-dog", tosca(&data, "cat0", "dog0")));
    let mut params = CoupleParams::new(K);
    problems::trust_region_from_env(&mut params);
    for (name, (shapes, couplings)) in &cases {
        let problem = CoupledProblem::with_params(shapes, couplings, &params).unwrap();
        let x0 = cqhb_joint::init::sign_init(shapes, couplings, K, Some(1e-3));
        let mut best = f64::INFINITY;
        let mut last = None;
        for _ in 0..repeats {
            let t = Instant::now();
            let info = match minimize(&problem, problem.manifold(), x0.clone(), &params.optimizer) {
                Ok((_, info)) => info,
                Err(OptimizeError::NotConverged { info, .. }) => *info,
                Err(e) => panic!("{e}"),
            };
            best = best.min(t.elapsed().as_secs_f64());
            last = Some(info);
        }
        let info = last.unwrap();
        println!(
            "{name:>11}: outer {:3} rejected {:3} ev {:3} Hv {:5} f={:.12e} |g|={:.3e} {:?} {:7.3} ms",
            info.iterations + info.rejected_steps,
            info.rejected_steps,
            info.evaluations,
            info.hessian_products,
            info.final_objective,
            info.final_gradient_norm,
            info.stop_reason,
            best * 1e3,
        );
    }
}
