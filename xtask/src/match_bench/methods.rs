//! The matchers on the leaderboard, by name: each takes the two shapes with
//! their eigenbases and the landmark pairs, and returns `p2p_21`.

use anyhow::Result;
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
pub fn anchored(input: &Input<'_>, _: &str) -> Result<Vec<usize>> {
    let p = MatchParams::default();
    let kf = p.anchored.zoomout.k_final;
    let (b1, b2) = (truncated(input.basis_1, kf), truncated(input.basis_2, kf));
    Ok(match_meshes([input.mesh_1, input.mesh_2], &b1, &b2, input.landmarks, &p)?.p2p_21)
}

/// Every method, in the leaderboard's order.
pub const METHODS: &[Method] = &[
    Method {
        name: "anchored",
        about: "`cqhb match`'s default (`cqhb_apps::matching`, `MatchMethod::Anchored`): WKS + landmark WKS functional map at unit area (k = 20, descriptor commutativity, resolvent Laplacian mask), then ZoomOut 20 → 60 (step 5) with the geodesic distances from the landmarks appended to the embedding and the landmarks as hard constraints; no coupled bases",
        k_prime: 60,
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

pub fn find(name: &str) -> Option<&'static Method> {
    METHODS.iter().find(|m| m.name == name)
}
