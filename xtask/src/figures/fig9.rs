//! Fig. 9: shape similarity from joint diagonalization, as retrieval. Each
//! pair of a collection is coupled from 25 correspondences found by the
//! automatic matcher (no labels, no ground truth: the tosca-iso `.vts`
//! rows correspond only within a class), and the dissimilarity
//! (the mean off/diag ratio of the pair) is compared with Shape-DNA
//! (Reuter et al. 2006: area-normalized spectra, no correspondences) by
//! nearest-neighbour accuracy and mean average precision of the class
//! retrieval, and on tosca-iso by the separation of two- from four-legged
//! shapes. Two collections: tosca-iso (31 shapes, 8 classes; the paper: 25
//! shapes) and, for poses outside that set, tosca-noniso (7 men, 5 gorillas).

use std::io::IsTerminal;
use std::path::Path;

use anyhow::Result;
use cqhb_apps::SpectralBasis;
use cqhb_apps::matching::MatchParams;
use cqhb_apps::retrieval::{GroupSeparation, Retrieval, class_label, group_separation, retrieval};
use cqhb_apps::shape_dna::{shape_dna, shape_dna_distances};
use cqhb_apps::similarity::{
    AutoSimilarity, SimilarityParams, auto_dissimilarity_matrix_with_progress,
};
use cqhb_joint::CoupleParams;
use cqhb_mesh::TriMesh;
use cqhb_render::layout::Grid;
use faer::Mat;
use serde_json::{Value, json};

use super::common::{Runs, Shape, matrix_panel, shapes};
use super::params::{K, K_PRIME, RETRIEVAL_MAP, SHAPE_DNA_EIGENVALUES, SIMILARITY_POINTS};
use super::{Check, Figure, Options};

/// The quick subsets: two classes of each tosca-iso group, two shapes of each tosca-noniso class.
const QUICK_ISO: [&str; 6] = ["cat0", "cat1", "dog0", "david0", "david1", "michael0"];
const QUICK_NONISO: [&str; 4] = ["8_gorilla_01", "8_gorilla_02", "8_man_01", "8_man_02"];

/// Two-legged (0) and four-legged (1) classes of tosca-iso; the centaur,
/// four legs and a human torso, belongs to neither and is left out.
fn group_of(class: &str) -> Option<usize> {
    match class {
        "david" | "michael" | "victoria" => Some(0),
        "cat" | "dog" | "horse" | "wolf" => Some(1),
        _ => None,
    }
}

/// The shapes of `folder` (sorted by class, then number).
fn collection(data: &Path, folder: &str) -> Result<Vec<String>> {
    let mut v: Vec<String> = std::fs::read_dir(data.join(folder))?
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            e.file_name()
                .to_str()
                .and_then(|n| n.strip_suffix(".off"))
                .map(String::from)
        })
        .collect();
    v.sort_by_key(|n| {
        let class = class_label(n);
        let num: u32 = n[class.len()..]
            .trim_start_matches('_')
            .parse()
            .unwrap_or(0);
        (class, num)
    });
    Ok(v)
}

/// The first `per_class` shapes of each class of `names`.
fn first_of_each_class(names: &[String], per_class: usize) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for n in names {
        if out
            .iter()
            .filter(|m| class_label(m) == class_label(n))
            .count()
            < per_class
        {
            out.push(n.clone());
        }
    }
    out
}

/// One dissimilarity's scores.
struct Scores {
    retrieval: Retrieval,
    groups: Option<GroupSeparation>,
}

impl Scores {
    fn of(d: &Mat<f64>, classes: &[String], grouped: bool) -> Result<Self> {
        let groups = if grouped {
            let g: Vec<Option<usize>> = classes.iter().map(|c| group_of(c)).collect();
            Some(group_separation(d, classes, &g)?)
        } else {
            None
        };
        Ok(Self {
            retrieval: retrieval(d, classes)?,
            groups,
        })
    }

    fn json(&self) -> Value {
        json!({
            "nearest_neighbor_accuracy": self.retrieval.nearest_neighbor_accuracy,
            "mean_average_precision": self.retrieval.mean_average_precision,
            "two_vs_four_legged": self.groups.map(|g| json!({
                "within_group_mean": g.within,
                "between_group_mean": g.between,
                "separated": g.separated(),
            })),
        })
    }
}

/// Shape-DNA signatures of `bases`.
fn signatures(bases: &[&SpectralBasis]) -> Result<Vec<Vec<f64>>> {
    bases
        .iter()
        .map(|b| {
            Ok(shape_dna(
                b.values(),
                b.laplacian.mass.total(),
                SHAPE_DNA_EIGENVALUES,
            )?)
        })
        .collect()
}

/// A collection's two matrices and their scores.
struct Evaluation {
    names: Vec<String>,
    jd: Mat<f64>,
    dna: Mat<f64>,
    jd_scores: Scores,
    dna_scores: Scores,
}

/// JD (automatic correspondences) and Shape-DNA on `names` of `folder`,
/// the joint diagonalizations counted in `runs`.
fn evaluate(
    folder: &str,
    all: &[Shape],
    names: &[String],
    grouped: bool,
    runs: &mut Runs,
) -> Result<Evaluation> {
    let picked: Vec<&Shape> = names
        .iter()
        .filter_map(|n| all.iter().find(|s| &s.name == n))
        .collect();
    let meshes: Vec<&TriMesh> = picked.iter().map(|s| &s.mesh).collect();
    let bases: Vec<&SpectralBasis> = picked.iter().map(|s| &s.basis).collect();
    let classes: Vec<String> = names.iter().map(|n| class_label(n)).collect();
    let auto = AutoSimilarity {
        points: SIMILARITY_POINTS,
        coupling_k_prime: K_PRIME,
        ..AutoSimilarity::default()
    };
    let params = SimilarityParams {
        couple: CoupleParams::new(K),
        threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let terminal = std::io::stderr().is_terminal();
    let progress = |done: usize, total: usize| {
        if terminal {
            eprint!("\r  fig. 9, {folder}: {done}/{total} pairs");
        }
        if done == total {
            if terminal {
                eprintln!();
            } else {
                eprintln!("  fig. 9, {folder}: {total} pairs");
            }
        }
    };
    let (jd, info) =
        auto_dissimilarity_matrix_with_progress(&meshes, &bases, &auto, &params, &progress)?;
    let n = names.len();
    // one joint diagonalization per pair and direction; a pair is listed
    // unconverged when either of its runs is (counted once)
    let per_pair = if auto.both_directions { 2 } else { 1 };
    runs.total += per_pair * n * (n - 1) / 2;
    runs.unconverged += info.unconverged.len();
    let dna = shape_dna_distances(&signatures(&bases)?)?;
    Ok(Evaluation {
        names: names.to_vec(),
        jd_scores: Scores::of(&jd, &classes, grouped)?,
        dna_scores: Scores::of(&dna, &classes, grouped)?,
        jd,
        dna,
    })
}

pub fn run(data: &Path, o: &Options) -> Result<Figure> {
    let k_prime = K_PRIME.max(MatchParams::default().anchored.zoomout.k_final);
    let iso_all = collection(data, "tosca-iso")?;
    let noniso_all = collection(data, "tosca-noniso")?;
    let (iso_names, noniso_names): (Vec<String>, Vec<String>) = if o.quick {
        (
            QUICK_ISO.iter().map(|s| s.to_string()).collect(),
            QUICK_NONISO.iter().map(|s| s.to_string()).collect(),
        )
    } else {
        (
            o.fig9_per_class
                .map_or(iso_all.clone(), |p| first_of_each_class(&iso_all, p)),
            noniso_all.clone(),
        )
    };
    // Every tosca-iso shape's eigenbasis (cheap) for Shape-DNA on the whole
    // collection, whatever subset the joint diagonalization runs on.
    let load = |folder: &str, names: &[String]| {
        let rels: Vec<String> = names.iter().map(|n| format!("{folder}/{n}.off")).collect();
        let refs: Vec<&str> = rels.iter().map(String::as_str).collect();
        shapes(data, &refs, k_prime)
    };
    let iso_shapes = load("tosca-iso", if o.quick { &iso_names } else { &iso_all })?;
    let noniso_shapes = load("tosca-noniso", &noniso_names)?;
    let mut runs = Runs::default();
    let iso = evaluate("tosca-iso", &iso_shapes, &iso_names, true, &mut runs)?;
    let noniso = evaluate(
        "tosca-noniso",
        &noniso_shapes,
        &noniso_names,
        false,
        &mut runs,
    )?;
    let iso_classes: Vec<String> = iso_shapes.iter().map(|s| class_label(&s.name)).collect();
    let dna_all_bases: Vec<&SpectralBasis> = iso_shapes.iter().map(|s| &s.basis).collect();
    let dna_all = Scores::of(
        &shape_dna_distances(&signatures(&dna_all_bases)?)?,
        &iso_classes,
        true,
    )?;

    let size = if o.quick { (300, 280) } else { (560, 520) };
    let mut panels = Vec::new();
    for (label, e) in [("iso", &iso), ("noniso", &noniso)] {
        let title = |what: &str, s: &Scores| {
            format!(
                "{label} {what}: NN {:.2}, mAP {:.2}",
                s.retrieval.nearest_neighbor_accuracy, s.retrieval.mean_average_precision
            )
        };
        panels.push(matrix_panel(&e.jd, size, title("JD (auto)", &e.jd_scores))?);
        panels.push(matrix_panel(
            &e.dna,
            size,
            title("Shape-DNA", &e.dna_scores),
        )?);
    }
    let png = o.out.join("fig9.png");
    Grid::new(2, size.0, size.1)
        .compose(&panels)?
        .save_png(&png)?;

    let (ij, id) = (&iso.jd_scores, &iso.dna_scores);
    let (nj, nd) = (&noniso.jd_scores, &noniso.dna_scores);
    let map = |s: &Scores| s.retrieval.mean_average_precision;
    let nn = |s: &Scores| s.retrieval.nearest_neighbor_accuracy;
    let groups = ij.groups;
    let checks = vec![
        Check::new(
            map(ij) >= RETRIEVAL_MAP,
            format!(
                "tosca-iso class blocks: JD mAP ≥ {RETRIEVAL_MAP}: {:.3} (NN {:.2}; Shape-DNA mAP {:.3}, NN {:.2})",
                map(ij),
                nn(ij),
                map(id),
                nn(id)
            ),
        ),
        Check::new(
            groups.is_some_and(|g| g.separated()),
            format!(
                "two- vs four-legged: JD mean of cross-class pairs within a group below that across groups: {}",
                groups.map_or("not measured".into(), |g| format!(
                    "{:.3} vs {:.3}",
                    g.within, g.between
                ))
            ),
        ),
        Check::new(
            map(nj) >= RETRIEVAL_MAP,
            format!(
                "tosca-noniso (men vs gorillas) classes: JD mAP ≥ {RETRIEVAL_MAP}: {:.3} (NN {:.2}; Shape-DNA mAP {:.3}, NN {:.2})",
                map(nj),
                nn(nj),
                map(nd),
                nd.retrieval.nearest_neighbor_accuracy
            ),
        ),
    ];
    let versus = |a: f64, b: f64| {
        if a > b {
            "above"
        } else if a < b {
            "below"
        } else {
            "equal to"
        }
    };
    let claim = format!(
        "from automatic correspondences, JD retrieves tosca-iso classes at mAP {:.3} / NN {:.2}, {} Shape-DNA's {:.3} / {:.2} on the same shapes (Shape-DNA on all {} tosca-iso shapes: {:.3} / {:.2}); on tosca-noniso JD {:.3} / {:.2}, Shape-DNA {:.3} / {:.2}.",
        map(ij),
        nn(ij),
        versus(map(ij), map(id)),
        map(id),
        nn(id),
        iso_shapes.len(),
        map(&dna_all),
        nn(&dna_all),
        map(nj),
        nn(nj),
        map(nd),
        nn(nd)
    );
    Ok(Figure {
        number: 9,
        title: "Shape similarity from joint diagonalization, against Shape-DNA".into(),
        png,
        parameters: json!({
            "k": K,
            "k_prime": K_PRIME,
            "points": SIMILARITY_POINTS,
            "correspondences": "automatic matcher (cqhb_apps::similarity::auto_dissimilarity_matrix_with_progress): no labels, no ground truth",
            "shape_dna": format!("eigenvalues 2..={} (the zero eigenvalue dropped) times the total area (= the unit-area mesh's), Euclidean distance", SHAPE_DNA_EIGENVALUES + 1),
            "retrieval": "each shape a query, the others ranked by increasing dissimilarity (ties by index), relevant = same class",
            "groups": {"two-legged": ["david", "michael", "victoria"], "four-legged": ["cat", "dog", "horse", "wolf"], "left out": ["centaur"]},
            "tosca_iso_shapes": iso.names,
            "tosca_iso_subset": o.fig9_per_class.filter(|_| !o.quick).map(|p| format!("the first {p} of each class (the full collection has {})", iso_all.len())),
            "tosca_noniso_shapes": noniso.names,
        }),
        numbers: json!({
            "tosca_iso": {"jd": iso.jd_scores.json(), "shape_dna": iso.dna_scores.json(), "shape_dna_all_shapes": dna_all.json()},
            "tosca_noniso": {"jd": noniso.jd_scores.json(), "shape_dna": noniso.dna_scores.json()},
        }),
        paper: "visual: class blocks and two- vs four-legged super-classes (25 shapes, 8 classes)"
            .into(),
        criterion: format!(
            "clear class blocks = JD class retrieval at mAP ≥ {RETRIEVAL_MAP} (1: every shape ranks its whole class first), on tosca-iso and on tosca-noniso; super-classes = two-legged (david, michael, victoria) and four-legged (cat, dog, horse, wolf) shapes closer within than across (centaur left out); holds when every check passes, does not hold when none does; Shape-DNA is the reference, not a check"
        ),
        checks,
        claim,
        optimizations: runs,
    })
}
