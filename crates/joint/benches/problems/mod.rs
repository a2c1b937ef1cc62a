//! The synthetic coupled problems of `benches/couple.rs` (shared with the
//! examples): k = 20, k' = 40, l = 40; and the mesh → eigenbasis set-up of
//! the real-data examples and `tests/real_data.rs`.
#![allow(dead_code)]

use cqhb_joint::{CoupleParams, Coupling, ShapeSpectrum};
use cqhb_mesh::synthetic::Rng;
use faer::Mat;

pub const K: usize = 20;
pub const KP: usize = 40;
pub const L: usize = 40;

pub fn gaussian(rng: &mut Rng, r: usize, c: usize) -> Mat<f64> {
    Mat::from_fn(r, c, |_, _| rng.normal())
}

pub fn evals(rng: &mut Rng) -> Vec<f64> {
    let mut v: Vec<f64> = (0..KP)
        .map(|i| {
            if i == 0 {
                0.0
            } else {
                i as f64 * (1.0 + 0.5 * rng.uniform())
            }
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v
}

pub fn random_problem(seed: u64) -> (Vec<ShapeSpectrum>, Vec<Coupling>) {
    let mut rng = Rng::new(seed);
    let shapes = vec![
        ShapeSpectrum::new(evals(&mut rng)),
        ShapeSpectrum::new(evals(&mut rng)),
    ];
    let c = Coupling::new(0, 1, gaussian(&mut rng, L, KP), gaussian(&mut rng, L, KP));
    (shapes, vec![c])
}

/// Sphere-like eigenvalues (multiplicities 1, 3, 5, 7, …, split by a
/// relative 1e-4) and the block sizes.
fn split_spectrum(rng: &mut Rng) -> (Vec<f64>, Vec<usize>) {
    let mut ev = Vec::new();
    let mut blocks = Vec::new();
    let mut l = 0;
    while ev.len() < KP {
        let m = (2 * l + 1).min(KP - ev.len());
        blocks.push(m);
        for _ in 0..m {
            ev.push((l * (l + 1)) as f64 * (1.0 + 1e-4 * rng.uniform()));
        }
        l += 1;
    }
    ev.sort_by(f64::total_cmp);
    (ev, blocks)
}

/// `rows · R + 0.05 · noise`, R a random rotation inside each block.
fn rotated(rng: &mut Rng, rows: &Mat<f64>, blocks: &[usize]) -> Mat<f64> {
    let mut r = Mat::<f64>::zeros(KP, KP);
    let mut lo = 0;
    for &b in blocks {
        let q = gaussian(rng, b, b).qr().compute_thin_Q();
        r.as_mut().submatrix_mut(lo, lo, b, b).copy_from(q.as_ref());
        lo += b;
    }
    let noise = gaussian(rng, L, KP);
    let rotated = rows * &r;
    Mat::from_fn(L, KP, |i, j| rotated[(i, j)] + 0.05 * noise[(i, j)])
}

/// Two shapes: shape 1's rows are shape 0's rotated inside the (split)
/// degenerate eigenspaces plus 5 % noise.
pub fn near_isometric_problem(seed: u64) -> (Vec<ShapeSpectrum>, Vec<Coupling>) {
    let mut rng = Rng::new(seed);
    let (ev, blocks) = split_spectrum(&mut rng);
    let rows0 = gaussian(&mut rng, L, KP);
    let rows1 = rotated(&mut rng, &rows0, &blocks);
    let shapes = vec![ShapeSpectrum::new(ev.clone()), ShapeSpectrum::new(ev)];
    (shapes, vec![Coupling::new(0, 1, rows0, rows1)])
}

/// Four shapes of the near-isometric kind, coupled along a cycle plus a chord.
pub fn four_shape_problem(seed: u64) -> (Vec<ShapeSpectrum>, Vec<Coupling>) {
    let mut rng = Rng::new(seed);
    let (ev, blocks) = split_spectrum(&mut rng);
    let rows0 = gaussian(&mut rng, L, KP);
    let mut rows = vec![rows0.clone()];
    for _ in 1..4 {
        rows.push(rotated(&mut rng, &rows0, &blocks));
    }
    let shapes = vec![ShapeSpectrum::new(ev); 4];
    let edges = [(0, 1), (1, 2), (2, 3), (3, 0), (0, 2)];
    let couplings = edges
        .iter()
        .map(|&(s, t)| Coupling::new(s, t, rows[s].clone(), rows[t].clone()))
        .collect();
    (shapes, couplings)
}

/// The trust region's inner stopping rule, initial radius and inner cap
/// from `CQHB_KAPPA`, `CQHB_THETA`, `CQHB_RADIUS`, `CQHB_MAX_INNER` and `CQHB_REBUILD_AFTER`
/// (the examples' tuning knobs; unset variables leave the defaults).
pub fn trust_region_from_env(params: &mut CoupleParams) {
    let env = |name: &str| std::env::var(name).ok().and_then(|s| s.parse::<f64>().ok());
    let tr = &mut params.optimizer.trust_region;
    if let Some(v) = env("CQHB_KAPPA") {
        tr.kappa = v;
    }
    if let Some(v) = env("CQHB_THETA") {
        tr.theta = v;
    }
    if let Some(v) = env("CQHB_RADIUS") {
        tr.initial_radius_factor = v;
    }
    if let Some(v) = env("CQHB_MAX_INNER") {
        tr.max_inner = v as usize;
    }
    if let Some(v) = env("CQHB_REBUILD_AFTER") {
        tr.rebuild_after = v as usize;
    }
    if let Some(v) = env("CQHB_REBUILD_GRADIENT") {
        tr.rebuild_gradient = v;
    }
}

/// The random problems of seeds 1 and 2, then (when `near` is set) the
/// near-isometric ones, named `random/SEED` and `near_iso/SEED`.
pub fn named_cases(near: bool) -> Vec<(String, Vec<ShapeSpectrum>, Vec<Coupling>)> {
    let mut cases = Vec::new();
    for seed in 1..=2 {
        let (s, c) = random_problem(seed);
        cases.push((format!("random/{seed}"), s, c));
    }
    if near {
        for seed in 1..=2 {
            let (s, c) = near_isometric_problem(seed);
            cases.push((format!("near_iso/{seed}"), s, c));
        }
    }
    cases
}

/// The `k` smallest eigenpairs of a mesh file's Laplacian (default
/// assembly and solver parameters): the real-data set-up of the examples
/// and `tests/real_data.rs`.
pub fn eigs(path: &std::path::Path, k: usize) -> cqhb_lanczos::Eigen {
    use cqhb_lanczos::{MassMatrix, Params, Pencil, solve};
    use cqhb_laplacian::{Mass, assemble};
    let mesh = cqhb_mesh::read_path(path, None).unwrap();
    let (lap, _) = assemble(&mesh, &cqhb_laplacian::Params::default()).unwrap();
    let mass = match &lap.mass {
        Mass::Diagonal(d) => MassMatrix::Diagonal(d),
        Mass::Full(m) => MassMatrix::Sparse(m.as_ref()),
    };
    let pencil = Pencil::new(lap.stiffness.as_ref(), mass).unwrap();
    solve(
        &pencil,
        &Params {
            k,
            ..Params::default()
        },
    )
    .unwrap()
}

/// A real pair of the shared data as a coupled problem (k' = [`KP`]
/// eigenpairs of each mesh, one coupling by the 0-based `i j` pairs of
/// `pairs`): `cat-lion/cat-reference.obj`, `cat-lion/lion-reference.obj`
/// and `cat-lion/markers-55.txt` is the issue #16 timing problem (55 rows,
/// the Woodbury preconditioner); `horse-camel/markers-124.txt` couples
/// with more rows than unknowns per column (the explicit inverses).
pub fn real_problem(
    data: &std::path::Path,
    a: &str,
    b: &str,
    pairs: &str,
) -> (Vec<ShapeSpectrum>, Vec<Coupling>) {
    let (ea, eb) = (eigs(&data.join(a), KP), eigs(&data.join(b), KP));
    let pairs = cqhb_mesh::corr::read_pairs(
        data.join(pairs),
        cqhb_mesh::corr::IndexBase::Zero,
        [None, None],
    )
    .unwrap();
    let (pa, pb): (Vec<usize>, Vec<usize>) =
        pairs.iter().map(|p| (p[0] as usize, p[1] as usize)).unzip();
    pair_problem(&ea, &eb, &pa, &pb)
}

/// Two shapes' spectra and one coupling by the rows `pa[r]` ↔ `pb[r]`.
pub fn pair_problem(
    ea: &cqhb_lanczos::Eigen,
    eb: &cqhb_lanczos::Eigen,
    pa: &[usize],
    pb: &[usize],
) -> (Vec<ShapeSpectrum>, Vec<Coupling>) {
    let shapes = vec![
        ShapeSpectrum::new(ea.values.clone()),
        ShapeSpectrum::new(eb.values.clone()),
    ];
    let c = Coupling::from_correspondences(0, 1, ea.vectors.as_ref(), pa, eb.vectors.as_ref(), pb)
        .unwrap();
    (shapes, vec![c])
}

/// The 55 cat ↔ lion marker pairs of the shared data (0-based), split into
/// the cat's and the lion's vertex lists.
pub fn cat_lion_markers(data: &std::path::Path) -> (Vec<usize>, Vec<usize>) {
    let pairs = cqhb_mesh::corr::read_pairs(
        data.join(cqhb_testdata::corres::CAT_LION_MARKERS),
        cqhb_mesh::corr::IndexBase::Zero,
        [None, None],
    )
    .unwrap();
    pairs.iter().map(|p| (p[0] as usize, p[1] as usize)).unzip()
}
