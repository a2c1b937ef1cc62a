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
        let path = data.join(name);
        if !path.exists() {
            eprintln!("skipping {name}: not in the data folder");
            continue;
        }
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
    let path = data.join("misc/decimated-knight.off");
    if !path.exists() {
        eprintln!("skipping: decimated-knight.off is not in the data folder");
        return;
    }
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
