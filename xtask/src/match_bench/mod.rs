//! `cargo xtask match-bench [--pairs noniso|iso|held-out|all] [--landmarks L]
//! [--pyfm] [--methods a,b,…] [--data DIR] [--out DIR]`: the matching
//! leaderboard.
//!
//! Every method ([`methods::METHODS`]) runs on every man → gorilla pair of
//! `tosca-noniso` (7 × 5), every within-class pair of `tosca-iso` (each
//! class's first pose → each other pose) and, held out, every gorilla → man
//! pair of `tosca-noniso` (the 35 non-isometric pairs reversed: the
//! defaults were chosen on the first two sets only), given only `L` ground-truth rows
//! $r = i\lfloor N/L\rfloor$ as correspondences. Each map `p2p_21` is scored
//! over all $N$ rows by the geodesic distance on MESH_1 between the matched
//! and the true vertex, divided by √area of MESH_1 ([`geodesics`]). The
//! table, the curves and a JSON with every pair go to `docs/MATCHING.md`,
//! `docs/matching/` (a full default run) or to `--out`.

mod geodesics;
mod methods;
mod metrics;
mod pairs;
mod report;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use cqhb_apps::SpectralBasis;
use cqhb_apps::pipeline::{BasisParams, compute_bases};
use cqhb_mesh::TriMesh;

use methods::{Input, METHODS, Method};
use pairs::{PairSet, Set};

/// Isometric pairs are scored on every this-many-th ground-truth row (1,000
/// of 5,000); non-isometric and held-out pairs on all 900.
pub const ISO_ROW_STEP: usize = 5;

/// Landmarks given to every matcher by default (the protocol).
pub const DEFAULT_LANDMARKS: usize = 10;

struct Options {
    data: PathBuf,
    set: PairSet,
    landmarks: usize,
    pyfm: bool,
    methods: Vec<&'static Method>,
    out: PathBuf,
    /// A full default run: the results go to docs/.
    canonical: bool,
}

fn parse(args: &[String]) -> Result<Options> {
    let (mut data, mut set, mut landmarks, mut pyfm, mut names, mut out) = (
        None::<PathBuf>,
        PairSet::All,
        DEFAULT_LANDMARKS,
        false,
        None::<String>,
        None::<PathBuf>,
    );
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = |what: &str| {
            it.next()
                .with_context(|| format!("{a} needs {what}"))
                .cloned()
        };
        match a.as_str() {
            "--data" => data = Some(value("a folder")?.into()),
            "--out" => out = Some(value("a folder")?.into()),
            "--pairs" => set = PairSet::parse(&value("noniso, iso, held-out or all")?)?,
            "--landmarks" => {
                let v = value("a count")?;
                landmarks = v
                    .parse()
                    .ok()
                    .filter(|l| *l > 0)
                    .with_context(|| format!("--landmarks {v:?}: a positive count"))?;
            }
            "--methods" => names = Some(value("a comma-separated list")?),
            "--pyfm" => pyfm = true,
            other => bail!(
                "unknown option {other:?}; usage: cargo xtask match-bench [--pairs noniso|iso|held-out|all] [--landmarks L] [--pyfm] [--methods a,b] [--data DIR] [--out DIR]"
            ),
        }
    }
    let methods: Vec<&'static Method> = match &names {
        None => METHODS.iter().collect(),
        Some(list) => list
            .split(',')
            .map(|n| {
                methods::find(n.trim()).with_context(|| {
                    let known: Vec<&str> = METHODS.iter().map(|m| m.name).collect();
                    format!(
                        "--methods: unknown method {n:?} (known: {})",
                        known.join(", ")
                    )
                })
            })
            .collect::<Result<_>>()?,
    };
    let canonical =
        names.is_none() && set == PairSet::All && landmarks == DEFAULT_LANDMARKS && out.is_none();
    let root = cqhb_testdata::workspace_root();
    let out = out.unwrap_or_else(|| {
        if canonical {
            root.join("docs")
        } else {
            root.join("target/match-bench")
        }
    });
    let data = crate::resolve_data(data)?;
    Ok(Options {
        data,
        set,
        landmarks,
        pyfm,
        methods,
        out,
        canonical,
    })
}

/// A mesh of the benchmark with its eigenbasis.
pub struct Shape {
    pub path: PathBuf,
    pub mesh: TriMesh,
    pub basis: SpectralBasis,
    /// Seconds to assemble and solve for [`methods::K_PRIME`] pairs.
    pub basis_seconds: f64,
}

fn load(data: &Path, folder: &str, name: &str) -> Result<Shape> {
    let path = data.join(format!("{folder}/{name}.off"));
    let mesh = cqhb_mesh::read_path(&path, None).with_context(|| path.display().to_string())?;
    let t = Instant::now();
    let mut bases = compute_bases(&[&mesh], &BasisParams::new(methods::K_PRIME), 1, &|_, _| {})
        .with_context(|| format!("{}: eigenbasis", path.display()))?;
    let basis_seconds = t.elapsed().as_secs_f64();
    Ok(Shape {
        path,
        mesh,
        basis: bases.remove(0),
        basis_seconds,
    })
}

/// One method on one pair.
#[derive(Debug, Clone, serde::Serialize)]
pub struct PairResult {
    pub pair: String,
    pub set: Set,
    pub summary: metrics::Summary,
    /// Matching seconds plus both shapes' eigenbasis seconds (scaled to the
    /// eigenpairs the method uses, see [`basis_share`]).
    pub seconds: f64,
    #[serde(skip)]
    pub errors: Vec<f64>,
}

impl PairResult {
    fn new(pair: &pairs::Pair, errors: Vec<f64>, seconds: f64) -> Self {
        Self {
            pair: pair.label(),
            set: pair.set,
            summary: metrics::summarize(&errors),
            seconds,
            errors,
        }
    }
}

/// The eigensolve seconds of a method that uses `k_prime` of the
/// [`methods::K_PRIME`] pairs computed: the measured time scaled by
/// `k_prime / K_PRIME` (Lanczos cost grows about linearly in the pairs at
/// these sizes).
fn basis_share(s: &Shape, k_prime: usize) -> f64 {
    s.basis_seconds * k_prime as f64 / methods::K_PRIME as f64
}

pub fn run(args: &[String]) -> Result<()> {
    let o = parse(args)?;
    let pairs = pairs::pairs(&o.data, o.set)?;
    let python = report::venv_python()?.context(
        "the exact geodesics need python3 (a venv with pygeodesic is created in target/pyfm-venv)",
    )?;
    let mut pyfm = if o.pyfm { report::pyfm_worker()? } else { None };
    std::fs::create_dir_all(&o.out).with_context(|| o.out.display().to_string())?;
    let t_all = Instant::now();
    let mut shapes: HashMap<(String, String), std::rc::Rc<Shape>> = HashMap::new();
    let mut shape = |folder: &str, name: &str| -> Result<std::rc::Rc<Shape>> {
        let key = (folder.to_string(), name.to_string());
        if let Some(s) = shapes.get(&key) {
            return Ok(s.clone());
        }
        let s = std::rc::Rc::new(load(&o.data, folder, name)?);
        shapes.insert(key, s.clone());
        Ok(s)
    };
    let mut results: Vec<(String, Vec<PairResult>)> = o
        .methods
        .iter()
        .map(|m| (m.name.to_string(), Vec::new()))
        .collect();
    let mut pyfm_results: Vec<(String, Vec<PairResult>)> = Vec::new();
    let mut distances: Option<((String, String), geodesics::TruthDistances)> = None;
    for (p, pair) in pairs.iter().enumerate() {
        let (s1, s2) = (
            shape(pair.folder, &pair.name_1)?,
            shape(pair.folder, &pair.name_2)?,
        );
        let full_truth = pairs::truth(&o.data, pair, s1.mesh.n_vertices(), s2.mesh.n_vertices())?;
        let landmarks = pairs::landmarks(&full_truth, o.landmarks);
        let key = (pair.folder.to_string(), pair.name_1.clone());
        // Isometric pairs are scored on every ISO_ROW_STEP-th row: exact
        // geodesics from all 5,000 rows would cost ~7 min per MESH_1.
        let truth: Vec<[u32; 2]> = if pair.set == Set::Isometric {
            full_truth.iter().step_by(ISO_ROW_STEP).copied().collect()
        } else {
            full_truth
        };
        if distances.as_ref().is_none_or(|(k, _)| *k != key) {
            let sources: Vec<u32> = truth.iter().map(|t| t[0]).collect();
            distances = Some((
                key,
                geodesics::TruthDistances::exact(
                    &python,
                    &s1.path,
                    pair.folder,
                    &s1.basis,
                    &sources,
                )?,
            ));
        }
        let dist = &distances.as_ref().map(|d| &d.1).context("distances")?;
        let input = Input {
            mesh_1: &s1.mesh,
            mesh_2: &s2.mesh,
            basis_1: &s1.basis,
            basis_2: &s2.basis,
            landmarks: &landmarks,
        };
        let mut line = format!("[{}/{}] {}:", p + 1, pairs.len(), pair.label());
        for (m, (_, out)) in o.methods.iter().zip(results.iter_mut()) {
            let t = Instant::now();
            let p2p = methods::run(m, &input)
                .with_context(|| format!("{} on {}", m.name, pair.label()))?;
            let seconds = t.elapsed().as_secs_f64()
                + basis_share(&s1, m.k_prime)
                + basis_share(&s2, m.k_prime);
            let r = PairResult::new(pair, dist.errors(&p2p, &truth)?, seconds);
            line += &format!(" {} {:.4}", m.name, r.summary.mean);
            out.push(r);
        }
        if let Some(worker) = pyfm.as_mut() {
            let variants = worker.run(&s1.path, &s2.path, &landmarks)?;
            for (name, p2p, seconds) in variants {
                let r = PairResult::new(pair, dist.errors(&p2p, &truth)?, seconds);
                line += &format!(" {name} {:.4}", r.summary.mean);
                let slot = match pyfm_results.iter().position(|(n, _)| *n == name) {
                    Some(i) => i,
                    None => {
                        pyfm_results.push((name.clone(), Vec::new()));
                        pyfm_results.len() - 1
                    }
                };
                pyfm_results[slot].1.push(r);
            }
        }
        println!("{line}");
    }
    // How far `cqhb eval`'s heat-method distances are from the exact ones
    // used here, on the first MESH_1 of each set.
    let mut heat = Vec::new();
    for pair in Set::ALL
        .into_iter()
        .filter_map(|set| pairs.iter().find(|p| p.set == set))
    {
        let s = shape(pair.folder, &pair.name_1)?;
        heat.push(geodesics::validate(
            &python,
            &s.path,
            pair.folder,
            &s.mesh,
            &s.basis,
            20,
        )?);
    }
    let mut rows: Vec<report::Row> = Vec::new();
    for (m, (name, r)) in o.methods.iter().zip(results) {
        rows.push(report::Row {
            name,
            about: m.about.to_string(),
            peer: false,
            pairs: r,
        });
    }
    for (name, r) in pyfm_results {
        rows.push(report::Row {
            about: report::pyfm_about(&name),
            name,
            peer: true,
            pairs: r,
        });
    }
    report::write(
        &rows,
        &report::Setup {
            landmarks: o.landmarks,
            canonical: o.canonical,
            out: o.out.clone(),
            seconds: t_all.elapsed().as_secs_f64(),
            geodesics: geodesics::DESCRIPTION.to_string(),
            heat,
        },
    )?;
    Ok(())
}

/// `cargo xtask geodesic-check [--data DIR] REL...`: the heat method against
/// exact distances on the named meshes (relative to the data folder).
pub fn geodesic_check(args: &[String]) -> Result<()> {
    let data = crate::resolve_data(None)?;
    let python = report::venv_python()?.context("no python3: the exact geodesics need it")?;
    for rel in args {
        let (folder, name) = rel.rsplit_once('/').context("REL: folder/name")?;
        let s = load(&data, folder, name)?;
        let v = geodesics::validate(&python, &s.path, folder, &s.mesh, &s.basis, 20)?;
        println!("{}", serde_json::to_string(&v)?);
    }
    Ok(())
}
