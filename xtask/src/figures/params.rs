//! The paper's parameters, in one place (Kovnatsky et al. 2013, §5 and the
//! figure captions; ../shared/paper/METHOD.md §5). Where the paper is
//! silent or used data we do not have, the substitute is stated.

/// Coupled functions per shape (Figs. 1, 2, 4, 7, 9: k = 20).
pub const K: usize = 20;
/// Eigenfunctions they are combined from (the paper does not state k'; 2k).
pub const K_PRIME: usize = 40;
/// Basis functions shown in Fig. 1 (φ₁ … φ₆).
pub const FIG1_FUNCTIONS: usize = 6;
/// Correspondences of the near-isometric pairs (Fig. 4: "40 points").
pub const NEAR_ISOMETRIC_POINTS: usize = 40;
/// Correspondences of the non-isometric pair of Fig. 4 (40 points).
pub const NON_ISOMETRIC_POINTS: usize = 40;
/// Correspondences among the four humanoids of Fig. 4 (25 points, k = 15).
pub const HUMANOID_POINTS: usize = 25;
/// k of the humanoids in Fig. 4.
pub const HUMANOID_K: usize = 15;
/// Correspondences per pair in the similarity matrix of Fig. 9 (25).
pub const SIMILARITY_POINTS: usize = 25;

/// The paper's numbers, for the table of docs/FIGURES.md.
pub mod paper {
    /// Fig. 4, near-isometric off/diag ratios (two elephant poses): 0.02 and 0.018.
    pub const FIG4_NEAR_ISOMETRIC: [f64; 2] = [0.02, 0.018];
    /// Fig. 4, non-isometric (elephant–horse): 0.44 and ~0.49.
    pub const FIG4_NON_ISOMETRIC: [f64; 2] = [0.44, 0.49];
    /// Fig. 4, four humanoids: 0.19, 0.28, … (the rest unreadable).
    pub const FIG4_HUMANOIDS: [f64; 2] = [0.19, 0.28];
}

/// Fig. 7: correspondences given to each method (the paper: p = 25 regions).
pub const FIG7_POINTS: usize = 25;
/// Fig. 7: eigenpairs computed (ZoomOut's final size).
pub const FIG7_K_FINAL: usize = 60;
/// Fig. 3: transferred coefficients (the paper: 6), starting after the constant.
pub const POSE_COEFFICIENTS: usize = 6;
/// Fig. 5: correspondence errors, as fractions of the geodesic diameter.
pub const FIG5_ERRORS: [f64; 5] = [0.0, 0.01, 0.03, 0.06, 0.15];
/// Fig. 5: coupling points (the paper: 10).
pub const FIG5_POINTS: usize = 10;

pub mod paper_fig5 {
    /// The paper's ratios of the first shape at 1, 3, 6, 15 % error.
    pub const RATIOS: [f64; 4] = [0.065, 0.073, 0.092, 0.152];
}

/// Where the paper reports a number, ours agrees when it is within this
/// factor of it (either way): the same order of magnitude and trend, not
/// the same value — our μ is normalized, the paper's is unstated.
pub const PAPER_FACTOR: f64 = 2.0;
/// Two functions "agree" (Figs. 1, 6) and two displacement fields point
/// the same way (Fig. 8) when their correlation over corresponding
/// vertices is at least this: the one explains at least r² = 64 % of the
/// other's variance.
pub const AGREEMENT: f64 = 0.8;
/// A "clear" class structure (Fig. 9): mean average precision of the
/// class retrieval at least this (1 when every shape ranks its whole class
/// before any other shape).
pub const RETRIEVAL_MAP: f64 = 0.9;
/// A figure's improvement "works" (Figs. 2, 3) when the coupled measure is
/// at most this fraction of the Laplacian-basis one.
pub const IMPROVEMENT: f64 = 0.5;
/// Shape-DNA (Fig. 9's reference): eigenvalues in the signature after the
/// zero one (Reuter et al. 2006 use the first few tens).
pub const SHAPE_DNA_EIGENVALUES: usize = 20;
