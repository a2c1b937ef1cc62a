//! Intrinsic triangulations: the connectivity of a triangle mesh over its
//! original vertices together with one length per edge, and nothing else.
//!
//! "Most algorithms need only the intrinsic geometry (edge lengths)": the
//! cotangent Laplacian is one of them. An intrinsic triangulation may replace
//! the mesh's edges by other geodesic segments of the same surface (an edge
//! flip lays the two triangles of an edge out in the plane and joins the two
//! opposite corners), which changes the operator but not the surface: the
//! total area is unchanged, and so is the metric. [`delaunay`] flips until
//! every edge is Delaunay, which makes every cotangent weight
//! $\cot\alpha + \cot\beta$ non-negative (Bobenko & Springborn 2007,
//! "A discrete Laplace–Beltrami operator for simplicial surfaces";
//! Sharp, Soliman & Crane 2019, "Navigating intrinsic triangulations").
//!
//! Data structure: half-edges stored three per face (half-edge `3 f + k`
//! runs from corner `k` of face `f` to corner `k + 1`), each with its tail
//! vertex, its twin (the half-edge of the neighbouring face running the
//! other way; none on a boundary) and its length. After flips a face may
//! use one vertex twice and two vertices may be joined by several edges;
//! both are legitimate in an intrinsic triangulation and the assembly handles
//! them (an edge from a vertex to itself contributes nothing to $W$).
//!
//! Requirements on the input: every edge has at most two triangles, and the
//! two triangles of an interior edge traverse it in opposite directions
//! (consistent orientation). Violations are errors naming the edge
//! ([`LaplacianError::NonManifoldEdge`],
//! [`LaplacianError::InconsistentOrientation`]); non-manifold *vertices*
//! (bow-ties) are fine, since nothing here walks around a vertex.

pub mod delaunay;

use cqhb_mesh::TriMesh;

use crate::cotan::{FaceGeometry, distance, heron_area};
use crate::error::LaplacianError;

/// Marks a missing twin (a boundary half-edge) or a face touched by a flip.
const NONE: usize = usize::MAX;

/// An intrinsic triangulation: connectivity over the original vertices and
/// edge lengths (see the module docs).
#[derive(Debug, Clone)]
pub struct IntrinsicTriangulation {
    n_vertices: usize,
    /// Tail vertex of each half-edge.
    tail: Vec<u32>,
    /// Twin of each half-edge, or `NONE` on the boundary.
    twin: Vec<usize>,
    /// Length of each half-edge (equal for twins).
    len: Vec<f64>,
    /// Per face: its index in the input it was built from, or `NONE` once a flip touched it.
    origin: Vec<usize>,
    /// Per face: the geometry the Delaunay test and the assembly both use
    /// (given for input faces, from the lengths for faces made by flips), so
    /// that an edge judged Delaunay gets exactly the weight that was judged.
    geom: Vec<FaceGeometry>,
}

#[inline]
fn next(h: usize) -> usize {
    if h % 3 == 2 { h - 2 } else { h + 1 }
}

impl IntrinsicTriangulation {
    /// The triangulation of `faces` over `n_vertices` vertices with edge
    /// lengths `lengths[f][k]` (the edge of face `f` opposite its corner
    /// `k`). A shared edge takes the length given by its first face.
    ///
    /// # Errors
    /// [`LaplacianError::RepeatedVertex`] for a face using a vertex twice,
    /// [`LaplacianError::NonFiniteFace`] for a length that is not finite and
    /// positive, [`LaplacianError::NonManifoldEdge`],
    /// [`LaplacianError::InconsistentOrientation`].
    ///
    /// # Panics
    /// If `faces.len() != lengths.len()` or a vertex index is `>= n_vertices`.
    pub fn new(
        n_vertices: usize,
        faces: &[[u32; 3]],
        lengths: &[[f64; 3]],
    ) -> Result<Self, LaplacianError> {
        let geom: Vec<FaceGeometry> = lengths
            .iter()
            .map(|&l| FaceGeometry::from_lengths(l))
            .collect();
        IntrinsicTriangulation::with_geometry(n_vertices, faces, lengths, geom)
    }

    /// As [`new`](Self::new), with the initial geometry of each face given
    /// (the assembly passes the cotangents computed from edge vectors, so
    /// that untouched faces keep them bit for bit).
    pub(crate) fn with_geometry(
        n_vertices: usize,
        faces: &[[u32; 3]],
        lengths: &[[f64; 3]],
        geom: Vec<FaceGeometry>,
    ) -> Result<Self, LaplacianError> {
        assert_eq!(faces.len(), geom.len(), "one geometry per face");
        assert_eq!(faces.len(), lengths.len(), "one length triple per face");
        let n_half = 3 * faces.len();
        let mut tail = Vec::with_capacity(n_half);
        let mut len = Vec::with_capacity(n_half);
        for (f, (tri, l)) in faces.iter().zip(lengths).enumerate() {
            assert!(
                tri.iter().all(|&v| (v as usize) < n_vertices),
                "face {f}: vertex index out of range"
            );
            if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
                return Err(LaplacianError::RepeatedVertex {
                    face: f,
                    vertices: *tri,
                });
            }
            if !l.iter().all(|x| x.is_finite() && *x > 0.0) {
                return Err(LaplacianError::NonFiniteFace {
                    face: f,
                    intrinsic: true,
                    what: "edge lengths (not finite and positive)",
                });
            }
            for k in 0..3 {
                tail.push(tri[k]);
                // Half-edge k runs from corner k to k + 1: opposite corner k + 2.
                len.push(l[(k + 2) % 3]);
            }
        }

        // Twins by sorting the undirected keys of all half-edges.
        let mut keyed: Vec<(u32, u32, usize)> = (0..n_half)
            .map(|h| {
                let (u, v) = (tail[h], tail[next(h)]);
                (u.min(v), u.max(v), h)
            })
            .collect();
        keyed.sort_unstable();
        let mut twin = vec![NONE; n_half];
        let mut i = 0;
        while i < keyed.len() {
            let (u, v, h) = keyed[i];
            let mut j = i + 1;
            while j < keyed.len() && keyed[j].0 == u && keyed[j].1 == v {
                j += 1;
            }
            match j - i {
                1 => {}
                2 => {
                    let g = keyed[i + 1].2;
                    if tail[h] == tail[g] {
                        return Err(LaplacianError::InconsistentOrientation { edge: [u, v] });
                    }
                    twin[h] = g;
                    twin[g] = h;
                    len[g] = len[h];
                }
                count => {
                    return Err(LaplacianError::NonManifoldEdge {
                        edge: [u, v],
                        faces: count,
                    });
                }
            }
            i = j;
        }
        Ok(IntrinsicTriangulation {
            n_vertices,
            tail,
            twin,
            len,
            origin: (0..faces.len()).collect(),
            geom,
        })
    }

    /// The triangulation of a mesh's faces with three distinct vertices,
    /// with their Euclidean edge lengths. Faces that repeat a vertex are left
    /// out; [`face_origin`](Self::face_origin) maps back to mesh faces only
    /// when none was left out (it indexes the kept faces).
    ///
    /// # Errors
    /// As [`new`](Self::new).
    pub fn from_mesh(mesh: &TriMesh) -> Result<Self, LaplacianError> {
        let p = mesh.positions();
        let (faces, lengths): (Vec<[u32; 3]>, Vec<[f64; 3]>) = mesh
            .triangles()
            .iter()
            .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
            .map(|&t| {
                let q = t.map(|v| p[v as usize]);
                (
                    t,
                    [
                        distance(q[1], q[2]),
                        distance(q[2], q[0]),
                        distance(q[0], q[1]),
                    ],
                )
            })
            .unzip();
        IntrinsicTriangulation::new(mesh.n_vertices(), &faces, &lengths)
    }

    /// Number of vertices.
    pub fn n_vertices(&self) -> usize {
        self.n_vertices
    }

    /// Number of faces (flips keep it).
    pub fn n_faces(&self) -> usize {
        self.tail.len() / 3
    }

    /// Number of edges (an interior edge counted once).
    pub fn n_edges(&self) -> usize {
        let boundary = self.twin.iter().filter(|&&t| t == NONE).count();
        (self.twin.len() - boundary) / 2 + boundary
    }

    /// Vertices of face `f`, counter-clockwise (in the orientation of the input).
    ///
    /// # Panics
    /// If `f >= n_faces()`.
    pub fn face(&self, f: usize) -> [u32; 3] {
        [self.tail[3 * f], self.tail[3 * f + 1], self.tail[3 * f + 2]]
    }

    /// Edge lengths of face `f`, `[k]` opposite corner `k`.
    ///
    /// # Panics
    /// If `f >= n_faces()`.
    pub fn face_lengths(&self, f: usize) -> [f64; 3] {
        [self.len[3 * f + 1], self.len[3 * f + 2], self.len[3 * f]]
    }

    /// The input face that face `f` still is, or `None` once a flip changed it.
    ///
    /// # Panics
    /// If `f >= n_faces()`.
    pub fn face_origin(&self, f: usize) -> Option<usize> {
        let o = self.origin[f];
        (o != NONE).then_some(o)
    }

    /// Area of face `f` (from its [`face_geometry`](Self::face_geometry)).
    ///
    /// # Panics
    /// If `f >= n_faces()`.
    pub fn face_area(&self, f: usize) -> f64 {
        self.geom[f].area
    }

    /// Total area $\sum_f A_f$; flips keep it up to rounding.
    pub fn total_area(&self) -> f64 {
        (0..self.n_faces()).map(|f| self.face_area(f)).sum()
    }

    /// Geometry of face `f` (cotangents, squared lengths, area): the input's
    /// for a face no flip touched, from its edge lengths otherwise.
    ///
    /// # Panics
    /// If `f >= n_faces()`.
    pub fn face_geometry(&self, f: usize) -> FaceGeometry {
        self.geom[f]
    }

    /// Vertex triples and geometry of all faces.
    ///
    /// # Errors
    /// [`LaplacianError::NonFiniteFace`] for a face whose cotangents or area
    /// are not finite.
    pub(crate) fn face_data(&self) -> Result<(Vec<[u32; 3]>, Vec<FaceGeometry>), LaplacianError> {
        let faces = (0..self.n_faces()).map(|f| self.face(f)).collect();
        if let Some(f) = self.geom.iter().position(|g| !g.is_finite()) {
            return Err(LaplacianError::NonFiniteFace {
                face: f,
                intrinsic: true,
                what: "cotangents or area",
            });
        }
        Ok((faces, self.geom.clone()))
    }

    /// Flips the interior edge of half-edge `h` if that is geometrically
    /// possible: its two triangles must be different faces and, laid out in
    /// the plane, form a strictly convex quadrilateral. Returns whether it
    /// flipped.
    ///
    /// With face A = (a, b, c) holding `h` (a → b) and face B = (b, a, d)
    /// holding its twin, the new faces are A' = (c, a, d) and B' = (d, b, c)
    /// (same orientation), joined by the new edge c–d whose length comes
    /// from the planar layout of A and B.
    pub(crate) fn flip(&mut self, h: usize) -> bool {
        let t = self.twin[h];
        if t == NONE {
            return false;
        }
        let (fa, fb) = (h / 3, t / 3);
        if fa == fb {
            return false;
        }
        let (h1, t1) = (next(h), next(t));
        let (h2, t2) = (next(h1), next(t1));
        let (a, b, c, d) = (self.tail[h], self.tail[h1], self.tail[h2], self.tail[t2]);
        let (l_ab, l_bc, l_ca, l_ad, l_db) = (
            self.len[h],
            self.len[h1],
            self.len[h2],
            self.len[t1],
            self.len[t2],
        );
        let Some(l_cd) = flipped_length(l_ab, l_bc, l_ca, l_ad, l_db) else {
            return false;
        };
        // New faces (c, a, d) and (d, b, c), lengths opposite their corners.
        let ga = FaceGeometry::from_lengths([l_ad, l_cd, l_ca]);
        let gb = FaceGeometry::from_lengths([l_bc, l_cd, l_db]);
        if !(ga.is_finite() && gb.is_finite()) {
            return false;
        }

        // Old slot → new slot of the four outer half-edges.
        let (a0, a1, a2) = (3 * fa, 3 * fa + 1, 3 * fa + 2);
        let (b0, b1, b2) = (3 * fb, 3 * fb + 1, 3 * fb + 2);
        let moved = [(h2, a0), (t1, a1), (t2, b0), (h1, b1)];
        let map = |x: usize| {
            moved
                .iter()
                .find(|&&(old, _)| old == x)
                .map_or(x, |&(_, new)| new)
        };
        let old_twin = moved.map(|(old, _)| self.twin[old]);
        for (&(_, new), &tw) in moved.iter().zip(&old_twin) {
            if tw == NONE {
                self.twin[new] = NONE;
            } else {
                let nt = map(tw);
                self.twin[new] = nt;
                if nt == tw {
                    // The twin lies outside the quadrilateral: point it back.
                    self.twin[tw] = new;
                }
            }
        }
        self.twin[a2] = b2;
        self.twin[b2] = a2;
        [self.tail[a0], self.tail[a1], self.tail[a2]] = [c, a, d];
        [self.tail[b0], self.tail[b1], self.tail[b2]] = [d, b, c];
        [self.len[a0], self.len[a1], self.len[a2]] = [l_ca, l_ad, l_cd];
        [self.len[b0], self.len[b1], self.len[b2]] = [l_db, l_bc, l_cd];
        self.origin[fa] = NONE;
        self.origin[fb] = NONE;
        self.geom[fa] = ga;
        self.geom[fb] = gb;
        true
    }
}

/// Length of the diagonal c–d of the quadrilateral a, d, b, c made of the
/// triangles (a, b, c) and (b, a, d) laid out on either side of a–b, or
/// `None` when the layout is not a strictly convex quadrilateral (then the
/// flip is impossible).
fn flipped_length(l_ab: f64, l_bc: f64, l_ca: f64, l_ad: f64, l_db: f64) -> Option<f64> {
    // a = (0, 0), b = (l_ab, 0); c above the x axis, d below.
    let two_l = 2.0 * l_ab;
    let cx = (l_ab * l_ab + l_ca * l_ca - l_bc * l_bc) / two_l;
    let cy = 2.0 * heron_area(l_ab, l_bc, l_ca) / l_ab;
    let dx = (l_ab * l_ab + l_ad * l_ad - l_db * l_db) / two_l;
    let dy = -2.0 * heron_area(l_ab, l_db, l_ad) / l_ab;
    if !(cy > 0.0 && dy < 0.0) {
        return None;
    }
    // Where c–d crosses the line of a–b: strictly between a and b for a
    // convex quadrilateral.
    let x = cx + (dx - cx) * (cy / (cy - dy));
    if !(x > 0.0 && x < l_ab) {
        return None;
    }
    let (ex, ey) = (cx - dx, cy - dy);
    let l = (ex * ex + ey * ey).sqrt();
    (l.is_finite() && l > 0.0).then_some(l)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The unit square split along 0–2 (a, b, c, d = 0, 2, 3, 1 in `flip`).
    fn square() -> IntrinsicTriangulation {
        let p = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let m = TriMesh::new(p.to_vec(), vec![[0, 1, 2], [0, 2, 3]]).unwrap();
        IntrinsicTriangulation::from_mesh(&m).unwrap()
    }

    #[test]
    fn builds_twins_and_counts() {
        let t = square();
        assert_eq!(t.n_faces(), 2);
        assert_eq!(t.n_edges(), 5);
        assert_eq!(t.twin.iter().filter(|&&x| x != NONE).count(), 2);
        assert!((t.total_area() - 1.0).abs() < 1e-15);
        assert_eq!(t.face_origin(1), Some(1));
    }

    #[test]
    fn flip_the_diagonal_of_a_square() {
        let mut t = square();
        // Half-edge 2 of face 0 runs 2 → 0 (the diagonal).
        let h = 2;
        assert_eq!((t.tail[h], t.tail[next(h)]), (2, 0));
        assert!(t.flip(h));
        let mut faces = [t.face(0), t.face(1)];
        for f in &mut faces {
            let k = (0..3).min_by_key(|&k| f[k]).unwrap();
            f.rotate_left(k);
        }
        faces.sort_unstable();
        // New diagonal 1–3; orientation kept.
        assert_eq!(faces, [[0, 1, 3], [1, 2, 3]]);
        for f in 0..2 {
            let l = t.face_lengths(f);
            let mut s = l;
            s.sort_by(f64::total_cmp);
            assert!((s[0] - 1.0).abs() < 1e-15 && (s[1] - 1.0).abs() < 1e-15);
            assert!((s[2] - 2f64.sqrt()).abs() < 1e-15, "{l:?}");
            assert_eq!(t.face_origin(f), None);
        }
        // Twins stay an involution and consistent with the tails.
        for h in 0..6 {
            let g = t.twin[h];
            if g != NONE {
                assert_eq!(t.twin[g], h);
                assert_eq!(t.tail[g], t.tail[next(h)]);
                assert_eq!(t.tail[h], t.tail[next(g)]);
                assert_eq!(t.len[g], t.len[h]);
            }
        }
        assert!((t.total_area() - 1.0).abs() < 1e-15);
        // Flipping back restores the original diagonal.
        let d = (0..6).find(|&h| t.twin[h] != NONE).unwrap();
        assert!(t.flip(d));
        assert_eq!(t.n_edges(), 5);
    }

    #[test]
    fn boundary_edges_do_not_flip_and_non_convex_quads_neither() {
        let mut t = square();
        assert!(!t.flip(0));
        // a = (0, 0), b = (1, 0), c = (0.5, 1) above, d = (1.5, -0.2) below:
        // c–d crosses the line a–b beyond b, so the quadrilateral is not convex.
        let h = |x: f64, y: f64| (x * x + y * y).sqrt();
        assert!(flipped_length(1.0, h(0.5, 1.0), h(0.5, 1.0), h(1.5, 0.2), h(0.5, 0.2)).is_none());
        // Moving d to (0.5, -0.2) makes it convex; the diagonal is 1.2 long.
        let l = flipped_length(1.0, h(0.5, 1.0), h(0.5, 1.0), h(0.5, 0.2), h(0.5, 0.2)).unwrap();
        assert!((l - 1.2).abs() < 1e-14, "{l}");
        // A degenerate triangle cannot be laid out.
        assert!(flipped_length(2.0, 1.0, 1.0, 1.5, 0.6).is_none());
    }

    #[test]
    fn errors_name_the_edge() {
        let p = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0, 1.0, 1.0],
        ];
        let m = TriMesh::new(p.clone(), vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]]).unwrap();
        assert!(matches!(
            IntrinsicTriangulation::from_mesh(&m),
            Err(LaplacianError::NonManifoldEdge {
                edge: [0, 1],
                faces: 3
            })
        ));
        let m = TriMesh::new(p, vec![[0, 1, 2], [0, 1, 3]]).unwrap();
        assert!(matches!(
            IntrinsicTriangulation::from_mesh(&m),
            Err(LaplacianError::InconsistentOrientation { edge: [0, 1] })
        ));
    }
}
