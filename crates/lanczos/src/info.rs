//! What a solve did: iterations, solves, timings, residuals.

use crate::inertia::Inertia;

/// Which solver produced the result.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// The dense generalized eigensolver.
    Dense,
    /// Shift-invert block Lanczos at one shift.
    Lanczos,
    /// Spectrum slicing: block Lanczos at several shifts.
    Slicing,
}

impl Method {
    /// The lower-case name: `dense`, `lanczos` or `slicing` (as in
    /// `eigs.json`).
    pub fn name(self) -> &'static str {
        match self {
            Method::Dense => "dense",
            Method::Lanczos => "lanczos",
            Method::Slicing => "slicing",
        }
    }
}

/// One inertia check: Sylvester's law counted `expected` eigenvalues in
/// $[\mathrm{lo}, \mathrm{hi})$ and the solver had found `found` there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InertiaCheck {
    /// Lower end (a shift where the inertia was taken, or $-\infty$ when
    /// the count below it is known to be 0).
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
    /// Count from the inertia, $\nu(\mathrm{hi}) - \nu(\mathrm{lo})$.
    pub expected: usize,
    /// Eigenvalues found in the interval.
    pub found: usize,
}

/// Where the iteration's time went (seconds, all shifts together): a
/// coarse profile, measured with `Instant` around each phase.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Profile {
    /// Operator applications $T F = (A - \sigma B)^{-1} B F$ (the
    /// multi-right-hand-side triangular solves).
    pub operator_seconds: f64,
    /// $B$-orthogonalization of the new blocks (Gram–Schmidt and SVQB).
    pub orthogonalize_seconds: f64,
    /// Rayleigh–Ritz at the restarts: the small eigenproblem and the basis
    /// update $V \leftarrow V Y$.
    pub restart_seconds: f64,
    /// Residual estimates and true residuals of the candidates, locking.
    pub residual_seconds: f64,
}

/// Diagnostics of [`solve`](crate::solve).
#[derive(Debug, Clone)]
pub struct Info {
    /// The solver used.
    pub method: Method,
    /// Problem size $n$.
    pub n: usize,
    /// The shifts used (one per slice; empty for the dense solver).
    pub shifts: Vec<f64>,
    /// Block expansions (each one operator application on a block).
    pub iterations: usize,
    /// Thick restarts.
    pub restarts: usize,
    /// Operator applications counted per vector (solves with one
    /// right-hand side each).
    pub solves: usize,
    /// Numeric factorizations (shifts and inertia checks).
    pub factorizations: usize,
    /// Stored values of each factor $L$ (0 for dense).
    pub factor_len: usize,
    /// Inertia of $A - \sigma B$ at the first shift.
    pub inertia: Inertia,
    /// Inertia checks performed.
    pub inertia_checks: Vec<InertiaCheck>,
    /// Backward error of each returned pair (same order as the values).
    pub residuals: Vec<f64>,
    /// Block size used.
    pub block_size: usize,
    /// Largest active basis used.
    pub max_basis: usize,
    /// Seconds in factorizations (symbolic and numeric, inertia checks
    /// included).
    pub factor_seconds: f64,
    /// Seconds in the iteration (or the dense solve).
    pub solve_seconds: f64,
    /// Seconds in total.
    pub total_seconds: f64,
    /// Breakdown of the iteration's time.
    pub profile: Profile,
}

impl Profile {
    pub(crate) fn add(&mut self, o: &Profile) {
        self.operator_seconds += o.operator_seconds;
        self.orthogonalize_seconds += o.orthogonalize_seconds;
        self.restart_seconds += o.restart_seconds;
        self.residual_seconds += o.residual_seconds;
    }
}

impl Info {
    /// Adds the counters of one Lanczos run (one attempt of one shift).
    pub(crate) fn add_run(&mut self, st: &crate::block_lanczos::Stats) {
        self.iterations += st.iterations;
        self.restarts += st.restarts;
        self.solves += st.solves;
        self.profile.add(&st.profile);
    }

    pub(crate) fn new(method: Method, n: usize) -> Info {
        Info {
            method,
            n,
            shifts: Vec::new(),
            iterations: 0,
            restarts: 0,
            solves: 0,
            factorizations: 0,
            factor_len: 0,
            inertia: Inertia::default(),
            inertia_checks: Vec::new(),
            residuals: Vec::new(),
            block_size: 0,
            max_basis: 0,
            factor_seconds: 0.0,
            solve_seconds: 0.0,
            total_seconds: 0.0,
            profile: Profile::default(),
        }
    }

    /// The largest backward error.
    pub fn max_residual(&self) -> f64 {
        self.residuals.iter().fold(0.0, |m, r| f64::max(m, *r))
    }
}
