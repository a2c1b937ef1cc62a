//! The matchers on the leaderboard, by name: each takes the two shapes with
//! their eigenbases and the landmark pairs, and returns `p2p_21`.

use anyhow::{Context, Result};
use cqhb_apps::SpectralBasis;
use cqhb_apps::matching::{MatchMethod, MatchParams, Refine, match_meshes};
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
    /// Eigenpairs the method is given (and its share of the basis time).
    pub k_prime: usize,
    pub method: MatchMethod,
    pub refine: Refine,
}

/// `method` on `input`, with [`MatchParams`]' defaults otherwise, exactly
/// as the CLI runs it; a name `anchored:key=value/…` overrides the anchored
/// matcher's parameters (for scans).
pub fn run(m: &Method, input: &Input<'_>) -> Result<Vec<usize>> {
    let mut p = MatchParams {
        method: m.method,
        refine: m.refine,
        ..MatchParams::default()
    };
    if let Some((_, spec)) = m.name.split_once(':') {
        let name = m.name;
        for kv in spec.split('/') {
            let (key, value) = kv
                .split_once('=')
                .with_context(|| format!("{name}: key=value"))?;
            let v: f64 = value
                .parse()
                .with_context(|| format!("{name}: {value:?}"))?;
            let a = &mut p.anchored;
            match key {
                "k" => p.k = v as usize,
                "kf" => a.zoomout.k_final = v as usize,
                "step" => a.zoomout.step = v as usize,
                "samples" => a.zoomout.samples = v as usize,
                "w" => a.zoomout.feature_weight = v,
                "energies" => a.energies = v as usize,
                "dstep" => a.descriptor_step = v as usize,
                "alpha" => a.fmap.laplacian_commutativity = v,
                "beta" => a.fmap.descriptor_commutativity = v,
                "share" => a.zoomout.landmark_share = v,
                "dshare" => a.zoomout.descriptor_share = v,
                "tf" => a.distance_time_factor = v,
                "sshare" => a.signature_share = v,
                "oshare" => a.orientation_share = v,
                "aoshare" => p.auto.orientation_share = v,
                "rounds" => p.auto.rounds = v as usize,
                "nl" => p.auto.landmarks = v as usize,
                "ext" => p.auto.extremities = v as usize,
                other => anyhow::bail!("{name}: unknown parameter {other:?}"),
            }
        }
    }
    // the anchored matcher gets exactly the eigenpairs of its final map
    let k_prime = match m.method {
        MatchMethod::Anchored | MatchMethod::Auto => p.anchored.zoomout.k_final,
        _ => m.k_prime,
    };
    anyhow::ensure!(
        k_prime <= K_PRIME,
        "{}: {k_prime} eigenpairs, above the {K_PRIME} computed",
        m.name
    );
    let (b1, b2) = (
        input.basis_1.truncated(k_prime),
        input.basis_2.truncated(k_prime),
    );
    Ok(match_meshes([input.mesh_1, input.mesh_2], &b1, &b2, input.landmarks, &p)?.p2p_21)
}

/// Every method, in the leaderboard's order.
pub const METHODS: &[Method] = &[
    Method {
        name: "anchored",
        about: "`cqhb match`'s default (`cqhb_apps::matching`, `MatchMethod::Anchored`): WKS + landmark WKS functional map at unit area (k = 20, descriptor commutativity, resolvent Laplacian mask), then ZoomOut 20 → 100 (step 5) with the geodesic distances from the landmarks, the wave kernel signatures (at the distances' spread) and the orientations of pairs of distances (at twice it) appended to the embedding, the landmarks as hard constraints, and each fit weighing the landmarks, the sampled matches and the descriptors' preservation alike; no coupled bases",
        k_prime: K_PRIME,
        method: MatchMethod::Anchored,
        refine: Refine::None,
    },
    Method {
        name: "auto",
        about: "no landmarks (`MatchMethod::Auto`, `cqhb match --auto`): two seeds — a WKS functional map at unit area (k = 20) with the commutativity of multiplication and orientation operators (Ren et al. 2018) and its images of 10 spread vertices; the assignment of 6 geodesic extremities per shape that best preserves their distances, left and right by orientation — each refined by two rounds of `anchored`, the extremities' map kept when it keeps left and right and distorts the spread vertices' distances by less than ¾ as much; the ground-truth rows are not used",
        k_prime: K_PRIME,
        method: MatchMethod::Auto,
        refine: Refine::None,
    },
    Method {
        name: "eq19",
        about: "the paper's: coupled bases (k' = 40), diagonal map (eq. 19), landmark heat kernels",
        k_prime: 40,
        method: MatchMethod::Coupled,
        refine: Refine::None,
    },
    Method {
        name: "laplacian",
        about: "eq. 18 in the Laplacian eigenbasis, Laplacian + descriptor commutativity, landmark heat kernels",
        k_prime: 40,
        method: MatchMethod::Laplacian,
        refine: Refine::None,
    },
    Method {
        name: "coupled-full",
        about: "eq. 18 in coupled bases, descriptor commutativity, landmark heat kernels",
        k_prime: 40,
        method: MatchMethod::CoupledFull,
        refine: Refine::None,
    },
    Method {
        name: "laplacian+zoomout",
        about: "`laplacian`, then ZoomOut 20 → 60",
        k_prime: 60,
        method: MatchMethod::Laplacian,
        refine: Refine::ZoomOut,
    },
];

/// A method by name; `anchored:key=value/…` is the default matcher with
/// parameters overridden (k, kf, step, samples, w, energies, dstep, alpha,
/// beta, share, dshare, tf), for scans.
pub fn find(name: &str) -> Option<&'static Method> {
    if let Some(m) = METHODS.iter().find(|m| m.name == name) {
        return Some(m);
    }
    let (base, _) = name.split_once(':')?;
    let m = METHODS.iter().find(|m| {
        m.name == base && matches!(m.method, MatchMethod::Anchored | MatchMethod::Auto)
    })?;
    Some(Box::leak(Box::new(Method {
        name: Box::leak(name.to_string().into_boxed_str()),
        about: "`anchored` or `auto` with the parameters of its name",
        ..*m
    })))
}
