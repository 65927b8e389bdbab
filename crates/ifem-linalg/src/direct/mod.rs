//! Sparse direct solvers on faer 0.24: symbolic analysis once, numeric
//! refactorization on the same pattern, in-place solves for one or many right-hand
//! sides.
//!
//! * [`FactorKind::Ldlt`]: LDLᵀ without pivoting, for symmetric quasi-definite
//!   matrices such as the pinned, PSPG-stabilized Stokes matrix `[A Bᵀ; B −C]` with A
//!   and C positive definite. Such matrices are strongly factorizable: LDLᵀ exists for
//!   every symmetric permutation (Vanderbei, SIAM J. Optim. 5, 1995), so the fill
//!   reducing AMD ordering can be used with no numerical pivoting. D then has as many
//!   positive entries as A has rows and as many negative entries as C
//!   ([`FactorStats::positive_pivots`], [`FactorStats::negative_pivots`]).
//!   Uses `faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky,
//!   SymbolicCholesky::factorize_numeric_ldlt, LdltRef}`.
//! * [`FactorKind::Lu`]: LU with partial pivoting and a COLAMD column ordering for
//!   nonsymmetric matrices (`faer::sparse::linalg::lu`).
//!
//! The CSR matrix is handed to faer without copying through
//! [`crate::csr::as_faer_csc_transpose`], i.e. faer sees **Aᵀ**. For LDLᵀ this is A
//! itself (symmetric); for LU faer factors Aᵀ = P⁻¹ L U Q⁻¹ and a solve with A is a
//! *transpose* solve with that factorization.
//!
//! Singular matrices. faer's LDLᵀ stops on an exactly zero pivot; a pivot that is
//! merely tiny (round-off on a singular matrix, e.g. an unpinned pressure) is caught
//! here by the relative pivot test of [`DirectOptions::pivot_rel_tol`]. faer's LU
//! reports a structurally singular matrix but divides by a numerically zero pivot
//! without complaint (and gives no access to its pivots), so after every numeric
//! factorization one probe solve with a fixed right-hand side checks that the solution
//! is finite ([`LinalgError::SingularFactor`]) and that its residual is small
//! ([`LinalgError::NumericallySingular`]); every solve also checks its output. faer
//! calls are additionally wrapped in `catch_unwind`, so an internal assertion in faer
//! becomes [`LinalgError::Internal`], not a panic through the caller.
//!
//! Files: this one (options, statistics, symbolic analysis and numeric factorization), `solve`
//! (solves, iterative refinement and the probe of every factorization), `pivots` (the diagonal
//! of an LDLᵀ factor, its size and the original index of an elimination step).

mod pivots;
mod solve;

use crate::csr::{as_faer_csc_transpose, check_symmetric, pattern_fingerprint};
use crate::error::{LinalgError, Result};
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::sparse::linalg::lu::{NumericLu, SymbolicLu, factorize_symbolic_lu};
use faer::sparse::linalg::{LuError, SupernodalThreshold};
use faer::{Par, Side};
use pivots::{ldlt_bytes, ldlt_pivots, original_index};
use sprs::CsMat;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Mutex;

/// Which factorization.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FactorKind {
    /// LDLᵀ, no pivoting: symmetric quasi-definite (or definite) matrices.
    Ldlt,
    /// LU with partial pivoting: general square matrices.
    Lu,
}

/// Options of a [`DirectSolver`].
#[derive(Debug, Clone)]
pub struct DirectOptions {
    /// Threads of the symbolic and numeric factorizations: 0 = the rayon pool, 1 = sequential.
    pub threads: usize,
    /// Threads of the triangular solves (same code). Default 1: on the 2-core Xeon faer's
    /// parallel supernodal solve is slower than the sequential one, most of all in batches
    /// (default mesh, 5,625 nodes: 7.4–7.6 against 14.8–19.9 ms per column of a 32-column
    /// batch; 17,797 nodes: 32.7 against 57.5 ms per column, one right-hand side 235 against
    /// 323 ms; the numeric factorization there 13.3 s sequential against 11.6 s parallel;
    /// `benches/examples/ordering.rs --threads N`, 2026-12-17).
    pub solve_threads: usize,
    /// LDLᵀ: verify that the matrix is symmetric before factoring (faer reads only one
    /// triangle, so a nonsymmetric matrix would silently be factored as another one).
    pub check_symmetry: bool,
    /// Relative tolerance of the symmetry check (times max |a_ij|).
    pub symmetry_tol: f64,
    /// LDLᵀ: a pivot with |d_k| <= pivot_rel_tol · max_j |d_j| is reported as
    /// [`LinalgError::ZeroPivot`] (singular to working precision). 0 disables the test
    /// (faer still stops on an exactly zero pivot).
    pub pivot_rel_tol: f64,
    /// After every numeric factorization, solve A x = b for a fixed pseudo-random b and
    /// require ‖A x − b‖ / ‖b‖ <= probe_residual_tol, else
    /// [`LinalgError::NumericallySingular`]. This catches singular matrices whose
    /// pivots are round-off rather than exact zeros (LU gives no pivot access). The cost
    /// is one solve and one mat-vec. `f64::INFINITY` keeps only the finiteness check.
    pub probe_residual_tol: f64,
    /// Force the supernodal (true) or simplicial (false) variant; `None` lets faer
    /// choose from the flop count.
    pub supernodal: Option<bool>,
    /// Refinement steps the probe solve may take before its residual is judged (default 2;
    /// more for operators whose contrast costs the factorization digits).
    pub probe_refinement_steps: usize,
    /// LDLᵀ: the elimination order (new position → original unknown), e.g. from
    /// [`crate::ordering::nested_dissection`]; `None`: faer's approximate minimum degree.
    pub ordering: Option<Vec<usize>>,
}

impl Default for DirectOptions {
    fn default() -> Self {
        Self {
            threads: 0,
            solve_threads: 1,
            check_symmetry: true,
            symmetry_tol: 1e-12,
            pivot_rel_tol: 1e-13,
            probe_residual_tol: 1e-6,
            supernodal: None,
            probe_refinement_steps: 2,
            ordering: None,
        }
    }
}

/// faer's parallelism for a thread count (0 = the rayon pool, 1 = sequential).
fn par(threads: usize) -> Par {
    match threads {
        1 => Par::Seq,
        t => Par::rayon(t),
    }
}

impl DirectOptions {
    fn par(&self) -> Par {
        par(self.threads)
    }
    fn solve_par(&self) -> Par {
        par(self.solve_threads)
    }
    fn threshold(&self) -> SupernodalThreshold {
        match self.supernodal {
            None => SupernodalThreshold::AUTO,
            Some(true) => SupernodalThreshold::FORCE_SUPERNODAL,
            Some(false) => SupernodalThreshold::FORCE_SIMPLICIAL,
        }
    }
}

/// Size and pivot information of a factorization.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FactorStats {
    /// dimension
    pub n: usize,
    /// stored entries of the matrix
    pub matrix_nnz: usize,
    /// stored entries of the factor (L and D for LDLᵀ); `None` for LU, whose factor
    /// storage faer 0.24 does not expose
    pub factor_nnz: Option<usize>,
    /// bytes of the factor (values and row indices); `None` for LU
    pub factor_bytes: Option<usize>,
    /// bytes of the reusable single right-hand-side solve workspace
    pub solve_scratch_bytes: usize,
    /// whether faer chose (or was forced to) the supernodal variant (LDLᵀ only;
    /// `None` for LU)
    pub supernodal: Option<bool>,
    /// LDLᵀ: number of positive entries of D
    pub positive_pivots: Option<usize>,
    /// LDLᵀ: number of negative entries of D
    pub negative_pivots: Option<usize>,
    /// LDLᵀ: min |d_k|
    pub min_abs_pivot: Option<f64>,
    /// LDLᵀ: max |d_k|
    pub max_abs_pivot: Option<f64>,
    /// ‖A x − b‖ / ‖b‖ of the probe solve after the last factorization
    pub probe_residual: Option<f64>,
}

enum Inner {
    Ldlt { symbolic: SymbolicCholesky<usize>, values: Vec<f64> },
    Lu { symbolic: SymbolicLu<usize>, numeric: NumericLu<usize, f64> },
}

/// A sparse direct solver whose symbolic analysis is computed once and whose numeric
/// factorization can be redone for new values on the same pattern
/// ([`DirectSolver::refactor`]).
///
/// It implements [`crate::krylov::Preconditioner`], so an exact (or a lagged, older)
/// factorization can precondition FGMRES.
pub struct DirectSolver {
    kind: FactorKind,
    opts: DirectOptions,
    n: usize,
    fingerprint: u64,
    inner: Inner,
    factored: bool,
    stats: FactorStats,
    /// workspace of single right-hand-side solves; `try_lock` so concurrent solves
    /// fall back to a temporary buffer instead of blocking
    scratch: Mutex<MemBuffer>,
}

impl std::fmt::Debug for DirectSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DirectSolver")
            .field("kind", &self.kind)
            .field("n", &self.n)
            .field("factored", &self.factored)
            .field("stats", &self.stats)
            .finish()
    }
}

fn guard<T>(what: &'static str, f: impl FnOnce() -> Result<T>) -> Result<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(_) => Err(LinalgError::Internal { what }),
    }
}

/// Largest share of the available memory a factor may take ([`DirectSolver::check_memory`]).
pub const MEMORY_SHARE: f64 = 0.75;

/// Memory the system can still give (bytes): `MemAvailable` of `/proc/meminfo`; `None` where
/// that is not known (not Linux).
pub fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// The inverse (original unknown → new position) of `order` when it permutes `0..n`.
fn inverse_permutation(order: &[usize], n: usize) -> Option<Vec<usize>> {
    if order.len() != n {
        return None;
    }
    let mut inv = vec![usize::MAX; n];
    for (new, &old) in order.iter().enumerate() {
        if old >= n || inv[old] != usize::MAX {
            return None;
        }
        inv[old] = new;
    }
    Some(inv)
}

fn alloc(req: StackReq) -> Result<MemBuffer> {
    MemBuffer::try_new(req).map_err(|_| LinalgError::OutOfMemory)
}

fn square(a: &CsMat<f64>) -> Result<usize> {
    if a.rows() != a.cols() {
        return Err(LinalgError::NotSquare { nrows: a.rows(), ncols: a.cols() });
    }
    if !a.is_csr() {
        return Err(LinalgError::NotCsr);
    }
    Ok(a.rows())
}

impl DirectSolver {
    /// Symbolic analysis (ordering, elimination tree, factor structure), the memory check
    /// ([`DirectSolver::check_memory`]) and the first numeric factorization.
    pub fn new(a: &CsMat<f64>, kind: FactorKind, opts: DirectOptions) -> Result<Self> {
        let mut s = Self::analyze(a, kind, opts)?;
        s.check_memory()?;
        s.refactor(a)?;
        Ok(s)
    }

    /// LDLᵀ with default options.
    pub fn ldlt(a: &CsMat<f64>) -> Result<Self> {
        Self::new(a, FactorKind::Ldlt, DirectOptions::default())
    }

    /// LU with default options.
    pub fn lu(a: &CsMat<f64>) -> Result<Self> {
        Self::new(a, FactorKind::Lu, DirectOptions::default())
    }

    /// Symbolic analysis only: the pattern of `a` is used, its values are not. Call
    /// [`DirectSolver::refactor`] before solving.
    pub fn analyze(a: &CsMat<f64>, kind: FactorKind, opts: DirectOptions) -> Result<Self> {
        let n = square(a)?;
        let view = as_faer_csc_transpose(a)?;
        let fingerprint = pattern_fingerprint(a)?;
        let inverse =
            match &opts.ordering {
                Some(order) => Some(inverse_permutation(order, n).ok_or(LinalgError::InvalidOption(
                    "ordering: not a permutation of the matrix's unknowns",
                ))?),
                None => None,
            };
        let par = opts.par();
        let threshold = opts.threshold();
        let (inner, solve_req) = guard("faer symbolic analysis", || match kind {
            FactorKind::Ldlt => {
                let params = CholeskySymbolicParams {
                    supernodal_flop_ratio_threshold: threshold,
                    ..Default::default()
                };
                let ordering = match (&opts.ordering, &inverse) {
                    (Some(fwd), Some(inv)) => SymmetricOrdering::Custom(PermRef::new_checked(fwd, inv, n)),
                    _ => SymmetricOrdering::Amd,
                };
                let symbolic = factorize_symbolic_cholesky(view.symbolic(), Side::Lower, ordering, params)?;
                // the factor's values are allocated by the first numeric factorization, so that
                // its size can be judged (FactorStats::factor_bytes) before it is paid for
                let values = Vec::new();
                let req = symbolic.solve_in_place_scratch::<f64>(1, par);
                Ok((Inner::Ldlt { symbolic, values }, req))
            }
            FactorKind::Lu => {
                let params = faer::sparse::linalg::lu::LuSymbolicParams {
                    supernodal_flop_ratio_threshold: threshold,
                    ..Default::default()
                };
                let symbolic = factorize_symbolic_lu(view.symbolic(), params)?;
                let req = symbolic.solve_transpose_in_place_scratch::<f64>(1, par);
                Ok((Inner::Lu { symbolic, numeric: NumericLu::new() }, req))
            }
        })?;
        let mut stats = FactorStats {
            n,
            matrix_nnz: a.nnz(),
            solve_scratch_bytes: solve_req.size_bytes(),
            ..Default::default()
        };
        if let Inner::Ldlt { symbolic, .. } = &inner {
            stats.factor_nnz = Some(symbolic.len_val());
            stats.factor_bytes = Some(ldlt_bytes(symbolic));
            stats.supernodal = Some(matches!(symbolic.raw(), SymbolicCholeskyRaw::Supernodal(_)));
        }
        Ok(Self {
            kind,
            opts,
            n,
            fingerprint,
            inner,
            factored: false,
            stats,
            scratch: Mutex::new(alloc(solve_req)?),
        })
    }

    /// After [`DirectSolver::analyze`]: [`LinalgError::FactorTooLarge`] when the LDLᵀ factor
    /// would take more than [`MEMORY_SHARE`] of the memory available now (LU, whose size
    /// faer does not report, and systems that do not say, pass).
    pub fn check_memory(&self) -> Result<()> {
        self.check_memory_within(available_memory())
    }

    /// [`DirectSolver::check_memory`] against `available` bytes (`None`: unknown, passes).
    pub fn check_memory_within(&self, available: Option<u64>) -> Result<()> {
        let needed = self.stats.factor_bytes.map(|b| b as u64);
        match (needed, available) {
            (Some(needed), Some(available)) if needed as f64 > MEMORY_SHARE * available as f64 => {
                Err(LinalgError::FactorTooLarge { needed, available })
            }
            _ => Ok(()),
        }
    }

    /// Numeric factorization of `a`, which must have the pattern given to
    /// [`DirectSolver::analyze`] / [`DirectSolver::new`]; the symbolic part is reused.
    /// On error the solver is left unfactored (solves return an error).
    pub fn refactor(&mut self, a: &CsMat<f64>) -> Result<()> {
        self.factored = false;
        if square(a)? != self.n || pattern_fingerprint(a)? != self.fingerprint {
            return Err(LinalgError::PatternMismatch);
        }
        if a.data().iter().any(|v| !v.is_finite()) {
            return Err(LinalgError::NonFinite { what: "matrix values" });
        }
        if self.kind == FactorKind::Ldlt && self.opts.check_symmetry {
            check_symmetric(a, self.opts.symmetry_tol)?;
        }
        let view = as_faer_csc_transpose(a)?;
        let par = self.opts.par();
        let pivot_rel_tol = self.opts.pivot_rel_tol;
        let stats = &mut self.stats;
        match &mut self.inner {
            Inner::Ldlt { symbolic, values } => {
                let symbolic = &*symbolic;
                if values.len() != symbolic.len_val() {
                    values.try_reserve_exact(symbolic.len_val()).map_err(|_| LinalgError::OutOfMemory)?;
                    values.resize(symbolic.len_val(), 0.0);
                }
                guard("faer LDLT factorization", || {
                    let req = symbolic.factorize_numeric_ldlt_scratch::<f64>(par, Default::default());
                    let mut mem = alloc(req)?;
                    symbolic
                        .factorize_numeric_ldlt(
                            values,
                            view,
                            Side::Lower,
                            LdltRegularization::default(),
                            par,
                            MemStack::new(&mut mem),
                            Default::default(),
                        )
                        .map_err(|e| {
                            let faer::linalg::cholesky::ldlt::factor::LdltError::ZeroPivot { index } = e;
                            // faer's simplicial kernel reports 1-based steps, the
                            // supernodal (dense) one 0-based
                            let step = match symbolic.raw() {
                                SymbolicCholeskyRaw::Simplicial(_) => index.saturating_sub(1),
                                SymbolicCholeskyRaw::Supernodal(_) => index,
                            };
                            LinalgError::ZeroPivot {
                                index: original_index(symbolic, step),
                                pivot: 0.0,
                                threshold: 0.0,
                            }
                        })?;
                    Ok(())
                })?;
                let piv = ldlt_pivots(symbolic, values);
                stats.positive_pivots = Some(piv.positive);
                stats.negative_pivots = Some(piv.negative);
                stats.min_abs_pivot = Some(piv.min_abs);
                stats.max_abs_pivot = Some(piv.max_abs);
                if !piv.max_abs.is_finite() || piv.non_finite {
                    return Err(LinalgError::SingularFactor);
                }
                let threshold = pivot_rel_tol * piv.max_abs;
                if piv.min_abs <= threshold {
                    return Err(LinalgError::ZeroPivot {
                        index: original_index(symbolic, piv.argmin),
                        pivot: piv.min_abs,
                        threshold,
                    });
                }
            }
            Inner::Lu { symbolic, numeric } => {
                let symbolic = &*symbolic;
                guard("faer LU factorization", || {
                    let req = symbolic.factorize_numeric_lu_scratch::<f64>(par, Default::default());
                    let mut mem = alloc(req)?;
                    symbolic
                        .factorize_numeric_lu(numeric, view, par, MemStack::new(&mut mem), Default::default())
                        .map_err(|e| match e {
                            LuError::SymbolicSingular { index } => {
                                LinalgError::StructurallySingular { index }
                            }
                            LuError::Generic(g) => g.into(),
                        })?;
                    Ok(())
                })?;
            }
        }
        self.factored = true;
        if let Err(e) = self.probe(a) {
            self.factored = false;
            return Err(e);
        }
        Ok(())
    }

    /// Frees the numeric factor, keeping the symbolic analysis: the solver is unfactored (solves
    /// return an error) until the next [`DirectSolver::refactor`], which allocates it again. For
    /// an operator set aside for a while (the plain fluid operator while a tied one is solved).
    pub fn release(&mut self) {
        self.factored = false;
        match &mut self.inner {
            Inner::Ldlt { values, .. } => *values = Vec::new(),
            Inner::Lu { numeric, .. } => *numeric = NumericLu::new(),
        }
    }

    /// Which factorization this is.
    pub fn kind(&self) -> FactorKind {
        self.kind
    }

    /// Dimension.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Whether a numeric factorization is available.
    pub fn is_factored(&self) -> bool {
        self.factored
    }

    /// Size and pivot information of the current factorization.
    pub fn stats(&self) -> &FactorStats {
        &self.stats
    }
}
