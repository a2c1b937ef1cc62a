//! $B$-orthogonalization of a new block against the basis, with BLAS-3
//! kernels: classical Gram–Schmidt repeated until a pass removes little
//! ("twice is enough", Giraud et al. 2005), then SVQB (Stathopoulos & Wu
//! 2002), a Cholesky-QR variant through the eigendecomposition of the Gram
//! matrix that handles rank deficiency: directions below the noise level
//! are replaced by random ones and get zero rows in $R$.

use faer::linalg::matmul::matmul;
use faer::prelude::{Reborrow, ReborrowMut};
use faer::{Accum, Mat, MatMut, MatRef, Par, Side};

use crate::kernels::{col, dot};
use crate::operator::Operator;
use crate::rng::SplitMix64;

/// A pass of Gram–Schmidt is repeated when it shrinks some column's
/// $B$-norm below this fraction (Kahan–Parlett's $1/\sqrt 2$).
const REPEAT_RATIO: f64 = std::f64::consts::FRAC_1_SQRT_2;
/// At most this many Gram–Schmidt passes.
const MAX_PASSES: usize = 3;
/// A direction whose $B$-norm is below this fraction of the block's norm
/// before projection is numerical noise and is replaced.
const RANK_TOL: f64 = 1e-13;
/// A Gram–Schmidt coefficient $|c_{ij}| \le$ this × $\lVert w_j\rVert_B$
/// (the column's norm before the pass) is not subtracted: the column is
/// already orthogonal to $v_i$ to rounding, and skipping the update of a
/// whole segment of $V$ saves a pass over those columns. The block Lanczos
/// recurrence keeps the new block orthogonal to the recent active columns
/// to nearly rounding level, while its components along the locked vectors
/// are amplified by each application of $T$ (by $\theta_{\text{locked}} /
/// \theta$), so in practice the update runs against the locked vectors and
/// the local range. A skipped correction perturbs orthogonality by at most
/// this relative amount, far below the $10^{-10}$ asked of
/// $\Phi^\top B \Phi$; a threshold of $10^{-10}$ saved no time and left
/// $\Phi^\top B \Phi - I$ a hundred times larger.
const NEGLIGIBLE: f64 = 1e-12;
/// Columns of the active basis per segment of the conditional update.
const SEGMENT: usize = 32;
/// After SVQB, the block is projected once more when a kept direction had
/// less than this fraction of the block's norm before projection.
const REPROJECT_RATIO: f64 = 1e-5;

/// $B$-norms of the columns of `w` given `bw` = $B$ `w`.
fn b_norms(w: MatRef<'_, f64>, bw: MatRef<'_, f64>) -> Vec<f64> {
    (0..w.ncols())
        .map(|j| dot(&col(w, j), &col(bw, j)).max(0.0).sqrt())
        .collect()
}

/// `w` ← `w` − `v` (`v`ᵀ $B$ `w`) until the norms settle; returns the
/// accumulated coefficients (`v.ncols()` × `w.ncols()`). `bw` holds
/// $B$ `w` on entry and is kept equal to $B$ `w` on return.
///
/// The first `locked` columns of `v` are converged eigenvectors: the
/// components of a new block along them are of the order of their
/// residuals, so one pass removes them to rounding and the repeated passes
/// run against the other columns only.
///
/// `local`, when given, is the range of columns of `v` along which the
/// block has components in exact arithmetic (for $w = T f$ in block
/// Lanczos: the columns coupled to $f$ by the block-tridiagonal/arrow
/// structure of $H$). A first, cheap pass projects against those only;
/// it is always followed by at least one pass against all columns (the
/// first of them including the locked ones), repeated by the usual
/// norm-loss rule. The components left by the local pass are of the
/// order of the basis' loss of orthogonality, so the full passes see the
/// same situation as the second pass of classical Gram–Schmidt twice.
pub(crate) fn project_out<O: Operator>(
    op: &O,
    v: MatRef<'_, f64>,
    locked: usize,
    local: Option<std::ops::Range<usize>>,
    w: MatMut<'_, f64>,
    bw: MatMut<'_, f64>,
    par: Par,
) -> Mat<f64> {
    let mut w = w;
    let mut bw = bw;
    let b = w.ncols();
    let mut c = Mat::<f64>::zeros(v.ncols(), b);
    if v.ncols() == 0 {
        return c;
    }
    let mut before = b_norms(w.rb(), bw.rb());
    let mut cp = Mat::<f64>::zeros(v.ncols(), b);
    // Pass 0 is the local one when `local` is given; the full passes
    // follow (the first of them over every column).
    let local = local.filter(|r| r.start <= r.end && r.end <= v.ncols());
    let first_full = usize::from(local.is_some());
    for pass in 0..MAX_PASSES + first_full {
        let (from, to) = match &local {
            Some(r) if pass == 0 => (r.start, r.end),
            _ if pass == first_full => (0, v.ncols()),
            _ => (locked.min(v.ncols()), v.ncols()),
        };
        let vv = v.subcols(from, to - from);
        let mut cpp = cp.as_mut().subrows_mut(from, to - from);
        matmul(
            cpp.rb_mut(),
            Accum::Replace,
            vv.transpose(),
            bw.rb(),
            1.0,
            par,
        );
        // The update w ← w − V C, segment by segment, only where some
        // coefficient is above rounding level (see `NEGLIGIBLE`).
        let mut updated = false;
        let mut s0 = from;
        while s0 < to {
            let s1 = if s0 < locked {
                locked.min(to)
            } else {
                (s0 + SEGMENT).min(to)
            };
            let seg = cpp.rb().subrows(s0 - from, s1 - s0);
            let needed = (0..b).any(|j| {
                let lim = NEGLIGIBLE * before[j];
                (0..seg.nrows()).any(|i| seg[(i, j)].abs() > lim)
            });
            if needed {
                matmul(
                    w.rb_mut(),
                    Accum::Add,
                    v.subcols(s0, s1 - s0),
                    seg,
                    -1.0,
                    par,
                );
                let mut cs = c.as_mut().subrows_mut(s0, s1 - s0);
                cs += seg;
                updated = true;
            }
            s0 = s1;
        }
        if !updated {
            if pass >= first_full {
                break;
            }
            continue;
        }
        op.apply_b(bw.rb_mut(), w.rb());
        let after = b_norms(w.rb(), bw.rb());
        let settled = after
            .iter()
            .zip(&before)
            .all(|(a, bf)| *a >= REPEAT_RATIO * bf);
        before = after;
        if settled && pass >= first_full {
            break;
        }
    }
    c
}

/// SVQB: `w` ← `w` $M$ with `w`ᵀ $B$ `w` = $I$ afterwards; returns $R$ with
/// `w_old` ≈ `w_new` $R$ and the number of directions that were replaced
/// by random ones (their rows of $R$ are zero). `scale` is the reference
/// $B$-norm below which (times [`RANK_TOL`]) a direction is noise. The
/// third value is the smallest singular value kept. `bw` is $B$ `w` on
/// entry (not updated).
fn svqb(
    w: MatMut<'_, f64>,
    bw: MatRef<'_, f64>,
    chunk: MatMut<'_, f64>,
    scale: f64,
    rng: &mut SplitMix64,
    par: Par,
) -> (Mat<f64>, usize, f64) {
    let mut w = w;
    let b = w.ncols();
    let mut g = Mat::<f64>::zeros(b, b);
    matmul(g.as_mut(), Accum::Replace, w.rb().transpose(), bw, 1.0, par);
    let g = Mat::<f64>::from_fn(b, b, |i, j| 0.5 * (g[(i, j)] + g[(j, i)]));
    let Ok(eig) = g.self_adjoint_eigen(Side::Lower) else {
        // The eigensolver of a tiny symmetric matrix does not fail on finite
        // input; treat a failure as total rank loss.
        randomize(w.rb_mut(), 0, b, rng);
        return (Mat::zeros(b, b), b, 0.0);
    };
    let u = eig.U();
    let thresh = (RANK_TOL * scale).powi(2);
    let mut m = Mat::<f64>::zeros(b, b);
    let mut r = Mat::<f64>::zeros(b, b);
    let mut kept = Vec::new();
    for j in 0..b {
        let s = eig.S()[j];
        if s > thresh && s.is_finite() {
            kept.push(j);
        }
    }
    for (col, &j) in kept.iter().enumerate() {
        let s = eig.S()[j].sqrt();
        for i in 0..b {
            m[(i, col)] = u[(i, j)] / s;
            r[(col, i)] = u[(i, j)] * s;
        }
    }
    // w ← w M in place, by row chunks of `chunk`'s size.
    super::restart::multiply_in_place_with(w.rb_mut(), m.as_ref(), chunk, par);
    let deficient = b - kept.len();
    if deficient > 0 {
        randomize(w.rb_mut(), kept.len(), b, rng);
    }
    let smallest = kept.first().map_or(0.0, |&j| eig.S()[j].sqrt());
    (r, deficient, smallest)
}

/// Fills columns `from..to` with seeded random entries in $[-1, 1)$.
pub(crate) fn randomize(w: MatMut<'_, f64>, from: usize, to: usize, rng: &mut SplitMix64) {
    let mut w = w;
    for j in from..to {
        for i in 0..w.nrows() {
            w[(i, j)] = rng.symmetric();
        }
    }
}

/// Rows of the in-place $W M$ product's scratch in SVQB (8 KiB for
/// $b = 8$: it stays in the L1 cache).
const SVQB_CHUNK: usize = 128;

/// Preallocated blocks for [`orthonormalize`], reused by every block step
/// of a run: $B W$ ($n \times b$) and the chunk of the in-place product.
#[derive(Debug)]
pub(crate) struct Scratch {
    bw: Mat<f64>,
    chunk: Mat<f64>,
}

impl Scratch {
    pub(crate) fn new(n: usize, b: usize) -> Self {
        Scratch {
            bw: Mat::zeros(n, b),
            chunk: Mat::zeros(SVQB_CHUNK.min(n).max(1), b),
        }
    }
}

/// Makes `w` $B$-orthonormal and $B$-orthogonal to `v`: on return
/// `w_old` = `v` $C$ + `w` $R$ (to rounding). Returns $(C, R)$. `local`
/// as in [`project_out`].
#[allow(clippy::too_many_arguments)]
pub(crate) fn orthonormalize<O: Operator>(
    op: &O,
    v: MatRef<'_, f64>,
    locked: usize,
    local: Option<std::ops::Range<usize>>,
    w: MatMut<'_, f64>,
    scratch: &mut Scratch,
    rng: &mut SplitMix64,
    par: Par,
) -> (Mat<f64>, Mat<f64>) {
    let mut w = w;
    let b = w.ncols();
    let Scratch { bw, chunk } = scratch;
    let mut bw = bw.as_mut().subcols_mut(0, b);
    let mut chunk = chunk.as_mut().subcols_mut(0, b);
    op.apply_b(bw.rb_mut(), w.rb());
    let scale = b_norms(w.rb(), bw.rb()).into_iter().fold(0.0, f64::max);
    let mut c = project_out(op, v, locked, local, w.rb_mut(), bw.rb_mut(), par);
    let (r1, deficient, smallest) = svqb(w.rb_mut(), bw.rb(), chunk.rb_mut(), scale, rng, par);
    op.apply_b(bw.rb_mut(), w.rb());
    // Second round: re-project when random columns came in or a column was
    // scaled up strongly (its orthogonality to `v` is then only
    // ε·scale/smallest), and re-orthonormalize within the block.
    if deficient > 0 || smallest < REPROJECT_RATIO * scale {
        let c2 = project_out(op, v, locked, None, w.rb_mut(), bw.rb_mut(), par);
        // w_old = v C + w₁ R₁, w₁ = v C₂ + w₂  ⇒  C += C₂ R₁.
        matmul(c.as_mut(), Accum::Add, c2.as_ref(), r1.as_ref(), 1.0, par);
    }
    let (r2, _, _) = svqb(w.rb_mut(), bw.rb(), chunk.rb_mut(), 1.0, rng, par);
    let mut r = Mat::<f64>::zeros(b, b);
    matmul(
        r.as_mut(),
        Accum::Replace,
        r2.as_ref(),
        r1.as_ref(),
        1.0,
        par,
    );
    (c, r)
}
