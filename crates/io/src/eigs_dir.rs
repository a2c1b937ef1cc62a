//! The output folder of `cqhb eigs MESH --k K --out DIR`: `evals.npy` ($k$
//! float64), `evecs.npy` ($n \times k$ float64, C order: one row per
//! vertex, one column per eigenvector, $\Phi^\top B \Phi = I$) and
//! `eigs.json` (the eigenvalues, their backward errors, timings in seconds
//! and the solver's [`Info`]).

use std::path::Path;

use cqhb_lanczos::{Eigen, Info};
use cqhb_mesh::io::write_atomic;
use serde_json::{Value, json};

use crate::error::Error;
use crate::npy;

/// Name of the eigenvalue file.
pub const EVALS_FILE: &str = "evals.npy";
/// Name of the eigenvector file.
pub const EVECS_FILE: &str = "evecs.npy";
/// Name of the report.
pub const EIGS_JSON: &str = "eigs.json";

/// The report of `eigs.json`: `eigenvalues`, `info` (every field of
/// [`Info`], with its `inertia`, `inertia_checks` and `profile` as objects),
/// `k`, `method` (`dense`, `lanczos` or `slicing`), `n`, `residuals`
/// (backward errors) and `timings_s` (`factorization`, `solve`, `total`, in
/// seconds).
///
/// Keys are in alphabetical order at every level (the order of serde_json's
/// map, which the file has always had); non-finite numbers (the $-\infty$
/// lower end of a first inertia check) are `null`.
pub fn report_json(eig: &Eigen) -> Value {
    let info = &eig.info;
    json!({
        "eigenvalues": eig.values,
        "info": info_json(info),
        "k": eig.values.len(),
        "method": info.method.name(),
        "n": eig.vectors.nrows(),
        "residuals": info.residuals,
        "timings_s": {
            "factorization": info.factor_seconds,
            "solve": info.solve_seconds,
            "total": info.total_seconds,
        },
    })
}

/// Every field of `info`, keys sorted.
fn info_json(info: &Info) -> Value {
    let checks: Vec<Value> = info
        .inertia_checks
        .iter()
        .map(|c| {
            json!({
                "expected": c.expected,
                "found": c.found,
                "hi": c.hi,
                "lo": c.lo,
            })
        })
        .collect();
    json!({
        "block_size": info.block_size,
        "factor_len": info.factor_len,
        "factor_seconds": info.factor_seconds,
        "factorizations": info.factorizations,
        "inertia": {
            "negative": info.inertia.negative,
            "positive": info.inertia.positive,
            "zero": info.inertia.zero,
        },
        "inertia_checks": checks,
        "iterations": info.iterations,
        "max_basis": info.max_basis,
        "method": info.method.name(),
        "n": info.n,
        "profile": {
            "operator_seconds": info.profile.operator_seconds,
            "orthogonalize_seconds": info.profile.orthogonalize_seconds,
            "residual_seconds": info.profile.residual_seconds,
            "restart_seconds": info.profile.restart_seconds,
        },
        "residuals": info.residuals,
        "restarts": info.restarts,
        "shifts": info.shifts,
        "solve_seconds": info.solve_seconds,
        "solves": info.solves,
        "total_seconds": info.total_seconds,
    })
}

/// Writes [`EVALS_FILE`], [`EVECS_FILE`] and [`EIGS_JSON`] (pretty-printed,
/// with a final newline) into `dir`, creating it if needed; each file
/// atomically.
///
/// # Errors
/// [`Error::Io`] when `dir` cannot be created; [`Error::Write`] naming the
/// file that cannot be written.
pub fn write(dir: &Path, eig: &Eigen) -> Result<(), Error> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    write_files(dir, eig, None)
}

/// [`write()`], with `mesh` (what the caller found about the input mesh: its
/// degenerate faces, components, …) recorded as `eigs.json`'s `mesh` key.
///
/// # Errors
/// As [`write()`].
pub fn write_with_mesh(dir: &Path, eig: &Eigen, mesh: &Value) -> Result<(), Error> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    write_files(dir, eig, Some(mesh))
}

/// [`write_with_mesh`] (or [`write()`] when `mesh` is `None`) into the
/// existing folder `dir`, which is never created (the CLI's staging folder:
/// one removed on an interrupt must stay removed).
///
/// # Errors
/// [`Error::Write`] naming the file that cannot be written.
pub fn write_files(dir: &Path, eig: &Eigen, mesh: Option<&Value>) -> Result<(), Error> {
    let mut report = report_json(eig);
    if let (Some(mesh), Value::Object(m)) = (mesh, &mut report) {
        m.insert("mesh".into(), mesh.clone());
    }
    write_atomic(&dir.join(EVALS_FILE), &npy::encode_vector(&eig.values))?;
    write_atomic(
        &dir.join(EVECS_FILE),
        &npy::encode_matrix(eig.vectors.as_ref()),
    )?;
    let path = dir.join(EIGS_JSON);
    let mut json = serde_json::to_vec_pretty(&report).map_err(|source| Error::Json {
        path: path.clone(),
        source,
    })?;
    json.push(b'\n');
    write_atomic(&path, &json)?;
    Ok(())
}
