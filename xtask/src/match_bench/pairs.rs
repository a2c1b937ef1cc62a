//! The benchmark's pairs: every man → gorilla pair of `tosca-noniso`, every
//! within-class pair (first pose → each other pose) of `tosca-iso`, and the
//! held-out set, every gorilla → man pair of `tosca-noniso` (the
//! non-isometric pairs reversed), with their ground truth and the landmark
//! rows given to the matchers.

use std::path::Path;

use anyhow::{Context, Result, bail};
use cqhb_mesh::corr::{IndexBase, pairs_from_lists, read_index_list};

/// The set a pair belongs to; each gets its own table and curves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Set {
    /// `tosca-noniso`, man → gorilla: MESH_1 is the man.
    NonIsometric,
    /// `tosca-iso`, first pose → each other pose of a class.
    Isometric,
    /// `tosca-noniso`, gorilla → man: MESH_1 is the gorilla. The defaults
    /// were chosen on the other sets; this one checks they carry over.
    HeldOut,
}

impl Set {
    /// In the order the sets run and are reported.
    pub const ALL: [Set; 3] = [Set::NonIsometric, Set::Isometric, Set::HeldOut];

    /// The set's key in `match-bench.json` (its serde name).
    pub fn key(self) -> &'static str {
        match self {
            Set::NonIsometric => "non_isometric",
            Set::Isometric => "isometric",
            Set::HeldOut => "held_out",
        }
    }
}

/// Which pairs to run (`--pairs`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PairSet {
    NonIsometric,
    Isometric,
    HeldOut,
    All,
}

impl PairSet {
    pub fn parse(s: &str) -> Result<Self> {
        Ok(match s {
            "noniso" => Self::NonIsometric,
            "iso" => Self::Isometric,
            "held-out" => Self::HeldOut,
            "all" => Self::All,
            other => bail!("--pairs {other:?}: one of noniso, iso, held-out, all"),
        })
    }

    /// Whether the selection runs the pairs of `set`.
    pub fn includes(self, set: Set) -> bool {
        match self {
            Self::All => true,
            Self::NonIsometric => set == Set::NonIsometric,
            Self::Isometric => set == Set::Isometric,
            Self::HeldOut => set == Set::HeldOut,
        }
    }
}

/// One pair: MESH_1 (`name_1`, where errors are measured and `p2p_21`
/// lands) and MESH_2 (`name_2`), both in `folder` of the data.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Pair {
    pub set: Set,
    /// `tosca-noniso` or `tosca-iso`.
    pub folder: &'static str,
    pub name_1: String,
    pub name_2: String,
}

impl Pair {
    pub fn label(&self) -> String {
        format!("{} → {}", self.name_1, self.name_2)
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
    let noniso = if set.includes(Set::NonIsometric) || set.includes(Set::HeldOut) {
        shape_names(data, "tosca-noniso")?
    } else {
        Vec::new()
    };
    let men: Vec<&String> = noniso.iter().filter(|n| n.contains("_man_")).collect();
    let gorillas: Vec<&String> = noniso.iter().filter(|n| n.contains("_gorilla_")).collect();
    if set.includes(Set::NonIsometric) {
        for m in &men {
            for g in &gorillas {
                out.push(Pair {
                    set: Set::NonIsometric,
                    folder: "tosca-noniso",
                    name_1: (*m).clone(),
                    name_2: (*g).clone(),
                });
            }
        }
    }
    if set.includes(Set::Isometric) {
        let names = shape_names(data, "tosca-iso")?;
        let mut i = 0;
        while i < names.len() {
            let class = class_and_pose(&names[i]).0;
            let first = names[i].clone();
            i += 1;
            while i < names.len() && class_and_pose(&names[i]).0 == class {
                out.push(Pair {
                    set: Set::Isometric,
                    folder: "tosca-iso",
                    name_1: first.clone(),
                    name_2: names[i].clone(),
                });
                i += 1;
            }
        }
    }
    // gorilla-major, so each gorilla's distances are computed once
    if set.includes(Set::HeldOut) {
        for g in &gorillas {
            for m in &men {
                out.push(Pair {
                    set: Set::HeldOut,
                    folder: "tosca-noniso",
                    name_1: (*g).clone(),
                    name_2: (*m).clone(),
                });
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

    #[test]
    fn pair_set_names() {
        assert_eq!(PairSet::parse("held-out").ok(), Some(PairSet::HeldOut));
        assert!(PairSet::parse("heldout").is_err());
        assert!(PairSet::All.includes(Set::HeldOut));
        assert!(!PairSet::NonIsometric.includes(Set::HeldOut));
        assert!(!PairSet::HeldOut.includes(Set::NonIsometric));
        for set in Set::ALL {
            assert_eq!(
                serde_json::to_value(set).ok(),
                Some(serde_json::Value::from(set.key()))
            );
        }
    }

    /// The held-out set is the 35 non-isometric pairs with MESH_1 and
    /// MESH_2 swapped: gorilla → man, gorilla-major.
    #[test]
    fn held_out_reverses_the_non_isometric_pairs() {
        let data = cqhb_testdata::data_or_skip!();
        if cqhb_testdata::data_file(&data, "tosca-noniso/8_gorilla_01.off").is_none() {
            return;
        }
        let noniso = pairs(&data, PairSet::NonIsometric).expect("non-isometric pairs");
        let held_out = pairs(&data, PairSet::HeldOut).expect("held-out pairs");
        assert_eq!(noniso.len(), 35);
        assert_eq!(held_out.len(), 35);
        assert!(held_out.iter().all(|p| p.set == Set::HeldOut));
        assert!(held_out.iter().all(|p| p.folder == "tosca-noniso"));
        assert!(held_out.iter().all(|p| p.name_1.starts_with("8_gorilla_")));
        assert!(held_out.iter().all(|p| p.name_2.starts_with("8_man_")));
        assert_eq!(held_out[0].label(), "8_gorilla_01 → 8_man_01");
        assert_eq!(held_out[1].label(), "8_gorilla_01 → 8_man_02");
        assert_eq!(held_out[34].label(), "8_gorilla_05 → 8_man_07");
        // the same pairs as the non-isometric set, each once, reversed
        let mut reversed: Vec<(String, String)> = noniso
            .iter()
            .map(|p| (p.name_2.clone(), p.name_1.clone()))
            .collect();
        let mut got: Vec<(String, String)> = held_out
            .iter()
            .map(|p| (p.name_1.clone(), p.name_2.clone()))
            .collect();
        reversed.sort();
        got.sort();
        got.dedup();
        assert_eq!(got, reversed);
        // `all` runs the three sets, the non-isometric and isometric pairs
        // as before
        let all = pairs(&data, PairSet::All).expect("all pairs");
        let iso = pairs(&data, PairSet::Isometric).expect("isometric pairs");
        assert_eq!(all.len(), 35 + iso.len() + 35);
        assert_eq!(&all[..35], &noniso[..]);
        assert_eq!(&all[35..35 + iso.len()], &iso[..]);
        assert_eq!(&all[35 + iso.len()..], &held_out[..]);
        // the truth rows read in the reversed direction: [gorilla, man]
        let t = truth(&data, &held_out[0], 5_000, 5_000).expect("held-out truth");
        let f = truth(&data, &noniso[0], 5_000, 5_000).expect("non-isometric truth");
        assert_eq!(t.len(), 900);
        assert!(t.iter().zip(&f).all(|(a, b)| *a == [b[1], b[0]]));
    }
}
