//! The scipy reference of issue #4: `scipy.sparse.linalg.eigsh` in
//! shift-invert mode (ARPACK + SuperLU, OpenBLAS on one thread) on the
//! same W and D as cqhb's solve, run by `cargo xtask bench --scipy`
//! interleaved with cqhb's stage so that both see the same machine state.
//!
//! The matrices go through Matrix Market files written by
//! `cqhb_io::laplacian_dir::write`; the shift is cqhb's automatic one, and
//! the tolerance 10⁻¹² (scipy's time hardly depends on it, and its backward
//! errors are at rounding level for every tolerance; `docs/PERFORMANCE.md`).

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail};
use cqhb_lanczos::{MassMatrix, Pencil, Shift, resolve_shift};
use cqhb_laplacian::{Mass, assemble};
use serde_json::Value;

/// The Python side: prints one JSON line with the best time of `reps`
/// runs and the largest backward error of the last one (same definition
/// as cqhb's: ‖Wφ − λDφ‖₂ / ((‖W‖₁ + |λ|‖D‖₁)‖φ‖₂)).
const SCRIPT: &str = r#"import json, os, sys, time
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import numpy as np, scipy, scipy.io, scipy.sparse as sp
from scipy.sparse.linalg import eigsh
d, k, reps, sigma = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4])
W = sp.csc_matrix(scipy.io.mmread(os.path.join(d, "W.mtx")))
D = sp.csc_matrix(scipy.io.mmread(os.path.join(d, "D.mtx")))
best = float("inf")
for _ in range(reps):
    t = time.perf_counter()
    vals, vecs = eigsh(W, k, M=D, sigma=sigma, which="LM", tol=1e-12)
    best = min(best, time.perf_counter() - t)
r = W @ vecs - D @ vecs * vals
na, nb = abs(W).sum(axis=0).max(), abs(D).sum(axis=0).max()
be = np.linalg.norm(r, axis=0) / ((na + abs(vals) * nb) * np.linalg.norm(vecs, axis=0))
print(json.dumps({"seconds": best, "max_backward_error": float(be.max()), "scipy": scipy.__version__}))
"#;

/// Whether `python3` with scipy runs here.
pub fn available() -> bool {
    Command::new("python3")
        .args(["-c", "import scipy.sparse.linalg"])
        .output()
        .is_ok_and(|o| o.status.success())
}

/// Writes W.mtx, D.mtx and the script for icosphere `level` under `root`;
/// returns the directory and cqhb's automatic shift for it.
pub fn prepare(root: &Path, level: u32) -> Result<(PathBuf, f64)> {
    let dir = root.join(format!("ico{level}"));
    let mesh = cqhb_mesh::synthetic::icosphere(level)?;
    let (lap, info) = assemble(&mesh, &cqhb_laplacian::Params::default())?;
    cqhb_io::laplacian_dir::write(&dir, &lap, &info)?;
    let mass = match &lap.mass {
        Mass::Diagonal(d) => MassMatrix::Diagonal(d),
        Mass::Full(m) => MassMatrix::Sparse(m.as_ref()),
    };
    let sigma = resolve_shift(&Pencil::new(lap.stiffness.as_ref(), mass)?, Shift::Auto);
    cqhb_mesh::io::write_atomic(&dir.join("eigsh.py"), SCRIPT.as_bytes())?;
    Ok((dir, sigma))
}

/// Runs the reference: (best seconds of `reps`, largest backward error).
pub fn run(dir: &Path, k: usize, reps: usize, sigma: f64) -> Result<(f64, f64)> {
    let out = Command::new("python3")
        .arg(dir.join("eigsh.py"))
        .arg(dir)
        .arg(k.to_string())
        .arg(reps.to_string())
        .arg(format!("{sigma:e}"))
        .env("OPENBLAS_NUM_THREADS", "1")
        .output()
        .context("running python3")?;
    if !out.status.success() {
        bail!(
            "scipy reference failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let v: Value = serde_json::from_str(text.lines().last().unwrap_or("{}"))?;
    let s = v["seconds"]
        .as_f64()
        .context("scipy output without seconds")?;
    Ok((s, v["max_backward_error"].as_f64().unwrap_or(f64::NAN)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference runs and agrees with cqhb's backward-error scale on
    /// a small icosphere (skipped without python3 + scipy).
    #[test]
    fn reference_runs_on_a_small_sphere() -> Result<()> {
        if !available() {
            cqhb_testdata::skip(
                cqhb_testdata::Need::Python,
                "the scipy reference on a small sphere",
                "python3 with scipy not found",
            );
            return Ok(());
        }
        let root = std::env::temp_dir().join(format!("cqhb-scipy-test-{}", std::process::id()));
        let (dir, sigma) = prepare(&root, 3)?;
        assert!(sigma < 0.0);
        let (seconds, be) = run(&dir, 10, 1, sigma)?;
        assert!(seconds > 0.0 && seconds.is_finite());
        assert!(be < 1e-10, "backward error {be}");
        std::fs::remove_dir_all(&root)?;
        Ok(())
    }
}
