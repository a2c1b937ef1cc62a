//! The entry points: validation, the choice between the dense solver, one
//! shift and spectrum slicing, and the inertia check that proves no
//! eigenvalue is missing.

use std::time::Instant;

use faer::Mat;

use crate::block_lanczos::{self, Config, Locked, Stats};
use crate::dense::{dense_eigen, nearest};
use crate::error::EigenError;
use crate::info::{InertiaCheck, Info, Method};
use crate::operator::PencilOperator;
use crate::params::{AUTO_SHIFT_FACTOR, Params, Progress, Shift};
use crate::pencil::Pencil;
use crate::residual::backward_errors;
use crate::shift_invert::Factorization;

/// Above this size the dense solver is never chosen for $3k > n$.
const DENSE_MAX: usize = 8000;
/// Two eigenvalue estimates closer than this (relative to the spectrum's
/// scale) are treated as one cluster: no inertia shift is put between them.
const GAP_REL: f64 = 1e-8;

/// Eigenpairs of $A x = \lambda B x$.
#[derive(Debug, Clone)]
pub struct Eigen {
    /// The eigenvalues, ascending.
    pub values: Vec<f64>,
    /// The eigenvectors as columns ($n \times k$), $B$-orthonormal:
    /// $\Phi^\top B \Phi = I$.
    pub vectors: Mat<f64>,
    /// What the solve did.
    pub info: Info,
}

/// The `k` eigenpairs of the pencil nearest the shift (by default the `k`
/// smallest of a positive semi-definite $A$); see the crate docs.
///
/// # Errors
/// [`EigenError::TooManyEigenpairs`], [`EigenError::InvalidParameter`],
/// [`EigenError::SingularShift`], [`EigenError::NoConvergence`] (carrying
/// the pairs that converged), [`EigenError::MissingEigenvalues`],
/// [`EigenError::Dense`], [`EigenError::Factorization`].
pub fn solve(pencil: &Pencil<'_>, params: &Params) -> Result<Eigen, EigenError> {
    solve_with_progress(pencil, params, &mut |_| {})
}

/// [`solve`] calling `progress` after every restart (for a progress bar).
///
/// # Errors
/// As [`solve`].
pub fn solve_with_progress(
    pencil: &Pencil<'_>,
    params: &Params,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Eigen, EigenError> {
    let t0 = Instant::now();
    params.validate()?;
    let n = pencil.n();
    let k = params.k;
    if k > n {
        return Err(EigenError::TooManyEigenpairs { k, n });
    }
    let sigma = resolve_shift(pencil, params.shift);
    let mut out = if n <= params.dense_threshold || (3 * k > n && n <= DENSE_MAX) {
        solve_dense(pencil, params, sigma)?
    } else if k > params.slice_threshold && params.shift == Shift::Auto {
        crate::slicing::solve_sliced(pencil, params, sigma, progress)?
    } else {
        solve_one_shift(pencil, params, sigma, k, progress)?
    };
    out.info.total_seconds = t0.elapsed().as_secs_f64();
    Ok(out)
}

/// The shift of [`Shift`] for this pencil.
pub fn resolve_shift(pencil: &Pencil<'_>, shift: Shift) -> f64 {
    match shift {
        Shift::Auto => -AUTO_SHIFT_FACTOR * pencil.diagonal_scale(),
        Shift::Value(s) => s,
    }
}

fn solve_dense(pencil: &Pencil<'_>, params: &Params, sigma: f64) -> Result<Eigen, EigenError> {
    let t = Instant::now();
    let (values, vectors) = dense_eigen(pencil, params.par)?;
    let sel = nearest(&values, sigma, params.k);
    let vals: Vec<f64> = sel.iter().map(|&i| values[i]).collect();
    let vecs = Mat::<f64>::from_fn(pencil.n(), sel.len(), |i, j| vectors[(i, sel[j])]);
    let mut info = Info::new(Method::Dense, pencil.n());
    info.residuals = backward_errors(pencil, &vals, vecs.as_ref());
    info.solve_seconds = t.elapsed().as_secs_f64();
    Ok(Eigen {
        values: vals,
        vectors: vecs,
        info,
    })
}

/// From this many wanted pairs on, the default basis has at least
/// [`EXTRA_COLUMNS`] columns beyond them.
const EXTRA_FROM: usize = 40;
/// See [`EXTRA_FROM`].
const EXTRA_COLUMNS: usize = 80;

/// Default active basis size for `want` pairs and block `b`:
/// $\max(2k', k' + 4b, 6b)$, and at least $k' + 80$ for $k' \ge 40$.
///
/// Why the last clause: on the icospheres at $k = 50$ the wider basis
/// takes a sixth fewer solves and half the restarts; for $k \le 30$ a
/// wider basis does not help, and from $k \approx 70$ on $2k'$ dominates
/// anyway (`docs/PERFORMANCE.md`).
pub(crate) fn basis_size(params: &Params, want: usize) -> usize {
    let b = params.block();
    let m = params.max_basis.unwrap_or_else(|| {
        let extra = if want >= EXTRA_FROM {
            want + EXTRA_COLUMNS
        } else {
            0
        };
        (2 * want).max(want + 4 * b).max(6 * b).max(extra)
    });
    m.div_ceil(b) * b
}

/// Block Krylov–Schur at `fact`'s shift until `nev` pairs nearest it have
/// converged.
#[allow(clippy::too_many_arguments)]
pub(crate) fn iterate(
    pencil: &Pencil<'_>,
    fact: &Factorization,
    params: &Params,
    nev: usize,
    prior: Option<&Locked>,
    seed: u64,
    base: Progress,
    progress: &mut dyn FnMut(&Progress),
) -> Result<(Locked, Vec<f64>, Stats), EigenError> {
    let op = PencilOperator::new(*pencil, fact);
    let sigma = fact.sigma();
    let cfg = Config {
        nev,
        block: params.block(),
        max_basis: basis_size(
            params,
            nev.saturating_sub(prior.map_or(0, |p| p.theta.len())),
        ),
        tol: params.tolerance,
        max_restarts: params.max_restarts,
        seed,
        par: params.par,
    };
    let start = if seed == params.seed {
        params.start.as_ref().map(|s| s.as_ref())
    } else {
        None
    };
    let mut cb = |nl: usize, st: Stats| {
        progress(&Progress {
            converged: base.converged + nl.min(nev),
            wanted: base.wanted,
            restarts: base.restarts + st.restarts,
            solves: base.solves + st.solves,
        })
    };
    match block_lanczos::run(&op, &cfg, prior, start, &mut cb) {
        Ok(o) => Ok((o.locked, o.ritz, o.stats)),
        Err(o) => {
            let mut pairs: Vec<(f64, f64)> = o
                .locked
                .theta
                .iter()
                .zip(&o.locked.residuals)
                .map(|(t, r)| (sigma + 1.0 / t, *r))
                .collect();
            pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
            Err(EigenError::NoConvergence {
                wanted: nev,
                values: pairs.iter().map(|p| p.0).collect(),
                residuals: pairs.iter().map(|p| p.1).collect(),
                restarts: o.stats.restarts,
                solves: o.stats.solves,
                tolerance: params.tolerance,
            })
        }
    }
}

/// A shift in the first gap above `edge` among `known` (sorted ascending),
/// the gap being wider than `tol`; past the last known value, `edge` plus
/// a margin.
pub(crate) fn gap_above(edge: f64, known: &[f64], tol: f64, margin: f64) -> f64 {
    let mut cur = edge;
    for &x in known.iter().filter(|&&x| x > edge) {
        if x - cur > tol {
            return 0.5 * (cur + x);
        }
        cur = x;
    }
    cur + margin
}

/// Mirror of [`gap_above`].
pub(crate) fn gap_below(edge: f64, known: &[f64], tol: f64, margin: f64) -> f64 {
    let neg: Vec<f64> = known.iter().rev().map(|x| -x).collect();
    -gap_above(-edge, &neg, tol, margin)
}

fn solve_one_shift(
    pencil: &Pencil<'_>,
    params: &Params,
    sigma: f64,
    k: usize,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Eigen, EigenError> {
    let n = pencil.n();
    let mut info = Info::new(Method::Lanczos, n);
    let t = Instant::now();
    let fact = Factorization::new(pencil, sigma, params.ordering, params.par)?;
    info.factor_seconds += t.elapsed().as_secs_f64();
    info.factorizations += 1;
    info.factor_len = fact.factor_len();
    info.inertia = fact.inertia();
    info.shifts.push(sigma);
    info.block_size = params.block();
    info.max_basis = basis_size(params, k);
    let scale = pencil.diagonal_scale();
    let nu_sigma = fact.inertia().negative;

    let t_solve = Instant::now();
    let mut prior: Option<Locked> = None;
    let mut nev = k;
    let mut attempt = 0u64;
    loop {
        let base = Progress {
            converged: 0,
            wanted: k,
            restarts: info.restarts,
            solves: info.solves,
        };
        let (locked, ritz, st) = iterate(
            pencil,
            &fact,
            params,
            nev,
            prior.as_ref(),
            params.seed.wrapping_add(attempt),
            base,
            progress,
        )?;
        info.add_run(&st);
        let lambda: Vec<f64> = locked.theta.iter().map(|t| sigma + 1.0 / t).collect();
        let sel = nearest(&lambda, sigma, k);
        if !params.verify_inertia || sel.len() < k {
            if sel.len() < k {
                // Cannot happen (the run ends with nev ≥ k locked).
                return Err(EigenError::NoConvergence {
                    wanted: k,
                    values: sel.iter().map(|&i| lambda[i]).collect(),
                    residuals: sel.iter().map(|&i| locked.residuals[i]).collect(),
                    restarts: info.restarts,
                    solves: info.solves,
                    tolerance: params.tolerance,
                });
            }
            return Ok(finish(info, t_solve, &lambda, &locked, &sel));
        }
        // The interval that must hold every eigenvalue nearer σ than the
        // farthest one selected.
        let d_max = sel
            .iter()
            .map(|&i| (lambda[i] - sigma).abs())
            .fold(0.0, f64::max);
        let mut known: Vec<f64> = lambda.clone();
        known.extend(ritz.iter().filter(|t| **t != 0.0).map(|t| sigma + 1.0 / t));
        known.sort_by(f64::total_cmp);
        let sel_max = sel
            .iter()
            .map(|&i| lambda[i])
            .fold(f64::NEG_INFINITY, f64::max);
        let sel_min = sel.iter().map(|&i| lambda[i]).fold(f64::INFINITY, f64::min);
        let tol = GAP_REL * (scale + sigma.abs());
        let margin = 0.05 * (d_max + tol);
        // Sylvester's count of eigenvalues below `x`, one factorization.
        let count_below = |x: f64, info: &mut Info| -> Result<usize, EigenError> {
            let t = Instant::now();
            let nu = fact.inertia_at(pencil, x)?.negative;
            info.factorizations += 1;
            info.factor_seconds += t.elapsed().as_secs_f64();
            Ok(nu)
        };
        let hi = gap_above(sel_max.max(sigma + d_max), &known, tol, margin);
        let nu_hi = count_below(hi, &mut info)?;
        let (lo, nu_lo) = if nu_sigma == 0 && sel_min > sigma {
            (sigma, 0)
        } else {
            let lo = gap_below(sel_min.min(sigma - d_max), &known, tol, margin);
            (lo, count_below(lo, &mut info)?)
        };
        let expected = nu_hi.saturating_sub(nu_lo);
        let found = lambda.iter().filter(|&&l| l >= lo && l < hi).count();
        let check = InertiaCheck {
            lo,
            hi,
            expected,
            found,
        };
        info.inertia_checks.push(check);
        if expected == found {
            return Ok(finish(info, t_solve, &lambda, &locked, &sel));
        }
        // Fewer found than counted because the farthest selected value is
        // one copy of a multiple eigenvalue whose other copies the basis
        // could not all lock: then the count just *below* that cluster must
        // match, and the selected copies are eigenpairs by their residuals.
        if found < expected && sel_min >= sigma {
            let cluster_min = lambda
                .iter()
                .copied()
                .filter(|l| (l - sel_max).abs() <= tol)
                .fold(sel_max, f64::min);
            let below = gap_below(cluster_min, &known, tol, margin);
            if below > lo {
                let nu_below = count_below(below, &mut info)?;
                let found_below = lambda.iter().filter(|&&l| l >= lo && l < below).count();
                let selected_below = sel.iter().filter(|&&i| lambda[i] < below).count();
                let check = InertiaCheck {
                    lo,
                    hi: below,
                    expected: nu_below.saturating_sub(nu_lo),
                    found: found_below,
                };
                info.inertia_checks.push(check);
                if check.expected == found_below
                    && selected_below == found_below
                    && selected_below < sel.len()
                {
                    return Ok(finish(info, t_solve, &lambda, &locked, &sel));
                }
            }
        }
        let (more, deflated) =
            retry_missing(&check, locked, &mut attempt, params.inertia_retries, 0)?;
        nev = more;
        prior = Some(deflated);
    }
}

/// After an inertia check over $[\mathrm{lo}, \mathrm{hi})$ that did not
/// match, for one shift and for a slice alike: when fewer eigenvalues were
/// found than Sylvester's law counts, the iteration reruns from a fresh
/// random block with everything found (`locked`) deflated, asking for the
/// missing ones (at least `min_extra` more); returns that number of pairs
/// wanted and the pairs to deflate, and counts the attempt. More found
/// than counted (a numerical failure), or no retries left
/// (`retries` = [`Params::inertia_retries`]), is
/// [`EigenError::MissingEigenvalues`].
pub(crate) fn retry_missing(
    check: &InertiaCheck,
    locked: Locked,
    attempt: &mut u64,
    retries: usize,
    min_extra: usize,
) -> Result<(usize, Locked), EigenError> {
    if check.found > check.expected || *attempt as usize >= retries {
        return Err(EigenError::MissingEigenvalues {
            lo: check.lo,
            hi: check.hi,
            expected: check.expected,
            found: check.found,
        });
    }
    *attempt += 1;
    let nev = locked.theta.len() + (check.expected - check.found).max(min_extra);
    Ok((nev, locked))
}

fn finish(
    mut info: Info,
    t_solve: Instant,
    lambda: &[f64],
    locked: &Locked,
    sel: &[usize],
) -> Eigen {
    let n = locked.vectors.nrows();
    info.residuals = sel.iter().map(|&i| locked.residuals[i]).collect();
    info.solve_seconds = t_solve.elapsed().as_secs_f64() - 0.0;
    Eigen {
        values: sel.iter().map(|&i| lambda[i]).collect(),
        vectors: {
            let mut out = Mat::<f64>::zeros(n, sel.len());
            for (j, &i) in sel.iter().enumerate() {
                out.col_mut(j).copy_from(locked.vectors.col(i));
            }
            out
        },
        info,
    }
}
