//! Parameters of [`solve`](crate::solve), with documented defaults.

use faer::{Mat, Par};

use crate::error::EigenError;
use crate::shift_invert::Ordering;

/// Default [`Params::k`].
pub const DEFAULT_K: usize = 10;
/// The smallest automatic block size ([`Params::block_size`] `None`, used
/// for $k < 128$): at least the largest multiplicity expected (the
/// icosphere's exact multiplicities are at most 5, the dimension of the
/// largest irreducible representation of the icosahedral group), and large
/// enough for efficient multi-right-hand-side solves.
pub const DEFAULT_BLOCK_SIZE: usize = 8;
/// The largest automatic block size (used for $k \ge 192$).
pub const MAX_AUTO_BLOCK_SIZE: usize = 24;
/// Default [`Params::tolerance`] on the backward error.
pub const DEFAULT_TOLERANCE: f64 = 1e-10;
/// Default [`Params::max_restarts`].
pub const DEFAULT_MAX_RESTARTS: usize = 100;
/// Default [`Params::dense_threshold`].
pub const DEFAULT_DENSE_THRESHOLD: usize = 1000;
/// Default [`Params::slice_threshold`].
pub const DEFAULT_SLICE_THRESHOLD: usize = 300;
/// Default [`Params::slice_size`].
pub const DEFAULT_SLICE_SIZE: usize = 150;
/// The factor of [`Shift::Auto`]: $\sigma = -10^{-4} \cdot s$ with $s$ the
/// robust mean of $a_{ii}/b_{ii}$ ([`Pencil::diagonal_scale`](crate::Pencil::diagonal_scale)).
pub const AUTO_SHIFT_FACTOR: f64 = 1e-4;

/// The shift $\sigma$ of shift-invert: the solver returns the $k$
/// eigenvalues nearest $\sigma$.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shift {
    /// $\sigma = -10^{-4}\, s$, $s = \frac1n \sum_i a_{ii}/b_{ii}$
    /// ([`AUTO_SHIFT_FACTOR`]; the median of the ratios instead when the
    /// mean exceeds ten times it, so that degenerate elements cannot drag
    /// the shift away, [`Pencil::diagonal_scale`](crate::Pencil::diagonal_scale)): slightly below $0$, so that for a positive
    /// semi-definite $A$ (a Laplacian) $A - \sigma B$ is positive definite and
    /// the $k$ *smallest* eigenvalues come back.
    ///
    /// Why this value: $s$ scales like $\lambda_{\max}/2$ (for a cotangent
    /// Laplacian $s \approx 3.5/\bar b$), so $\sigma$ is invariant under a
    /// change of units. Convergence of eigenvalue $\lambda_j$ is governed by
    /// the relative gaps of $\theta_j = 1/(\lambda_j - \sigma)$, which are
    /// best when $|\sigma|$ is small compared with the wanted $\lambda_j$; the
    /// cost of a small $|\sigma|$ is the condition number $\approx
    /// \lambda_{\max}/|\sigma| \approx 2\cdot 10^4$ of $A - \sigma B$,
    /// harmless for the factorization, and a huge $\theta_1 = 1/|\sigma|$
    /// for the constant vector, which converges in the first iteration and
    /// is locked (deflated) at once.
    Auto,
    /// A given shift. It must not be an eigenvalue; inside the spectrum the
    /// $k$ eigenvalues nearest to it on both sides come back.
    Value(f64),
}

/// A report of progress, passed to the callback of
/// [`solve_with_progress`](crate::solve_with_progress) after every restart.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Eigenpairs converged (locked) so far, all slices together.
    pub converged: usize,
    /// Eigenpairs wanted.
    pub wanted: usize,
    /// Restarts so far (all slices).
    pub restarts: usize,
    /// Vector solves so far (all slices).
    pub solves: usize,
}

/// Parameters of [`solve`](crate::solve). Every field has a documented default.
#[derive(Debug, Clone)]
pub struct Params {
    /// Number $k$ of eigenpairs wanted. Default [`DEFAULT_K`].
    pub k: usize,
    /// The shift. Default [`Shift::Auto`] (the $k$ smallest eigenvalues of a
    /// Laplacian).
    pub shift: Shift,
    /// Block size $b$ of block Lanczos. `None` (default): with one shift,
    /// chosen from $k$ as
    /// $b = \min(\max(8 \lfloor k/64 \rfloor, 8), 24)$, i.e. 8 for
    /// $k < 128$, 16 for $128 \le k < 192$, 24 above; with spectrum
    /// slicing, 8, whose slices are small
    /// ([`DEFAULT_BLOCK_SIZE`], [`MAX_AUTO_BLOCK_SIZE`]). A larger $k$ needs
    /// a larger basis, whose orthogonalization and restart products are
    /// BLAS-3 with $b$ columns, and more solves, which are several times
    /// cheaper per vector with many right-hand sides: at $k = 200$ a block
    /// of 24 beats a block of 8, at $k = 50$ a block of 8 is fastest
    /// (`docs/PERFORMANCE.md`). An eigenvalue of
    /// exact multiplicity above $b$ may lose copies in exact arithmetic; the
    /// inertia check ([`Params::verify_inertia`]) detects it and reruns with
    /// a fresh random block.
    pub block_size: Option<usize>,
    /// Largest number of columns of the active Krylov basis (locked
    /// vectors excluded), rounded up to a multiple of the block size.
    /// `None` (default): $\max(2k', k' + 4b, 6b)$, and at least $k' + 80$
    /// when $k' \ge 40$ (the wider basis saves restarts and solves there),
    /// where $k'$ is the number of pairs
    /// wanted in the current shift, capped by $n$.
    pub max_basis: Option<usize>,
    /// Convergence threshold on the backward error
    /// $\eta = \lVert A\phi - \lambda B\phi\rVert_2 / ((\lVert A\rVert_1 + |\lambda|\lVert B\rVert_1)\lVert\phi\rVert_2)$
    /// of each pair, computed from the true residual. Default
    /// [`DEFAULT_TOLERANCE`].
    pub tolerance: f64,
    /// Most restarts (per shift) before [`EigenError::NoConvergence`].
    /// Default [`DEFAULT_MAX_RESTARTS`].
    pub max_restarts: usize,
    /// Seed of the random start block. Default 0.
    pub seed: u64,
    /// A start block ($n \times b'$, $b' \le b$ columns used; filled up with
    /// seeded random columns). Default `None`.
    pub start: Option<Mat<f64>>,
    /// Problems with $n \le$ this use the dense solver; so do those with
    /// $3k > n$ as long as $n \le 8\,000$. Default [`DEFAULT_DENSE_THRESHOLD`].
    pub dense_threshold: usize,
    /// Fill-reducing ordering. Default [`Ordering::Amd`].
    pub ordering: Ordering,
    /// Parallelism of the factorization, the solves and the dense kernels.
    /// Default [`Par::Seq`]: on two cores faer's Rayon mode is slower for
    /// every kernel used here (the threads share one memory bus).
    pub par: Par,
    /// Prove that no eigenvalue is missing with an inertia count at a shift
    /// in the gap after the last one found (one more numeric
    /// factorization). Default `true`.
    pub verify_inertia: bool,
    /// How often a failed inertia check restarts the iteration from a fresh
    /// random block (deflated against what was found) before
    /// [`EigenError::MissingEigenvalues`]. Default 3.
    pub inertia_retries: usize,
    /// Above this $k$, spectrum slicing (several shifts) is used with the
    /// automatic shift. Default [`DEFAULT_SLICE_THRESHOLD`].
    pub slice_threshold: usize,
    /// Eigenpairs aimed at per slice. Default [`DEFAULT_SLICE_SIZE`].
    pub slice_size: usize,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            k: DEFAULT_K,
            shift: Shift::Auto,
            block_size: None,
            max_basis: None,
            tolerance: DEFAULT_TOLERANCE,
            max_restarts: DEFAULT_MAX_RESTARTS,
            seed: 0,
            start: None,
            dense_threshold: DEFAULT_DENSE_THRESHOLD,
            ordering: Ordering::Amd,
            par: Par::Seq,
            verify_inertia: true,
            inertia_retries: 3,
            slice_threshold: DEFAULT_SLICE_THRESHOLD,
            slice_size: DEFAULT_SLICE_SIZE,
        }
    }
}

impl Params {
    /// Default parameters for `k` pairs.
    pub fn with_k(k: usize) -> Self {
        Params {
            k,
            ..Params::default()
        }
    }

    /// The block size in use: [`Params::block_size`], or the automatic
    /// choice for the pairs wanted per shift (see there).
    pub fn block(&self) -> usize {
        self.block_size.unwrap_or_else(|| {
            if self.k > self.slice_threshold && self.shift == Shift::Auto {
                // Slicing: measured fastest with the smallest block.
                DEFAULT_BLOCK_SIZE
            } else {
                (DEFAULT_BLOCK_SIZE * (self.k / 64)).clamp(DEFAULT_BLOCK_SIZE, MAX_AUTO_BLOCK_SIZE)
            }
        })
    }

    /// Checks the ranges of the fields.
    ///
    /// # Errors
    /// [`EigenError::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<(), EigenError> {
        let bad = |name, value: String, requirement| {
            Err(EigenError::InvalidParameter {
                name,
                value,
                requirement,
            })
        };
        if self.k == 0 {
            return bad("k", "0".into(), "at least 1");
        }
        if self.block_size == Some(0) {
            return bad("block_size", "0".into(), "at least 1");
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0 && self.tolerance < 1.0) {
            return bad(
                "tolerance",
                format!("{}", self.tolerance),
                "finite, in (0, 1)",
            );
        }
        if let Shift::Value(s) = self.shift
            && !s.is_finite()
        {
            return bad("shift", format!("{s}"), "finite");
        }
        if let Some(m) = self.max_basis
            && m < 2 * self.block()
        {
            return bad("max_basis", format!("{m}"), "at least twice the block size");
        }
        if self.slice_size == 0 {
            return bad("slice_size", "0".into(), "at least 1");
        }
        Ok(())
    }
}
