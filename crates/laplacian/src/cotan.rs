//! Per-triangle geometry: stable cotangents from edge vectors or from edge
//! lengths, areas, and the mollification shift of Sharp & Crane.
//!
//! Corner $k$ of a triangle has angle $\theta_k$; the edge opposite it has
//! length $\ell_k$ (edge $k$ joins corners $k+1$ and $k+2$, indices mod 3).
//!
//! - From vectors: $\cot\theta_k = \dfrac{u \cdot v}{\lVert u \times v \rVert}$
//!   with $u, v$ the two edge vectors leaving corner $k$. The cross product is
//!   the same ($2A$) for the three corners; it is formed from the two
//!   *shortest* edges, which minimizes its absolute rounding error. No
//!   $x / \sqrt{1 - x^2}$ from a cosine appears anywhere: that loses all
//!   accuracy near $0°$ and $180°$.
//! - From lengths (mollified or intrinsic metrics): the law of cosines
//!   $\cot\theta_k = \dfrac{\ell_i^2 + \ell_j^2 - \ell_k^2}{4A}$ with the area
//!   from Kahan's rearrangement of Heron's formula, accurate for needle- and
//!   cap-shaped triangles.
//!
//! Both are dimensionless (invariant under uniform scaling). A zero area
//! gives infinite or NaN cotangents, which [`FaceGeometry::is_finite`]
//! detects; the assembly then reports the face instead of using them.

use cqhb_mesh::vec3::{cross, dot, norm, sub};

/// What the operators need of one triangle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaceGeometry {
    /// $\cot\theta_k$ at corner $k$ (dimensionless).
    pub cot: [f64; 3],
    /// $\ell_k^2$, squared length of the edge opposite corner $k$ (length²).
    pub sq_len: [f64; 3],
    /// Area $A$ (length²).
    pub area: f64,
}

impl FaceGeometry {
    /// Geometry of the triangle with corners `p`, from its edge vectors.
    #[inline]
    pub fn from_positions(p: [[f64; 3]; 3]) -> FaceGeometry {
        // e[k] is the edge opposite corner k, from corner k+1 to corner k+2.
        let e = [sub(p[2], p[1]), sub(p[0], p[2]), sub(p[1], p[0])];
        let sq_len = [dot(e[0], e[0]), dot(e[1], e[1]), dot(e[2], e[2])];
        // Cross product of the two shortest edges (they meet at the corner
        // opposite the longest one).
        let longest = if sq_len[0] >= sq_len[1] && sq_len[0] >= sq_len[2] {
            0
        } else if sq_len[1] >= sq_len[2] {
            1
        } else {
            2
        };
        let twice_area = norm(cross(e[(longest + 1) % 3], e[(longest + 2) % 3]));
        // At corner k the edges leaving it are e[k+2] and −e[k+1], so
        // u·v = −e[k+1]·e[k+2].
        let inv = 1.0 / twice_area;
        let cot = [
            -dot(e[1], e[2]) * inv,
            -dot(e[2], e[0]) * inv,
            -dot(e[0], e[1]) * inv,
        ];
        FaceGeometry {
            cot,
            sq_len,
            area: 0.5 * twice_area,
        }
    }

    /// Geometry of a triangle with edge lengths `len` (`len[k]` opposite
    /// corner `k`), from the law of cosines and Kahan's Heron formula.
    #[inline]
    pub fn from_lengths(len: [f64; 3]) -> FaceGeometry {
        let sq_len = [len[0] * len[0], len[1] * len[1], len[2] * len[2]];
        let area = heron_area(len[0], len[1], len[2]);
        let four_a = 4.0 * area;
        let cot = [
            (sq_len[1] + sq_len[2] - sq_len[0]) / four_a,
            (sq_len[2] + sq_len[0] - sq_len[1]) / four_a,
            (sq_len[0] + sq_len[1] - sq_len[2]) / four_a,
        ];
        FaceGeometry { cot, sq_len, area }
    }

    /// Whether the cotangents and the area are all finite.
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.cot.iter().all(|c| c.is_finite()) && self.area.is_finite()
    }

    /// The quality $q = 4\sqrt3 A / (\ell_0^2 + \ell_1^2 + \ell_2^2) \in [0, 1]$
    /// (1 for an equilateral triangle, 0 for a degenerate one; as
    /// [`cqhb_mesh::validate::triangle_quality`]).
    pub fn quality(&self) -> f64 {
        let s = self.sq_len[0] + self.sq_len[1] + self.sq_len[2];
        if s > 0.0 && self.area.is_finite() {
            (4.0 * 3f64.sqrt() * self.area / s).min(1.0)
        } else {
            0.0
        }
    }
}

/// Area of a triangle with side lengths `a, b, c`, by Kahan's stable form of
/// Heron's formula: with $a \ge b \ge c$,
/// $A = \frac14 \sqrt{(a + (b + c))(c - (a - b))(c + (a - b))(a + (b - c))}$.
///
/// Returns 0 when the lengths violate the triangle inequality (the product
/// under the root is negative) and NaN for NaN input.
pub fn heron_area(a: f64, b: f64, c: f64) -> f64 {
    let (mut a, mut b, mut c) = (a, b, c);
    if a < b {
        std::mem::swap(&mut a, &mut b);
    }
    if b < c {
        std::mem::swap(&mut b, &mut c);
    }
    if a < b {
        std::mem::swap(&mut a, &mut b);
    }
    let p = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c));
    if p > 0.0 {
        0.25 * p.sqrt()
    } else if p.is_nan() {
        f64::NAN
    } else {
        0.0
    }
}

/// Squared edge lengths $\ell_k^2$ (opposite corner $k$) of the triangle
/// with corners `p`: the very bits [`FaceGeometry::from_positions`] stores
/// in `sq_len`.
#[inline]
pub fn edge_sq_lengths(p: [[f64; 3]; 3]) -> [f64; 3] {
    let e = [sub(p[2], p[1]), sub(p[0], p[2]), sub(p[1], p[0])];
    [dot(e[0], e[0]), dot(e[1], e[1]), dot(e[2], e[2])]
}

/// Triangle-inequality margin $\min_k (\ell_i + \ell_j - \ell_k)$ of the
/// lengths `len` (0 for a degenerate triangle, negative for impossible
/// lengths).
pub fn triangle_margin(len: [f64; 3]) -> f64 {
    let longest = len[0].max(len[1]).max(len[2]);
    (len[0] + len[1] + len[2] - longest) - longest
}

/// The mollification shift $\delta = \max(0, \varepsilon \bar h - m)$ of
/// Sharp & Crane (2020, §4.5), for the smallest triangle-inequality margin
/// `min_margin` $= m$ over all faces, the mean edge length `mean_length`
/// $= \bar h$ and `epsilon` $= \varepsilon$. Adding $\delta$ to every edge
/// length gives every face a margin of at least $\varepsilon \bar h$.
pub fn mollify_delta(min_margin: f64, mean_length: f64, epsilon: f64) -> f64 {
    (epsilon * mean_length - min_margin).max(0.0)
}

/// Euclidean distance between two points (the same bits whichever comes first).
#[inline]
pub(crate) fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    norm(sub(a, b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn right_isosceles_triangle() {
        let g = FaceGeometry::from_positions([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
        assert_eq!(g.cot, [0.0, 1.0, 1.0]);
        assert_eq!(g.area, 0.5);
        assert_eq!(g.sq_len, [2.0, 1.0, 1.0]);
        let h = FaceGeometry::from_lengths([2f64.sqrt(), 1.0, 1.0]);
        for k in 0..3 {
            assert!((h.cot[k] - g.cot[k]).abs() < 1e-15);
        }
        assert!((h.area - 0.5).abs() < 1e-16);
    }

    #[test]
    fn vectors_and_lengths_agree_on_a_generic_triangle() {
        let p = [[0.1, -0.3, 0.7], [1.3, 0.2, -0.1], [0.4, 1.1, 0.5]];
        let g = FaceGeometry::from_positions(p);
        let len = [
            distance(p[1], p[2]),
            distance(p[2], p[0]),
            distance(p[0], p[1]),
        ];
        let h = FaceGeometry::from_lengths(len);
        for k in 0..3 {
            assert!((g.cot[k] - h.cot[k]).abs() < 1e-14, "{g:?} {h:?}");
            // Angles sum to π: cot via atan2 as an independent check.
            let u = sub(p[(k + 1) % 3], p[k]);
            let v = sub(p[(k + 2) % 3], p[k]);
            let angle = norm(cross(u, v)).atan2(dot(u, v));
            assert!((1.0 / angle.tan() - g.cot[k]).abs() < 1e-13);
        }
        assert!((g.area - h.area).abs() < 1e-15);
        assert!((g.quality() - h.quality()).abs() < 1e-15);
    }

    #[test]
    fn needle_triangle_is_accurate() {
        // A needle with a tiny angle: the cosine route 1/sqrt(1/cos² − 1)
        // loses everything here; the cross-product route does not.
        let eps = 1e-9;
        let g = FaceGeometry::from_positions([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, eps, 0.0]]);
        assert!(
            (g.cot[0] - 1.0 / eps).abs() / (1.0 / eps) < 1e-12,
            "{:?}",
            g.cot
        );
        assert_eq!(g.cot[1], 0.0);
        let h = FaceGeometry::from_lengths([eps, (1.0 + eps * eps).sqrt(), 1.0]);
        assert!(
            (h.cot[0] - 1.0 / eps).abs() / (1.0 / eps) < 1e-6,
            "{:?}",
            h.cot
        );
    }

    #[test]
    fn degenerate_triangles_are_detected() {
        let g = FaceGeometry::from_positions([[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]);
        assert!(!g.is_finite());
        assert_eq!(g.area, 0.0);
        assert_eq!(g.quality(), 0.0);
        let h = FaceGeometry::from_lengths([1.0, 2.0, 1.0]);
        assert!(!h.is_finite());
        assert_eq!(heron_area(1.0, 1.0, 3.0), 0.0);
        assert!(heron_area(f64::NAN, 1.0, 1.0).is_nan());
    }

    #[test]
    fn heron_margin_and_delta() {
        assert!((heron_area(3.0, 4.0, 5.0) - 6.0).abs() < 1e-15);
        assert!((heron_area(5.0, 3.0, 4.0) - 6.0).abs() < 1e-15);
        assert_eq!(triangle_margin([3.0, 4.0, 5.0]), 2.0);
        assert_eq!(triangle_margin([1.0, 1.0, 2.0]), 0.0);
        assert_eq!(mollify_delta(2.0, 1.0, 1e-6), 0.0);
        assert_eq!(mollify_delta(0.0, 2.0, 0.5), 1.0);
        // After the shift every margin is at least ε·h̄.
        let (eps, h) = (1e-6, 1.0);
        let d = mollify_delta(0.0, h, eps);
        assert!(triangle_margin([1.0 + d, 1.0 + d, 2.0 + d]) >= eps * h * (1.0 - 1e-9));
    }
}
