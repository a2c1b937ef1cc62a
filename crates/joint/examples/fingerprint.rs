//! Bit-level fingerprints of the crate's results, for checking that a
//! refactoring changes no floating-point result: per problem and method the
//! counts, the final objective's bit pattern and a hash of the bits of the
//! returned point; per problem the bits of the value, gradient, Hessian
//! products (matrix and flat) and preconditioner outputs at the eq. 17 start.
//! Problems: the random, near-isometric and four-shape bench problems and a
//! dense-preconditioner one ($l = 90 > 2k'$), each also with eq. 9, raw
//! scalings and frequency weights. Run it before and after a change and
//! `diff` the outputs; any difference is a change of behaviour.
//!
//! `cargo run --release -p cqhb-joint --example fingerprint`
#![allow(clippy::print_stdout, clippy::unwrap_used)]

#[path = "../benches/problems/mod.rs"]
mod problems;

use cqhb_joint::optimize::Method;
use cqhb_joint::{
    Cost, CoupleParams, CoupledProblem, Coupling, CouplingScaling, EigenvalueScaling, JointError,
    Penalty, ShapeSpectrum, couple,
};
use cqhb_mesh::synthetic::Rng;
use faer::Mat;
use problems::{K, KP, gaussian};

fn mix(h: u64, x: f64) -> u64 {
    (h ^ x.to_bits())
        .wrapping_mul(0x100_0000_01b3)
        .rotate_left(7)
}

fn hash_mats(m: &[Mat<f64>]) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325;
    for a in m {
        for j in 0..a.ncols() {
            for i in 0..a.nrows() {
                h = mix(h, a[(i, j)]);
            }
        }
    }
    h
}

fn hash_flat(v: &[f64]) -> u64 {
    v.iter().fold(0xcbf2_9ce4_8422_2325, |h, &x| mix(h, x))
}

fn report(name: &str, shapes: &[ShapeSpectrum], couplings: &[Coupling], params: &CoupleParams) {
    let (x, info) = match couple(shapes, couplings, params) {
        Ok(r) => r,
        Err(JointError::NotConverged { best, info }) => (best, *info),
        Err(e) => panic!("{e}"),
    };
    let o = &info.optimizer;
    let ratios: Vec<u64> = info
        .off_diagonal_ratio
        .iter()
        .map(|r| r.to_bits())
        .collect();
    println!(
        "{name}: it {} hv {} ev {} f {:016x} x {:016x} ratios {:x?} {:?}",
        o.iterations,
        o.hessian_products,
        o.evaluations,
        o.final_objective.to_bits(),
        hash_mats(&x),
        ratios,
        o.stop_reason
    );
}

fn operators(
    name: &str,
    problem: &CoupledProblem,
    shapes: &[ShapeSpectrum],
    couplings: &[Coupling],
) {
    let x = cqhb_joint::init::sign_init(shapes, couplings, problem.k(), Some(1e-3));
    let mut rng = Rng::new(77);
    let xi: Vec<Mat<f64>> = x
        .iter()
        .map(|a| gaussian(&mut rng, a.nrows(), a.ncols()))
        .collect();
    let mut g: Vec<Mat<f64>> = x.iter().map(|a| Mat::zeros(a.nrows(), a.ncols())).collect();
    let f = problem.value_and_gradient(&x, &mut g);
    let v = problem.value(&x);
    let mut h = g.clone();
    let exact = problem.hessian_vector(&x, &xi, &mut h);
    let mut flat: Vec<f64> = Vec::new();
    for a in &xi {
        for j in 0..a.ncols() {
            flat.extend_from_slice(a.col_as_slice(j));
        }
    }
    let mut hf = vec![0.0; flat.len()];
    problem.hessian_vector_flat(&x, &flat, &mut hf);
    let mut hf2 = vec![0.0; flat.len()];
    problem.hessian_vector_flat(&x, &flat, &mut hf2);
    let mut p1 = flat.clone();
    let mut p2: Vec<f64> = flat.iter().map(|v| v * 0.5 - 0.1).collect();
    let has_p = problem.precondition_flat(&x, &mut [&mut p1, &mut p2]);
    let mut pm = xi.clone();
    problem.precondition(&x, &mut pm);
    let t = problem.terms(&x);
    println!(
        "{name} ops: f {:016x} v {:016x} g {:016x} h {exact} {:016x} hf {:016x} {:016x} P {has_p} {:016x} {:016x} Pm {:016x} terms {:016x} scales {:016x}",
        f.to_bits(),
        v.to_bits(),
        hash_mats(&g),
        hash_mats(&h),
        hash_flat(&hf),
        hash_flat(&hf2),
        hash_flat(&p1),
        hash_flat(&p2),
        hash_mats(&pm),
        hash_flat(&[t.penalties.clone(), t.couplings.clone()].concat()),
        hash_flat(
            &problem
                .lambda_scales()
                .iter()
                .copied()
                .chain(problem.row_scales().iter().flatten().copied())
                .collect::<Vec<_>>()
        ),
    );
}

/// Many rows (l = 90 > n = 80): the dense preconditioner.
fn dense_problem(seed: u64) -> (Vec<ShapeSpectrum>, Vec<Coupling>) {
    let mut rng = Rng::new(seed);
    let shapes = vec![
        ShapeSpectrum::new(problems::evals(&mut rng)),
        ShapeSpectrum::new(problems::evals(&mut rng)),
    ];
    let c = Coupling::new(0, 1, gaussian(&mut rng, 90, KP), gaussian(&mut rng, 90, KP));
    (shapes, vec![c])
}

fn main() {
    type Maker = fn(u64) -> (Vec<ShapeSpectrum>, Vec<Coupling>);
    let cases: [(&str, Maker); 4] = [
        ("random", problems::random_problem),
        ("near_iso", problems::near_isometric_problem),
        ("four", problems::four_shape_problem),
        ("dense", dense_problem),
    ];
    for (name, make) in cases {
        for seed in 1..=2 {
            let (shapes, couplings) = make(seed);
            for (label, method) in [
                ("tr", Method::TrustRegion),
                ("lbfgs", Method::Lbfgs),
                ("gd", Method::GradientDescent),
            ] {
                if name == "near_iso" && label == "gd" {
                    continue;
                }
                let mut p = CoupleParams::new(K);
                p.optimizer.method = method;
                if label == "gd" {
                    p.optimizer.max_iterations = 300;
                }
                report(&format!("{name}/{seed}/{label}"), &shapes, &couplings, &p);
            }
            let p = CoupleParams::new(K);
            let problem = CoupledProblem::with_params(&shapes, &couplings, &p).unwrap();
            operators(&format!("{name}/{seed}"), &problem, &shapes, &couplings);
            // Variants: eq. 9, raw scalings, weights.
            let mut weighted = couplings.clone();
            for c in &mut weighted {
                c.weights = Some((0..K).map(|j| 1.0 / (1.0 + j as f64)).collect());
            }
            let mut p = CoupleParams::new(K);
            p.penalty = Penalty::Off;
            p.eigenvalue_scaling = EigenvalueScaling::Raw;
            p.coupling_scaling = CouplingScaling::Raw;
            p.mu = 0.01;
            let problem = CoupledProblem::with_params(&shapes, &weighted, &p).unwrap();
            operators(
                &format!("{name}/{seed}/variant"),
                &problem,
                &shapes,
                &weighted,
            );
            if name == "random" {
                report(&format!("{name}/{seed}/variant/tr"), &shapes, &weighted, &p);
                p.optimizer.method = Method::Lbfgs;
                report(
                    &format!("{name}/{seed}/variant/lbfgs"),
                    &shapes,
                    &weighted,
                    &p,
                );
            }
        }
    }
}
