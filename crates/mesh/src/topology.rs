//! Combinatorial structure of a [`TriMesh`]: edges, boundary, components,
//! Euler characteristic, genus and manifoldness.
//!
//! Everything is computed by sorting (no hashing), in `O(F log F)`, once, by
//! [`Topology::new`]. Triangles that repeat a vertex contribute only their
//! proper edges (`[3, 3, 7]` contributes the edge 3–7 twice, from both
//! sides).

use crate::trimesh::TriMesh;

/// Edge and vertex structure of a mesh.
///
/// Edges are undirected, stored as `[i, j]` with `i < j`, sorted
/// lexicographically; `edge_face_count[e]` is the number of triangle sides
/// lying on edge `e`. An edge is a *boundary* edge with one, *interior* with
/// two and *non-manifold* with three or more.
#[derive(Debug, Clone)]
pub struct Topology {
    n_vertices: usize,
    edges: Vec<[u32; 2]>,
    edge_face_count: Vec<u32>,
    /// Per edge: whether the two sides of an interior edge run in opposite
    /// directions (consistent orientation). `true` for non-interior edges.
    edge_consistent: Vec<bool>,
    /// Closed boundary loops (see [`Topology::boundary_loops`]).
    boundary_loops: Vec<Vec<u32>>,
    vertex_component: Vec<Option<u32>>,
    n_components: usize,
    referenced: Vec<bool>,
    nonmanifold_vertices: Vec<u32>,
}

impl Topology {
    /// Computes the structure of `mesh`.
    pub fn new(mesh: &TriMesh) -> Self {
        let n = mesh.n_vertices();
        // Every proper triangle side: (min, max, triangle, forward) where forward = (from < to).
        let mut sides: Vec<(u32, u32, u32, bool)> = Vec::with_capacity(3 * mesh.n_triangles());
        for (t, tri) in mesh.triangles().iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                if a != b {
                    sides.push((a.min(b), a.max(b), t as u32, a < b));
                }
            }
        }
        sides.sort_unstable();
        let mut edges = Vec::new();
        let mut edge_face_count = Vec::new();
        let mut edge_consistent = Vec::new();
        let mut boundary_half_edges = Vec::new();
        let mut start = 0;
        while start < sides.len() {
            let (i, j, _, fwd) = sides[start];
            let mut end = start + 1;
            while end < sides.len() && sides[end].0 == i && sides[end].1 == j {
                end += 1;
            }
            let count = end - start;
            edges.push([i, j]);
            edge_face_count.push(count as u32);
            edge_consistent.push(count != 2 || sides[start].3 != sides[start + 1].3);
            if count == 1 {
                boundary_half_edges.push(if fwd { [i, j] } else { [j, i] });
            }
            start = end;
        }

        // Components by union-find over triangle sides.
        let mut uf = UnionFind::new(n);
        let mut referenced = vec![false; n];
        for tri in mesh.triangles() {
            for &v in tri {
                referenced[v as usize] = true;
            }
            uf.union(tri[0], tri[1]);
            uf.union(tri[1], tri[2]);
        }
        let mut label_of_root = vec![u32::MAX; n];
        let mut vertex_component = vec![None; n];
        let mut n_components = 0u32;
        for v in 0..n {
            if !referenced[v] {
                continue;
            }
            let r = uf.find(v as u32) as usize;
            if label_of_root[r] == u32::MAX {
                label_of_root[r] = n_components;
                n_components += 1;
            }
            vertex_component[v] = Some(label_of_root[r]);
        }

        let nonmanifold_vertices = find_nonmanifold_vertices(mesh);
        Topology {
            n_vertices: n,
            edges,
            edge_face_count,
            edge_consistent,
            boundary_loops: chain_boundary_loops(&boundary_half_edges),
            vertex_component,
            n_components: n_components as usize,
            referenced,
            nonmanifold_vertices,
        }
    }

    /// Unique undirected edges `[i, j]`, `i < j`, sorted.
    pub fn edges(&self) -> &[[u32; 2]] {
        &self.edges
    }

    /// Number of triangle sides on each edge of [`edges`](Self::edges).
    pub fn edge_face_counts(&self) -> &[u32] {
        &self.edge_face_count
    }

    /// Edges with exactly one triangle.
    pub fn boundary_edges(&self) -> Vec<[u32; 2]> {
        self.edges_where(|e| self.edge_face_count[e] == 1)
    }

    /// Edges with three or more triangles.
    pub fn nonmanifold_edges(&self) -> Vec<[u32; 2]> {
        self.edges_where(|e| self.edge_face_count[e] > 2)
    }

    /// Interior edges whose two triangles traverse them in the same direction
    /// (the triangles disagree on orientation).
    pub fn inconsistent_edges(&self) -> Vec<[u32; 2]> {
        self.edges_where(|e| !self.edge_consistent[e])
    }

    fn edges_where(&self, keep: impl Fn(usize) -> bool) -> Vec<[u32; 2]> {
        (0..self.edges.len())
            .filter(|&e| keep(e))
            .map(|e| self.edges[e])
            .collect()
    }

    /// Vertices where two or more fans of triangles meet only at the vertex
    /// ("bow-ties"): the triangles around the vertex do not form one
    /// connected fan through shared edges.
    pub fn nonmanifold_vertices(&self) -> &[u32] {
        &self.nonmanifold_vertices
    }

    /// Vertices that no triangle uses.
    pub fn unreferenced_vertices(&self) -> Vec<u32> {
        (0..self.n_vertices as u32)
            .filter(|&v| !self.referenced[v as usize])
            .collect()
    }

    /// Number of vertices some triangle uses.
    pub fn n_referenced_vertices(&self) -> usize {
        self.referenced.iter().filter(|&&r| r).count()
    }

    /// Number of connected components (through shared vertices; unreferenced vertices not counted).
    pub fn n_components(&self) -> usize {
        self.n_components
    }

    /// Component label of each vertex, `0..n_components()`, numbered in order
    /// of their lowest vertex; `None` for an unreferenced vertex.
    pub fn vertex_components(&self) -> &[Option<u32>] {
        &self.vertex_component
    }

    /// Closed boundary loops, each a vertex sequence in the orientation of its
    /// triangles (for a consistently oriented manifold mesh, the surface lies
    /// to the left). At non-manifold boundary vertices (more than two boundary
    /// edges meet) the walk takes the lowest unused continuation; an open
    /// chain that cannot be closed is still returned as one sequence.
    pub fn boundary_loops(&self) -> &[Vec<u32>] {
        &self.boundary_loops
    }

    /// `V − E + F`, counting referenced vertices, unique edges and all triangles.
    pub fn euler_characteristic(&self, n_triangles: usize) -> i64 {
        self.n_referenced_vertices() as i64 - self.edges.len() as i64 + n_triangles as i64
    }

    /// Whether every edge has one or two triangles and every vertex one fan.
    pub fn is_manifold(&self) -> bool {
        self.edge_face_count.iter().all(|&c| c <= 2) && self.nonmanifold_vertices.is_empty()
    }

    /// Whether the mesh is manifold and every interior edge is traversed in
    /// opposite directions by its two triangles.
    pub fn is_consistently_oriented(&self) -> bool {
        self.is_manifold() && self.edge_consistent.iter().all(|&c| c)
    }

    /// Total genus `g = Σ_c g_c` from `χ = 2c − 2g − b` (c components, b
    /// boundary loops), for a consistently oriented manifold mesh; `None`
    /// otherwise (the formula does not hold there).
    pub fn genus(&self, n_triangles: usize) -> Option<u32> {
        if !self.is_consistently_oriented() {
            return None;
        }
        let b = self.boundary_loops.len() as i64;
        let twice_g = 2 * self.n_components as i64 - b - self.euler_characteristic(n_triangles);
        if twice_g < 0 || twice_g % 2 != 0 {
            return None;
        }
        u32::try_from(twice_g / 2).ok()
    }
}

/// Chains directed boundary half-edges into loops (see [`Topology::boundary_loops`]).
fn chain_boundary_loops(h: &[[u32; 2]]) -> Vec<Vec<u32>> {
    // CSR of boundary half-edges by their start vertex, plus an undirected fallback.
    let mut adj: Vec<(u32, u32, usize)> = Vec::with_capacity(2 * h.len());
    for (k, &[a, b]) in h.iter().enumerate() {
        adj.push((a, b, k));
        adj.push((b, a, k));
    }
    adj.sort_unstable();
    let mut used = vec![false; h.len()];
    let mut loops = Vec::new();
    for k0 in 0..h.len() {
        if used[k0] {
            continue;
        }
        used[k0] = true;
        let [start, mut cur] = h[k0];
        let mut lp = vec![start];
        while cur != start {
            lp.push(cur);
            // Prefer an unused half-edge leaving `cur` in its own direction.
            let lo = adj.partition_point(|&(a, _, _)| a < cur);
            let hi = adj.partition_point(|&(a, _, _)| a <= cur);
            let cand = adj[lo..hi]
                .iter()
                .filter(|&&(_, _, k)| !used[k])
                .min_by_key(|&&(_, _, k)| (h[k][0] != cur, k));
            match cand {
                Some(&(_, b, k)) => {
                    used[k] = true;
                    cur = b;
                }
                None => break,
            }
        }
        loops.push(lp);
    }
    loops
}

fn find_nonmanifold_vertices(mesh: &TriMesh) -> Vec<u32> {
    // For every vertex, the triangles around it as (vertex, other1, other2) corners.
    let mut corners: Vec<(u32, u32, u32)> = Vec::with_capacity(3 * mesh.n_triangles());
    for tri in mesh.triangles() {
        if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
            continue;
        }
        for k in 0..3 {
            corners.push((tri[k], tri[(k + 1) % 3], tri[(k + 2) % 3]));
        }
    }
    corners.sort_unstable();
    let mut out = Vec::new();
    let mut links: Vec<(u32, usize)> = Vec::new();
    let mut start = 0;
    while start < corners.len() {
        let v = corners[start].0;
        let mut end = start + 1;
        while end < corners.len() && corners[end].0 == v {
            end += 1;
        }
        let fan = &corners[start..end];
        if fan.len() > 1 {
            // Triangles around v are connected when they share a neighbour (an edge through v).
            links.clear();
            for (local, &(_, a, b)) in fan.iter().enumerate() {
                links.push((a, local));
                links.push((b, local));
            }
            links.sort_unstable();
            let mut uf = UnionFind::new(fan.len());
            for w in links.windows(2) {
                if w[0].0 == w[1].0 {
                    uf.union(w[0].1 as u32, w[1].1 as u32);
                }
            }
            let root = uf.find(0);
            if (1..fan.len() as u32).any(|i| uf.find(i) != root) {
                out.push(v);
            }
        }
        start = end;
    }
    out
}

/// Disjoint sets with path halving and union by size.
#[derive(Debug)]
struct UnionFind {
    parent: Vec<u32>,
    size: Vec<u32>,
}

impl UnionFind {
    fn new(n: usize) -> Self {
        UnionFind {
            parent: (0..n as u32).collect(),
            size: vec![1; n],
        }
    }

    fn find(&mut self, mut x: u32) -> u32 {
        while self.parent[x as usize] != x {
            let p = self.parent[x as usize];
            self.parent[x as usize] = self.parent[p as usize];
            x = p;
        }
        x
    }

    fn union(&mut self, a: u32, b: u32) {
        let (mut ra, mut rb) = (self.find(a), self.find(b));
        if ra == rb {
            return;
        }
        if self.size[ra as usize] < self.size[rb as usize] {
            std::mem::swap(&mut ra, &mut rb);
        }
        self.parent[rb as usize] = ra;
        self.size[ra as usize] += self.size[rb as usize];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mesh(p: usize, t: Vec<[u32; 3]>) -> TriMesh {
        let pos = (0..p)
            .map(|i| [i as f64, (i * i) as f64, 0.5 * i as f64])
            .collect();
        TriMesh::new(pos, t).unwrap()
    }

    fn tetrahedron() -> TriMesh {
        mesh(4, vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])
    }

    #[test]
    fn closed_tetrahedron() {
        let m = tetrahedron();
        let t = Topology::new(&m);
        assert_eq!(t.edges().len(), 6);
        assert!(t.boundary_edges().is_empty());
        assert!(t.is_consistently_oriented());
        assert_eq!(t.euler_characteristic(4), 2);
        assert_eq!(t.genus(4), Some(0));
        assert_eq!(t.n_components(), 1);
        assert!(t.boundary_loops().is_empty());
    }

    #[test]
    fn open_square_with_one_loop() {
        let m = mesh(4, vec![[0, 1, 2], [0, 2, 3]]);
        let t = Topology::new(&m);
        assert_eq!(t.boundary_edges().len(), 4);
        let loops = t.boundary_loops();
        assert_eq!(loops.len(), 1);
        assert_eq!(loops[0], vec![0, 1, 2, 3]);
        assert_eq!(t.genus(2), Some(0));
        assert_eq!(t.euler_characteristic(2), 1);
    }

    #[test]
    fn flipped_triangle_is_inconsistent() {
        let m = mesh(4, vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 2, 3]]);
        let t = Topology::new(&m);
        assert_eq!(t.inconsistent_edges().len(), 3);
        assert!(!t.is_consistently_oriented());
        assert_eq!(t.genus(4), None);
    }

    #[test]
    fn nonmanifold_edge_and_bowtie_vertex() {
        // Three triangles on edge 0-1.
        let t = Topology::new(&mesh(5, vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]]));
        assert_eq!(t.nonmanifold_edges(), vec![[0, 1]]);
        assert!(!t.is_manifold());
        // Two triangles touching at vertex 2 only.
        let t = Topology::new(&mesh(5, vec![[0, 1, 2], [2, 3, 4]]));
        assert_eq!(t.nonmanifold_vertices(), &[2]);
        assert_eq!(t.n_components(), 1);
        assert_eq!(t.genus(2), None);
    }

    #[test]
    fn components_and_unreferenced() {
        let t = Topology::new(&mesh(7, vec![[0, 1, 2], [4, 5, 6]]));
        assert_eq!(t.n_components(), 2);
        assert_eq!(t.unreferenced_vertices(), vec![3]);
        assert_eq!(
            t.vertex_components(),
            &[Some(0), Some(0), Some(0), None, Some(1), Some(1), Some(1)]
        );
        assert_eq!(t.boundary_loops().len(), 2);
        assert_eq!(t.genus(2), Some(0));
    }

    #[test]
    fn degenerate_triangle_does_not_break_anything() {
        let t = Topology::new(&mesh(3, vec![[0, 0, 1], [0, 1, 2]]));
        assert_eq!(t.edges().len(), 3);
        assert!(t.nonmanifold_vertices().is_empty());
    }
}
