//! Shared argument parsing of the examples: the mesh and the ordering.
#![allow(dead_code)]

use cqhb_lanczos::Ordering;
#[cfg(feature = "nested-dissection")]
use cqhb_lanczos::{NestedDissectionParams, SeparatorMethod};
use cqhb_laplacian::{Laplacian, Mass, Params as LapParams, assemble};

/// `LEVEL` (an icosphere) or a mesh path; the Laplacian and its masses.
pub fn laplacian(arg: &str) -> Result<(Laplacian, Vec<f64>), String> {
    let mesh = match arg.parse::<u32>() {
        Ok(level) => cqhb_mesh::synthetic::icosphere(level).map_err(|e| e.to_string())?,
        Err(_) => cqhb_mesh::io::read_path(arg, None).map_err(|e| e.to_string())?,
    };
    let (lap, _) = assemble(&mesh, &LapParams::default()).map_err(|e| e.to_string())?;
    let Mass::Diagonal(d) = &lap.mass else {
        return Err("expected a diagonal mass".into());
    };
    let d = d.clone();
    Ok((lap, d))
}

/// `amd` or `natural`; with the `nested-dissection` feature also `nd`
/// (default nested dissection), `ls` (George–Liu level structure), or
/// `nd:KEY=V,...` with keys `leaf`, `imb`, `seps`, `coarsen`, `tries`,
/// `seed`, `ls` (=1 for the level structure).
#[cfg(not(feature = "nested-dissection"))]
pub fn ordering(arg: &str) -> Result<Ordering, String> {
    match arg {
        "amd" => Ok(Ordering::Amd),
        "natural" => Ok(Ordering::Natural),
        _ => Err(format!(
            "unknown ordering {arg} (nested dissection needs --features nested-dissection)"
        )),
    }
}

/// `amd`, `natural`, `nd` (default nested dissection), `ls` (George–Liu
/// level structure), or `nd:KEY=V,...` with keys `leaf`, `imb`, `seps`,
/// `coarsen`, `tries`, `seed`, `ls` (=1 for the level structure).
#[cfg(feature = "nested-dissection")]
pub fn ordering(arg: &str) -> Result<Ordering, String> {
    match arg {
        "amd" => return Ok(Ordering::Amd),
        "natural" => return Ok(Ordering::Natural),
        "nd" => return Ok(Ordering::NestedDissection),
        _ => {}
    }
    let mut p = NestedDissectionParams::default();
    let rest = if arg == "ls" {
        p.method = SeparatorMethod::LevelStructure;
        ""
    } else {
        arg.strip_prefix("nd:")
            .ok_or_else(|| format!("unknown ordering {arg}"))?
    };
    for kv in rest.split(',').filter(|s| !s.is_empty()) {
        let (k, v) = kv.split_once('=').ok_or_else(|| format!("bad {kv}"))?;
        let v: usize = v.parse().map_err(|_| format!("bad {kv}"))?;
        match k {
            "leaf" => p.leaf_size = v,
            "imb" => p.imbalance_percent = v,
            "seps" => p.separators = v,
            "coarsen" => p.coarsen_to = v,
            "tries" => p.initial_tries = v,
            "seed" => p.seed = v as u64,
            "ls" if v == 1 => p.method = SeparatorMethod::LevelStructure,
            _ => return Err(format!("unknown key {k}")),
        }
    }
    Ok(Ordering::NestedDissectionWith(p))
}
