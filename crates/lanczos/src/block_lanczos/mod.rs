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
//! # Why this method
//!
//! A block method rather than single-vector Lanczos (faer's
//! `partial_self_adjoint_eigen`, ARPACK): a block of $b$ vectors finds up
//! to $b$ copies of a repeated eigenvalue (the symmetric shapes of the
//! test suite have multiplicities $2l + 1$), where a single vector misses
//! copies and converges slowly on near-multiple ones; and one solve with
//! $b$ right-hand sides costs far less than $b$ solves with one. On the
//! icospheres the number of solves is set by the Krylov degree the
//! 50th pair needs, not by restarting: an unrestarted basis takes as many
//! blocks, and neither the restart policy, per-block convergence checks
//! nor a shift inside the wanted range lowers it. Smaller blocks take
//! somewhat fewer solves but lose the multi-right-hand-side throughput, so
//! $b = 8$ is the fastest block for $k = 50$. The solves and all dense
//! kernels run sequentially: on two cores the threads share one memory
//! bus and a parallel solve was slower inside the iteration.
//! Measurements: `docs/PERFORMANCE.md`.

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

/// Two Ritz values closer than this (relative) are copies of one value
/// when their estimates do not already say so.
const COPY_REL: f64 = 1e-8;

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
            // Once no more pairs can be locked, unconverged Ritz values
            // that may be further copies of the nev-th value (their
            // interval |θ| ± estimate holds it) no longer hold the
            // iteration: a multiple eigenvalue can have more copies than
            // the basis locks (61 spheres: 183 copies of their first
            // non-zero eigenvalue), and any nev − (pairs above it) of them
            // are a right answer. The caller's inertia check proves that
            // no other eigenvalue is missing.
            let reach_other = kept
                .iter()
                .copied()
                .chain(p..m_old)
                .filter(|&i| (theta[i].abs() - kth).abs() > est[i].max(COPY_REL * kth))
                .map(|i| theta[i].abs() + est[i])
                .fold(0.0, f64::max);
            if kth > reach || (nl >= nl_max && kth > reach_other) {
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
