//! `cqhb similarity`: dissimilarity of a collection (Fig. 9).
//!
//! A run computes every pair `i < j` of its meshes, or with `--shard I/N`
//! the pairs numbered `I` mod `N` ([`Shard`]) into a shard folder
//! (`shard.json`, `values.npy`) that `--merge` assembles
//! ([`crate::similarity_shard`]). Either way each finished pair is
//! journaled ([`crate::journal`]), so a killed run restarted with the same
//! `--out` resumes, and only the meshes of the pairs still to compute get
//! an eigenbasis, read from `--cache` when it holds one
//! ([`crate::basis_cache`]).
//!
//! Every pair's value depends only on its two meshes and the parameters
//! (the eigensolver and the coupling are deterministic, and sequential
//! inside a pair), so a resumed run, a merge of shards, a run from cached
//! bases and a plain run write bit-identical `dissimilarity.npy` and
//! `dissimilarity.csv`.

use std::io::{IsTerminal, Write};
use std::path::Path;
use std::sync::Mutex;
use std::time::Instant;

use anyhow::Result;
use cqhb_apps::SpectralBasis;
use cqhb_apps::pipeline::sample_rows;
use cqhb_apps::similarity::{
    AutoSimilarity, PairJob, PairResult, Shard, SimilarityParams, assemble,
    auto_pair_dissimilarities, landmark_pair_dissimilarities, nearest_neighbor_accuracy,
};
use cqhb_mesh::TriMesh;
use cqhb_mesh::corr::read_index_list;
use faer::Mat;
use serde_json::{Value, json};

use crate::args::SimilarityArgs;
use crate::basis_cache::{self, Input};
use crate::cmd_couple::{index_base, validate_options};
use crate::input_error;
use crate::journal::{self, Journal};
use crate::similarity_shard::{self, RunKeys};
use crate::staging::{Layout, Staging};

/// The class of a shape: the [`class_label`](cqhb_apps::retrieval::class_label)
/// of its file stem (`cat3.off` → `cat`).
pub fn class_of(name: &str) -> String {
    let stem = Path::new(name)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    cqhb_apps::retrieval::class_label(&stem)
}

/// What `similarity.json` says besides the matrix, the same for every
/// shard of a run (so `--merge` writes it from the shards).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ReportHead {
    /// The meshes, as given.
    pub meshes: Vec<String>,
    /// Where the correspondences come from.
    pub correspondences: String,
    /// Correspondences per pair.
    pub points: usize,
    /// Coupled functions per mesh.
    pub k: usize,
    /// Eigenpairs per mesh the coupling uses.
    pub k_prime: usize,
    /// Joint diagonalizations per pair (2 when the automatic matcher runs
    /// both ways and the lower ratio is kept).
    pub couplings_per_pair: usize,
}

pub fn run(args: SimilarityArgs) -> Result<()> {
    if !args.merge.is_empty() {
        return similarity_shard::merge(&args);
    }
    let auto = args.landmarks.is_empty();
    if !auto && args.landmarks.len() != args.meshes.len() {
        return Err(input_error!(
            "{} meshes but {} --landmarks files: one index list per mesh",
            args.meshes.len(),
            args.landmarks.len()
        ));
    }
    if args.points == 0 {
        return Err(input_error!(
            "--points 0: no correspondences to couple from"
        ));
    }
    let shard = match args.shard {
        Some((i, n)) => Shard::new(i, n)?,
        None => Shard::whole(),
    };
    if let Some(c) = &args.cache {
        std::fs::create_dir_all(c).map_err(|source| cqhb_mesh::Error::Io {
            path: c.clone(),
            source,
        })?;
    }
    let base = index_base(args.landmarks_one_based);
    let mut inputs = Vec::new();
    let mut landmarks = Vec::new();
    for (i, m) in args.meshes.iter().enumerate() {
        let input = Input::read(m)?;
        if let Some(l) = args.landmarks.get(i) {
            landmarks.push(read_index_list(l, base, Some(input.mesh.n_vertices()))?);
        }
        inputs.push(input);
    }
    let rows_n = landmarks.first().map_or(0, Vec::len);
    if let Some((i, l)) = landmarks
        .iter()
        .enumerate()
        .find(|(_, l)| l.len() != rows_n)
    {
        return Err(input_error!(
            "{}: {} landmarks, but {} has {rows_n}: the lists must be line-aligned",
            args.landmarks[i].display(),
            l.len(),
            args.landmarks[0].display()
        ));
    }
    let refs: Vec<(String, &TriMesh)> = inputs.iter().map(|m| (m.name.clone(), &m.mesh)).collect();
    let mut opts = validate_options(&args.options, &refs)?;
    let coupling_k_prime = opts.params.k_prime();
    let auto_params = AutoSimilarity {
        points: args.points,
        coupling_k_prime,
        ..AutoSimilarity::default()
    };
    if auto {
        // the matcher's eigenpairs; the coupling uses the first k' of them
        opts.params.basis.eigs.k = auto_params.eigenpairs();
        if let Some((name, m)) = refs
            .iter()
            .find(|(_, m)| m.n_vertices() < opts.params.basis.eigs.k)
        {
            return Err(input_error!(
                "{name}: has {} vertices, fewer than the {} eigenpairs the automatic matcher needs",
                m.n_vertices(),
                opts.params.basis.eigs.k
            ));
        }
    }
    let rows = if auto {
        Vec::new()
    } else {
        sample_rows(&landmarks[0], &inputs[0].mesh, args.points)
    };
    let params = SimilarityParams {
        couple: opts.params.coupling.couple,
        threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let keys = RunKeys::new(
        &inputs,
        &landmarks,
        &format!(
            "{:?} {:?} {}",
            opts.params.basis,
            params.couple,
            if auto {
                format!("auto {auto_params:?}")
            } else {
                format!("landmarks rows {rows:?}")
            }
        ),
    );
    let head = ReportHead {
        meshes: inputs.iter().map(|m| m.name.clone()).collect(),
        correspondences: if auto {
            "automatic (the matcher of cqhb match --auto), per pair".into()
        } else {
            "landmark rows, farthest-point samples on the first mesh".into()
        },
        points: if auto { args.points } else { rows.len() },
        k: opts.params.k(),
        k_prime: coupling_k_prime,
        couplings_per_pair: if auto && auto_params.both_directions {
            2
        } else {
            1
        },
    };

    // Resume: the pairs the journal holds are not computed again.
    let n = inputs.len();
    let pairs = shard.pairs(n);
    let journal_path = journal::path_of(&args.out)?;
    let (journal, mut results, note) = Journal::open(&journal_path, &keys.run(shard), &pairs)?;
    if let Some(note) = note {
        eprintln!("cqhb: note: {note}");
    }
    if !results.is_empty() && !opts.quiet {
        eprintln!(
            "cqhb: resuming from {}: {} of {} pairs already done",
            journal_path.display(),
            results.len(),
            pairs.len()
        );
    }
    let todo: Vec<(usize, usize)> = pairs
        .iter()
        .copied()
        .filter(|p| !results.iter().any(|r| (r.i, r.j) == *p))
        .collect();

    // Only the meshes of the pairs to compute need a basis; they are
    // renumbered 0.. for the library, and the pairs with them.
    let mut needed: Vec<usize> = todo.iter().flat_map(|&(i, j)| [i, j]).collect();
    needed.sort_unstable();
    needed.dedup();
    let local = |g: usize| needed.binary_search(&g).unwrap_or(usize::MAX);
    let sub_inputs: Vec<&Input> = needed.iter().map(|&g| &inputs[g]).collect();
    let bases = basis_cache::bases(
        &sub_inputs,
        &opts.params.basis,
        args.cache.as_deref(),
        opts.quiet,
    )?;
    let basis_refs: Vec<&SpectralBasis> = bases.iter().collect();
    let local_pairs: Vec<(usize, usize)> =
        todo.iter().map(|&(i, j)| (local(i), local(j))).collect();
    let bar = Progress::new(pairs.len(), results.len(), opts.quiet);
    let journal_error = Mutex::new(None::<anyhow::Error>);
    let on_pair = |r: &PairResult, done: usize, _: usize| {
        let global = PairResult {
            i: needed[r.i],
            j: needed[r.j],
            ..*r
        };
        if let Err(e) = journal.append(&global)
            && let Ok(mut slot) = journal_error.lock()
            && slot.is_none()
        {
            eprintln!("cqhb: warning: {e:#}: a restart will recompute this run's pairs");
            *slot = Some(e);
        }
        bar.update(done);
    };
    let job = PairJob {
        pairs: &local_pairs,
        on_pair: &on_pair,
    };
    let computed = if todo.is_empty() {
        Vec::new()
    } else if auto {
        let mesh_refs: Vec<&TriMesh> = sub_inputs.iter().map(|m| &m.mesh).collect();
        auto_pair_dissimilarities(&mesh_refs, &basis_refs, &auto_params, &params, &job)?
    } else {
        let sub_landmarks: Vec<Vec<u32>> = needed.iter().map(|&g| landmarks[g].clone()).collect();
        landmark_pair_dissimilarities(&basis_refs, &sub_landmarks, &rows, &params, &job)?
    };
    bar.finish();
    results.extend(computed.into_iter().map(|r| PairResult {
        i: needed[r.i],
        j: needed[r.j],
        ..r
    }));

    if args.shard.is_some() {
        similarity_shard::write_shard(&args.out, &head, &keys, shard, &pairs, &results)?;
        journal.remove()?;
        outln!(
            "shard {}/{} of {n} shapes: {} pairs; {}",
            shard.index(),
            shard.count(),
            pairs.len(),
            args.out.display()
        );
        return Ok(());
    }
    let (d, info) = assemble(n, &results);
    let accuracy = write_result(&args.out, &head, &d, &info)?;
    journal.remove()?;
    outln!(
        "{n} shapes, {} pairs, {} correspondences each: nearest-neighbour class accuracy {:.3}; {}",
        n * (n - 1) / 2,
        head.points,
        accuracy,
        args.out.display()
    );
    Ok(())
}

/// Writes `dissimilarity.npy`, `dissimilarity.csv` and `similarity.json`
/// into `out` (all or nothing); returns the nearest-neighbour accuracy.
pub fn write_result(
    out: &Path,
    head: &ReportHead,
    d: &Mat<f64>,
    info: &cqhb_apps::similarity::SimilarityInfo,
) -> Result<f64> {
    let n = d.nrows();
    let classes: Vec<String> = head.meshes.iter().map(|m| class_of(m)).collect();
    let accuracy = nearest_neighbor_accuracy(d, &classes);
    // scored only over the shapes with another of their class (None: none has)
    let ranking = cqhb_apps::retrieval::retrieval(d, &classes).ok();
    let staging = Staging::new(out, LAYOUT)?;
    cqhb_mesh::io::write_atomic(
        &staging.path().join("dissimilarity.npy"),
        &cqhb_io::npy::encode_matrix(d.as_ref()),
    )?;
    let mut csv = String::new();
    for i in 0..n {
        let row: Vec<String> = (0..n).map(|j| format!("{:.6}", d[(i, j)])).collect();
        csv.push_str(&row.join(","));
        csv.push('\n');
    }
    cqhb_mesh::io::write_atomic(&staging.path().join("dissimilarity.csv"), csv.as_bytes())?;
    let report = json!({
        "meshes": head.meshes,
        "classes": classes,
        "correspondences": head.correspondences,
        "points": head.points,
        "k": head.k,
        "k_prime": head.k_prime,
        "dissimilarity": (0..n).map(|i| (0..n).map(|j| d[(i, j)]).collect::<Vec<_>>()).collect::<Vec<_>>(),
        "nearest_neighbor_accuracy": accuracy,
        "mean_average_precision": ranking.map(|r| r.mean_average_precision),
        "retrieval_queries": ranking.map(|r| r.queries),
        "unconverged_pairs": info.unconverged,
        "optimizations": {
            "runs": n * n.saturating_sub(1) / 2 * head.couplings_per_pair,
            "pairs_with_an_unconverged_run": info.unconverged.len(),
        },
        "optimize_s": info.optimize_seconds,
    });
    if !info.unconverged.is_empty() {
        eprintln!(
            "cqhb: warning: the joint diagonalization of {} of {} pairs stopped on its iteration budget before converging (their best point is used; listed as unconverged_pairs in similarity.json)",
            info.unconverged.len(),
            n * n.saturating_sub(1) / 2
        );
    }
    write_json(&staging.path().join("similarity.json"), &report)?;
    staging.commit()?;
    Ok(accuracy)
}

/// Pretty JSON with a final newline, atomically.
pub fn write_json(path: &Path, v: &Value) -> Result<()> {
    let mut bytes = serde_json::to_vec_pretty(v)?;
    bytes.push(b'\n');
    cqhb_mesh::io::write_atomic(path, &bytes)?;
    Ok(())
}

/// `dissimilarity.npy`, `dissimilarity.csv`, then `similarity.json`.
const LAYOUT: Layout = Layout {
    manifests: &["similarity.json"],
    files: &["dissimilarity.npy", "dissimilarity.csv"],
};

/// The progress bar of the pairs on stderr, when it is a terminal and not
/// `--quiet`: `pairs [####------] 12/45  0:23 elapsed  ETA 1:05`, the
/// estimate from this run's pace (pairs resumed from the journal count as
/// done but not towards the pace).
struct Progress {
    show: bool,
    total: usize,
    resumed: usize,
    start: Instant,
}

impl Progress {
    fn new(total: usize, resumed: usize, quiet: bool) -> Self {
        let p = Self {
            show: !quiet && std::io::stderr().is_terminal() && resumed < total,
            total,
            resumed,
            start: Instant::now(),
        };
        p.update(0);
        p
    }

    /// `done` pairs of this run finished.
    fn update(&self, done: usize) {
        if !self.show {
            return;
        }
        let all = (self.resumed + done).min(self.total);
        const WIDTH: usize = 30;
        let filled = (WIDTH * all).checked_div(self.total).unwrap_or(WIDTH);
        let elapsed = self.start.elapsed().as_secs_f64();
        let eta = if done == 0 {
            "--:--".to_string()
        } else {
            clock(elapsed / done as f64 * (self.total - all) as f64)
        };
        let mut e = std::io::stderr();
        let _ = write!(
            e,
            "\r  pairs [{}{}] {all}/{}  {} elapsed  ETA {eta} ",
            "#".repeat(filled),
            "-".repeat(WIDTH - filled),
            self.total,
            clock(elapsed),
        );
        let _ = e.flush();
    }

    fn finish(&self) {
        if self.show {
            eprintln!();
        }
    }
}

/// `m:ss` or `h:mm:ss`.
fn clock(seconds: f64) -> String {
    let s = seconds.max(0.0).round() as u64;
    if s >= 3600 {
        format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
    } else {
        format!("{}:{:02}", s / 60, s % 60)
    }
}
