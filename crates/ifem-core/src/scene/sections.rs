//! The scene's `[flow]`, `[time]`, `[output]` tables and its effects choice, each with its
//! checks.

use serde::{Deserialize, Serialize};

use crate::coupling::StiffeningForm;
use crate::{CoreError, positive};

/// Plasma and wall motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Flow {
    /// Shear rate γ̇ (1/s); walls at ±γ̇H/2. Default 0.5 (the paper's Table 2).
    pub shear_rate_per_s: f64,
    /// Plasma viscosity (Pa·s). Default 1e-3 (the paper's 0.01 poise).
    pub viscosity_pa_s: f64,
    /// Plasma density (g/cm³). Default 1 (paper Table 1).
    pub density_g_cm3: f64,
}

impl Default for Flow {
    fn default() -> Self {
        Self { shear_rate_per_s: 0.5, viscosity_pa_s: 1e-3, density_g_cm3: 1.0 }
    }
}

/// Integrator choice in a scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IntegratorChoice {
    /// Semi-implicit when Δt·G/μ > 1 (always at the paper's values), explicit otherwise.
    Auto,
    /// [`crate::coupling::Integrator::SemiImplicit`].
    SemiImplicit,
    /// [`crate::coupling::Integrator::Explicit`].
    Explicit,
}

/// Time stepping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Time {
    /// Time step (s). Default 1e-3 (the paper's §3.2).
    pub dt_s: f64,
    /// End time (s). Default 0.1.
    pub end_s: f64,
    /// µ_eff is averaged over `t ≥ average_from_s` (after the transient). Default 0.
    pub average_from_s: f64,
    /// Integrator. Default auto.
    pub integrator: IntegratorChoice,
    /// Largest number of explicit sub-steps per step. Default 1000.
    pub max_substeps: usize,
    /// Steps between stability measurements. Default 50.
    pub stability_check_every: usize,
    /// Initial factor α of the semi-implicit stiffness κ_e = α Δt G ψ_e (dimensionless).
    /// Default 1; raised automatically when the measured stability number exceeds 1.
    pub stiffening: f64,
    /// Raise α when the stability number exceeds 1. Default true; `false` keeps α fixed (for
    /// studying the stability bound: λ > 2 diverges).
    pub adapt_stiffening: bool,
    /// Largest allowed |V/V₀ − 1| of any cell before the run stops as diverged. Default 0.05.
    pub max_volume_drift: f64,
    /// Largest number of steps (`end_s / dt_s`) a scene may ask for. Default 1,000,000: a typo
    /// such as `end_s = 1e12` is refused before any work instead of filling the disk; raise it
    /// on purpose for a longer run.
    pub max_steps: usize,
    /// Form of the semi-implicit stiffness: "auto" (default: rigid tie with the direct solver),
    /// "rigid-tie", "element-viscosity" or "rigid-cells" (rigid cells held by a constraint at
    /// markers, the fluid operator prepared once; [`crate::coupling::StiffeningForm`]).
    pub stiffening_form: StiffeningForm,
    /// Rigid cells: spacing of the markers on each cell's outer sheet, in units of the smallest
    /// element extent at the cells (dimensionless). Default 1.
    pub marker_spacing: f64,
    /// Rigid cells: element rings of the local problem (the fluid operator within this many
    /// element rings of a cell's markers, no-slip beyond) that a per-shape mobility block, the
    /// outer solve's preconditioner, is built on (dimensionless integer). Default 2. It changes
    /// the cost; the answer only where cells aggregate, at the order of the loads'
    /// linearization (µ_eff 8e-5 relative on the default rouleau with per-shape blocks).
    pub local_mobility_rings: usize,
    /// Implicit elastic step: precondition its Newton systems with the plain operator stiffened
    /// by the cells' stiffness (a second factorization, rebuilt when stale). It pays only where
    /// the step is stiff (dt well above the membrane's relaxation time µa/G_s): 1.4–3× fewer
    /// GMRES iterations, but each costs a second solve, a build about 60 iterations, and the
    /// memory grows 3.5–4× (measured 2026-12-20: −15 % wall time at Ca = 0.007, dt = 2 ms;
    /// +48 % on `physiological-cell-10.toml` at dt = 1 ms). Default false; ignored with the
    /// iterative fluid solver.
    pub elastic_preconditioner: bool,
    /// Implicit elastic step with `cells.viscosity_ratio` ≠ 1: how far the cells' inside may move
    /// before the fluid operator's contrast follows it (a refactorization), as a share of the
    /// contrast's weight Σ|κ_e| (dimensionless; 0: every step). Default 0.05.
    pub contrast_lag: f64,
}

impl Default for Time {
    fn default() -> Self {
        Self {
            dt_s: 1e-3,
            end_s: 0.1,
            average_from_s: 0.0,
            integrator: IntegratorChoice::Auto,
            max_substeps: 1000,
            stability_check_every: 50,
            stiffening: 1.0,
            adapt_stiffening: true,
            max_volume_drift: 0.05,
            max_steps: DEFAULT_MAX_STEPS,
            stiffening_form: StiffeningForm::Auto,
            marker_spacing: crate::coupling::options::DEFAULT_MARKER_SPACING,
            local_mobility_rings: crate::coupling::options::DEFAULT_LOCAL_RINGS,
            elastic_preconditioner: false,
            contrast_lag: crate::coupling::options::DEFAULT_CONTRAST_LAG,
        }
    }
}

/// Effects: `"auto"` or an explicit list.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum EffectsChoice {
    /// `"auto"`: the dimensionless numbers decide.
    Auto(AutoWord),
    /// e.g. `["elasticity", "aggregation", "walls", "periodicity"]`.
    List(Vec<EffectName>),
}

impl Default for EffectsChoice {
    fn default() -> Self {
        EffectsChoice::Auto(AutoWord::Auto)
    }
}

/// The word `auto`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AutoWord {
    /// auto
    Auto,
}

/// One physical effect (DESIGN §6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EffectName {
    /// Fluid inertia (Navier–Stokes).
    Inertia,
    /// Cell elasticity (eq. 14).
    Elasticity,
    /// Cell–cell aggregation (eq. 15).
    Aggregation,
    /// Moving walls (the Couette drive).
    Walls,
    /// Periodic x and z.
    Periodicity,
    /// Buoyancy of cells denser than plasma.
    Gravity,
}

/// Outputs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Output {
    /// Output directory. Default "out/shear".
    pub dir: String,
    /// Observables row every this many steps. Default 1.
    pub every: usize,
    /// ParaView fields (`fields/*.vtu`, `fluid.pvd`, `cells.pvd`) every this many steps and at
    /// the end; 0 = none. Default 10.
    pub fields_every: usize,
    /// Checkpoint (`checkpoint.msgpack`) every this many steps and at the end. Default 10.
    pub checkpoint_every: usize,
    /// Pictures of the cells in the shear plane (`pictures/cells_<step>.png`, about 60 kB
    /// each) every this many steps and at the end; 0 = none. Default 0.
    pub pictures_every: usize,
}

impl Default for Output {
    fn default() -> Self {
        Self { dir: "out/shear".into(), every: 1, fields_every: 10, checkpoint_every: 10, pictures_every: 0 }
    }
}

impl Flow {
    /// Checks the plasma and the shear (names the field and the reason).
    pub fn validate(&self) -> Result<(), CoreError> {
        positive("flow.shear_rate_per_s", self.shear_rate_per_s, "1/s")?;
        positive("flow.viscosity_pa_s", self.viscosity_pa_s, "Pa·s")?;
        positive("flow.density_g_cm3", self.density_g_cm3, "g/cm³")?;
        Ok(())
    }
}

/// Default of [`Time::max_steps`].
pub const DEFAULT_MAX_STEPS: usize = 1_000_000;

impl Time {
    /// Steps to reach the end time, `⌈end_s / dt_s⌉` (as a float: a typo may make it huge).
    pub fn steps(&self) -> f64 {
        (self.end_s / self.dt_s - 1e-9).ceil()
    }

    /// Checks the time stepping (names the field and the reason).
    pub fn validate(&self) -> Result<(), CoreError> {
        positive("time.dt_s", self.dt_s, "s")?;
        positive("time.end_s", self.end_s, "s")?;
        if self.dt_s > self.end_s {
            return Err(CoreError::invalid(
                "time.dt_s",
                format!("time step {} s exceeds the end time {} s", self.dt_s, self.end_s),
            ));
        }
        if !(self.average_from_s >= 0.0 && self.average_from_s < self.end_s) {
            return Err(CoreError::invalid(
                "time.average_from_s",
                format!("must lie in [0, end_s = {}) s, got {}", self.end_s, self.average_from_s),
            ));
        }
        let steps = self.steps();
        if steps > self.max_steps as f64 {
            return Err(CoreError::invalid(
                "time.end_s",
                format!(
                    "{} s at dt = {} s is {steps:.3e} steps, more than time.max_steps = {}; check time.end_s and time.dt_s, or raise time.max_steps on purpose",
                    self.end_s, self.dt_s, self.max_steps
                ),
            ));
        }
        if self.max_substeps == 0 {
            return Err(CoreError::invalid("time.max_substeps", "must be at least 1"));
        }
        if self.stability_check_every == 0 {
            return Err(CoreError::invalid("time.stability_check_every", "must be at least 1"));
        }
        positive("time.stiffening", self.stiffening, "dimensionless")?;
        positive("time.max_volume_drift", self.max_volume_drift, "dimensionless")?;
        Ok(())
    }
}

impl Output {
    /// Checks the outputs (names the field and the reason).
    pub fn validate(&self) -> Result<(), CoreError> {
        if self.every == 0 {
            return Err(CoreError::invalid("output.every", "must be at least 1"));
        }
        if self.checkpoint_every == 0 {
            return Err(CoreError::invalid("output.checkpoint_every", "must be at least 1"));
        }
        if self.dir.trim().is_empty() {
            return Err(CoreError::invalid("output.dir", "must not be empty"));
        }
        Ok(())
    }
}
