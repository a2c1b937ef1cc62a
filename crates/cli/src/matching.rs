//! `cqhb match`: point-to-point correspondence MESH_2 → MESH_1 from a few
//! corresponding points ([`cqhb_apps::matching`]).
//!
//! Writes `p2p_21.txt` (line i: the 0-based vertex of MESH_1 matched to
//! vertex i of MESH_2), the same as `p2p_21.npy` (int64), `fmap_12.npy` (the final functional map, float64)
//! and `match.json` (parameters, timings, the map's off/diag ratio, and the
//! evaluation when `--truth` is given). With `--auto` no correspondences
//! are given, and `--sample L` writes L of the map's (`corr.txt`).

use std::time::Instant;

use anyhow::Result;
use cqhb_apps::fmap::off_diagonal_ratio;
use cqhb_apps::matching::{MatchMethod, MatchParams, Refine, match_meshes};
use cqhb_apps::pipeline::subsample;
use cqhb_mesh::TriMesh;
use cqhb_mesh::corr::IndexBase;
use serde_json::json;

use crate::args::{MatchArgs, MethodArg, RefineArg};
use crate::cmd_couple::{
    compute_bases, index_base, read_correspondences_spec, read_named, read_pairs_spec,
    validate_options,
};
use crate::input_error;
use crate::staging::{Layout, Staging};

/// `--refine zoomout`'s final map size when `--zoomout-k` is not given.
const ZOOMOUT_K: usize = 60;

pub fn run(args: MatchArgs) -> Result<()> {
    let t0 = Instant::now();
    let m1 = read_named(&args.mesh_1, args.format)?;
    let m2 = read_named(&args.mesh_2, args.format)?;
    let refs: Vec<(String, &TriMesh)> = vec![(m1.0.clone(), &m1.1), (m2.0.clone(), &m2.1)];
    let mut opts = validate_options(&args.options, &refs)?;
    let refine = match args.refine {
        RefineArg::None => Refine::None,
        RefineArg::Icp => Refine::Icp,
        RefineArg::Zoomout => Refine::ZoomOut,
    };
    let anchored = args.auto || matches!(args.method, MethodArg::Anchored);
    if args.auto && !matches!(args.method, MethodArg::Anchored) {
        return Err(input_error!(
            "--auto with --method {:?}: the automatic matcher is its own method",
            args.method
        ));
    }
    if anchored && !matches!(refine, Refine::None) {
        return Err(input_error!(
            "--refine {:?}: the anchored and automatic methods refine by themselves (use --method laplacian or coupled to refine)",
            args.refine
        ));
    }
    if args.auto && args.sample == Some(0) {
        return Err(input_error!("--sample 0: no correspondences to write"));
    }
    let zoomout_k = args.zoomout_k.unwrap_or(if anchored {
        cqhb_apps::matching::AnchoredMatchParams::default()
            .zoomout
            .k_final
    } else {
        ZOOMOUT_K
    });
    if matches!(refine, Refine::ZoomOut) || anchored {
        if zoomout_k < opts.params.k() {
            return Err(input_error!(
                "--zoomout-k {} is below --k {}",
                zoomout_k,
                opts.params.k()
            ));
        }
        opts.params.basis.eigs.k = opts.params.k_prime().max(zoomout_k);
        for (name, m) in &refs {
            if m.n_vertices() < opts.params.k_prime() {
                return Err(input_error!(
                    "{name}: has {} vertices, fewer than the {} eigenpairs needed",
                    m.n_vertices(),
                    opts.params.k_prime()
                ));
            }
        }
    }
    let pairs = match &args.corr {
        Some(spec) => {
            let mut pairs =
                read_correspondences_spec(spec, index_base(args.corr_one_based), [&m1, &m2])?;
            if let Some(l) = args.sample {
                pairs = subsample(&pairs, &m1.1, l);
            }
            if pairs.is_empty() {
                return Err(input_error!("--corr {spec:?}: no correspondences"));
            }
            pairs
        }
        None => Vec::new(),
    };
    let truth = match &args.truth {
        Some(spec) => Some(read_pairs_spec(
            spec,
            index_base(args.truth_one_based),
            [&m1, &m2],
        )?),
        None => None,
    };
    let t_eigs = Instant::now();
    let bases = compute_bases(&refs, &opts.params.basis, opts.quiet)?;
    let geometry = [(&m1, &bases[0]), (&m2, &bases[1])]
        .map(|(m, b)| crate::geometry::report_and_warn(&m.0, &m.1, &b.laplacian_info));
    let eigensolve = t_eigs.elapsed().as_secs_f64();
    let params = MatchParams {
        method: match args.method {
            MethodArg::Coupled => MatchMethod::Coupled,
            MethodArg::Laplacian => MatchMethod::Laplacian,
            MethodArg::CoupledFull => MatchMethod::CoupledFull,
            MethodArg::Anchored if args.auto => MatchMethod::Auto,
            MethodArg::Anchored => MatchMethod::Anchored,
        },
        refine,
        k: opts.params.k(),
        couple: opts.params.coupling.couple,
        zoomout: cqhb_apps::fmap::ZoomOutParams {
            k_final: zoomout_k,
            ..Default::default()
        },
        fmap: cqhb_apps::fmap::FmapParams {
            laplacian_commutativity: args.laplacian_commutativity,
            descriptor_commutativity: args.descriptor_commutativity,
            ..Default::default()
        },
        recouple_rounds: args.recouple,
        recouple_points: args.recouple_points,
        anchored: cqhb_apps::matching::AnchoredMatchParams {
            zoomout: cqhb_apps::fmap::AnchoredParams {
                k_final: zoomout_k,
                ..cqhb_apps::matching::AnchoredMatchParams::default().zoomout
            },
            ..Default::default()
        },
        ..MatchParams::default()
    };
    let m = match_meshes([&m1.1, &m2.1], &bases[0], &bases[1], &pairs, &params)?;
    if m.unconverged_couplings > 0 {
        eprintln!(
            "warning: {} of {} joint diagonalizations did not converge (see optimizations in match.json); the map is from their best points",
            m.unconverged_couplings, m.couplings
        );
    }
    if let Some(r) = &m.refinement
        && !r.improved
    {
        eprintln!(
            "warning: the anchored refinement preserved the landmark distances worse than the initial map ({:.4} > {:.4}); the refined map is written (see refinement in match.json)",
            r.after, r.before
        );
    }
    let evaluation = match &truth {
        Some(t) => Some(crate::eval::evaluate(&m1.1, &m.p2p_21, t)?),
        None => None,
    };
    let staging = Staging::new(&args.out, LAYOUT)?;
    let p2p: Vec<u32> = m.p2p_21.iter().map(|&v| v as u32).collect();
    cqhb_mesh::corr::write_index_list(staging.path().join("p2p_21.txt"), &p2p, IndexBase::Zero)?;
    cqhb_mesh::io::write_atomic(
        &staging.path().join("p2p_21.npy"),
        &cqhb_io::npy::encode_indices(&m.p2p_21),
    )?;
    cqhb_mesh::io::write_atomic(
        &staging.path().join("fmap_12.npy"),
        &cqhb_io::npy::encode_matrix(m.fmap_12.as_ref()),
    )?;
    // --auto --sample L: well-spread pairs of the map, for `cqhb couple`
    let spread = match args.sample.filter(|_| args.auto) {
        Some(l) => {
            let all: Vec<usize> = (0..m2.1.n_vertices()).collect();
            let picked = cqhb_apps::sample::farthest_points(m2.1.positions(), &all, 0, l);
            let pairs: Vec<[u32; 2]> = picked
                .iter()
                .map(|&v| [m.p2p_21[v] as u32, v as u32])
                .collect();
            cqhb_mesh::corr::write_pairs(staging.path().join("corr.txt"), &pairs, IndexBase::Zero)?;
            Some(pairs.len())
        }
        None => None,
    };
    let report = json!({
        "parameters": {
            "method": format!("{:?}", params.method).to_lowercase(),
            "refine": format!("{:?}", params.refine).to_lowercase(),
            "k": params.k,
            "k_prime": opts.params.k_prime(),
            "mu": opts.params.coupling.couple.mu,
            "points": pairs.len(),
            "auto": args.auto,
            "auto_correspondences_written": spread,
            "corr_one_based": args.corr_one_based,
            "truth_one_based": args.truth_one_based,
        },
        "meshes": [
            { "path": m1.0, "vertices": m1.1.n_vertices(), "geometry": geometry[0] },
            { "path": m2.0, "vertices": m2.1.n_vertices(), "geometry": geometry[1] },
        ],
        "initial_fmap_off_diag_ratio": off_diagonal_ratio(m.initial_fmap_12.as_ref()),
        "coupled_off_diag_ratio": m.coupled.as_ref().map(|c| c.info.off_diagonal_ratio.clone()),
        "coupling_converged": m.coupled.as_ref().map(|c| c.info.converged),
        "optimizations": {"runs": m.couplings, "unconverged": m.unconverged_couplings},
        "refinement": m.refinement.map(|r| json!({
            "measure": if args.auto {
                "landmark distances of the last anchored round's landmarks (picked on the map)"
            } else {
                "landmark distances"
            },
            "landmark_distance_distortion_before": r.before,
            "landmark_distance_distortion_after": r.after,
            "improved": r.improved,
        })),
        "icp_iterations": m.icp_iterations,
        "recouple_rounds": m.recouple_rounds,
        "evaluation": evaluation,
        "timings_s": {
            "eigensolve": eigensolve,
            "couple": m.seconds.couple,
            "fmap": m.seconds.fmap,
            "refine": m.seconds.refine,
            "total": t0.elapsed().as_secs_f64(),
        },
    });
    let mut bytes = serde_json::to_vec_pretty(&report)?;
    bytes.push(b'\n');
    cqhb_mesh::io::write_atomic(&staging.path().join("match.json"), &bytes)?;
    staging.commit()?;
    if let Some(w) = evaluation
        .as_ref()
        .and_then(|e| crate::eval::unreachable_warning(e, &m1.0))
    {
        eprintln!("{w}");
    }
    match &evaluation {
        Some(e) => outln!(
            "matched {} vertices; mean geodesic error {:.4} (× √area) over {} truth points; {:.2} s",
            m.p2p_21.len(),
            e["mean_geodesic_error"].as_f64().unwrap_or(f64::INFINITY),
            e["points"],
            t0.elapsed().as_secs_f64()
        ),
        None => outln!(
            "matched {} vertices in {:.2} s; outputs in {}",
            m.p2p_21.len(),
            t0.elapsed().as_secs_f64(),
            args.out.display()
        ),
    }
    Ok(())
}

/// `p2p_21.txt`, `p2p_21.npy`, `fmap_12.npy` (and `corr.txt` with --auto
/// --sample), then `match.json`.
const LAYOUT: Layout = Layout {
    manifests: &["match.json"],
    files: &["p2p_21.txt", "p2p_21.npy", "fmap_12.npy", "corr.txt"],
};
