//! The factorization $A - \sigma B = P L D L^\top P^\top$ (faer's sparse
//! supernodal $LDL^\top$ with a fill-reducing ordering), its solves, and
//! its inertia.
//!
//! The symbolic part (ordering, elimination tree, supernodes) depends only
//! on the union of the patterns of $A$ and $B$: [`Factorization::refactor`]
//! reuses it for a new shift or for new values with the same pattern (another
//! mesh with the same connectivity).

use std::time::Instant;

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::{LdltError, LdltRegularization};
use faer::perm::PermRef;
use faer::prelude::ReborrowMut;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LdltRef, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
    factorize_symbolic_cholesky, supernodal::SupernodalLdltRef,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, MatMut, Par, Side};

use crate::error::EigenError;
use crate::inertia::Inertia;
#[cfg(feature = "nested-dissection")]
use crate::ordering::{NestedDissectionParams, inverse, nested_dissection};
use crate::pencil::{MassMatrix, Pencil};

/// The fill-reducing ordering of the symbolic factorization.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Ordering {
    /// Approximate minimum degree (faer's AMD). The default: it gives the
    /// shortest factor on real meshes, and the eigensolve is at least as
    /// fast with it as with nested dissection even on icospheres, where
    /// the latter's factor is shorter.
    #[default]
    Amd,
    /// The natural order (no permutation): only for tests and comparisons;
    /// the fill is catastrophic on meshes.
    Natural,
    /// Graph nested dissection
    /// ([`nested_dissection`](crate::ordering::nested_dissection):
    /// multilevel vertex separators, AMD on parts of at most 200 vertices)
    /// with the default
    /// [`NestedDissectionParams`](crate::ordering::NestedDissectionParams),
    /// passed to faer as a custom permutation. Needs the
    /// `nested-dissection` feature.
    ///
    /// Not the default. On icospheres it shortens the factor (by a fifth
    /// at 40,962 vertices, as nested-dissection theory for planar graphs
    /// predicts: $O(n \log n)$ fill, Lipton, Rose & Tarjan 1979), but on
    /// real meshes (thin limbs, uneven sampling) the factor is 20–33 %
    /// longer than AMD's, and computing the ordering takes about six times
    /// as long as AMD with its symbolic analysis, which eats the faster
    /// solves of a full eigensolve. Measurements:
    /// `docs/PERFORMANCE.md`.
    #[cfg(feature = "nested-dissection")]
    NestedDissection,
    /// Nested dissection with explicit parameters (for tuning and
    /// measurements). Needs the `nested-dissection` feature.
    #[cfg(feature = "nested-dissection")]
    NestedDissectionWith(NestedDissectionParams),
}

/// The union pattern of $A$ and $B$ and where each of their stored values
/// goes in it.
#[derive(Debug, Clone)]
struct UnionPattern {
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// Position in the union of the `i`-th stored value of $A$.
    a_pos: Vec<usize>,
    /// Position in the union of the `i`-th stored value of a sparse $B$, or
    /// of the diagonal entry `i` of a diagonal $B$.
    b_pos: Vec<usize>,
}

impl UnionPattern {
    fn new(pencil: &Pencil<'_>) -> UnionPattern {
        let n = pencil.n();
        let a = pencil.a();
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::with_capacity(a.compute_nnz() + n);
        let mut a_pos = vec![0; a.compute_nnz()];
        let b_len = match pencil.b() {
            MassMatrix::Diagonal(d) => d.len(),
            MassMatrix::Sparse(m) => m.compute_nnz(),
        };
        let mut b_pos = vec![0; b_len];
        // Offsets of each column's values in the raw value arrays.
        let a_off = col_offsets(a);
        let b_off = match pencil.b() {
            MassMatrix::Sparse(m) => col_offsets(m),
            MassMatrix::Diagonal(_) => Vec::new(),
        };
        // (row, source: 0 = A / 1 = B, index in the source's values)
        let mut entries: Vec<(usize, u8, usize)> = Vec::new();
        col_ptr.push(0);
        for j in 0..n {
            entries.clear();
            for (k, r) in a.row_idx_of_col_raw(j).iter().enumerate() {
                entries.push((*r, 0, a_off[j] + k));
            }
            match pencil.b() {
                MassMatrix::Diagonal(_) => entries.push((j, 1, j)),
                MassMatrix::Sparse(m) => {
                    for (k, r) in m.row_idx_of_col_raw(j).iter().enumerate() {
                        entries.push((*r, 1, b_off[j] + k));
                    }
                }
            }
            entries.sort_unstable();
            let mut last = usize::MAX;
            for &(r, src, idx) in &entries {
                if r != last {
                    row_idx.push(r);
                    last = r;
                }
                let pos = row_idx.len() - 1;
                if src == 0 {
                    a_pos[idx] = pos;
                } else {
                    b_pos[idx] = pos;
                }
            }
            col_ptr.push(row_idx.len());
        }
        UnionPattern {
            col_ptr,
            row_idx,
            a_pos,
            b_pos,
        }
    }

    /// The values of $A - \sigma B$ in the union pattern.
    fn shifted_values(&self, pencil: &Pencil<'_>, sigma: f64, out: &mut Vec<f64>) {
        out.clear();
        out.resize(self.row_idx.len(), 0.0);
        let a = pencil.a();
        let mut k = 0;
        for j in 0..a.ncols() {
            for v in a.val_of_col(j) {
                out[self.a_pos[k]] += v;
                k += 1;
            }
        }
        match pencil.b() {
            MassMatrix::Diagonal(d) => {
                for (i, v) in d.iter().enumerate() {
                    out[self.b_pos[i]] -= sigma * v;
                }
            }
            MassMatrix::Sparse(m) => {
                let mut k = 0;
                for j in 0..m.ncols() {
                    for v in m.val_of_col(j) {
                        out[self.b_pos[k]] -= sigma * v;
                        k += 1;
                    }
                }
            }
        }
    }

    /// Whether `pencil` has exactly the patterns this was built from.
    fn matches(&self, pencil: &Pencil<'_>) -> bool {
        let n = pencil.n();
        let a_ok = pencil.a().compute_nnz() == self.a_pos.len() && self.col_ptr.len() == n + 1;
        let b_ok = match pencil.b() {
            MassMatrix::Diagonal(d) => d.len() == self.b_pos.len(),
            MassMatrix::Sparse(m) => m.compute_nnz() == self.b_pos.len(),
        };
        a_ok && b_ok
    }
}

fn col_offsets(m: SparseColMatRef<'_, usize, f64>) -> Vec<usize> {
    let mut off = Vec::with_capacity(m.ncols() + 1);
    let mut acc = 0;
    for j in 0..m.ncols() {
        off.push(acc);
        acc += m.row_idx_of_col_raw(j).len();
    }
    off.push(acc);
    off
}

/// A numeric $LDL^\top$ factorization of $K = A - \sigma B$ with its
/// reusable symbolic part: the shift-invert solves $K^{-1} X$ and the
/// inertia of $K$.
///
/// $LDL^\top$ (no pivoting beyond the fill-reducing order) rather than
/// $LL^\top$, so that interior shifts (indefinite $K$, spectrum slicing)
/// work too and the signs of $D$ count eigenvalues below $\sigma$
/// (Sylvester's law of inertia). For a positive definite $K$ it is as
/// stable as Cholesky. The supernodal variant is forced, so that the
/// pivots can be read from the diagonal blocks.
#[derive(Debug)]
pub struct Factorization {
    pattern: UnionPattern,
    symbolic: SymbolicCholesky<usize>,
    k_values: Vec<f64>,
    l_values: Vec<f64>,
    sigma: f64,
    inertia: Inertia,
    par: Par,
    symbolic_seconds: f64,
    numeric_seconds: f64,
    /// Scratch of the interleaved solve, reused across calls.
    rows: std::sync::Mutex<Vec<[f64; crate::supernodal_solve::WIDTH]>>,
}

impl Factorization {
    /// Symbolic and numeric factorization of $A - \sigma B$.
    ///
    /// # Errors
    /// [`EigenError::SingularShift`] on a zero pivot;
    /// [`EigenError::Factorization`] when memory runs out.
    pub fn new(
        pencil: &Pencil<'_>,
        sigma: f64,
        ordering: Ordering,
        par: Par,
    ) -> Result<Self, EigenError> {
        let t0 = Instant::now();
        let pattern = UnionPattern::new(pencil);
        let n = pencil.n();
        let sym = SymbolicSparseColMat::new_checked(
            n,
            n,
            pattern.col_ptr.clone(),
            None,
            pattern.row_idx.clone(),
        );
        #[cfg(feature = "nested-dissection")]
        let nd_perm = match ordering {
            Ordering::NestedDissection => Some(NestedDissectionParams::default()),
            Ordering::NestedDissectionWith(p) => Some(p),
            Ordering::Amd | Ordering::Natural => None,
        }
        .map(|p| {
            nested_dissection(n, &pattern.col_ptr, &pattern.row_idx, &p).map(|fwd| {
                let inv = inverse(&fwd);
                (fwd, inv)
            })
        })
        .transpose()?;
        #[cfg(not(feature = "nested-dissection"))]
        let nd_perm: Option<(Vec<usize>, Vec<usize>)> = None;
        let ord = match (&nd_perm, ordering) {
            (Some((fwd, inv)), _) => SymmetricOrdering::Custom(PermRef::new_checked(fwd, inv, n)),
            (None, Ordering::Natural) => SymmetricOrdering::Identity,
            (None, _) => SymmetricOrdering::Amd,
        };
        let symbolic = factorize_symbolic_cholesky(
            sym.as_ref(),
            Side::Lower,
            ord,
            CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
                ..Default::default()
            },
        )
        .map_err(|e| EigenError::Factorization(format!("{e:?}")))?;
        let symbolic_seconds = t0.elapsed().as_secs_f64();
        let mut f = Factorization {
            pattern,
            l_values: vec![0.0; symbolic.len_val()],
            symbolic,
            k_values: Vec::new(),
            sigma,
            inertia: Inertia::default(),
            par,
            symbolic_seconds,
            numeric_seconds: 0.0,
            rows: std::sync::Mutex::new(Vec::new()),
        };
        f.refactor(pencil, sigma)?;
        Ok(f)
    }

    /// A new numeric factorization for the shift `sigma` and the values of
    /// `pencil`, reusing the symbolic part. `pencil` must have the patterns
    /// of the one this was built with (same connectivity).
    ///
    /// # Errors
    /// [`EigenError::InvalidPencil`] when the patterns differ (by size or
    /// number of entries); [`EigenError::SingularShift`] on a zero pivot.
    pub fn refactor(&mut self, pencil: &Pencil<'_>, sigma: f64) -> Result<(), EigenError> {
        if !self.pattern.matches(pencil) {
            return Err(EigenError::InvalidPencil(
                "refactor: the pencil does not have the pattern of the symbolic factorization"
                    .into(),
            ));
        }
        let t0 = Instant::now();
        self.pattern
            .shifted_values(pencil, sigma, &mut self.k_values);
        let inertia = factor_numeric(
            &self.symbolic,
            &self.pattern,
            &self.k_values,
            &mut self.l_values,
            self.par,
        )
        .map_err(|pivot| EigenError::SingularShift { sigma, pivot })?;
        self.sigma = sigma;
        self.inertia = inertia;
        self.numeric_seconds = t0.elapsed().as_secs_f64();
        Ok(())
    }

    /// The inertia of $A - \sigma' B$ at another shift, from a temporary
    /// numeric factorization that reuses the symbolic part (this
    /// factorization is unchanged).
    ///
    /// # Errors
    /// [`EigenError::SingularShift`] when `sigma` is (numerically) an
    /// eigenvalue.
    pub fn inertia_at(&self, pencil: &Pencil<'_>, sigma: f64) -> Result<Inertia, EigenError> {
        if !self.pattern.matches(pencil) {
            return Err(EigenError::InvalidPencil(
                "inertia_at: the pencil does not have the pattern of the symbolic factorization"
                    .into(),
            ));
        }
        let mut k = Vec::new();
        self.pattern.shifted_values(pencil, sigma, &mut k);
        let mut l = vec![0.0; self.symbolic.len_val()];
        factor_numeric(&self.symbolic, &self.pattern, &k, &mut l, self.par)
            .map_err(|pivot| EigenError::SingularShift { sigma, pivot })
    }

    /// The shift $\sigma$ of the current numeric factorization.
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// The inertia of $A - \sigma B$: `negative` is the number of
    /// eigenvalues of the pencil below $\sigma$.
    pub fn inertia(&self) -> Inertia {
        self.inertia
    }

    /// Number of stored values of the factor (nonzeros of $L$ in the
    /// supernodal layout, diagonal blocks counted fully).
    pub fn factor_len(&self) -> usize {
        self.symbolic.len_val()
    }

    /// Seconds of the symbolic factorization (ordering included).
    pub fn symbolic_seconds(&self) -> f64 {
        self.symbolic_seconds
    }

    /// Seconds of the last numeric factorization.
    pub fn numeric_seconds(&self) -> f64 {
        self.numeric_seconds
    }

    /// `rhs` ← $(A - \sigma B)^{-1}$ `rhs`, all columns at once.
    ///
    /// Three or more columns go through the interleaved supernodal solve of
    /// `supernodal_solve`: the right-hand sides in groups of eight stored
    /// by rows, so that each stored value of $L$ updates a whole 8-wide row
    /// (one cache line) and each row below a supernode is updated once per
    /// group of up to eight of its columns. Why not faer's column-major
    /// solve: on mesh factors the solve waits on scattered rows, not on
    /// arithmetic, and touching each row once per group makes this one
    /// 1.4–2× faster for 8 right-hand sides. One or two columns go to
    /// faer's solve, which is as fast there.
    ///
    /// # Panics
    /// If `rhs.nrows()` is not $n$.
    pub fn solve_in_place(&self, rhs: MatMut<'_, f64>) {
        self.solve_scaled_in_place(rhs, None);
    }

    /// `rhs` ← $(A - \sigma B)^{-1} S$ `rhs` with $S = \operatorname{diag}$(`scale`)
    /// (or $I$): the shift-invert operator $T = (A - \sigma B)^{-1} B$
    /// of a diagonal $B$ in one pass, the scaling fused into the gather of
    /// the interleaved solve.
    ///
    /// # Panics
    /// If `rhs.nrows()` or `scale.len()` is not $n$.
    pub fn solve_scaled_in_place(&self, rhs: MatMut<'_, f64>, scale: Option<&[f64]>) {
        let n = self.symbolic.nrows();
        assert_eq!(rhs.nrows(), n, "solve_in_place: wrong number of rows");
        assert!(
            scale.is_none_or(|s| s.len() == n),
            "solve_scaled_in_place: wrong scale length"
        );
        match self.symbolic.raw() {
            // One or two columns: faer's solve is as fast (faster for one).
            SymbolicCholeskyRaw::Supernodal(sym) if rhs.ncols() > 2 => {
                let perm = self.symbolic.perm().map(|p| p.arrays().0);
                // A concurrent caller gets a fresh buffer instead of waiting.
                let mut fresh = Vec::new();
                let mut guard = self.rows.try_lock();
                let buf = match guard.as_deref_mut() {
                    Ok(b) => b,
                    Err(_) => &mut fresh,
                };
                crate::supernodal_solve::solve_in_place(sym, &self.l_values, perm, scale, rhs, buf);
            }
            _ => {
                let mut rhs = rhs;
                if let Some(d) = scale {
                    for j in 0..rhs.ncols() {
                        let mut c = rhs.rb_mut().col_mut(j);
                        for (i, di) in d.iter().enumerate() {
                            c[i] *= di;
                        }
                    }
                }
                self.solve_in_place_reference(rhs);
            }
        }
    }

    /// faer's own solve ([`LdltRef::solve_in_place_with_conj`]), the
    /// reference the interleaved solve is tested and benchmarked against.
    #[doc(hidden)]
    pub fn solve_in_place_reference(&self, rhs: MatMut<'_, f64>) {
        let k = rhs.ncols();
        let mut mem = MemBuffer::new(self.symbolic.solve_in_place_scratch::<f64>(k, self.par));
        let ldlt = LdltRef::new(&self.symbolic, &self.l_values);
        ldlt.solve_in_place_with_conj(Conj::No, rhs, self.par, MemStack::new(&mut mem));
    }
}

/// Numeric $LDL^\top$ of the values `k` (union pattern) into `l`; returns the
/// inertia, or the index of a zero pivot.
fn factor_numeric(
    symbolic: &SymbolicCholesky<usize>,
    pattern: &UnionPattern,
    k: &[f64],
    l: &mut [f64],
    par: Par,
) -> Result<Inertia, usize> {
    let n = symbolic.nrows();
    // SAFETY-free construction: the pattern was built sorted and in bounds.
    let sym = SymbolicSparseColMat::new_checked(
        n,
        n,
        pattern.col_ptr.clone(),
        None,
        pattern.row_idx.clone(),
    );
    let mat = SparseColMatRef::new(sym.as_ref(), k);
    let mut mem =
        MemBuffer::new(symbolic.factorize_numeric_ldlt_scratch::<f64>(par, Default::default()));
    symbolic
        .factorize_numeric_ldlt(
            l,
            mat,
            Side::Lower,
            LdltRegularization::default(),
            par,
            MemStack::new(&mut mem),
            Default::default(),
        )
        .map_err(|e| match e {
            LdltError::ZeroPivot { index } => index,
        })?;
    let mut inertia = Inertia::default();
    match symbolic.raw() {
        SymbolicCholeskyRaw::Supernodal(s) => {
            let f = SupernodalLdltRef::new(s, l);
            for i in 0..s.n_supernodes() {
                let node = f.supernode(i);
                let v = node.val();
                for j in 0..v.ncols() {
                    inertia.add_pivot(v[(j, j)]);
                }
            }
        }
        SymbolicCholeskyRaw::Simplicial(s) => {
            // faer chooses the simplicial variant despite
            // `FORCE_SUPERNODAL` when the ordering reports no flops (a
            // diagonal pattern: every unknown isolated). Each column of its
            // unit-lower L stores D's entry first.
            let col_ptr = s.factor().col_ptr();
            for &p in &col_ptr[..n] {
                inertia.add_pivot(l[p]);
            }
        }
    }
    if inertia.zero > 0 {
        return Err(0);
    }
    Ok(inertia)
}
