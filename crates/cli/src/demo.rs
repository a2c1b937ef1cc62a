//! `cqhb demo`: the main job on the built-in example pair
//! ([`cqhb_apps::demo`]): an ellipsoid and a bumpy sphere with shuffled
//! vertices, coupled from a few farthest-point correspondences.
//!
//! Writes into `--out` (default `./cqhb-demo`): the two shapes
//! (`shape_I.off`), the correspondences given (`corr.txt`, 0-based
//! `i j`), the ground truth (`p2p_10.txt`: line i holds the vertex of
//! shape 0 matched to vertex i of shape 1; `truth.txt`: the same as `i j`
//! pairs, for `cqhb match --truth` and `cqhb eval --truth`), the outputs of `cqhb couple`
//! (`coupled_I.npy`, `coeffs_I.npy`, `evals_I.npy`, `couple.json`), the
//! first coupled basis functions as coloured meshes for any glTF viewer
//! (`coupled_I_fJ.glb`, diverging colormap, red positive, blue negative),
//! the pictures `demo.png` (coupled functions 1–4 on both shapes) and
//! `fmap.png` (the true functional map in the eigenbases and in the coupled
//! bases), and `demo.json` with the functional-map diagonality.

use std::time::Instant;

use anyhow::Result;
use cqhb_apps::demo::demo_pair;
use cqhb_apps::fmap::{fmap_from_p2p, off_diagonal_ratio};
use cqhb_apps::pipeline::{Correspondence, Link};
use cqhb_mesh::colormap::{Colormap, map_scalars};
use cqhb_mesh::corr::IndexBase;
use cqhb_mesh::{TriMesh, WriteOptions, write_path};
use faer::MatRef;
use serde_json::json;

use crate::args::DemoArgs;
use crate::cmd_couple::{
    couple_report, named, not_converged, parameters_json, pipeline_error, run_pipeline,
    validate_options, write_outputs,
};
use crate::staging::{Layout, Staging};

/// How many coupled basis functions are written as coloured meshes.
const PICTURED_FUNCTIONS: usize = 4;

/// Every file of the demo folder, for shape `#` and function `#`: the
/// outputs of `cqhb couple` among them, `couple.json` then `demo.json` last.
const LAYOUT: Layout = Layout {
    manifests: &["couple.json", "demo.json"],
    files: &[
        "shape_#.off",
        "corr.txt",
        "p2p_10.txt",
        "truth.txt",
        "coupled_#.npy",
        "coeffs_#.npy",
        "evals_#.npy",
        "coupled_#_f#.glb",
        "demo.png",
        "fmap.png",
    ],
};

pub fn run(args: DemoArgs) -> Result<()> {
    let t0 = Instant::now();
    let pair = demo_pair(args.level)?;
    let names = vec![
        "shape_0 (ellipsoid 1 × 0.8 × 0.6)".to_string(),
        "shape_1 (bumpy sphere, shuffled vertices)".to_string(),
    ];
    let refs: Vec<(String, &TriMesh)> = names.iter().cloned().zip(pair.meshes.iter()).collect();
    let opts = validate_options(&args.options, &refs)?;
    if args.points == 0 {
        return Err(crate::input_error!("--points must be at least 1"));
    }
    let corr = Correspondence {
        source: 0,
        target: 1,
        pairs: pair.correspondences(args.points),
    };
    opts.params
        .validate(&named(&refs))
        .map_err(|e| pipeline_error(e, &names))?;
    let corr_pairs = corr.pairs.clone();
    let out = run_pipeline(&refs, &[Link::Points(corr)], &opts)?;
    let (bases, coupled) = (&out.bases, &out.coupled);
    let eigensolve = coupled.info.timings.eigensolve;

    // The functional map of the known correspondence, fmap_01 = Φ₁ᵀ D₁ Π₁₀ Φ₀,
    // in the first k eigenfunctions and in the k coupled functions.
    let k = opts.params.k();
    let fmap = |phi0: MatRef<'_, f64>, phi1: MatRef<'_, f64>| {
        fmap_from_p2p(phi0, phi1, &bases[1].laplacian.mass, &pair.p2p_10)
    };
    let c_eig = fmap(
        bases[0].vectors().subcols(0, k),
        bases[1].vectors().subcols(0, k),
    )?;
    let c_coupled = fmap(coupled.bases[0].as_ref(), coupled.bases[1].as_ref())?;
    let (r_eig, r_coupled) = (
        off_diagonal_ratio(c_eig.as_ref()),
        off_diagonal_ratio(c_coupled.as_ref()),
    );

    // Staged once the computation is done: an interrupt before leaves nothing.
    let staging = Staging::new(&args.out, LAYOUT)?;
    let dir = staging.path();
    for (i, mesh) in pair.meshes.iter().enumerate() {
        write_path(
            mesh,
            dir.join(format!("shape_{i}.off")),
            None,
            &WriteOptions::default(),
        )?;
    }
    cqhb_mesh::corr::write_pairs(dir.join("corr.txt"), &corr_pairs, IndexBase::Zero)?;
    let gt: Vec<u32> = pair.p2p_10.iter().map(|&v| v as u32).collect();
    cqhb_mesh::corr::write_index_list(dir.join("p2p_10.txt"), &gt, IndexBase::Zero)?;
    let truth: Vec<[u32; 2]> = gt
        .iter()
        .enumerate()
        .map(|(v1, &v0)| [v0, v1 as u32])
        .collect();
    cqhb_mesh::corr::write_pairs(dir.join("truth.txt"), &truth, IndexBase::Zero)?;
    for (i, (mesh, phi)) in pair.meshes.iter().zip(&coupled.bases).enumerate() {
        for j in 1..=PICTURED_FUNCTIONS.min(k.saturating_sub(1)) {
            let values: Vec<f64> = (0..phi.nrows()).map(|v| phi[(v, j)]).collect();
            let options = WriteOptions {
                vertex_colors: Some(map_scalars(&values, Colormap::Coolwarm, None)),
                ..WriteOptions::default()
            };
            write_path(
                mesh,
                dir.join(format!("coupled_{i}_f{j}.glb")),
                None,
                &options,
            )?;
        }
    }

    write_pictures(dir, &pair.meshes, &coupled.bases, [&c_eig, &c_coupled])?;

    let files = [json!({ "file": "corr.txt" })];
    let report = couple_report(
        parameters_json(&opts),
        &names,
        &[&pair.meshes[0], &pair.meshes[1]],
        &out,
        &files,
        t0,
    );
    write_outputs(dir, &out, report)?;
    let demo = json!({
        "level": args.level,
        "vertices": [pair.meshes[0].n_vertices(), pair.meshes[1].n_vertices()],
        "points": args.points,
        "k": k,
        "fmap_01_off_diag_ratio": {
            "eigenbases": r_eig,
            "coupled": r_coupled,
        },
        "converged": coupled.info.converged,
        "optimizations": crate::cmd_couple::optimizations_json(coupled),
        "seconds": t0.elapsed().as_secs_f64(),
    });
    let mut bytes = serde_json::to_vec_pretty(&demo)?;
    bytes.push(b'\n');
    cqhb_mesh::io::write_atomic(&dir.join("demo.json"), &bytes)?;
    staging.commit()?;
    let dir = &args.out;

    outln!(
        "cqhb demo: an ellipsoid and a bumpy sphere ({} vertices each), {} correspondences, k = {k}, k' = {}",
        pair.meshes[0].n_vertices(),
        args.points,
        opts.params.k_prime()
    );
    outln!(
        "  off/diag ratio of Φ̂ᵀWΦ̂ (0 = eigenbasis):  shape 0 {:.4}, shape 1 {:.4}",
        coupled.info.off_diagonal_ratio[0],
        coupled.info.off_diagonal_ratio[1]
    );
    outln!(
        "  functional map of the true correspondence, off/diag ratio: eigenbases {r_eig:.3}, coupled bases {r_coupled:.3} ({:.1}× more diagonal)",
        r_eig / r_coupled
    );
    outln!(
        "  coupling residual {:.3} → {:.3}; eigensolves {eigensolve:.2} s, optimization {:.2} s ({} iterations)",
        coupled.info.initial_coupling_residual[0],
        coupled.info.coupling_residual[0],
        coupled.info.timings.optimize,
        coupled.info.optimizer.first().map_or(0, |o| o.iterations)
    );
    outln!("  outputs in {}", dir.display());
    if !coupled.info.converged {
        let budget = opts.params.coupling.couple.optimizer.max_iterations;
        return Err(not_converged(dir, coupled, budget));
    }
    Ok(())
}

/// `demo.png`: coupled functions 1–4 on both shapes (rows: shape 0, shape 1),
/// the same colour for the same coefficient on both; `fmap.png`: the
/// functional map of the true correspondence in the eigenbases and in the
/// coupled bases.
fn write_pictures(
    dir: &std::path::Path,
    meshes: &[TriMesh; 2],
    bases: &[faer::Mat<f64>],
    fmaps: [&faer::Mat<f64>; 2],
) -> Result<()> {
    use cqhb_render::layout::{Grid, Panel};
    use cqhb_render::{Camera, HeatmapParams, MeshParams, render_heatmap, render_mesh};
    let (w, h) = (240, 200);
    let params = MeshParams {
        width: w,
        height: h,
        ..MeshParams::default()
    };
    let functions = PICTURED_FUNCTIONS.min(bases[0].ncols().saturating_sub(1));
    let mut panels = Vec::new();
    for (i, (mesh, phi)) in meshes.iter().zip(bases).enumerate() {
        for j in 1..=functions {
            let values: Vec<f64> = (0..phi.nrows()).map(|v| phi[(v, j)]).collect();
            let image = render_mesh(mesh, Some(&values), &Camera::front(), &params)?;
            panels.push(Panel::new(image, format!("shape {i}, fn {j}")));
        }
    }
    Grid::new(functions.max(1), w, h)
        .compose(&panels)?
        .save_png(dir.join("demo.png"))?;
    let mut maps = Vec::new();
    for (c, title) in fmaps
        .iter()
        .zip(["fmap_01, eigenbases", "fmap_01, coupled bases"])
    {
        let values: Vec<f64> = (0..c.nrows())
            .flat_map(|r| (0..c.ncols()).map(move |q| c[(r, q)]))
            .collect();
        let hp = HeatmapParams {
            width: 360,
            height: 320,
            ..HeatmapParams::default()
        };
        maps.push(Panel::new(
            render_heatmap(&values, c.nrows(), c.ncols(), &hp)?,
            title,
        ));
    }
    Grid::new(2, 360, 320)
        .compose(&maps)?
        .save_png(dir.join("fmap.png"))?;
    Ok(())
}
