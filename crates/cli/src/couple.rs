//! `cqhb couple`: coupled quasi-harmonic bases of two or more meshes.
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
use cqhb_apps::sample::farthest_points;
use cqhb_apps::{BasisParams, Correspondence, CoupledBases, SpectralBasis, couple_bases};
use cqhb_joint::{CoupleParams, Penalty};
use cqhb_mesh::TriMesh;
use cqhb_mesh::corr::IndexBase;
use serde_json::{Value, json};

use crate::args::{CoupleArgs, CoupleOptions, PenaltyArg};
use crate::input_error;

/// Validated [`CoupleOptions`].
pub struct Options {
    pub basis: BasisParams,
    pub couple: CoupleParams,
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
    let mut basis = BasisParams::new(o.k_prime);
    basis.laplacian.mass = o.mass;
    let mut couple = CoupleParams::new(o.k);
    couple.mu = o.mu;
    couple.penalty = match o.penalty {
        PenaltyArg::Ordered => Penalty::Ordered,
        PenaltyArg::Off => Penalty::Off,
    };
    couple.optimizer.max_iterations = o.max_iterations;
    Ok(Options {
        basis,
        couple,
        quiet: o.quiet,
    })
}

/// The index base of `--one-based`.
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

/// `couple.json` without the optimizer part (added by [`write_outputs`]).
pub fn couple_report(
    params: Value,
    names: &[String],
    bases: &[SpectralBasis],
    coupled: &CoupledBases,
    corrs: &[(Correspondence, String)],
    eigensolve: f64,
    t0: Instant,
) -> Value {
    json!({
        "parameters": params,
        "meshes": meshes_json(names, bases, coupled),
        "couplings": couplings_json(corrs, coupled),
        "timings_s": {
            "eigensolve": eigensolve,
            "optimize": coupled.optimize_seconds,
            "total": t0.elapsed().as_secs_f64(),
        },
    })
}

/// One `--corr` value: `FILE` (two meshes) or `I:J:FILE`.
fn parse_corr_spec(spec: &str, n_meshes: usize) -> Result<(usize, usize, String)> {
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
                "--corr {spec:?}: with {n_meshes} meshes each --corr must be I:J:FILE"
            ));
        }
    };
    if i >= n_meshes || j >= n_meshes || i == j {
        return Err(input_error!(
            "--corr {spec:?}: needs two different mesh indices below {n_meshes}"
        ));
    }
    Ok((i, j, file))
}

/// Reads the correspondences of `--corr`, bounds-checked against the meshes
/// (errors name the file and line), optionally subsampled.
fn read_correspondences(
    args: &CoupleArgs,
    meshes: &[(String, TriMesh)],
) -> Result<Vec<(Correspondence, String)>> {
    let base = index_base(args.one_based);
    let mut out = Vec::new();
    for spec in &args.corr {
        let (i, j, file) = parse_corr_spec(spec, meshes.len())?;
        let mut pairs = read_pairs_spec(&file, base, [&meshes[i], &meshes[j]])?;
        if let Some(l) = args.sample {
            pairs = subsample(&pairs, &meshes[i].1, l);
        }
        if pairs.is_empty() {
            return Err(input_error!("--corr {spec:?}: no correspondences"));
        }
        out.push((
            Correspondence {
                source: i,
                target: j,
                pairs,
            },
            file,
        ));
    }
    Ok(out)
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
        let la = cqhb_mesh::corr::read_index_list(a, base, Some(ni))?;
        let lb = cqhb_mesh::corr::read_index_list(b, base, Some(nj))?;
        return cqhb_mesh::corr::pairs_from_lists(&la, &lb)
            .with_context(|| format!("{a} and {b}"))
            .map_err(|e| input_error!("{e:#}"));
    }
    Ok(cqhb_mesh::corr::read_pairs(
        spec,
        base,
        [Some(ni), Some(nj)],
    )?)
}

/// `count` of `pairs` spread over the source mesh by farthest-point sampling
/// (starting from the first pair), in sampling order.
pub fn subsample(pairs: &[[u32; 2]], source: &TriMesh, count: usize) -> Vec<[u32; 2]> {
    let candidates: Vec<usize> = pairs.iter().map(|p| p[0] as usize).collect();
    let Some(&start) = candidates.first() else {
        return Vec::new();
    };
    let chosen = farthest_points(source.positions(), &candidates, start, count);
    chosen
        .into_iter()
        .filter_map(|v| pairs.iter().find(|p| p[0] as usize == v).copied())
        .collect()
}

/// The eigenbases of `meshes`, up to `available_parallelism` at a time (each
/// solve itself is sequential), with one progress line on stderr.
pub fn compute_bases(
    meshes: &[(String, &TriMesh)],
    params: &BasisParams,
    quiet: bool,
) -> Result<Vec<SpectralBasis>> {
    let show = !quiet && std::io::stderr().is_terminal();
    let status = Mutex::new(vec![(0usize, params.eigs.k); meshes.len()]);
    let print = |status: &[(usize, usize)]| {
        let parts: Vec<String> = status
            .iter()
            .enumerate()
            .map(|(i, (c, w))| format!("mesh {i} {c}/{w}"))
            .collect();
        let mut e = std::io::stderr();
        let _ = write!(e, "\r  eigs: {}", parts.join(", "));
        let _ = e.flush();
    };
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut out = Vec::with_capacity(meshes.len());
    for (chunk_index, chunk) in meshes.chunks(threads.max(1)).enumerate() {
        let results: Vec<_> = std::thread::scope(|scope| {
            let handles: Vec<_> = chunk
                .iter()
                .enumerate()
                .map(|(c, (_, mesh))| {
                    let shape = chunk_index * threads + c;
                    let status = &status;
                    scope.spawn(move || {
                        SpectralBasis::compute_with_progress(mesh, params, shape, &mut |p| {
                            if show && let Ok(mut s) = status.lock() {
                                s[shape] = (p.converged, p.wanted);
                                print(&s);
                            }
                        })
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| {
                    h.join()
                        .map_err(|_| anyhow::anyhow!("an eigensolve panicked"))
                })
                .collect()
        });
        for (c, r) in results.into_iter().enumerate() {
            let name = &chunk[c].0;
            out.push(r?.with_context(|| name.clone())?);
        }
    }
    if show {
        eprintln!();
    }
    Ok(out)
}

/// Writes `coupled_I.npy`, `coeffs_I.npy`, `evals_I.npy` and `couple.json`
/// (`report`, completed with the per-mesh and per-coupling diagnostics).
pub fn write_outputs(
    dir: &Path,
    bases: &[SpectralBasis],
    coupled: &CoupledBases,
    mut report: Value,
) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    for (i, (basis, (a, phi))) in bases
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
        m.insert("converged".into(), json!(coupled.converged));
        m.insert("optimizer".into(), optimizer_json(coupled));
    }
    let mut bytes = serde_json::to_vec_pretty(&report)?;
    bytes.push(b'\n');
    cqhb_mesh::io::write_atomic(&dir.join("couple.json"), &bytes)?;
    Ok(())
}

fn optimizer_json(c: &CoupledBases) -> Value {
    let o = &c.info.optimizer;
    json!({
        "iterations": o.iterations,
        "evaluations": o.evaluations,
        "stop_reason": format!("{:?}", o.stop_reason),
        "final_objective": o.final_objective,
        "final_gradient_norm": o.final_gradient_norm,
        "gradient_tolerance": o.gradient_tolerance,
        "feasibility_error": o.feasibility_error,
        "seconds": o.elapsed.as_secs_f64(),
        "objective_trace": o.objective_trace,
    })
}

/// The parameters' part of `couple.json`.
pub fn parameters_json(o: &Options) -> Value {
    json!({
        "k": o.couple.k,
        "k_prime": o.basis.eigs.k,
        "mu": o.couple.mu,
        "penalty": format!("{:?}", o.couple.penalty).to_lowercase(),
        "mass": format!("{:?}", o.basis.laplacian.mass).to_lowercase(),
        "max_iterations": o.couple.optimizer.max_iterations,
    })
}

/// Per mesh: name, vertices, the off/diag ratio of $\hat\Phi^\top W\hat\Phi$
/// uncoupled (the start) and coupled, eigensolve seconds.
pub fn meshes_json(names: &[String], bases: &[SpectralBasis], c: &CoupledBases) -> Value {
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

/// Per coupling: the two meshes, the file, the number of points and the
/// coupling residual $\lVert P\hat\Phi_I - Q\hat\Phi_J\rVert_F$ before and after.
pub fn couplings_json(corrs: &[(Correspondence, String)], c: &CoupledBases) -> Value {
    Value::Array(
        corrs
            .iter()
            .enumerate()
            .map(|(e, (corr, file))| {
                json!({
                    "source": corr.source,
                    "target": corr.target,
                    "file": file,
                    "points": corr.pairs.len(),
                    "coupling_residual": {
                        "before": c.info.initial_coupling_residual[e],
                        "after": c.info.coupling_residual[e],
                    },
                })
            })
            .collect(),
    )
}

/// The error returned after writing the best point of a run that did not converge.
pub fn not_converged(dir: &Path, c: &CoupledBases) -> anyhow::Error {
    let o = &c.info.optimizer;
    anyhow::anyhow!(
        "the joint diagonalization did not converge in {} iterations (gradient norm {:.3e}, tolerance {:.3e}); the best point found is in {} with \"converged\": false",
        o.iterations,
        o.final_gradient_norm,
        o.gradient_tolerance,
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
    let opts = validate_options(&args.options, &refs)?;
    let corrs = read_correspondences(&args, &meshes)?;
    let t_eigs = Instant::now();
    let bases = compute_bases(&refs, &opts.basis, opts.quiet)?;
    let eigensolve = t_eigs.elapsed().as_secs_f64();
    let plain: Vec<Correspondence> = corrs.iter().map(|(c, _)| c.clone()).collect();
    let basis_refs: Vec<&SpectralBasis> = bases.iter().collect();
    let coupled = couple_bases(&basis_refs, &plain, &opts.couple, true)?;
    let names: Vec<String> = meshes.iter().map(|(n, _)| n.clone()).collect();
    let mut params = parameters_json(&opts);
    if let Value::Object(m) = &mut params {
        m.insert("one_based".into(), json!(args.one_based));
        m.insert("sample".into(), json!(args.sample));
    }
    let report = couple_report(params, &names, &bases, &coupled, &corrs, eigensolve, t0);
    write_outputs(&args.out, &bases, &coupled, report)?;
    print_summary(&names, &coupled, &corrs);
    if !coupled.converged {
        return Err(not_converged(&args.out, &coupled));
    }
    Ok(())
}

fn print_summary(names: &[String], c: &CoupledBases, corrs: &[(Correspondence, String)]) {
    for (i, name) in names.iter().enumerate() {
        println!(
            "mesh {i} ({name}): off/diag ratio {:.4} (uncoupled {:.4})",
            c.info.off_diagonal_ratio[i], c.info.initial_off_diagonal_ratio[i]
        );
    }
    for (e, (corr, _)) in corrs.iter().enumerate() {
        println!(
            "coupling {}–{} ({} points): residual {:.4} → {:.4}",
            corr.source,
            corr.target,
            corr.pairs.len(),
            c.info.initial_coupling_residual[e],
            c.info.coupling_residual[e]
        );
    }
    println!(
        "optimizer: {} iterations, {:.3} s",
        c.info.optimizer.iterations, c.optimize_seconds
    );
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
/// A coupling that stops on its budget is an error.
pub fn coupled_pair(
    paths: [&Path; 2],
    spec: &str,
    one_based: bool,
    sample: Option<usize>,
    options: &CoupleOptions,
) -> Result<CoupledPair> {
    let meshes = [read_named(paths[0], None)?, read_named(paths[1], None)?];
    let refs: Vec<(String, &TriMesh)> = meshes.iter().map(|(n, m)| (n.clone(), m)).collect();
    let opts = validate_options(options, &refs)?;
    let mut pairs = read_pairs_spec(spec, index_base(one_based), [&meshes[0], &meshes[1]])?;
    if let Some(l) = sample {
        pairs = subsample(&pairs, &meshes[0].1, l);
    }
    if pairs.is_empty() {
        return Err(input_error!("--corr {spec:?}: no correspondences"));
    }
    let bases = compute_bases(&refs, &opts.basis, opts.quiet)?;
    let corr = Correspondence {
        source: 0,
        target: 1,
        pairs,
    };
    let coupled = couple_bases(&[&bases[0], &bases[1]], &[corr], &opts.couple, true)?;
    if !coupled.converged {
        let o = &coupled.info.optimizer;
        return Err(anyhow::anyhow!(
            "the joint diagonalization did not converge in {} iterations (gradient norm {:.3e}, tolerance {:.3e}); raise --max-iterations",
            o.iterations,
            o.final_gradient_norm,
            o.gradient_tolerance
        ));
    }
    Ok(CoupledPair {
        meshes,
        bases,
        coupled,
        options: opts,
    })
}
