//! The Laplace–Beltrami eigenbasis of one shape: mesh → $(W, D)$ →
//! $(\bar\Lambda, \bar\Phi)$.

use std::time::Instant;

use cqhb_lanczos::{Eigen, MassMatrix, Pencil, Progress, solve_with_progress};
use cqhb_laplacian::{Laplacian, Mass, assemble};
use cqhb_mesh::TriMesh;
use faer::{Mat, MatRef};

use crate::error::AppsError;

/// Parameters of [`SpectralBasis::compute`].
#[derive(Debug, Clone)]
pub struct BasisParams {
    /// Discretization of $W$ and $D$ (default: cotangent stiffness,
    /// barycentric lumped mass, as in the paper).
    pub laplacian: cqhb_laplacian::Params,
    /// The eigensolver; `eigs.k` is $k'$, the number of eigenpairs
    /// (default shift slightly below 0: the $k'$ smallest).
    pub eigs: cqhb_lanczos::Params,
}

impl BasisParams {
    /// Defaults for $k'$ eigenpairs.
    pub fn new(k_prime: usize) -> Self {
        Self {
            laplacian: cqhb_laplacian::Params::default(),
            eigs: cqhb_lanczos::Params::with_k(k_prime),
        }
    }
}

/// Seconds spent per phase of [`SpectralBasis::compute`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BasisTimings {
    /// Assembly of $W$ and $D$.
    pub assembly: f64,
    /// The eigensolve (factorization included).
    pub eigensolve: f64,
}

/// A shape's stiffness $W$ (positive semi-definite; libigl's `cotmatrix` is
/// $-W$), mass $D$, and its first $k'$ generalized eigenpairs
/// $W\bar\Phi = D\bar\Phi\bar\Lambda$, ascending, $\bar\Phi^\top D\bar\Phi = I$.
#[derive(Debug, Clone)]
pub struct SpectralBasis {
    /// $W$ and $D$.
    pub laplacian: Laplacian,
    /// The assembly's report: degenerate faces, unused vertices, sizes.
    pub laplacian_info: cqhb_laplacian::Info,
    /// $\bar\Lambda$, $\bar\Phi$ ($n\times k'$) and the solver's diagnostics.
    pub eigen: Eigen,
    /// Where the time went.
    pub timings: BasisTimings,
}

/// The vertices of a mesh without mass ($D_{ii} \le 0$ in the lumped
/// mass): the first, whether it is in no face (else it lies only on
/// zero-area faces), and how many.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ZeroMassVertices {
    /// The lowest such vertex.
    pub first: usize,
    /// Whether [`Self::first`] is in no face at all.
    pub first_in_no_face: bool,
    /// Their number.
    pub count: usize,
}

impl std::fmt::Display for ZeroMassVertices {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let why = if self.first_in_no_face {
            "is in no face"
        } else {
            "lies only on zero-area faces"
        };
        write!(
            f,
            "vertex {} {why}, so its mass is 0 and W φ = λ D φ is singular ({} such vertices); remove them",
            self.first, self.count
        )
    }
}

/// The vertices of `mesh` that `laplacian` gives no mass, if any: a
/// singular $D$, which the eigensolver would refuse with a bare matrix
/// index.
pub fn zero_mass_vertices(mesh: &TriMesh, laplacian: &Laplacian) -> Option<ZeroMassVertices> {
    let lumped = laplacian.mass.lumped();
    let mut zero = lumped
        .iter()
        .enumerate()
        .filter(|&(_, &m)| m <= 0.0 || m.is_nan());
    let (first, _) = zero.next()?;
    let count = 1 + zero.count();
    let first_in_no_face = !mesh
        .triangles()
        .iter()
        .any(|t| t.iter().any(|&v| v as usize == first));
    Some(ZeroMassVertices {
        first,
        first_in_no_face,
        count,
    })
}

impl SpectralBasis {
    /// Assembles $(W, D)$ of `mesh` and solves for the first `params.eigs.k`
    /// eigenpairs. `shape` only names the shape in errors.
    ///
    /// # Errors
    /// [`AppsError::Laplacian`], [`AppsError::ZeroMass`] or
    /// [`AppsError::Eigen`] naming `shape`.
    pub fn compute(mesh: &TriMesh, params: &BasisParams, shape: usize) -> Result<Self, AppsError> {
        Self::compute_with_progress(mesh, params, shape, &mut |_| {})
    }

    /// [`compute`](Self::compute), reporting the eigensolver's progress.
    ///
    /// # Errors
    /// As [`compute`](Self::compute).
    pub fn compute_with_progress(
        mesh: &TriMesh,
        params: &BasisParams,
        shape: usize,
        progress: &mut dyn FnMut(&Progress),
    ) -> Result<Self, AppsError> {
        let t0 = Instant::now();
        let (laplacian, laplacian_info) = assemble(mesh, &params.laplacian)
            .map_err(|source| AppsError::Laplacian { shape, source })?;
        if let Some(vertices) = zero_mass_vertices(mesh, &laplacian) {
            return Err(AppsError::ZeroMass { shape, vertices });
        }
        let assembly = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let eigen = {
            let pencil = Pencil::new(laplacian.stiffness.as_ref(), mass_matrix(&laplacian.mass))
                .map_err(|source| AppsError::Eigen { shape, source })?;
            solve_with_progress(&pencil, &params.eigs, progress)
                .map_err(|source| AppsError::Eigen { shape, source })?
        };
        let eigensolve = t1.elapsed().as_secs_f64();
        Ok(Self {
            laplacian,
            laplacian_info,
            eigen,
            timings: BasisTimings {
                assembly,
                eigensolve,
            },
        })
    }

    /// Number of vertices $n$.
    pub fn n(&self) -> usize {
        self.eigen.vectors.nrows()
    }

    /// Number of eigenpairs $k'$.
    pub fn k_prime(&self) -> usize {
        self.eigen.values.len()
    }

    /// $\bar\Lambda$, ascending.
    pub fn values(&self) -> &[f64] {
        &self.eigen.values
    }

    /// $\bar\Phi$ ($n\times k'$, $D$-orthonormal columns).
    pub fn vectors(&self) -> MatRef<'_, f64> {
        self.eigen.vectors.as_ref()
    }

    /// The same basis with only its first `k` eigenpairs (all of them when
    /// `k` ≥ $k'$); the solver's diagnostics are kept as they were.
    pub fn truncated(&self, k: usize) -> SpectralBasis {
        let k = k.min(self.k_prime());
        let mut t = self.clone();
        t.eigen.values.truncate(k);
        t.eigen.vectors = self.vectors().subcols(0, k).to_owned();
        t
    }

    /// $D X$ for an $n\times m$ matrix $X$.
    ///
    /// # Panics
    /// If `x` does not have $n$ rows.
    pub fn mass_times(&self, x: MatRef<'_, f64>) -> Mat<f64> {
        mass_times(&self.laplacian.mass, x)
    }
}

/// The eigensolver's view of a mass matrix.
pub fn mass_matrix(mass: &Mass) -> MassMatrix<'_> {
    match mass {
        Mass::Diagonal(d) => MassMatrix::Diagonal(d),
        Mass::Full(m) => MassMatrix::Sparse(m.as_ref()),
    }
}

/// $D X$ for an $n\times m$ matrix $X$ (both triangles of a full $D$ stored).
///
/// # Panics
/// If `x` does not have `mass.n()` rows.
pub fn mass_times(mass: &Mass, x: MatRef<'_, f64>) -> Mat<f64> {
    assert_eq!(x.nrows(), mass.n(), "mass_times: rows");
    match mass {
        Mass::Diagonal(d) => Mat::from_fn(x.nrows(), x.ncols(), |i, j| d[i] * x[(i, j)]),
        Mass::Full(m) => {
            let mut out = Mat::zeros(x.nrows(), x.ncols());
            for j in 0..x.ncols() {
                for c in 0..m.ncols() {
                    let mut s = 0.0;
                    for (r, v) in m.row_idx_of_col_raw(c).iter().zip(m.val_of_col(c)) {
                        s += v * x[(*r, j)];
                    }
                    out[(c, j)] = s;
                }
            }
            out
        }
    }
}
