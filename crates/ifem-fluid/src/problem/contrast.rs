//! A viscosity contrast on a prepared Stokes operator: the inside of a red cell (cytoplasm,
//! µ_in) and the plasma outside (µ) differ, and the region moves with the cell, so it cannot be
//! part of the operator prepared once per run (DESIGN §4).
//!
//! The contrast adds, per element `e`, the viscosity `κ_e = (µ_in − µ) φ_e` (`φ_e` the part of
//! the element inside the region) in the symmetric-gradient form:
//!
//! ```text
//! A_κ = A + B,   B = Σ_e ∫_e 2 κ_e D(w):D(u)
//! ```
//!
//! With the plasma's term in the Laplacian form µ ∇w:∇u, the stress is the physical one up to
//! µ ∇uᵀ, whose divergence ∇(∇·u) vanishes and whose normal part ∂_i(u·n) is continuous across
//! the region's surface (tangential derivatives of a continuous u, and ∂_n u_n = −∇_s·u_s by
//! continuity): the interface conditions (continuous velocity and traction) are the physical
//! ones. The direct path refactors `A_κ` numerically on the kept pattern (the symbolic
//! analysis and the memory stay those of the run); the iterative path iterates on `A_κ` with
//! the preconditioner of `A`. With the plasma's term in the symmetric form too
//! ([`crate::FluidParams::symmetric_stress`]) the spectrum of `A⁻¹A_κ` lies between the extreme
//! ratios (µ + κ_e)/µ and 1. On the Laplacian form 2κ D:D can outweigh µ∇w:∇u off the
//! divergence-free fields, so the velocity block can turn indefinite below κ = −µ/2, which is
//! refused there. PSPG's τ keeps the plasma's µ inside the cells (at λ = 0.2 the inside is
//! stabilized as a fluid five times more viscous; the velocity is what the coupling reads).
//!
//! A moving region need not be set anew at every small move:
//! [`StokesFlow::set_viscosity_contrast_within`] keeps the contrast in use while the new one
//! differs from it by at most a given share of its weight, `Σ_e |κ_e − κ_e⁰| ≤ δ Σ_e |κ_e⁰|`
//! (a disc moving by d changes it by ~2·A·d/V ≈ 2.9 d/µm: δ = 0.05 is a lag of ~0.02 µm of its
//! surface on average). Iterating instead on the new `A_κ` with the kept factor of the last as
//! preconditioner was measured and does not pay: a step after a refactorization (a 1 % change)
//! it took 7–8 FGMRES iterations to 1e-10, and with that lagged operator in Newton's products
//! only, Newton took 2–3 iterations instead of 1; 8–11 s a step against 5–8 s refactoring
//! (the modes case's cell, 3000 particles, λ = 0.2, 24 × 50 × 12 elements, 2026-12-24).
//!
//! (Iterating on `A_κ` with the kept factor of `A` as preconditioner, instead of
//! refactoring, took 15 back-substitutions a solve at λ = 0.2 and 5, and 277 at λ = 0.2 on the
//! Laplacian form; in the implicit elastic step, ~25 solves a step, that was 40 s a step against
//! 1 s at λ = 1 on 32 × 28 × 16 elements, where a refactorization costs about 5 s.)

use super::StokesFlow;
use crate::FluidError;
use crate::assembly::{Matrices, Residual};
use crate::solver::Context;

/// The operator `A_κ` and its residual at zero free unknowns, beside the prepared `A`.
#[derive(Debug)]
pub(super) struct Contrast {
    pub(super) matrices: Matrices,
    pub(super) r0: Residual,
    /// The contrast `κ` in use, sorted by element.
    kappa: Vec<(usize, f64)>,
}

/// `Σ|a − b|` over the union of two element-sorted contrasts.
fn distance(a: &[(usize, f64)], b: &[(usize, f64)]) -> f64 {
    let (mut i, mut j, mut d) = (0, 0, 0.0);
    loop {
        match (a.get(i), b.get(j)) {
            (Some(x), Some(y)) if x.0 == y.0 => {
                d += (x.1 - y.1).abs();
                (i, j) = (i + 1, j + 1);
            }
            (Some(x), Some(y)) if x.0 < y.0 => {
                d += x.1.abs();
                i += 1;
            }
            (Some(x), None) => {
                d += x.1.abs();
                i += 1;
            }
            (_, Some(y)) => {
                d += y.1.abs();
                j += 1;
            }
            (None, None) => return d,
        }
    }
}

impl StokesFlow {
    /// Sets the element-wise viscosity contrast `κ_e` (Pa·s, `µ + κ_e > 0`; module docs) on
    /// top of the present operator (the plain one, or with the added terms set): solves after
    /// this call, the response of [`Self::plain_response`] included, are solves of `A + B`
    /// (direct path: one numeric refactorization here). An empty list removes the contrast (direct path: the plain
    /// operator refactored). A later `set_added_terms*` call removes it too (it replaces the
    /// operator it was built on).
    pub fn set_viscosity_contrast(&mut self, kappa: &[(usize, f64)]) -> Result<(), FluidError> {
        self.set_viscosity_contrast_within(kappa, 0.0).map(|_| ())
    }

    /// [`Self::set_viscosity_contrast`], unless the contrast in use is within `delta` of
    /// `kappa` (`Σ|κ − κ_used| ≤ delta · Σ|κ_used|`, module docs; 0: set unless it is the one in
    /// use), which is then kept. Returns whether it set `kappa`.
    pub fn set_viscosity_contrast_within(
        &mut self,
        kappa: &[(usize, f64)],
        delta: f64,
    ) -> Result<bool, FluidError> {
        if !(delta.is_finite() && delta >= 0.0) {
            return Err(FluidError::InvalidParameter {
                field: "viscosity contrast lag".into(),
                reason: format!("need a finite share ≥ 0 of the contrast's weight, got {delta}"),
            });
        }
        if self.tied_body_velocities().is_some() {
            return Err(FluidError::InvalidParameter {
                field: "viscosity contrast".into(),
                reason: "a rigid tie is set: its augmented system would not see the contrast".into(),
            });
        }
        let (n_el, mu) = (self.disc.mesh.n_elements(), self.physics.viscosity);
        // on the Laplacian form µ∇w:∇u, 2κ D:D can outweigh it where κ ≤ −µ/2 (2|D|² reaches
        // 2|∇u|² off the divergence-free fields): the velocity block may turn indefinite
        let floor = if self.physics.symmetric_stress { -mu } else { -0.5 * mu };
        if let Some(&(e, k)) = kappa.iter().find(|(e, k)| *e >= n_el || !(k.is_finite() && *k > floor)) {
            return Err(FluidError::InvalidParameter {
                field: "viscosity contrast".into(),
                reason: format!(
                    "element {e} (of {n_el}) with κ = {k} Pa·s: need a valid element and a finite κ \
                     above {floor:e} (−µ: a positive viscosity inside{})",
                    if self.physics.symmetric_stress {
                        ""
                    } else {
                        "; −µ/2 on the Laplacian form: set FluidParams::symmetric_stress for less"
                    }
                ),
            });
        }
        if kappa.is_empty() {
            let had = self.contrast.take().is_some();
            if had && self.solver.is_direct() {
                self.refresh()?;
            }
            return Ok(had);
        }
        let mut sorted = kappa.to_vec();
        sorted.sort_unstable_by_key(|k| k.0);
        if let Some(c) = &self.contrast {
            let weight: f64 = c.kappa.iter().map(|k| k.1.abs()).sum();
            if distance(&sorted, &c.kappa) <= delta * weight {
                return Ok(false);
            }
        }
        let mut c = match self.contrast.take() {
            Some(mut c) => {
                c.matrices.k_ff.data_mut().copy_from_slice(self.matrices.k_ff.data());
                c.matrices.k_x.data_mut().copy_from_slice(self.matrices.k_x.data());
                c.r0.clone_from(&self.r0);
                c
            }
            None => Contrast { matrices: self.matrices.clone(), r0: self.r0.clone(), kappa: Vec::new() },
        };
        crate::assembly::add_symmetric_viscosity(
            &self.disc.mesh,
            &self.disc.dofs,
            &self.disc.pattern,
            kappa,
            &mut c.matrices,
            &mut c.r0,
        );
        c.kappa = sorted;
        self.contrast = Some(c);
        if self.solver.is_direct() {
            self.refresh()?;
        }
        Ok(true)
    }

    /// Refactors the direct path's operator: the contrasted one if set, else the plain one.
    fn refresh(&mut self) -> Result<(), FluidError> {
        let ctx = Context { mesh: &self.disc.mesh, dofs: &self.disc.dofs, viscosity: self.physics.viscosity };
        let k = self.contrast.as_ref().map_or(&self.matrices.k_ff, |c| &c.matrices.k_ff);
        self.solver.update(k, ctx)
    }

    /// Elements carrying a viscosity contrast (0: none set).
    pub fn contrast_elements(&self) -> usize {
        self.contrast.as_ref().map_or(0, |c| c.kappa.len())
    }
}
