//! Restarted flexible GMRES with right preconditioning.
//!
//! GMRES minimises ‖b − A x‖₂ over x₀ + K_m(A, r₀) with an Arnoldi basis and Givens
//! rotations (Saad & Schultz, SIAM J. Sci. Stat. Comput. 7, 1986). The flexible variant
//! (Saad, SIAM J. Sci. Comput. 14, 1993) stores the preconditioned vectors
//! z_j = M_j⁻¹ v_j and updates x with them, so the preconditioner may change from one
//! iteration to the next (an inner iterative solve, a lagged factorization). With right
//! preconditioning the residual GMRES minimises is the true residual of A x = b, so
//! the stopping test is on ‖b − A x‖ itself; at every restart (and at the end) the
//! true residual is recomputed and that is what decides convergence.
//!
//! Orthogonalisation is classical Gram–Schmidt with one selective reorthogonalisation
//! pass when the new vector lost more than a factor 1/√2 of its norm (the criterion of
//! Daniel, Gragg, Kaufman & Stewart, Math. Comp. 30, 1976; one extra pass suffices:
//! "twice is enough", Giraud, Langou & Rozložník, Comput. Math. Appl. 50, 2005).

use crate::csr::{indptr_slice, spmv_raw};
use crate::error::{LinalgError, Result};
use rayon::prelude::*;
use sprs::CsMat;

/// A square linear operator y = A x.
pub trait LinearOperator {
    /// Dimension n (the operator is n x n).
    fn nrows(&self) -> usize;
    /// y = A x, with `x.len() == y.len() == self.nrows()`.
    fn apply(&self, x: &[f64], y: &mut [f64]);
}

/// A preconditioner z ≈ A⁻¹ r (applied on the right in FGMRES). An implementation that
/// fails (including on wrong lengths) should write non-finite values into `z` rather
/// than panic; FGMRES then stops with [`LinalgError::NonFinite`].
pub trait Preconditioner {
    /// z = M⁻¹ r.
    fn apply(&self, r: &[f64], z: &mut [f64]);
}

impl LinearOperator for CsMat<f64> {
    fn nrows(&self) -> usize {
        self.rows()
    }
    /// Parallel mat-vec for CSR (the global matrix type); a CSC matrix is applied
    /// serially by columns. Wrong lengths (e.g. a non-square matrix) give NaN in `y`,
    /// which FGMRES reports as [`LinalgError::NonFinite`].
    fn apply(&self, x: &[f64], y: &mut [f64]) {
        if x.len() != self.cols() || y.len() != self.rows() {
            y.fill(f64::NAN);
            return;
        }
        match indptr_slice(self) {
            Ok(indptr) => spmv_raw(indptr, self.indices(), self.data(), x, y),
            Err(_) => {
                y.fill(0.0);
                for (j, col) in self.outer_iterator().enumerate() {
                    for (i, &v) in col.iter() {
                        y[i] += v * x[j];
                    }
                }
            }
        }
    }
}

impl<T: LinearOperator + ?Sized> LinearOperator for &T {
    fn nrows(&self) -> usize {
        (**self).nrows()
    }
    fn apply(&self, x: &[f64], y: &mut [f64]) {
        (**self).apply(x, y)
    }
}

/// A linear operator given by a closure `f(x, y)` computing y = A x (matrix-free).
pub struct FnOperator<F> {
    n: usize,
    f: F,
}

impl<F: Fn(&[f64], &mut [f64])> FnOperator<F> {
    /// Wraps `f` as an `n x n` operator.
    pub fn new(n: usize, f: F) -> Self {
        Self { n, f }
    }
}

impl<F: Fn(&[f64], &mut [f64])> LinearOperator for FnOperator<F> {
    fn nrows(&self) -> usize {
        self.n
    }
    fn apply(&self, x: &[f64], y: &mut [f64]) {
        (self.f)(x, y)
    }
}

/// Closures `|r, z| ...` are preconditioners.
impl<F: Fn(&[f64], &mut [f64])> Preconditioner for F {
    fn apply(&self, r: &[f64], z: &mut [f64]) {
        self(r, z)
    }
}

/// No preconditioning: z = r.
#[derive(Debug, Clone, Copy, Default)]
pub struct Identity;

impl Preconditioner for Identity {
    fn apply(&self, r: &[f64], z: &mut [f64]) {
        if r.len() == z.len() {
            z.copy_from_slice(r);
        } else {
            z.fill(f64::NAN);
        }
    }
}

/// A direct factorization as a preconditioner (exact when it factors A itself; a
/// lagged factorization of an older matrix is a good preconditioner of the new one).
impl Preconditioner for crate::direct::DirectSolver {
    fn apply(&self, r: &[f64], z: &mut [f64]) {
        if r.len() != z.len() {
            z.fill(f64::NAN);
            return;
        }
        z.copy_from_slice(r);
        if self.solve_in_place(z).is_err() {
            z.fill(f64::NAN);
        }
    }
}

/// Options of [`fgmres`].
#[derive(Debug, Clone)]
pub struct GmresOptions {
    /// Krylov dimension m before a restart (GMRES(m)).
    pub restart: usize,
    /// Maximum total number of iterations (preconditioned mat-vecs), over all cycles.
    pub max_iter: usize,
    /// Converged when ‖b − A x‖ <= max(rel_tol · ‖b‖, abs_tol).
    pub rel_tol: f64,
    /// Absolute residual tolerance (see `rel_tol`).
    pub abs_tol: f64,
}

impl Default for GmresOptions {
    fn default() -> Self {
        Self { restart: 50, max_iter: 2000, rel_tol: 1e-10, abs_tol: 0.0 }
    }
}

/// Outcome of a converged [`fgmres`] solve.
#[derive(Debug, Clone, PartialEq)]
pub struct GmresReport {
    /// iterations (preconditioned mat-vecs) over all cycles
    pub iterations: usize,
    /// number of restarts done
    pub restarts: usize,
    /// ‖b‖
    pub rhs_norm: f64,
    /// true residual ‖b − A x‖ at the initial guess
    pub initial_residual: f64,
    /// true residual ‖b − A x‖ at the returned x
    pub final_residual: f64,
    /// final_residual / ‖b‖ (final_residual itself when b = 0)
    pub relative_residual: f64,
    /// relative residual after each iteration: index 0 is the initial guess, then the
    /// Givens estimate of every iteration, replaced by the true residual at the end of
    /// each cycle
    pub residual_history: Vec<f64>,
}

const PAR_MIN: usize = 1 << 15;
const CHUNK: usize = 1 << 13;

/// Deterministic dot product: chunk sums collected in order, then summed serially, so
/// the value does not depend on rayon's work stealing.
fn dot(a: &[f64], b: &[f64]) -> f64 {
    if a.len() < PAR_MIN {
        return a.iter().zip(b).map(|(x, y)| x * y).sum();
    }
    let parts: Vec<f64> = a
        .par_chunks(CHUNK)
        .zip(b.par_chunks(CHUNK))
        .map(|(x, y)| x.iter().zip(y).map(|(p, q)| p * q).sum())
        .collect();
    parts.iter().sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// y += alpha x
fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    if y.len() < PAR_MIN {
        y.iter_mut().zip(x).for_each(|(y, x)| *y += alpha * x);
    } else {
        y.par_chunks_mut(CHUNK)
            .zip(x.par_chunks(CHUNK))
            .for_each(|(y, x)| y.iter_mut().zip(x).for_each(|(y, x)| *y += alpha * x));
    }
}

/// One classical Gram–Schmidt pass against the `h.len()` basis vectors stored back to back in
/// `v`: `h = Vᵀw`, then `w −= V h`. Two sweeps over the basis in chunks of `w` that stay in
/// cache, where modified Gram–Schmidt streams `w` twice per basis vector (at 88,200 nodes it
/// took 56 of the 129 ms of an iteration, `benches/RESULTS.md`). The dots are summed chunk by
/// chunk in order, so the result does not depend on rayon's scheduling.
fn project_out(v: &[f64], w: &mut [f64], h: &mut [f64]) {
    let (n, k) = (w.len(), h.len());
    let partial = |(c, wc): (usize, &[f64])| -> Vec<f64> {
        let start = c * CHUNK;
        (0..k).map(|i| wc.iter().zip(&v[i * n + start..]).map(|(a, b)| a * b).sum()).collect()
    };
    let parts: Vec<Vec<f64>> = if n < PAR_MIN {
        w.chunks(CHUNK).enumerate().map(partial).collect()
    } else {
        w.par_chunks(CHUNK).enumerate().map(partial).collect()
    };
    h.fill(0.0);
    for p in &parts {
        h.iter_mut().zip(p).for_each(|(h, p)| *h += p);
    }
    let update = |(c, wc): (usize, &mut [f64])| {
        let start = c * CHUNK;
        for (i, hi) in h.iter().enumerate() {
            wc.iter_mut().zip(&v[i * n + start..]).for_each(|(a, b)| *a -= hi * b);
        }
    };
    if n < PAR_MIN {
        w.chunks_mut(CHUNK).enumerate().for_each(update);
    } else {
        w.par_chunks_mut(CHUNK).enumerate().for_each(update);
    }
}

fn scale_into(alpha: f64, x: &[f64], y: &mut [f64]) {
    y.iter_mut().zip(x).for_each(|(y, x)| *y = alpha * x);
}

/// r = b − A x; returns ‖r‖.
fn residual<A: LinearOperator + ?Sized>(a: &A, b: &[f64], x: &[f64], r: &mut [f64]) -> f64 {
    a.apply(x, r);
    r.iter_mut().zip(b).for_each(|(r, b)| *r = b - *r);
    norm(r)
}

/// Reusable FGMRES workspace (Arnoldi basis, preconditioned basis, Hessenberg matrix):
/// repeated solves of the same size (time steps, Newton steps) do not allocate.
#[derive(Debug, Clone, Default)]
pub struct Fgmres {
    n: usize,
    m: usize,
    v: Vec<f64>, // (m+1) x n
    z: Vec<f64>, // m x n
    h: Vec<f64>, // (m+1) x m, column-major: h[j*(m+1) + i]
    cs: Vec<f64>,
    sn: Vec<f64>,
    g: Vec<f64>,
    w: Vec<f64>,
}

impl Fgmres {
    /// An empty workspace; it grows on first use.
    pub fn new() -> Self {
        Self::default()
    }

    fn ensure(&mut self, n: usize, m: usize) -> Result<()> {
        if self.n == n && self.m == m {
            return Ok(());
        }
        let grow = |v: &mut Vec<f64>, len: usize| -> Result<()> {
            v.clear();
            v.try_reserve_exact(len).map_err(|_| LinalgError::OutOfMemory)?;
            v.resize(len, 0.0);
            Ok(())
        };
        grow(&mut self.v, (m + 1) * n)?;
        grow(&mut self.z, m * n)?;
        grow(&mut self.h, (m + 1) * m)?;
        grow(&mut self.cs, m)?;
        grow(&mut self.sn, m)?;
        grow(&mut self.g, m + 1)?;
        grow(&mut self.w, n)?;
        self.n = n;
        self.m = m;
        Ok(())
    }

    /// Bytes held by the workspace.
    pub fn memory_bytes(&self) -> usize {
        8 * (self.v.len() + self.z.len() + self.h.len() + 3 * self.g.len() + self.w.len())
    }

    /// Solves A x = b by restarted FGMRES(m) with right preconditioner `p`, starting
    /// from the given `x` (warm start; pass zeros for a cold start). On
    /// [`LinalgError::NotConverged`] `x` holds the last iterate.
    pub fn solve<A, P>(
        &mut self,
        a: &A,
        p: &P,
        b: &[f64],
        x: &mut [f64],
        opts: &GmresOptions,
    ) -> Result<GmresReport>
    where
        A: LinearOperator + ?Sized,
        P: Preconditioner + ?Sized,
    {
        let n = a.nrows();
        for (what, len) in [("right-hand side b", b.len()), ("solution x", x.len())] {
            if len != n {
                return Err(LinalgError::DimensionMismatch { what, expected: n, got: len });
            }
        }
        if opts.restart == 0 {
            return Err(LinalgError::InvalidOption("restart must be at least 1"));
        }
        if !(opts.rel_tol >= 0.0 && opts.abs_tol >= 0.0) {
            return Err(LinalgError::InvalidOption("tolerances must be non-negative numbers"));
        }
        if b.iter().any(|v| !v.is_finite()) {
            return Err(LinalgError::NonFinite { what: "right-hand side b" });
        }
        if x.iter().any(|v| !v.is_finite()) {
            return Err(LinalgError::NonFinite { what: "initial guess x" });
        }
        let m = opts.restart.min(n.max(1));
        self.ensure(n, m)?;
        let bnorm = norm(b);
        let target = (opts.rel_tol * bnorm).max(opts.abs_tol);
        let rel = |r: f64| if bnorm > 0.0 { r / bnorm } else { r };
        let mut beta = {
            let (v0, _) = self.v.split_at_mut(n);
            residual(a, b, x, v0)
        };
        if !beta.is_finite() {
            return Err(LinalgError::NonFinite { what: "operator output" });
        }
        let initial_residual = beta;
        let mut history = vec![rel(beta)];
        let mut iterations = 0usize;
        let mut restarts = 0usize;
        let mp1 = m + 1;
        loop {
            if beta <= target || n == 0 {
                return Ok(GmresReport {
                    iterations,
                    restarts,
                    rhs_norm: bnorm,
                    initial_residual,
                    final_residual: beta,
                    relative_residual: rel(beta),
                    residual_history: history,
                });
            }
            if iterations >= opts.max_iter {
                return Err(LinalgError::NotConverged {
                    iterations,
                    residual: beta,
                    relative_residual: rel(beta),
                    rel_tol: opts.rel_tol,
                    abs_tol: opts.abs_tol,
                    residual_history: history,
                });
            }
            // v_0 = r / beta (r is in v_0 already)
            let inv = 1.0 / beta;
            self.v[..n].iter_mut().for_each(|v| *v *= inv);
            self.g.fill(0.0);
            self.g[0] = beta;
            let mut k = 0; // columns of the Hessenberg matrix built in this cycle
            while k < m && iterations < opts.max_iter {
                let j = k;
                // z_j = M⁻¹ v_j ; w = A z_j
                {
                    let vj = &self.v[j * n..(j + 1) * n];
                    let zj = &mut self.z[j * n..(j + 1) * n];
                    p.apply(vj, zj);
                    if zj.iter().any(|v| !v.is_finite()) {
                        return Err(LinalgError::NonFinite { what: "preconditioner output" });
                    }
                    a.apply(zj, &mut self.w);
                }
                let hcol = &mut self.h[j * mp1..(j + 1) * mp1];
                hcol.fill(0.0);
                let w0 = norm(&self.w);
                if !w0.is_finite() {
                    return Err(LinalgError::NonFinite { what: "operator output" });
                }
                // classical Gram–Schmidt, with one reorthogonalisation pass if needed
                project_out(&self.v[..(j + 1) * n], &mut self.w, &mut hcol[..j + 1]);
                let mut wn = norm(&self.w);
                if wn < std::f64::consts::FRAC_1_SQRT_2 * w0 {
                    let mut c = vec![0.0; j + 1];
                    project_out(&self.v[..(j + 1) * n], &mut self.w, &mut c);
                    hcol.iter_mut().zip(&c).for_each(|(h, c)| *h += c);
                    wn = norm(&self.w);
                }
                hcol[j + 1] = wn;
                // previous rotations, then a new one annihilating h[j+1, j]
                for i in 0..j {
                    let (c, s) = (self.cs[i], self.sn[i]);
                    let (hi, hi1) = (hcol[i], hcol[i + 1]);
                    hcol[i] = c * hi + s * hi1;
                    hcol[i + 1] = -s * hi + c * hi1;
                }
                let (hjj, hj1) = (hcol[j], hcol[j + 1]);
                let r = hjj.hypot(hj1);
                let (c, s) = if r == 0.0 { (1.0, 0.0) } else { (hjj / r, hj1 / r) };
                self.cs[j] = c;
                self.sn[j] = s;
                hcol[j] = r;
                hcol[j + 1] = 0.0;
                self.g[j + 1] = -s * self.g[j];
                self.g[j] *= c;
                iterations += 1;
                k += 1;
                let est = self.g[j + 1].abs();
                history.push(rel(est));
                // happy breakdown (the Krylov space is invariant) or estimate converged
                let breakdown = wn <= f64::EPSILON * w0.max(f64::MIN_POSITIVE);
                if est <= target || breakdown {
                    break;
                }
                let inv = 1.0 / wn;
                let (_, rest) = self.v.split_at_mut((j + 1) * n);
                scale_into(inv, &self.w, &mut rest[..n]);
            }
            // y = R⁻¹ g (R: k x k upper triangular), x += Z y
            let mut y = self.g[..k].to_vec();
            for i in (0..k).rev() {
                let mut s = y[i];
                for (l, yl) in y.iter().enumerate().take(k).skip(i + 1) {
                    s -= self.h[l * mp1 + i] * yl;
                }
                let rii = self.h[i * mp1 + i];
                y[i] = s / rii;
            }
            if y.iter().any(|v| !v.is_finite()) {
                return Err(LinalgError::NonFinite {
                    what: "GMRES least-squares update (singular Hessenberg: breakdown)",
                });
            }
            for (l, &yl) in y.iter().enumerate() {
                axpy(yl, &self.z[l * n..(l + 1) * n], x);
            }
            beta = {
                let (v0, _) = self.v.split_at_mut(n);
                residual(a, b, x, v0)
            };
            if !beta.is_finite() {
                return Err(LinalgError::NonFinite { what: "operator output" });
            }
            if let Some(last) = history.last_mut() {
                *last = rel(beta);
            }
            if beta > target && iterations < opts.max_iter {
                restarts += 1;
            }
        }
    }
}

/// One-shot restarted FGMRES (allocates a fresh [`Fgmres`] workspace); see
/// [`Fgmres::solve`].
///
/// ```
/// use ifem_linalg::krylov::{fgmres, GmresOptions, Identity};
/// use ifem_linalg::model::laplacian_3d;
/// let a = laplacian_3d(6, 6, 6);
/// let b = vec![1.0; a.rows()];
/// let mut x = vec![0.0; a.rows()];
/// let rep = fgmres(&a, &Identity, &b, &mut x, &GmresOptions::default()).unwrap();
/// assert!(rep.relative_residual <= 1e-10);
/// ```
pub fn fgmres<A, P>(a: &A, p: &P, b: &[f64], x: &mut [f64], opts: &GmresOptions) -> Result<GmresReport>
where
    A: LinearOperator + ?Sized,
    P: Preconditioner + ?Sized,
{
    Fgmres::new().solve(a, p, b, x, opts)
}
