//! Sampling vertices of a shape.

/// Farthest-point sampling in the Euclidean metric of the embedding: starts
/// at `start`, then repeatedly takes the candidate farthest from everything
/// chosen so far (ties: the lowest index). Returns at most `count` distinct
/// vertex indices, `start` first (fewer when there are fewer distinct
/// candidates).
///
/// `O(count · candidates.len())`. Deterministic. Euclidean rather than
/// geodesic distance: for picking a few well-spread correspondences on a
/// shape this is what practitioners do (pyFM's `farthest_point_sampling`
/// defaults to Euclidean too); it only matters for shapes that fold onto
/// themselves.
///
/// # Panics
/// If `start` is not in `candidates` or a candidate is not a vertex of `positions`.
pub fn farthest_points(
    positions: &[[f64; 3]],
    candidates: &[usize],
    start: usize,
    count: usize,
) -> Vec<usize> {
    let count = count.min(candidates.len());
    let mut out = Vec::with_capacity(count);
    if count == 0 {
        return out;
    }
    assert!(
        candidates.contains(&start),
        "farthest_points: start not a candidate"
    );
    let dist2 = |a: usize, b: usize| {
        let (p, q) = (positions[a], positions[b]);
        (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)
    };
    let mut nearest: Vec<f64> = candidates.iter().map(|&c| dist2(c, start)).collect();
    out.push(start);
    while out.len() < count {
        let mut best = 0;
        for (i, d) in nearest.iter().enumerate() {
            if *d > nearest[best] {
                best = i;
            }
        }
        if nearest[best] == 0.0 {
            break; // every candidate coincides with a chosen one
        }
        let chosen = candidates[best];
        out.push(chosen);
        for (d, &c) in nearest.iter_mut().zip(candidates) {
            *d = d.min(dist2(c, chosen));
        }
    }
    out
}

/// A seeded random subset of `0..n` of size `min(count, n)`, ascending
/// (a Fisher–Yates shuffle by [`cqhb_mesh::synthetic::Rng`]); all of
/// `0..n` when `count >= n`. Deterministic.
pub fn random_subset(n: usize, count: usize, seed: u64) -> Vec<usize> {
    let mut all: Vec<usize> = (0..n).collect();
    if count < n {
        cqhb_mesh::synthetic::Rng::new(seed).shuffle(&mut all);
        all.truncate(count);
        all.sort_unstable();
    }
    all
}
