//! Spectrum slicing for large $k$: consecutive intervals
//! $[\ell_0, \ell_1), [\ell_1, \ell_2), \dots$ of the spectrum, each solved
//! at its own shift (a new numeric factorization on the shared symbolic
//! one), each *proved complete* by Sylvester's law: the number of
//! eigenvalues found in $[\ell_j, \ell_{j+1})$ equals
//! $\nu(\ell_{j+1}) - \nu(\ell_j)$, $\nu$ the count of negative pivots of
//! $LDL^\top(A - \ell B)$. Intervals share their ends, so the union has
//! neither duplicates nor gaps.
//!
//! Slice $j > 0$ puts its shift at $\sigma_j = \ell_j + w/2$ with
//! $w = k_j / \rho$, $\rho$ the eigenvalue density measured so far (for a
//! surface Weyl's law makes it nearly constant) and $k_j$ the pairs aimed
//! at ([`Params::slice_size`]); it asks for the $k_j' = \lceil 1.3 k_j\rceil + b$
//! pairs nearest $\sigma_j$ (both sides), keeps those in $[\ell_j, \ell_{j+1})$
//! where $\ell_{j+1}$ is a gap above the found ones, and reruns with more
//! pairs when the found ones do not reach down to $\ell_j$.

use std::time::Instant;

use faer::Mat;

use crate::dense::nearest;
use crate::error::EigenError;
use crate::info::{InertiaCheck, Info, Method};
use crate::params::{Params, Progress};
use crate::pencil::Pencil;
use crate::residual::backward_errors;
use crate::shift_invert::Factorization;
use crate::solve::{Eigen, basis_size, gap_above, iterate, retry_missing};

/// Pairs of different slices are $B$-orthogonal only to the accuracy of the
/// eigenvectors (tolerance / relative gap). Two passes of block classical
/// Gram–Schmidt against the earlier slices and a $B$-renormalization make
/// $\Phi^\top B \Phi = I$ to rounding; the new vectors stay orthonormal
/// among themselves to the same order.
fn orthogonalize_against(
    pencil: &Pencil<'_>,
    prev: faer::MatRef<'_, f64>,
    new: &mut Mat<f64>,
    par: faer::Par,
) {
    use faer::linalg::matmul::matmul;
    let (n, c) = (new.nrows(), new.ncols());
    let mut bx = Mat::<f64>::zeros(n, c);
    if prev.ncols() > 0 {
        for _ in 0..2 {
            pencil.apply_b(bx.as_mut(), new.as_ref());
            let coef = prev.transpose() * &bx;
            matmul(
                new.as_mut(),
                faer::Accum::Add,
                prev,
                coef.as_ref(),
                -1.0,
                par,
            );
        }
    }
    pencil.apply_b(bx.as_mut(), new.as_ref());
    for j in 0..c {
        let mut s = 0.0;
        for i in 0..n {
            s += new[(i, j)] * bx[(i, j)];
        }
        let inv = 1.0 / s.max(f64::MIN_POSITIVE).sqrt();
        for i in 0..n {
            new[(i, j)] *= inv;
        }
    }
}

/// Relative width below which two estimates are one cluster (see `solve`).
const GAP_REL: f64 = 1e-8;

pub(crate) fn solve_sliced(
    pencil: &Pencil<'_>,
    params: &Params,
    sigma0: f64,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Eigen, EigenError> {
    let n = pencil.n();
    let k = params.k;
    let b = params.block();
    let mut info = Info::new(Method::Slicing, n);
    info.block_size = b;
    let t = Instant::now();
    let mut fact = Factorization::new(pencil, sigma0, params.ordering, params.par)?;
    info.factor_seconds += t.elapsed().as_secs_f64();
    info.factorizations += 1;
    info.factor_len = fact.factor_len();
    info.inertia = fact.inertia();
    let scale = pencil.diagonal_scale();
    let tol = GAP_REL * (scale + sigma0.abs());
    let t_solve = Instant::now();

    // Accepted pairs, ascending by construction of the slices.
    let mut values: Vec<f64> = Vec::new();
    let mut residuals: Vec<f64> = Vec::new();
    let mut accepted_vecs = Mat::<f64>::zeros(n, 0);
    let mut lo = sigma0;
    let mut nu_lo = fact.inertia().negative;
    let mut lambda_min = f64::NAN;
    let mut slice = 0u64;
    while values.len() < k {
        let want = params.slice_size.min(k - values.len());
        let (sigma, mut nev) = if slice == 0 {
            (sigma0, want)
        } else {
            let density = values.len() as f64 / (lo - lambda_min).max(tol);
            let width = want as f64 / density;
            (lo + 0.5 * width, (want as f64 * 1.3).ceil() as usize + b)
        };
        if slice > 0 {
            let t = Instant::now();
            fact.refactor(pencil, sigma)?;
            info.factor_seconds += t.elapsed().as_secs_f64();
            info.factorizations += 1;
        }
        info.shifts.push(sigma);
        info.max_basis = info.max_basis.max(basis_size(params, nev));
        let mut prior = None;
        let mut attempt = 0u64;
        loop {
            let base = Progress {
                converged: values.len(),
                wanted: k,
                restarts: info.restarts,
                solves: info.solves,
            };
            let seed = params.seed.wrapping_add(1000 * slice + attempt);
            let (locked, ritz, st) = iterate(
                pencil,
                &fact,
                params,
                nev,
                prior.as_ref(),
                seed,
                base,
                progress,
            )?;
            info.add_run(&st);
            let lambda: Vec<f64> = locked.theta.iter().map(|t| sigma + 1.0 / t).collect();
            let sel = nearest(&lambda, sigma, nev.min(lambda.len()));
            let d_max = sel
                .iter()
                .map(|&i| (lambda[i] - sigma).abs())
                .fold(0.0, f64::max);
            if slice > 0 && sigma - d_max > lo {
                // The nearest pairs do not reach down to the slice's start:
                // ask for more.
                if attempt as usize >= params.inertia_retries + 2 {
                    return Err(EigenError::MissingEigenvalues {
                        lo,
                        hi: sigma - d_max,
                        expected: 0,
                        found: 0,
                    });
                }
                attempt += 1;
                nev = locked.theta.len() + nev / 2 + b;
                prior = Some(locked);
                continue;
            }
            let reach = sigma + d_max;
            let mut inside: Vec<usize> = (0..lambda.len())
                .filter(|&i| lambda[i] >= lo && lambda[i] <= reach)
                .collect();
            inside.sort_by(|&i, &j| lambda[i].total_cmp(&lambda[j]));
            let mut known: Vec<f64> = lambda.clone();
            known.extend(ritz.iter().filter(|t| **t != 0.0).map(|t| sigma + 1.0 / t));
            known.sort_by(f64::total_cmp);
            let edge = inside.last().map_or(lo, |&i| lambda[i]);
            let hi = gap_above(edge, &known, tol, 0.05 * (d_max + tol)).min(reach.max(edge + tol));
            let t = Instant::now();
            let nu_hi = fact.inertia_at(pencil, hi)?.negative;
            info.factor_seconds += t.elapsed().as_secs_f64();
            info.factorizations += 1;
            let expected = nu_hi.saturating_sub(nu_lo);
            let accepted: Vec<usize> = inside.iter().copied().filter(|&i| lambda[i] < hi).collect();
            let found = accepted.len();
            let check = InertiaCheck {
                lo,
                hi,
                expected,
                found,
            };
            info.inertia_checks.push(check);
            if expected == found && found > 0 {
                if values.is_empty() {
                    lambda_min = lambda[accepted[0]];
                }
                let mut new =
                    Mat::<f64>::from_fn(n, accepted.len(), |r, j| locked.vectors[(r, accepted[j])]);
                orthogonalize_against(pencil, accepted_vecs.as_ref(), &mut new, params.par);
                let mut all = Mat::<f64>::zeros(n, accepted_vecs.ncols() + new.ncols());
                all.as_mut()
                    .subcols_mut(0, accepted_vecs.ncols())
                    .copy_from(&accepted_vecs);
                all.as_mut()
                    .subcols_mut(accepted_vecs.ncols(), new.ncols())
                    .copy_from(&new);
                accepted_vecs = all;
                for &i in &accepted {
                    values.push(lambda[i]);
                    residuals.push(locked.residuals[i]);
                }
                lo = hi;
                nu_lo = nu_hi;
                break;
            }
            // Too few (or none yet): rerun deflated, asking at least a
            // block more.
            let (more, deflated) =
                retry_missing(&check, locked, &mut attempt, params.inertia_retries, b)?;
            nev = more;
            prior = Some(deflated);
        }
        slice += 1;
    }
    values.truncate(k);
    let vectors = accepted_vecs.as_ref().subcols(0, k).to_owned();
    // The cross-slice orthogonalization moved the vectors by about the
    // tolerance: report the residuals of what is returned.
    info.residuals = backward_errors(pencil, &values, vectors.as_ref());
    drop(residuals);
    info.solve_seconds = t_solve.elapsed().as_secs_f64();
    Ok(Eigen {
        values,
        vectors,
        info,
    })
}
