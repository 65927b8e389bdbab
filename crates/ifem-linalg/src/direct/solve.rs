//! Solves with a factored [`DirectSolver`]: one or many right-hand sides in place, iterative
//! refinement, and the probe solve that checks every numeric factorization.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::sparse::linalg::cholesky::LdltRef;
use faer::sparse::linalg::lu::LuRef;
use faer::{Conj, MatMut};
use sprs::CsMat;

use super::{DirectSolver, Inner, alloc, guard};
use crate::csr::spmv;
use crate::error::{LinalgError, Result};

impl DirectSolver {
    /// Solves `a x = b` in place (`x` holds `b` on entry) with up to `max_steps` steps of
    /// iterative refinement (`x += A⁻¹(b − A x)`, stopping once ‖b − A x‖/‖b‖ ≤ 1e-13); returns the
    /// final relative residual. Refinement recovers accuracy lost to a large coefficient contrast
    /// (e.g. a stiffened region in the fluid operator) at one mat-vec and one solve per step.
    pub fn solve_refined(&self, a: &CsMat<f64>, x: &mut [f64], max_steps: usize) -> Result<f64> {
        let b = x.to_vec();
        self.solve_in_place(x)?;
        let den = b.iter().map(|q| q * q).sum::<f64>().sqrt();
        let mut r = vec![0.0; self.n];
        let mut rel;
        let mut previous = f64::INFINITY;
        let mut step = 0;
        loop {
            spmv(a, x, &mut r)?;
            for (ri, bi) in r.iter_mut().zip(&b) {
                *ri = bi - *ri;
            }
            let num = r.iter().map(|q| q * q).sum::<f64>().sqrt();
            rel = if den > 0.0 { num / den } else { 0.0 };
            // stop at the target, at the step limit, or once a step gains less than a factor 2
            // (the round-off floor of the operator's contrast: more steps only cost solves)
            if !rel.is_finite() || rel <= 1e-13 || step == max_steps || rel > 0.5 * previous {
                break;
            }
            previous = rel;
            self.solve_in_place(&mut r)?;
            for (xi, di) in x.iter_mut().zip(&r) {
                *xi += di;
            }
            step += 1;
        }
        Ok(rel)
    }

    /// Solves with a fixed pseudo-random right-hand side and checks the residual.
    pub(super) fn probe(&mut self, a: &CsMat<f64>) -> Result<()> {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let b: Vec<f64> = (0..self.n)
            .map(|_| {
                state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
                0.5 + (state >> 11) as f64 / (1u64 << 53) as f64
            })
            .collect();
        let mut x = b.clone();
        let rel = self.solve_refined(a, &mut x, self.opts.probe_refinement_steps)?;
        self.stats.probe_residual = Some(rel);
        if !rel.is_finite() {
            return Err(LinalgError::SingularFactor);
        }
        let tol = self.opts.probe_residual_tol;
        if rel > tol {
            return Err(LinalgError::NumericallySingular { relative_residual: rel, tol });
        }
        Ok(())
    }

    /// Solves A x = b in place (`b` becomes x), with the internal reusable workspace.
    pub fn solve_in_place(&self, b: &mut [f64]) -> Result<()> {
        self.check_rhs(b.len(), 1)?;
        if let Ok(mut guard) = self.scratch.try_lock() {
            self.solve_with(b, 1, &mut guard)
        } else {
            let mut mem = alloc(self.solve_req(1))?;
            self.solve_with(b, 1, &mut mem)
        }
    }

    /// Solves A X = B in place for `nrhs` right-hand sides stored column-major in `b`
    /// (length n·nrhs).
    pub fn solve_many_in_place(&self, b: &mut [f64], nrhs: usize) -> Result<()> {
        self.check_rhs(b.len(), nrhs)?;
        let mut mem = alloc(self.solve_req(nrhs))?;
        self.solve_with(b, nrhs, &mut mem)
    }

    /// Workspace for [`DirectSolver::solve_many_with_scratch`] with `nrhs` columns.
    pub fn make_scratch(&self, nrhs: usize) -> Result<MemBuffer> {
        alloc(self.solve_req(nrhs))
    }

    /// Like [`DirectSolver::solve_many_in_place`] with a caller-held workspace from
    /// [`DirectSolver::make_scratch`] (at least `nrhs` columns), so repeated solves do
    /// not allocate.
    pub fn solve_many_with_scratch(&self, b: &mut [f64], nrhs: usize, scratch: &mut MemBuffer) -> Result<()> {
        self.check_rhs(b.len(), nrhs)?;
        self.solve_with(b, nrhs, scratch)
    }

    fn check_rhs(&self, len: usize, nrhs: usize) -> Result<()> {
        if !self.factored {
            return Err(LinalgError::SingularFactor);
        }
        if len != self.n * nrhs {
            return Err(LinalgError::DimensionMismatch {
                what: "right-hand side",
                expected: self.n * nrhs,
                got: len,
            });
        }
        Ok(())
    }

    fn solve_req(&self, nrhs: usize) -> StackReq {
        let par = self.opts.solve_par();
        match &self.inner {
            Inner::Ldlt { symbolic, .. } => symbolic.solve_in_place_scratch::<f64>(nrhs, par),
            Inner::Lu { symbolic, .. } => symbolic.solve_transpose_in_place_scratch::<f64>(nrhs, par),
        }
    }

    fn solve_with(&self, b: &mut [f64], nrhs: usize, mem: &mut MemBuffer) -> Result<()> {
        if b.iter().any(|v| !v.is_finite()) {
            return Err(LinalgError::NonFinite { what: "right-hand side" });
        }
        if self.n == 0 {
            return Ok(());
        }
        let par = self.opts.solve_par();
        guard("faer triangular solve", || {
            let rhs = MatMut::from_column_major_slice_mut(&mut *b, self.n, nrhs);
            let stack = MemStack::new(mem);
            match &self.inner {
                Inner::Ldlt { symbolic, values } => {
                    LdltRef::new(symbolic, values).solve_in_place_with_conj(Conj::No, rhs, par, stack)
                }
                // faer holds the factorization of Aᵀ (the CSC view of our CSR matrix)
                Inner::Lu { symbolic, numeric } => LuRef::new_unchecked(symbolic, numeric)
                    .solve_transpose_in_place_with_conj(Conj::No, rhs, par, stack),
            }
            Ok(())
        })?;
        if b.iter().any(|v| !v.is_finite()) {
            return Err(LinalgError::SingularFactor);
        }
        Ok(())
    }
}
