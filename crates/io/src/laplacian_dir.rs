//! The output folder of `cqhb laplacian MESH --out DIR`: `W.mtx` (the
//! stiffness $W$), `D.mtx` (the mass $D$; a lumped mass as its diagonal)
//! and `laplacian.json` (sizes, the options used, degenerate faces, the sign
//! convention, timings in seconds).

use std::path::Path;

use cqhb_laplacian::{Info, Laplacian};
use cqhb_mesh::io::write_atomic;
use serde::Serialize;

use crate::error::Error;
use crate::mtx::{MtxSymmetry, write_mtx};

/// File name of the stiffness matrix written by [`write()`].
pub const STIFFNESS_FILE: &str = "W.mtx";
/// File name of the mass matrix written by [`write()`].
pub const MASS_FILE: &str = "D.mtx";
/// File name of the report written by [`write()`].
pub const REPORT_FILE: &str = "laplacian.json";

/// Writes `W.mtx`, `D.mtx` (Matrix Market, `symmetric`, lower triangle,
/// 1-based, exact round trip; see [`mtx`](crate::mtx)) and `laplacian.json`
/// ([`report_json`] and a newline) into `dir`, creating `dir` if needed;
/// each file atomically.
///
/// # Errors
/// [`Error::Io`] when `dir` cannot be created; [`Error::Write`] naming the
/// file that cannot be written; [`Error::NotSymmetric`] if `lap` was
/// altered into a non-symmetric matrix.
pub fn write(dir: &Path, lap: &Laplacian, info: &Info) -> Result<(), Error> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    write_files(dir, lap, info)
}

/// [`write()`] into the existing folder `dir`, which is never created (the
/// CLI's staging folder: one removed on an interrupt must stay removed).
///
/// # Errors
/// [`Error::Write`] naming the file that cannot be written;
/// [`Error::NotSymmetric`] if `lap` was altered into a non-symmetric matrix.
pub fn write_files(dir: &Path, lap: &Laplacian, info: &Info) -> Result<(), Error> {
    let w = write_mtx(lap.stiffness.as_ref(), MtxSymmetry::Symmetric)?;
    let d = write_mtx(lap.mass.to_sparse().as_ref(), MtxSymmetry::Symmetric)?;
    write_atomic(&dir.join(STIFFNESS_FILE), w.as_bytes())?;
    write_atomic(&dir.join(MASS_FILE), d.as_bytes())?;
    let mut json = report_json(info);
    json.push('\n');
    write_atomic(&dir.join(REPORT_FILE), json.as_bytes())?;
    Ok(())
}

/// `laplacian.json`, keys in this order.
#[derive(Serialize)]
struct Report<'a> {
    format: &'static str,
    n: usize,
    nnz: usize,
    n_faces: usize,
    n_faces_used: usize,
    area: f64,
    mass_kind: &'static str,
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
    repeated_vertex: &'a [usize],
    collapsed: &'a [usize],
}

#[derive(Serialize)]
struct Files {
    stiffness: &'static str,
    mass: &'static str,
}

/// The total, then each phase of [`PhaseSeconds`](cqhb_laplacian::PhaseSeconds).
#[derive(Serialize)]
struct Timings {
    assembly: f64,
    classify: f64,
    intrinsic: f64,
    pattern: f64,
    accumulate: f64,
}

/// The content of `laplacian.json` for `info` (pretty-printed JSON, no
/// final newline).
///
/// Keys, in this order: `format` (`"cqhb-laplacian/1"`), `n`, `nnz`,
/// `n_faces`, `n_faces_used`, `area`, `mass_kind` (`barycentric`, `voronoi`
/// or `full`), `intrinsic_delaunay`, `degenerate_policy` (`mollify`, `skip`
/// or `strict`), `degenerate_faces` (`count`, `repeated_vertex`,
/// `collapsed`: 0-based face indices), `mollify_delta`, `flips`,
/// `non_delaunay_edges`, `unused_vertices`, `sign_convention` (in words),
/// `files` (`stiffness`, `mass`) and `timings_s` (`assembly`, the total,
/// then `classify`, `intrinsic`, `pattern`, `accumulate`).
pub fn report_json(info: &Info) -> String {
    let phases = &info.phase_seconds;
    let report = Report {
        format: "cqhb-laplacian/1",
        n: info.n,
        nnz: info.nnz,
        n_faces: info.n_faces,
        n_faces_used: info.n_faces_used,
        area: info.area,
        mass_kind: info.mass_kind.name(),
        intrinsic_delaunay: info.intrinsic_delaunay,
        degenerate_policy: info.degenerate_policy.name(),
        degenerate_faces: DegenerateReport {
            count: info.degenerate.count(),
            repeated_vertex: &info.degenerate.repeated_vertex,
            collapsed: &info.degenerate.collapsed,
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
            classify: phases.classify,
            intrinsic: phases.intrinsic,
            pattern: phases.pattern,
            accumulate: phases.accumulate,
        },
    };
    // Serializing plain structs of numbers and strings cannot fail; a
    // non-finite float becomes `null`.
    serde_json::to_string_pretty(&report).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
}
