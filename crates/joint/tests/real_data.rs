//! The pipeline on the shared meshes (skips with a message when the data is
//! absent): mesh → (W, D) → k' = 40 eigenpairs → coupled basis, k = 20.
//!
//! - cat-reference ↔ cat-01 (same connectivity, identity map, 40 evenly
//!   spaced vertices): near-isometric, so the coupled off/diag ratios must be
//!   in the paper's near-isometric range (Fig. 4: 0.02; asserted ≤ 0.05);
//! - cat-reference ↔ lion-reference with the 55 markers
//!   (`cat-lion/markers-55.txt`, 0-based `cat lion` pairs): coupling
//!   residual at least halved, ratios ≤ 0.1.

#![allow(clippy::unwrap_used, clippy::print_stderr)] // Tests may unwrap and report.

use cqhb_joint::{CoupleInfo, CoupleParams, Coupling, JointError, ShapeSpectrum, couple};
#[path = "../benches/problems/mod.rs"]
mod problems;

const K: usize = 20;
const K_PRIME: usize = 40;

fn run(a: &cqhb_lanczos::Eigen, b: &cqhb_lanczos::Eigen, pa: &[usize], pb: &[usize]) -> CoupleInfo {
    let shapes = [
        ShapeSpectrum::new(a.values.clone()),
        ShapeSpectrum::new(b.values.clone()),
    ];
    let coupling =
        Coupling::from_correspondences(0, 1, a.vectors.as_ref(), pa, b.vectors.as_ref(), pb)
            .unwrap();
    match couple(&shapes, &[coupling], &CoupleParams::new(K)) {
        Ok((_, info)) => info,
        Err(JointError::NotConverged { info, .. }) => {
            eprintln!("(not converged within the budget; best point checked)");
            *info
        }
        Err(e) => panic!("{e}"),
    }
}

fn report(name: &str, info: &CoupleInfo) {
    eprintln!(
        "{name}: {} iterations, {:.3} s; off/diag before {:?} after {:?}; residual before {:?} after {:?}",
        info.optimizer.iterations,
        info.optimizer.elapsed.as_secs_f64(),
        info.initial_off_diagonal_ratio,
        info.off_diagonal_ratio,
        info.initial_coupling_residual,
        info.coupling_residual
    );
}

#[test]
fn cat_poses_couple_near_isometrically() {
    let data = cqhb_testdata::data_or_skip!();
    let a = problems::eigs(&data.join("cat-lion/cat-reference.obj"), K_PRIME);
    let b = problems::eigs(&data.join("cat-lion/cat-01.obj"), K_PRIME);
    let n = a.vectors.nrows();
    assert_eq!(n, b.vectors.nrows());
    let idx: Vec<usize> = (0..40).map(|i| i * n / 40).collect();
    let info = run(&a, &b, &idx, &idx);
    report("cat-reference ↔ cat-01", &info);
    for (s, r) in info.off_diagonal_ratio.iter().enumerate() {
        assert!(*r <= 0.05, "shape {s}: off/diag ratio {r}");
    }
    assert!(info.coupling_residual[0] <= info.initial_coupling_residual[0]);
}

#[test]
fn cat_and_lion_couple_by_markers() {
    let data = cqhb_testdata::data_or_skip!();
    let (pa, pb) = problems::cat_lion_markers(&data);
    assert_eq!(pa.len(), 55);
    let a = problems::eigs(&data.join("cat-lion/cat-reference.obj"), K_PRIME);
    let b = problems::eigs(&data.join("cat-lion/lion-reference.obj"), K_PRIME);
    let info = run(&a, &b, &pa, &pb);
    report("cat-reference ↔ lion-reference (55 markers)", &info);
    assert!(
        info.coupling_residual[0] <= 0.5 * info.initial_coupling_residual[0],
        "residual {} -> {}",
        info.initial_coupling_residual[0],
        info.coupling_residual[0]
    );
    for (s, r) in info.off_diagonal_ratio.iter().enumerate() {
        assert!(*r <= 0.1, "shape {s}: off/diag ratio {r}");
    }
}

/// The preconditioner rebuilt at the point where inner solves run long
/// (`TrustRegionParams::rebuild_after`, default) reaches the same minimum
/// on cat ↔ lion as the eigenbasis preconditioner alone (`rebuild_after =
/// 0`): both stop at the gradient tolerance, the objectives agree to 1e-6
/// relative, the coupled bases to the accuracy the tolerance allows, and
/// the rebuilt one needs fewer Hessian products (issue #16 item 6).
#[test]
fn rebuilt_preconditioner_reaches_the_same_minimum() {
    use cqhb_joint::optimize::StopReason;
    let data = cqhb_testdata::data_or_skip!();
    for (name, (shapes, couplings)) in [
        (
            "cat ↔ lion",
            problems::real_problem(
                &data,
                "cat-lion/cat-reference.obj",
                "cat-lion/lion-reference.obj",
                "cat-lion/markers-55.txt",
            ),
        ),
        (
            "horse ↔ camel",
            problems::real_problem(
                &data,
                "horse-camel/horse-reference.obj",
                "horse-camel/camel-reference.obj",
                "horse-camel/markers-124.txt",
            ),
        ),
    ] {
        let solve = |rebuild_after: usize| {
            let mut params = CoupleParams::new(K);
            params.optimizer.trust_region.rebuild_after = rebuild_after;
            couple(&shapes, &couplings, &params).unwrap()
        };
        let (a0, i0) = solve(0);
        let (a1, i1) = solve(CoupleParams::new(K).optimizer.trust_region.rebuild_after);
        eprintln!(
            "{name}: products {} -> {}, rebuilds {}, f {} -> {}",
            i0.optimizer.hessian_products,
            i1.optimizer.hessian_products,
            i1.optimizer.preconditioner_rebuilds,
            i0.optimizer.final_objective,
            i1.optimizer.final_objective
        );
        for info in [&i0, &i1] {
            assert_eq!(info.optimizer.stop_reason, StopReason::GradientTolerance);
        }
        assert_eq!(i0.optimizer.preconditioner_rebuilds, 0);
        assert!(i1.optimizer.preconditioner_rebuilds > 0);
        assert_eq!(i1.optimizer.failed_rebuilds, 0);
        assert!(i1.optimizer.hessian_products < i0.optimizer.hessian_products);
        let (f0, f1) = (i0.optimizer.final_objective, i1.optimizer.final_objective);
        assert!((f0 - f1).abs() <= 1e-6 * f0, "{f0} vs {f1}");
        for (x, y) in a0.iter().zip(&a1) {
            let d = (0..x.ncols())
                .flat_map(|j| (0..x.nrows()).map(move |i| (i, j)))
                .fold(0.0_f64, |m, (i, j)| m.max((x[(i, j)] - y[(i, j)]).abs()));
            assert!(d <= 1e-2, "{name}: bases differ by {d}");
        }
    }
}
