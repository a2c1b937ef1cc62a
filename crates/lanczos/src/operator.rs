//! The operator the block Lanczos iteration sees: shift-invert
//! $T = (A - \sigma B)^{-1} B$ on blocks, the $B$ inner product, and
//! $(A - \sigma B)$ itself for true residuals. The iteration knows nothing
//! else about the problem (no meshes, no sparse formats).

use faer::prelude::Reborrow;
use faer::{Mat, MatMut, MatRef};

use crate::pencil::{MassMatrix, Pencil};
use crate::shift_invert::Factorization;

/// A shift-invert operator for $A x = \lambda B x$ with shift $\sigma$.
///
/// $T = (A - \sigma B)^{-1} B$ is self-adjoint in the $B$ inner product
/// $\langle x, y \rangle_B = x^\top B y$; its eigenvalues are
/// $\theta = 1 / (\lambda - \sigma)$ with the same eigenvectors, so the
/// eigenvalues of the pencil nearest $\sigma$ are those of $T$ largest in
/// modulus. All methods act on blocks (`n × b` column-major matrices).
pub trait Operator {
    /// The size $n$.
    fn n(&self) -> usize;
    /// The shift $\sigma$.
    fn sigma(&self) -> f64;
    /// `x` ← $(A - \sigma B)^{-1} B$ `x` (one factorization solve with
    /// `x.ncols()` right-hand sides).
    fn apply(&self, x: MatMut<'_, f64>);
    /// `out` ← $B$ `x`.
    fn apply_b(&self, out: MatMut<'_, f64>, x: MatRef<'_, f64>);
    /// `out` ← $(A - \sigma B)$ `x` (for true residuals
    /// $A\phi - \lambda B\phi = (A - \sigma B)\phi - (\lambda - \sigma) B \phi$).
    fn apply_shifted(&self, out: MatMut<'_, f64>, x: MatRef<'_, f64>);
    /// Norms $(\lVert A \rVert, \lVert B \rVert)$ used to scale residuals
    /// into backward errors.
    fn norms(&self) -> (f64, f64);
}

/// [`Operator`] for a sparse [`Pencil`] and a [`Factorization`] of
/// $A - \sigma B$.
#[derive(Debug)]
pub struct PencilOperator<'p, 'f> {
    pencil: Pencil<'p>,
    factorization: &'f Factorization,
    norm_a: f64,
    norm_b: f64,
}

impl<'p, 'f> PencilOperator<'p, 'f> {
    /// Wraps a pencil and a factorization of it (at the factorization's shift).
    pub fn new(pencil: Pencil<'p>, factorization: &'f Factorization) -> Self {
        PencilOperator {
            norm_a: pencil.norm1_a(),
            norm_b: pencil.norm1_b(),
            pencil,
            factorization,
        }
    }
}

impl Operator for PencilOperator<'_, '_> {
    fn n(&self) -> usize {
        self.pencil.n()
    }

    fn sigma(&self) -> f64 {
        self.factorization.sigma()
    }

    fn apply(&self, x: MatMut<'_, f64>) {
        let mut x = x;
        if let MassMatrix::Diagonal(d) = self.pencil.b() {
            // B fused into the solve's gather: no n × b temporary.
            self.factorization.solve_scaled_in_place(x, Some(d));
            return;
        }
        let mut bx = Mat::<f64>::zeros(x.nrows(), x.ncols());
        self.pencil.apply_b(bx.as_mut(), x.rb());
        self.factorization.solve_in_place(bx.as_mut());
        x.copy_from(&bx);
    }

    fn apply_b(&self, out: MatMut<'_, f64>, x: MatRef<'_, f64>) {
        self.pencil.apply_b(out, x);
    }

    fn apply_shifted(&self, out: MatMut<'_, f64>, x: MatRef<'_, f64>) {
        self.pencil
            .apply_shifted(out, x, self.factorization.sigma());
    }

    fn norms(&self) -> (f64, f64) {
        (self.norm_a, self.norm_b)
    }
}
