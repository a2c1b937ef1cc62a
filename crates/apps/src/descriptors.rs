//! Spectral point descriptors: the heat kernel signature (Sun, Ovsjanikov,
//! Guibas 2009), the wave kernel signature (Aubry, Schlickewei, Cremers
//! 2011) and landmark heat kernels.
//!
//! All take the eigenpairs $(\lambda_i, \phi_i)$ of $W\phi = \lambda D\phi$
//! ($D$-orthonormal, ascending) and return an $n\times q$ matrix, one
//! descriptor per column. Eigenvalues are in 1/length², times in length².

use faer::{Mat, MatRef};

/// Eigenvalues below this fraction of the largest count as zero (the
/// constant functions of each component).
const ZERO: f64 = 1e-8;

fn first_positive(evals: &[f64]) -> f64 {
    let max = evals.iter().copied().fold(0.0, f64::max);
    evals
        .iter()
        .copied()
        .find(|&l| l > ZERO * max)
        .unwrap_or(max)
}

/// `count` times log-spaced from $4\ln 10/\lambda_{\max}$ to
/// $4\ln 10/\lambda_{\min}$, $\lambda_{\min}$ the first non-zero eigenvalue
/// (Sun et al.'s choice, also pyFM's).
pub fn hks_default_times(evals: &[f64], count: usize) -> Vec<f64> {
    let max = evals.iter().copied().fold(0.0, f64::max);
    let (lo, hi) = (
        4.0 * 10f64.ln() / max,
        4.0 * 10f64.ln() / first_positive(evals),
    );
    log_space(lo, hi, count)
}

fn log_space(lo: f64, hi: f64, count: usize) -> Vec<f64> {
    match count {
        0 => Vec::new(),
        1 => vec![(lo * hi).sqrt()],
        _ => (0..count)
            .map(|i| (lo.ln() + (hi.ln() - lo.ln()) * i as f64 / (count - 1) as f64).exp())
            .collect(),
    }
}

/// $\mathrm{HKS}(x, t) = \sum_i e^{-\lambda_i t}\phi_i(x)^2$ for each time.
pub fn hks(evals: &[f64], evecs: MatRef<'_, f64>, times: &[f64]) -> Mat<f64> {
    Mat::from_fn(evecs.nrows(), times.len(), |x, c| {
        evals
            .iter()
            .enumerate()
            .map(|(i, l)| (-l * times[c]).exp() * evecs[(x, i)] * evecs[(x, i)])
            .sum()
    })
}

/// $\mathrm{WKS}(x, e) = \sum_i \phi_i(x)^2 g_i(e) / \sum_i g_i(e)$ with
/// $g_i(e) = \exp(-(e - \log\lambda_i)^2/(2\sigma^2))$, `count` energies
/// evenly spaced in $[\log\lambda_{\min}, \log\lambda_{\max}]$ and
/// $\sigma = 7\,\delta$, $\delta$ the energy spacing (Aubry et al.'s
/// choice). Zero eigenvalues are left out.
pub fn wks(evals: &[f64], evecs: MatRef<'_, f64>, count: usize) -> Mat<f64> {
    let min = first_positive(evals);
    let idx: Vec<usize> = (0..evals.len()).filter(|&i| evals[i] >= min).collect();
    let logs: Vec<f64> = idx.iter().map(|&i| evals[i].ln()).collect();
    let (lo, hi) = (
        logs.first().copied().unwrap_or(0.0),
        logs.last().copied().unwrap_or(0.0),
    );
    let delta = if count > 1 {
        (hi - lo) / (count - 1) as f64
    } else {
        hi - lo
    };
    let sigma = 7.0 * delta.max(f64::MIN_POSITIVE);
    let energies: Vec<f64> = (0..count).map(|c| lo + delta * c as f64).collect();
    let weights: Vec<Vec<f64>> = energies
        .iter()
        .map(|e| {
            logs.iter()
                .map(|l| (-(e - l).powi(2) / (2.0 * sigma * sigma)).exp())
                .collect()
        })
        .collect();
    Mat::from_fn(evecs.nrows(), count, |x, c| {
        let w = &weights[c];
        let norm: f64 = w.iter().sum();
        idx.iter()
            .zip(w)
            .map(|(&i, wi)| wi * evecs[(x, i)] * evecs[(x, i)])
            .sum::<f64>()
            / norm
    })
}

/// Heat kernels around landmarks: column $(l, c)$ (landmark-major) is
/// $k_{t_c}(x, p_l) = \sum_i e^{-\lambda_i t_c}\phi_i(x)\phi_i(p_l)$, a
/// smooth bump of radius $\sim\sqrt{t_c}$ at landmark $p_l$. Corresponding
/// landmarks on two shapes give corresponding functions (the coupling
/// points turned into descriptors).
///
/// # Panics
/// If a landmark is not a row of `evecs`.
pub fn landmark_heat_kernels(
    evals: &[f64],
    evecs: MatRef<'_, f64>,
    landmarks: &[usize],
    times: &[f64],
) -> Mat<f64> {
    let nt = times.len();
    let mut out = Mat::zeros(evecs.nrows(), landmarks.len() * nt);
    for (l, &p) in landmarks.iter().enumerate() {
        for (c, t) in times.iter().enumerate() {
            let coef: Vec<f64> = evals
                .iter()
                .enumerate()
                .map(|(i, lam)| (-lam * t).exp() * evecs[(p, i)])
                .collect();
            for x in 0..evecs.nrows() {
                out[(x, l * nt + c)] = coef
                    .iter()
                    .enumerate()
                    .map(|(i, w)| w * evecs[(x, i)])
                    .sum();
            }
        }
    }
    out
}

/// Energies and bandwidth of the wave kernels as pyFM chooses them
/// (`auto_WKS`): with $e_{\min} = \log\lambda_{\min}$ (first non-zero) and
/// $e_{\max} = \log\lambda_{\max}$, $\sigma = 7(e_{\max} - e_{\min})/q$ and
/// `count` = $q$ energies evenly spaced in
/// $[e_{\min} + 2\sigma, e_{\max} - 2\sigma]$, so that no band hangs over the
/// end of the computed spectrum. Returns (energies, $\sigma$).
pub fn wave_energies(evals: &[f64], count: usize) -> (Vec<f64>, f64) {
    let min = first_positive(evals);
    let max = evals.iter().copied().fold(0.0, f64::max);
    let (lo, hi) = (min.ln(), max.ln());
    let sigma = (7.0 * (hi - lo) / count.max(1) as f64).max(f64::MIN_POSITIVE);
    let (a, b) = (lo + 2.0 * sigma, hi - 2.0 * sigma);
    let energies = match count {
        0 => Vec::new(),
        1 => vec![0.5 * (a + b)],
        _ => (0..count)
            .map(|i| a + (b - a) * i as f64 / (count - 1) as f64)
            .collect(),
    };
    (energies, sigma)
}

/// The band-pass weights $g_i(e)/\sum_i g_i(e)$,
/// $g_i(e) = \exp(-(e - \log\lambda_i)^2 / 2\sigma^2)$, of each energy
/// (rows) over the eigenpairs (columns; zero eigenvalues get weight 0).
fn wave_weights(evals: &[f64], energies: &[f64], sigma: f64) -> Mat<f64> {
    let min = first_positive(evals);
    let mut w = Mat::from_fn(energies.len(), evals.len(), |c, i| {
        if evals[i] >= min {
            (-(energies[c] - evals[i].ln()).powi(2) / (2.0 * sigma * sigma)).exp()
        } else {
            0.0
        }
    });
    for c in 0..energies.len() {
        let s: f64 = (0..evals.len()).map(|i| w[(c, i)]).sum();
        if s > 0.0 {
            for i in 0..evals.len() {
                w[(c, i)] /= s;
            }
        }
    }
    w
}

/// Wave kernel signatures at given energies (pyFM's scaled `WKS`):
/// $\sum_i \hat g_i(e)\,\phi_i(x)^2$ with the normalized weights
/// $\hat g_i(e) = g_i(e)/\sum_j g_j(e)$. $n\times$ `energies.len()`.
pub fn wave_kernel_signature(
    evals: &[f64],
    evecs: MatRef<'_, f64>,
    energies: &[f64],
    sigma: f64,
) -> Mat<f64> {
    wave_descriptors(evals, evecs, &[], energies, sigma)
}

/// [`wave_kernel_signature`] and [`landmark_wave_kernels`] side by side in
/// one matrix ($n\times (1 + p)q$: the $q$ signatures, then the landmarks'
/// kernels), each product written in place.
///
/// # Panics
/// If a landmark is not a row of `evecs`.
pub fn wave_descriptors(
    evals: &[f64],
    evecs: MatRef<'_, f64>,
    landmarks: &[usize],
    energies: &[f64],
    sigma: f64,
) -> Mat<f64> {
    let w = wave_weights(evals, energies, sigma);
    let q = energies.len();
    let mut out = Mat::zeros(evecs.nrows(), (1 + landmarks.len()) * q);
    let mut sq = evecs.to_owned();
    for j in 0..sq.ncols() {
        sq.col_as_slice_mut(j).iter_mut().for_each(|x| *x *= *x);
    }
    let (mut wks, mut lwks) = out.as_mut().split_at_col_mut(q);
    wks.copy_from(sq.as_ref() * w.transpose());
    // coefficients (k' × p·q): w[c, i] φ_i(p_l)
    let coef = Mat::from_fn(evals.len(), landmarks.len() * q, |i, col| {
        let (l, c) = (col / q, col % q);
        w[(c, i)] * evecs[(landmarks[l], i)]
    });
    faer::linalg::matmul::matmul(
        lwks.as_mut(),
        faer::Accum::Replace,
        evecs,
        coef.as_ref(),
        1.0,
        faer::Par::Seq,
    );
    out
}

/// Wave kernels around landmarks (pyFM's scaled `lm_WKS`): column
/// $l\cdot q + c$ is $\sum_i \hat g_i(e_c)\,\phi_i(p_l)\,\phi_i(x)$, the band
/// $e_c$ of the spectral delta at landmark $p_l$. Landmark-major, like
/// [`landmark_heat_kernels`].
///
/// # Panics
/// If a landmark is not a row of `evecs`.
pub fn landmark_wave_kernels(
    evals: &[f64],
    evecs: MatRef<'_, f64>,
    landmarks: &[usize],
    energies: &[f64],
    sigma: f64,
) -> Mat<f64> {
    let w = wave_weights(evals, energies, sigma);
    let q = energies.len();
    // coefficients (k' × p·q): w[c, i] φ_i(p_l)
    let coef = Mat::from_fn(evals.len(), landmarks.len() * q, |i, col| {
        let (l, c) = (col / q, col % q);
        w[(c, i)] * evecs[(landmarks[l], i)]
    });
    evecs * coef.as_ref()
}
