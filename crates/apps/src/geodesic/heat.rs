//! Geodesic distances by the heat method (Crane, Weischedel, Wardetzky,
//! *Geodesics in Heat*, ACM TOG 2013).

use cqhb_lanczos::{Factorization, MassMatrix, Ordering, Pencil};
use cqhb_laplacian::Laplacian;
use cqhb_mesh::TriMesh;
use cqhb_mesh::vec3::{dot, sub};
use faer::{Mat, Par};

use crate::error::AppsError;

use super::face::FaceFrame;

/// Parameters of [`HeatGeodesics`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeatParams {
    /// The time step is $t = m h^2$ with $h$ the mean edge length. Default
    /// $m = 1$, the paper's choice: larger $m$ smooths (and biases towards
    /// larger distances on fine features), smaller $m$ approaches the
    /// exact-in-the-limit but noisier regime.
    pub time_factor: f64,
    /// Sources per batch of right-hand sides (memory: $2n \times$ batch
    /// doubles). Default 64.
    pub batch: usize,
}

impl Default for HeatParams {
    fn default() -> Self {
        Self {
            time_factor: 1.0,
            batch: 64,
        }
    }
}

/// Per-face data for the gradient and the divergence.
#[derive(Debug, Clone)]
struct Face {
    v: [usize; 3],
    /// Its normal, area and the gradients of the corners' hat functions.
    frame: FaceFrame,
    /// $\tfrac12\cot$ of the angle at corner $i$.
    half_cot: [f64; 3],
    /// From corner $i$: $x_{i+1} - x_i$ and $x_{i+2} - x_i$ (indices mod 3).
    edges_from: [[[f64; 3]; 2]; 3],
}

/// The heat method on one mesh, with both factorizations done once:
///
/// 1. heat flow $(D + tW)\,u = \delta_s$ (one backward Euler step of
///    $\dot u = -D^{-1}W u$ from a Dirac at the source $s$),
/// 2. the unit field $X = -\nabla u / \lVert\nabla u\rVert$ per face,
/// 3. the Poisson problem $W\varphi = -\nabla\cdot X$ (with $W = -L_C$ the
///    positive semi-definite cotangent stiffness, so this is Crane et al.'s
///    $L_C\varphi = \nabla\cdot X$), shifted so that $\varphi(s) = 0$.
///
/// $D$ is the lumped (barycentric) mass whatever the Laplacian's mass kind
/// ([`cqhb_laplacian::Mass::lumped`]); boundaries get Neumann conditions
/// (Crane et al.'s average with the Dirichlet solution is not done: distances
/// near a boundary are slightly less accurate). The Poisson matrix is
/// regularized as $W + \varepsilon D$ with $\varepsilon = 10^{-10}\cdot$
/// mean$(w_{ii}/d_{ii})$, which changes non-constant modes by a relative
/// $\varepsilon/\lambda_j \lesssim 10^{-6}$ and the constant mode not at all
/// after the shift. Distances are in the mesh's length unit. Accuracy is
/// first order in $h$ (a few percent on meshes of a few thousand vertices,
/// tested on the sphere and the plane); exact distances are not the goal,
/// evaluation of correspondences is.
///
/// On a mesh of several connected components the distance between two of
/// them is infinite: [`HeatGeodesics::distances`] returns `f64::INFINITY`
/// there (the heat never arrives, and what the Poisson solve would put there
/// is an arbitrary constant, not a distance).
#[derive(Debug)]
pub struct HeatGeodesics {
    n: usize,
    /// Connected component of each vertex; `None` for a vertex no triangle
    /// uses.
    component: Vec<Option<u32>>,
    faces: Vec<Face>,
    mass: Vec<f64>,
    heat: Factorization,
    poisson: Factorization,
    t: f64,
    batch: usize,
}

impl HeatGeodesics {
    /// Precomputes the face operators and factors $D + tW$ and $W + \varepsilon D$.
    ///
    /// # Errors
    /// [`AppsError::InvalidParameter`] when `lap` is not the Laplacian of
    /// `mesh` or the parameters are invalid; [`AppsError::Eigen`] (shape 0)
    /// when a factorization fails.
    pub fn new(mesh: &TriMesh, lap: &Laplacian, params: &HeatParams) -> Result<Self, AppsError> {
        let n = mesh.n_vertices();
        if lap.n() != n {
            return Err(AppsError::InvalidParameter {
                name: "laplacian",
                reason: format!("has {} rows, the mesh {n} vertices", lap.n()),
            });
        }
        if !(params.time_factor.is_finite() && params.time_factor > 0.0) || params.batch == 0 {
            return Err(AppsError::InvalidParameter {
                name: "HeatParams",
                reason: format!("{params:?}: time_factor must be positive, batch at least 1"),
            });
        }
        let p = mesh.positions();
        let mut faces = Vec::with_capacity(mesh.n_triangles());
        let (mut edge_sum, mut edges) = (0.0, 0usize);
        for t in mesh.triangles() {
            let v = t.map(|x| x as usize);
            let x = v.map(|i| p[i]);
            // e_i: the edge opposite corner i, counter-clockwise.
            let e = [sub(x[2], x[1]), sub(x[0], x[2]), sub(x[1], x[0])];
            for ei in &e {
                edge_sum += dot(*ei, *ei).sqrt();
                edges += 1;
            }
            let Some(frame) = FaceFrame::new(x) else {
                continue;
            };
            let twice_area = frame.twice_area;
            // cot of the angle at corner i = (a·b)/|a×b| with a, b the edges from i
            let half_cot = [0, 1, 2].map(|i| {
                let (a, b) = (sub(x[(i + 1) % 3], x[i]), sub(x[(i + 2) % 3], x[i]));
                0.5 * dot(a, b) / twice_area
            });
            let edges_from =
                [0, 1, 2].map(|i| [sub(x[(i + 1) % 3], x[i]), sub(x[(i + 2) % 3], x[i])]);
            faces.push(Face {
                v,
                frame,
                half_cot,
                edges_from,
            });
        }
        let h = edge_sum / edges.max(1) as f64;
        let t = params.time_factor * h * h;
        let mass = lap.mass.lumped();
        let pencil = Pencil::new(lap.stiffness.as_ref(), MassMatrix::Diagonal(&mass))
            .map_err(|source| AppsError::Eigen { shape: 0, source })?;
        let factor = |sigma: f64| {
            Factorization::new(&pencil, sigma, Ordering::Amd, Par::Seq)
                .map_err(|source| AppsError::Eigen { shape: 0, source })
        };
        let heat = factor(-1.0 / t)?;
        let poisson = factor(-1e-10 * pencil.diagonal_scale())?;
        Ok(Self {
            n,
            component: cqhb_mesh::topology::Topology::new(mesh)
                .vertex_components()
                .to_vec(),
            faces,
            mass,
            heat,
            poisson,
            t,
            batch: params.batch,
        })
    }

    /// The heat time step $t$ (length²).
    pub fn time_step(&self) -> f64 {
        self.t
    }

    /// Distances from each of `sources`: column $j$ of the $n\times s$
    /// result holds the distance of every vertex from `sources[j]`
    /// (non-negative, 0 at the source, `f64::INFINITY` on the other
    /// connected components and at vertices no triangle uses).
    ///
    /// # Errors
    /// [`AppsError::VertexOutOfRange`] for a source past the end (named as
    /// coupling 0, pair = its position in `sources`).
    pub fn distances(&self, sources: &[usize]) -> Result<Mat<f64>, AppsError> {
        if let Some((j, &s)) = sources.iter().enumerate().find(|(_, s)| **s >= self.n) {
            return Err(AppsError::VertexOutOfRange {
                coupling: 0,
                pair: j,
                shape: 0,
                vertex: s,
                n_vertices: self.n,
            });
        }
        let mut out = Mat::zeros(self.n, sources.len());
        for (chunk_index, chunk) in sources.chunks(self.batch).enumerate() {
            let m = chunk.len();
            // (D + tW) u = δ  ⇔  (W + D/t) u = δ / t
            let mut u = Mat::zeros(self.n, m);
            for (j, &s) in chunk.iter().enumerate() {
                u[(s, j)] = 1.0 / self.t;
            }
            self.heat.solve_in_place(u.as_mut());
            let mut rhs = Mat::<f64>::zeros(self.n, m);
            for f in &self.faces {
                for j in 0..m {
                    let g = f.frame.gradient(f.v.map(|i| u[(i, j)]));
                    let norm = dot(g, g).sqrt();
                    if norm.is_nan() || norm <= 0.0 {
                        continue;
                    }
                    let x = g.map(|c| -c / norm);
                    // ∇·X at corner i: ½ Σ cot θ_k (e_ik · X) over the two
                    // edges from i, each weighted by the cot of the opposite angle.
                    for i in 0..3 {
                        let (a, b) = ((i + 1) % 3, (i + 2) % 3);
                        let [pa, pb] = f.edges_from[i];
                        let div = f.half_cot[b] * dot(pa, x) + f.half_cot[a] * dot(pb, x);
                        // W φ = −∇·X
                        rhs[(f.v[i], j)] -= div;
                    }
                }
            }
            self.poisson.solve_in_place(rhs.as_mut());
            for (j, &s) in chunk.iter().enumerate() {
                let col = chunk_index * self.batch + j;
                let origin = rhs[(s, j)];
                let here = self.component[s];
                for v in 0..self.n {
                    out[(v, col)] = if v == s {
                        0.0
                    } else if here.is_some() && self.component[v] == here {
                        (rhs[(v, j)] - origin).max(0.0)
                    } else {
                        f64::INFINITY
                    };
                }
            }
        }
        Ok(out)
    }

    /// The lumped vertex areas $D$ used.
    pub fn mass(&self) -> &[f64] {
        &self.mass
    }
}
