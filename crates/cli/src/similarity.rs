//! `cqhb similarity`: dissimilarity of a collection (Fig. 9).

use std::io::{IsTerminal, Write};

use anyhow::Result;
use cqhb_apps::SpectralBasis;
use cqhb_apps::pipeline::sample_rows;
use cqhb_apps::similarity::{
    AutoSimilarity, SimilarityParams, auto_dissimilarity_matrix_with_progress,
    dissimilarity_matrix_with_progress, nearest_neighbor_accuracy,
};
use cqhb_mesh::TriMesh;
use cqhb_mesh::corr::read_index_list;
use serde_json::json;

use crate::args::SimilarityArgs;
use crate::cmd_couple::{compute_bases, index_base, validate_options};
use crate::input_error;
use crate::staging::{Layout, Staging};

/// The class of a shape: its file stem without trailing digits (`cat3` → `cat`).
fn class_of(path: &std::path::Path) -> String {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    stem.trim_end_matches(|c: char| c.is_ascii_digit() || c == '_')
        .to_string()
}

pub fn run(args: SimilarityArgs) -> Result<()> {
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
    let base = index_base(args.landmarks_one_based);
    let mut meshes = Vec::new();
    let mut landmarks = Vec::new();
    for (i, m) in args.meshes.iter().enumerate() {
        let mesh = cqhb_mesh::read_path(m, None)?;
        if let Some(l) = args.landmarks.get(i) {
            landmarks.push(read_index_list(l, base, Some(mesh.n_vertices()))?);
        }
        meshes.push((m.display().to_string(), mesh));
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
    let refs: Vec<(String, &TriMesh)> = meshes.iter().map(|(n, m)| (n.clone(), m)).collect();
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
        sample_rows(&landmarks[0], &meshes[0].1, args.points)
    };
    let bases = compute_bases(&refs, &opts.params.basis, opts.quiet)?;
    let basis_refs: Vec<&SpectralBasis> = bases.iter().collect();
    let params = SimilarityParams {
        couple: opts.params.coupling.couple,
        threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let show = !opts.quiet && std::io::stderr().is_terminal();
    let progress = |done: usize, total: usize| {
        if show {
            let mut e = std::io::stderr();
            let _ = write!(e, "\r  pairs: {done}/{total}");
            let _ = e.flush();
        }
    };
    let (d, info) = if auto {
        let mesh_refs: Vec<&TriMesh> = meshes.iter().map(|(_, m)| m).collect();
        auto_dissimilarity_matrix_with_progress(
            &mesh_refs,
            &basis_refs,
            &auto_params,
            &params,
            &progress,
        )?
    } else {
        dissimilarity_matrix_with_progress(&basis_refs, &landmarks, &rows, &params, &progress)?
    };
    let points = if auto { args.points } else { rows.len() };
    if show {
        eprintln!();
    }
    let n = d.nrows();
    let classes: Vec<String> = args.meshes.iter().map(|m| class_of(m)).collect();
    let accuracy = nearest_neighbor_accuracy(&d, &classes);
    let staging = Staging::new(&args.out, LAYOUT)?;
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
        "meshes": meshes.iter().map(|(n, _)| n).collect::<Vec<_>>(),
        "classes": classes,
        "correspondences": if auto {
            "automatic (the matcher of cqhb match --auto), per pair"
        } else {
            "landmark rows, farthest-point samples on the first mesh"
        },
        "points": points,
        "k": opts.params.k(),
        "k_prime": coupling_k_prime,
        "dissimilarity": (0..n).map(|i| (0..n).map(|j| d[(i, j)]).collect::<Vec<_>>()).collect::<Vec<_>>(),
        "nearest_neighbor_accuracy": accuracy,
        "unconverged_pairs": info.unconverged,
        "optimize_s": info.optimize_seconds,
    });
    let mut bytes = serde_json::to_vec_pretty(&report)?;
    bytes.push(b'\n');
    cqhb_mesh::io::write_atomic(&staging.path().join("similarity.json"), &bytes)?;
    staging.commit()?;
    outln!(
        "{n} shapes, {} pairs, {} correspondences each: nearest-neighbour class accuracy {:.3}; {}",
        n * (n - 1) / 2,
        points,
        accuracy,
        args.out.display()
    );
    Ok(())
}

/// `dissimilarity.npy`, `dissimilarity.csv`, then `similarity.json`.
const LAYOUT: Layout = Layout {
    manifests: &["similarity.json"],
    files: &["dissimilarity.npy", "dissimilarity.csv"],
};
