//! What a caller chooses about the coupled step: the integrator, the form of the implicit
//! stiffness, the stability control and the divergence bound.

use ifem_fluid::{SolverKind, SolverOptions};
use serde::{Deserialize, Serialize};

/// Smallest relative tolerance of the iterative fluid solver when cells stiffen the operator.
pub const ITERATIVE_TOL_WITH_CELLS: f64 = 1e-8;

/// Default marker spacing of rigid cells, in smallest element extents at the cells.
pub const DEFAULT_MARKER_SPACING: f64 = 1.0;

/// Time integration of the solid–fluid coupling.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    /// Elastic stiffness implicit in the fluid operator (stable at the paper's parameters).
    SemiImplicit,
    /// Forces from the start of the step only, sub-stepped to the measured stable step.
    Explicit,
}

/// The form of the semi-implicit stiffness `K̃` asked for (module docs of [`crate::coupling`]);
/// resolved once at set-up, with the solver and the cells, into the form the step uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StiffeningForm {
    /// The rigid tie with the direct fluid solver, the element viscosity with the iterative one.
    #[default]
    Auto,
    /// Particle velocities tied to each cell's rigid motion, `Δt (I − P) W` penalized with the
    /// row-sum bound of the elastic tangent (needs the direct solver).
    RigidTie,
    /// κ_e = α Δt G ψ_e on every element the particles' supports touch: the whole fringe
    /// (transfer support + one element) moves rigidly, so the effective cell is larger by about
    /// 2.8 elements (measured: Einstein's coefficient 12–35 instead of 2.5).
    ElementViscosity,
    /// Rigid cells: no slip at markers on each cell's outer sheet as a constraint, solved with
    /// the cell-free operator prepared once per run ([`super::constraint`]); no implicit term,
    /// no refactorization, the cells keep their shape.
    RigidCells,
    /// Deformable cells without the tie's damping: backward Euler in the particle positions,
    /// solved by Newton–Krylov with the cell-free operator prepared once per run
    /// ([`super::elastic_step`]). The `auto` choice for cells that deform (the effect table's
    /// Ca or De/G_s above 1e-3).
    ImplicitElastic,
}

impl StiffeningForm {
    /// The scene's name of the form (`time.stiffening_form`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Auto => "auto",
            Self::RigidTie => "rigid-tie",
            Self::ElementViscosity => "element-viscosity",
            Self::RigidCells => "rigid-cells",
            Self::ImplicitElastic => "implicit-elastic",
        }
    }
}

/// Options of the coupled step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOptions {
    /// Time step Δt (s).
    pub dt: f64,
    /// Time integration.
    pub integrator: Integrator,
    /// Initial factor α of the implicit stiffness (raised automatically when needed).
    pub stiffening: f64,
    /// Steps between two stability measurements (power iterations).
    pub stability_check_every: usize,
    /// Power iterations per measurement.
    pub power_iterations: usize,
    /// Largest number of explicit sub-steps per step before the run is refused.
    pub max_substeps: usize,
    /// Raise α when the measured stability number exceeds 1 (off: α stays as given, for tests).
    pub adapt_stiffening: bool,
    /// Largest |V/V0 − 1| of any cell before the run stops as diverged (DESIGN §8: never continue
    /// with garbage).
    pub max_volume_drift: f64,
    /// Form of the semi-implicit stiffness.
    pub form: StiffeningForm,
    /// Rigid cells: spacing of the markers in units of the smallest element extent at the cells.
    pub marker_spacing: f64,
    /// Rigid cells: relative tolerance of the constrained solve. Default 1e-7 (measured on the
    /// default scene: µ_eff the same to 5 digits as at 1e-9, with 18–23 instead of 23–29 outer
    /// iterations per step).
    pub constraint_tol: f64,
    /// Rigid cells: element rings of the local problem a per-shape mobility block is built on
    /// ([`super::constraint::RigidConstraint::local_rings`]); `None`: the whole operator.
    /// Default [`DEFAULT_LOCAL_RINGS`].
    pub local_mobility_rings: Option<usize>,
    /// Implicit elastic step: Newton's absolute tolerance on the particle positions, relative to
    /// the cell radius (`max |R| ≤ tol · R0`). Default 1e-6.
    pub newton_tol: f64,
    /// Implicit elastic step: precondition Newton's systems (the `elastic_precond` module).
    /// Default false (it pays only where the step is stiff); ignored with the iterative fluid
    /// solver.
    pub elastic_preconditioner: bool,
    /// Implicit elastic step with a viscosity contrast: how far the cells' inside may move
    /// before the fluid operator's contrast is set again (refactored), as a share of its weight
    /// ([`ifem_fluid::StokesFlow::set_viscosity_contrast_within`]; 0: every step). Default
    /// [`DEFAULT_CONTRAST_LAG`].
    pub contrast_lag: f64,
}

/// Element rings around a cell's markers of the local problem its per-shape mobility block is
/// built on. Measured on the Table 2 replica's 10-cell scene (17,220 nodes, 4 steps; the whole
/// operator: 111 outer iterations, 793 Stokes solves, 40.8 s): 1 / 2 / 3 / 6 rings 103 / 104 /
/// 106 / 109 iterations, 29.9 / 28.8 / 31.1 / 33.8 s, µ_eff the same to 1e-8 (the block ignores
/// the other cells either way, and a cell's near field is most of its markers' mobility); 52,521
/// nodes, 4 rings: 99 against 105 iterations, 2.9 against 7.1 minutes (2026-12-17).
pub const DEFAULT_LOCAL_RINGS: usize = 2;

/// Share of the viscosity contrast's weight its region may move before the contrast is set
/// again: a lag of the cell's surface of ~0.02 µm on average for a red cell (2·A/V ≈ 2.9/µm).
pub const DEFAULT_CONTRAST_LAG: f64 = 0.05;

impl Default for StepOptions {
    fn default() -> Self {
        Self {
            dt: 1e-3,
            integrator: Integrator::SemiImplicit,
            stiffening: 1.0,
            stability_check_every: 50,
            power_iterations: 12,
            max_substeps: 1000,
            adapt_stiffening: true,
            max_volume_drift: 0.05,
            form: StiffeningForm::Auto,
            marker_spacing: DEFAULT_MARKER_SPACING,
            constraint_tol: 1e-7,
            local_mobility_rings: Some(DEFAULT_LOCAL_RINGS),
            newton_tol: 1e-6,
            elastic_preconditioner: false,
            contrast_lag: DEFAULT_CONTRAST_LAG,
        }
    }
}

impl StepOptions {
    /// The fluid solver's options for this step: with rigid cells at markers, `auto` keeps the
    /// direct path whenever the factor fits in memory (it still falls back to the iterative one
    /// when it does not), whatever the number of unknowns. That step needs one Stokes solve per
    /// outer iteration (and, for a joint mobility block, per block column), which a kept factor
    /// makes back substitutions: 1.3–2.9 s each at 88,200 nodes against ~16 s iterative
    /// (`benches/RESULTS.md`, Table 1 on both paths).
    pub fn fluid_solver(&self, solver: &SolverOptions) -> SolverOptions {
        let mut s = solver.clone();
        let fixed_operator =
            matches!(self.form, StiffeningForm::RigidCells | StiffeningForm::ImplicitElastic);
        if fixed_operator && s.kind == SolverKind::Auto {
            s.direct_max_unknowns = usize::MAX;
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rigid_cells_keep_the_direct_path_under_auto() {
        let auto = SolverOptions::default();
        let rigid = StepOptions { form: StiffeningForm::RigidCells, ..Default::default() };
        assert_eq!(rigid.fluid_solver(&auto).direct_max_unknowns, usize::MAX);
        // other forms, and an explicit choice of solver, are left as asked
        let tie = StepOptions { form: StiffeningForm::RigidTie, ..Default::default() };
        assert_eq!(tie.fluid_solver(&auto), auto);
        let iterative = SolverOptions { kind: SolverKind::Iterative, ..Default::default() };
        assert_eq!(rigid.fluid_solver(&iterative), iterative);
    }
}
