//! Riemannian optimization on products of Stiefel manifolds.
//!
//! [`minimize`] runs one of two first-order methods ([`Method`]) on a
//! [`Cost`](crate::Cost) over a [`StiefelProduct`](crate::manifold::StiefelProduct):
//!
//! - **Riemannian L-BFGS** (the generic default, [`Method::Lbfgs`]): the two-loop
//!   recursion on the last [`Params::memory`] curvature pairs
//!   $(s_i, y_i)$, all kept in the current tangent space by vector transport
//!   by projection; initial Hessian $\gamma I$ with
//!   $\gamma = \langle s, y\rangle / \langle y, y\rangle$; pairs with
//!   $\langle s, y\rangle \le \epsilon\lVert s\rVert\lVert y\rVert$ are
//!   skipped (cautious update). When the L-BFGS direction $d$ is not a
//!   descent direction ($\langle \operatorname{grad} f, d\rangle \ge 0$) or
//!   its line search fails, the memory is cleared and the iteration falls
//!   back to steepest descent.
//! - **Riemannian trust region** ([`Method::TrustRegion`]): truncated CG
//!   (Steihaug–Toint) on the exact Riemannian Hessian, preconditioned by the
//!   cost's preconditioner ([`TrustRegionParams`]). The coupled problem's
//!   default ([`CoupleParams::new`](crate::CoupleParams::new)), see
//!   *Trust region against L-BFGS* below.
//! - **Riemannian gradient descent** ([`Method::GradientDescent`]) with
//!   Armijo backtracking, for comparison. Each iteration reuses twice the
//!   previous step as the first trial.
//!
//! The line search ([`LineSearchParams`]) enforces the Armijo condition
//! $f(R_x(t d)) \le f(x) + c_1 t \langle \operatorname{grad} f(x), d\rangle$
//! and, for L-BFGS, the weak Wolfe curvature condition
//! $\langle \operatorname{grad} f(R_x(td)), \mathcal{T}(d)\rangle \ge c_2\langle
//! \operatorname{grad} f(x), d\rangle$ by bracketing and bisection
//! (the curvature test is cheap here: the gradient comes with the value).
//! **No accepted step increases the objective.**
//!
//! A cost may offer a preconditioner ([`Cost::precondition`](crate::Cost::precondition));
//! L-BFGS then uses $H_0 = \gamma P$ with $\gamma = \langle s,y\rangle/\langle y, Py\rangle$
//! ([`Params::precondition`]).
//!
//! # L-BFGS on the coupled problem (the default until the trust region was re-optimized)
//!
//! Measured with `benches/couple.rs` and `examples/profile.rs` (coupled
//! problem, eq. 11, $k = 20$, $k' = 40$, $l = 40$, 2 shared, loaded cores,
//! timings ±30 %). The line-search loop is allocation-free: points,
//! gradients and directions are preallocated, tangent vectors are flat
//! `Vec<f64>`s, the curvature pairs a recycled ring buffer, the QR
//! retraction is Cholesky QR in place (one pass when $A + t\xi$ is well
//! conditioned), the Wolfe test needs no transport, and the preconditioner
//! is applied to $q$ and $y$ in one call
//! ([`Cost::precondition_flat`](crate::Cost::precondition_flat)).
//!
//! | per iteration (random, seed 1) | before | previous | now |
//! |---|---|---|---|
//! | cost + gradient | 15 µs | 13–17 µs | 13 µs |
//! | preconditioner | 2 × 30 µs ($q$, then $y$ for $\gamma$) | 1 × 17–20 µs (fused, 20 dense $80\times80$ products) | 1 × 14 µs (Woodbury form, below) |
//! | retraction (both factors) | 25–40 µs | 7–10 µs | 7–10 µs |
//! | two-loop without $P$, projections, pair | ≈ 80 µs (allocating) | ≈ 25 µs | ≈ 23 µs (fused axpy + dot) |
//! | **total** | **180 µs** (330 µs loaded) | **70–75 µs** | **70–72 µs** |
//!
//! | problem | iterations | before | previous | now |
//! |---|---|---|---|---|
//! | random, seeds 1/2 | 202/241 → 203/243 | 37–49 ms | 15.7–16.8 / 18.8–19.7 ms | 14.2–17.3 / 17.2–18.3 ms |
//! | criterion `couple/random/lbfgs` | | | 21–30 ms | 14.6 ms |
//! | random, unpreconditioned | 416/771 | 73 ms | 22/38 ms | |
//! | near-isometric, seeds 1/2 | 2000 (budget) | 341/325 ms | 150/154 ms | 132–144 / 142–155 ms |
//! | cat-reference ↔ cat-01, 40 points | 838 → 861 | 0.22–0.29 s | 65–87 ms | 62–84 ms |
//! | cat ↔ lion, 55 markers | 741 → 743 | 0.18–0.28 s | 65–69 ms | 62–72 ms |
//!
//! The setup (`CoupledProblem::new`) is now 0.42 ms instead of 1.2–1.7 ms:
//! $K_j = E_j + J^\top W_j J$ with $E_j$ diagonal (penalty curvature plus
//! $\delta$) and $J$ the $L\times n$ stacked coupling rows ($L = 40 < n = 80$),
//! so $K_j^{-1} = E_j^{-1} - E_j^{-1}J^\top C_j J E_j^{-1}$ with one
//! $L\times L$ core $C_j$ per column (20 Cholesky factorizations of
//! $40\times 40$ instead of 20 inverses of $80\times 80$); the products
//! with $J$ and $J^\top$ run for all columns at once ($40\times80$ times
//! $80\times 20r$). Iterations and final ratios are unchanged to 3+ digits;
//! the explicit dense inverses remain the fallback when $L \ge n$.
//! Timings are ranges over 7 solves on 2 shared, loaded cores.
//!
//! Preconditioned L-BFGS needs half to a third of the iterations of the
//! unpreconditioned one at 1.5× the cost per iteration, so it stays the
//! default; gradient descent runs out of its 2000-iteration budget
//! (its convergence is linear with the rate set by the condition number
//! of the Riemannian Hessian, which the eigenvalue gaps
//! $(\tilde\lambda_i - \tilde\lambda_j)^2$ and the rank-deficient coupling
//! make large). On the Brockett test cost L-BFGS needs several times fewer
//! iterations than gradient descent (`tests/optimize.rs`). The default
//! gradient tolerance ($10^{-5}$ relative) is kept: at $10^{-4}$ the
//! off/diagonal ratios already move in the third digit (random seed 1:
//! 0.0754 → 0.0755; near-isometric: 0.0035 → 0.0036).
//!
//! The 10 ms target for the random problem is not met (≈ 14–17 ms): ≈ 200
//! iterations × 70 µs, a lean iteration still ≈ 5 cost evaluations. What
//! remains is the preconditioner (≈ 14 µs: the Woodbury form has as many
//! flops as the dense one at $L = n/2$; a single-precision copy of the dense
//! form was tried: 15 % faster to apply but up to 20 % more iterations), the
//! $4m$ vector operations of the two-loop recursion (a compact form with
//! four matrix-vector products was tried and was not faster at $m = 10$,
//! $n = 1600$), and four tangent projections per iteration.
//!
//! ## SIMD kernels and reused buffers (latest)
//!
//! The crate is built for the baseline x86-64 target, so its own loops ran
//! two lanes wide (SSE2) while faer's products dispatch to AVX-512. The
//! flat-vector kernels (dot products, the fused update-and-dot of the
//! two-loop recursion, the one-pass $\langle s,y\rangle$, $\lVert s\rVert^2$,
//! $\lVert y\rVert^2$ of a new pair) now dispatch at run time through
//! faer's `pulp` (AVX2 + FMA); the $k$ products with the Woodbury cores
//! $C_j$ ($40\times40$, two right-hand sides: $q$ and $y$) are one
//! register-blocked kernel instead of $k$ faer calls; the preconditioner
//! and the objective keep their work buffers between calls (no allocation
//! per evaluation). Instrumented per iteration (random seed 1, quiet
//! machine, with timer overhead): two-loop 31 µs of which preconditioner
//! 17 µs (gather 1.6, $JX$ 4.2, cores 14.6 → 5.7, $J^\top T$ 4.8,
//! scatter 2.2), line search 26 µs (retraction 7.3, cost + gradient 13.3,
//! gradient projection 3.8), new pair 8.8 µs (two projections). One
//! `axpy_dot` on $n = 1600$ takes 0.22 µs.
//!
//! | random seed 1 (203 iterations, 207 evaluations, unchanged), best of 4 × 40 solves, back to back | ms per solve | µs per iteration |
//! |---|---|---|
//! | before | 14.19 | 69.9 |
//! | SIMD vector kernels + blocked cores + reused preconditioner buffers | 13.24 | 65.2 |
//! | + reused objective buffers | 12.92 | 63.6 |
//!
//! Tried and dropped (iterations are what count): L-BFGS memory 3/5/7/15/20/30
//! (random seeds 1/2: 231/297, 213/290, 208/264, 203/278, 196/272, 189/224
//! against 203/243 at 10); a fixed $\gamma$ of 0.5/1/2 instead of
//! $\langle s,y\rangle/\langle y,Py\rangle$ (216/277, 203/280, 297/359
//! with 2.5 evaluations per iteration); $\gamma$ refreshed only every 2, 3,
//! 5 or 10 iterations, which would drop the second right-hand side of the
//! preconditioner (seed 2: 262–287 iterations and up to 1.2 evaluations per
//! iteration); the other Barzilai–Borwein scaling
//! $\gamma = \langle s, P^{-1}s\rangle/\langle s,y\rangle$, which needs only
//! $Js$ (295/370 iterations at 3–4 evaluations each); an unprojected
//! $y = \operatorname{grad} f(x') - \operatorname{grad} f(x)$ (seed 2 ends
//! at a different, higher local minimum, 0.37284 against 0.37258). The
//! convergence is linear throughout (the objective gap shrinks about 2.5×
//! per 10 iterations from iteration 10 to 200), so the iteration count is
//! set by the conditioning left after the preconditioner. The remaining
//! per-iteration cost is mostly real flops (≈ 0.9 Mflop of fused
//! multiply-adds: preconditioner with two right-hand sides 320 k, four
//! projections 256 k, cost and gradient 192 k), about 50 µs at the rate
//! faer reaches on these shapes; 10 ms would need ≈ 45 µs per iteration or
//! fewer iterations.
//!
//! ## One preconditioner application per iteration (tried, dropped) and SIMD retraction (latest)
//!
//! Counts from `examples/count.rs` (the optimizer alone: no setup, start
//! or diagnostics), best of 5 × 20 solves, alternating the binaries back
//! to back on 2 shared cores at load 2–2.7.
//!
//! $P$ is fixed and linear, so the two-loop centre $P q = Pg - \sum_i
//! \alpha_i P y_i$ needs no application of $P$ once $P y_i$ is stored with
//! each pair. With $Pg$ applied once per iteration to the new gradient and
//! $P y_i$ replaced by $PD_i = Pg_{i+1} - Pg_i$ ($D_i$ the ambient
//! difference of the Riemannian gradients, $y_i = D_i + N_{i+1}\operatorname{grad}
//! f(x_i)$), $\gamma = \langle s,y\rangle/\langle y, PD\rangle$, and $q$
//! and $Pq$ updated in one fused pass, the run needs one right-hand side
//! per iteration instead of two, but random seeds 1/2 take 278/286
//! iterations (286/291 evaluations) instead of 203/242 at an unchanged
//! ≈ 63 µs per iteration: $P$ of the normal components
//! $N_{i+1}\operatorname{grad} f(x_i)$ is not negligible, and a single
//! right-hand side saves little (the 20 Woodbury cores are read once for
//! both). The exact form ($P$ on the new gradient and on $y$) reproduces
//! 204/243 iterations with the same two right-hand sides, so nothing is
//! gained; dropped. Scaling the penalty curvature of the rows outside the
//! first $k$ in the preconditioner by 0/0.1/0.5/2 gave 2000 (budget)/236/184/231
//! (seed 1) and 2000/294/271/382 (seed 2) iterations: no consistent gain.
//!
//! Kept: the trial point $X + tD$ of the retraction is one SIMD
//! fused multiply-add pass with its finiteness check (it ran as an SSE2
//! loop with a per-entry test), every finiteness check of a flat vector is
//! one SIMD pass ($v - v$ is $0$ exactly for finite $v$, NaN otherwise),
//! and the Cholesky QR and the symmetrization of the projection work on
//! plain column-major slices (the same operations in the same order).
//! Iterations, evaluations, objectives and ratios are unchanged (two
//! right-hand sides of $P$ per iteration, as before):
//!
//! | optimizer only, best of 5 × 20 | random seed 1 (203 it, 207 ev) | seed 2 (242 it, 245 ev) |
//! |---|---|---|
//! | before | 12.31 ms, 60.7 µs/it | 14.70 ms, 60.8 µs/it |
//! | SIMD retraction and finiteness checks | 11.84 ms, 58.3 µs/it | 14.18 ms, 58.6 µs/it |
//!
//! `examples/profile.rs` (full `couple`, best of 7, loaded): cat-reference ↔
//! cat-01 869 it, 58.2 → 55.7 ms; cat ↔ lion 753 it, 58.2 → 55.0 ms, the
//! same objectives and ratios to all printed digits. The 10 ms target is
//! still not met: it needs ≈ 49 µs per iteration at 203 iterations.

//! # Trust region against L-BFGS (why the trust region is the coupled problem's default)
//!
//! ## Before (the trust region not yet optimized)
//!
//! `examples/methods.rs` and `examples/pair.rs`, best of 3 on 2 loaded
//! shared cores (timings ±30 %), after the CholQR2 retraction
//! ([`Retraction::Qr`](crate::manifold::Retraction::Qr)) but *before* the
//! allocation-free line-search loop:
//!
//! | problem ($k=20$, $k'=40$) | L-BFGS (preconditioned) | trust region (preconditioned) |
//! |---|---|---|
//! | random, $l = 40$, seeds 1/2 | 204/243 it, 37/43 ms | 19/22 it, 474/852 Hessian products, 38/55 ms |
//! | near-isometric (splits $10^{-4}$, 5 % noise), seeds 1/2 | 2000 it (budget), 341/325 ms | 59/92 it, 17 000/31 500 products, 1.2/2.0 s |
//! | cat-reference ↔ cat-01, 40 points | 868 it, 0.22 s | 21 it, 2326 products, 0.21 s |
//! | cat-reference ↔ lion-reference, 55 markers | 746 it, 0.18 s | 18 it, 1115 products, 0.10 s |
//!
//! ## Now
//!
//! The inner step is brought to the standard of the L-BFGS loop: flat
//! tangent vectors and no allocation in the truncated CG, the SIMD kernels
//! (the updates of $\eta$ and $H\eta$ each fused with the inner product of
//! the model $m(\eta) - f = \langle g,\eta\rangle + \tfrac12\langle\eta,
//! H\eta\rangle$), **one** preconditioner application per inner step
//! ([`Cost::precondition_flat`](crate::Cost::precondition_flat), one
//! right-hand side; $r$ is tangent, so $z = \Pi P r$ needs one projection),
//! and a flat Hessian product
//! ([`Cost::hessian_vector_flat`](crate::Cost::hessian_vector_flat)) that
//! caches $\Lambda_s A_s$ and the penalty residual
//! $R_s = \operatorname{sym}(A_s^\top\Lambda_s A_s) - \Lambda_{s,k}$ of the
//! point for every product of an outer iteration:
//! $\nabla^2 p(A)\,Z = 4\Lambda(ZR + A\dot M)$ with
//! $\dot M = Z^\top\Lambda A + A^\top\Lambda Z$, three $k'\times k\times k$
//! products per shape. The term $-\xi\operatorname{sym}(X^\top\nabla f)$
//! uses the $k\times k$ symmetric part formed once per accepted point. One
//! inner step: 46 µs before, ≈ 34 µs now (Hessian product, $P$ ≈ 11 µs,
//! two projections ≈ 4.6 µs each, the vector updates). Same counts
//! (474/853 products on random seeds 1/2 at the old inner rule), optimizer
//! alone 22.6 → 17.3 ms and 39.2 → 30.7 ms.
//!
//! The inner rule: with $\lVert r_0\rVert \lesssim 10^{-1}$ the old
//! $\theta = 1$ asked every inner solve for $\lVert r\rVert \le
//! \lVert r_0\rVert^2$, and $\kappa$ never mattered. Hessian products
//! (random seeds 1/2) at radius factor 1: $\theta = 2$: 765/1316;
//! $\theta = 1$: 474/853; $\kappa = 0.1$, $\theta = 0.5$: 395/512;
//! $\kappa = 0.1$, $\theta = 0$: 302/416; $\kappa = 0.5$, $\theta = 0.25$:
//! 257/454 (36 outer). The initial radius factor changes the counts by
//! ±20 % without a trend (1/2/3/10/100). Kept $\kappa = 0.2$,
//! $\theta = 0.25$, radius factor 3: 276/329 products, 22/23 outer, and on
//! the real pairs 1073/625 products (27/19 outer) against 1159/514 at
//! $\kappa = 0.1$, $\theta = 0$. Capping the inner iterations at
//! 30/60/120 makes the near-isometric runs worse (0.65–1.15 s).
//!
//! | optimizer only (`examples/count.rs`), best of 4 × 10, alternating | outer / products | ms per solve |
//! |---|---|---|
//! | L-BFGS, random seed 1 | 203 it | 12.3 |
//! | trust region, random seed 1 | 22 / 276 | **9.8** |
//! | L-BFGS, random seed 2 | 242 it | 14.2 |
//! | trust region, random seed 2 | 23 / 329 | 11.4 |
//!
//! | full `couple` (`examples/profile.rs`), best of 7, loaded | L-BFGS | trust region |
//! |---|---|---|
//! | cat-reference ↔ cat-01, 40 points | 857 it, 56 ms | 27 it, 1073 products, 37 ms |
//! | cat ↔ lion, 55 markers | 826 it, 76 ms | 19 it, 625 products, 30 ms |
//! | near-isometric, seeds 1/2 | 1903 / 2000 (budget) it, 121–127 ms | 48/71 it, 8640/8437 products, 288–303 ms |
//!
//! Objectives agree to 7 digits on the random problems (seed 1
//! 0.318594406, seed 2 0.372582248) and the off/diagonal ratios to all four
//! printed digits on every problem (random 0.0779/0.0754, 0.0666/0.0783;
//! near-isometric 0.0035/0.0035; cat-01 0.0238/0.0220; lion
//! 0.0352/0.0356); the trust region ends at a slightly lower objective on
//! the near-isometric inputs, where L-BFGS exhausts its budget on seed 2.
//! So the trust region is the coupled problem's default
//! ([`CoupleParams::new`](crate::CoupleParams::new)): 1.25× faster on the
//! random problem (the 10 ms target is met by the optimizer alone on seed 1,
//! not on seed 2) and 1.5–2.5× on the real pairs. It loses on nearly
//! degenerate spectra (2.3×): the Hessian has eigenvalues down to
//! $(\tilde\lambda_i-\tilde\lambda_j)^2 \sim 10^{-9}$ (rotations inside a
//! split eigenspace that the noisy coupling barely pins), so the inner CG
//! runs 120–180 steps per outer iteration; there L-BFGS
//! ([`Method::Lbfgs`]) is the faster choice. The generic optimizer's default
//! stays L-BFGS (a cost without an exact Hessian gets a forward difference).
//!
//! ## The inner step, measured again (session 4)
//!
//! A profile of the inner step (`perf`, random seed 1) put 57 % of the time
//! in faer's GEMM micro-kernels on $40\times20\times20$ to
//! $80\times40\times20$ products (44–70 GFLOP/s) and the rest in call
//! overheads, copies and small loops. Kept:
//!
//! - the coupling Hessian as one product with the stacked rows
//!   $J_e = [R_s, -R_t]$ and two with stored $R_s^\top$, $R_t^\top$ (faer's
//!   transposed-operand products cost up to 1.6× the plain ones at these
//!   sizes); the penalty Hessian as $(\Lambda A)^\top Z$ and one product
//!   $[Z\;A][R;\dot R]$; the projections from a stored $X^\top$: one
//!   Hessian product 10.9 → 9.7 µs (`examples/inner.rs`);
//! - the preconditioner cores in 64-byte-aligned storage (the isolated
//!   kernel 4.4 → 2.35 µs for the 20 cores: misaligned AVX2 loads straddled
//!   cache lines), all rows of a core in registers, the $E^{-1}$ passes as
//!   SIMD kernels, a stored $J^\top$;
//! - `CoupledProblem::new` 394 → 138 µs (one product for the 20 Woodbury
//!   matrices, their inverses side by side in SIMD lanes: `spd.rs`);
//! - pulp's AVX-512 backend (workspace `Cargo.toml`): 5 % on top.
//!
//! | optimizer only (`examples/count.rs`), best of 8 × 20, alternating | random seed 1 | seed 2 |
//! |---|---|---|
//! | session start | 9.63 ms (276 products) | 11.38 ms (329) |
//! | the changes above, AVX2 | 8.67 ms (276) | 10.20 ms (329) |
//! | with AVX-512 | 8.24 ms (276) | 9.69 ms (329) |
//!
//! Measured and dropped:
//!
//! - *the split Hessian*: the preconditioner inverts the model Hessian
//!   $K$ (coupling Hessian plus $E_j$), so for $\tilde z = Pr = z + N$
//!   ($N$ the normal part the projection removes)
//!   $\nabla^2 f\,z = (\nabla^2 f - K)\,z + r - KN$, and $KN$ costs four
//!   $k'\times k\times k$ products from cached $R_a^\top R_b X_b$. The product
//!   fell 10.0 → 9.4 µs, but keeping $N$, $S$ and the recurrence
//!   $H\delta \leftarrow \beta H\delta - Hz$ cost as much (seed 1/2 9.46/11.12
//!   against 9.15/10.90 ms, identical counts);
//! - *a single-precision Woodbury correction* ($E^{-1}v$ and the difference
//!   in `f64`): $P$ 9.4 → 6.2 µs and random 5–8 % faster, but the error in
//!   near-degenerate directions ($E$ down to the shift $\delta$) cost
//!   products on real data: cat-reference ↔ cat-01 1084 → 1441, cat ↔ lion
//!   623 → 705;
//! - *replaying a rejected step's truncated CG* (the retry at the same point
//!   with a quarter of the radius is a prefix of the recorded run, as in
//!   GLTR): 5 % fewer products on seed 1 (274 → 261), 6 %/18 % on the
//!   near-isometric seeds, bit-identical results, but storing $\delta_i$ and
//!   $H\delta_i$ every step cost more than it saved (8.87 against 8.66 ms,
//!   10.66 against 10.29 ms, same binary);
//! - a hand-written AVX-512 small GEMM (no faster than faer's kernels),
//!   cache-line-aligned flat tangent vectors (no change), the polar
//!   retraction (331/407 products), other radius updates (shrink
//!   0.15–0.5, growth 1.5–3, thresholds 0.6–0.9: never fewer products on
//!   both seeds) and inner caps of 15–40 steps (294–493 products).

mod error;
mod flat;
mod info;
mod lbfgs;
mod line_search;
mod params;
mod trust_region;

pub use error::OptimizeError;
pub use info::{Info, StopReason};
pub use lbfgs::minimize;
pub use params::{LineSearchParams, Method, Params, TrustRegionParams};
