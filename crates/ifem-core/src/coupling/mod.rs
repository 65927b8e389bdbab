//! The coupled step of the immersed finite element method (paper §2.3, eqs. 12–19) in a sheared
//! box or a tube ([`crate::geometry`]), with a time integration that is stable at the paper's
//! stiffness.
//!
//! Each step, from particle positions xⁿ (unwrapped):
//!
//! 1. transfer `W(xⁿ)` (eqs. 18–19, [`crate::transfer`]);
//! 2. solid forces `F = F_el(xⁿ) + Sᵀ F_agg(S xⁿ)`: the SCNI elastic force of each cell (eq. 14)
//!    and the cell–cell surface force (eq. 15) at the outer-surface vertices `S x`;
//! 3. fluid: `B u = f_walls + Wᵀ F` (eqs. 16–17, Stokes);
//! 4. particles move with the interpolated velocity, `xⁿ⁺¹ = xⁿ + Δt W u` (eq. 11/18).
//!
//! **Why an implicit term.** With E ≈ 1e6 Pa and μ = 1e-3 Pa·s the elastic relaxation time is
//! ~1e-9 s (DESIGN §5); with `B = A` (the plain Stokes operator) the step is stable only if
//! `λ_max(Δt A⁻¹ K_f) < 2`, `K_f = Wᵀ K W` the solid stiffness seen by the fluid: Δt ≲ 1e-8 s.
//!
//! **Semi-implicit step.** `B = A + K̃`, `K̃ ≥ Δt K_f` in the sense of quadratic forms. For the
//! linear problem the amplification of the solid state in the energy norm `‖x‖_K` is
//! `I − Δt K^{1/2} W B⁻¹ Wᵀ K^{1/2}`, so the step is stable, for any Δt and stiffness, when
//! `λ_max(Δt B⁻¹ K_f) < 2`. Two forms of `K̃` ([`StiffeningForm`], resolved at set-up into [`Implicit`]):
//!
//! * **Rigid tie** (default with the direct solver): each cell gets six extra unknowns, its rigid
//!   velocity `(V, Ω)`, and `K̃ = α Δt Σ_p d_p |(W u)_p − V − Ω × r_p|²` ([`ifem_fluid::tie`]),
//!   `d_p = Σ_q ‖K_pq‖_F` the row sums of the cell's elastic tangent. Cauchy–Schwarz gives
//!   `sᵀ K s ≤ Σ_p d_p |s_p|²`, and `K` ignores rigid motions, so `Δt K_f ≤ K̃/α`: the step is
//!   stable at α = 1 (measured λ ≈ 0.60 for a hardened sphere) and only velocities whose
//!   interpolation *at the particles* is non-rigid are stiffened. Einstein's check (one rigid
//!   sphere, r = 3 µm, uniform meshes h = 1.5, 1, 0.75 µm): the effective radius is
//!   r + 1.1 h on every mesh and the extrapolated intrinsic viscosity is 2.50 (Einstein 2.5).
//! * **Element viscosity** (with the iterative solver, whose preconditioner knows no extra
//!   unknowns): `K̃ = Σ_e κ_e ∫_e 2ε(w):ε(u)`, `κ_e = α Δt G ψ_e` (ψ_e = particle volume per
//!   element volume, spread with the transfer weights over every element touching a node a
//!   particle interpolates from; G = 2(C1 + C2), eq. 2), so `null K̃ ⊆ null K_f`. Its price: that
//!   whole fringe (transfer support + one element) moves rigidly, and the effective cell is
//!   r + 2.8 h (Einstein's coefficient 35, 18, 12 on the meshes above).
//!
//! The step measures `λ = λ_max(Δt B⁻¹ K_f)` by power iteration (one Stokes solve per iteration,
//! elastic tangent and aggregation Jacobian included — the bound above does not cover
//! aggregation) at the start and every `stability_check_every` steps and raises α until `λ ≤ 1`.
//! Rigid motions are not touched by `K̃`; the price is an extra (Kelvin–Voigt-like) damping of
//! the cell's own deformation, which at the paper's stiffness relaxes in ~1e-9 s anyway. Cost:
//! one factorization of `B` per step (the tie's pattern follows the particles, so a new symbolic
//! analysis too) and one solve.
//!
//! **Deformable cells** ([`elastic_step`], `time.stiffening_form = "implicit-elastic"`, the
//! `auto` choice when the effect table finds Ca or De/G_s above 1e-3): no `K̃` at all. `B = A` is
//! factored once and the step is backward Euler in the particle positions, solved by Newton–GMRES
//! with one solve of `A` per product; its fixed point is the exact implicit step, so a steady
//! deformation does not depend on Δt (measured: 0.58 % between 10 and 0.1 ms).
//!
//! **Explicit step** (`B = A`, factored once): the stable step `2/λ_max(A⁻¹ K_f)` is measured the
//! same way; a larger Δt is split into sub-steps, or refused when more than `max_substeps` are needed.

//! **Where each part lives.** [`options`] (what a caller chooses), [`record`] (reports, fields,
//! counters, the checkpointed state), [`implicit`] (`K̃` and the elements a cell stiffens),
//! [`elastic_step`] (the implicit elastic step of deformable cells),
//! [`stability`] (power iteration, α control, explicit sub-steps), [`admission`] (resolution,
//! wall clearance, the tube's outlet), [`step`] (one step: forces → spread → solve →
//! interpolate → move); the solid side (forces, tethers, particle motion) is
//! [`crate::cells::CellSet`].

use nalgebra::Point3;

use ifem_aggregation::{Morse, SurfaceForceOptions, SurfaceInteraction};
use ifem_fluid::{FlowField, FluidParams, SolverOptions, StokesFlow};

use crate::cells::{CellSet, CellSpec, check_cells_fit};
use crate::transfer::{FluidCloud, SUPPORT_FACTOR, Transfer};
use crate::{CoreError, WallReach};
use constraint::{ConstraintStats, RigidConstraint};
pub use elastic_control::SplitMemory;
pub use elastic_step::ElasticStats;

pub mod admission;
pub mod body_step;
pub mod constraint;
mod contrast;
mod elastic_control;
mod elastic_precond;
pub mod elastic_step;
pub mod implicit;
pub mod options;
pub mod record;
mod stability;
mod step;

pub use crate::geometry::{Geometry, ShearBox};
pub use admission::check_resolution;
pub use implicit::{Implicit, NodeElements};
pub use options::{ITERATIVE_TOL_WITH_CELLS, Integrator, StepOptions, StiffeningForm};
pub use record::{Breakdown, Counters, SimState, StepFields, StepReport};

/// Plasma in a domain, with or without immersed cells.
pub struct Simulation {
    /// The fluid.
    pub flow: StokesFlow,
    /// The flow domain.
    pub geometry: Geometry,
    /// Step options.
    pub options: StepOptions,
    /// Work counters.
    pub counters: Counters,
    /// Time per part.
    pub breakdown: Breakdown,
    /// Current time (s).
    pub time: f64,
    /// Steps taken.
    pub steps: usize,
    /// The viscosity observable of plasma alone on this mesh (tube only; Pa·s).
    pub plasma_observable: Option<f64>,
    /// The cells and everything that exists only with them (`None`: plasma only).
    immersed: Option<Immersed>,
    /// Plasma only: the one solve every step reports.
    plain_field: Option<FlowField>,
    last_fields: Option<StepFields>,
}

/// The immersed cells: the solid side, the transfer's search structure, the implicit term and
/// the stability control.
struct Immersed {
    cells: CellSet,
    cloud: FluidCloud,
    aggregation: Option<SurfaceInteraction<Morse>>,
    implicit: Implicit,
    elements: NodeElements,
    /// Volume, outer surface and centre of each cell at set-up.
    initial_volumes: Vec<f64>,
    initial_areas: Vec<f64>,
    initial_surfaces: Vec<Vec<Point3<f64>>>,
    initial_centers: Vec<Point3<f64>>,
    /// Factor α of the implicit term in use.
    alpha: f64,
    /// Last measured stability number.
    last_lambda: Option<f64>,
    /// Explicit sub-steps per step, once measured.
    explicit_substeps: Option<usize>,
    /// Kernel support kept from a tube's inlet and outlet (µm).
    margin: f64,
    /// Rigid cells: their constrained coupling, and what its last solve did.
    constraint: Option<RigidConstraint>,
    last_constraint: Option<ConstraintStats>,
    /// Implicit elastic step: the cell-free flow on the masters (one solve per run; with a
    /// viscosity contrast, one per contrast set, [`contrast`]), the last step's particle velocities
    /// (the next step's predictor) and what its last step did.
    free_velocity: Option<Vec<[f64; 3]>>,
    last_velocity: Option<Vec<[f64; 3]>>,
    last_elastic: Option<ElasticStats>,
    /// How finely its last steps had to be split.
    split_memory: SplitMemory,
    /// Its Newton systems' preconditioner (not checkpointed: a resumed run builds a new one).
    elastic_precond: Option<elastic_precond::ElasticPreconditioner>,
}

/// A simulation with cells, split into the parts a coupled step works on.
struct Coupled<'a> {
    im: &'a mut Immersed,
    flow: &'a mut StokesFlow,
    geometry: &'a Geometry,
    options: &'a StepOptions,
    counters: &'a mut Counters,
    breakdown: &'a mut Breakdown,
    /// Steps taken and time before this step.
    steps: usize,
    time: f64,
}

impl Simulation {
    /// Sets up the domain, the fluid operator, and the cells at their placements.
    pub fn new(
        geometry: impl Into<Geometry>,
        cells: Option<CellSpec>,
        aggregation: Option<(Morse, f64)>,
        options: StepOptions,
        solver: &SolverOptions,
    ) -> Result<Self, CoreError> {
        let geometry = geometry.into();
        crate::positive("time.dt_s", options.dt, "s")?;
        geometry.validate()?;
        crate::positive("numerics.stiffening", options.stiffening, "dimensionless")?;
        if !(options.contrast_lag.is_finite() && options.contrast_lag >= 0.0) {
            return Err(CoreError::invalid(
                "time.contrast_lag",
                format!(
                    "{}: need a finite share ≥ 0 of the contrast's weight (dimensionless)",
                    options.contrast_lag
                ),
            ));
        }
        let mesh = geometry.mesh()?;
        let bc = geometry.boundary_conditions();
        // a cytoplasm at or below half the plasma's viscosity needs the symmetric form of the viscous
        // term ([`ifem_fluid::FluidParams::symmetric_stress`]: on the Laplacian one the velocity
        // block can turn indefinite); every other run keeps the Laplacian form, whose outlet is
        // the do-nothing condition a Poiseuille profile satisfies
        let symmetric_stress = cells.as_ref().is_some_and(|c| c.viscosity_ratio <= 0.5);
        if symmetric_stress && !bc.traction_free.is_empty() {
            return Err(CoreError::invalid(
                "cells.viscosity_ratio",
                "at or below 0.5 the viscous term takes the symmetric form, whose traction-free outlet \
                 would hold the Poiseuille profile's shear stress too: use the periodic tube drive",
            ));
        }
        let params = FluidParams { viscosity: geometry.viscosity(), symmetric_stress, ..Default::default() };
        // with stiff cells the operator's contrast κ/μ ~ 1e7 puts the round-off floor of the
        // relative residual near 1e-9: FGMRES at 1e-10 then crawls (measured: 5000 iterations
        // short of 1e-10, 300 to 1e-8 with the rigid coarse space), so 1e-8 is the floor here
        let mut solver = options.fluid_solver(solver);
        let cells = cells.filter(|c| !c.placements.is_empty());
        if cells.is_some() {
            solver.rel_tol = solver.rel_tol.max(ITERATIVE_TOL_WITH_CELLS);
        }
        let flow = StokesFlow::new(mesh, bc, params, None, &solver)?;
        let mut sim = Self {
            flow,
            geometry,
            options,
            counters: Counters { factorizations: 1, ..Default::default() },
            breakdown: Breakdown::default(),
            time: 0.0,
            steps: 0,
            plasma_observable: None,
            immersed: None,
            plain_field: None,
            last_fields: None,
        };
        if let Geometry::Tube(_) = sim.geometry {
            // eq. 23 carries the mesh's own error (polygonal section, discrete flow rate): measure
            // it once on plasma alone so that relative viscosities cancel it
            let f = sim.flow.solve(None)?;
            sim.counters.fluid_solves += 1;
            sim.plasma_observable = Some(sim.geometry.viscosity_observable(&sim.flow.disc, &f)?.0);
        }
        let Some(spec) = cells else { return Ok(sim) };
        let margin = admission::support_margin(&sim.flow.disc.mesh);
        check_cells_fit(
            &spec.model,
            &spec.placements,
            &|p| sim.geometry.forbidden(p, margin),
            sim.geometry.periods(),
        )?;
        let cells = CellSet::new(spec)?;
        let (disc, model) = (&sim.flow.disc, &cells.model);
        check_resolution(&disc.mesh, &cells.positions, model.membrane.params.shape.radius, &sim.geometry)?;
        let cloud =
            FluidCloud::new(&disc.mesh, &disc.dofs.master, &sim.geometry.periodic_axes(), SUPPORT_FACTOR)?;
        let elements = NodeElements::new(&disc.mesh, &disc.dofs.master);
        let implicit = Implicit::resolve(&options, sim.flow.linear_solver().is_direct(), &cells, &disc.mesh)?;
        if cells.viscosity_ratio != 1.0 && implicit != Implicit::ImplicitElastic {
            return Err(CoreError::invalid(
                "cells.viscosity_ratio",
                format!(
                    "{} needs deformable cells (the implicit elastic step): the inside of a cell held \
                     by the {} holding moves rigidly, so its viscosity has no effect; use 1",
                    cells.viscosity_ratio,
                    implicit.holding()
                ),
            ));
        }
        let reach = if implicit.stiffens_elements() { WallReach::Stiffens } else { WallReach::Spreads };
        admission::check_clear_of_walls(disc, &cloud, &cells.positions, &elements, reach, &sim.geometry)?;
        let aggregation = match aggregation {
            Some((morse, cutoff)) => {
                let periodicity = sim.geometry.aggregation_periodicity();
                Some(SurfaceInteraction::new(
                    morse,
                    SurfaceForceOptions { cutoff, periodicity, parallel: true },
                )?)
            }
            None => None,
        };
        let constraint = match implicit {
            Implicit::RigidCells => {
                crate::positive("time.marker_spacing", options.marker_spacing, "element extents")?;
                let free = sim.flow.solve(None)?;
                sim.counters.fluid_solves += 1;
                let (mesh, spacing, tol) =
                    (&sim.flow.disc.mesh, options.marker_spacing, options.constraint_tol);
                let mut c = RigidConstraint::for_cells(mesh, &cells, spacing, free.velocity, tol)?;
                c.local_rings = options.local_mobility_rings;
                Some(c)
            }
            _ => None,
        };
        // with a viscosity contrast each step solves its own cell-free flow ([`contrast`])
        let free_velocity = match implicit {
            Implicit::ImplicitElastic if cells.viscosity_ratio == 1.0 => {
                let free = sim.flow.solve(None)?;
                sim.counters.fluid_solves += 1;
                Some(master_velocity(&sim.flow, &free))
            }
            _ => None,
        };
        sim.immersed = Some(Immersed {
            initial_volumes: cells.positions.iter().map(|x| model.enclosed_volume(x)).collect(),
            initial_areas: cells.positions.iter().map(|x| model.surface_area(x)).collect(),
            initial_surfaces: cells.positions.iter().map(|x| model.surface_positions(x)).collect(),
            initial_centers: cells.positions.iter().map(|x| model.center(x)).collect(),
            cells,
            cloud,
            aggregation,
            implicit,
            elements,
            alpha: options.stiffening,
            last_lambda: None,
            explicit_substeps: None,
            margin,
            constraint,
            last_constraint: None,
            free_velocity,
            last_velocity: None,
            last_elastic: None,
            split_memory: SplitMemory::default(),
            elastic_precond: None,
        });
        Ok(sim)
    }

    /// Rigid cells: their constrained coupling (markers, spacing; `None` otherwise).
    pub fn constraint(&self) -> Option<&RigidConstraint> {
        self.immersed.as_ref().and_then(|im| im.constraint.as_ref())
    }

    /// Implicit elastic step: what its last step did (`None`: another holding, or no step yet).
    pub fn last_elastic(&self) -> Option<ElasticStats> {
        self.immersed.as_ref().and_then(|im| im.last_elastic)
    }

    /// The cells (`None`: plasma only).
    pub fn cells(&self) -> Option<&CellSet> {
        self.immersed.as_ref().map(|im| &im.cells)
    }

    /// The cell–cell aggregation in use (`None`: off, or no cells).
    pub fn aggregation(&self) -> Option<&SurfaceInteraction<Morse>> {
        self.immersed.as_ref().and_then(|im| im.aggregation.as_ref())
    }

    /// The implicit term in use (`None`: no cells).
    pub fn implicit(&self) -> Option<&Implicit> {
        self.immersed.as_ref().map(|im| &im.implicit)
    }

    /// Number of cells.
    pub fn n_cells(&self) -> usize {
        self.cells().map_or(0, CellSet::len)
    }

    /// The factor α of the implicit term in use (the option's value without cells).
    pub fn stiffening(&self) -> f64 {
        self.immersed.as_ref().map_or(self.options.stiffening, |im| im.alpha)
    }

    /// The fields of the last completed step (`None` before the first step after set-up or a
    /// restore from a checkpoint).
    pub fn last_fields(&self) -> Option<&StepFields> {
        self.last_fields.as_ref()
    }

    /// Every cell's centre at set-up (µm).
    pub fn initial_centers(&self) -> &[Point3<f64>] {
        self.immersed.as_ref().map_or(&[], |im| &im.initial_centers)
    }

    /// Every cell's outer-surface vertices at set-up (µm), for displacements.
    pub fn initial_surfaces(&self) -> &[Vec<Point3<f64>>] {
        self.immersed.as_ref().map_or(&[], |im| &im.initial_surfaces)
    }

    /// The parts a coupled step works on (`None`: plasma only).
    fn coupled(&mut self) -> Option<Coupled<'_>> {
        let Simulation { flow, geometry, options, counters, breakdown, time, steps, immersed, .. } = self;
        Some(Coupled {
            im: immersed.as_mut()?,
            flow,
            geometry,
            options,
            counters,
            breakdown,
            steps: *steps,
            time: *time,
        })
    }

    /// The evolving state (see [`SimState`]).
    pub fn state(&self) -> SimState {
        let im = self.immersed.as_ref();
        SimState {
            time: self.time,
            steps: self.steps,
            stiffening: self.stiffening(),
            explicit_substeps: im.and_then(|im| im.explicit_substeps),
            stability_number: im.and_then(|im| im.last_lambda),
            positions: im
                .map(|im| {
                    im.cells.positions.iter().map(|x| x.iter().map(|p| [p.x, p.y, p.z]).collect()).collect()
                })
                .unwrap_or_default(),
            warm_start: self.flow.warm_start().to_vec(),
            counters: self.counters,
            breakdown: self.breakdown,
            constraint: im.and_then(|im| im.constraint.as_ref().map(RigidConstraint::state)),
            multipliers: im.map(|im| im.cells.multipliers()).unwrap_or_default(),
            particle_velocities: im.and_then(|im| im.last_velocity.clone()),
            elastic_split: im.map(|im| im.split_memory).unwrap_or_default(),
        }
    }

    /// Restores a state taken from a simulation set up from the same scene; checks that it fits
    /// (cells, particles, unknowns, finite values). The last step's fields are kept.
    pub fn restore(&mut self, s: &SimState) -> Result<(), CoreError> {
        let n_cells = self.n_cells();
        if s.positions.len() != n_cells {
            return Err(CoreError::invalid(
                "checkpoint.positions",
                format!("holds {} cells, the scene places {n_cells}", s.positions.len()),
            ));
        }
        if !(s.time.is_finite() && s.stiffening > 0.0 && s.stiffening.is_finite()) {
            return Err(CoreError::invalid(
                "checkpoint",
                format!("time {} s or stiffening {} is not finite and positive", s.time, s.stiffening),
            ));
        }
        if let Some(im) = self.immersed.as_mut() {
            let split = s.elastic_split.checked("checkpoint.elastic_split")?;
            let n = im.cells.model.n_nodes();
            for (c, x) in s.positions.iter().enumerate() {
                if x.len() != n {
                    return Err(CoreError::invalid(
                        &format!("checkpoint.positions[{c}]"),
                        format!("holds {} particles, the scene's cells have {n}", x.len()),
                    ));
                }
                if x.iter().flatten().any(|v| !v.is_finite()) {
                    return Err(CoreError::invalid(
                        &format!("checkpoint.positions[{c}]"),
                        "non-finite position",
                    ));
                }
            }
            for (dst, src) in im.cells.positions.iter_mut().zip(&s.positions) {
                for (p, q) in dst.iter_mut().zip(src) {
                    *p = Point3::from(*q);
                }
            }
            // a checkpoint from before the multipliers were kept: they start again from 0
            if !s.multipliers.is_empty() || im.cells.penalties.is_empty() {
                im.cells.set_multipliers(&s.multipliers)?;
            }
            im.last_velocity = s.particle_velocities.clone();
            im.split_memory = split;
            im.alpha = s.stiffening;
            im.explicit_substeps = s.explicit_substeps;
            im.last_lambda = s.stability_number;
            match (im.constraint.as_mut(), &s.constraint) {
                (Some(c), Some(cs)) => c.restore(cs, n_cells)?,
                (None, Some(_)) => {
                    return Err(CoreError::invalid("checkpoint.constraint", "the scene has no rigid cells"));
                }
                // a checkpoint of a run without rigid cells, or of a version before they were kept
                _ => {}
            }
        }
        self.flow.set_warm_start(&s.warm_start)?;
        self.time = s.time;
        self.steps = s.steps;
        self.counters = s.counters;
        self.breakdown = s.breakdown;
        Ok(())
    }
}

impl Coupled<'_> {
    /// The transfer `W(x)` at the current particle positions (eqs. 18–19).
    fn transfer(&mut self) -> Result<Transfer, CoreError> {
        let t0 = std::time::Instant::now();
        let t = self.im.cloud.transfer(&self.im.cells.all_positions())?;
        self.counters.transfers += 1;
        self.breakdown.transfer += t0.elapsed().as_secs_f64();
        Ok(t)
    }

    /// Sets the implicit term of a step of length `h` at transfer `t` with the current α.
    fn set_implicit_terms(&mut self, t: &Transfer, h: f64) -> Result<(), CoreError> {
        let t0 = std::time::Instant::now();
        let im = &*self.im;
        if implicit::set_terms(
            self.flow,
            &im.implicit,
            &im.cells,
            &im.elements,
            self.geometry,
            t,
            im.alpha * h,
        )? {
            self.counters.factorizations += 1;
        }
        self.breakdown.fluid += t0.elapsed().as_secs_f64();
        Ok(())
    }
}

/// Nodal loads over all mesh nodes from values on the masters.
fn pad(flow: &StokesFlow, b: Vec<[f64; 3]>) -> Vec<[f64; 3]> {
    let mut loads = b;
    loads.resize(flow.disc.mesh.n_nodes(), [0.0; 3]);
    loads
}

/// Fluid velocity of a solve, on the masters.
fn master_velocity(flow: &StokesFlow, f: &FlowField) -> Vec<[f64; 3]> {
    let n = flow.disc.dofs.master.iter().copied().max().map_or(0, |m| m + 1);
    f.velocity[..n].to_vec()
}
