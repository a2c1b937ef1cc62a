//! `cqhb couple`: coupled quasi-harmonic bases of two or more meshes
//! ([`cqhb_apps::pipeline`]); the files and the printing around it, and the
//! helpers the other pipeline commands share (reading meshes and
//! correspondence specs, the progress line, `couple.json`).
//!
//! Outputs in `--out DIR`, for input mesh `I` (0-based, in the order given):
//! `coupled_I.npy` ($n_I\times k$ coupled basis $\hat\Phi_I$, float64, C
//! order, $D_I$-orthonormal), `coeffs_I.npy` (the $k'\times k$ matrix $A_I$
//! with $\hat\Phi_I = \bar\Phi_I A_I$), `evals_I.npy` (the $k'$ eigenvalues
//! $\bar\Lambda_I$) and `couple.json` (parameters, per mesh the off/diag
//! ratio uncoupled and coupled, per coupling the residual before and after,
//! the optimizer's run, `timings_s`).

use std::io::{IsTerminal, Write};
use std::path::Path;
use std::sync::Mutex;
use std::time::Instant;

use anyhow::{Context, Result};
use cqhb_apps::AppsError;
use cqhb_apps::pipeline::{
    self, BasisParams, Correspondence, CoupledBases, FunctionCorrespondence, Link, Method,
    NamedMesh, Params, SpectralBasis,
};
use cqhb_joint::Penalty;
use cqhb_lanczos::Progress;
use cqhb_mesh::TriMesh;
use cqhb_mesh::corr::IndexBase;
use faer::Mat;
use serde_json::{Value, json};

use crate::args::{CoupleArgs, CoupleOptions, PenaltyArg};
use crate::input_error;
use crate::staging::{Layout, Staging};

/// The files of `cqhb couple` ([`write_outputs`], for mesh `#`):
/// `couple.json` last.
const LAYOUT: Layout = Layout {
    manifests: &["couple.json"],
    files: &["coupled_#.npy", "coeffs_#.npy", "evals_#.npy"],
};

/// Validated [`CoupleOptions`]: the pipeline's parameters.
pub struct Options {
    pub params: Params,
    pub quiet: bool,
}

/// Checks the shared options against each other and against the meshes.
pub fn validate_options(o: &CoupleOptions, meshes: &[(String, &TriMesh)]) -> Result<Options> {
    if o.k == 0 {
        return Err(input_error!("--k must be at least 1"));
    }
    if o.k_prime < o.k {
        return Err(input_error!(
            "--k-prime {} is below --k {}: the k coupled functions are combined from k' ≥ k eigenfunctions",
            o.k_prime,
            o.k
        ));
    }
    if !(o.mu.is_finite() && o.mu >= 0.0) {
        return Err(input_error!(
            "--mu must be finite and non-negative, got {}",
            o.mu
        ));
    }
    if o.max_iterations == 0 {
        return Err(input_error!("--max-iterations must be at least 1"));
    }
    for (name, m) in meshes {
        if m.n_vertices() < o.k_prime {
            return Err(input_error!(
                "{name}: has {} vertices, fewer than --k-prime {}",
                m.n_vertices(),
                o.k_prime
            ));
        }
    }
    let mut params = Params::new(o.k, o.k_prime);
    params.basis.laplacian.mass = o.mass;
    let couple = &mut params.coupling.couple;
    couple.mu = o.mu;
    couple.penalty = match o.penalty {
        PenaltyArg::Ordered => Penalty::Ordered,
        PenaltyArg::Off => Penalty::Off,
    };
    couple.optimizer.max_iterations = o.max_iterations;
    Ok(Options {
        params,
        quiet: o.quiet,
    })
}

/// The index base of a `--…-one-based` flag.
pub fn index_base(one_based: bool) -> IndexBase {
    if one_based {
        IndexBase::One
    } else {
        IndexBase::Zero
    }
}

/// A mesh read from `path`, with its display name for messages.
pub fn read_named(path: &Path, format: Option<cqhb_mesh::Format>) -> Result<(String, TriMesh)> {
    Ok((
        path.display().to_string(),
        cqhb_mesh::read_path(path, format)?,
    ))
}

/// The pipeline's view of named meshes.
pub fn named<'a>(meshes: &'a [(String, &'a TriMesh)]) -> Vec<NamedMesh<'a>> {
    meshes
        .iter()
        .map(|(n, m)| NamedMesh::new(n.as_str(), m))
        .collect()
}

/// A pipeline error, with the mesh's file named when the error is about
/// one mesh's Laplacian or eigensolve.
pub fn pipeline_error(e: AppsError, names: &[String]) -> anyhow::Error {
    if let AppsError::Joint(cqhb_joint::JointError::Optimize(
        cqhb_joint::optimize::OptimizeError::NonFiniteStart { .. },
    )) = &e
    {
        return anyhow::Error::new(e).context(
            "the coupled objective overflows at the start: lower --mu (its μ → ∞ limit is --procrustes)",
        );
    }
    let shape = match &e {
        AppsError::Laplacian { shape, .. } | AppsError::Eigen { shape, .. } => Some(*shape),
        _ => None,
    };
    match shape.and_then(|s| names.get(s)) {
        Some(name) => anyhow::Error::new(e).context(name.clone()),
        None => e.into(),
    }
}

/// One progress line on stderr (`eigs: mesh 0 12/40, mesh 1 …`), when
/// stderr is a terminal and not `quiet`.
pub struct EigsProgress {
    show: bool,
    status: Mutex<Vec<(usize, usize)>>,
}

impl EigsProgress {
    pub fn new(meshes: usize, wanted: usize, quiet: bool) -> Self {
        Self {
            show: !quiet && std::io::stderr().is_terminal(),
            status: Mutex::new(vec![(0, wanted); meshes]),
        }
    }

    /// The callback of [`pipeline::compute_bases`] and [`pipeline::run`].
    pub fn report(&self, shape: usize, p: &Progress) {
        if !self.show {
            return;
        }
        if let Ok(mut s) = self.status.lock() {
            if let Some(slot) = s.get_mut(shape) {
                *slot = (p.converged, p.wanted);
            }
            let parts: Vec<String> = s
                .iter()
                .enumerate()
                .map(|(i, (c, w))| format!("mesh {i} {c}/{w}"))
                .collect();
            let mut e = std::io::stderr();
            let _ = write!(e, "\r  eigs: {}", parts.join(", "));
            let _ = e.flush();
        }
    }

    /// Ends the line.
    pub fn finish(&self) {
        if self.show {
            eprintln!();
        }
    }
}

/// The eigenbases of `meshes` ([`pipeline::compute_bases`], one per core),
/// with the progress line.
pub fn compute_bases(
    meshes: &[(String, &TriMesh)],
    params: &BasisParams,
    quiet: bool,
) -> Result<Vec<SpectralBasis>> {
    let progress = EigsProgress::new(meshes.len(), params.eigs.k, quiet);
    let refs: Vec<&TriMesh> = meshes.iter().map(|(_, m)| *m).collect();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let r = pipeline::compute_bases(&refs, params, threads, &|s, p| progress.report(s, p));
    progress.finish();
    let names: Vec<String> = meshes.iter().map(|(n, _)| n.clone()).collect();
    r.map_err(|e| pipeline_error(e, &names))
}

/// [`pipeline::run`] with the progress line and the meshes' files in errors.
pub fn run_pipeline(
    meshes: &[(String, &TriMesh)],
    links: &[Link],
    opts: &Options,
) -> Result<pipeline::Output> {
    let progress = EigsProgress::new(meshes.len(), opts.params.k_prime(), opts.quiet);
    let r = pipeline::run(&named(meshes), links, &opts.params, &|s, p| {
        progress.report(s, p)
    });
    progress.finish();
    let names: Vec<String> = meshes.iter().map(|(n, _)| n.clone()).collect();
    r.map_err(|e| pipeline_error(e, &names))
}

/// `couple.json` without the optimizer part (added by [`write_outputs`]);
/// `files[e]` describes link `e` (its file or files). `meshes` are the
/// inputs, named as in `names`: their geometry is reported (and warned
/// about, [`crate::geometry`]).
pub fn couple_report(
    params: Value,
    names: &[String],
    meshes: &[&TriMesh],
    out: &pipeline::Output,
    files: &[Value],
    t0: Instant,
) -> Value {
    let geometry: Vec<Value> = names
        .iter()
        .zip(meshes)
        .zip(&out.bases)
        .map(|((n, m), b)| crate::geometry::report_and_warn(n, m, &b.laplacian_info))
        .collect();
    json!({
        "parameters": params,
        "meshes": meshes_json(names, &out.bases, &geometry, &out.coupled),
        "couplings": couplings_json(&out.links, files, &out.coupled),
        "timings_s": {
            "eigensolve": out.coupled.info.timings.eigensolve,
            "optimize": out.coupled.info.timings.optimize,
            "total": t0.elapsed().as_secs_f64(),
        },
    })
}

/// Splits `I:J:REST` into the two mesh indices and `REST`; a bare `REST`
/// with two meshes is `0:1:REST`. `flag` names the option in errors,
/// `form` its indexed form.
fn parse_indexed_spec(
    flag: &str,
    form: &str,
    spec: &str,
    n_meshes: usize,
) -> Result<(usize, usize, String)> {
    let mut parts = spec.splitn(3, ':');
    let (a, b, rest) = (parts.next(), parts.next(), parts.next());
    let indexed = match (a, b, rest) {
        (Some(a), Some(b), Some(file)) => match (a.parse::<usize>(), b.parse::<usize>()) {
            (Ok(i), Ok(j)) => Some((i, j, file.to_string())),
            _ => None,
        },
        _ => None,
    };
    let (i, j, file) = match indexed {
        Some(t) => t,
        None if n_meshes == 2 => (0, 1, spec.to_string()),
        None => {
            return Err(input_error!(
                "{flag} {spec:?}: with {n_meshes} meshes each {flag} must be {form}"
            ));
        }
    };
    if i >= n_meshes || j >= n_meshes || i == j {
        return Err(input_error!(
            "{flag} {spec:?}: needs two different mesh indices below {n_meshes}"
        ));
    }
    Ok((i, j, file))
}

/// Reads the correspondences of `--corr`, bounds-checked against the meshes
/// (errors name the file and line).
fn read_correspondences(
    args: &CoupleArgs,
    meshes: &[(String, TriMesh)],
) -> Result<Vec<(Link, Value)>> {
    let base = index_base(args.corr_one_based);
    let mut out = Vec::new();
    for spec in &args.corr {
        let (i, j, file) = parse_indexed_spec("--corr", "I:J:FILE", spec, meshes.len())?;
        let pairs = read_correspondences_spec(&file, base, [&meshes[i], &meshes[j]])?;
        if pairs.is_empty() {
            return Err(input_error!("--corr {spec:?}: no correspondences"));
        }
        let link = Link::Points(Correspondence {
            source: i,
            target: j,
            pairs,
        });
        out.push((link, json!({ "file": file })));
    }
    Ok(out)
}

/// An `n × q` float64 matrix from a `.npy` file (a vector is one column),
/// with one row per vertex of `mesh`.
fn read_function_matrix(path: &str, mesh: &(String, TriMesh)) -> Result<Mat<f64>> {
    let bytes = cqhb_mesh::io::read_regular_file(Path::new(path))
        .with_context(|| format!("{path}: cannot read the functions"))
        .map_err(|e| input_error!("{}", crate::chain_text(&e)))?;
    let Some((shape, data)) = cqhb_io::npy::decode(&bytes) else {
        return Err(input_error!(
            "{path}: not a float64 (<f8), C-order .npy file"
        ));
    };
    let (rows, cols) = match shape.as_slice() {
        [n] => (*n, 1),
        [n, q] => (*n, *q),
        _ => {
            return Err(input_error!(
                "{path}: shape {shape:?}, expected a matrix n × q (or a vector)"
            ));
        }
    };
    let n = mesh.1.n_vertices();
    if rows != n {
        return Err(input_error!(
            "{path}: {rows} rows, but {} has {n} vertices (one row per vertex)",
            mesh.0
        ));
    }
    if cols == 0 {
        return Err(input_error!("{path}: no functions (0 columns)"));
    }
    if let Some(i) = data.iter().position(|v| !v.is_finite()) {
        return Err(input_error!(
            "{path}: entry ({}, {}) is not finite",
            i / cols,
            i % cols
        ));
    }
    Ok(Mat::from_fn(rows, cols, |r, c| data[r * cols + c]))
}

/// Reads the function couplings of `--functions` (`[I:J:]A.npy,B.npy`).
fn read_function_links(
    args: &CoupleArgs,
    meshes: &[(String, TriMesh)],
) -> Result<Vec<(Link, Value)>> {
    let mut out = Vec::new();
    for spec in &args.functions {
        let (i, j, files) =
            parse_indexed_spec("--functions", "I:J:A.npy,B.npy", spec, meshes.len())?;
        let Some((a, b)) = files
            .split_once(',')
            .filter(|(a, b)| !a.is_empty() && !b.is_empty() && !b.contains(','))
        else {
            return Err(input_error!(
                "--functions {spec:?}: expected A.npy,B.npy (the functions on mesh {i} and on mesh {j})"
            ));
        };
        let fa = read_function_matrix(a, &meshes[i])?;
        let fb = read_function_matrix(b, &meshes[j])?;
        if fa.ncols() != fb.ncols() {
            return Err(input_error!(
                "--functions {spec:?}: {a} has {} functions but {b} has {}: the columns must correspond",
                fa.ncols(),
                fb.ncols()
            ));
        }
        let link = Link::Functions(FunctionCorrespondence {
            source: i,
            target: j,
            functions_source: fa,
            functions_target: fb,
        });
        out.push((link, json!({ "files": [a, b] })));
    }
    Ok(out)
}

/// The frequency weights of `--weights FILE`: one number per line (blank
/// lines and `#` comments skipped), exactly `k` of them, finite and
/// non-negative.
fn read_weights(path: &Path, k: usize) -> Result<Vec<f64>> {
    let name = path.display();
    let text = crate::read_text(path)
        .with_context(|| format!("{name}: cannot read the weights"))
        .map_err(|e| input_error!("{}", crate::chain_text(&e)))?;
    let mut weights = Vec::new();
    for (l, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let v: f64 = line.parse().map_err(|_| {
            input_error!(
                "{name}:{}: expected one weight (a number), got {line:?}",
                l + 1
            )
        })?;
        if !(v.is_finite() && v >= 0.0) {
            return Err(input_error!(
                "{name}:{}: weight {line} must be finite and non-negative",
                l + 1
            ));
        }
        weights.push(v);
    }
    if weights.len() != k {
        return Err(input_error!(
            "{name}: {} weights, but --k is {k}: one weight per coupled function",
            weights.len()
        ));
    }
    Ok(weights)
}

/// Reads one correspondence `spec` between meshes `m`: `identity` (vertex
/// i ↔ vertex i, one vertex count needed), `FILE_A,FILE_B` (two line-aligned
/// index lists such as TOSCA's `.vts`: line r of one ↔ line r of the other)
/// or a pair file (`i j` lines). Indices are bounds-checked (errors name the
/// file and line).
pub fn read_pairs_spec(
    spec: &str,
    base: IndexBase,
    m: [&(String, TriMesh); 2],
) -> Result<Vec<[u32; 2]>> {
    let (ni, nj) = (m[0].1.n_vertices(), m[1].1.n_vertices());
    if spec == "identity" {
        if ni != nj {
            return Err(input_error!(
                "correspondence {spec:?}: identity needs one vertex count, but {} has {ni} and {} has {nj}",
                m[0].0,
                m[1].0
            ));
        }
        return Ok((0..ni as u32).map(|v| [v, v]).collect());
    }
    if let Some((a, b)) = spec.split_once(',') {
        if a.is_empty() || b.is_empty() || b.contains(',') {
            return Err(input_error!(
                "correspondence {spec:?}: expected two line-aligned index files A,B (for {} and {})",
                m[0].0,
                m[1].0
            ));
        }
        let la = cqhb_mesh::corr::read_index_list(a, base, Some(ni))?;
        let lb = cqhb_mesh::corr::read_index_list(b, base, Some(nj))?;
        for (file, list) in [(a, &la), (b, &lb)] {
            if let Some(w) = vts_base_warning(file, base, list) {
                eprintln!("{w}");
            }
        }
        return cqhb_mesh::corr::pairs_from_lists(&la, &lb)
            .with_context(|| format!("{a} and {b}"))
            .map_err(|e| input_error!("{}", crate::chain_text(&e)));
    }
    Ok(cqhb_mesh::corr::read_pairs(
        spec,
        base,
        [Some(ni), Some(nj)],
    )?)
}

/// The warning for a `.vts` file read 0-based that holds no vertex 0: the
/// format is 1-based by convention (TOSCA, SHREC'19, MATLAB), and a 1-based
/// list read 0-based shifts every correspondence by one vertex without an
/// error unless it reaches past the end.
fn vts_base_warning(file: &str, base: IndexBase, list: &[u32]) -> Option<String> {
    let vts = Path::new(file)
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("vts"));
    (vts && base == IndexBase::Zero && !list.is_empty() && !list.contains(&0)).then(|| {
        format!(
            "warning: {file}: read 0-based, but it holds no vertex 0 and .vts files are usually 1-based: pass the one-based flag if it is"
        )
    })
}

/// [`read_pairs_spec`] for correspondences that drive a computation: a pair
/// given more than once counts once (a repeated row would weigh it twice
/// in the coupling and in the point count), with a warning naming how many
/// were dropped.
pub fn read_correspondences_spec(
    spec: &str,
    base: IndexBase,
    m: [&(String, TriMesh); 2],
) -> Result<Vec<[u32; 2]>> {
    let pairs = read_pairs_spec(spec, base, m)?;
    let mut seen = std::collections::HashSet::with_capacity(pairs.len());
    let unique: Vec<[u32; 2]> = pairs.iter().copied().filter(|p| seen.insert(*p)).collect();
    if unique.len() < pairs.len() {
        eprintln!(
            "warning: {spec}: {} repeated pairs dropped, {} distinct pairs kept",
            pairs.len() - unique.len(),
            unique.len()
        );
    }
    Ok(unique)
}

/// Writes `coupled_I.npy`, `coeffs_I.npy`, `evals_I.npy` and `couple.json`
/// (`report`, completed with the convergence flag and the optimizer's runs)
/// into the existing folder `dir` (a [`Staging`] folder).
pub fn write_outputs(dir: &Path, out: &pipeline::Output, mut report: Value) -> Result<()> {
    let coupled = &out.coupled;
    for (i, (basis, (a, phi))) in out
        .bases
        .iter()
        .zip(coupled.coefficients.iter().zip(&coupled.bases))
        .enumerate()
    {
        let write = |name: String, bytes: Vec<u8>| -> Result<()> {
            cqhb_mesh::io::write_atomic(&dir.join(name), &bytes)?;
            Ok(())
        };
        write(
            format!("coupled_{i}.npy"),
            cqhb_io::npy::encode_matrix(phi.as_ref()),
        )?;
        write(
            format!("coeffs_{i}.npy"),
            cqhb_io::npy::encode_matrix(a.as_ref()),
        )?;
        write(
            format!("evals_{i}.npy"),
            cqhb_io::npy::encode_vector(basis.values()),
        )?;
    }
    if let Value::Object(m) = &mut report {
        m.insert("converged".into(), json!(coupled.info.converged));
        m.insert("optimizations".into(), optimizations_json(coupled));
        m.insert("optimizer".into(), optimizer_json(coupled));
    }
    let mut bytes = serde_json::to_vec_pretty(&report)?;
    bytes.push(b'\n');
    cqhb_mesh::io::write_atomic(&dir.join("couple.json"), &bytes)?;
    Ok(())
}

/// `{"runs", "unconverged"}`: the optimizer runs of `c` (one, one per band,
/// none for the closed form) and those that stopped on their budget.
pub fn optimizations_json(c: &CoupledBases) -> Value {
    let (runs, unconverged) = c.optimizer_runs();
    json!({"runs": runs, "unconverged": unconverged})
}

/// The optimizer's run (one object), the bands' runs (a list) or `null`
/// for the closed-form Procrustes limit.
fn optimizer_json(c: &CoupledBases) -> Value {
    let run = |o: &cqhb_joint::optimize::Info| {
        json!({
            "iterations": o.iterations,
            "rejected_steps": o.rejected_steps,
            "evaluations": o.evaluations,
            "stop_reason": format!("{:?}", o.stop_reason),
            "final_objective": o.final_objective,
            "final_gradient_norm": o.final_gradient_norm,
            "gradient_tolerance": o.gradient_tolerance,
            "feasibility_error": o.feasibility_error,
            "seconds": o.elapsed.as_secs_f64(),
            "objective_trace": o.objective_trace,
        })
    };
    match c.info.method {
        Method::Optimize => c.info.optimizer.first().map_or(Value::Null, run),
        Method::Bands { .. } => Value::Array(c.info.optimizer.iter().map(run).collect()),
        Method::Procrustes => Value::Null,
    }
}

/// The parameters' part of `couple.json`.
pub fn parameters_json(o: &Options) -> Value {
    let c = &o.params.coupling.couple;
    json!({
        "k": c.k,
        "k_prime": o.params.k_prime(),
        "mu": c.mu,
        "penalty": format!("{:?}", c.penalty).to_lowercase(),
        "mass": format!("{:?}", o.params.basis.laplacian.mass).to_lowercase(),
        "max_iterations": c.optimizer.max_iterations,
    })
}

/// Per mesh: name, vertices, the off/diag ratio of $\hat\Phi^\top W\hat\Phi$
/// uncoupled (the start) and coupled, eigensolve seconds.
pub fn meshes_json(
    names: &[String],
    bases: &[SpectralBasis],
    geometry: &[Value],
    c: &CoupledBases,
) -> Value {
    Value::Array(
        names
            .iter()
            .zip(bases)
            .enumerate()
            .map(|(i, (name, b))| {
                json!({
                    "index": i,
                    "path": name,
                    "vertices": b.n(),
                    "geometry": geometry.get(i),
                    "off_diag_ratio": {
                        "uncoupled": c.info.initial_off_diagonal_ratio[i],
                        "coupled": c.info.off_diagonal_ratio[i],
                    },
                    "eigenvalues": b.values(),
                    "eigensolve_s": b.timings.eigensolve,
                })
            })
            .collect(),
    )
}

/// Per coupling: the two meshes, the file(s), the number of points (or
/// functions) and the coupling residual $\lVert P\hat\Phi_I - Q\hat\Phi_J\rVert_F$
/// before and after.
pub fn couplings_json(links: &[Link], files: &[Value], c: &CoupledBases) -> Value {
    Value::Array(
        links
            .iter()
            .zip(files)
            .enumerate()
            .map(|(e, (link, file))| {
                let mut v = json!({
                    "source": link.source(),
                    "target": link.target(),
                });
                if let (Value::Object(m), Value::Object(f)) = (&mut v, file) {
                    m.extend(f.clone());
                    let count = match link {
                        Link::Points(_) => "points",
                        Link::Functions(_) => "functions",
                    };
                    m.insert(count.into(), json!(link.len()));
                    m.insert(
                        "coupling_residual".into(),
                        json!({
                            "before": c.info.initial_coupling_residual[e],
                            "after": c.info.coupling_residual[e],
                        }),
                    );
                }
                v
            })
            .collect(),
    )
}

/// What an unconverged run did within its budget of `budget` iterations:
/// accepted and rejected steps (a trust region may reject every trial step
/// of a short budget), the final gradient norm and the tolerance.
fn unconverged_run(c: &CoupledBases, budget: usize) -> String {
    let (accepted, rejected, gradient, tolerance) =
        c.info.optimizer.first().map_or((0, 0, 0.0, 0.0), |o| {
            (
                o.iterations,
                o.rejected_steps,
                o.final_gradient_norm,
                o.gradient_tolerance,
            )
        });
    format!(
        "the joint diagonalization did not converge within --max-iterations {budget} ({accepted} accepted and {rejected} rejected steps; gradient norm {gradient:.3e}, tolerance {tolerance:.3e})"
    )
}

/// The error returned after writing the best point of a run that did not converge.
pub fn not_converged(dir: &Path, c: &CoupledBases, budget: usize) -> anyhow::Error {
    anyhow::anyhow!(
        "{}; the best point found is in {} with \"converged\": false",
        unconverged_run(c, budget),
        dir.display()
    )
}

pub fn run(args: CoupleArgs) -> Result<()> {
    let t0 = Instant::now();
    let mut meshes = Vec::with_capacity(args.meshes.len());
    for path in &args.meshes {
        meshes.push(read_named(path, args.format)?);
    }
    let refs: Vec<(String, &TriMesh)> = meshes.iter().map(|(n, m)| (n.clone(), m)).collect();
    let mut opts = validate_options(&args.options, &refs)?;
    let k = opts.params.k();
    if let Some(size) = args.band {
        if size == 0 || !k.is_multiple_of(size) {
            return Err(input_error!(
                "--band {size} does not divide --k {k}: k/SIZE bands of SIZE eigenfunctions each"
            ));
        }
        opts.params.coupling.method = Method::Bands { size };
    }
    if args.procrustes {
        if args.weights.is_some() {
            return Err(input_error!(
                "--weights with --procrustes: the closed-form μ → ∞ limit ignores frequency weights"
            ));
        }
        opts.params.coupling.method = Method::Procrustes;
    }
    if let Some(path) = &args.weights {
        opts.params.coupling.weights = Some(read_weights(path, k)?);
    }
    opts.params.sample = args.sample;
    let mut specs = read_correspondences(&args, &meshes)?;
    specs.extend(read_function_links(&args, &meshes)?);
    let (links, files): (Vec<Link>, Vec<Value>) = specs.into_iter().unzip();
    if let Some(lonely) = (0..meshes.len()).find(|&i| {
        !links.iter().any(|l| {
            let (a, b) = match l {
                Link::Points(c) => (c.source, c.target),
                Link::Functions(f) => (f.source, f.target),
            };
            a == i || b == i
        })
    }) {
        return Err(input_error!(
            "mesh {lonely} ({}) appears in no --corr or --functions pair: it would come back uncoupled",
            meshes[lonely].0
        ));
    }
    let out = run_pipeline(&refs, &links, &opts)?;
    let names: Vec<String> = meshes.iter().map(|(n, _)| n.clone()).collect();
    let mut params = parameters_json(&opts);
    if let Value::Object(m) = &mut params {
        m.insert("corr_one_based".into(), json!(args.corr_one_based));
        m.insert("sample".into(), json!(args.sample));
        let (method, band) = match opts.params.coupling.method {
            Method::Optimize => ("optimize", None),
            Method::Procrustes => ("procrustes", None),
            Method::Bands { size } => ("bands", Some(size)),
        };
        m.insert("method".into(), json!(method));
        m.insert("band".into(), json!(band));
        m.insert("weights".into(), json!(opts.params.coupling.weights));
        m.insert(
            "weights_file".into(),
            json!(args.weights.as_ref().map(|p| p.display().to_string())),
        );
        m.insert("functions".into(), json!(args.functions));
    }
    let mesh_refs: Vec<&TriMesh> = refs.iter().map(|(_, m)| *m).collect();
    let report = couple_report(params, &names, &mesh_refs, &out, &files, t0);
    let staging = Staging::new(&args.out, LAYOUT)?;
    write_outputs(staging.path(), &out, report)?;
    staging.commit()?;
    print_summary(&names, &out);
    if !out.coupled.info.converged {
        let budget = opts.params.coupling.couple.optimizer.max_iterations;
        return Err(not_converged(&args.out, &out.coupled, budget));
    }
    Ok(())
}

fn print_summary(names: &[String], out: &pipeline::Output) {
    let info = &out.coupled.info;
    for (i, name) in names.iter().enumerate() {
        outln!(
            "mesh {i} ({name}): off/diag ratio {:.4} (uncoupled {:.4})",
            info.off_diagonal_ratio[i],
            info.initial_off_diagonal_ratio[i]
        );
    }
    for (e, link) in out.links.iter().enumerate() {
        let what = match link {
            Link::Points(_) => "points",
            Link::Functions(_) => "functions",
        };
        outln!(
            "coupling {}–{} ({} {what}): residual {:.4} → {:.4}",
            link.source(),
            link.target(),
            link.len(),
            info.initial_coupling_residual[e],
            info.coupling_residual[e]
        );
    }
    let seconds = info.timings.optimize;
    match info.method {
        Method::Optimize => outln!(
            "optimizer: {} iterations, {seconds:.3} s",
            info.optimizer.first().map_or(0, |o| o.iterations)
        ),
        Method::Procrustes => outln!("Procrustes limit (closed form), {seconds:.3} s"),
        Method::Bands { size } => outln!(
            "optimizer: {} bands of {size}, {} iterations in all, {seconds:.3} s",
            info.optimizer.len(),
            info.optimizer.iter().map(|o| o.iterations).sum::<usize>()
        ),
    }
}

/// Two meshes, their eigenbases and their coupled bases from one
/// correspondence spec: the common start of `pose-transfer` and `edit`.
pub struct CoupledPair {
    pub meshes: [(String, TriMesh); 2],
    pub bases: Vec<SpectralBasis>,
    pub coupled: CoupledBases,
    pub options: Options,
}

/// Reads both meshes and the correspondences (`spec`, optionally
/// subsampled on the first mesh), computes both eigenbases and couples them.
/// A coupling that stops on its budget is an error (so the reports of
/// `pose-transfer` and `edit` always count 0 unconverged runs).
pub fn coupled_pair(
    paths: [&Path; 2],
    spec: &str,
    corr_one_based: bool,
    sample: Option<usize>,
    options: &CoupleOptions,
) -> Result<CoupledPair> {
    let meshes = [read_named(paths[0], None)?, read_named(paths[1], None)?];
    let refs: Vec<(String, &TriMesh)> = meshes.iter().map(|(n, m)| (n.clone(), m)).collect();
    let mut opts = validate_options(options, &refs)?;
    let pairs =
        read_correspondences_spec(spec, index_base(corr_one_based), [&meshes[0], &meshes[1]])?;
    if pairs.is_empty() {
        return Err(input_error!("--corr {spec:?}: no correspondences"));
    }
    opts.params.sample = sample;
    let link = Link::Points(Correspondence {
        source: 0,
        target: 1,
        pairs,
    });
    let out = run_pipeline(&refs, &[link], &opts)?;
    if !out.coupled.info.converged {
        let budget = opts.params.coupling.couple.optimizer.max_iterations;
        return Err(anyhow::anyhow!(
            "{}; raise --max-iterations",
            unconverged_run(&out.coupled, budget)
        ));
    }
    Ok(CoupledPair {
        meshes,
        bases: out.bases,
        coupled: out.coupled,
        options: opts,
    })
}

#[cfg(test)]
mod vts_tests {
    use super::*;

    /// Issue #15, item 10: `.vts` files read without the one-based flag
    /// were accepted silently. A list with no vertex 0 read 0-based warns;
    /// one with a 0, a 1-based reading, or another extension does not.
    #[test]
    fn vts_read_0_based_without_a_vertex_0_warns() {
        let w = vts_base_warning("a/8_man_01.vts", IndexBase::Zero, &[4, 7, 1]);
        assert!(w.is_some_and(|w| w.contains("8_man_01.vts") && w.contains("1-based")));
        assert!(vts_base_warning("a.VTS", IndexBase::Zero, &[4, 7, 1]).is_some());
        assert!(vts_base_warning("a.vts", IndexBase::Zero, &[4, 0, 1]).is_none());
        assert!(vts_base_warning("a.vts", IndexBase::One, &[4, 7, 1]).is_none());
        assert!(vts_base_warning("a.txt", IndexBase::Zero, &[4, 7, 1]).is_none());
    }
}
