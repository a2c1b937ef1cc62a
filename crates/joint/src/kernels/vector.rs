//! SIMD kernels on contiguous slices: for the optimizers' flat tangent
//! vectors (the L-BFGS two-loop recursion, the curvature pairs, the
//! truncated CG) dot products, $y \leftarrow y + \alpha x$ and their fused
//! forms, the retraction's trial point and finiteness checks; for the
//! preconditioner entrywise products and a small register-blocked matrix
//! product; [`Aligned`] storage.
//!
//! The crate is compiled for the baseline target (SSE2), so plain loops
//! run two lanes wide; these kernels dispatch at run time to the widest
//! instruction set `pulp` (faer's SIMD layer) finds (AVX-512 with the
//! workspace's `x86-v4` feature, else AVX2 + FMA), with fused
//! multiply-adds and up to four independent accumulators. At the paper's
//! sizes ($n = 1600$ entries) one fused update-and-dot pass takes about a
//! quarter of the time of the plain SSE2 loop.
//!
//! Every kernel accepts slices of any alignment and length (a SIMD body
//! and a scalar tail) and panics when the lengths differ. Reductions sum
//! in a fixed order set by the length and the SIMD width, so they agree
//! with the scalar sums to rounding, not bit for bit.

use faer::traits::pulp::{self, Arch, Simd, WithSimd};

/// Bytes of alignment of [`Aligned`]: a cache line, one AVX-512 vector.
const ALIGN: usize = 64;

/// A `[f64]` that starts on a 64-byte boundary, so that SIMD loads of a
/// slice whose length is a multiple of the vector width never straddle a
/// cache line (a plain `Vec<f64>` is only 16-byte aligned). The
/// preconditioner's $40\times 40$ cores apply about twice as fast from
/// aligned storage, since misaligned AVX2 loads straddle cache lines.
#[derive(Debug, Default)]
pub(crate) struct Aligned {
    buf: Vec<f64>,
    start: usize,
    len: usize,
}

impl Aligned {
    /// A copy of `values`, aligned.
    pub(crate) fn from_slice(values: &[f64]) -> Self {
        let pad = ALIGN / size_of::<f64>();
        let mut buf = vec![0.0; values.len() + pad];
        // Elements to skip to the first 64-byte boundary (the allocation is
        // 8-byte aligned, so this is exact).
        let misalignment = (buf.as_ptr() as usize % ALIGN) / size_of::<f64>();
        let start = (pad - misalignment) % pad;
        buf[start..start + values.len()].copy_from_slice(values);
        Self {
            buf,
            start,
            len: values.len(),
        }
    }
}

impl Clone for Aligned {
    /// A fresh allocation, aligned again.
    fn clone(&self) -> Self {
        Self::from_slice(self)
    }
}

impl std::ops::Deref for Aligned {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        &self.buf[self.start..self.start + self.len]
    }
}

impl std::ops::DerefMut for Aligned {
    fn deref_mut(&mut self) -> &mut [f64] {
        &mut self.buf[self.start..self.start + self.len]
    }
}

/// $\langle a, b\rangle$.
///
/// # Panics
///
/// If the lengths differ.
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    struct Op<'a>(&'a [f64], &'a [f64]);
    impl WithSimd for Op<'_> {
        type Output = f64;
        #[inline(always)]
        fn with_simd<S: Simd>(self, simd: S) -> f64 {
            let (ah, at) = S::as_simd_f64s(self.0);
            let (bh, bt) = S::as_simd_f64s(self.1);
            let (a4, a1) = pulp::as_arrays::<4, _>(ah);
            let (b4, b1) = pulp::as_arrays::<4, _>(bh);
            let mut acc = [simd.splat_f64s(0.0); 4];
            for (a, b) in a4.iter().zip(b4) {
                for l in 0..4 {
                    acc[l] = simd.mul_add_f64s(a[l], b[l], acc[l]);
                }
            }
            for (a, b) in a1.iter().zip(b1) {
                acc[0] = simd.mul_add_f64s(*a, *b, acc[0]);
            }
            let sum = simd.add_f64s(simd.add_f64s(acc[0], acc[1]), simd.add_f64s(acc[2], acc[3]));
            let tail: f64 = at.iter().zip(bt).map(|(a, b)| a * b).sum();
            simd.reduce_sum_f64s(sum) + tail
        }
    }
    Arch::new().dispatch(Op(a, b))
}

/// $(\langle s, y\rangle, \langle s, s\rangle, \langle y, y\rangle)$ in one pass.
///
/// # Panics
///
/// If the lengths differ.
pub(crate) fn dot3(s: &[f64], y: &[f64]) -> (f64, f64, f64) {
    assert_eq!(s.len(), y.len());
    struct Op<'a>(&'a [f64], &'a [f64]);
    impl WithSimd for Op<'_> {
        type Output = (f64, f64, f64);
        #[inline(always)]
        fn with_simd<S: Simd>(self, simd: S) -> Self::Output {
            let (sh, st) = S::as_simd_f64s(self.0);
            let (yh, yt) = S::as_simd_f64s(self.1);
            let (s2, s1) = pulp::as_arrays::<2, _>(sh);
            let (y2, y1) = pulp::as_arrays::<2, _>(yh);
            let zero = simd.splat_f64s(0.0);
            let (mut sy, mut ss, mut yy) = ([zero; 2], [zero; 2], [zero; 2]);
            for (s, y) in s2.iter().zip(y2) {
                for l in 0..2 {
                    sy[l] = simd.mul_add_f64s(s[l], y[l], sy[l]);
                    ss[l] = simd.mul_add_f64s(s[l], s[l], ss[l]);
                    yy[l] = simd.mul_add_f64s(y[l], y[l], yy[l]);
                }
            }
            for (s, y) in s1.iter().zip(y1) {
                sy[0] = simd.mul_add_f64s(*s, *y, sy[0]);
                ss[0] = simd.mul_add_f64s(*s, *s, ss[0]);
                yy[0] = simd.mul_add_f64s(*y, *y, yy[0]);
            }
            let mut out = [
                simd.reduce_sum_f64s(simd.add_f64s(sy[0], sy[1])),
                simd.reduce_sum_f64s(simd.add_f64s(ss[0], ss[1])),
                simd.reduce_sum_f64s(simd.add_f64s(yy[0], yy[1])),
            ];
            for (s, y) in st.iter().zip(yt) {
                out[0] += s * y;
                out[1] += s * s;
                out[2] += y * y;
            }
            (out[0], out[1], out[2])
        }
    }
    Arch::new().dispatch(Op(s, y))
}

/// $y \leftarrow y + \alpha x$.
///
/// # Panics
///
/// If the lengths differ.
pub(crate) fn axpy(y: &mut [f64], alpha: f64, x: &[f64]) {
    assert_eq!(x.len(), y.len());
    struct Op<'a>(&'a mut [f64], f64, &'a [f64]);
    impl WithSimd for Op<'_> {
        type Output = ();
        #[inline(always)]
        fn with_simd<S: Simd>(self, simd: S) {
            let Op(y, alpha, x) = self;
            let (yh, yt) = S::as_mut_simd_f64s(y);
            let (xh, xt) = S::as_simd_f64s(x);
            let a = simd.splat_f64s(alpha);
            for (y, x) in yh.iter_mut().zip(xh) {
                *y = simd.mul_add_f64s(a, *x, *y);
            }
            for (y, x) in yt.iter_mut().zip(xt) {
                *y += alpha * x;
            }
        }
    }
    Arch::new().dispatch(Op(y, alpha, x));
}

/// $y \leftarrow y + \alpha x$, then returns $\langle z, y\rangle$ (one pass).
///
/// # Panics
///
/// If the lengths differ.
pub(crate) fn axpy_dot(y: &mut [f64], alpha: f64, x: &[f64], z: &[f64]) -> f64 {
    assert!(x.len() == y.len() && z.len() == y.len());
    struct Op<'a>(&'a mut [f64], f64, &'a [f64], &'a [f64]);
    impl WithSimd for Op<'_> {
        type Output = f64;
        #[inline(always)]
        fn with_simd<S: Simd>(self, simd: S) -> f64 {
            let Op(y, alpha, x, z) = self;
            let (yh, yt) = S::as_mut_simd_f64s(y);
            let (xh, xt) = S::as_simd_f64s(x);
            let (zh, zt) = S::as_simd_f64s(z);
            let (y4, y1) = pulp::as_arrays_mut::<4, _>(yh);
            let (x4, x1) = pulp::as_arrays::<4, _>(xh);
            let (z4, z1) = pulp::as_arrays::<4, _>(zh);
            let a = simd.splat_f64s(alpha);
            let mut acc = [simd.splat_f64s(0.0); 4];
            for ((y, x), z) in y4.iter_mut().zip(x4).zip(z4) {
                for l in 0..4 {
                    y[l] = simd.mul_add_f64s(a, x[l], y[l]);
                    acc[l] = simd.mul_add_f64s(z[l], y[l], acc[l]);
                }
            }
            for ((y, x), z) in y1.iter_mut().zip(x1).zip(z1) {
                *y = simd.mul_add_f64s(a, *x, *y);
                acc[0] = simd.mul_add_f64s(*z, *y, acc[0]);
            }
            let sum = simd.add_f64s(simd.add_f64s(acc[0], acc[1]), simd.add_f64s(acc[2], acc[3]));
            let mut tail = 0.0;
            for ((y, x), z) in yt.iter_mut().zip(xt).zip(zt) {
                *y += alpha * x;
                tail += z * *y;
            }
            simd.reduce_sum_f64s(sum) + tail
        }
    }
    Arch::new().dispatch(Op(y, alpha, x, z))
}

/// `out` $\leftarrow a + t d$ (one fused multiply-add per entry); returns
/// whether every entry of `out` is finite.
///
/// # Panics
///
/// If the lengths differ.
pub(crate) fn add_scaled(out: &mut [f64], a: &[f64], t: f64, d: &[f64]) -> bool {
    assert!(a.len() == out.len() && d.len() == out.len());
    struct Op<'a>(&'a mut [f64], &'a [f64], f64, &'a [f64]);
    impl WithSimd for Op<'_> {
        type Output = bool;
        #[inline(always)]
        fn with_simd<S: Simd>(self, simd: S) -> bool {
            let Op(out, a, t, d) = self;
            let (oh, ot) = S::as_mut_simd_f64s(out);
            let (ah, at) = S::as_simd_f64s(a);
            let (dh, dt) = S::as_simd_f64s(d);
            let tv = simd.splat_f64s(t);
            // v - v is 0 for finite v and NaN otherwise (no overflow possible).
            let mut acc = simd.splat_f64s(0.0);
            for ((o, a), d) in oh.iter_mut().zip(ah).zip(dh) {
                *o = simd.mul_add_f64s(tv, *d, *a);
                acc = simd.add_f64s(acc, simd.sub_f64s(*o, *o));
            }
            let mut tail = true;
            for ((o, a), d) in ot.iter_mut().zip(at).zip(dt) {
                *o = t.mul_add(*d, *a);
                tail &= o.is_finite();
            }
            tail && simd.reduce_sum_f64s(acc) == 0.0
        }
    }
    Arch::new().dispatch(Op(out, a, t, d))
}

/// Whether every entry of `v` is finite (one SIMD pass: $v - v$ is $0$ for
/// finite $v$ and NaN otherwise).
pub(crate) fn all_finite(v: &[f64]) -> bool {
    struct Op<'a>(&'a [f64]);
    impl WithSimd for Op<'_> {
        type Output = bool;
        #[inline(always)]
        fn with_simd<S: Simd>(self, simd: S) -> bool {
            let (vh, vt) = S::as_simd_f64s(self.0);
            let (v2, v1) = pulp::as_arrays::<2, _>(vh);
            let mut acc = [simd.splat_f64s(0.0); 2];
            for v in v2 {
                for l in 0..2 {
                    acc[l] = simd.add_f64s(acc[l], simd.sub_f64s(v[l], v[l]));
                }
            }
            for v in v1 {
                acc[0] = simd.add_f64s(acc[0], simd.sub_f64s(*v, *v));
            }
            vt.iter().all(|v| v.is_finite())
                && simd.reduce_sum_f64s(simd.add_f64s(acc[0], acc[1])) == 0.0
        }
    }
    Arch::new().dispatch(Op(v))
}

/// $y \leftarrow \alpha y$.
pub(crate) fn scale(y: &mut [f64], alpha: f64) {
    struct Op<'a>(&'a mut [f64], f64);
    impl WithSimd for Op<'_> {
        type Output = ();
        #[inline(always)]
        fn with_simd<S: Simd>(self, simd: S) {
            let Op(y, alpha) = self;
            let (yh, yt) = S::as_mut_simd_f64s(y);
            let a = simd.splat_f64s(alpha);
            for y in yh {
                *y = simd.mul_f64s(a, *y);
            }
            for y in yt {
                *y *= alpha;
            }
        }
    }
    Arch::new().dispatch(Op(y, alpha));
}

/// `out` $\leftarrow \alpha\, d \circ x$ (entrywise).
///
/// # Panics
///
/// If the lengths differ.
pub(crate) fn mul_into(out: &mut [f64], alpha: f64, d: &[f64], x: &[f64]) {
    assert!(out.len() == d.len() && out.len() == x.len());
    struct Op<'a>(&'a mut [f64], f64, &'a [f64], &'a [f64]);
    impl WithSimd for Op<'_> {
        type Output = ();
        #[inline(always)]
        fn with_simd<S: Simd>(self, simd: S) {
            let Op(out, alpha, d, x) = self;
            let (oh, ot) = S::as_mut_simd_f64s(out);
            let (dh, dt) = S::as_simd_f64s(d);
            let (xh, xt) = S::as_simd_f64s(x);
            let a = simd.splat_f64s(alpha);
            for ((o, d), x) in oh.iter_mut().zip(dh).zip(xh) {
                *o = simd.mul_f64s(a, simd.mul_f64s(*d, *x));
            }
            for ((o, d), x) in ot.iter_mut().zip(dt).zip(xt) {
                *o = alpha * (d * x);
            }
        }
    }
    Arch::new().dispatch(Op(out, alpha, d, x));
}

/// `out` $\leftarrow x - d \circ y$ (entrywise).
///
/// # Panics
///
/// If the lengths differ.
pub(crate) fn sub_mul_into(out: &mut [f64], x: &[f64], d: &[f64], y: &[f64]) {
    assert!(out.len() == x.len() && out.len() == d.len() && out.len() == y.len());
    struct Op<'a>(&'a mut [f64], &'a [f64], &'a [f64], &'a [f64]);
    impl WithSimd for Op<'_> {
        type Output = ();
        #[inline(always)]
        fn with_simd<S: Simd>(self, simd: S) {
            let Op(out, x, d, y) = self;
            let (oh, ot) = S::as_mut_simd_f64s(out);
            let (xh, xt) = S::as_simd_f64s(x);
            let (dh, dt) = S::as_simd_f64s(d);
            let (yh, yt) = S::as_simd_f64s(y);
            for (((o, x), d), y) in oh.iter_mut().zip(xh).zip(dh).zip(yh) {
                *o = simd.sub_f64s(*x, simd.mul_f64s(*d, *y));
            }
            for (((o, x), d), y) in ot.iter_mut().zip(xt).zip(dt).zip(yt) {
                *o = x - d * y;
            }
        }
    }
    Arch::new().dispatch(Op(out, x, d, y));
}

/// $Y \leftarrow Y + A X$ for the column-major $m\times n$ matrix `a`,
/// $X$ ($n\times r$) and $Y$ ($m\times r$) column-major with $m$ =
/// `y.len()`$/r$, $n$ = `x.len()`$/r$.
///
/// Register-blocked for small shapes (the $40\times 40$ cores of the
/// preconditioner): up to twelve SIMD vectors of rows (48 rows at AVX2
/// width) of one right-hand side, or six of a pair, stay in registers for
/// a whole pass over the columns of $A$, so $A$ is read once per pair of
/// right-hand sides and each column issues that many independent fused
/// multiply-adds. Fewer rows per pass with the rest finished one vector at
/// a time would leave a chain of $n$ dependent multiply-adds, latency-bound
/// (about three times slower at $40\times 40$). For the $k$ cores of the
/// preconditioner the kernel takes less than half the time of $k$ faer
/// calls.
///
/// # Panics
///
/// If $r = 0$ or the lengths do not match.
pub(crate) fn matmat_add(a: &[f64], x: &[f64], y: &mut [f64], r: usize) {
    assert!(r > 0 && x.len().is_multiple_of(r) && y.len().is_multiple_of(r));
    let (m, n) = (y.len() / r, x.len() / r);
    assert_eq!(a.len(), m * n);
    for c in (0..r).step_by(2) {
        let pair = c + 1 < r;
        let (xc, yc) = if pair {
            (&x[c * n..(c + 2) * n], &mut y[c * m..(c + 2) * m])
        } else {
            (&x[c * n..(c + 1) * n], &mut y[c * m..(c + 1) * m])
        };
        if pair {
            Arch::new().dispatch(Block::<2> { a, x: xc, y: yc, m });
        } else {
            Arch::new().dispatch(Block::<1> { a, x: xc, y: yc, m });
        }
    }
}

/// [`matmat_add`] for `R` right-hand sides.
struct Block<'a, const R: usize> {
    a: &'a [f64],
    x: &'a [f64],
    y: &'a mut [f64],
    m: usize,
}

/// Rows `r0..r0 + V·lanes` of $Y \mathrel{+}= AX$ for `R` right-hand sides,
/// all `V·R` accumulators in registers for the whole pass over the columns.
#[inline(always)]
fn row_block<S: Simd, const R: usize, const V: usize>(
    simd: S,
    a: &[f64],
    x: &[f64],
    y: &mut [f64],
    m: usize,
    r0: usize,
) {
    let n = a.len() / m;
    let lanes = size_of::<S::f64s>() / size_of::<f64>();
    let mut acc = [[simd.splat_f64s(0.0); V]; R];
    for (col, b) in a.chunks_exact(m).zip(0..n) {
        let av = S::as_simd_f64s(&col[r0..r0 + V * lanes]).0;
        for (c, acc) in acc.iter_mut().enumerate() {
            let w = simd.splat_f64s(x[c * n + b]);
            for (acc, av) in acc.iter_mut().zip(av) {
                *acc = simd.mul_add_f64s(*av, w, *acc);
            }
        }
    }
    for (c, acc) in acc.iter().enumerate() {
        let yv = S::as_mut_simd_f64s(&mut y[c * m + r0..c * m + r0 + V * lanes]).0;
        for (y, acc) in yv.iter_mut().zip(acc) {
            *y = simd.add_f64s(*y, *acc);
        }
    }
}

impl<const R: usize> WithSimd for Block<'_, R> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) {
        let Block { a, x, y, m } = self;
        if m == 0 {
            return;
        }
        let lanes = size_of::<S::f64s>() / size_of::<f64>();
        // Twelve accumulators per pass (of sixteen AVX2 registers, 32 with
        // AVX-512), split over the right-hand sides.
        let max_vectors = 12 / R;
        let mut r0 = 0;
        while r0 + lanes <= m {
            let v = ((m - r0) / lanes).min(max_vectors);
            macro_rules! block {
                ($($n:literal)*) => {
                    match v {
                        $($n => row_block::<S, R, $n>(simd, a, x, y, m, r0),)*
                        _ => unreachable!("at most twelve vectors per block"),
                    }
                };
            }
            block!(1 2 3 4 5 6 7 8 9 10 11 12);
            r0 += v * lanes;
        }
        // Scalar tail rows.
        let n = a.len() / m;
        for i in r0..m {
            for c in 0..R {
                let mut acc = 0.0;
                for (col, xb) in a.chunks_exact(m).zip(&x[c * n..(c + 1) * n]) {
                    acc += col[i] * xb;
                }
                y[c * m + i] += acc;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data(n: usize, seed: f64) -> Vec<f64> {
        (0..n).map(|i| ((i as f64 + seed) * 0.37).sin()).collect()
    }

    /// Every kernel agrees with its scalar definition, for lengths that
    /// exercise the unrolled body, the single-vector loop and the tail.
    #[test]
    fn kernels_match_scalar_loops() {
        for n in [0, 1, 3, 7, 16, 33, 101, 1600] {
            let (a, b, c) = (data(n, 0.0), data(n, 1.0), data(n, 2.0));
            let naive = |u: &[f64], v: &[f64]| u.iter().zip(v).map(|(x, y)| x * y).sum::<f64>();
            let tol = 1e-12 * (1.0 + n as f64);
            assert!((dot(&a, &b) - naive(&a, &b)).abs() <= tol);
            let (sy, ss, yy) = dot3(&a, &b);
            assert!((sy - naive(&a, &b)).abs() <= tol);
            assert!((ss - naive(&a, &a)).abs() <= tol);
            assert!((yy - naive(&b, &b)).abs() <= tol);
            let mut y = a.clone();
            let d = axpy_dot(&mut y, -0.7, &b, &c);
            let expect: Vec<f64> = a.iter().zip(&b).map(|(a, b)| a - 0.7 * b).collect();
            for (u, v) in y.iter().zip(&expect) {
                assert!((u - v).abs() <= 1e-14);
            }
            assert!((d - naive(&expect, &c)).abs() <= tol);
            let mut y = vec![0.0; n];
            assert!(add_scaled(&mut y, &a, 0.3, &b));
            for ((u, a), b) in y.iter().zip(&a).zip(&b) {
                assert!((u - (a + 0.3 * b)).abs() <= 1e-14);
            }
            assert!(all_finite(&y));
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                if n > 0 {
                    let mut z = a.clone();
                    z[n / 2] = bad;
                    assert!(!all_finite(&z));
                    assert!(!add_scaled(&mut y, &z, 0.3, &b));
                    assert!(!add_scaled(&mut y, &a, 0.3, &z));
                }
            }
            let mut y = a.clone();
            axpy(&mut y, 0.3, &b);
            scale(&mut y, 2.0);
            for ((u, a), b) in y.iter().zip(&a).zip(&b) {
                assert!((u - 2.0 * (a + 0.3 * b)).abs() <= 1e-14);
            }
        }
    }

    #[test]
    fn entrywise_kernels_match_scalar_loops() {
        for n in [0, 1, 3, 7, 40, 101] {
            let (d, x, y) = (data(n, 0.0), data(n, 1.0), data(n, 2.0));
            let mut out = vec![f64::NAN; n];
            mul_into(&mut out, -2.5, &d, &x);
            for i in 0..n {
                assert_eq!(out[i], -2.5 * (d[i] * x[i]));
            }
            sub_mul_into(&mut out, &x, &d, &y);
            for i in 0..n {
                assert!((out[i] - (x[i] - d[i] * y[i])).abs() <= 1e-15);
            }
        }
    }

    #[test]
    fn matmat_matches_scalar_loop() {
        let shapes = [
            (1, 1, 1),
            (3, 5, 2),
            (7, 4, 3),
            (40, 40, 2),
            (40, 40, 1),
            (41, 9, 1),
            (51, 7, 1),
            (29, 6, 3),
            (100, 5, 1),
            (8, 0, 2),
            (70, 3, 1),
        ];
        for (m, n, r) in shapes {
            let a = data(m * n, 0.5);
            let x = data(n * r, 1.5);
            let mut y = data(m * r, 2.5);
            let mut expect = y.clone();
            for c in 0..r {
                for j in 0..n {
                    for i in 0..m {
                        expect[c * m + i] += a[j * m + i] * x[c * n + j];
                    }
                }
            }
            matmat_add(&a, &x, &mut y, r);
            for (u, v) in y.iter().zip(&expect) {
                assert!((u - v).abs() <= 1e-13, "{m}x{n}x{r}: {u} vs {v}");
            }
        }
    }

    #[test]
    fn aligned_starts_on_a_cache_line() {
        for n in [0, 1, 7, 1600] {
            let v: Vec<f64> = data(n, 0.0);
            let a = Aligned::from_slice(&v);
            assert_eq!(&a[..], &v[..]);
            assert_eq!(a.as_ptr() as usize % ALIGN, 0);
            let b = a.clone();
            assert_eq!(b.as_ptr() as usize % ALIGN, 0);
            assert_eq!(&b[..], &v[..]);
        }
    }
}
