//! Graph nested-dissection ordering of a symmetric sparsity pattern, an
//! alternative to faer's AMD for the $LDL^\top$ of $A - \sigma B$.
//!
//! The ordering sees only the graph of the pattern (vertices $0..n$, an edge
//! $\{i, j\}$ for every off-diagonal entry, either triangle); it knows nothing
//! about meshes.
//!
//! # Algorithm
//!
//! Nested dissection (George 1973): find a small vertex separator $S$ that
//! splits the graph into two parts $P_1$, $P_2$ with no edge between them,
//! number $P_1$ first, then $P_2$, then $S$ last, and recurse on $P_1$ and
//! $P_2$. Eliminating $P_1$ creates no fill in $P_2$, so the fill is confined
//! to the separators' (dense) blocks. Parts of at most
//! [`NestedDissectionParams::leaf_size`] vertices are ordered by minimum
//! degree (faer's AMD on the induced subgraph), which beats dissection at
//! the bottom of the tree. The recursion is iterative (an explicit stack of
//! parts), so its depth is bounded by memory, not by the call stack; a part
//! that is disconnected is split into its connected components first (no
//! separator needed), small components (isolated vertices included) are
//! grouped into one AMD call, and a part that no separator splits (a clique,
//! say) is ordered by AMD as a whole.
//!
//! Separators ([`SeparatorMethod`]):
//!
//! - [`SeparatorMethod::Multilevel`] (the default), in the manner of METIS's
//!   `ometis` (Karypis & Kumar, *A fast and high quality multilevel scheme
//!   for partitioning irregular graphs*, SIAM J. Sci. Comput. 20, 1998):
//!   1. *coarsening* by heavy-edge matching (vertices visited in a seeded
//!      random order, coarse vertices carry the summed vertex and edge
//!      weights) down to [`NestedDissectionParams::coarsen_to`] vertices or
//!      until a matching shrinks the graph by less than 5 %;
//!   2. *initial bisection* of the coarsest graph by greedy graph growing
//!      (a region grown from a seed vertex, always taking the vertex that
//!      adds least to the edge cut, until it holds half the weight), from
//!      [`NestedDissectionParams::initial_tries`] seeded seeds; the boundary
//!      of the side with the lighter boundary becomes the vertex separator,
//!      which is refined (below), and the lightest separator is kept;
//!   3. *uncoarsening*: the separator is projected to each finer graph and
//!      refined there by a Fiduccia–Mattheyses-style vertex-separator
//!      refinement (Ashcraft & Liu, *Using domain decomposition to find
//!      graph bisectors*, BIT 37, 1997; METIS's `FM_2WayNodeRefine`):
//!      a separator vertex moves into one side and pulls its neighbours on
//!      the other side into the separator; the move with the largest
//!      decrease of the separator weight is taken (priority queues with
//!      lazy deletion), moved vertices are locked for the pass, the balance
//!      constraint (each side at most
//!      $(1 + \epsilon)/2$ of the weight, $\epsilon$ =
//!      [`NestedDissectionParams::imbalance_percent`]/100) is kept, and the
//!      pass is rolled back to its lightest separator.
//! - [`SeparatorMethod::LevelStructure`]: George & Liu's automatic nested
//!   dissection (*Computer Solution of Large Sparse Positive Definite
//!   Systems*, 1981, §8.2): the middle level of a breadth-first level
//!   structure rooted at a pseudo-peripheral vertex, thinned (a separator
//!   vertex with no neighbour beyond its level moves to the near side).
//!
//! Deterministic: the only randomness is a SplitMix64 stream seeded by
//! [`NestedDissectionParams::seed`].
//!
//! # Why it is not the default
//!
//! On icospheres the factor is 11–27 % shorter than AMD's, on real meshes
//! 20–33 % longer, and computing the ordering costs about six times AMD
//! with its symbolic analysis, more than the shorter factor saves in a
//! full eigensolve; no tuning of the parameters closed the gap on real
//! meshes. So AMD stays the default and this module is compiled only with
//! the `nested-dissection` feature. Measurements:
//! `docs/PERFORMANCE.md`.

use std::collections::BinaryHeap;

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::SymbolicSparseColMatRef;
use faer::sparse::linalg::amd;

use crate::error::EigenError;
use crate::rng::SplitMix64;

/// How [`nested_dissection`] finds a vertex separator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SeparatorMethod {
    /// Multilevel: heavy-edge-matching coarsening, greedy graph-growing
    /// bisection of the coarsest graph, vertex-separator FM refinement while
    /// uncoarsening. The default.
    #[default]
    Multilevel,
    /// George–Liu: the middle level of a breadth-first level structure from
    /// a pseudo-peripheral vertex. A simple baseline.
    LevelStructure,
}

/// Parameters of [`nested_dissection`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NestedDissectionParams {
    /// Parts of at most this many vertices are ordered by AMD. Default 200.
    pub leaf_size: usize,
    /// How separators are found. Default [`SeparatorMethod::Multilevel`].
    pub method: SeparatorMethod,
    /// Multilevel: coarsen until at most this many vertices. Default 100.
    pub coarsen_to: usize,
    /// Multilevel: seeds of the greedy graph growing on the coarsest graph.
    /// Default 6.
    pub initial_tries: usize,
    /// Multilevel: independent multilevel bisections per part (different
    /// random matchings), the lightest separator kept. Default 1.
    pub separators: usize,
    /// Allowed imbalance $\epsilon$ in percent: each side holds at most
    /// $(100 + \epsilon)/200$ of the part's vertices. Default 20.
    pub imbalance_percent: usize,
    /// Seed of the random matching order and the growing seeds. Default 0.
    pub seed: u64,
}

impl Default for NestedDissectionParams {
    fn default() -> Self {
        NestedDissectionParams {
            leaf_size: 200,
            method: SeparatorMethod::Multilevel,
            coarsen_to: 100,
            initial_tries: 6,
            separators: 1,
            imbalance_percent: 20,
            seed: 0,
        }
    }
}

/// A weighted undirected graph in compressed rows (no self loops).
#[derive(Debug, Clone, Default)]
struct Graph {
    xadj: Vec<usize>,
    adj: Vec<usize>,
    ew: Vec<i64>,
    vw: Vec<i64>,
}

impl Graph {
    fn n(&self) -> usize {
        self.vw.len()
    }

    fn neighbors(&self, v: usize) -> impl Iterator<Item = (usize, i64)> + '_ {
        let r = self.xadj[v]..self.xadj[v + 1];
        self.adj[r.clone()]
            .iter()
            .copied()
            .zip(self.ew[r].iter().copied())
    }

    fn total_weight(&self) -> i64 {
        self.vw.iter().sum()
    }
}

/// The adjacency of the pattern: sorted, without duplicates or the diagonal,
/// symmetrized (an entry in either triangle makes an edge).
struct Adjacency {
    xadj: Vec<usize>,
    adj: Vec<usize>,
}

impl Adjacency {
    fn from_pattern(n: usize, col_ptr: &[usize], row_idx: &[usize]) -> Adjacency {
        let mut deg = vec![0usize; n + 1];
        for j in 0..n {
            for &i in &row_idx[col_ptr[j]..col_ptr[j + 1]] {
                if i != j {
                    deg[i] += 1;
                    deg[j] += 1;
                }
            }
        }
        let mut xadj = Vec::with_capacity(n + 1);
        let mut acc = 0;
        xadj.push(0);
        for d in &deg[..n] {
            acc += d;
            xadj.push(acc);
        }
        let mut fill = xadj.clone();
        let mut adj = vec![0usize; acc];
        for j in 0..n {
            for &i in &row_idx[col_ptr[j]..col_ptr[j + 1]] {
                if i != j {
                    adj[fill[i]] = j;
                    fill[i] += 1;
                    adj[fill[j]] = i;
                    fill[j] += 1;
                }
            }
        }
        // Sort and deduplicate each list, compacting in place.
        let mut out = 0;
        let mut new_xadj = Vec::with_capacity(n + 1);
        new_xadj.push(0);
        for v in 0..n {
            let (s, e) = (xadj[v], xadj[v + 1]);
            adj[s..e].sort_unstable();
            let mut last = usize::MAX;
            for k in s..e {
                let u = adj[k];
                if u != last {
                    adj[out] = u;
                    out += 1;
                    last = u;
                }
            }
            new_xadj.push(out);
        }
        adj.truncate(out);
        Adjacency {
            xadj: new_xadj,
            adj,
        }
    }

    fn neighbors(&self, v: usize) -> &[usize] {
        &self.adj[self.xadj[v]..self.xadj[v + 1]]
    }
}

/// A part of the graph still to be ordered: its vertices go to positions
/// `start..start + verts.len()`.
struct Task {
    verts: Vec<usize>,
    start: usize,
    /// Order by AMD without further dissection.
    leaf: bool,
}

/// A nested-dissection ordering of the symmetric pattern `col_ptr`/`row_idx`
/// ($n \times n$, compressed columns, either or both triangles, the diagonal
/// ignored): `perm(k)` is the vertex eliminated `k`-th (faer's forward
/// permutation).
///
/// # Errors
/// [`EigenError::InvalidPencil`] when the pattern is malformed (lengths,
/// decreasing column pointers, row indices out of range);
/// [`EigenError::Factorization`] when AMD on a leaf fails (memory).
pub fn nested_dissection(
    n: usize,
    col_ptr: &[usize],
    row_idx: &[usize],
    params: &NestedDissectionParams,
) -> Result<Vec<usize>, EigenError> {
    check_pattern(n, col_ptr, row_idx)?;
    let g = Adjacency::from_pattern(n, col_ptr, row_idx);
    let leaf_size = params.leaf_size.max(1);
    let mut perm = vec![usize::MAX; n];
    let mut local = vec![usize::MAX; n];
    let mut rng = SplitMix64::new(params.seed);
    let mut stack = vec![Task {
        verts: (0..n).collect(),
        start: 0,
        leaf: false,
    }];
    while let Some(task) = stack.pop() {
        let m = task.verts.len();
        if m == 0 {
            continue;
        }
        if task.leaf || m <= leaf_size {
            order_by_amd(&g, &task.verts, task.start, &mut local, &mut perm)?;
            continue;
        }
        let sub = induced(&g, &task.verts, &mut local);
        // Disconnected part: its components, no separator needed.
        let (ncomp, comp) = components(&sub);
        if ncomp > 1 {
            let mut members: Vec<Vec<usize>> = vec![Vec::new(); ncomp];
            for (i, &c) in comp.iter().enumerate() {
                members[c].push(task.verts[i]);
            }
            let mut start = task.start;
            let mut small = Vec::new();
            for verts in members {
                if verts.len() <= leaf_size {
                    small.extend(verts);
                } else {
                    let len = verts.len();
                    stack.push(Task {
                        verts,
                        start,
                        leaf: false,
                    });
                    start += len;
                }
            }
            if !small.is_empty() {
                stack.push(Task {
                    verts: small,
                    start,
                    leaf: true,
                });
            }
            continue;
        }
        let side = match params.method {
            SeparatorMethod::Multilevel => multilevel_separator(&sub, params, &mut rng),
            SeparatorMethod::LevelStructure => level_structure_separator(&sub),
        };
        let mut parts: [Vec<usize>; 3] = [Vec::new(), Vec::new(), Vec::new()];
        for (i, &s) in side.iter().enumerate() {
            parts[usize::from(s)].push(task.verts[i]);
        }
        if parts[0].is_empty() || parts[1].is_empty() {
            // No split (a clique, or a degenerate level structure).
            stack.push(Task {
                verts: task.verts,
                start: task.start,
                leaf: true,
            });
            continue;
        }
        let [p0, p1, sep] = parts;
        let s0 = task.start;
        let s1 = s0 + p0.len();
        let ss = s1 + p1.len();
        for (k, &v) in sep.iter().enumerate() {
            perm[ss + k] = v;
        }
        stack.push(Task {
            verts: p1,
            start: s1,
            leaf: false,
        });
        stack.push(Task {
            verts: p0,
            start: s0,
            leaf: false,
        });
    }
    Ok(perm)
}

/// The inverse of a permutation: `inv(perm(k)) = k`.
pub(crate) fn inverse(perm: &[usize]) -> Vec<usize> {
    let mut inv = vec![0; perm.len()];
    for (k, &p) in perm.iter().enumerate() {
        inv[p] = k;
    }
    inv
}

fn check_pattern(n: usize, col_ptr: &[usize], row_idx: &[usize]) -> Result<(), EigenError> {
    let bad = |m: &str| Err(EigenError::InvalidPencil(format!("nested dissection: {m}")));
    if col_ptr.len() != n + 1 || col_ptr.first() != Some(&0) {
        return bad("column pointers must have length n + 1 and start at 0");
    }
    if col_ptr.windows(2).any(|w| w[0] > w[1]) || col_ptr[n] > row_idx.len() {
        return bad("column pointers must be nondecreasing and within the row indices");
    }
    if row_idx[..col_ptr[n]].iter().any(|&i| i >= n) {
        return bad("row index out of range");
    }
    Ok(())
}

/// Orders `verts` by AMD on their induced subgraph into `perm(start..)`.
fn order_by_amd(
    g: &Adjacency,
    verts: &[usize],
    start: usize,
    local: &mut [usize],
    perm: &mut [usize],
) -> Result<(), EigenError> {
    let m = verts.len();
    if m <= 2 {
        perm[start..start + m].copy_from_slice(verts);
        return Ok(());
    }
    for (i, &v) in verts.iter().enumerate() {
        local[v] = i;
    }
    let mut col_ptr = Vec::with_capacity(m + 1);
    let mut row_idx = Vec::new();
    col_ptr.push(0);
    for &v in verts {
        let s = row_idx.len();
        for &u in g.neighbors(v) {
            if local[u] != usize::MAX {
                row_idx.push(local[u]);
            }
        }
        row_idx[s..].sort_unstable();
        col_ptr.push(row_idx.len());
    }
    for &v in verts {
        local[v] = usize::MAX;
    }
    let a = SymbolicSparseColMatRef::new_checked(m, m, &col_ptr, None, &row_idx);
    let mut fwd = vec![0usize; m];
    let mut inv = vec![0usize; m];
    let mut mem = MemBuffer::try_new(amd::order_scratch::<usize>(m, row_idx.len()))
        .map_err(|e| EigenError::Factorization(format!("AMD of a leaf: {e:?}")))?;
    amd::order(
        &mut fwd,
        &mut inv,
        a,
        amd::Control::default(),
        MemStack::new(&mut mem),
    )
    .map_err(|e| EigenError::Factorization(format!("AMD of a leaf: {e:?}")))?;
    for (k, &f) in fwd.iter().enumerate() {
        perm[start + k] = verts[f];
    }
    Ok(())
}

/// The subgraph induced by `verts` (local indices in the order of `verts`),
/// unit weights. `local` is all `usize::MAX` on entry and on exit.
fn induced(g: &Adjacency, verts: &[usize], local: &mut [usize]) -> Graph {
    for (i, &v) in verts.iter().enumerate() {
        local[v] = i;
    }
    let mut xadj = Vec::with_capacity(verts.len() + 1);
    let mut adj = Vec::new();
    xadj.push(0);
    for &v in verts {
        for &u in g.neighbors(v) {
            if local[u] != usize::MAX {
                adj.push(local[u]);
            }
        }
        xadj.push(adj.len());
    }
    for &v in verts {
        local[v] = usize::MAX;
    }
    let ew = vec![1; adj.len()];
    Graph {
        xadj,
        adj,
        ew,
        vw: vec![1; verts.len()],
    }
}

/// Connected components: their number and each vertex's component.
fn components(g: &Graph) -> (usize, Vec<usize>) {
    let n = g.n();
    let mut comp = vec![usize::MAX; n];
    let mut queue = Vec::new();
    let mut nc = 0;
    for s in 0..n {
        if comp[s] != usize::MAX {
            continue;
        }
        comp[s] = nc;
        queue.clear();
        queue.push(s);
        let mut head = 0;
        while head < queue.len() {
            let v = queue[head];
            head += 1;
            for (u, _) in g.neighbors(v) {
                if comp[u] == usize::MAX {
                    comp[u] = nc;
                    queue.push(u);
                }
            }
        }
        nc += 1;
    }
    (nc, comp)
}

/// Breadth-first levels from `root` (of a connected graph): each vertex's
/// level and the number of levels.
fn bfs_levels(g: &Graph, root: usize, level: &mut [usize], queue: &mut Vec<usize>) -> usize {
    level.fill(usize::MAX);
    queue.clear();
    level[root] = 0;
    queue.push(root);
    let mut head = 0;
    let mut depth = 0;
    while head < queue.len() {
        let v = queue[head];
        head += 1;
        depth = depth.max(level[v]);
        for (u, _) in g.neighbors(v) {
            if level[u] == usize::MAX {
                level[u] = level[v] + 1;
                queue.push(u);
            }
        }
    }
    depth + 1
}

/// George–Liu: the middle level of the level structure from a
/// pseudo-peripheral vertex, thinned. Sides: 0, 1, separator 2.
fn level_structure_separator(g: &Graph) -> Vec<u8> {
    let n = g.n();
    let degree = |v: usize| g.xadj[v + 1] - g.xadj[v];
    let mut level = vec![usize::MAX; n];
    let mut queue = Vec::with_capacity(n);
    // Pseudo-peripheral vertex (Gibbs–Poole–Stockmeyer / George–Liu).
    let root = (0..n).min_by_key(|&v| degree(v)).unwrap_or(0);
    let mut depth = bfs_levels(g, root, &mut level, &mut queue);
    for _ in 0..8 {
        let last = depth - 1;
        let Some(cand) = (0..n)
            .filter(|&v| level[v] == last)
            .min_by_key(|&v| degree(v))
        else {
            break;
        };
        let mut level2 = vec![usize::MAX; n];
        let d2 = bfs_levels(g, cand, &mut level2, &mut queue);
        if d2 > depth {
            depth = d2;
            level = level2;
        } else {
            break;
        }
    }
    let mut count = vec![0usize; depth];
    for &l in &level {
        count[l] += 1;
    }
    let mut acc = 0;
    let mut mid = 0;
    for (l, &c) in count.iter().enumerate() {
        acc += c;
        if 2 * acc >= n {
            mid = l;
            break;
        }
    }
    let mut side: Vec<u8> = level
        .iter()
        .map(|&l| match l.cmp(&mid) {
            std::cmp::Ordering::Less => 0,
            std::cmp::Ordering::Equal => 2,
            std::cmp::Ordering::Greater => 1,
        })
        .collect();
    // Thinning: a separator vertex with no neighbour in side 1 joins side 0.
    for v in 0..n {
        if side[v] == 2 && g.neighbors(v).all(|(u, _)| side[u] != 1) {
            side[v] = 0;
        }
    }
    side
}

/// A uniformly random permutation of `0..n` (Fisher–Yates).
fn random_permutation(n: usize, rng: &mut SplitMix64) -> Vec<usize> {
    let mut p: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = (rng.next_u64() % (i as u64 + 1)) as usize;
        p.swap(i, j);
    }
    p
}

/// Heavy-edge matching: the coarse vertex of each vertex and the number of
/// coarse vertices; members of coarse vertex `c` are `pairs(c)`.
fn heavy_edge_matching(
    g: &Graph,
    max_vw: i64,
    rng: &mut SplitMix64,
) -> (Vec<usize>, Vec<(usize, usize)>) {
    let n = g.n();
    let mut mate = vec![usize::MAX; n];
    for v in random_permutation(n, rng) {
        if mate[v] != usize::MAX {
            continue;
        }
        let mut best = v;
        let mut best_w = 0;
        for (u, w) in g.neighbors(v) {
            if mate[u] == usize::MAX && u != v && g.vw[u] + g.vw[v] <= max_vw && w > best_w {
                best = u;
                best_w = w;
            }
        }
        mate[v] = best;
        mate[best] = v;
    }
    let mut cmap = vec![usize::MAX; n];
    let mut pairs = Vec::with_capacity(n / 2 + 1);
    for v in 0..n {
        if cmap[v] == usize::MAX {
            let c = pairs.len();
            cmap[v] = c;
            cmap[mate[v]] = c;
            pairs.push((v, mate[v]));
        }
    }
    (cmap, pairs)
}

/// The coarse graph of a matching.
fn contract(g: &Graph, cmap: &[usize], pairs: &[(usize, usize)]) -> Graph {
    let nc = pairs.len();
    let mut xadj = Vec::with_capacity(nc + 1);
    let mut adj = Vec::with_capacity(g.adj.len());
    let mut ew = Vec::with_capacity(g.adj.len());
    let mut vw = Vec::with_capacity(nc);
    let mut pos = vec![usize::MAX; nc];
    xadj.push(0);
    for (c, &(a, b)) in pairs.iter().enumerate() {
        let start = adj.len();
        let mut w = g.vw[a];
        let both = [a, b];
        let members = if a == b { &both[..1] } else { &both[..] };
        if a != b {
            w += g.vw[b];
        }
        for &x in members {
            for (u, e) in g.neighbors(x) {
                let cu = cmap[u];
                if cu == c {
                    continue;
                }
                if pos[cu] != usize::MAX && pos[cu] >= start {
                    ew[pos[cu]] += e;
                } else {
                    pos[cu] = adj.len();
                    adj.push(cu);
                    ew.push(e);
                }
            }
        }
        vw.push(w);
        xadj.push(adj.len());
    }
    Graph { xadj, adj, ew, vw }
}

/// Greedy graph growing from `seed`: side 0 is grown (least cut increase
/// first) until it holds half the weight; the rest is side 1.
fn grow_bisection(g: &Graph, seed: usize) -> Vec<u8> {
    let n = g.n();
    let half = g.total_weight() / 2;
    let mut side = vec![1u8; n];
    // gain(v) = weight of edges to side 0 minus weight of edges to side 1:
    // the decrease of the cut when v joins side 0.
    let mut gain: Vec<i64> = (0..n)
        .map(|v| -g.neighbors(v).map(|(_, w)| w).sum::<i64>())
        .collect();
    let mut heap = BinaryHeap::new();
    heap.push((gain[seed], seed));
    let mut w0 = 0;
    let mut next = 0;
    while w0 < half {
        let v = loop {
            match heap.pop() {
                Some((gv, v)) if side[v] == 1 && gain[v] == gv => break Some(v),
                Some(_) => {}
                None => {
                    // The region's component is exhausted: a new seed.
                    while next < n && side[next] != 1 {
                        next += 1;
                    }
                    break (next < n).then_some(next);
                }
            }
        };
        let Some(v) = v else { break };
        side[v] = 0;
        w0 += g.vw[v];
        for (u, w) in g.neighbors(v) {
            if side[u] == 1 {
                gain[u] += 2 * w;
                heap.push((gain[u], u));
            }
        }
    }
    side
}

/// Turns a two-way partition into a vertex separator: the boundary of the
/// side whose boundary is lighter becomes side 2.
fn edge_to_vertex_separator(g: &Graph, side: &mut [u8]) {
    let n = g.n();
    let mut bw = [0i64; 2];
    let on_boundary = |v: usize, side: &[u8]| g.neighbors(v).any(|(u, _)| side[u] != side[v]);
    for v in 0..n {
        if on_boundary(v, side) {
            bw[usize::from(side[v])] += g.vw[v];
        }
    }
    let s = if bw[0] <= bw[1] { 0 } else { 1 };
    let marked: Vec<usize> = (0..n)
        .filter(|&v| side[v] == s && on_boundary(v, side))
        .collect();
    for v in marked {
        side[v] = 2;
    }
}

/// Part weights (side 0, side 1, separator).
fn part_weights(g: &Graph, side: &[u8]) -> [i64; 3] {
    let mut pw = [0i64; 3];
    for (v, &s) in side.iter().enumerate() {
        pw[usize::from(s)] += g.vw[v];
    }
    pw
}

/// Fiduccia–Mattheyses refinement of a vertex separator (side 2) under the
/// balance constraint `max_side`; at most `passes` passes.
fn refine_separator(g: &Graph, side: &mut [u8], max_side: i64, passes: usize) {
    let n = g.n();
    let mut pw = part_weights(g, side);
    let mut gain = [vec![0i64; n], vec![0i64; n]];
    let mut locked = vec![usize::MAX; n];
    let mut log: Vec<(usize, u8)> = Vec::new();
    let bad_limit = (n / 100).clamp(25, 200);
    let gain_into = |v: usize, to: usize, side: &[u8]| {
        let other = (1 - to) as u8;
        g.vw[v]
            - g.neighbors(v)
                .filter(|&(u, _)| side[u] == other)
                .map(|(u, _)| g.vw[u])
                .sum::<i64>()
    };
    // Separator vertices (a superset, filtered at each pass).
    let mut seps: Vec<usize> = (0..n).filter(|&v| side[v] == 2).collect();
    let mut seen = vec![usize::MAX; n];
    let mut heaps = [BinaryHeap::new(), BinaryHeap::new()];
    for pass in 0..passes {
        heaps[0].clear();
        heaps[1].clear();
        seps.retain(|&v| {
            let keep = side[v] == 2 && seen[v] != pass;
            seen[v] = pass;
            keep
        });
        for &v in &seps {
            for to in 0..2 {
                gain[to][v] = gain_into(v, to, side);
                heaps[to].push((gain[to][v], v));
            }
        }
        log.clear();
        let start_sep = pw[2];
        let mut best = (pw[2], (pw[0] - pw[1]).abs());
        let mut best_len = 0;
        let mut bad = 0;
        loop {
            // The best valid, feasible move into each side.
            let mut cand: [Option<(i64, usize)>; 2] = [None, None];
            for to in 0..2 {
                while let Some(&(gv, v)) = heaps[to].peek() {
                    if side[v] == 2 && locked[v] != pass && gain[to][v] == gv {
                        break;
                    }
                    heaps[to].pop();
                }
                if let Some(&(gv, v)) = heaps[to].peek()
                    && pw[to] + g.vw[v] <= max_side
                {
                    cand[to] = Some((gv, v));
                }
            }
            let to = match (cand[0], cand[1]) {
                (None, None) => break,
                (Some(_), None) => 0,
                (None, Some(_)) => 1,
                (Some((g0, _)), Some((g1, _))) => {
                    if g0 > g1 || (g0 == g1 && pw[0] <= pw[1]) {
                        0
                    } else {
                        1
                    }
                }
            };
            let Some((_, v)) = cand[to] else { break };
            heaps[to].pop();
            let other = 1 - to;
            log.push((v, 2));
            side[v] = to as u8;
            locked[v] = pass;
            pw[2] -= g.vw[v];
            pw[to] += g.vw[v];
            for (u, _) in g.neighbors(v) {
                let su = usize::from(side[u]);
                if su == 2 {
                    // Moving u to the other side would now pull v in.
                    gain[other][u] -= g.vw[v];
                    if locked[u] != pass {
                        heaps[other].push((gain[other][u], u));
                    }
                } else if su == other {
                    // u is pulled into the separator.
                    log.push((u, other as u8));
                    side[u] = 2;
                    pw[other] -= g.vw[u];
                    pw[2] += g.vw[u];
                    for (x, _) in g.neighbors(u) {
                        if side[x] == 2 && x != u {
                            gain[to][x] += g.vw[u];
                            if locked[x] != pass {
                                heaps[to].push((gain[to][x], x));
                            }
                        }
                    }
                    for t in 0..2 {
                        gain[t][u] = gain_into(u, t, side);
                        if locked[u] != pass {
                            heaps[t].push((gain[t][u], u));
                        }
                    }
                }
            }
            let now = (pw[2], (pw[0] - pw[1]).abs());
            if now < best {
                best = now;
                best_len = log.len();
                bad = 0;
            } else {
                bad += 1;
                if bad > bad_limit {
                    break;
                }
            }
        }
        seps.extend(log.iter().map(|&(x, _)| x));
        while log.len() > best_len {
            let Some((x, old)) = log.pop() else { break };
            pw[usize::from(side[x])] -= g.vw[x];
            side[x] = old;
            pw[usize::from(old)] += g.vw[x];
        }
        if pw[2] >= start_sep {
            break;
        }
    }
}

fn max_side_weight(total: i64, imbalance_percent: usize) -> i64 {
    let eps = i64::try_from(imbalance_percent)
        .unwrap_or(i64::MAX / 4)
        .min(1000);
    (total * (100 + eps) + 199) / 200
}

/// Multilevel vertex separator of a connected graph. Sides 0, 1,
/// separator 2.
fn multilevel_separator(g: &Graph, p: &NestedDissectionParams, rng: &mut SplitMix64) -> Vec<u8> {
    let mut best: Option<(i64, i64, Vec<u8>)> = None;
    for _ in 0..p.separators.max(1) {
        let side = multilevel_once(g, p, rng);
        let pw = part_weights(g, &side);
        let key = (pw[2], (pw[0] - pw[1]).abs());
        if best.as_ref().is_none_or(|b| key < (b.0, b.1)) {
            best = Some((key.0, key.1, side));
        }
    }
    best.map(|b| b.2).unwrap_or_default()
}

fn multilevel_once(g: &Graph, p: &NestedDissectionParams, rng: &mut SplitMix64) -> Vec<u8> {
    const PASSES: usize = 8;
    let total = g.total_weight();
    let max_side = max_side_weight(total, p.imbalance_percent);
    let coarsen_to = p.coarsen_to.max(8);
    let max_vw = (3 * total / (2 * coarsen_to as i64)).max(2);
    // Coarsening.
    let mut coarse: Vec<Graph> = Vec::new();
    let mut cmaps: Vec<Vec<usize>> = Vec::new();
    loop {
        let cur = coarse.last().unwrap_or(g);
        if cur.n() <= coarsen_to {
            break;
        }
        let (cmap, pairs) = heavy_edge_matching(cur, max_vw, rng);
        if 20 * pairs.len() > 19 * cur.n() {
            break;
        }
        let c = contract(cur, &cmap, &pairs);
        cmaps.push(cmap);
        coarse.push(c);
    }
    // Initial separator of the coarsest graph.
    let cg = coarse.last().unwrap_or(g);
    let nc = cg.n();
    let mut best: Option<((i64, i64), Vec<u8>)> = None;
    for _ in 0..p.initial_tries.max(1) {
        let seed = (rng.next_u64() % nc.max(1) as u64) as usize;
        let mut side = grow_bisection(cg, seed);
        edge_to_vertex_separator(cg, &mut side);
        refine_separator(cg, &mut side, max_side, PASSES);
        let pw = part_weights(cg, &side);
        let key = (pw[2], (pw[0] - pw[1]).abs());
        if best.as_ref().is_none_or(|b| key < b.0) {
            best = Some((key, side));
        }
    }
    let mut side = best.map(|b| b.1).unwrap_or_else(|| vec![0; nc]);
    // Uncoarsening with refinement.
    for level in (0..cmaps.len()).rev() {
        let fine = if level == 0 { g } else { &coarse[level - 1] };
        let cmap = &cmaps[level];
        let mut fs: Vec<u8> = cmap.iter().map(|&c| side[c]).collect();
        refine_separator(fine, &mut fs, max_side, PASSES);
        side = fs;
    }
    side
}

#[cfg(test)]
mod tests {
    use super::*;

    fn is_permutation(p: &[usize], n: usize) -> bool {
        let mut sorted = p.to_vec();
        sorted.sort_unstable();
        sorted.iter().copied().eq(0..n)
    }

    /// A `w × h` grid graph, both triangles with diagonal.
    fn grid(w: usize, h: usize) -> (usize, Vec<usize>, Vec<usize>) {
        let n = w * h;
        let mut col_ptr = vec![0];
        let mut row_idx = Vec::new();
        for j in 0..n {
            let (x, y) = (j % w, j / w);
            let mut rows = vec![j];
            if x > 0 {
                rows.push(j - 1);
            }
            if x + 1 < w {
                rows.push(j + 1);
            }
            if y > 0 {
                rows.push(j - w);
            }
            if y + 1 < h {
                rows.push(j + w);
            }
            rows.sort_unstable();
            row_idx.extend(rows);
            col_ptr.push(row_idx.len());
        }
        (n, col_ptr, row_idx)
    }

    #[test]
    fn grid_orders_are_permutations_and_separators_are_valid() {
        let (n, cp, ri) = grid(60, 50);
        for method in [SeparatorMethod::Multilevel, SeparatorMethod::LevelStructure] {
            let params = NestedDissectionParams {
                method,
                leaf_size: 16,
                ..Default::default()
            };
            let p = nested_dissection(n, &cp, &ri, &params).unwrap();
            assert!(is_permutation(&p, n));
        }
        // One multilevel separator of the grid: no edge between the sides,
        // about one grid line.
        let g = induced(
            &Adjacency::from_pattern(n, &cp, &ri),
            &(0..n).collect::<Vec<_>>(),
            &mut vec![usize::MAX; n],
        );
        let side = multilevel_separator(
            &g,
            &NestedDissectionParams::default(),
            &mut SplitMix64::new(1),
        );
        for v in 0..n {
            for (u, _) in g.neighbors(v) {
                assert!(!(side[v] == 0 && side[u] == 1), "edge {v}-{u} crosses");
            }
        }
        let pw = part_weights(&g, &side);
        assert!(pw[2] <= 60, "separator {pw:?}");
        assert!(pw[0].max(pw[1]) <= max_side_weight(3000, 20), "{pw:?}");
    }

    #[test]
    fn tiny_empty_and_isolated() {
        let params = NestedDissectionParams {
            leaf_size: 1,
            ..Default::default()
        };
        assert!(nested_dissection(0, &[0], &[], &params).unwrap().is_empty());
        // 5 isolated vertices (diagonal only).
        let p = nested_dissection(5, &[0, 1, 2, 3, 4, 5], &[0, 1, 2, 3, 4], &params).unwrap();
        assert!(is_permutation(&p, 5));
        // A triangle (clique: no separator splits it... it does, but tiny).
        let p = nested_dissection(3, &[0, 2, 4, 6], &[1, 2, 0, 2, 0, 1], &params).unwrap();
        assert!(is_permutation(&p, 3));
        // Malformed input.
        assert!(nested_dissection(2, &[0, 1], &[0], &params).is_err());
        assert!(nested_dissection(2, &[0, 1, 2], &[0, 5], &params).is_err());
    }

    #[test]
    fn large_leaves_and_cliques_give_permutations() {
        let (n, cp, ri) = grid(10, 10);
        let params = NestedDissectionParams {
            leaf_size: 1000,
            ..Default::default()
        };
        let p = nested_dissection(n, &cp, &ri, &params).unwrap();
        assert!(is_permutation(&p, n));
        // K_300: no separator splits it; AMD orders it.
        let m = 300;
        let mut col_ptr = vec![0];
        let mut row_idx = Vec::new();
        for _ in 0..m {
            row_idx.extend(0..m);
            col_ptr.push(row_idx.len());
        }
        let params = NestedDissectionParams {
            leaf_size: 8,
            ..Default::default()
        };
        let p = nested_dissection(m, &col_ptr, &row_idx, &params).unwrap();
        assert!(is_permutation(&p, m));
    }
}
