//! Shards of `cqhb similarity`: `--shard I/N` writes the pairs of shard `I`
//! ([`Shard`]: the pairs numbered `I` mod `N`, 0-based) into its own
//! folder, and `--merge DIR… --out OUT` assembles the matrix from the `N`
//! shard folders, writing the files of an unsharded run, bit for bit.
//!
//! A shard folder holds `values.npy` (the shard's $d_{ij}$, float64, in the
//! order of its pairs) and `shard.json` (last): the format tag, the shard
//! `index` and `count`, the meshes (as given, with the BLAKE3 hash of each
//! file), `meshes_key` (a hash of the mesh files and landmark lists) and
//! `params_key` (a hash of every parameter of the run), the pairs `[i, j]`,
//! the unconverged pairs, optimizer seconds, and the head of
//! `similarity.json` ([`ReportHead`]). The values are in the `.npy`, whose
//! bytes read back to the same bits; JSON holds only integers and text
//! that the merge needs exactly.
//!
//! The merge refuses, naming the folders: a folder without `shard.json`,
//! shards of different runs (other meshes, naming the first mesh that
//! differs, or other parameters), shards of different `N`, a shard given
//! twice, a missing shard, and a shard whose pairs are not exactly those
//! of its number.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use cqhb_apps::similarity::{PairResult, Shard, assemble};
use serde_json::{Value, json};

use crate::args::SimilarityArgs;
use crate::basis_cache::Input;
use crate::input_error;
use crate::similarity::{ReportHead, write_json, write_result};
use crate::staging::{Layout, Staging};

/// The tag of `shard.json`.
const FORMAT: &str = "cqhb similarity shard v1";

/// The files of a shard folder: `values.npy`, then `shard.json`.
const SHARD_LAYOUT: Layout = Layout {
    manifests: &["shard.json"],
    files: &["values.npy"],
};

/// The hashes that identify a run: what the pairs are computed from.
#[derive(Debug, Clone)]
pub struct RunKeys {
    /// BLAKE3 of each mesh file, in order.
    pub mesh_hashes: Vec<[u8; 32]>,
    /// Of the mesh files and landmark lists.
    pub meshes: [u8; 32],
    /// Of the program's version and every parameter.
    pub params: [u8; 32],
}

impl RunKeys {
    /// The keys of a run on `inputs` with `landmarks` (empty in the
    /// automatic mode) and the parameters written out in `params` (the
    /// `Debug` forms of everything that enters a pair's value, not the
    /// thread count).
    pub fn new(inputs: &[Input], landmarks: &[Vec<u32>], params: &str) -> Self {
        let mut h = blake3::Hasher::new();
        h.update(b"cqhb similarity meshes\0");
        h.update(&(inputs.len() as u64).to_le_bytes());
        for m in inputs {
            h.update(&m.hash);
        }
        h.update(&(landmarks.len() as u64).to_le_bytes());
        for l in landmarks {
            h.update(&(l.len() as u64).to_le_bytes());
            for v in l {
                h.update(&v.to_le_bytes());
            }
        }
        let meshes = *h.finalize().as_bytes();
        let mut h = blake3::Hasher::new();
        h.update(b"cqhb similarity parameters\0");
        h.update(env!("CARGO_PKG_VERSION").as_bytes());
        h.update(b"\0");
        h.update(params.as_bytes());
        Self {
            mesh_hashes: inputs.iter().map(|m| m.hash).collect(),
            meshes,
            params: *h.finalize().as_bytes(),
        }
    }

    /// The key of the journal of `shard` of this run.
    pub fn run(&self, shard: Shard) -> [u8; 32] {
        let mut h = blake3::Hasher::new();
        h.update(b"cqhb similarity run\0");
        h.update(&self.meshes);
        h.update(&self.params);
        h.update(&(shard.index() as u64).to_le_bytes());
        h.update(&(shard.count() as u64).to_le_bytes());
        *h.finalize().as_bytes()
    }
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

/// Writes the shard folder `out` of `shard` (pairs `pairs`, results
/// `results` in any order).
///
/// # Errors
/// When a file cannot be written, naming it.
pub fn write_shard(
    out: &Path,
    head: &ReportHead,
    keys: &RunKeys,
    shard: Shard,
    pairs: &[(usize, usize)],
    results: &[PairResult],
) -> Result<()> {
    let by_pair: BTreeMap<(usize, usize), &PairResult> =
        results.iter().map(|r| ((r.i, r.j), r)).collect();
    let mut values = Vec::with_capacity(pairs.len());
    let mut unconverged = Vec::new();
    let mut seconds = 0.0;
    for p in pairs {
        let r = by_pair
            .get(p)
            .with_context(|| format!("pair {p:?} of the shard was not computed"))?;
        values.push(r.dissimilarity);
        seconds += r.optimize_seconds;
        if !r.converged {
            unconverged.push([p.0, p.1]);
        }
    }
    let meshes: Vec<Value> = head
        .meshes
        .iter()
        .zip(&keys.mesh_hashes)
        .map(|(name, h)| json!({ "file": name, "blake3": hex(h) }))
        .collect();
    let manifest = json!({
        "format": FORMAT,
        "index": shard.index(),
        "count": shard.count(),
        "meshes": meshes,
        "meshes_key": hex(&keys.meshes),
        "params_key": hex(&keys.params),
        "report": head,
        "pairs": pairs.iter().map(|p| [p.0, p.1]).collect::<Vec<_>>(),
        "unconverged_pairs": unconverged,
        "optimize_s": seconds,
    });
    let staging = Staging::new(out, SHARD_LAYOUT)?;
    cqhb_mesh::io::write_atomic(
        &staging.path().join("values.npy"),
        &cqhb_io::npy::encode_vector(&values),
    )?;
    write_json(&staging.path().join("shard.json"), &manifest)?;
    staging.commit()
}

/// One shard folder, read and checked on its own.
#[derive(Debug)]
struct ShardDir {
    dir: PathBuf,
    index: usize,
    count: usize,
    mesh_hashes: Vec<String>,
    meshes_key: String,
    params_key: String,
    head: ReportHead,
    results: Vec<PairResult>,
}

fn read_shard(dir: &Path) -> Result<ShardDir> {
    let manifest_path = dir.join("shard.json");
    if !manifest_path.is_file() {
        return Err(input_error!(
            "--merge {}: no shard.json, not the folder of a finished `cqhb similarity --shard` run",
            dir.display()
        ));
    }
    let text =
        crate::read_text(&manifest_path).with_context(|| manifest_path.display().to_string())?;
    let bad = |why: &str| input_error!("{}: {why}", manifest_path.display());
    let m: Value = serde_json::from_str(&text).map_err(|e| bad(&format!("not JSON ({e})")))?;
    if m["format"] != FORMAT {
        return Err(bad(&format!(
            "not a shard of this version (format {})",
            m["format"]
        )));
    }
    let uint = |v: &Value, what: &str| -> Result<usize> {
        v.as_u64()
            .and_then(|x| usize::try_from(x).ok())
            .ok_or_else(|| bad(&format!("{what} is not a whole number")))
    };
    let text_of = |v: &Value, what: &str| -> Result<String> {
        v.as_str()
            .map(str::to_string)
            .ok_or_else(|| bad(&format!("{what} is not text")))
    };
    let index = uint(&m["index"], "index")?;
    let count = uint(&m["count"], "count")?;
    Shard::new(index, count).map_err(|e| bad(&e.to_string()))?;
    let meshes = m["meshes"]
        .as_array()
        .ok_or_else(|| bad("meshes is not a list"))?;
    let mesh_hashes = meshes
        .iter()
        .map(|x| text_of(&x["blake3"], "a mesh's blake3"))
        .collect::<Result<Vec<_>>>()?;
    let head: ReportHead =
        serde_json::from_value(m["report"].clone()).map_err(|e| bad(&format!("report: {e}")))?;
    let pair_of = |v: &Value| -> Result<(usize, usize)> {
        let a = v.as_array().filter(|a| a.len() == 2);
        let a = a.ok_or_else(|| bad("a pair is not [i, j]"))?;
        Ok((uint(&a[0], "a pair's i")?, uint(&a[1], "a pair's j")?))
    };
    let pairs = m["pairs"]
        .as_array()
        .ok_or_else(|| bad("pairs is not a list"))?
        .iter()
        .map(pair_of)
        .collect::<Result<Vec<_>>>()?;
    let unconverged = m["unconverged_pairs"]
        .as_array()
        .ok_or_else(|| bad("unconverged_pairs is not a list"))?
        .iter()
        .map(pair_of)
        .collect::<Result<Vec<_>>>()?;
    let seconds = m["optimize_s"].as_f64().unwrap_or(0.0);
    let values_path = dir.join("values.npy");
    let bytes = cqhb_mesh::io::read_regular_file(&values_path)?;
    let (shape, values) = cqhb_io::npy::decode(&bytes)
        .ok_or_else(|| input_error!("{}: not a float64 .npy vector", values_path.display()))?;
    if shape != [pairs.len()] {
        return Err(input_error!(
            "{}: shape {shape:?}, but shard.json lists {} pairs",
            values_path.display(),
            pairs.len()
        ));
    }
    if let Some(p) = values.iter().position(|v| !v.is_finite()) {
        return Err(input_error!(
            "{}: value {p} (pair {:?}) is not finite",
            values_path.display(),
            pairs[p]
        ));
    }
    let n = head.meshes.len();
    if mesh_hashes.len() != n {
        return Err(bad(
            "the report's meshes and the hashed meshes differ in number",
        ));
    }
    let expected = Shard::new(index, count)?.pairs(n);
    if pairs != expected {
        return Err(bad(&format!(
            "its pairs are not those of shard {index}/{count} of {n} meshes"
        )));
    }
    let share = seconds / pairs.len().max(1) as f64;
    let results = pairs
        .iter()
        .zip(&values)
        .map(|(&(i, j), &d)| PairResult {
            i,
            j,
            dissimilarity: d,
            converged: !unconverged.contains(&(i, j)),
            optimize_seconds: share,
        })
        .collect();
    Ok(ShardDir {
        dir: dir.to_path_buf(),
        index,
        count,
        mesh_hashes,
        meshes_key: text_of(&m["meshes_key"], "meshes_key")?,
        params_key: text_of(&m["params_key"], "params_key")?,
        head,
        results,
    })
}

/// `cqhb similarity --merge DIR… --out OUT`.
pub fn merge(args: &SimilarityArgs) -> Result<()> {
    for d in &args.merge {
        if !d.is_dir() {
            return Err(input_error!("--merge {}: not a folder", d.display()));
        }
    }
    let shards = args
        .merge
        .iter()
        .map(|d| read_shard(d))
        .collect::<Result<Vec<_>>>()?;
    let first = &shards[0];
    let name = |s: &ShardDir| s.dir.display().to_string();
    for s in &shards[1..] {
        if s.count != first.count {
            return Err(input_error!(
                "{} is shard {}/{} but {} is shard {}/{}: shards of one run share N",
                name(first),
                first.index,
                first.count,
                name(s),
                s.index,
                s.count
            ));
        }
        if s.meshes_key != first.meshes_key {
            let why = if s.mesh_hashes.len() != first.mesh_hashes.len() {
                format!(
                    "{} meshes against {}",
                    s.mesh_hashes.len(),
                    first.mesh_hashes.len()
                )
            } else if let Some(i) =
                (0..s.mesh_hashes.len()).find(|&i| s.mesh_hashes[i] != first.mesh_hashes[i])
            {
                format!(
                    "mesh {i} differs ({} against {})",
                    s.head.meshes[i], first.head.meshes[i]
                )
            } else {
                "other landmark lists".into()
            };
            return Err(input_error!(
                "{} and {} are shards of different collections: {why}",
                name(first),
                name(s)
            ));
        }
        if s.params_key != first.params_key {
            return Err(input_error!(
                "{} and {} are shards of runs with different parameters (or cqhb versions)",
                name(first),
                name(s)
            ));
        }
    }
    let count = first.count;
    let mut by_index: Vec<Option<&ShardDir>> = vec![None; count];
    for s in &shards {
        if let Some(other) = by_index[s.index] {
            return Err(input_error!(
                "shard {}/{count} given twice: {} and {}",
                s.index,
                name(other),
                name(s)
            ));
        }
        by_index[s.index] = Some(s);
    }
    let missing: Vec<String> = (0..count)
        .filter(|&i| by_index[i].is_none())
        .map(|i| format!("{i}/{count}"))
        .collect();
    if !missing.is_empty() {
        return Err(input_error!(
            "shard{} {} missing: a merge needs all {count} shards of the run",
            if missing.len() > 1 { "s" } else { "" },
            missing.join(", ")
        ));
    }
    // Each shard holds exactly its pairs (checked on reading) and every
    // number 0..N is there once: every pair is covered exactly once.
    let results: Vec<PairResult> = shards.iter().flat_map(|s| s.results.clone()).collect();
    let n = first.head.meshes.len();
    let (d, info) = assemble(n, &results);
    let accuracy = write_result(&args.out, &first.head, &d, &info)?;
    outln!(
        "{n} shapes, {} pairs from {count} shards, {} correspondences each: nearest-neighbour class accuracy {:.3}; {}",
        results.len(),
        first.head.points,
        accuracy,
        args.out.display()
    );
    Ok(())
}
