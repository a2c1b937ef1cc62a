//! The matchers on the leaderboard, by name: each takes the two shapes with
//! their eigenbases and the landmark pairs, and returns `p2p_21`.

use anyhow::{Context, Result};
use cqhb_apps::SpectralBasis;
use cqhb_apps::matching::{MatchMethod, MatchParams, Refine, match_meshes, match_shapes};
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

fn with_params(input: &Input<'_>, k_prime: usize, params: &MatchParams) -> Result<Vec<usize>> {
    let (b1, b2) = (
        input.basis_1.truncated(k_prime),
        input.basis_2.truncated(k_prime),
    );
    Ok(match_shapes(&b1, &b2, input.landmarks, params)?.p2p_21)
}

pub fn eq19(input: &Input<'_>, _: &str) -> Result<Vec<usize>> {
    let p = MatchParams {
        method: MatchMethod::Coupled,
        ..MatchParams::default()
    };
    with_params(input, 40, &p)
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

/// `cqhb match`'s default, exactly as the CLI runs it.
pub fn anchored(input: &Input<'_>, name: &str) -> Result<Vec<usize>> {
    let mut p = MatchParams::default();
    // `anchored:key=value/…` overrides parameters (for scans).
    if let Some((_, spec)) = name.split_once(':') {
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
                other => anyhow::bail!("{name}: unknown parameter {other:?}"),
            }
        }
    }
    let kf = p.anchored.zoomout.k_final;
    anyhow::ensure!(
        kf <= K_PRIME,
        "{name}: kf above the {K_PRIME} eigenpairs computed"
    );
    let (b1, b2) = (input.basis_1.truncated(kf), input.basis_2.truncated(kf));
    Ok(match_meshes([input.mesh_1, input.mesh_2], &b1, &b2, input.landmarks, &p)?.p2p_21)
}

/// Every method, in the leaderboard's order.
pub const METHODS: &[Method] = &[
    Method {
        name: "anchored",
        about: "`cqhb match`'s default (`cqhb_apps::matching`, `MatchMethod::Anchored`): WKS + landmark WKS functional map at unit area (k = 20, descriptor commutativity, resolvent Laplacian mask), then ZoomOut 20 → 100 (step 5) with the geodesic distances from the landmarks appended to the embedding the landmarks as hard constraints, and each fit weighing the landmarks, the sampled matches and the descriptors' preservation alike; no coupled bases",
        k_prime: 100,
        run: anchored,
    },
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

/// A method by name; `anchored:key=value/…` is the default matcher with
/// parameters overridden (k, kf, step, samples, w, energies, dstep, alpha,
/// beta), for scans.
pub fn find(name: &str) -> Option<&'static Method> {
    if let Some(m) = METHODS.iter().find(|m| m.name == name) {
        return Some(m);
    }
    let (base, _) = name.split_once(':')?;
    let m = METHODS
        .iter()
        .find(|m| m.name == base && base == "anchored")?;
    Some(Box::leak(Box::new(Method {
        name: Box::leak(name.to_string().into_boxed_str()),
        about: "`anchored` with the parameters of its name",
        k_prime: K_PRIME,
        run: m.run,
    })))
}
