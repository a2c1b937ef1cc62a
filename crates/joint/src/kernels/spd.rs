//! Batched inverses of small symmetric positive definite matrices: the
//! $L\times L$ cores of the Woodbury preconditioner, one per column $j$,
//! and the data movement that feeds them.
//!
//! The $k$ matrices are independent and of one size, so they are inverted
//! side by side, one matrix per SIMD lane (four at AVX2 width): every
//! operation of the scalar algorithm becomes one vector operation, with no
//! horizontal sums or branches on the data. At $L = 40$ a batch of four
//! packed lower triangles ($820$ vectors, 26 KB) stays in L1 for the whole
//! inversion. Moving the matrices into and out of this lane-interleaved
//! layout is a transposition, done by $4\times 4$ blocks in registers.
//!
//! The inversion is the symmetric sweep (Gauss–Jordan on the packed lower
//! triangle without pivoting, Goodnight 1979): sweeping pivot $q$ of a
//! symmetric $A$ with $p = a_{qq}$ and $u = A e_q$ replaces
//! $$a_{ij} \leftarrow a_{ij} - u_i u_j/p\ (i, j \ne q),\qquad
//! a_{iq} \leftarrow u_i/p\ (i \ne q),\qquad a_{qq} \leftarrow -1/p,$$
//! and sweeping every pivot of a symmetric positive definite $A$ leaves
//! $-A^{-1}$. The pivots are those of the Cholesky factorization squared
//! (the successive Schur complements), positive for a definite $A$; the
//! cost, $L^3/2$ multiply-adds, is that of a Cholesky factorization, a
//! triangular inverse and the product of the inverse factors together.
//! [`BLOCK`] pivots are swept per pass over the triangle (a rank-[`BLOCK`]
//! update), which makes the pass bound by the multiply-adds rather than by
//! the loads and stores of the triangle.
//!
//! At the paper's sizes ($k = 20$, $L = 40$) the batched cores take about a
//! third of the time of faer's Cholesky factorization and explicit inverse
//! one matrix at a time, and agree with those to about $10^{-14}$ relative
//! to the largest entry.

use faer::traits::pulp::{Arch, Simd, WithSimd};

/// Runs `op` at AVX2 width where the CPU has it, even with AVX-512: the
/// kernels here are tuned for four lanes (4×4 register transposes, batches
/// of four triangles that stay in L1). At eight lanes a batch is 52 KB, no
/// longer fits in L1, and building the preconditioner is about a quarter
/// slower.
fn at_avx2_width<Op: WithSimd>(op: Op) -> Op::Output {
    #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
    if let Some(simd) = faer::traits::pulp::x86::V3::try_new() {
        return Simd::vectorize(simd, op);
    }
    Arch::new().dispatch(op)
}

/// Index of entry $(a, b)$, $a \ge b$, of the packed lower triangle of an
/// $l\times l$ matrix (column-major: column $b$ holds rows $b..l$).
#[inline(always)]
fn packed(l: usize, a: usize, b: usize) -> usize {
    b * (2 * l - b + 1) / 2 + a - b
}

/// Pivots swept per pass over the triangle: the update of a pass is of
/// rank `BLOCK`, so each entry is loaded and stored once per `BLOCK`
/// multiply-adds instead of once per multiply-add. Eight is the fastest of
/// 1–16 at $L = 40$: the multipliers of a column stay in eight of the
/// sixteen AVX2 registers. A remainder of $L$ is swept by four and by one.
const BLOCK: usize = 8;

/// Columns of $G^\top$ for the pairs of columns `b0..b1`: with `jt` $= J^\top$
/// ($n\times l$), column $(a, b)$ of `out` (an $n\times m$ column-major
/// block, pairs in packed order: $b$ in `b0..b1`, then $a = b, \dots, l-1$;
/// $m = \sum_b (l - b)$) is $J_{a\cdot} \odot J_{b\cdot}$, the products
/// $J_{ac} J_{bc}$ over $c$.
///
/// # Panics
///
/// If `out` does not have $n m$ entries or `b1 > l`.
pub(crate) fn pair_products(jt: &faer::Mat<f64>, b0: usize, b1: usize, out: &mut [f64]) {
    let (n, l) = (jt.nrows(), jt.ncols());
    assert!(b0 <= b1 && b1 <= l);
    let m: usize = (b0..b1).map(|b| l - b).sum();
    assert_eq!(out.len(), m * n);
    struct Op<'a>(&'a faer::Mat<f64>, usize, usize, &'a mut [f64]);
    impl WithSimd for Op<'_> {
        type Output = ();
        #[inline(always)]
        fn with_simd<S: Simd>(self, simd: S) {
            let Op(jt, b0, b1, out) = self;
            let (n, l) = (jt.nrows(), jt.ncols());
            if n == 0 {
                return;
            }
            let mut cols = out.chunks_exact_mut(n);
            for b in b0..b1 {
                let (yh, yt) = S::as_simd_f64s(jt.col_as_slice(b));
                for a in b..l {
                    let Some(dst) = cols.next() else { return };
                    let (dh, dt) = S::as_mut_simd_f64s(dst);
                    let (xh, xt) = S::as_simd_f64s(jt.col_as_slice(a));
                    for ((d, x), y) in dh.iter_mut().zip(xh).zip(yh) {
                        *d = simd.mul_f64s(*x, *y);
                    }
                    for ((d, x), y) in dt.iter_mut().zip(xt).zip(yt) {
                        *d = x * y;
                    }
                }
            }
        }
    }
    at_avx2_width(Op(jt, b0, b1, out));
}

/// `dst[j s + i]` $\leftarrow$ `src[j + i k]` for $j < k$, $i < m$: the
/// $k\times m$ column-major `src` into the rows of stride `s` of `dst`
/// (rows $j$ of length $m$). At four lanes, by $4\times 4$ blocks transposed
/// in registers.
///
/// # Panics
///
/// If `src` does not have $k m$ entries or `dst` is too short.
pub(crate) fn transpose_into(src: &[f64], k: usize, m: usize, dst: &mut [f64], s: usize) {
    assert_eq!(src.len(), k * m);
    assert!(k == 0 || m == 0 || (k - 1) * s + m <= dst.len());
    struct Op<'a>(&'a [f64], usize, usize, &'a mut [f64], usize);
    impl WithSimd for Op<'_> {
        type Output = ();
        #[inline(always)]
        fn with_simd<S: Simd>(self, simd: S) {
            let Op(src, k, m, dst, s) = self;
            let lanes = size_of::<S::f64s>() / size_of::<f64>();
            let (kv, mv) = if lanes == 4 {
                (k / 4 * 4, m / 4 * 4)
            } else {
                (0, 0)
            };
            for j0 in (0..kv).step_by(4) {
                for i0 in (0..mv).step_by(4) {
                    // Entries j0..j0 + 4 of pairs i0..i0 + 4, then pairs of each j.
                    let v: [S::f64s; 4] = std::array::from_fn(|r| {
                        let at = j0 + (i0 + r) * k;
                        S::as_simd_f64s(&src[at..at + 4]).0[0]
                    });
                    let t = simd.deinterleave_shfl_f64s(v);
                    for (r, t) in t.iter().enumerate() {
                        let at = (j0 + r) * s + i0;
                        S::as_mut_simd_f64s(&mut dst[at..at + 4]).0[0] = *t;
                    }
                }
            }
            for j in 0..k {
                let rest = if j < kv { mv } else { 0 };
                for i in rest..m {
                    dst[j * s + i] = src[j + i * k];
                }
            }
        }
    }
    at_avx2_width(Op(src, k, m, dst, s));
}

/// Replaces the $k$ matrices $H_j$ at the start of `buf` by the Woodbury
/// cores $C_j = S_j (I + S_j H_j S_j)^{-1} S_j$, $j = 0, \dots, k-1$,
/// column-major one after another (`buf[j l² ..(j + 1) l²]`, both
/// triangles).
///
/// On entry `buf` holds, for each $j$, the packed lower triangle of the
/// symmetric positive semidefinite $H_j$ in `buf[j p .. (j + 1) p]`,
/// $p = l(l+1)/2$ (column $b$, then row $a \ge b$); $S_j =
/// \operatorname{diag}_a$ `s[j + a k]` (row $j$ of a $k\times l$ column-major
/// matrix). The batches of matrices run from the last to the first: a batch
/// reads its $H_j$ before it writes its $C_j$, and since $l^2 \ge p$ the
/// cores of $j \ge j_0$ cover no $H_j$ with $j < j_0$ still to be read.
///
/// Returns `false` (with `buf` unspecified) when a pivot is not positive and
/// finite, i.e. when $I + S_j H_j S_j$ is not numerically definite or the
/// input is not finite.
///
/// # Panics
///
/// If the lengths do not match $k$ and $l$.
pub(crate) fn woodbury_cores(buf: &mut [f64], s: &[f64], l: usize, k: usize) -> bool {
    assert_eq!(buf.len(), k * l * l);
    assert_eq!(s.len(), k * l);
    at_avx2_width(Cores { buf, s, l, k })
}

struct Cores<'a> {
    buf: &'a mut [f64],
    s: &'a [f64],
    l: usize,
    k: usize,
}

impl WithSimd for Cores<'_> {
    type Output = bool;
    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> bool {
        let Cores { buf: out, s, l, k } = self;
        let lanes = size_of::<S::f64s>() / size_of::<f64>();
        let pairs = l * (l + 1) / 2;
        let starts: Vec<usize> = (0..l).map(|b| packed(l, b, b)).collect();
        let zero = simd.splat_f64s(0.0);
        let one = simd.splat_f64s(1.0);
        // One batch of packed triangles: lane i of entry p is buf[p · lanes + i].
        let mut buf = vec![0.0; pairs * lanes];
        let mut sv = vec![zero; l];
        let mut u = vec![[zero; BLOCK]; l];
        let mut w = vec![[zero; BLOCK]; l];
        for j0 in (0..k).step_by(lanes).rev() {
            let width = lanes.min(k - j0);
            // Four matrices of four lanes: 4 × 4 blocks move by one
            // in-register transpose (vector loads and stores) instead of
            // sixteen scalar moves.
            let blocks = lanes == 4 && width == 4;
            let vector_pairs = if blocks { pairs / 4 * 4 } else { 0 };
            for i in 0..lanes {
                let lane = buf[vector_pairs * lanes..]
                    .iter_mut()
                    .skip(i)
                    .step_by(lanes);
                if i < width {
                    let j = j0 + i;
                    for (x, h) in lane.zip(&out[j * pairs + vector_pairs..(j + 1) * pairs]) {
                        *x = *h;
                    }
                } else {
                    lane.for_each(|x| *x = 0.0);
                }
            }
            let av = S::as_mut_simd_f64s(&mut buf).0;
            for p in (0..vector_pairs).step_by(4) {
                // Entries p..p + 4 of H_{j0 + i}, then lane i of entries p..p + 4.
                let v: [S::f64s; 4] = std::array::from_fn(|i| {
                    let h = &out[(j0 + i) * pairs + p..(j0 + i) * pairs + p + 4];
                    S::as_simd_f64s(h).0[0]
                });
                av[p..p + 4].copy_from_slice(&simd.deinterleave_shfl_f64s(v));
            }
            // A = I + S H S; lanes past k hold the identity (S = 0).
            for (a, x) in sv.iter_mut().enumerate() {
                *x = simd.partial_load_f64s(&s[a * k + j0..a * k + j0 + width]);
            }
            let mut p = 0;
            for b in 0..l {
                for a in b..l {
                    let x = simd.mul_f64s(simd.mul_f64s(sv[a], sv[b]), av[p]);
                    av[p] = if a == b { simd.add_f64s(x, one) } else { x };
                    p += 1;
                }
            }
            let mut ok = simd.less_than_f64s(zero, one);
            let mut q = 0;
            while q < l {
                if l - q >= BLOCK {
                    sweep_block::<S, BLOCK>(simd, av, &mut u, &mut w, &starts, q, &mut ok);
                    q += BLOCK;
                } else if l - q >= 4 {
                    sweep_block::<S, 4>(simd, av, &mut u, &mut w, &starts, q, &mut ok);
                    q += 4;
                } else {
                    sweep_block::<S, 1>(simd, av, &mut u, &mut w, &starts, q, &mut ok);
                    q += 1;
                }
            }
            // All lanes true: the selection keeps one everywhere.
            let kept = simd.select_f64s(ok, one, zero);
            if simd.reduce_min_f64s(kept) != 1.0 {
                return false;
            }
            // C = S A⁻¹ S = −S (swept A) S.
            let mut p = 0;
            for b in 0..l {
                for a in b..l {
                    av[p] = simd.mul_f64s(simd.mul_f64s(sv[a], sv[b]), simd.sub_f64s(zero, av[p]));
                    p += 1;
                }
            }
            // Lane i of packed entry (a, b) to entries (a, b) and (b, a) of core j0 + i.
            let batch = &mut out[j0 * l * l..(j0 + width) * l * l];
            if blocks {
                let entry = |r: usize, c: usize| {
                    if r >= c {
                        starts[c] + r - c
                    } else {
                        starts[r] + c - r
                    }
                };
                let bv = S::as_simd_f64s(&buf).0;
                let vector_rows = l / 4 * 4;
                for c in 0..l {
                    // Rows r0..r0 + 4 of column c of the four cores.
                    for r0 in (0..vector_rows).step_by(4) {
                        let g: [S::f64s; 4] = std::array::from_fn(|r| bv[entry(r0 + r, c)]);
                        let t = simd.deinterleave_shfl_f64s(g);
                        for (core, t) in batch.chunks_exact_mut(l * l).zip(&t) {
                            let dst = &mut core[r0 + c * l..r0 + c * l + 4];
                            S::as_mut_simd_f64s(dst).0[0] = *t;
                        }
                    }
                    for r in vector_rows..l {
                        for (i, core) in batch.chunks_exact_mut(l * l).enumerate() {
                            core[r + c * l] = buf[entry(r, c) * lanes + i];
                        }
                    }
                }
            } else {
                let mut entries = buf.chunks_exact(lanes);
                for b in 0..l {
                    for a in b..l {
                        if let Some(v) = entries.next() {
                            for (core, x) in batch.chunks_exact_mut(l * l).zip(v) {
                                core[a + b * l] = *x;
                                core[b + a * l] = *x;
                            }
                        }
                    }
                }
            }
        }
        true
    }
}

/// $-u (-B^{-1}) = u B^{-1}$ for the row $u$ ($M$ entries used).
#[inline(always)]
fn times_inverse<S: Simd, const M: usize>(
    simd: S,
    u: &[S::f64s; BLOCK],
    nb: &[[S::f64s; M]; M],
) -> [S::f64s; BLOCK] {
    let zero = simd.splat_f64s(0.0);
    let mut w = [zero; BLOCK];
    for (t, x) in w.iter_mut().enumerate().take(M) {
        let mut acc = zero;
        for (r, row) in nb.iter().enumerate() {
            acc = simd.mul_add_f64s(u[r], row[t], acc);
        }
        *x = simd.sub_f64s(zero, acc);
    }
    w
}

/// Sweeps pivots `q0..q0 + M` of the packed lower triangles in `a` (one
/// matrix per lane; `starts` the offsets of the columns) at once: with
/// $Q$ those pivots, $U = A_{:,Q}$ and $B = A_{QQ}$, the $M$ successive
/// sweeps amount to
/// $$A \leftarrow A - U B^{-1} U^\top \text{ off } Q,\qquad
/// A_{iQ} \leftarrow (U B^{-1})_{i\cdot}\ (i \notin Q),\qquad
/// A_{QQ} \leftarrow -B^{-1},$$
/// $B^{-1}$ from sweeping the small $B$ itself. `u` and `w` are work space
/// of $l$ rows (rows $i \notin Q$ of $U$ and $W = U B^{-1}$). `ok` collects,
/// per lane, whether every pivot was positive and finite.
#[inline(always)]
fn sweep_block<S: Simd, const M: usize>(
    simd: S,
    a: &mut [S::f64s],
    u: &mut [[S::f64s; BLOCK]],
    w: &mut [[S::f64s; BLOCK]],
    starts: &[usize],
    q0: usize,
    ok: &mut S::m64s,
) {
    let l = starts.len();
    let zero = simd.splat_f64s(0.0);
    let one = simd.splat_f64s(1.0);
    let inf = simd.splat_f64s(f64::INFINITY);
    // −B⁻¹ by sweeping B (full storage; B_rt with r ≥ t at column q0 + t).
    let mut nb = [[zero; M]; M];
    for r in 0..M {
        for t in 0..=r {
            let x = a[starts[q0 + t] + r - t];
            nb[r][t] = x;
            nb[t][r] = x;
        }
    }
    for r in 0..M {
        let p = nb[r][r];
        // 0 < p < ∞ fails for NaN too.
        *ok = simd.and_m64s(
            *ok,
            simd.and_m64s(simd.less_than_f64s(zero, p), simd.less_than_f64s(p, inf)),
        );
        let rp = simd.div_f64s(one, p);
        let col: [S::f64s; M] = std::array::from_fn(|i| nb[i][r]);
        for (i, row) in nb.iter_mut().enumerate() {
            if i == r {
                continue;
            }
            let f = simd.mul_f64s(col[i], rp);
            for (t, x) in row.iter_mut().enumerate() {
                if t != r {
                    *x = simd.negate_mul_add_f64s(f, col[t], *x);
                }
            }
            row[r] = f;
        }
        for (t, x) in nb[r].iter_mut().enumerate() {
            if t != r {
                *x = simd.mul_f64s(col[t], rp);
            }
        }
        nb[r][r] = simd.sub_f64s(zero, rp);
    }
    // Per row i off Q: U_i, W_i = U_i B⁻¹ = −U_i (−B⁻¹), and A_iQ = W_i.
    // Rows before Q: row i of the columns q0.., M entries in a row.
    for i in 0..q0 {
        let base = starts[i] + q0 - i;
        let ui = &mut u[i];
        ui[..M].copy_from_slice(&a[base..base + M]);
        let wi = times_inverse::<S, M>(simd, ui, &nb);
        a[base..base + M].copy_from_slice(&wi[..M]);
        w[i] = wi;
    }
    // Rows after Q: row i of the columns of Q.
    for i in q0 + M..l {
        let ui = &mut u[i];
        for (r, x) in ui.iter_mut().take(M).enumerate() {
            *x = a[starts[q0 + r] + i - q0 - r];
        }
        let wi = times_inverse::<S, M>(simd, ui, &nb);
        for (r, x) in wi.iter().take(M).enumerate() {
            a[starts[q0 + r] + i - q0 - r] = *x;
        }
        w[i] = wi;
    }
    for r in 0..M {
        for t in 0..=r {
            a[starts[q0 + t] + r - t] = nb[r][t];
        }
    }
    // A −= U Wᵀ off Q: column b holds rows b..l, of which q0..q0 + M
    // (when b < q0) belong to Q.
    for b in (0..q0).chain(q0 + M..l) {
        // By value: the multipliers stay in registers for the column.
        let wb: [S::f64s; BLOCK] = w[b];
        let start = starts[b];
        let col = &mut a[start..start + l - b];
        let ub = &u[b..];
        let (lo, hi) = if b < q0 {
            (q0 - b, q0 + M - b)
        } else {
            (l - b, l - b)
        };
        for range in [0..lo, hi..l - b] {
            for (x, ui) in col[range.clone()].iter_mut().zip(&ub[range]) {
                let mut acc = *x;
                for r in 0..M {
                    acc = simd.negate_mul_add_f64s(ui[r], wb[r], acc);
                }
                *x = acc;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

    /// The cores agree with $S (I + S H S)^{-1} S$ from faer's Cholesky
    /// inverse, for a number of matrices that leaves a partial batch and
    /// with zero scales (rows switched off).
    #[test]
    fn cores_match_cholesky_inverse() {
        let mut rand = crate::test_rng::uniform(99);
        for (l, k) in [(1, 1), (5, 3), (13, 7), (40, 6)] {
            let pairs = l * (l + 1) / 2;
            let mut cores = vec![f64::NAN; k * l * l];
            let mut s = vec![0.0; k * l];
            let mut expect = Vec::new();
            for j in 0..k {
                let g = Mat::from_fn(l, l + 3, |_, _| rand());
                let hj = &g * g.transpose();
                for b in 0..l {
                    for a in b..l {
                        cores[j * pairs + packed(l, a, b)] = hj[(a, b)];
                    }
                }
                for a in 0..l {
                    s[j + a * k] = if a % 4 == 3 { 0.0 } else { 1.0 + 3.0 * rand() };
                }
                let sj: Vec<f64> = (0..l).map(|a| s[j + a * k]).collect();
                let m = Mat::from_fn(l, l, |a, b| {
                    f64::from(u8::from(a == b)) + sj[a] * sj[b] * hj[(a, b)]
                });
                let inv = faer::linalg::solvers::DenseSolveCore::inverse(
                    &m.llt(faer::Side::Lower).expect("definite"),
                );
                expect.push(Mat::from_fn(l, l, |a, b| sj[a] * sj[b] * inv[(a, b)]));
            }
            assert!(woodbury_cores(&mut cores, &s, l, k));
            for (j, e) in expect.iter().enumerate() {
                for b in 0..l {
                    for a in 0..l {
                        let got = cores[j * l * l + a + b * l];
                        assert!(
                            (got - e[(a, b)]).abs() <= 1e-12 * (1.0 + e[(a, b)].abs()),
                            "l={l} j={j} ({a},{b}): {got} vs {}",
                            e[(a, b)]
                        );
                    }
                }
            }
        }
    }

    /// A non-finite or indefinite input is reported, not inverted.
    #[test]
    fn rejects_non_finite_and_indefinite() {
        let (l, k) = (3, 2);
        let s = vec![1.0; k * l];
        let h = |x: f64| {
            let mut buf = vec![0.0; k * l * l];
            buf[6 + packed(l, 1, 1)] = x;
            buf
        };
        assert!(woodbury_cores(&mut h(0.0), &s, l, k));
        assert!(!woodbury_cores(&mut h(f64::NAN), &s, l, k));
        assert!(!woodbury_cores(&mut h(-2.0), &s, l, k));
    }
}
