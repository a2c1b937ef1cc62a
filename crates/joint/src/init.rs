//! Starting points: the sign-fixing initialization of eq. 17, generalized to
//! a coupling graph.
//!
//! **Two shapes (eq. 17).** $A = I_{k'\times k}$ (the first $k$ columns of
//! $I_{k'}$) and $B = \operatorname{diag}(b_{11}, \dots, b_{kk})$ padded with
//! zero rows, with
//! $$b_{ii} = \begin{cases} +1 & \lVert P\phi_i - Q\psi_i\rVert \le \lVert P\phi_i + Q\psi_i\rVert \\ -1 & \text{otherwise,}\end{cases}$$
//! i.e. $b_{ii} = +1$ iff $\langle P\phi_i, Q\psi_i\rangle \ge 0$. The start
//! is decoupled but diagonalizing, with the sign flips of the eigenvectors
//! undone.
//!
//! **N shapes.** The coupling graph (shapes as vertices, [`Coupling`]s as
//! edges) is traversed breadth-first from the lowest-indexed shape of each
//! connected component ([`spanning_tree`]); a root gets $I_{k'\times k}$, every
//! other shape the signs of eq. 17 relative to its (already signed) parent:
//! $b_{ii} = +1$ iff $\langle (P\bar\Phi_{\text{parent}} A_{\text{parent}})_{:,i}, (Q\bar\Phi)_{:,i}\rangle \ge 0$.
//!
//! **Degenerate eigenspaces.** Signs cannot undo an arbitrary rotation
//! inside a repeated eigenvalue's eigenspace, and the off-diagonality
//! penalty is flat along such rotations, so a bad start inside the wrong
//! connected component of $O(m)$ (a reflection where a rotation is needed)
//! is a local minimum of the coupled problem. With a cluster tolerance
//! $\tau$, consecutive eigenvalues with $\lambda_{i+1} - \lambda_i \le
//! \tau\max_j|\lambda_j|$ (in any shape) form a cluster $C$, and the sign
//! of eq. 17 is replaced, per cluster, by the orthogonal Procrustes
//! solution $O_C = \operatorname{polar}\big((Q\bar\Phi)_{:,C}^\top
//! (P\bar\Phi_{\text{parent}})_{:,C}\,O_{\text{parent},C}\big)$, the best
//! rotation of the cluster. A singleton cluster gives exactly eq. 17's sign.
//! Each shape's start is the first $k$ columns of its block-diagonal
//! orthogonal $O_s$.

use faer::{Mat, MatRef};

use crate::coupled::{Coupling, ShapeSpectrum};

/// One vertex of the spanning forest of the coupling graph, in BFS order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TreeEdge {
    /// The shape.
    pub shape: usize,
    /// Its parent and the index of the coupling that joins them; `None` for
    /// the root of a connected component.
    pub parent: Option<(usize, usize)>,
}

/// A breadth-first spanning forest of the coupling graph over `n_shapes`
/// shapes: every shape once, parents before children, roots the
/// lowest-indexed shape of each component, edges taken in input order.
/// Coupling endpoints out of range are ignored.
pub fn spanning_tree(n_shapes: usize, couplings: &[Coupling]) -> Vec<TreeEdge> {
    let mut adjacency: Vec<Vec<(usize, usize)>> = vec![Vec::new(); n_shapes];
    for (e, c) in couplings.iter().enumerate() {
        if c.source < n_shapes && c.target < n_shapes && c.source != c.target {
            adjacency[c.source].push((c.target, e));
            adjacency[c.target].push((c.source, e));
        }
    }
    let mut seen = vec![false; n_shapes];
    let mut order = Vec::with_capacity(n_shapes);
    for root in 0..n_shapes {
        if seen[root] {
            continue;
        }
        seen[root] = true;
        let start = order.len();
        order.push(TreeEdge {
            shape: root,
            parent: None,
        });
        let mut head = start;
        while head < order.len() {
            let s = order[head].shape;
            head += 1;
            for &(t, e) in &adjacency[s] {
                if !seen[t] {
                    seen[t] = true;
                    order.push(TreeEdge {
                        shape: t,
                        parent: Some((s, e)),
                    });
                }
            }
        }
    }
    order
}

/// The rows of coupling `c` on the side of shape `shape`, and those of the other side.
pub(crate) fn sides(c: &Coupling, shape: usize) -> (MatRef<'_, f64>, MatRef<'_, f64>) {
    if c.source == shape {
        (c.rows_source.as_ref(), c.rows_target.as_ref())
    } else {
        (c.rows_target.as_ref(), c.rows_source.as_ref())
    }
}

/// The signs $b_{ii}$ of eq. 17: `+1.0` where column $i$ of `fixed`
/// ($P\bar\Phi A$, $l\times k$) and column $i$ of `rows` ($Q\bar\Psi$,
/// $l \times k'$) agree better than with one of them negated.
pub fn signs(fixed: MatRef<'_, f64>, rows: MatRef<'_, f64>) -> Vec<f64> {
    (0..fixed.ncols())
        .map(|i| {
            let dot: f64 = (0..fixed.nrows())
                .map(|r| fixed[(r, i)] * rows[(r, i)])
                .sum();
            if dot >= 0.0 { 1.0 } else { -1.0 }
        })
        .collect()
}

/// Clusters of indices $0..n$ of near-equal consecutive eigenvalues over
/// all shapes (see the module docs); `None` gives singletons (pure eq. 17).
fn clusters(
    shapes: &[ShapeSpectrum],
    n: usize,
    tolerance: Option<f64>,
) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let mut lo = 0;
    for i in 0..n {
        let joined = i + 1 < n
            && tolerance.is_some_and(|tol| {
                shapes.iter().any(|s| {
                    let scale = s.evals.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
                    s.evals.len() > i + 1 && s.evals[i + 1] - s.evals[i] <= tol * scale
                })
            });
        if !joined {
            out.push(lo..i + 1);
            lo = i + 1;
        }
    }
    out
}

/// The starting point of eq. 17 for every shape ($k'_s \times k$ each), with
/// Procrustes rotations inside clusters of near-equal eigenvalues when
/// `cluster_tolerance` is given (`None` is eq. 17 exactly).
///
/// Assumes validated input (see [`crate::couple`]).
pub fn sign_init(
    shapes: &[ShapeSpectrum],
    couplings: &[Coupling],
    k: usize,
    cluster_tolerance: Option<f64>,
) -> Vec<Mat<f64>> {
    let mut full: Vec<Mat<f64>> = shapes
        .iter()
        .map(|s| Mat::identity(s.k_prime(), s.k_prime()))
        .collect();
    for node in spanning_tree(shapes.len(), couplings) {
        let Some((parent, e)) = node.parent else {
            continue;
        };
        let (rows_parent, rows_child) = sides(&couplings[e], parent);
        let n = rows_parent.ncols().min(rows_child.ncols());
        let fixed = crate::kernels::linalg::mul(rows_parent, full[parent].as_ref());
        let child = &mut full[node.shape];
        for c in clusters(shapes, n, cluster_tolerance) {
            let f = fixed.as_ref().subcols(c.start, c.len());
            let r = rows_child.subcols(c.start, c.len());
            let block = if c.len() == 1 {
                Mat::from_fn(1, 1, |_, _| signs(f, r)[0])
            } else {
                match crate::procrustes::procrustes_fixed(f, r) {
                    Ok(b) => b,
                    // An SVD failure leaves the cluster unrotated, with signs.
                    Err(_) => {
                        let s = signs(f, r);
                        Mat::from_fn(c.len(), c.len(), |i, j| if i == j { s[j] } else { 0.0 })
                    }
                }
            };
            child
                .as_mut()
                .submatrix_mut(c.start, c.start, c.len(), c.len())
                .copy_from(block.as_ref());
        }
    }
    full.into_iter()
        .map(|o| o.subcols(0, k).to_owned())
        .collect()
}
