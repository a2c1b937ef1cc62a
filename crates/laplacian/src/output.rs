//! The files of `cqhb laplacian MESH --out DIR`: `W.mtx`, `D.mtx` and
//! `laplacian.json`.

use std::path::Path;

use serde::Serialize;

use crate::error::LaplacianError;
use crate::info::{DegenerateFaces, Info, PhaseSeconds};
use crate::laplacian::Laplacian;
use crate::mtx::{MtxSymmetry, write_mtx};
use crate::params::MassKind;

/// File name of the stiffness matrix written by [`write_outputs`].
pub const STIFFNESS_FILE: &str = "W.mtx";
/// File name of the mass matrix written by [`write_outputs`].
pub const MASS_FILE: &str = "D.mtx";
/// File name of the report written by [`write_outputs`].
pub const REPORT_FILE: &str = "laplacian.json";

/// Writes `W.mtx`, `D.mtx` (Matrix Market, `symmetric`, lower triangle,
/// 1-based, exact round trip; a lumped $D$ as its diagonal) and
/// `laplacian.json` into `dir`, creating `dir` if needed. Each file is
/// written atomically (a temporary file renamed over the target).
///
/// `laplacian.json` holds `n`, `nnz`, `n_faces`, `n_faces_used`, `area`,
/// `mass_kind`, `intrinsic_delaunay`, `degenerate_policy` (`mollify`,
/// `skip` or `strict`), `degenerate_faces`
/// (`count`, `repeated_vertex`, `collapsed`), `mollify_delta`, `flips`,
/// `non_delaunay_edges`, `unused_vertices`, the sign convention in words,
/// the file names, and `"timings_s": {"assembly": seconds, ...}` (the total,
/// then each phase of [`PhaseSeconds`]).
///
/// # Errors
/// [`LaplacianError::Io`] when `dir` cannot be created;
/// [`LaplacianError::Write`] when a file cannot be written;
/// [`LaplacianError::NotSymmetric`] if `lap` was altered into a
/// non-symmetric matrix.
pub fn write_outputs(dir: &Path, lap: &Laplacian, info: &Info) -> Result<(), LaplacianError> {
    std::fs::create_dir_all(dir).map_err(|source| LaplacianError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let w = write_mtx(lap.stiffness.as_ref(), MtxSymmetry::Symmetric)?;
    let d = write_mtx(lap.mass.to_sparse().as_ref(), MtxSymmetry::Symmetric)?;
    cqhb_mesh::io::write_atomic(&dir.join(STIFFNESS_FILE), w.as_bytes())?;
    cqhb_mesh::io::write_atomic(&dir.join(MASS_FILE), d.as_bytes())?;
    let mut json = report_json(info);
    json.push('\n');
    cqhb_mesh::io::write_atomic(&dir.join(REPORT_FILE), json.as_bytes())?;
    Ok(())
}

#[derive(Serialize)]
struct Report<'a> {
    format: &'static str,
    n: usize,
    nnz: usize,
    n_faces: usize,
    n_faces_used: usize,
    area: f64,
    mass_kind: MassKind,
    intrinsic_delaunay: bool,
    degenerate_policy: &'static str,
    degenerate_faces: DegenerateReport<'a>,
    mollify_delta: f64,
    flips: usize,
    non_delaunay_edges: usize,
    unused_vertices: &'a [u32],
    sign_convention: &'static str,
    files: Files,
    timings_s: Timings,
}

#[derive(Serialize)]
struct DegenerateReport<'a> {
    count: usize,
    #[serde(flatten)]
    faces: &'a DegenerateFaces,
}

#[derive(Serialize)]
struct Files {
    stiffness: &'static str,
    mass: &'static str,
}

#[derive(Serialize)]
struct Timings {
    assembly: f64,
    #[serde(flatten)]
    phases: PhaseSeconds,
}

/// The content of `laplacian.json` for `info` (pretty-printed JSON).
pub fn report_json(info: &Info) -> String {
    let report = Report {
        format: "cqhb-laplacian/1",
        n: info.n,
        nnz: info.nnz,
        n_faces: info.n_faces,
        n_faces_used: info.n_faces_used,
        area: info.area,
        mass_kind: info.mass_kind,
        intrinsic_delaunay: info.intrinsic_delaunay,
        degenerate_policy: info.degenerate_policy.name(),
        degenerate_faces: DegenerateReport {
            count: info.degenerate.count(),
            faces: &info.degenerate,
        },
        mollify_delta: info.mollify_delta,
        flips: info.flips,
        non_delaunay_edges: info.non_delaunay_edges,
        unused_vertices: &info.unused_vertices,
        sign_convention: "W is positive semi-definite with W·1 = 0 and \
                          w_ij = -(cot α_ij + cot β_ij)/2; libigl's cotmatrix is -W; \
                          D is the mass (length²); solve W φ = λ D φ",
        files: Files {
            stiffness: STIFFNESS_FILE,
            mass: MASS_FILE,
        },
        timings_s: Timings {
            assembly: info.assembly_seconds,
            phases: info.phase_seconds,
        },
    };
    // Serializing plain structs of numbers and strings cannot fail; a
    // non-finite float would become `null`, which serde_json also handles.
    serde_json::to_string_pretty(&report).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
}
