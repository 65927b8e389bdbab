//! The cytoplasm's own viscosity (λ = µ_in/µ ≠ 1) in the implicit elastic step: at the step's
//! start xⁿ, where the transfer is frozen too, each element gets `κ_e = (λ − 1) µ φ_e`, `φ_e` its
//! part inside the cells' outer surfaces ([`crate::cells::interior`]), on top of the plasma
//! operator kept for the run ([`ifem_fluid::StokesFlow::set_viscosity_contrast`]). The step's
//! mobility `M = W A_κ⁻¹ Wᵀ` and its cell-free flow `A_κ⁻¹ f_walls` then see it; `A_κ` is
//! symmetric like `A`, so `M` stays symmetric and non-negative and backward Euler keeps its
//! unconditional stability. The price, with the direct solver: one numeric refactorization a
//! step, or a sub-step where a step is split (counted in `factorizations`), unless the region
//! has moved by less than [`super::StepOptions::contrast_lag`] of its weight since the
//! contrast in use was set, which is then kept with its cell-free flow. The elastic
//! preconditioner, when on, keeps the contrast of the step it was built at (only its quality
//! depends on it).

use std::time::Instant;

use super::{Coupled, master_velocity};
use crate::CoreError;
use crate::cells::interior::element_fractions;

impl Coupled<'_> {
    /// Sets the contrast of the cells at their present positions, unless the one in use is
    /// within the lag, and keeps the cell-free flow on the masters with it in `free_velocity`
    /// (one solve per contrast set); nothing at λ = 1, whose flow is the run's.
    pub(super) fn contrast_free_flow(&mut self) -> Result<(), CoreError> {
        let lambda = self.im.cells.viscosity_ratio;
        if lambda == 1.0 {
            return Ok(());
        }
        let t0 = Instant::now();
        let (model, geometry) = (&self.im.cells.model, self.geometry);
        let mu = self.flow.physics.viscosity;
        let triangles = &model.membrane.surface.triangles;
        let mut kappa: Vec<(usize, f64)> = Vec::new();
        for x in &self.im.cells.positions {
            let s = model.surface_positions(x);
            let c = model.center(x);
            let image = |p: nalgebra::Point3<f64>| c + geometry.minimum_image(p - c);
            kappa.extend(element_fractions(&self.flow.disc.mesh, &s, triangles, image));
        }
        // cells closer than an element share it: its part is the sum, at most the whole
        kappa.sort_unstable_by_key(|(e, _)| *e);
        kappa.dedup_by(|b, a| {
            let same = a.0 == b.0;
            if same {
                a.1 = (a.1 + b.1).min(1.0);
            }
            same
        });
        for k in &mut kappa {
            k.1 *= (lambda - 1.0) * mu;
        }
        self.breakdown.solid += t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let set = self.flow.set_viscosity_contrast_within(&kappa, self.options.contrast_lag)?;
        if set && self.flow.linear_solver().is_direct() {
            self.counters.factorizations += 1;
        }
        if set || self.im.free_velocity.is_none() {
            let free = self.flow.solve(None)?;
            self.counters.fluid_solves += 1;
            self.im.free_velocity = Some(master_velocity(self.flow, &free));
        }
        self.breakdown.fluid += t1.elapsed().as_secs_f64();
        Ok(())
    }
}
