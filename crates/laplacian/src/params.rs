//! Parameters of [`assemble`](crate::assemble), with documented defaults.

use crate::error::LaplacianError;

/// Default $\varepsilon$ of [`DegeneratePolicy::Mollify`] and
/// [`DegeneratePolicy::Skip`]: the triangle-inequality margin, relative to
/// the mean edge length (Sharp & Crane 2020, §4.5, use $10^{-6}$ too).
pub const DEFAULT_MOLLIFY_EPSILON: f64 = 1e-6;

/// Default threshold of [`DegeneratePolicy::Strict`]: the quality
/// $q = 4\sqrt3 A / (a^2 + b^2 + c^2)$ below which a face is refused. It is
/// the `near_degenerate_quality` default of
/// [`cqhb_mesh::validate::ValidateParams`], so strict mode refuses exactly the
/// faces that `cqhb info` reports as zero-area or near-degenerate (smallest
/// angle below about 0.03°, cotangent above about 1700).
pub const DEFAULT_STRICT_MIN_QUALITY: f64 = 1e-3;

/// Default [`DelaunayParams::tolerance`].
pub const DEFAULT_DELAUNAY_TOLERANCE: f64 = 1e-12;

/// Default [`DelaunayParams::max_flips_per_edge`].
pub const DEFAULT_MAX_FLIPS_PER_EDGE: usize = 100;

/// Which mass matrix $D$ to assemble. Every kind satisfies
/// $\mathbf 1^\top D \mathbf 1 = $ total area (units: length²).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum MassKind {
    /// The paper's lumped mass: $D_{ii} = \frac13 \sum_{t \ni i} A_t$,
    /// a third of the area of the triangles around vertex $i$. Diagonal.
    #[default]
    Barycentric,
    /// Mixed Voronoi mass (Meyer, Desbrun, Schröder & Barr 2003), with
    /// libigl's `MASSMATRIX_TYPE_VORONOI` semantics: in a triangle with no
    /// obtuse angle, corner $i$ gets its Voronoi area
    /// $\frac18 (\ell_{ij}^2 \cot\theta_k + \ell_{ik}^2 \cot\theta_j)$;
    /// in an obtuse triangle the obtuse corner gets $A/2$ and the two others
    /// $A/4$. Diagonal. (A right angle counts as not obtuse; both rules
    /// agree there.)
    Voronoi,
    /// The consistent (full) linear-FEM mass: per triangle $A/6$ on the
    /// diagonal and $A/12$ for each pair of its corners. Sparse, with the
    /// same pattern as $W$; its row sums are the barycentric masses.
    Full,
}

impl MassKind {
    /// Every kind, in a fixed order.
    pub const ALL: [MassKind; 3] = [MassKind::Barycentric, MassKind::Voronoi, MassKind::Full];

    /// The lower-case name used by the CLI and in `laplacian.json`:
    /// `barycentric`, `voronoi`, `full`.
    pub fn name(self) -> &'static str {
        match self {
            MassKind::Barycentric => "barycentric",
            MassKind::Voronoi => "voronoi",
            MassKind::Full => "full",
        }
    }
}

impl std::fmt::Display for MassKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for MassKind {
    type Err = String;

    /// Parses `barycentric`, `voronoi` or `full` (case-insensitive).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        MassKind::ALL
            .into_iter()
            .find(|k| k.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| {
                format!("unknown mass kind {s:?} (expected barycentric, voronoi or full)")
            })
    }
}

/// What to do with degenerate triangles.
///
/// Two kinds of degeneracy are told apart:
///
/// - a face that **repeats a vertex index** (`[3, 3, 7]`) has no geometry at
///   all. It contributes nothing to $W$, to $D$ or to the sparsity pattern
///   under `Mollify` and `Skip`, and is an error under `Strict`;
/// - a face is **collapsed** when its edge lengths fail the triangle
///   inequality by less than a margin, $\min_k (\ell_i + \ell_j - \ell_k) <
///   \varepsilon \bar h$, with $\bar h$ the mean edge length (over the sides
///   of all faces with three distinct vertices). Zero-area faces (collinear or
///   coincident corners) are collapsed for any $\varepsilon > 0$.
///
/// [`Info::degenerate`](crate::Info::degenerate) lists both kinds by index.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DegeneratePolicy {
    /// Intrinsic mollification (Sharp & Crane 2020, "A Laplacian for
    /// nonmanifold triangle meshes", §4.5). The default.
    ///
    /// Every edge length is increased by the same
    /// $\delta = \max\bigl(0, \max_{t,k} (\varepsilon \bar h - (\ell_i + \ell_j - \ell_k))\bigr)$,
    /// the smallest value making every face satisfy the triangle inequality
    /// with margin $\varepsilon \bar h$. When $\delta > 0$ every face's
    /// cotangents *and area* come from the mollified lengths (law of
    /// cosines, Kahan's stable Heron formula), so $W$ and $D$ describe the
    /// same (mollified) metric and $\mathbf 1^\top D \mathbf 1$ is its area,
    /// slightly larger than the mesh's: a collapsed face of size $\ell$ gains
    /// an area of order $\sqrt{\varepsilon}\,\ell^2$, every other face of
    /// order $\delta \ell$ (one zero-area face on a 32-face grid adds
    /// $2.6 \cdot 10^{-5}$ of the area).
    /// When $\delta = 0$ (no collapsed face) nothing changes: the result is
    /// bitwise the plain cotangent Laplacian computed from edge vectors.
    /// $\delta$ is reported as [`Info::mollify_delta`](crate::Info::mollify_delta).
    Mollify {
        /// Margin relative to the mean edge length; finite, in $(0, 1)$.
        /// Default [`DEFAULT_MOLLIFY_EPSILON`].
        epsilon: f64,
    },
    /// Collapsed faces (same criterion and $\varepsilon$ as `Mollify`) are
    /// dropped, like faces that repeat a vertex: they contribute nothing to
    /// $W$, $D$ or the pattern, so $\mathbf 1^\top D \mathbf 1$ is the area of
    /// the remaining faces. Every other face keeps its exact cotangents.
    Skip {
        /// Margin relative to the mean edge length; finite, in $(0, 1)$.
        epsilon: f64,
    },
    /// Refuse degenerate input: the first face (lowest index) that repeats a
    /// vertex, has zero area, or has quality
    /// $q = 4\sqrt3 A / (a^2 + b^2 + c^2)$ below `min_quality` is an error
    /// naming it ([`LaplacianError::RepeatedVertex`],
    /// [`LaplacianError::DegenerateFace`]).
    Strict {
        /// Quality threshold in $[0, 1]$; default [`DEFAULT_STRICT_MIN_QUALITY`].
        min_quality: f64,
    },
}

impl Default for DegeneratePolicy {
    fn default() -> Self {
        DegeneratePolicy::mollify()
    }
}

impl DegeneratePolicy {
    /// `Mollify` with [`DEFAULT_MOLLIFY_EPSILON`].
    pub fn mollify() -> Self {
        DegeneratePolicy::Mollify {
            epsilon: DEFAULT_MOLLIFY_EPSILON,
        }
    }

    /// `Skip` with [`DEFAULT_MOLLIFY_EPSILON`].
    pub fn skip() -> Self {
        DegeneratePolicy::Skip {
            epsilon: DEFAULT_MOLLIFY_EPSILON,
        }
    }

    /// `Strict` with [`DEFAULT_STRICT_MIN_QUALITY`] (what the CLI's `--strict` uses).
    pub fn strict() -> Self {
        DegeneratePolicy::Strict {
            min_quality: DEFAULT_STRICT_MIN_QUALITY,
        }
    }

    /// A short name for reports: `mollify`, `skip` or `strict`.
    pub fn name(&self) -> &'static str {
        match self {
            DegeneratePolicy::Mollify { .. } => "mollify",
            DegeneratePolicy::Skip { .. } => "skip",
            DegeneratePolicy::Strict { .. } => "strict",
        }
    }
}

/// Parameters of the intrinsic Delaunay flip algorithm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DelaunayParams {
    /// An interior edge is flipped when $\cot\alpha + \cot\beta < -$`tolerance`
    /// (a dimensionless, absolute threshold on the cotangent sum). The
    /// tolerance keeps exactly cocircular quadrilaterals (a regular grid, where
    /// the sum is 0 up to rounding) from being flipped back and forth. An edge
    /// left with $-$`tolerance` $\le \cot\alpha + \cot\beta < 0$ is
    /// cocircular up to rounding and its exact weight is 0: the assembly sets
    /// off-diagonal entries in $(0,$ `tolerance`$]$ to 0, so every interior
    /// off-diagonal entry of the intrinsic $W$ is $\le 0$ exactly. Finite,
    /// $\ge 0$. Default [`DEFAULT_DELAUNAY_TOLERANCE`].
    pub tolerance: f64,
    /// Cap on the number of flips, per edge of the triangulation: the loop
    /// stops with [`LaplacianError::FlipLimit`] after
    /// `max_flips_per_edge × edges` flips. Every flip strictly improves the
    /// triangulation and the algorithm terminates (Bobenko & Springborn
    /// 2007); in practice it needs far fewer flips than there are edges, so
    /// the default [`DEFAULT_MAX_FLIPS_PER_EDGE`] only guards against
    /// rounding-driven cycles.
    pub max_flips_per_edge: usize,
}

impl Default for DelaunayParams {
    fn default() -> Self {
        DelaunayParams {
            tolerance: DEFAULT_DELAUNAY_TOLERANCE,
            max_flips_per_edge: DEFAULT_MAX_FLIPS_PER_EDGE,
        }
    }
}

/// Parameters of [`assemble`](crate::assemble).
///
/// `Params::default()` is the paper's discretization: cotangent stiffness,
/// barycentric lumped mass, degenerate faces mollified (a no-op on a mesh
/// without collapsed faces), no intrinsic Delaunay flips.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Params {
    /// Mass matrix kind. Default [`MassKind::Barycentric`].
    pub mass: MassKind,
    /// Treatment of degenerate faces. Default [`DegeneratePolicy::Mollify`]
    /// with $\varepsilon = 10^{-6}$.
    pub degenerate: DegeneratePolicy,
    /// Build the operators on the intrinsic Delaunay triangulation
    /// (Bobenko & Springborn 2007; Sharp, Soliman & Crane 2019) instead of
    /// the mesh's own triangles. Default `false`.
    pub intrinsic_delaunay: bool,
    /// Flip-algorithm settings, used when `intrinsic_delaunay` is set.
    pub delaunay: DelaunayParams,
}

impl Params {
    /// Checks every numeric field against its documented range.
    ///
    /// # Errors
    /// [`LaplacianError::InvalidParameter`] naming the first bad field.
    pub fn validate(&self) -> Result<(), LaplacianError> {
        match self.degenerate {
            DegeneratePolicy::Mollify { epsilon } | DegeneratePolicy::Skip { epsilon } => {
                if !(epsilon.is_finite() && epsilon > 0.0 && epsilon < 1.0) {
                    return Err(LaplacianError::InvalidParameter {
                        parameter: "degenerate.epsilon",
                        value: epsilon,
                        requirement: "finite and in (0, 1)",
                    });
                }
            }
            DegeneratePolicy::Strict { min_quality } => {
                if !(0.0..=1.0).contains(&min_quality) {
                    return Err(LaplacianError::InvalidParameter {
                        parameter: "degenerate.min_quality",
                        value: min_quality,
                        requirement: "in [0, 1]",
                    });
                }
            }
        }
        let tol = self.delaunay.tolerance;
        if !(tol.is_finite() && tol >= 0.0) {
            return Err(LaplacianError::InvalidParameter {
                parameter: "delaunay.tolerance",
                value: tol,
                requirement: "finite and not negative",
            });
        }
        Ok(())
    }
}
