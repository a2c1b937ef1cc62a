//! Real meshes from the shared data (skipped when absent).
#![allow(clippy::needless_range_loop, clippy::print_stderr, clippy::unwrap_used)]

mod common;

use cqhb_lanczos::{Params, dense_eigen, solve};
use faer::Par;

fn lanczos(k: usize) -> Params {
    Params {
        k,
        dense_threshold: 0,
        ..Params::default()
    }
}

#[test]
fn real_meshes_converge_with_small_residuals() {
    let data = cqhb_testdata::data_or_skip!();
    for name in ["tosca-iso/cat0.off", "misc/camel_b.obj"] {
        let Some(path) = cqhb_testdata::data_file(&data, name) else {
            continue;
        };
        let mesh = cqhb_mesh::io::read_path(&path, None).unwrap();
        let lap = common::laplacian(&mesh);
        let p = common::pencil(&lap);
        let eig = solve(&p, &lanczos(50)).unwrap();
        common::check_eigen(&p, &eig, 1e-10);
        eprintln!(
            "{name}: n = {}, {:.2} s, {} solves, λ₂ = {:e}",
            p.n(),
            eig.info.total_seconds,
            eig.info.solves,
            eig.values[1]
        );
        assert!(eig.values[0].abs() < 1e-8 * eig.values[49]);
    }
}

#[test]
fn decimated_knight_agrees_with_dense() {
    let data = cqhb_testdata::data_or_skip!();
    let Some(path) = cqhb_testdata::data_file(&data, "misc/decimated-knight.off") else {
        return;
    };
    let mesh = cqhb_mesh::io::read_path(&path, None).unwrap();
    let lap = common::laplacian(&mesh);
    let p = common::pencil(&lap);
    let k = 30;
    let eig = solve(&p, &lanczos(k)).unwrap();
    common::check_eigen(&p, &eig, 1e-10);
    let (dv, _) = dense_eigen(&p, Par::Seq).unwrap();
    for j in 0..k {
        assert!(
            (eig.values[j] - dv[j]).abs() <= 1e-9 * dv[j].abs().max(dv[k - 1].abs() * 1e-3),
            "pair {j}: {} vs {}",
            eig.values[j],
            dv[j]
        );
    }
}

/// Against an independent eigensolver: scipy's `eigsh` (ARPACK + SuperLU)
/// on the same W and D of `tosca-iso/cat0.off`, stored in
/// `fixtures/reference/cat0-k50-scipy.txt`; agreement to 1e-8 relative
/// (relative to λ₁ for the zero eigenvalue).
#[test]
fn cat0_agrees_with_scipy_to_1e8() {
    let data = cqhb_testdata::data_or_skip!();
    let Some(path) = cqhb_testdata::data_file(&data, "tosca-iso/cat0.off") else {
        return;
    };
    let reference: Vec<f64> = std::fs::read_to_string(
        cqhb_testdata::workspace_root().join("fixtures/reference/cat0-k50-scipy.txt"),
    )
    .unwrap()
    .lines()
    .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
    .map(|l| l.trim().parse().unwrap())
    .collect();
    assert_eq!(reference.len(), 50);
    let mesh = cqhb_mesh::io::read_path(&path, None).unwrap();
    let lap = common::laplacian(&mesh);
    let p = common::pencil(&lap);
    let eig = solve(&p, &lanczos(50)).unwrap();
    for (j, (ours, theirs)) in eig.values.iter().zip(&reference).enumerate() {
        let scale = theirs.abs().max(reference[1]);
        assert!(
            (ours - theirs).abs() <= 1e-8 * scale,
            "pair {j}: {ours} vs scipy {theirs}"
        );
    }
}
