//! `cqhb edit`: simultaneous spectral editing (eq. 21).

use anyhow::{Context, Result};
use cqhb_apps::editing::{EditParams, displaced, spectral_edit};
use cqhb_mesh::{TriMesh, WriteOptions, write_path};
use serde_json::json;

use crate::args::EditArgs;
use crate::cmd_couple::coupled_pair;
use crate::input_error;
use crate::staging::{Layout, Staging};

/// Lines `vertex dx dy dz` (blank lines and `#` comments skipped), vertices
/// below `n` after removing the index base.
fn read_anchors(
    path: &std::path::Path,
    one_based: bool,
    n: usize,
) -> Result<(Vec<usize>, Vec<[f64; 3]>)> {
    let name = path.display();
    let text = crate::read_text(path)
        .with_context(|| format!("{name}: cannot read the anchors"))
        .map_err(|e| input_error!("{}", crate::chain_text(&e)))?;
    let (mut vertices, mut disp) = (Vec::new(), Vec::new());
    // (vertex, line) of every anchor so far, for the duplicate check.
    let mut lines: Vec<(usize, usize)> = Vec::new();
    for (l, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let t: Vec<&str> = line.split_whitespace().collect();
        let bad = || input_error!("{name}:{}: expected `vertex dx dy dz`, got {line:?}", l + 1);
        if t.len() != 4 {
            return Err(bad());
        }
        let v: i64 = t[0].parse().map_err(|_| bad())?;
        let v = v - i64::from(one_based);
        if v < 0 || v as u64 >= n as u64 {
            return Err(input_error!(
                "{name}:{}: vertex {} is past the end of the mesh ({n} vertices)",
                l + 1,
                t[0]
            ));
        }
        let mut d = [0.0f64; 3];
        for c in 0..3 {
            d[c] = t[c + 1].parse().map_err(|_| bad())?;
            if !d[c].is_finite() {
                return Err(bad());
            }
        }
        if let Some(first) = lines.iter().position(|&(u, _)| u == v as usize) {
            return Err(input_error!(
                "{name}:{}: vertex {} is anchored twice (first on line {}): one displacement per vertex",
                l + 1,
                t[0],
                lines[first].1
            ));
        }
        lines.push((v as usize, l + 1));
        vertices.push(v as usize);
        disp.push(d);
    }
    if vertices.is_empty() {
        return Err(input_error!("{name}: no anchors"));
    }
    Ok((vertices, disp))
}

pub fn run(args: EditArgs) -> Result<()> {
    // The anchors are checked before any eigensolve (they need only the
    // first mesh's vertex count; reading it twice costs milliseconds).
    let n_0 = cqhb_mesh::read_path(&args.mesh_0, None)?.n_vertices();
    let (anchors, disp) = read_anchors(&args.anchors, args.anchors_one_based, n_0)?;
    let p = coupled_pair(
        [&args.mesh_0, &args.mesh_1],
        &args.corr,
        args.corr_one_based,
        args.sample,
        &args.options,
    )?;
    let params = EditParams {
        bending: args.bending,
        stretching: args.stretching,
    };
    let alpha = spectral_edit(
        p.coupled.bases[0].as_ref(),
        p.coupled.coefficients[0].as_ref(),
        p.bases[0].values(),
        &anchors,
        &disp,
        &params,
    )?;
    let staging = Staging::new(&args.out, LAYOUT)?;
    for i in 0..2 {
        let mesh = &p.meshes[i].1;
        let moved = displaced(
            mesh.positions(),
            p.coupled.bases[i].as_ref(),
            alpha.as_ref(),
        );
        let out = TriMesh::new(moved, mesh.triangles().to_vec())?;
        write_path(
            &out,
            staging.path().join(format!("edited_{i}.off")),
            None,
            &WriteOptions::default(),
        )?;
    }
    let report = json!({
        "anchors": anchors.len(),
        "k": p.options.params.k(),
        "bending": args.bending,
        "stretching": args.stretching,
        "alpha": (0..alpha.nrows()).map(|i| [alpha[(i, 0)], alpha[(i, 1)], alpha[(i, 2)]]).collect::<Vec<_>>(),
        "off_diag_ratio": p.coupled.info.off_diagonal_ratio,
        "optimizations": crate::cmd_couple::optimizations_json(&p.coupled),
    });
    let mut bytes = serde_json::to_vec_pretty(&report)?;
    bytes.push(b'\n');
    cqhb_mesh::io::write_atomic(&staging.path().join("edit.json"), &bytes)?;
    staging.commit()?;
    outln!(
        "{} anchors edited on {} and transferred to {}: {}",
        anchors.len(),
        p.meshes[0].0,
        p.meshes[1].0,
        args.out.display()
    );
    Ok(())
}

/// `edited_0.off`, `edited_1.off`, then `edit.json`.
const LAYOUT: Layout = Layout {
    manifests: &["edit.json"],
    files: &["edited_#.off"],
};
