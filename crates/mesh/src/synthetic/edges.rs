//! Unique undirected edges of a triangle list, shared by subdivision and jitter.

/// The unique edges of a triangle list and, for every triangle side, which
/// edge it is.
///
/// An edge is an unordered pair of *distinct* vertices. The side of a
/// triangle that repeats a vertex (side `3–3` of `[3, 3, 7]`) is no edge and
/// maps to [`NO_EDGE`]. Side `k` of triangle `t` joins corners `k` and
/// `(k + 1) mod 3`, and is stored at `side_edge[3 t + k]`.
#[derive(Debug, Clone)]
pub(super) struct Edges {
    /// Endpoints `[a, b]` with `a < b`, sorted lexicographically.
    pub(super) endpoints: Vec<[u32; 2]>,
    /// Number of triangle sides on each edge (2 for an interior edge of a
    /// manifold, 1 on the boundary, more on a non-manifold edge).
    pub(super) side_count: Vec<u32>,
    /// Edge index of every triangle side, or [`NO_EDGE`].
    pub(super) side_edge: Vec<u32>,
}

/// Marks a triangle side whose two corners are the same vertex.
pub(super) const NO_EDGE: u32 = u32::MAX;

impl Edges {
    /// Finds the unique edges by sorting the `3 F` sides on their
    /// `(min, max)` key: `O(F log F)`, deterministic (no hashing), any
    /// non-manifoldness accepted.
    ///
    /// # Panics
    /// If there are `u32::MAX` or more unique edges, which needs more than
    /// 1.4 billion triangles.
    pub(super) fn new(triangles: &[[u32; 3]]) -> Edges {
        let mut keys: Vec<(u64, usize)> = Vec::with_capacity(3 * triangles.len());
        for (t, tri) in triangles.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                if a != b {
                    let (lo, hi) = if a < b { (a, b) } else { (b, a) };
                    keys.push(((u64::from(lo) << 32) | u64::from(hi), 3 * t + k));
                }
            }
        }
        // The pairs are all distinct (the side index is unique), so the
        // unstable sort is deterministic.
        keys.sort_unstable();

        let mut side_edge = vec![NO_EDGE; 3 * triangles.len()];
        let mut endpoints: Vec<[u32; 2]> = Vec::new();
        let mut side_count: Vec<u32> = Vec::new();
        let mut previous = None;
        for &(key, side) in &keys {
            if previous != Some(key) {
                endpoints.push([(key >> 32) as u32, key as u32]);
                side_count.push(0);
                previous = Some(key);
            }
            let e = endpoints.len() - 1;
            side_count[e] = side_count[e].saturating_add(1);
            side_edge[side] = u32::try_from(e).expect("fewer than u32::MAX unique edges");
        }
        Edges {
            endpoints,
            side_count,
            side_edge,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edges_of_two_triangles_and_a_degenerate_one() {
        let e = Edges::new(&[[0, 1, 2], [2, 1, 3], [3, 3, 0]]);
        assert_eq!(
            e.endpoints,
            vec![[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]]
        );
        assert_eq!(e.side_count, vec![1, 1, 2, 2, 1, 1]);
        // Triangle 2 = [3, 3, 0]: side 3–3 is no edge, sides 3–0 and 0–3 are edge [0, 3].
        assert_eq!(&e.side_edge[6..9], &[NO_EDGE, 2, 2]);
        assert_eq!(&e.side_edge[0..3], &[0, 3, 1]);
    }
}
