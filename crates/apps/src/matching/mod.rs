//! Functional correspondence between two shapes from a few corresponding
//! points (the paper's §5.1, Fig. 7): the default anchored matcher
//! ([`anchored`]), the paper's diagonal map (eq. 19) in coupled bases, the
//! standard functional map (eq. 18) in the Laplacian eigenbases; point-to-point
//! recovery and refinement.

pub mod anchored;
pub mod auto;

pub use anchored::AnchoredMatchParams;
pub use auto::{AutoMatchParams, AutoShape};

use std::time::Instant;

use cqhb_joint::CoupleParams;
use faer::{Mat, MatRef};

use crate::descriptors::{hks_default_times, landmark_heat_kernels};
use crate::error::AppsError;
use crate::fmap::{
    FmapParams, IcpParams, ZoomOutParams, fmap_from_p2p, icp_refine, multiplication_operator,
    p2p_from_fmap, solve_diagonal_fmap, solve_fmap, zoomout,
};
use crate::pipeline::basis::{SpectralBasis, mass_times};
use crate::pipeline::{Correspondence, couple_bases};
use crate::sample::random_subset;

/// Which bases and which functional-map problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MatchMethod {
    /// The default ([`anchored`]): wave-kernel descriptors, eq. 18 with
    /// descriptor commutativity in the unit-area eigenbases, then ZoomOut
    /// anchored at the correspondences by their geodesic distances, with
    /// the wave kernel signatures beside them. Needs the meshes:
    /// [`match_meshes`].
    #[default]
    Anchored,
    /// No given points ([`auto`]): a wave-kernel functional map whose
    /// orientation is fixed by orientation operators, then the anchored
    /// matcher from landmarks picked on that map. Needs the meshes:
    /// [`match_meshes`]; the correspondences passed are ignored.
    Auto,
    /// The paper's: couple the bases with the correspondences, then eq. 19
    /// (diagonal $C$) in the coupled bases.
    Coupled,
    /// The standard functional map (Ovsjanikov et al. 2012): eq. 18 in the
    /// first $k$ Laplacian eigenfunctions with Laplacian commutativity.
    Laplacian,
    /// Beyond the paper: the full eq. 18 (descriptor preservation and
    /// descriptor commutativity, no Laplacian term — $\hat\Phi^\top W\hat\Phi$
    /// is not diagonal) in the coupled bases.
    CoupledFull,
}

/// Refinement of the point-to-point map.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Refine {
    /// None: nearest neighbours in the spectral embedding of $C$.
    #[default]
    None,
    /// The ICP-like alternation of Ovsjanikov et al. in the same bases.
    Icp,
    /// ZoomOut in the Laplacian eigenbases, from the $k\times k$ map of the
    /// first point map up to [`MatchParams::zoomout`]`.k_final`.
    ZoomOut,
}

/// Parameters of [`match_shapes`].
#[derive(Debug, Clone, PartialEq)]
pub struct MatchParams {
    /// Default [`MatchMethod::Anchored`].
    pub method: MatchMethod,
    /// Default [`Refine::None`].
    pub refine: Refine,
    /// Size $k$ of the map (coupled functions, or eigenfunctions). Default 20
    /// (the paper's Fig. 7).
    pub k: usize,
    /// Coupling (with `couple.k` overwritten by `k`); default
    /// [`CoupleParams::new`].
    pub couple: CoupleParams,
    /// Eq. 18's regularization (Laplacian method). Default: Laplacian
    /// commutativity $10^{-3}$ and descriptor commutativity 1 (pyFM's
    /// `w_lap`, `w_dcomm`) with the landmark descriptors' multiplication
    /// operators (a dense system of $k^2$ unknowns, so $k \le 50$). On TOSCA
    /// human ↔ gorilla (25 points, k = 20) descriptor commutativity cut the
    /// mean geodesic error from 0.185–0.209 to 0.093–0.096 (three pairs).
    pub fmap: FmapParams,
    /// Number of heat-kernel scales per landmark descriptor. Default 3,
    /// log-spaced over the middle of the HKS range
    /// ([`hks_default_times`]).
    pub landmark_scales: usize,
    /// Default 10 alternations.
    pub icp: IcpParams,
    /// Default `k_final` = 60 (needs that many eigenpairs), step 1.
    pub zoomout: ZoomOutParams,
    /// Rounds of the loop the paper proposes (coupled method only): the
    /// point map found is sampled at [`recouple_points`](Self::recouple_points)
    /// vertices of shape 2 (seeded), the bases are re-coupled from those
    /// correspondences together with the given ones, and the map is solved
    /// again. Default 0: on TOSCA human ↔ gorilla (25 given points, 100
    /// samples, map error ≈ 0.16–0.19) one or two rounds changed the mean
    /// geodesic error by −0.024 to +0.021: no reliable gain, since the
    /// sampled correspondences are as wrong as the map.
    pub recouple_rounds: usize,
    /// Correspondences per re-coupling round. Default 50.
    pub recouple_points: usize,
    /// The anchored matcher's parameters (its $k_{\text{final}}$ needs that
    /// many eigenpairs).
    pub anchored: AnchoredMatchParams,
    /// The automatic matcher's parameters (its rounds use
    /// [`Self::anchored`]).
    pub auto: AutoMatchParams,
}

impl Default for MatchParams {
    fn default() -> Self {
        Self {
            method: MatchMethod::default(),
            refine: Refine::default(),
            k: 20,
            couple: CoupleParams::new(20),
            fmap: FmapParams {
                descriptor_commutativity: 1.0,
                ..FmapParams::default()
            },
            landmark_scales: 3,
            icp: IcpParams::default(),
            zoomout: ZoomOutParams {
                k_final: 60,
                ..ZoomOutParams::default()
            },
            recouple_rounds: 0,
            recouple_points: 50,
            anchored: AnchoredMatchParams::default(),
            auto: AutoMatchParams::default(),
        }
    }
}

/// The result of [`match_shapes`].
#[derive(Debug, Clone)]
pub struct Match {
    /// For each vertex of shape 2 its vertex on shape 1.
    pub p2p_21: Vec<usize>,
    /// The final `fmap_12` (in the bases the refinement ended in).
    pub fmap_12: Mat<f64>,
    /// The map before refinement ($k\times k$).
    pub initial_fmap_12: Mat<f64>,
    /// Coupled bases when [`MatchMethod::Coupled`] was used.
    pub coupled: Option<crate::pipeline::CoupledBases>,
    /// ICP alternations done (0 without ICP).
    pub icp_iterations: usize,
    /// Re-coupling rounds done.
    pub recouple_rounds: usize,
    /// Joint diagonalizations run: one per coupling round of the coupled
    /// methods (the first and each re-coupling), none otherwise.
    pub couplings: usize,
    /// Of [`couplings`](Self::couplings), those that stopped on their
    /// iteration budget (their best point was used).
    pub unconverged_couplings: usize,
    /// Seconds: coupling, functional map, point map and refinement.
    pub seconds: MatchSeconds,
    /// The anchored method's check of its refinement (`None` for the
    /// other methods).
    pub refinement: Option<RefinementCheck>,
}

/// Whether the anchored refinement improved the map by a measure it
/// shares with no ground truth: the mean (over the vertices of shape 2,
/// area-weighted) squared difference between the landmark distances of a
/// vertex and of its image,
/// $\sum_x d_x \sum_l (g_{1,l}(\text{p2p}_{21}(x)) - g_{2,l}(x))^2$
/// (distances ÷ √area), the feature term of the refinement's matches. The
/// refined map is returned either way — reverting to the initial map when
/// the measure grew made the within-class TOSCA maps worse (0.0173 →
/// 0.0194 mean error): the measure also rewards the coarse initial map's
/// smoothness — but a map whose refinement did not improve it is reported
/// (`improved` false; the CLI warns).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefinementCheck {
    /// The measure of the initial map (nearest neighbours of the $k\times k$ map).
    pub before: f64,
    /// The measure of the refined map.
    pub after: f64,
    /// Whether the measure decreased (or stayed).
    pub improved: bool,
}

/// Timings of [`match_shapes`] (eigensolves excluded: the bases come in).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MatchSeconds {
    /// Joint diagonalization (0 for the Laplacian method).
    pub couple: f64,
    /// Descriptors and the functional map.
    pub fmap: f64,
    /// Point map and refinement.
    pub refine: f64,
}

/// Landmark heat kernels $F$ of `basis` at `points`, normalized to unit
/// $D$-norm per column, and their coefficients $\Phi^\top D F$ in `phi`
/// ($D$-orthonormal): (coefficients, $F$).
fn landmark_coefficients(
    basis: &SpectralBasis,
    phi: MatRef<'_, f64>,
    points: &[usize],
    times: &[f64],
) -> (Mat<f64>, Mat<f64>) {
    let mut f = landmark_heat_kernels(basis.values(), basis.vectors(), points, times);
    let df = mass_times(&basis.laplacian.mass, f.as_ref());
    for c in 0..f.ncols() {
        let norm: f64 = (0..f.nrows())
            .map(|i| f[(i, c)] * df[(i, c)])
            .sum::<f64>()
            .sqrt();
        if norm > 0.0 {
            for i in 0..f.nrows() {
                f[(i, c)] /= norm;
            }
        }
    }
    let coefficients = phi.transpose() * mass_times(&basis.laplacian.mass, f.as_ref()).as_ref();
    (coefficients, f)
}

/// Matches mesh 2 to mesh 1 from `pairs` (`[vertex of 1, vertex of 2]`)
/// with any [`MatchMethod`]: returns `p2p_21` and `fmap_12`. The meshes
/// must be those of `b1`, `b2` (the anchored matcher measures geodesic
/// distances on them); the other methods are [`match_shapes`].
///
/// For [`MatchMethod::Anchored`] the maps are in the unit-area eigenbases
/// $\Phi\sqrt A$ (`initial_fmap_12` $k\times k$, `fmap_12`
/// $k_{\text{final}}\times k_{\text{final}}$) and `params.refine` must be
/// [`Refine::None`] (the method is its own refinement).
///
/// # Errors
/// As [`match_shapes`], and [`AppsError::InvalidParameter`] when the
/// eigenpairs are fewer than `params.anchored.zoomout.k_final` or a mesh
/// does not match its basis.
pub fn match_meshes(
    meshes: [&cqhb_mesh::TriMesh; 2],
    b1: &SpectralBasis,
    b2: &SpectralBasis,
    pairs: &[[u32; 2]],
    params: &MatchParams,
) -> Result<Match, AppsError> {
    if !matches!(params.method, MatchMethod::Anchored | MatchMethod::Auto) {
        return match_shapes(b1, b2, pairs, params);
    }
    if params.method == MatchMethod::Auto {
        // no correspondences: only k and the bases to check
        check_inputs(b1, b2, &[[0, 0]], params.k)?;
    } else {
        check_inputs(b1, b2, pairs, params.k)?;
    }
    if params.refine != Refine::None {
        return Err(AppsError::InvalidParameter {
            name: "refine",
            reason: "the anchored and automatic methods refine by themselves; use Refine::None"
                .into(),
        });
    }
    let t = Instant::now();
    let (initial, fmap_12, p2p_21, check) = if params.method == MatchMethod::Auto {
        auto::auto_match(meshes, [b1, b2], params.k, &params.auto, &params.anchored)?
    } else {
        let (c0, c, p2p, check) =
            anchored::anchored_match(meshes, [b1, b2], pairs, params.k, &params.anchored)?;
        (c0, c, p2p, Some(check))
    };
    Ok(auto_or_anchored(initial, fmap_12, p2p_21, check, t))
}

/// [`match_meshes`] with [`MatchMethod::Auto`] on shapes whose
/// [`AutoShape`] parts are already built (`AutoShape::new(mesh, basis,
/// params.k, &params.auto, &params.anchored)`): a collection builds them
/// once per shape, not once per pair. The same map as [`match_meshes`].
///
/// # Errors
/// As [`match_meshes`]; [`AppsError::InvalidParameter`] when the shapes
/// were built for another `params.k`.
pub fn match_prepared(
    meshes: [&cqhb_mesh::TriMesh; 2],
    bases: [&SpectralBasis; 2],
    shapes: [&AutoShape; 2],
    params: &MatchParams,
) -> Result<Match, AppsError> {
    check_inputs(bases[0], bases[1], &[[0, 0]], params.k)?;
    if shapes.iter().any(|s| s.k() != params.k) {
        return Err(AppsError::InvalidParameter {
            name: "k",
            reason: format!(
                "{}: the shapes were built for {} and {}",
                params.k,
                shapes[0].k(),
                shapes[1].k()
            ),
        });
    }
    let t = Instant::now();
    let (initial, fmap_12, p2p_21, check) =
        auto::auto_match_prepared(meshes, bases, shapes, &params.auto, &params.anchored)?;
    Ok(auto_or_anchored(initial, fmap_12, p2p_21, check, t))
}

/// The [`Match`] of the anchored and automatic methods.
fn auto_or_anchored(
    initial: Mat<f64>,
    fmap_12: Mat<f64>,
    p2p_21: Vec<usize>,
    check: Option<RefinementCheck>,
    t: Instant,
) -> Match {
    Match {
        p2p_21,
        fmap_12,
        refinement: check,
        initial_fmap_12: initial,
        coupled: None,
        icp_iterations: 0,
        recouple_rounds: 0,
        couplings: 0,
        unconverged_couplings: 0,
        seconds: MatchSeconds {
            couple: 0.0,
            fmap: 0.0,
            refine: t.elapsed().as_secs_f64(),
        },
    }
}

fn check_inputs(
    b1: &SpectralBasis,
    b2: &SpectralBasis,
    pairs: &[[u32; 2]],
    k: usize,
) -> Result<(), AppsError> {
    if k == 0 || k > b1.k_prime() || k > b2.k_prime() {
        return Err(AppsError::InvalidParameter {
            name: "k",
            reason: format!(
                "k = {k} with {} and {} eigenpairs",
                b1.k_prime(),
                b2.k_prime()
            ),
        });
    }
    for (points, basis, shape) in [(0usize, b1, 0usize), (1, b2, 1)] {
        if let Some((r, p)) = pairs
            .iter()
            .enumerate()
            .find(|(_, p)| p[points] as usize >= basis.n())
        {
            return Err(AppsError::VertexOutOfRange {
                coupling: 0,
                pair: r,
                shape,
                vertex: p[points] as usize,
                n_vertices: basis.n(),
            });
        }
    }
    if pairs.is_empty() {
        return Err(AppsError::InvalidParameter {
            name: "pairs",
            reason: "no correspondences".into(),
        });
    }
    Ok(())
}

/// Matches shape 2 to shape 1 from `pairs` (`[vertex of 1, vertex of 2]`)
/// with a method that needs only the eigenbases: returns `p2p_21` and
/// `fmap_12`.
///
/// The correspondences are used twice, as the paper does: to couple the
/// bases (coupled method only) and as landmark descriptors (heat kernels
/// around each point at [`MatchParams::landmark_scales`] scales; the times
/// are taken from shape 1's spectrum and used on both shapes, so the
/// descriptors stay comparable across scale only for shapes of similar
/// size — normalize the meshes' areas first otherwise).
///
/// # Errors
/// [`AppsError::InvalidParameter`] when $k$ exceeds the eigenpairs
/// available (or ZoomOut's `k_final` does), errors of the coupling and of
/// the functional-map solve.
pub fn match_shapes(
    b1: &SpectralBasis,
    b2: &SpectralBasis,
    pairs: &[[u32; 2]],
    params: &MatchParams,
) -> Result<Match, AppsError> {
    let k = params.k;
    check_inputs(b1, b2, pairs, k)?;
    if matches!(params.method, MatchMethod::Anchored | MatchMethod::Auto) {
        return Err(AppsError::InvalidParameter {
            name: "method",
            reason: "the anchored and automatic methods need the meshes: use match_meshes".into(),
        });
    }
    let all_times = hks_default_times(b1.values(), params.landmark_scales + 2);
    let times = &all_times[1..all_times.len() - 1];
    let p1: Vec<usize> = pairs.iter().map(|p| p[0] as usize).collect();
    let p2: Vec<usize> = pairs.iter().map(|p| p[1] as usize).collect();
    let (mut couple_seconds, mut fmap_seconds) = (0.0, 0.0);
    let mut coupling_pairs = pairs.to_vec();
    let mut rounds = 0;
    let (mut couplings, mut unconverged_couplings) = (0, 0);
    let (coupled, initial, first_p2p) = loop {
        let t0 = Instant::now();
        let coupled = match params.method {
            MatchMethod::Coupled | MatchMethod::CoupledFull => {
                let mut cp = params.couple;
                cp.k = k;
                let corr = Correspondence {
                    source: 0,
                    target: 1,
                    pairs: coupling_pairs.clone(),
                };
                Some(couple_bases(
                    &[b1, b2],
                    std::slice::from_ref(&corr),
                    &cp,
                    true,
                )?)
            }
            MatchMethod::Laplacian | MatchMethod::Anchored | MatchMethod::Auto => None,
        };
        if let Some(c) = &coupled {
            couplings += 1;
            unconverged_couplings += usize::from(!c.info.converged);
        }
        couple_seconds += t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let (phi_1, phi_2): (MatRef<'_, f64>, MatRef<'_, f64>) = match &coupled {
            Some(c) => (c.bases[0].as_ref(), c.bases[1].as_ref()),
            None => (b1.vectors().subcols(0, k), b2.vectors().subcols(0, k)),
        };
        let (a, f1) = landmark_coefficients(b1, phi_1, &p1, times);
        let (b, f2) = landmark_coefficients(b2, phi_2, &p2, times);
        let c = match params.method {
            MatchMethod::Coupled => solve_diagonal_fmap(a.as_ref(), b.as_ref())?,
            MatchMethod::Laplacian
            | MatchMethod::CoupledFull
            | MatchMethod::Anchored
            | MatchMethod::Auto => {
                let ops = if params.fmap.descriptor_commutativity > 0.0 {
                    let (m1, m2) = (b1.laplacian.mass.lumped(), b2.laplacian.mass.lumped());
                    (0..f1.ncols())
                        .map(|d| {
                            let col = |f: &Mat<f64>| {
                                (0..f.nrows()).map(|i| f[(i, d)]).collect::<Vec<_>>()
                            };
                            (
                                multiplication_operator(phi_1, &m1, &col(&f1)),
                                multiplication_operator(phi_2, &m2, &col(&f2)),
                            )
                        })
                        .collect()
                } else {
                    Vec::new()
                };
                let fmap = match params.method {
                    MatchMethod::CoupledFull => FmapParams {
                        laplacian_commutativity: 0.0,
                        ..params.fmap
                    },
                    _ => params.fmap,
                };
                solve_fmap(
                    a.as_ref(),
                    b.as_ref(),
                    &b1.values()[..k],
                    &b2.values()[..k],
                    &ops,
                    &fmap,
                )?
            }
        };
        let p2p = p2p_from_fmap(c.as_ref(), phi_1, phi_2);
        fmap_seconds += t1.elapsed().as_secs_f64();
        if coupled.is_none() || rounds == params.recouple_rounds {
            break (coupled, c, p2p);
        }
        rounds += 1;
        // the given correspondences stay; the map adds samples
        coupling_pairs = pairs.to_vec();
        coupling_pairs.extend(
            random_subset(b2.n(), params.recouple_points, rounds as u64)
                .into_iter()
                .map(|v| [p2p[v] as u32, v as u32]),
        );
    };
    let (phi_1, phi_2): (MatRef<'_, f64>, MatRef<'_, f64>) = match &coupled {
        Some(c) => (c.bases[0].as_ref(), c.bases[1].as_ref()),
        None => (b1.vectors().subcols(0, k), b2.vectors().subcols(0, k)),
    };

    let t2 = Instant::now();
    let mass_2 = &b2.laplacian.mass;
    let (fmap_12, p2p_21, icp_iterations) = match params.refine {
        Refine::None => (initial.clone(), first_p2p, 0),
        Refine::Icp => icp_refine(initial.as_ref(), phi_1, phi_2, mass_2, &params.icp)?,
        Refine::ZoomOut => {
            let kf = params.zoomout.k_final;
            if kf > b1.k_prime() || kf > b2.k_prime() {
                return Err(AppsError::InvalidParameter {
                    name: "zoomout.k_final",
                    reason: format!("{kf} with {} and {} eigenpairs", b1.k_prime(), b2.k_prime()),
                });
            }
            let start = fmap_from_p2p(
                b1.vectors().subcols(0, k),
                b2.vectors().subcols(0, k),
                mass_2,
                &first_p2p,
            )?;
            let (c, p2p) = zoomout(
                start.as_ref(),
                b1.vectors(),
                b2.vectors(),
                mass_2,
                &params.zoomout,
            )?;
            (c, p2p, 0)
        }
    };
    Ok(Match {
        p2p_21,
        fmap_12,
        refinement: None,
        initial_fmap_12: initial,
        coupled,
        icp_iterations,
        recouple_rounds: rounds,
        couplings,
        unconverged_couplings,
        seconds: MatchSeconds {
            couple: couple_seconds,
            fmap: fmap_seconds,
            refine: t2.elapsed().as_secs_f64(),
        },
    })
}
