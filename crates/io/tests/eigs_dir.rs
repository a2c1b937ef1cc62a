//! The folder of `cqhb eigs`: evals.npy, evecs.npy, eigs.json.
#![allow(clippy::print_stderr, clippy::unwrap_used)]

mod common;

use cqhb_io::eigs_dir::{EIGS_JSON, EVALS_FILE, EVECS_FILE};
use cqhb_io::npy;
use cqhb_lanczos::{Params, solve};
use cqhb_mesh::synthetic::icosphere;

#[test]
fn outputs_round_trip_and_numpy_reads_them() {
    let mesh = icosphere(2).unwrap();
    let lap = common::laplacian(&mesh);
    let p = common::pencil(&lap);
    let eig = solve(&p, &Params::with_k(7)).unwrap();
    let dir = common::temp_dir("eigs");
    cqhb_io::eigs_dir::write(&dir, &eig).unwrap();
    let (shape, vals) = npy::decode(&std::fs::read(dir.join(EVALS_FILE)).unwrap()).unwrap();
    assert_eq!(shape, vec![7]);
    assert_eq!(vals, eig.values);
    let (shape, vecs) = npy::decode(&std::fs::read(dir.join(EVECS_FILE)).unwrap()).unwrap();
    assert_eq!(shape, vec![162, 7]);
    assert_eq!(vecs[3 * 7 + 5], eig.vectors[(3, 5)]); // C order
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join(EIGS_JSON)).unwrap()).unwrap();
    assert_eq!(json["k"], 7);
    assert_eq!(json["eigenvalues"].as_array().unwrap().len(), 7);
    assert!(json["timings_s"]["total"].as_f64().unwrap() >= 0.0);

    if cqhb_testdata::python_or_skip(&["numpy"], "the numpy read-back of evals.npy/evecs.npy") {
        let script = format!(
            "import numpy as np; v = np.load('{}'); e = np.load('{}'); \
             assert v.shape == (162, 7) and v.dtype == np.float64 and e.shape == (7,); \
             print(repr(float(v[3, 5])), repr(float(e[6])))",
            dir.join(EVECS_FILE).display(),
            dir.join(EVALS_FILE).display()
        );
        let out = std::process::Command::new("python3")
            .args(["-c", &script])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8(out.stdout).unwrap();
        let nums: Vec<f64> = text
            .split_whitespace()
            .map(|t| t.parse().unwrap())
            .collect();
        assert_eq!(nums, vec![eig.vectors[(3, 5)], eig.values[6]]);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
