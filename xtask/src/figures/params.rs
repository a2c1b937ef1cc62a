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
