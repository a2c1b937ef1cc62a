//! The benchmark's pairs: every man → gorilla pair of `tosca-noniso` and
//! every within-class pair (first pose → each other pose) of `tosca-iso`,
//! with their ground truth and the landmark rows given to the matchers.

use std::path::Path;

use anyhow::{Context, Result, bail};
use cqhb_mesh::corr::{IndexBase, pairs_from_lists, read_index_list};

/// Which pairs to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PairSet {
    NonIsometric,
    Isometric,
    All,
}

impl PairSet {
    pub fn parse(s: &str) -> Result<Self> {
        Ok(match s {
            "noniso" => Self::NonIsometric,
            "iso" => Self::Isometric,
            "all" => Self::All,
            other => bail!("--pairs {other:?}: one of noniso, iso, all"),
        })
    }
}

/// One pair: MESH_1 (`name_1`, where errors are measured and `p2p_21`
/// lands) and MESH_2 (`name_2`), both in `folder` of the data.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Pair {
    /// `tosca-noniso` or `tosca-iso`.
    pub folder: &'static str,
    pub name_1: String,
    pub name_2: String,
}

impl Pair {
    pub fn label(&self) -> String {
        format!("{} → {}", self.name_1, self.name_2)
    }

    pub fn isometric(&self) -> bool {
        self.folder == "tosca-iso"
    }
}

/// The shape names of `folder`, from its `.off` files, sorted by class and
/// then by the pose number (`david0, david1, david6, david10`).
fn shape_names(data: &Path, folder: &str) -> Result<Vec<String>> {
    let dir = data.join(folder);
    let mut names = Vec::new();
    for entry in std::fs::read_dir(&dir).with_context(|| dir.display().to_string())? {
        let path = entry?.path();
        if path.extension().is_some_and(|e| e == "off")
            && let Some(stem) = path.file_stem()
        {
            names.push(stem.to_string_lossy().into_owned());
        }
    }
    names.sort_by_key(|n| class_and_pose(n));
    Ok(names)
}

/// `("david", 10)` for `david10`; `("8_man_", 3)` for `8_man_03`.
fn class_and_pose(name: &str) -> (String, u64) {
    let digits = name.len() - name.trim_end_matches(|c: char| c.is_ascii_digit()).len();
    let (class, pose) = name.split_at(name.len() - digits);
    (class.to_string(), pose.parse().unwrap_or(0))
}

/// The pairs of `set` present in `data`.
pub fn pairs(data: &Path, set: PairSet) -> Result<Vec<Pair>> {
    let mut out = Vec::new();
    if matches!(set, PairSet::NonIsometric | PairSet::All) {
        let names = shape_names(data, "tosca-noniso")?;
        let men: Vec<&String> = names.iter().filter(|n| n.contains("_man_")).collect();
        let gorillas: Vec<&String> = names.iter().filter(|n| n.contains("_gorilla_")).collect();
        for m in &men {
            for g in &gorillas {
                out.push(Pair {
                    folder: "tosca-noniso",
                    name_1: (*m).clone(),
                    name_2: (*g).clone(),
                });
            }
        }
    }
    if matches!(set, PairSet::Isometric | PairSet::All) {
        let names = shape_names(data, "tosca-iso")?;
        let mut i = 0;
        while i < names.len() {
            let class = class_and_pose(&names[i]).0;
            let first = names[i].clone();
            i += 1;
            while i < names.len() && class_and_pose(&names[i]).0 == class {
                out.push(Pair {
                    folder: "tosca-iso",
                    name_1: first.clone(),
                    name_2: names[i].clone(),
                });
                i += 1;
            }
        }
    }
    if out.is_empty() {
        bail!("no pairs found under {}", data.display());
    }
    Ok(out)
}

/// The ground truth of a pair, `[vertex of 1, vertex of 2]` per row of the
/// `.vts` files (1-based on disk, 0-based here).
pub fn truth(data: &Path, pair: &Pair, n_1: usize, n_2: usize) -> Result<Vec<[u32; 2]>> {
    let read = |name: &str, n: usize| {
        let path = data.join(format!("{}/corres/{name}.vts", pair.folder));
        read_index_list(&path, IndexBase::One, Some(n)).with_context(|| path.display().to_string())
    };
    Ok(pairs_from_lists(
        &read(&pair.name_1, n_1)?,
        &read(&pair.name_2, n_2)?,
    )?)
}

/// The `l` landmark rows $r = i\lfloor N/l\rfloor$, $i < l$, of `truth`.
pub fn landmarks(truth: &[[u32; 2]], l: usize) -> Vec<[u32; 2]> {
    let step = (truth.len() / l.max(1)).max(1);
    (0..l.min(truth.len())).map(|i| truth[i * step]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poses_sort_numerically() {
        let mut v = vec!["david10", "david1", "david0", "david6", "cat0"];
        v.sort_by_key(|n| class_and_pose(n));
        assert_eq!(v, ["cat0", "david0", "david1", "david6", "david10"]);
    }

    #[test]
    fn landmark_rows() {
        let t: Vec<[u32; 2]> = (0..900).map(|i| [i, i + 1]).collect();
        let l = landmarks(&t, 10);
        assert_eq!(l.len(), 10);
        assert_eq!(l[1], [90, 91]);
        assert_eq!(l[9], [810, 811]);
    }
}
