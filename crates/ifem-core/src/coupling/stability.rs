//! The stability measurement of the coupled step: `λ = λ_max(h B⁻¹ K_f)`, `K_f = Wᵀ K W`, by
//! power iteration with the current fluid operator (one Stokes solve per iteration); the
//! control of the factor α of the implicit term from it; and the sub-step of the explicit
//! integrator, `2/λ_max(A⁻¹ K_f)` measured the same way.

use std::time::Instant;

use super::{Coupled, Immersed, Simulation, master_velocity, pad};
use crate::transfer::Transfer;
use crate::{CoreError, Divergence};

/// Raising α by this factor times λ per attempt; at most this many attempts per measurement.
const ALPHA_ATTEMPTS: usize = 6;

impl Coupled<'_> {
    /// λ_max(h B⁻¹ K_f) at transfer `t` with the current fluid operator `B`.
    fn spectral_radius(&mut self, t: &Transfer, h: f64) -> Result<f64, CoreError> {
        let t0 = Instant::now();
        let Coupled { im, flow, counters, breakdown, options, .. } = self;
        let stiffness = im.cells.stiffness(im.aggregation.as_ref())?;
        if im.aggregation.is_some() {
            counters.neighbour_searches += 1;
        }
        let background = flow.solve(None)?;
        counters.fluid_solves += 1;
        let u0 = master_velocity(flow, &background);
        // deterministic start vector with all components
        let mut v: Vec<[f64; 3]> = (0..u0.len())
            .map(|j| {
                let s = (j as f64 * 0.618_033_988_75).fract();
                [s - 0.5, (s * 7.0).fract() - 0.5, (s * 13.0).fract() - 0.5]
            })
            .collect();
        let norm = |v: &[[f64; 3]]| v.iter().flatten().map(|a| a * a).sum::<f64>().sqrt();
        let mut lambda = 0.0;
        for _ in 0..options.power_iterations {
            let nv = norm(&v);
            if nv == 0.0 {
                break;
            }
            let k = im.cells.apply_stiffness(&stiffness, &t.interpolate(&v)?)?;
            // F = −K s is the force increment; the response velocity is B⁻¹ Wᵀ(K s) up to sign
            let f = flow.solve(Some(&pad(flow, t.spread(&k)?)))?;
            counters.fluid_solves += 1;
            let w: Vec<[f64; 3]> = master_velocity(flow, &f)
                .iter()
                .zip(&u0)
                .map(|(a, b)| [h * (a[0] - b[0]), h * (a[1] - b[1]), h * (a[2] - b[2])])
                .collect();
            lambda = norm(&w) / nv;
            let nw = norm(&w);
            if nw == 0.0 {
                break;
            }
            v = w.iter().map(|a| [a[0] / nw, a[1] / nw, a[2] / nw]).collect();
        }
        counters.stability_checks += 1;
        breakdown.stability += t0.elapsed().as_secs_f64();
        Ok(lambda)
    }

    /// Measures λ with the implicit term of step `h` and raises α until λ ≤ 1 (when allowed);
    /// stops when raising α does not lower λ (the mode is not the cells' elasticity but the
    /// aggregation between cells, which no per-cell stiffness touches) and refuses λ ≥ 2.
    pub(super) fn control_stability(&mut self, t: &Transfer, h: f64) -> Result<(), CoreError> {
        let mut previous: Option<(f64, f64)> = None;
        for _ in 0..ALPHA_ATTEMPTS {
            let lambda = self.spectral_radius(t, h)?;
            if let Some((alpha, before)) = previous {
                if lambda > 0.8 * before {
                    // raising α did not help; keep the smaller α, whose operator is better conditioned
                    self.im.alpha = alpha;
                    self.im.last_lambda = Some(before);
                    self.set_implicit_terms(t, h)?;
                    break;
                }
            }
            self.im.last_lambda = Some(lambda);
            if lambda <= 1.0 || !self.options.adapt_stiffening {
                break;
            }
            previous = Some((self.im.alpha, lambda));
            self.im.alpha *= 1.5 * lambda;
            self.set_implicit_terms(t, h)?;
        }
        match self.im.last_lambda.filter(|l| *l >= 2.0) {
            Some(l) => Err(CoreError::Diverged {
                step: self.steps + 1,
                time: self.time,
                cause: Divergence::Unstable { dt: h, stability: l, alpha: self.im.alpha },
                last_good: None,
            }),
            None => Ok(()),
        }
    }

    /// The explicit integrator's sub-steps: measured at a check (or when never measured),
    /// `m = ⌈Δt / (0.8 · 2/λ_max(A⁻¹ K_f))⌉`, refused above `max_substeps`. Returns `(m, Δt/m)`.
    pub(super) fn explicit_substeps(&mut self, check_due: bool) -> Result<(usize, f64), CoreError> {
        let dt = self.options.dt;
        if check_due || self.im.explicit_substeps.is_none() {
            let t = self.transfer()?;
            let lambda1 = self.spectral_radius(&t, 1.0)?;
            let stable = 2.0 / lambda1.max(f64::MIN_POSITIVE);
            let m = (dt / (0.8 * stable)).ceil().max(1.0);
            if m > self.options.max_substeps as f64 {
                return Err(CoreError::ExplicitStepTooLarge {
                    dt,
                    stable,
                    substeps: m,
                    max: self.options.max_substeps,
                });
            }
            self.im.explicit_substeps = Some(m as usize);
            self.im.last_lambda = Some(dt / m * lambda1);
        }
        let m = self.im.explicit_substeps.unwrap_or(1);
        Ok((m, dt / m as f64))
    }
}

impl Simulation {
    /// The stability number λ_max(Δt B⁻¹ K_f) at the current state and operator (0 without
    /// cells: nothing is stiff).
    pub fn stability_number(&mut self) -> Result<f64, CoreError> {
        let Some(mut c) = self.coupled() else { return Ok(0.0) };
        let (t, dt) = (c.transfer()?, c.options.dt);
        c.set_implicit_terms(&t, dt)?;
        c.spectral_radius(&t, dt)
    }
}

impl Immersed {
    /// The last stability number and α when they say the step is unstable (λ ≥ 2).
    pub(super) fn unstable(&self) -> Option<(f64, f64)> {
        self.last_lambda.filter(|l| *l >= 2.0).map(|l| (l, self.alpha))
    }
}
