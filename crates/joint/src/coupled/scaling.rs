//! The normalization of the coupled objective: eigenvalues divided by a
//! per-shape scale and coupling rows by the root of their expected energy,
//! so that the default $\mu = 1$ weighs coupling and diagonality comparably
//! on any mesh. The raw variants give the paper's eq. 10 exactly.

use super::input::Coupling;
use crate::error::JointError;

/// How the eigenvalues enter the off-diagonality penalty.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum EigenvalueScaling {
    /// Divide the eigenvalues of shape $s$ by $\sigma_s = \max_i |\lambda_i|$
    /// (for an ascending non-negative spectrum, the largest eigenvalue used,
    /// $\lambda_{k'}$): $\tilde\Lambda_s = \bar\Lambda_s/\sigma_s$ has entries
    /// in $[0, 1]$, so the penalty is dimensionless, of order one, and
    /// invariant to the scale of the mesh ($\lambda \propto 1/\text{length}^2$).
    /// The penalty of shape $s$ is the raw one divided by $\sigma_s^2$.
    /// Default.
    #[default]
    Largest,
    /// $\sigma_s = 1$: the paper's raw eqs. 9/11.
    Raw,
}

/// How the eigenvector rows of a coupling are normalized.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CouplingScaling {
    /// Each side's rows are divided by the root of their expected energy in
    /// $k$ coupled functions: the term of coupling $e = (s, t)$ is
    /// $$\mu\,\Big\lVert\Big(\frac{P\bar\Phi_s}{\sqrt{e_s}} A_s - \frac{Q\bar\Phi_t}{\sqrt{e_t}} A_t\Big)V\Big\rVert_F^2,
    /// \qquad e_s = \frac{k}{k'_s}\lVert P\bar\Phi_s\rVert_F^2\,\overline{v^2},\quad
    /// e_t = \frac{k}{k'_t}\lVert Q\bar\Phi_t\rVert_F^2\,\overline{v^2},$$
    /// $\overline{v^2}$ the mean of the squared weights. All $k'$ columns
    /// enter, so $e_s$ does not change when the eigenvectors are rotated
    /// inside an eigenspace (or sign-flipped): an exactly coupled solution
    /// stays exact under the scaling.
    ///
    /// The term is then a *relative* squared residual: $0$ for perfectly
    /// coupled bases, about $2$ for uncorrelated ones, independent of the
    /// number $l$ of correspondences (energies grow like $l$), of each
    /// mesh's scale and resolution ($D$-orthonormal eigenvectors scale like
    /// $1/\sqrt{\text{area}}$, so shapes of different areas are compared
    /// fairly) and of the scale of $V$. For shapes of equal area it is the
    /// paper's term with $\mu_{\text{paper}} = \mu/e$. Together with
    /// [`EigenvalueScaling::Largest`] the default $\mu = 1$ weighs coupling
    /// and diagonality comparably on any mesh. Default.
    #[default]
    Energy,
    /// No scaling: $\mu$ is the paper's raw weight,
    /// $\mu\lVert(P\bar\Phi_s A_s - Q\bar\Phi_t A_t)V\rVert_F^2$.
    Raw,
}

impl EigenvalueScaling {
    /// $\sigma_s$ for shape `shape` with eigenvalues `evals`.
    ///
    /// # Errors
    ///
    /// [`JointError::ZeroSpectrum`] when [`EigenvalueScaling::Largest`]
    /// meets an all-zero spectrum.
    pub(super) fn scale(self, shape: usize, evals: &[f64]) -> Result<f64, JointError> {
        Ok(match self {
            EigenvalueScaling::Raw => 1.0,
            EigenvalueScaling::Largest => {
                let m = evals.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
                if m == 0.0 {
                    return Err(JointError::ZeroSpectrum { shape });
                }
                m
            }
        })
    }
}

impl CouplingScaling {
    /// The row scales $[\alpha_e, \beta_e] = [e_s^{-1/2}, e_t^{-1/2}]$ of
    /// coupling `index` ($[1, 1]$ for [`CouplingScaling::Raw`]), with `v2`
    /// the squared weights $v_j^2$ (`None`: $V = I$) and $k$ coupled functions.
    ///
    /// # Errors
    ///
    /// [`JointError::ZeroCouplingEnergy`] when an energy is zero or not finite.
    pub(super) fn row_scales(
        self,
        index: usize,
        c: &Coupling,
        v2: Option<&[f64]>,
        k: usize,
    ) -> Result<[f64; 2], JointError> {
        let mut scales = [1.0; 2];
        if self == CouplingScaling::Energy {
            let mean_v2 = v2.map_or(1.0, |v| v.iter().sum::<f64>() / k as f64);
            let norms =
                crate::kernels::linalg::norm2_pair(c.rows_source.as_ref(), c.rows_target.as_ref());
            for ((scale, rows), norm) in scales
                .iter_mut()
                .zip([&c.rows_source, &c.rows_target])
                .zip([norms.0, norms.1])
            {
                let energy = norm * k as f64 / rows.ncols() as f64 * mean_v2;
                if !(energy > 0.0 && energy.is_finite()) {
                    return Err(JointError::ZeroCouplingEnergy { coupling: index });
                }
                *scale = 1.0 / energy.sqrt();
            }
        }
        Ok(scales)
    }
}
