//! Files of `cqhb eigs MESH --k K --out DIR`: `evals.npy` ($k$ float64),
//! `evecs.npy` ($n \times k$ float64, C order) and `eigs.json`
//! (eigenvalues, residuals, timings in seconds). Each file is written
//! atomically (a temporary file in `DIR`, then a rename).

use std::io::Write;
use std::path::Path;

use crate::error::EigenError;
use crate::npy;
use crate::solve::Eigen;

/// Name of the eigenvalue file.
pub const EVALS_FILE: &str = "evals.npy";
/// Name of the eigenvector file.
pub const EVECS_FILE: &str = "evecs.npy";
/// Name of the report.
pub const EIGS_JSON: &str = "eigs.json";

/// The report of `eigs.json`: `n`, `k`, `method`, `eigenvalues`,
/// `residuals` (backward errors), `timings_s` (`factorization`, `solve`,
/// `total`, in seconds) and the whole [`Info`](crate::Info) under `info`.
pub fn report_json(eig: &Eigen) -> serde_json::Value {
    serde_json::json!({
        "n": eig.vectors.nrows(),
        "k": eig.values.len(),
        "method": eig.info.method,
        "eigenvalues": eig.values,
        "residuals": eig.info.residuals,
        "timings_s": {
            "factorization": eig.info.factor_seconds,
            "solve": eig.info.solve_seconds,
            "total": eig.info.total_seconds,
        },
        "info": eig.info,
    })
}

/// Writes [`EVALS_FILE`], [`EVECS_FILE`] and [`EIGS_JSON`] into `dir`
/// (created if missing).
///
/// # Errors
/// [`EigenError::Io`] naming the file.
pub fn write_outputs(dir: &Path, eig: &Eigen) -> Result<(), EigenError> {
    std::fs::create_dir_all(dir).map_err(|e| io_error(dir, &e))?;
    write_atomic(&dir.join(EVALS_FILE), &npy::encode_vector(&eig.values))?;
    write_atomic(
        &dir.join(EVECS_FILE),
        &npy::encode_matrix(eig.vectors.as_ref()),
    )?;
    let mut json = serde_json::to_vec_pretty(&report_json(eig)).map_err(|e| EigenError::Io {
        path: dir.join(EIGS_JSON).display().to_string(),
        message: e.to_string(),
    })?;
    json.push(b'\n');
    write_atomic(&dir.join(EIGS_JSON), &json)
}

fn io_error(path: &Path, e: &std::io::Error) -> EigenError {
    EigenError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// `bytes` to `path` through a temporary file in the same folder and a
/// rename; on failure the temporary file is removed and `path` untouched.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), EigenError> {
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp{}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io_error(path, &e)
    })
}
