//! The matchers on the leaderboard, by name: each takes the two shapes with
//! their eigenbases and the landmark pairs, and returns `p2p_21`.

use anyhow::Result;
use cqhb_apps::SpectralBasis;
use cqhb_apps::matching::{MatchMethod, MatchParams, Refine, match_shapes};
use cqhb_mesh::TriMesh;

/// What a matcher sees: nothing of the ground truth but the landmarks.
pub struct Input<'a> {
    pub mesh_1: &'a TriMesh,
    pub mesh_2: &'a TriMesh,
    /// Eigenbases with [`K_PRIME`] pairs.
    pub basis_1: &'a SpectralBasis,
    pub basis_2: &'a SpectralBasis,
    /// `[vertex of 1, vertex of 2]`.
    pub landmarks: &'a [[u32; 2]],
}

/// Eigenpairs computed per shape (the most any method uses).
pub const K_PRIME: usize = 100;

pub struct Method {
    pub name: &'static str,
    pub about: &'static str,
    /// Eigenpairs the method uses (its share of the basis time).
    pub k_prime: usize,
    pub run: fn(&Input<'_>, &str) -> Result<Vec<usize>>,
}

/// The first `k` eigenpairs of `b`.
fn truncated(b: &SpectralBasis, k: usize) -> SpectralBasis {
    let mut t = b.clone();
    t.eigen.values.truncate(k);
    t.eigen.vectors = b.vectors().subcols(0, k).to_owned();
    t
}

fn with_params(input: &Input<'_>, k_prime: usize, params: &MatchParams) -> Result<Vec<usize>> {
    let (b1, b2) = (
        truncated(input.basis_1, k_prime),
        truncated(input.basis_2, k_prime),
    );
    Ok(match_shapes(&b1, &b2, input.landmarks, params)?.p2p_21)
}

pub fn eq19(input: &Input<'_>, _: &str) -> Result<Vec<usize>> {
    with_params(input, 40, &MatchParams::default())
}

pub fn laplacian(input: &Input<'_>, _: &str) -> Result<Vec<usize>> {
    let p = MatchParams {
        method: MatchMethod::Laplacian,
        ..MatchParams::default()
    };
    with_params(input, 40, &p)
}

pub fn coupled_full(input: &Input<'_>, _: &str) -> Result<Vec<usize>> {
    let p = MatchParams {
        method: MatchMethod::CoupledFull,
        ..MatchParams::default()
    };
    with_params(input, 40, &p)
}

pub fn laplacian_zoomout(input: &Input<'_>, _: &str) -> Result<Vec<usize>> {
    let p = MatchParams {
        method: MatchMethod::Laplacian,
        refine: Refine::ZoomOut,
        ..MatchParams::default()
    };
    with_params(input, 60, &p)
}

/// Every method, in the leaderboard's order.
pub const METHODS: &[Method] = &[
    Method {
        name: "eq19",
        about: "the paper's: coupled bases (k' = 40), diagonal map (eq. 19), landmark heat kernels",
        k_prime: 40,
        run: eq19,
    },
    Method {
        name: "laplacian",
        about: "eq. 18 in the Laplacian eigenbasis, Laplacian + descriptor commutativity, landmark heat kernels",
        k_prime: 40,
        run: laplacian,
    },
    Method {
        name: "coupled-full",
        about: "eq. 18 in coupled bases, descriptor commutativity, landmark heat kernels",
        k_prime: 40,
        run: coupled_full,
    },
    Method {
        name: "laplacian+zoomout",
        about: "`laplacian`, then ZoomOut 20 → 60",
        k_prime: 60,
        run: laplacian_zoomout,
    },
];

pub fn find(name: &str) -> Option<&'static Method> {
    METHODS
        .iter()
        .find(|m| m.name == name)
        .or_else(|| research(name).map(|m| &*Box::leak(Box::new(m))))
}

/// Geodesic distances (÷ √area) from each landmark, one column per landmark.
pub fn landmark_distances(mesh: &TriMesh, b: &SpectralBasis, points: &[usize]) -> Result<faer::Mat<f64>> {
    use cqhb_apps::geodesic::{HeatGeodesics, HeatParams};
    let geo = HeatGeodesics::new(mesh, &b.laplacian, &HeatParams::default())?;
    let mut d = geo.distances(points)?;
    let s = 1.0 / b.laplacian.mass.total().sqrt();
    for j in 0..d.ncols() {
        for i in 0..d.nrows() {
            d[(i, j)] *= s;
        }
    }
    Ok(d)
}

fn scaled(b: &SpectralBasis, k: usize) -> faer::Mat<f64> {
    let s = b.laplacian.mass.total().sqrt();
    faer::Mat::from_fn(b.n(), k, |i, j| s * b.vectors()[(i, j)])
}

pub fn anchored_with(input: &Input<'_>, k_final: usize, weight: f64) -> Result<Vec<usize>> {
    use cqhb_apps::fmap::{AnchoredParams, anchored_zoomout};
    let p = MatchParams {
        method: MatchMethod::Laplacian,
        ..MatchParams::default()
    };
    let (b1, b2) = (truncated(input.basis_1, 40), truncated(input.basis_2, 40));
    let m = match_shapes(&b1, &b2, input.landmarks, &p)?;
    let (a1, a2) = (
        input.basis_1.laplacian.mass.total(),
        input.basis_2.laplacian.mass.total(),
    );
    let c0 = faer::Mat::from_fn(20, 20, |i, j| (a2 / a1).sqrt() * m.initial_fmap_12[(i, j)]);
    let l1: Vec<usize> = input.landmarks.iter().map(|p| p[0] as usize).collect();
    let l2: Vec<usize> = input.landmarks.iter().map(|p| p[1] as usize).collect();
    let f1 = landmark_distances(input.mesh_1, input.basis_1, &l1)?;
    let f2 = landmark_distances(input.mesh_2, input.basis_2, &l2)?;
    let (c, p2p) = anchored_zoomout(
        c0.as_ref(),
        scaled(input.basis_1, k_final).as_ref(),
        scaled(input.basis_2, k_final).as_ref(),
        f1.as_ref(),
        f2.as_ref(),
        input.landmarks,
        &AnchoredParams {
            k_final,
            feature_weight: weight,
            ..AnchoredParams::default()
        },
    )?;
    let _ = c;
    Ok(p2p)
}

/// `key=value` pairs of a research spec such as `wa:w=3,s=5`.
fn spec(name: &str, key: &str, default: f64) -> f64 {
    name.split_once(':')
        .map(|(_, rest)| rest)
        .unwrap_or("")
        .split('/')
        .filter_map(|kv| kv.split_once('='))
        .find(|(k, _)| *k == key)
        .and_then(|(_, v)| v.parse().ok())
        .unwrap_or(default)
}

fn wa_spec(i: &Input<'_>, name: &str) -> Result<Vec<usize>> {
    let cfg = WksCfg {
        k: spec(name, "k", 20.0) as usize,
        alpha: spec(name, "a", 1e-3),
        beta: spec(name, "b", 1.0),
        ..WKS_BASE
    };
    wks_anchored_n(
        i,
        &cfg,
        spec(name, "kf", 60.0) as usize,
        spec(name, "s", 5.0) as usize,
        spec(name, "w", 3.0),
        spec(name, "n", 1500.0) as usize,
    )
}

pub fn research(name: &str) -> Option<Method> {
    let run: fn(&Input<'_>, &str) -> Result<Vec<usize>> = match name.split(':').next()? {
        "wa" => wa_spec,
        "grow" => grow_spec,
        "wks" => |i, _| wks_only(i, &WKS_BASE),
        _ => return None,
    };
    Some(Method {
        name: Box::leak(name.to_string().into_boxed_str()),
        about: "research",
        k_prime: 100,
        run,
    })
}

pub struct WksCfg {
    pub k: usize,
    pub energies: usize,
    pub step: usize,
    pub k_descr: usize,
    pub alpha: f64,
    pub beta: f64,
    pub gamma: Option<f64>,
}

/// Normalized (area 1) shape: Φ√A, λA, D/A.
pub struct Normalized {
    pub phi: faer::Mat<f64>,
    pub evals: Vec<f64>,
    pub mass: Vec<f64>,
}

pub fn normalized(b: &SpectralBasis) -> Normalized {
    let a = b.laplacian.mass.total();
    Normalized {
        phi: scaled(b, b.k_prime()),
        evals: b.values().iter().map(|l| l * a).collect(),
        mass: b.laplacian.mass.lumped().iter().map(|m| m / a).collect(),
    }
}

fn descriptors(s: &Normalized, landmarks: &[usize], cfg: &WksCfg) -> faer::Mat<f64> {
    use cqhb_apps::descriptors::{landmark_wave_kernels, wave_energies, wave_kernel_signature};
    let ev = &s.evals[..cfg.k_descr];
    let phi = s.phi.as_ref().subcols(0, cfg.k_descr);
    let (e, sigma) = wave_energies(ev, cfg.energies);
    let e: Vec<f64> = e.into_iter().step_by(cfg.step).collect();
    let w = wave_kernel_signature(ev, phi, &e, sigma);
    let l = landmark_wave_kernels(ev, phi, landmarks, &e, sigma);
    let mut f = faer::Mat::from_fn(w.nrows(), w.ncols() + l.ncols(), |i, j| {
        if j < w.ncols() { w[(i, j)] } else { l[(i, j - w.ncols())] }
    });
    for j in 0..f.ncols() {
        let n: f64 = (0..f.nrows()).map(|i| f[(i, j)].powi(2) * s.mass[i]).sum::<f64>().sqrt();
        if n > 0.0 {
            for i in 0..f.nrows() {
                f[(i, j)] /= n;
            }
        }
    }
    f
}

/// (normalized shapes, fmap_12 k×k in the normalized bases)
pub fn wks_fmap(input: &Input<'_>, cfg: &WksCfg) -> Result<(Normalized, Normalized, faer::Mat<f64>)> {
    use cqhb_apps::fmap::{FmapParams, multiplication_operator, solve_fmap};
    let (n1, n2) = (normalized(input.basis_1), normalized(input.basis_2));
    let l1: Vec<usize> = input.landmarks.iter().map(|p| p[0] as usize).collect();
    let l2: Vec<usize> = input.landmarks.iter().map(|p| p[1] as usize).collect();
    let (f1, f2) = (descriptors(&n1, &l1, cfg), descriptors(&n2, &l2, cfg));
    let k = cfg.k;
    let (p1, p2) = (n1.phi.as_ref().subcols(0, k), n2.phi.as_ref().subcols(0, k));
    let proj = |phi: faer::MatRef<'_, f64>, m: &[f64], f: &faer::Mat<f64>| -> faer::Mat<f64> {
        let df = faer::Mat::from_fn(f.nrows(), f.ncols(), |i, j| m[i] * f[(i, j)]);
        phi.transpose() * df.as_ref()
    };
    let (a, b) = (proj(p1, &n1.mass, &f1), proj(p2, &n2.mass, &f2));
    let ops: Vec<_> = if cfg.beta > 0.0 {
        (0..f1.ncols())
            .map(|d| {
                let c1: Vec<f64> = (0..f1.nrows()).map(|i| f1[(i, d)]).collect();
                let c2: Vec<f64> = (0..f2.nrows()).map(|i| f2[(i, d)]).collect();
                (
                    multiplication_operator(p1, &n1.mass, &c1),
                    multiplication_operator(p2, &n2.mass, &c2),
                )
            })
            .collect()
    } else {
        Vec::new()
    };
    let c = solve_fmap(
        a.as_ref(),
        b.as_ref(),
        &n1.evals[..k],
        &n2.evals[..k],
        &ops,
        &FmapParams {
            laplacian_commutativity: cfg.alpha,
            descriptor_commutativity: cfg.beta,
            resolvent_gamma: cfg.gamma,
        },
    )?;
    Ok((n1, n2, c))
}

pub fn wks_only(input: &Input<'_>, cfg: &WksCfg) -> Result<Vec<usize>> {
    let (n1, n2, c) = wks_fmap(input, cfg)?;
    Ok(cqhb_apps::fmap::p2p_from_fmap(
        c.as_ref(),
        n1.phi.as_ref().subcols(0, cfg.k),
        n2.phi.as_ref().subcols(0, cfg.k),
    ))
}

pub const WKS_BASE: WksCfg = WksCfg {
    k: 20,
    energies: 100,
    step: 2,
    k_descr: 100,
    alpha: 1e-3,
    beta: 1.0,
    gamma: Some(0.5),
};

pub fn wks_anchored_n(input: &Input<'_>, cfg: &WksCfg, k_final: usize, step: usize, weight: f64, samples: usize) -> Result<Vec<usize>> {
    use cqhb_apps::fmap::{AnchoredParams, anchored_zoomout};
    let (n1, n2, c0) = wks_fmap(input, cfg)?;
    let l1: Vec<usize> = input.landmarks.iter().map(|p| p[0] as usize).collect();
    let l2: Vec<usize> = input.landmarks.iter().map(|p| p[1] as usize).collect();
    let f1 = landmark_distances(input.mesh_1, input.basis_1, &l1)?;
    let f2 = landmark_distances(input.mesh_2, input.basis_2, &l2)?;
    let (_, p2p) = anchored_zoomout(
        c0.as_ref(),
        n1.phi.as_ref().subcols(0, k_final),
        n2.phi.as_ref().subcols(0, k_final),
        f1.as_ref(),
        f2.as_ref(),
        input.landmarks,
        &AnchoredParams { k_final, step, feature_weight: weight, samples },
    )?;
    Ok(p2p)
}

fn swap(l: &[[u32; 2]]) -> Vec<[u32; 2]> {
    l.iter().map(|p| [p[1], p[0]]).collect()
}

fn scale_cols(m: &mut faer::Mat<f64>, s: f64) {
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            m[(i, j)] *= s;
        }
    }
}

/// WKS init → anchored ZoomOut both ways → cycle-consistent extra anchors →
/// anchored ZoomOut again with all anchors as features.
fn grow_spec(i: &Input<'_>, name: &str) -> Result<Vec<usize>> {
    use cqhb_apps::fmap::{AnchoredParams, anchored_zoomout};
    let kf = spec(name, "kf", 60.0) as usize;
    let w = spec(name, "w", 3.0);
    let extra = spec(name, "m", 40.0) as usize;
    let radius = spec(name, "r", 0.02);
    let w2 = spec(name, "w2", w);
    let cfg = WksCfg { k: 20, ..WKS_BASE };
    let ap = AnchoredParams { k_final: kf, step: 5, feature_weight: w, samples: 1500 };
    let (n1, n2, c12) = wks_fmap(i, &cfg)?;
    let rev = Input { mesh_1: i.mesh_2, mesh_2: i.mesh_1, basis_1: i.basis_2, basis_2: i.basis_1, landmarks: &swap(i.landmarks) };
    let (_, _, c21) = wks_fmap(&rev, &cfg)?;
    let l1: Vec<usize> = i.landmarks.iter().map(|p| p[0] as usize).collect();
    let l2: Vec<usize> = i.landmarks.iter().map(|p| p[1] as usize).collect();
    let f1 = landmark_distances(i.mesh_1, i.basis_1, &l1)?;
    let f2 = landmark_distances(i.mesh_2, i.basis_2, &l2)?;
    let (p1, p2) = (n1.phi.as_ref().subcols(0, kf), n2.phi.as_ref().subcols(0, kf));
    let (_, p2p_21) = anchored_zoomout(c12.as_ref(), p1, p2, f1.as_ref(), f2.as_ref(), i.landmarks, &ap)?;
    let (_, p2p_12) = anchored_zoomout(c21.as_ref(), p2, p1, f2.as_ref(), f1.as_ref(), &swap(i.landmarks), &ap)?;
    // cycle-consistent vertices of shape 2: y → x = p2p_21(y) → p2p_12(x) near y
    let pos2 = i.mesh_2.positions();
    let r = radius * i.basis_2.laplacian.mass.total().sqrt();
    let consistent: Vec<usize> = (0..i.basis_2.n())
        .filter(|&y| {
            let z = p2p_12[p2p_21[y]];
            let (a, b) = (pos2[y], pos2[z]);
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt() <= r
        })
        .collect();
    let mut anchors = i.landmarks.to_vec();
    if !consistent.is_empty() {
        let start = consistent[0];
        let picked = cqhb_apps::sample::farthest_points(pos2, &consistent, start, extra);
        anchors.extend(picked.into_iter().map(|y| [p2p_21[y] as u32, y as u32]));
    }
    let a1: Vec<usize> = anchors.iter().map(|p| p[0] as usize).collect();
    let a2: Vec<usize> = anchors.iter().map(|p| p[1] as usize).collect();
    let mut g1 = landmark_distances(i.mesh_1, i.basis_1, &a1)?;
    let mut g2 = landmark_distances(i.mesh_2, i.basis_2, &a2)?;
    // the same total weight as the landmark block: columns scaled by √(L/q)
    let s = (i.landmarks.len() as f64 / anchors.len() as f64).sqrt();
    scale_cols(&mut g1, s);
    scale_cols(&mut g2, s);
    let ap2 = AnchoredParams { feature_weight: w2, ..ap };
    let (_, p2p) = anchored_zoomout(c12.as_ref(), p1, p2, g1.as_ref(), g2.as_ref(), i.landmarks, &ap2)?;
    Ok(p2p)
}
