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
