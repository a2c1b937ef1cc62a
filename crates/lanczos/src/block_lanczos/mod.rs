//! Block Lanczos with thick restart (block Krylov–Schur) for the
//! $B$-self-adjoint operator $T = (A - \sigma B)^{-1} B$.
//!
//! The basis $V$ is $B$-orthonormal. Columns `0..nl` hold the **locked**
//! (converged) Ritz vectors, columns `nl..nl+m` the active basis $V_m$ and
//! the next `b` columns the residual block $F$, with the Krylov–Schur
//! relation
//!
//! $$T V_m = V_m H_m + F S, \qquad H_m = H_m^\top,$$
//!
//! $S$ of shape $b \times m$. An **expansion** applies $T$ to $F$ (one
//! block solve), $B$-orthogonalizes the result against every column
//! (locked ones included: that is the deflation) with repeated classical
//! Gram–Schmidt and SVQB (see `orthogonalize`), and appends $F$ to $V_m$;
//! the coefficients become a new block column of $H$ and $R$ the new $S$.
//! When $m$ reaches the maximum basis size, a **restart** computes the Ritz
//! pairs $H_m = Y \Theta Y^\top$, keeps the $p$ of largest $|\theta|$
//! ($V_p = V_m Y_p$, $H_p = \Theta_p$, $S_p = S Y_p$), computes the **true**
//! residuals of those whose estimate $\lVert S y_i \rVert$ is small, and
//! locks the pairs whose backward error is below the tolerance. The
//! iteration ends when the `nev` pairs of largest $|\theta|$ among locked
//! and active Ritz values are all locked.
//!
//! # Measured limits of the solve count (issue #4)
//!
//! On the icospheres ($k = 50$, $b = 8$, basis 136; the counts are the
//! same at 10,242 and 40,962 vertices) a run takes 33 blocks = 264 solves
//! and 3 restarts. That is the Krylov degree block Lanczos needs for the
//! 50th pair at backward error $10^{-10}$, not a cost of restarting: with
//! a basis of 280 or 400 columns (no restart before convergence) it also
//! takes 33 blocks. Consequently these were measured and dropped:
//!
//! - keeping more or fewer Ritz vectors at a restart
//!   ($p = k' + f\,(m - k')$, $f = 0.3$–$0.8$): 264–280 solves;
//! - checking convergence after every block (Rayleigh–Ritz of $H_m$ and
//!   the Krylov–Schur estimates) to end the last cycle early: with the
//!   default basis it never fires (the last pairs converge as the basis
//!   fills), and costs about 0.01 s per run; it only pays with bases of
//!   152+ columns or $b = 5$ (265 → 230 solves), which are not faster;
//! - a shift inside the wanted range ($\sigma = 10$–$30$, the 50th
//!   eigenvalue being $\approx 56$): 264–280 solves;
//! - accepting pairs earlier on their estimates: the Krylov–Schur
//!   estimate equals the true backward error to rounding, so there is
//!   nothing to gain once the final test is the true residual.
//!
//! Smaller blocks need fewer solves (unrestarted $b = 5$: 225; restarted
//! $b = 4$: 272–288, $b = 5$: 230–265, $b = 6$: 246–252), larger ones
//! more ($b = 12$: 324–336, $b = 16$: 368), and a single vector ($b = 1$)
//! 397 plus inertia retries for the repeated eigenvalues. Per vector the
//! solve is cheaper in blocks of 8, so at 40,962 vertices $b = 8$ stays
//! fastest (1.54–1.76 s against 1.66–1.90 s for $b = 5$).
//!
//! # Measured limits of the cost per block (issue #4, session 3)
//!
//! On this 2-vCPU machine, same binaries back to back with nothing else
//! running ($k = 50$; 10,242 vertices take 0.215–0.24 s, of which solves
//! 0.086, Gram–Schmidt 0.061, restarts 0.020, residuals 0.016,
//! factorizations 0.023):
//!
//! - **Two threads** (a Rayon pool; the block solve split into two solves
//!   of 4 right-hand sides, the Gram–Schmidt and restart products split by
//!   rows): 0.235–0.265 s at 10,242 vertices, 1.82–2.18 s against
//!   1.27–1.37 s at 40,962 (the solves alone 0.56 → 0.97–1.18 s). The two
//!   vCPUs share memory bandwidth; an isolated split 8-column solve gains
//!   at most 1.3× at 10K and nothing inside the iteration. Not kept: the
//!   solve is sequential, as the issue's own Rayon measurements advise.
//! - **A hand-written tall-skinny kernel** for $V^\top X$ and
//!   $W \mathrel{+}= VC$ (pulp AVX2, $V$ streamed once without packing):
//!   0.80 against faer's 0.81 ms for $V^\top X$ at $n$ = 10,242,
//!   $m = 136$, $b = 8$, and 6.5 against 4.4 ms at 40,962, where faer's
//!   AVX-512 GEMM already runs at memory bandwidth. Not kept.
//! - **Relaxed supernodes** (faer's relaxation thresholds raised up to
//!   32 columns / 100 % explicit zeros): the factor grows from 3.35 M to
//!   3.69–4.34 M stored values at 40,962 vertices and the 8-column solve
//!   slows from 24.9 to 25.7–27.4 ms (10,242: 2.46 → 3.1–3.3 ms): the
//!   solve costs what the factor weighs, not per supernode.
//! - **Fewer true-residual candidates** (estimate within 2× instead of
//!   100× the tolerance): the same locks, no measurable change.
//! - Reusing the $n \times b$ work blocks of each step (kept) and applying
//!   a diagonal $B$ in place before the solve (kept): within the noise
//!   (±15 % between identical runs here).

mod orthogonalize;
mod restart;

use faer::prelude::{Reborrow, ReborrowMut};
use faer::{Mat, MatRef, Par};

use std::time::Instant;

use crate::info::Profile;
use crate::kernels::{col, dot};
use crate::operator::Operator;
use crate::residual::backward_error;
use crate::rng::SplitMix64;

use orthogonalize::{Scratch, orthonormalize, randomize};
use restart::{multiply_in_place, ritz};

/// A Ritz pair is a candidate for the true-residual check when its
/// backward error from the Krylov–Schur relation is below this multiple of
/// the tolerance.
const CANDIDATE_FACTOR: f64 = 100.0;

/// Settings of one run.
#[derive(Debug, Clone)]
pub(crate) struct Config {
    /// Pairs wanted (prior locked ones included).
    pub nev: usize,
    /// Block size.
    pub block: usize,
    /// Largest active basis (a multiple of `block`).
    pub max_basis: usize,
    /// Backward-error tolerance.
    pub tol: f64,
    /// Restarts allowed.
    pub max_restarts: usize,
    /// Seed of the random start.
    pub seed: u64,
    /// Parallelism of the dense kernels.
    pub par: Par,
}

/// Converged pairs in the $T$ picture.
#[derive(Debug, Clone)]
pub(crate) struct Locked {
    /// $\theta = 1/(\lambda - \sigma)$.
    pub theta: Vec<f64>,
    /// $B$-orthonormal eigenvectors.
    pub vectors: Mat<f64>,
    /// Backward errors.
    pub residuals: Vec<f64>,
}

/// Counters of a run.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Stats {
    pub iterations: usize,
    pub restarts: usize,
    pub solves: usize,
    pub profile: Profile,
}

/// The result of a run (also the partial result of a failed one).
#[derive(Debug, Clone)]
pub(crate) struct Outcome {
    /// All locked pairs (prior ones first).
    pub locked: Locked,
    /// Unconverged Ritz values at the last restart, by decreasing $|\theta|$.
    pub ritz: Vec<f64>,
    pub stats: Stats,
}

/// Runs block Krylov–Schur. `prior` pairs are deflated from the start and
/// returned with the new ones; `start` columns seed the first block.
/// Returns `Err` with what converged when the restart budget runs out.
pub(crate) fn run<O: Operator>(
    op: &O,
    cfg: &Config,
    prior: Option<&Locked>,
    start: Option<MatRef<'_, f64>>,
    progress: &mut dyn FnMut(usize, Stats),
) -> Result<Outcome, Box<Outcome>> {
    let n = op.n();
    let b = cfg.block;
    let par = cfg.par;
    let (na, nb) = op.norms();
    let sigma = op.sigma();
    let mut rng = SplitMix64::new(cfg.seed);
    let nl0 = prior.map_or(0, |p| p.theta.len());
    let nl_max = nl0.max(cfg.nev) + 4 * b;
    let m_max = cfg.max_basis;
    let cap = (nl_max + m_max + b).min(n);
    let m_max = m_max.min(cap.saturating_sub(nl_max + b)) / b * b;
    let mut stats = Stats::default();
    let mut v = Mat::<f64>::zeros(n, cap);
    let mut theta_l: Vec<f64> = Vec::new();
    let mut res_l: Vec<f64> = Vec::new();
    if let Some(p) = prior {
        v.as_mut().subcols_mut(0, nl0).copy_from(p.vectors.as_ref());
        theta_l.extend_from_slice(&p.theta);
        res_l.extend_from_slice(&p.residuals);
    }
    let mut nl = nl0;
    let mut m = 0usize;
    let outcome =
        |v: &Mat<f64>, nl: usize, theta_l: &[f64], res_l: &[f64], ritz: Vec<f64>, stats: Stats| {
            Outcome {
                locked: Locked {
                    theta: theta_l.to_vec(),
                    vectors: v.as_ref().subcols(0, nl).to_owned(),
                    residuals: res_l.to_vec(),
                },
                ritz,
                stats,
            }
        };
    if m_max < 2 * b {
        // Not enough room for a Krylov basis: report nothing new.
        return Err(Box::new(outcome(
            &v,
            nl,
            &theta_l,
            &res_l,
            Vec::new(),
            stats,
        )));
    }

    let mut scratch = Scratch::new(n, b);
    // The start block.
    {
        let mut f = Mat::<f64>::zeros(n, b);
        randomize(f.as_mut(), 0, b, &mut rng);
        if let Some(s) = start {
            let cols = s.ncols().min(b);
            if s.nrows() == n {
                f.as_mut()
                    .subcols_mut(0, cols)
                    .copy_from(s.subcols(0, cols));
            }
        }
        let _ = orthonormalize(
            op,
            v.as_ref().subcols(0, nl),
            nl,
            None,
            f.as_mut(),
            &mut scratch,
            &mut rng,
            par,
        );
        v.as_mut().subcols_mut(nl, b).copy_from(&f);
    }
    let mut h = Mat::<f64>::zeros(m_max + b, m_max);
    let m_lim = m_max;
    let mut ritz_left: Vec<f64>;
    let (mut res_x, mut res_kx, mut res_bx) = (
        Mat::<f64>::zeros(n, b),
        Mat::<f64>::zeros(n, b),
        Mat::<f64>::zeros(n, b),
    );
    loop {
        // Expansion.
        let m0 = m;
        while m + b <= m_lim {
            let fstart = nl + m;
            let t = Instant::now();
            // The new block is formed in place, in the columns after F.
            let (basis, mut next) = v.as_mut().split_at_col_mut(fstart + b);
            let mut w = next.rb_mut().subcols_mut(0, b);
            w.copy_from(basis.rb().subcols(fstart, b));
            op.apply(w.rb_mut());
            stats.profile.operator_seconds += t.elapsed().as_secs_f64();
            let t = Instant::now();
            stats.iterations += 1;
            stats.solves += b;
            // In exact arithmetic T F couples only to F, the block before
            // it and, for the first block after a (re)start, to the kept
            // Ritz vectors (the arrow of H): the local first pass.
            let local_from = if m == m0 { nl } else { fstart - b };
            let (c, r) = orthonormalize(
                op,
                basis.rb(),
                nl,
                Some(local_from..fstart + b),
                w.rb_mut(),
                &mut scratch,
                &mut rng,
                par,
            );
            for j in 0..b {
                for i in 0..m + b {
                    h[(i, m + j)] = c[(nl + i, j)];
                }
            }
            m += b;
            for i in 0..b {
                for j in 0..m - b {
                    h[(m + i, j)] = 0.0;
                }
                for j in 0..b {
                    h[(m + i, m - b + j)] = r[(i, j)];
                }
            }
            stats.profile.orthogonalize_seconds += t.elapsed().as_secs_f64();
        }

        // Rayleigh–Ritz.
        let t = Instant::now();
        stats.restarts += 1;
        let Some((theta, y)) = ritz(h.as_ref().submatrix(0, 0, m, m)) else {
            return Err(Box::new(outcome(
                &v,
                nl,
                &theta_l,
                &res_l,
                Vec::new(),
                stats,
            )));
        };
        let s = h.as_ref().submatrix(m, 0, b, m).to_owned();
        let sy = &s * &y;
        let est: Vec<f64> = (0..m)
            .map(|j| (0..b).map(|i| sy[(i, j)] * sy[(i, j)]).sum::<f64>().sqrt())
            .collect();
        let want = cfg.nev.saturating_sub(nl);
        let p = ((want + m) / 2).max(want + b).min(m - b).max(1);
        multiply_in_place(v.as_mut().subcols_mut(nl, m), y.as_ref().subcols(0, p), par);
        stats.profile.restart_seconds += t.elapsed().as_secs_f64();
        let t = Instant::now();

        // Backward errors from the Krylov–Schur relation: the residual of
        // (θ, φ = V y) in the original problem is −(1/θ) K F S y, with
        // K = A − σB. Cheap for all kept pairs (one K F per restart and a
        // b × b quadratic form each); candidates are then confirmed by
        // their true residual.
        let f_block = v.as_ref().subcols(nl + m, b).to_owned();
        let mut kf = Mat::<f64>::zeros(n, b);
        op.apply_shifted(kf.as_mut(), f_block.as_ref());
        let g = kf.transpose() * &kf;
        let mut cand = Vec::new();
        for i in 0..p {
            if theta[i] == 0.0 {
                continue;
            }
            let lambda = sigma + 1.0 / theta[i];
            let mut q = 0.0;
            for a in 0..b {
                for c in 0..b {
                    q += sy[(a, i)] * g[(a, c)] * sy[(c, i)];
                }
            }
            let phi = col(v.as_ref(), nl + i);
            let pn = dot(&phi, &phi).sqrt();
            let eta_rel = q.max(0.0).sqrt() / theta[i].abs() / ((na + lambda.abs() * nb) * pn);
            if eta_rel <= CANDIDATE_FACTOR * cfg.tol {
                cand.push(i);
            }
        }
        let mut eta = vec![f64::INFINITY; p];
        // True residuals of the candidates, a block of `b` at a time in
        // the preallocated `x`, `kx`, `bx` (no n × candidates allocations).
        let mut r = vec![0.0; n];
        for group in cand.chunks(b) {
            let g = group.len();
            for (j, &i) in group.iter().enumerate() {
                res_x.as_mut().col_mut(j).copy_from(v.as_ref().col(nl + i));
            }
            let (xs, mut ks, mut bs) = (
                res_x.as_ref().subcols(0, g),
                res_kx.as_mut().subcols_mut(0, g),
                res_bx.as_mut().subcols_mut(0, g),
            );
            op.apply_shifted(ks.rb_mut(), xs);
            op.apply_b(bs.rb_mut(), xs);
            for (j, &i) in group.iter().enumerate() {
                let mu = 1.0 / theta[i];
                let (kc, bc, xc) = (col(ks.rb(), j), col(bs.rb(), j), col(xs, j));
                for ((r, k), bv) in r.iter_mut().zip(kc.iter()).zip(bc.iter()) {
                    *r = k - mu * bv;
                }
                eta[i] = backward_error(&r, &xc, sigma + mu, na, nb);
            }
        }

        // Lock: move converged columns to the front of the active block.
        let mut order: Vec<usize> = (0..p).collect();
        let mut n_lock = 0;
        for i in 0..p {
            // Only wanted pairs are locked (rank by |θ| below the number
            // still wanted plus a block); other converged ones stay active.
            if eta[order[i]] <= cfg.tol && order[i] < want + b && nl + n_lock < nl_max {
                order.swap(n_lock, i);
                swap_cols(v.as_mut().subcols_mut(nl, p), n_lock, i);
                n_lock += 1;
            }
        }
        for &i in &order[..n_lock] {
            theta_l.push(theta[i]);
            res_l.push(eta[i]);
        }
        let old_f = nl + m;
        let m_old = m;
        nl += n_lock;
        let kept: Vec<usize> = order[n_lock..].to_vec();
        m = kept.len();
        h.fill(0.0);
        for (j, &i) in kept.iter().enumerate() {
            h[(j, j)] = theta[i];
            for r in 0..b {
                h[(m + r, j)] = sy[(r, i)];
            }
        }
        // Move F after the new active basis (the ranges do not overlap).
        let f = v.as_ref().subcols(old_f, b).to_owned();
        v.as_mut().subcols_mut(nl + m, b).copy_from(&f);

        // Unconverged Ritz values, by decreasing |θ|, and the largest
        // |θ| + estimate among them: an unconverged eigenvalue may lie up
        // to its Ritz estimate above its Ritz value.
        let mut left: Vec<f64> = kept.iter().map(|&i| theta[i]).collect();
        left.extend_from_slice(&theta[p..]);
        left.sort_by(|a, c| c.abs().total_cmp(&a.abs()));
        ritz_left = left;
        let reach = kept
            .iter()
            .copied()
            .chain(p..m_old)
            .map(|i| theta[i].abs() + est[i])
            .fold(0.0, f64::max);
        stats.profile.residual_seconds += t.elapsed().as_secs_f64();
        progress(nl, stats);

        if nl >= cfg.nev {
            let mut mods: Vec<f64> = theta_l.iter().map(|t| t.abs()).collect();
            mods.sort_by(|a, c| c.total_cmp(a));
            let kth = mods[cfg.nev - 1];
            if kth > reach {
                // The basis becomes the locked vectors (no copy).
                let mut v = v;
                v.truncate(n, nl);
                return Ok(Outcome {
                    locked: Locked {
                        theta: theta_l,
                        vectors: v,
                        residuals: res_l,
                    },
                    ritz: ritz_left,
                    stats,
                });
            }
        }
        if stats.restarts >= cfg.max_restarts || m + b > m_lim {
            return Err(Box::new(outcome(
                &v, nl, &theta_l, &res_l, ritz_left, stats,
            )));
        }
    }
}

/// Swaps columns `i` and `j` of `v`.
fn swap_cols(v: faer::MatMut<'_, f64>, i: usize, j: usize) {
    if i == j {
        return;
    }
    let mut v = v;
    for r in 0..v.nrows() {
        let t = v[(r, i)];
        v[(r, i)] = v[(r, j)];
        v[(r, j)] = t;
    }
}
