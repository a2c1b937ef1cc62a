//! Parameters of the pipeline and their validation.

use cqhb_joint::CoupleParams;
use cqhb_mesh::TriMesh;

use super::basis::BasisParams;
use crate::error::AppsError;

/// How the coupled problem is solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// Eq. 10 with the penalty of [`CoupleParams::penalty`] (eq. 11 by
    /// default), minimized over the Stiefel manifolds by
    /// [`cqhb_joint::couple`]. The default.
    #[default]
    Optimize,
    /// The limit $\mu\to\infty$ in closed form (orthogonal Procrustes, eqs.
    /// 12–13): the off-diagonality terms are dropped and the coupling
    /// residual is minimized alone; $\mu$, the penalty and the optimizer
    /// are unused. Exact for two shapes (with $l \ge k'$ well-spread
    /// points); for more, along a spanning tree of the coupling graph.
    /// Frequency weights are refused: the closed form ignores them.
    Procrustes,
    /// Band-wise computation (paper §3, [`cqhb_joint::band`]): the first $k$
    /// eigenvectors split into $k/k''$ bands of `size` $= k''$ consecutive
    /// ones, each band a small square problem; `size` must divide $k$, and
    /// the paper asks for $k'' > l$.
    Bands {
        /// $k''$, the eigenvectors per band.
        size: usize,
    },
}

/// Parameters of [`couple`](super::couple): the joint diagonalization.
#[derive(Debug, Clone, PartialEq)]
pub struct CouplingParams {
    /// $k$, $\mu$, penalty, scalings, start and optimizer
    /// ([`CoupleParams::new`] by default).
    pub couple: CoupleParams,
    /// Default [`Method::Optimize`].
    pub method: Method,
    /// The frequency weights $v_1, \dots, v_k$ of eq. 10's
    /// $V = \operatorname{diag}(v)$ on every coupling: finite,
    /// non-negative, typically decreasing (strong coupling at low
    /// frequencies). `None` (default) is $V = I$.
    pub weights: Option<Vec<f64>>,
    /// Return a run that stopped on its iteration budget (best point,
    /// `info.converged = false`) instead of an error. Default `true`.
    pub accept_unconverged: bool,
}

impl CouplingParams {
    /// Defaults for $k$ coupled functions.
    pub fn new(k: usize) -> Self {
        Self {
            couple: CoupleParams::new(k),
            method: Method::Optimize,
            weights: None,
            accept_unconverged: true,
        }
    }

    /// Checks $k \ge 1$, $\mu$ finite and non-negative, a positive
    /// iteration budget, the weights (length $k$, finite, non-negative; not
    /// with [`Method::Procrustes`]) and the band size (divides $k$).
    ///
    /// # Errors
    /// [`AppsError::InvalidParameter`] naming the parameter.
    pub fn validate(&self) -> Result<(), AppsError> {
        let bad = |name, reason: String| Err(AppsError::InvalidParameter { name, reason });
        let k = self.couple.k;
        if k == 0 {
            return bad("k", "must be at least 1".into());
        }
        if !(self.couple.mu.is_finite() && self.couple.mu >= 0.0) {
            return bad(
                "mu",
                format!("must be finite and non-negative, got {}", self.couple.mu),
            );
        }
        if self.couple.optimizer.max_iterations == 0 {
            return bad("max_iterations", "must be at least 1".into());
        }
        if let Some(w) = &self.weights {
            if w.len() != k {
                return bad("weights", format!("{} values for k = {k}", w.len()));
            }
            if let Some((i, v)) = w
                .iter()
                .enumerate()
                .find(|(_, v)| !(v.is_finite() && **v >= 0.0))
            {
                return bad(
                    "weights",
                    format!("weight {i} is {v}: weights must be finite and non-negative"),
                );
            }
            if self.method == Method::Procrustes {
                return bad(
                    "weights",
                    "the Procrustes limit ignores frequency weights".into(),
                );
            }
        }
        if let Method::Bands { size } = self.method
            && (size == 0 || !k.is_multiple_of(size))
        {
            return bad(
                "band size",
                format!("{size} does not divide k = {k} into bands"),
            );
        }
        Ok(())
    }
}

/// A mesh and the name errors use for it (its file, typically).
#[derive(Debug, Clone, Copy)]
pub struct NamedMesh<'a> {
    /// Shown in errors.
    pub name: &'a str,
    /// The mesh.
    pub mesh: &'a TriMesh,
}

impl<'a> NamedMesh<'a> {
    /// A named mesh.
    pub fn new(name: &'a str, mesh: &'a TriMesh) -> Self {
        Self { name, mesh }
    }
}

/// Parameters of [`run`](super::run): the whole pipeline.
#[derive(Debug, Clone)]
pub struct Params {
    /// $W$, $D$ and the eigensolver; `basis.eigs.k` is $k'$.
    pub basis: BasisParams,
    /// The joint diagonalization; `coupling.couple.k` is $k$.
    pub coupling: CouplingParams,
    /// Keep only this many correspondences of each point coupling, spread
    /// by farthest-point sampling on its source mesh ([`subsample`](super::subsample)).
    /// Default `None`: all of them.
    pub sample: Option<usize>,
    /// Eigensolves run at once (each one sequential). Default
    /// [`std::thread::available_parallelism`].
    pub threads: usize,
}

impl Params {
    /// Defaults for $k$ coupled functions from $k'$ eigenfunctions.
    pub fn new(k: usize, k_prime: usize) -> Self {
        Self {
            basis: BasisParams::new(k_prime),
            coupling: CouplingParams::new(k),
            sample: None,
            threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
        }
    }

    /// $k'$.
    pub fn k_prime(&self) -> usize {
        self.basis.eigs.k
    }

    /// $k$.
    pub fn k(&self) -> usize {
        self.coupling.couple.k
    }

    /// Checks the parameters against each other and against the meshes:
    /// [`CouplingParams::validate`], $k' \ge k$, every mesh with at least
    /// $k'$ vertices.
    ///
    /// # Errors
    /// [`AppsError::InvalidParameter`] naming the parameter,
    /// [`AppsError::TooFewVertices`] naming the mesh.
    pub fn validate(&self, meshes: &[NamedMesh<'_>]) -> Result<(), AppsError> {
        self.coupling.validate()?;
        let (k, k_prime) = (self.k(), self.k_prime());
        if k_prime < k {
            return Err(AppsError::InvalidParameter {
                name: "k_prime",
                reason: format!(
                    "{k_prime} is below k = {k}: the k coupled functions are combined from k' ≥ k eigenfunctions"
                ),
            });
        }
        for (shape, m) in meshes.iter().enumerate() {
            if m.mesh.n_vertices() < k_prime {
                return Err(AppsError::TooFewVertices {
                    shape,
                    name: m.name.to_string(),
                    n_vertices: m.mesh.n_vertices(),
                    k_prime,
                });
            }
        }
        Ok(())
    }
}
