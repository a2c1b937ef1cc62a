//! `cargo xtask bench [--data DIR]`: timings and peak memory of the hot
//! paths on stated meshes, written to `docs/BENCHMARKS.md`.
//!
//! Each stage runs in its own child process (`xtask bench-stage NAME`), so
//! that its peak resident memory (`VmHWM` of `/proc/self/status`) is its
//! own; the time is the best of three runs inside the child (set-up such as
//! reading the mesh excluded, stated per stage). Criterion benchmarks
//! (`cargo bench`) remain the reference for careful comparisons; this table
//! is the overview a user reads.

use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use cqhb_apps::matching::{MatchParams, match_meshes};
use cqhb_apps::pipeline::compute_bases;
use cqhb_apps::similarity::{
    AutoSimilarity, SimilarityParams, auto_dissimilarity_matrix_with_progress,
};
use cqhb_apps::{BasisParams, Correspondence, SpectralBasis, couple_bases};
use cqhb_joint::CoupleParams;
use cqhb_lanczos::{MassMatrix, Params, Pencil, solve};
use cqhb_laplacian::{Mass, assemble};
use cqhb_mesh::TriMesh;
use cqhb_mesh::corr::{IndexBase, pairs_from_lists, read_index_list, read_pairs};
use serde_json::{Value, json};

/// (name, what is measured, needs the shared data)
const STAGES: &[(&str, &str, bool)] = &[
    (
        "assembly-ico6",
        "W and D, icosphere level 6 (40,962 V)",
        false,
    ),
    ("assembly-armadillo", "W and D, misc/armadillo.obj", true),
    (
        "eigs-ico5-k50",
        "k = 50 eigenpairs, icosphere level 5 (10,242 V)",
        false,
    ),
    (
        "eigs-ico6-k50",
        "k = 50 eigenpairs, icosphere level 6 (40,962 V)",
        false,
    ),
    (
        "eigs-ico6-k200",
        "k = 200 eigenpairs, icosphere level 6 (40,962 V)",
        false,
    ),
    (
        "eigs-ico7-k50",
        "k = 50 eigenpairs, icosphere level 7 (163,842 V)",
        false,
    ),
    (
        "couple-cat-lion",
        "joint diagonalization k = 20, k' = 40, cat ↔ lion, 55 markers (eigenbases excluded)",
        true,
    ),
    (
        "match-tosca",
        "end to end as `cqhb match` by default (anchored, k' = 100): both eigenbases, the matcher; 8_man_01 ↔ 8_gorilla_01 (5,000 V each), 10 ground-truth rows (i·⌊N/10⌋) as the points",
        true,
    ),
    (
        "similarity-tosca",
        "end to end as `cqhb similarity` without landmarks (automatic correspondences, both ways, k = 20, k' = 40, 25 points): the 31 eigenbases, the matcher's per-shape parts, 465 pairs; all 31 tosca-iso shapes (5,000 V each); one run, meshes read before",
        true,
    ),
];

fn best_of<T>(runs: usize, mut f: impl FnMut() -> Result<T>) -> Result<f64> {
    let mut best = f64::INFINITY;
    for _ in 0..runs {
        let t = Instant::now();
        f()?;
        best = best.min(t.elapsed().as_secs_f64());
    }
    Ok(best)
}

fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kb| kb.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

fn eigs(mesh: &TriMesh, k: usize) -> Result<f64> {
    let (lap, _) = assemble(mesh, &cqhb_laplacian::Params::default())?;
    let mass = match &lap.mass {
        Mass::Diagonal(d) => MassMatrix::Diagonal(d),
        Mass::Full(m) => MassMatrix::Sparse(m.as_ref()),
    };
    let pencil = Pencil::new(lap.stiffness.as_ref(), mass)?;
    best_of(3, || Ok(solve(&pencil, &Params::with_k(k))?))
}

/// Runs one stage in this process: `{seconds, peak_rss_mb, n}` as JSON on stdout.
pub fn stage(name: &str, data: &Path) -> Result<()> {
    let ico = |l| cqhb_mesh::synthetic::icosphere(l);
    let (seconds, n) = match name {
        "assembly-ico6" => {
            let m = ico(6)?;
            (
                best_of(3, || Ok(assemble(&m, &cqhb_laplacian::Params::default())?))?,
                m.n_vertices(),
            )
        }
        "assembly-armadillo" => {
            let m = cqhb_mesh::read_path(data.join("misc/armadillo.obj"), None)?;
            (
                best_of(3, || Ok(assemble(&m, &cqhb_laplacian::Params::default())?))?,
                m.n_vertices(),
            )
        }
        "eigs-ico5-k50" => (eigs(&ico(5)?, 50)?, 10_242),
        "eigs-ico6-k50" => (eigs(&ico(6)?, 50)?, 40_962),
        "eigs-ico6-k200" => (eigs(&ico(6)?, 200)?, 40_962),
        "eigs-ico7-k50" => (eigs(&ico(7)?, 50)?, 163_842),
        "couple-cat-lion" => {
            let read = |f: &str| cqhb_mesh::read_path(data.join("cat-lion").join(f), None);
            let (a, b) = (read("cat-reference.obj")?, read("lion-reference.obj")?);
            let p = BasisParams::new(40);
            let (ba, bb) = (
                SpectralBasis::compute(&a, &p, 0)?,
                SpectralBasis::compute(&b, &p, 1)?,
            );
            let pairs = read_pairs(
                data.join("cat-lion/markers-55.txt"),
                IndexBase::Zero,
                [Some(a.n_vertices()), Some(b.n_vertices())],
            )?;
            let corr = [Correspondence {
                source: 0,
                target: 1,
                pairs,
            }];
            let s = best_of(3, || {
                Ok(couple_bases(
                    &[&ba, &bb],
                    &corr,
                    &CoupleParams::new(20),
                    false,
                )?)
            })?;
            (s, a.n_vertices() + b.n_vertices())
        }
        "match-tosca" => {
            let dir = data.join("tosca-noniso");
            let read = |n: &str| -> Result<(TriMesh, Vec<u32>)> {
                let m = cqhb_mesh::read_path(dir.join(format!("{n}.off")), None)?;
                let v = read_index_list(
                    dir.join(format!("corres/{n}.vts")),
                    IndexBase::One,
                    Some(m.n_vertices()),
                )?;
                Ok((m, v))
            };
            let ((m1, v1), (m2, v2)) = (read("8_man_01")?, read("8_gorilla_01")?);
            let all = pairs_from_lists(&v1, &v2)?;
            // issue #14's protocol: rows r = i·⌊N/10⌋
            let pairs: Vec<[u32; 2]> = (0..10).map(|i| all[i * (all.len() / 10)]).collect();
            let params = MatchParams::default();
            let k_prime = params.anchored.zoomout.k_final.max(params.k);
            let s = best_of(3, || {
                let p = BasisParams::new(k_prime);
                let (b1, b2) = std::thread::scope(|s| {
                    let h = s.spawn(|| SpectralBasis::compute(&m1, &p, 0));
                    let b2 = SpectralBasis::compute(&m2, &p, 1);
                    (h.join(), b2)
                });
                let b1 = b1.map_err(|_| anyhow::anyhow!("eigensolve thread panicked"))??;
                Ok(match_meshes([&m1, &m2], &b1, &b2?, &pairs, &params)?)
            })?;
            (s, m1.n_vertices() + m2.n_vertices())
        }
        "similarity-tosca" => {
            let dir = data.join("tosca-iso");
            let mut names: Vec<std::path::PathBuf> = std::fs::read_dir(&dir)?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "off"))
                .collect();
            names.sort();
            let meshes = names
                .iter()
                .map(|p| cqhb_mesh::read_path(p, None))
                .collect::<Result<Vec<_>, _>>()?;
            let refs: Vec<&TriMesh> = meshes.iter().collect();
            let auto = AutoSimilarity::default();
            let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
            let params = SimilarityParams {
                threads,
                ..SimilarityParams::default()
            };
            let s = best_of(1, || {
                let bases = compute_bases(
                    &refs,
                    &BasisParams::new(auto.eigenpairs()),
                    threads,
                    &|_, _| {},
                )?;
                let basis_refs: Vec<&SpectralBasis> = bases.iter().collect();
                Ok(auto_dissimilarity_matrix_with_progress(
                    &refs,
                    &basis_refs,
                    &auto,
                    &params,
                    &|_, _| {},
                )?)
            })?;
            (s, meshes.iter().map(TriMesh::n_vertices).sum())
        }
        other => bail!("unknown bench stage {other:?}"),
    };
    println!(
        "{}",
        json!({"seconds": seconds, "peak_rss_mb": peak_rss_mb(), "vertices": n})
    );
    Ok(())
}

/// Runs `xtask bench-stage NAME [DATA]` and parses its JSON line.
fn run_stage(exe: &Path, name: &str, data: Option<&Path>) -> Result<Value> {
    let mut cmd = Command::new(exe);
    cmd.args(["bench-stage", name]);
    if let Some(d) = data {
        cmd.arg(d);
    }
    let out = cmd.output().with_context(|| format!("stage {name}"))?;
    if !out.status.success() {
        bail!(
            "stage {name} failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let line = String::from_utf8_lossy(&out.stdout);
    Ok(serde_json::from_str(line.lines().last().unwrap_or("{}"))?)
}

/// The icosphere level and k of an `eigs-icoL-kK` stage compared with
/// scipy (level 7 is not: ARPACK needs minutes there).
fn scipy_case(name: &str) -> Option<(u32, usize)> {
    let rest = name.strip_prefix("eigs-ico")?;
    let (level, k) = rest.split_once("-k")?;
    let level: u32 = level.parse().ok()?;
    (level <= 6).then_some((level, k.parse().ok()?))
}

/// Runs every stage in a child process and writes `docs/BENCHMARKS.md`;
/// with `scipy`, each eigensolve stage on icospheres up to level 6 is
/// alternated with scipy's `eigsh` on the same matrices (three rounds for
/// k = 50, one for k = 200) and the time ratios are tabulated.
pub fn run(data: Option<&Path>, scipy: bool) -> Result<()> {
    let exe = std::env::current_exe()?;
    let scipy = scipy && {
        let ok = crate::scipy::available();
        if !ok {
            println!("python3 with scipy not found: no scipy reference");
        }
        ok
    };
    let mtx_root = cqhb_testdata::workspace_root().join("target/bench-scipy");
    let mut ratio_rows = String::new();
    let mut md = String::from(
        "# Benchmarks\n\n\
         Generated by `cargo xtask bench` (do not edit by hand): best of three runs per stage, each\n\
         stage in its own process (peak resident memory is that process's `VmHWM`, set-up\n\
         included). Release build, `Par::Seq` inside every solve; the matching stage runs the two\n\
         eigensolves on two threads. For careful comparisons use the criterion benchmarks\n\
         (`cargo bench -p cqhb-lanczos`, `-p cqhb-joint`, `-p cqhb-apps`).\n\n",
    );
    let machine = std::thread::available_parallelism().map_or(1, |n| n.get());
    writeln!(md, "Machine: {machine} cores.\n")?;
    md.push_str(
        "| stage | what | vertices | time (s) | peak RSS (MB) |\n|---|---|---:|---:|---:|\n",
    );
    for &(name, what, needs_data) in STAGES {
        if needs_data && data.is_none() {
            writeln!(md, "| `{name}` | {what} | | skipped: no shared data | |")?;
            continue;
        }
        let v = run_stage(&exe, name, data)?;
        println!("{name}: {v}");
        if let Some((level, k)) = scipy_case(name).filter(|_| scipy) {
            let (dir, sigma) = crate::scipy::prepare(&mtx_root, level)?;
            let (rounds, reps) = if k >= 200 { (1, 1) } else { (3, 3) };
            let mut cells = Vec::new();
            let (mut best_ours, mut best_ref, mut worst_be) =
                (f64::INFINITY, f64::INFINITY, 0.0f64);
            for round in 0..rounds {
                // Round 0 reuses the stage run above.
                let ours = if round == 0 {
                    v["seconds"].as_f64().unwrap_or(f64::NAN)
                } else {
                    run_stage(&exe, name, data)?["seconds"]
                        .as_f64()
                        .unwrap_or(f64::NAN)
                };
                let (theirs, be) = crate::scipy::run(&dir, k, reps, sigma)?;
                println!(
                    "  round {round}: cqhb {ours:.3} s, scipy {theirs:.3} s, ratio {:.2}",
                    ours / theirs
                );
                cells.push(format!(
                    "{ours:.3} / {theirs:.3} = **{:.2}**",
                    ours / theirs
                ));
                best_ours = best_ours.min(ours);
                best_ref = best_ref.min(theirs);
                worst_be = worst_be.max(be);
            }
            writeln!(
                ratio_rows,
                "| `{name}` | {} | {:.2} | {worst_be:.0e} |",
                cells.join("; "),
                best_ours / best_ref
            )?;
        }
        writeln!(
            md,
            "| `{name}` | {what} | {} | {:.3} | {:.0} |",
            v["vertices"],
            v["seconds"].as_f64().unwrap_or(f64::NAN),
            v["peak_rss_mb"].as_f64().unwrap_or(f64::NAN)
        )?;
    }
    if !ratio_rows.is_empty() {
        md.push_str(
            "\n## Against scipy (`cargo xtask bench --scipy`)\n\n\
             `scipy.sparse.linalg.eigsh(W, k, M=D, sigma, which=\"LM\", tol=1e-12)` (ARPACK +\n\
             SuperLU, OpenBLAS on one thread) on the same matrices and shift, alternated with\n\
             cqhb's stage: each round is cqhb's best of three, then scipy's best of three (one\n\
             run for k = 200). This virtual machine's speed drifts by up to 1.7× within an hour,\n\
             so only ratios from one round are comparable. Issue #4 asks for ratios ≤ 0.3\n\
             (k = 50) and ≤ 0.2 (k = 200).\n\n\
             | stage | cqhb / scipy (s) per round | ratio of the bests | scipy's max backward error |\n\
             |---|---|---:|---:|\n",
        );
        md.push_str(&ratio_rows);
    }
    let path = cqhb_testdata::workspace_root().join("docs/BENCHMARKS.md");
    cqhb_mesh::io::write_atomic(&path, md.as_bytes())?;
    println!("{}", path.display());
    Ok(())
}
