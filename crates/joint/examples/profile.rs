//! Per-solve timing of the default optimizer on the bench problems
//! (k = 20, k' = 40, l = 40) and, when the shared data is present, on the
//! real-data pairs of `tests/real_data.rs` (cat-reference ↔ cat-01 with 40
//! evenly spaced vertices, cat ↔ lion with the 55 markers): iterations,
//! evaluations, ms per solve (min and max of `REPEATS`), µs per iteration,
//! final ratios and residuals; then the building blocks in µs.
//!
//! `cargo run --release -p cqhb-joint --example profile [lbfgs|lbfgs-noprec|tr|gd|default]`
#![allow(clippy::print_stdout, clippy::unwrap_used)]

#[path = "../benches/problems/mod.rs"]
mod problems;

use std::time::Instant;

use cqhb_joint::manifold::{Retraction, Stiefel};
use cqhb_joint::optimize::Method;
use cqhb_joint::{
    Cost, CoupleInfo, CoupleParams, CoupledProblem, Coupling, JointError, ShapeSpectrum, couple,
};
use cqhb_mesh::synthetic::Rng;
use faer::Mat;
use problems::{K, KP, eigs, gaussian, random_problem};

const REPEATS: usize = 7;

fn run(shapes: &[ShapeSpectrum], couplings: &[Coupling], params: &CoupleParams) -> CoupleInfo {
    match couple(shapes, couplings, params) {
        Ok((_, info)) => info,
        Err(JointError::NotConverged { info, .. }) => *info,
        Err(e) => panic!("{e}"),
    }
}

fn real_problems() -> Vec<(String, Vec<ShapeSpectrum>, Vec<Coupling>)> {
    let Some(data) = cqhb_testdata::data_dir() else {
        return Vec::new();
    };
    let cat = eigs(&data.join("cat-lion/cat-reference.obj"), KP);
    let cat1 = eigs(&data.join("cat-lion/cat-01.obj"), KP);
    let lion = eigs(&data.join("cat-lion/lion-reference.obj"), KP);
    let n = cat.vectors.nrows();
    let idx: Vec<usize> = (0..40).map(|i| i * n / 40).collect();
    let (pa, pb) = problems::cat_lion_markers(&data);
    let make = |a: &cqhb_lanczos::Eigen, b: &cqhb_lanczos::Eigen, pa: &[usize], pb: &[usize]| {
        let shapes = vec![
            ShapeSpectrum::new(a.values.clone()),
            ShapeSpectrum::new(b.values.clone()),
        ];
        let c =
            Coupling::from_correspondences(0, 1, a.vectors.as_ref(), pa, b.vectors.as_ref(), pb)
                .unwrap();
        (shapes, vec![c])
    };
    let (s1, c1) = make(&cat, &cat1, &idx, &idx);
    let (s2, c2) = make(&cat, &lion, &pa, &pb);
    vec![("cat-cat01".into(), s1, c1), ("cat-lion55".into(), s2, c2)]
}

fn main() {
    let which = std::env::args().nth(1).unwrap_or_else(|| "default".into());
    let mut params = CoupleParams::new(K);
    match which.as_str() {
        "default" => {}
        "lbfgs" => params.optimizer.method = Method::Lbfgs,
        "lbfgs-noprec" => {
            params.optimizer.method = Method::Lbfgs;
            params.optimizer.precondition = false;
        }
        "tr" => params.optimizer.method = Method::TrustRegion,
        "gd" => params.optimizer.method = Method::GradientDescent,
        m => panic!("unknown method {m}"),
    }
    let env = |name: &str| std::env::var(name).ok().and_then(|s| s.parse::<f64>().ok());
    if let Some(t) = env("CQHB_TOL") {
        params.optimizer.gradient_rel_tolerance = t;
    }
    // The trust region's inner stopping rule and initial radius.
    problems::trust_region_from_env(&mut params);
    let mut cases = problems::named_cases(std::env::var_os("CQHB_SKIP_NEAR").is_none());
    if std::env::var_os("CQHB_SKIP_REAL").is_none() {
        cases.extend(real_problems());
    }
    for (name, shapes, couplings) in &cases {
        let mut times = Vec::new();
        let mut info = None;
        for _ in 0..REPEATS {
            let t = Instant::now();
            let i = run(shapes, couplings, &params);
            times.push(t.elapsed().as_secs_f64());
            info = Some(i);
        }
        let info = info.unwrap();
        let o = &info.optimizer;
        let (lo, hi) = times
            .iter()
            .fold((f64::INFINITY, 0.0_f64), |(a, b), &t| (a.min(t), b.max(t)));
        println!(
            "{name:>12} {which}: {:5} it {:5} Hv {:5} ev {:7.2}-{:7.2} ms {:6.1} us/it {:?} f={:.8e} |g|={:.2e} tol={:.2e} ratio {:.4?}->{:.4?} resid {:.4?}->{:.4?}",
            o.iterations,
            o.hessian_products,
            o.evaluations,
            lo * 1e3,
            hi * 1e3,
            lo * 1e6 / o.iterations.max(1) as f64,
            o.stop_reason,
            o.final_objective,
            o.final_gradient_norm,
            o.gradient_tolerance,
            info.initial_off_diagonal_ratio,
            info.off_diagonal_ratio,
            info.initial_coupling_residual,
            info.coupling_residual,
        );
    }

    // Building blocks.
    let (shapes, couplings) = random_problem(2);
    let p = CoupleParams::new(K);
    let problem = CoupledProblem::with_params(&shapes, &couplings, &p).unwrap();
    let time = |label: &str, f: &mut dyn FnMut()| {
        let n = if label.starts_with("problem") {
            20
        } else {
            2000
        };
        let mut best = f64::INFINITY;
        for _ in 0..5 {
            let t = Instant::now();
            for _ in 0..n {
                f();
            }
            best = best.min(t.elapsed().as_secs_f64() / n as f64);
        }
        println!("{label:>28}: {:7.2} us", best * 1e6);
    };
    time("problem setup (CoupledProblem::new)", &mut || {
        std::hint::black_box(CoupledProblem::with_params(&shapes, &couplings, &p).unwrap());
    });
    let mut rng = Rng::new(3);
    let x: Vec<Mat<f64>> = (0..2)
        .map(|_| gaussian(&mut rng, KP, K).qr().compute_thin_Q())
        .collect();
    let mut g: Vec<Mat<f64>> = x.iter().map(|a| Mat::zeros(a.nrows(), a.ncols())).collect();
    time("cost value_and_gradient", &mut || {
        std::hint::black_box(problem.value_and_gradient(std::hint::black_box(&x), &mut g));
    });
    let mut v = g.clone();
    time("cost precondition", &mut || {
        std::hint::black_box(problem.precondition(std::hint::black_box(&x), &mut v));
    });
    let m = Stiefel::new(KP, K).unwrap();
    let xi = m.project(x[0].as_ref(), gaussian(&mut rng, KP, K).as_ref());
    time("retraction qr (one factor)", &mut || {
        std::hint::black_box(
            m.retract(x[0].as_ref(), xi.as_ref(), 0.1, Retraction::Qr)
                .unwrap(),
        );
    });
    time("project (one factor)", &mut || {
        std::hint::black_box(m.project(x[0].as_ref(), xi.as_ref()));
    });
}
