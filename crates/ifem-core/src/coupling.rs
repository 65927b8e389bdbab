//! The coupled step of the immersed finite element method (paper §2.3, eqs. 12–19) in a sheared
//! periodic box, with a time integration that is stable at the paper's stiffness.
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
//! `λ_max(Δt B⁻¹ K_f) < 2`. Two forms of `K̃` ([`StiffeningForm`]):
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
//! **Explicit step** (`B = A`, factored once): the stable step `2/λ_max(A⁻¹ K_f)` is measured the
//! same way; a larger Δt is split into sub-steps, or refused when more than `max_substeps` are needed.

use std::sync::Arc;
use std::time::Instant;

use nalgebra::{Point3, Vector3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use ifem_aggregation::{Morse, Surface, SurfaceForceOptions, SurfaceInteraction};
use ifem_fluid::deflation::RigidGroup;
use ifem_fluid::tie::{RigidTie, TiePoint};
use ifem_fluid::{FlowField, FluidParams, SolverOptions, StokesFlow};
use ifem_rkpm::material::MooneyRivlin;
use ifem_rkpm::solid::Parallelism;

use crate::CoreError;
use crate::cells::{CellModel, Placement};
pub use crate::geometry::ShearBox;
use crate::geometry::{Geometry, TubeDrive, cell_free_layer, check_positive, radial_average_distance};
use crate::transfer::{FluidCloud, SUPPORT_FACTOR, Transfer, node_extents};

/// Smallest relative tolerance of the iterative fluid solver when cells stiffen the operator.
pub const ITERATIVE_TOL_WITH_CELLS: f64 = 1e-8;

/// Time integration of the solid–fluid coupling.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    /// Elastic stiffness implicit in the fluid operator (stable at the paper's parameters).
    SemiImplicit,
    /// Forces from the start of the step only, sub-stepped to the measured stable step.
    Explicit,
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
}

/// The form of the semi-implicit stiffness `K̃` (module docs).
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
}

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
        }
    }
}

/// Cells to put in the box.
pub struct CellSpec {
    /// Shared reference cell.
    pub model: Arc<CellModel>,
    /// Material of every cell.
    pub material: MooneyRivlin,
    /// Where the cells start.
    pub placements: Vec<Placement>,
    /// Elastic forces on (off: the cells are passive markers of the flow).
    pub elasticity: bool,
    /// Net buoyancy force per cell along −y (pN; 0 = neutrally buoyant).
    pub buoyancy: f64,
    /// Per placement (or empty: none): tether the particles within this depth (µm) of the cell's
    /// lowest point (−y) to where they start — the paper's §3.1 cell "adhered to a flat
    /// surface", rotation prohibited.
    pub anchors: Vec<Option<f64>>,
}

/// A particle tethered to a fixed point by a linear spring.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tether {
    /// Global particle index (cell × particles per cell + local).
    pub particle: usize,
    /// Anchor point (µm).
    pub anchor: Point3<f64>,
    /// Spring stiffness (pN/µm): G V^{1/3}, the stiffness of the particle's own material cube.
    pub stiffness: f64,
}

/// Cells of a run and their physics.
pub struct CellSet {
    /// Shared reference cell.
    pub model: Arc<CellModel>,
    /// Material of every cell.
    pub material: MooneyRivlin,
    /// Particle positions of each cell (µm, unwrapped).
    pub positions: Vec<Vec<Point3<f64>>>,
    /// Elastic forces on.
    pub elasticity: bool,
    /// Net buoyancy force per cell along −y (pN).
    pub buoyancy: f64,
    /// Tethered particles.
    pub tethers: Vec<Tether>,
}

/// How many times each kind of work was done (a switched-off effect stays at zero).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Counters {
    /// Fluid solves (including those of stability measurements).
    pub fluid_solves: usize,
    /// Refactorizations of the fluid operator.
    pub factorizations: usize,
    /// Transfer matrices built.
    pub transfers: usize,
    /// Elastic force evaluations (all cells at once).
    pub solid_evaluations: usize,
    /// Neighbour searches of the aggregation force.
    pub neighbour_searches: usize,
    /// Stability measurements.
    pub stability_checks: usize,
}

/// Wall-clock seconds spent per part of the step (accumulated).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Breakdown {
    /// Fluid: assembly of the implicit term, refactorization, solves.
    pub fluid: f64,
    /// Transfer matrices, spreading and interpolation.
    pub transfer: f64,
    /// Elastic forces.
    pub solid: f64,
    /// Aggregation forces.
    pub aggregation: f64,
    /// Stability measurements.
    pub stability: f64,
}

/// What one step measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepReport {
    /// Time at the end of the step (s).
    pub time: f64,
    /// Effective viscosity of eq. 20 from the wall reactions (Pa·s).
    pub mu_eff: f64,
    /// Adhesion energy (aJ; negative when bound).
    pub adhesion_energy: f64,
    /// Elastic energy of all cells (aJ).
    pub elastic_energy: f64,
    /// Enclosed volume of each cell over its initial volume.
    pub relative_volumes: Vec<f64>,
    /// Centre of each cell (µm, unwrapped).
    pub centers: Vec<[f64; 3]>,
    /// Disc axis of each cell.
    pub axes: Vec<[f64; 3]>,
    /// Rigid angular velocity of each cell (1/s).
    pub spins: Vec<[f64; 3]>,
    /// Sub-steps taken (explicit mode; 1 otherwise).
    pub substeps: usize,
    /// Factor α of the implicit stiffness in use.
    pub stiffening: f64,
    /// Last measured λ_max(Δt B⁻¹ K_f) (stability number; < 2 is stable).
    pub stability_number: Option<f64>,
    /// Tube: flow rate through the inlet section (µm³/s).
    pub flow_rate: Option<f64>,
    /// Tube: radial average distance of the cell centres from the axis (µm, Fig. 20a).
    pub radial_distance: Option<f64>,
    /// Tube: cell-free layer thickness (µm, [`crate::geometry::cell_free_layer`]).
    pub cell_free_layer: Option<f64>,
}

/// A sheared box of plasma with immersed cells.
pub struct Simulation {
    /// The fluid.
    pub flow: StokesFlow,
    /// The flow domain.
    pub geometry: Geometry,
    /// Cells (`None`: plasma only).
    pub cells: Option<CellSet>,
    /// Aggregation (`None`: off).
    pub aggregation: Option<SurfaceInteraction<Morse>>,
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
    cloud: Option<FluidCloud>,
    elements_of: Vec<Vec<usize>>,
    element_volume: Vec<f64>,
    initial_volumes: Vec<f64>,
    alpha: f64,
    /// Rigid tie in use (resolved [`StiffeningForm`]).
    tied: bool,
    /// Row sums `d_p = Σ_q ‖K_pq‖_F` of the reference cell's elastic tangent (pN/µm):
    /// `vᵀ K v ≤ Σ_p d_p |v_p|²` (Cauchy–Schwarz), so the tie `α Δt d_p` bounds `Δt K` and the
    /// step is stable for α ≥ 1 (module docs).
    tie_stiffness: Vec<f64>,
    explicit_substeps: Option<usize>,
    last_lambda: Option<f64>,
    plain_field: Option<FlowField>,
    initial_surface: Vec<Vec<Point3<f64>>>,
    initial_centers: Vec<Point3<f64>>,
    last_fields: Option<StepFields>,
    /// The viscosity observable of plasma alone on this mesh (tube only; Pa·s).
    pub plasma_observable: Option<f64>,
}

/// The evolving state of a [`Simulation`]: everything a step reads that the set-up does not
/// rebuild. Restoring it into a simulation set up from the same scene continues the run exactly
/// (checkpoints; the last good state when a step fails).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimState {
    /// Time (s).
    pub time: f64,
    /// Steps taken.
    pub steps: usize,
    /// Current factor α of the implicit stiffness.
    pub stiffening: f64,
    /// Explicit sub-steps per step, once measured.
    pub explicit_substeps: Option<usize>,
    /// Last stability number.
    pub stability_number: Option<f64>,
    /// Particle positions of every cell (µm, unwrapped).
    pub positions: Vec<Vec<[f64; 3]>>,
    /// Initial guess of the next iterative fluid solve (the last solution's free unknowns).
    pub warm_start: Vec<f64>,
    /// Work counters.
    pub counters: Counters,
    /// Seconds per part.
    pub breakdown: Breakdown,
}

/// The fields of the last completed step, for output.
#[derive(Debug, Clone, PartialEq)]
pub struct StepFields {
    /// Fluid velocity at every mesh node (µm/s).
    pub velocity: Vec<[f64; 3]>,
    /// Pressure at every mesh node (Pa).
    pub pressure: Vec<f64>,
    /// Velocity of every particle, cell after cell (µm/s).
    pub particle_velocity: Vec<[f64; 3]>,
    /// Aggregation traction (eq. 15, pN/µm²) at every outer-surface vertex, cell after cell.
    pub tractions: Vec<[f64; 3]>,
}

/// Elastic forces and energy of one cell.
type CellForce = (Vec<Vector3<f64>>, f64);

/// What a sub-step measured: μ_eff, adhesion and elastic energy, spins.
struct Substep {
    mu: f64,
    flow_rate: Option<f64>,
    adhesion: f64,
    elastic: f64,
    spins: Vec<[f64; 3]>,
    fields: StepFields,
}

/// Forces of one configuration.
struct Forces {
    particles: Vec<[f64; 3]>,
    adhesion_energy: f64,
    elastic_energy: f64,
    tractions: Vec<[f64; 3]>,
}

impl Simulation {
    /// Sets up the box, the fluid operator, and the cells at `placements`.
    pub fn new(
        geometry: impl Into<Geometry>,
        cells: Option<CellSpec>,
        aggregation: Option<(Morse, f64)>,
        options: StepOptions,
        solver: &SolverOptions,
    ) -> Result<Self, CoreError> {
        let geometry = geometry.into();
        check_positive("time.dt_s", options.dt, "s")?;
        geometry.validate()?;
        check_positive("numerics.stiffening", options.stiffening, "dimensionless")?;
        let mesh = geometry.mesh()?;
        let bc = geometry.boundary_conditions();
        let params = FluidParams { viscosity: geometry.viscosity(), ..Default::default() };
        // with stiff cells the operator's contrast κ/μ ~ 1e7 puts the round-off floor of the
        // relative residual near 1e-9: FGMRES at 1e-10 then crawls (measured: 5000 iterations
        // short of 1e-10, 300 to 1e-8 with the rigid coarse space), so 1e-8 is the floor here
        let mut solver = solver.clone();
        if cells.as_ref().is_some_and(|c| !c.placements.is_empty()) {
            solver.rel_tol = solver.rel_tol.max(ITERATIVE_TOL_WITH_CELLS);
        }
        let flow = StokesFlow::new(mesh, bc, params, None, &solver)?;
        let mut sim = Self {
            flow,
            geometry,
            cells: None,
            aggregation: None,
            options,
            counters: Counters { factorizations: 1, ..Default::default() },
            breakdown: Breakdown::default(),
            time: 0.0,
            steps: 0,
            cloud: None,
            elements_of: Vec::new(),
            element_volume: Vec::new(),
            initial_volumes: Vec::new(),
            alpha: options.stiffening,
            tied: false,
            tie_stiffness: Vec::new(),
            explicit_substeps: None,
            last_lambda: None,
            plain_field: None,
            initial_surface: Vec::new(),
            initial_centers: Vec::new(),
            last_fields: None,
            plasma_observable: None,
        };
        if let Geometry::Tube(_) = sim.geometry {
            // eq. 23 carries the mesh's own error (polygonal section, discrete flow rate): measure
            // it once on plasma alone so that relative viscosities cancel it
            let f = sim.flow.solve(None)?;
            sim.counters.fluid_solves += 1;
            sim.plasma_observable = Some(sim.geometry.viscosity_observable(&sim.flow.disc, &f)?.0);
        }
        let Some(CellSpec { model, material, placements, elasticity, buoyancy, anchors }) =
            cells.filter(|c| !c.placements.is_empty())
        else {
            return Ok(sim);
        };
        let margin = SUPPORT_FACTOR * max_extent(&sim.flow.disc.mesh)[0];
        crate::cells::check_cells_fit(
            &model,
            &placements,
            &|p| sim.geometry.forbidden(p, margin),
            sim.geometry.periods(),
        )?;
        let mesh = &sim.flow.disc.mesh;
        let master = &sim.flow.disc.dofs.master;
        let positions: Vec<_> = placements.iter().map(|p| model.place(p)).collect();
        check_resolution(mesh, &positions, model.membrane.params.shape.radius, &sim.geometry)?;
        let cloud = FluidCloud::new(mesh, master, &sim.geometry.periodic_axes(), SUPPORT_FACTOR)?;
        let mut elements_of = vec![Vec::new(); mesh.n_nodes()];
        for e in 0..mesh.n_elements() {
            for &n in mesh.element(e) {
                elements_of[master[n]].push(e);
            }
        }
        for list in &mut elements_of {
            list.sort_unstable();
            list.dedup();
        }
        sim.element_volume = (0..mesh.n_elements())
            .map(|e| {
                let x: Vec<[f64; 3]> = mesh.element(e).iter().map(|&n| mesh.nodes[n]).collect();
                ifem_fluid::assembly::element_volume(mesh.kind, &x)
            })
            .collect();
        check_clear_of_walls(&sim.flow.disc, &cloud, &positions, &elements_of)?;
        sim.cloud = Some(cloud);
        sim.elements_of = elements_of;
        sim.initial_volumes = positions.iter().map(|x| model.enclosed_volume(x)).collect();
        sim.initial_surface = positions.iter().map(|x| model.surface_positions(x)).collect();
        sim.initial_centers = positions.iter().map(|x| model.center(x)).collect();
        let g = 2.0 * (material.c1 + material.c2);
        let n = model.n_nodes();
        let mut tethers = Vec::new();
        for (c, x) in positions.iter().enumerate() {
            let Some(depth) = anchors.get(c).copied().flatten() else { continue };
            if !(depth > 0.0 && depth.is_finite()) {
                return Err(CoreError::invalid(
                    &format!("cells.place[{c}].anchor_depth_um"),
                    format!("must be positive and finite (µm), got {depth}"),
                ));
            }
            let low = x.iter().map(|p| p.y).fold(f64::INFINITY, f64::min);
            for (i, p) in x.iter().enumerate() {
                if p.y < low + depth {
                    let k = g * model.membrane.volumes[i].cbrt();
                    tethers.push(Tether { particle: c * n + i, anchor: *p, stiffness: k });
                }
            }
        }
        let direct = sim.flow.linear_solver().is_direct();
        sim.tied = match sim.options.form {
            StiffeningForm::Auto => direct && elasticity,
            StiffeningForm::RigidTie if !direct => {
                return Err(CoreError::invalid(
                    "time.stiffening_form",
                    "rigid-tie needs the direct fluid solver; use element-viscosity with the iterative one",
                ));
            }
            StiffeningForm::RigidTie => elasticity,
            StiffeningForm::ElementViscosity => false,
        };
        if sim.tied {
            let tangent = model.solid.tangent(&material, &positions[0], Parallelism::Rayon)?;
            sim.tie_stiffness = (0..tangent.n_rows())
                .map(|i| (tangent.row_ptr[i]..tangent.row_ptr[i + 1]).map(|b| tangent.blocks[b].norm()).sum())
                .collect();
        }
        sim.cells = Some(CellSet { model, material, positions, elasticity, buoyancy, tethers });
        if let Some((morse, cutoff)) = aggregation {
            let opts = SurfaceForceOptions {
                cutoff,
                periodicity: sim.geometry.aggregation_periodicity(),
                parallel: true,
            };
            sim.aggregation = Some(SurfaceInteraction::new(morse, opts)?);
        }
        Ok(sim)
    }

    /// Number of cells.
    pub fn n_cells(&self) -> usize {
        self.cells.as_ref().map_or(0, |c| c.positions.len())
    }

    /// All particle positions, cell after cell.
    fn all_positions(&self) -> Vec<Point3<f64>> {
        self.cells.as_ref().map_or(Vec::new(), |c| c.positions.iter().flatten().copied().collect())
    }

    /// Forces on all particles at the current positions (pN).
    fn forces(&mut self) -> Result<Forces, CoreError> {
        let cells = self.cells.as_ref().expect("cells");
        let model = &cells.model;
        let n = model.n_nodes();
        let t0 = Instant::now();
        let mut elastic_energy = 0.0;
        let mut f: Vec<Vector3<f64>> = vec![Vector3::zeros(); n * cells.positions.len()];
        if cells.elasticity {
            let per_cell: Result<Vec<CellForce>, CoreError> = cells
                .positions
                .par_iter()
                .map(|x| {
                    let f = model.solid.elastic_force(&cells.material, x, Parallelism::Serial)?;
                    let e = model.solid.energy(&cells.material, x, Parallelism::Serial)?;
                    Ok((f, e))
                })
                .collect();
            let per_cell = per_cell?;
            self.counters.solid_evaluations += 1;
            elastic_energy = per_cell.iter().map(|(_, e)| e).sum();
            f = per_cell.into_iter().flat_map(|(f, _)| f).collect();
        }
        if cells.buoyancy != 0.0 {
            // the net buoyancy of each cell, shared by particle volume
            let vols = &model.membrane.volumes;
            let total: f64 = vols.iter().sum();
            for (i, fi) in f.iter_mut().enumerate() {
                fi.y -= cells.buoyancy * vols[i % n] / total;
            }
        }
        for t in &cells.tethers {
            let (c, i) = (t.particle / n, t.particle % n);
            let d = cells.positions[c][i] - t.anchor;
            f[t.particle] -= d * t.stiffness;
            elastic_energy += 0.5 * t.stiffness * d.norm_squared();
        }
        self.breakdown.solid += t0.elapsed().as_secs_f64();
        let mut adhesion_energy = 0.0;
        let mut tractions = Vec::new();
        if let Some(agg) = &self.aggregation {
            let t1 = Instant::now();
            let (points, areas, ids) = self.surface_arrays()?;
            let s = Surface::new(&points, &areas, &ids);
            let r = agg.compute(&s)?;
            self.counters.neighbour_searches += 1;
            adhesion_energy = r.energy;
            tractions = r.tractions;
            let ns = model.n_surface();
            for (c, chunk) in r.forces.chunks(ns).enumerate() {
                model.add_surface_forces(chunk, &mut f[c * n..(c + 1) * n]);
            }
            self.breakdown.aggregation += t1.elapsed().as_secs_f64();
        }
        if f.iter().any(|v| !v.iter().all(|c| c.is_finite())) {
            return Err(CoreError::Diverged {
                step: self.steps,
                time: self.time,
                cause: "non-finite solid force".into(),
            });
        }
        Ok(Forces {
            particles: f.iter().map(|v| [v.x, v.y, v.z]).collect(),
            adhesion_energy,
            elastic_energy,
            tractions,
        })
    }

    /// Surface points, areas and cell ids of all cells.
    #[allow(clippy::type_complexity)]
    fn surface_arrays(&self) -> Result<(Vec<[f64; 3]>, Vec<f64>, Vec<usize>), CoreError> {
        let cells = self.cells.as_ref().expect("cells");
        let model = &cells.model;
        let mut points = Vec::new();
        let mut areas = Vec::new();
        let mut ids = Vec::new();
        for (c, x) in cells.positions.iter().enumerate() {
            let s = model.surface_positions(x);
            let (_, a) = model.membrane.surface_normals_and_areas(&s)?;
            points.extend(s.iter().map(|p| [p.x, p.y, p.z]));
            areas.extend(a);
            ids.extend(std::iter::repeat_n(c, s.len()));
        }
        Ok((points, areas, ids))
    }

    /// Nodal loads over all mesh nodes from values on the masters.
    fn pad(&self, b: Vec<[f64; 3]>) -> Vec<[f64; 3]> {
        let mut loads = b;
        loads.resize(self.flow.disc.mesh.n_nodes(), [0.0; 3]);
        loads
    }

    /// The implicit stiffness κ_e = α Δt G ψ_e (Pa·s) on the elements the particles talk to.
    fn stiffening(&self, t: &Transfer, dt: f64) -> Vec<(usize, f64)> {
        let cells = self.cells.as_ref().expect("cells");
        if !cells.elasticity {
            return Vec::new();
        }
        let g = 2.0 * (cells.material.c1 + cells.material.c2);
        let vols = &cells.model.membrane.volumes;
        let n = vols.len();
        let mut acc = vec![0.0; self.element_volume.len()];
        for i in 0..t.w.rows() {
            let row = t.w.outer_view(i).expect("row");
            let total: f64 = row.iter().map(|(_, w)| w.abs()).sum();
            if total == 0.0 {
                continue;
            }
            let share = self.alpha * dt * g * vols[i % n] / total;
            for (j, &w) in row.iter() {
                let els = &self.elements_of[j];
                let c = share * w.abs() / els.len() as f64;
                for &e in els {
                    acc[e] += c;
                }
            }
        }
        acc.iter()
            .enumerate()
            .filter(|(_, k)| **k > 0.0)
            .map(|(e, k)| (e, k / self.element_volume[e]))
            .collect()
    }

    /// The implicit drag of the tethers, `β_J = α h Σ_I k_I S_I |w_IJ|` (S_I = Σ_J |w_IJ|), which
    /// bounds the tethers' stiffness seen by the fluid, `h Wᵀ k W ≤ diag β` (Cauchy–Schwarz).
    fn tether_drag(&self, t: &Transfer, h: f64) -> Vec<(usize, f64)> {
        let cells = self.cells.as_ref().expect("cells");
        let mut beta = std::collections::BTreeMap::new();
        for tether in &cells.tethers {
            let row = t.w.outer_view(tether.particle).expect("row");
            let s: f64 = row.iter().map(|(_, w)| w.abs()).sum();
            for (j, &w) in row.iter() {
                *beta.entry(j).or_insert(0.0) += self.alpha * h * tether.stiffness * s * w.abs();
            }
        }
        beta.into_iter().collect()
    }

    /// The stiff region of every cell as a rigid group for the iterative solver's coarse space:
    /// all nodes of the elements that get the cell's implicit stiffness, with positions taken as
    /// minimum images about the cell centre (continuous across periodic faces).
    fn rigid_groups(&self, t: &Transfer) -> Vec<RigidGroup> {
        let Some(cells) = self.cells.as_ref() else { return Vec::new() };
        if self.flow.linear_solver().is_direct() {
            return Vec::new();
        }
        let mesh = &self.flow.disc.mesh;
        let master = &self.flow.disc.dofs.master;
        let n = cells.model.n_nodes();

        cells
            .positions
            .iter()
            .enumerate()
            .map(|(c, x)| {
                let centre = cells.model.center(x);
                let mut elements: Vec<usize> = (c * n..(c + 1) * n)
                    .flat_map(|i| t.w.outer_view(i).expect("row").indices().to_vec())
                    .flat_map(|j| self.elements_of[j].iter().copied())
                    .collect();
                elements.sort_unstable();
                elements.dedup();
                let mut nodes: Vec<usize> =
                    elements.iter().flat_map(|&e| mesh.element(e).iter().map(|&v| master[v])).collect();
                nodes.sort_unstable();
                nodes.dedup();
                let positions = nodes
                    .iter()
                    .map(|&j| {
                        let p = centre + self.geometry.minimum_image(Point3::from(mesh.nodes[j]) - centre);
                        [p.x, p.y, p.z]
                    })
                    .collect();
                RigidGroup { nodes, positions }
            })
            .collect()
    }

    /// The rigid tie of a step of length `h`: every particle to its cell's rigid motion about
    /// the cell centre, stiffness `k_p = α h d_p`.
    fn rigid_tie(&self, t: &Transfer, h: f64) -> RigidTie {
        let cells = self.cells.as_ref().expect("cells");
        let n = cells.model.n_nodes();
        let mut points = Vec::with_capacity(n * cells.positions.len());
        for (c, x) in cells.positions.iter().enumerate() {
            let centre = cells.model.center(x);
            for (i, p) in x.iter().enumerate() {
                let r = p - centre;
                let row = t.w.outer_view(c * n + i).expect("row");
                points.push(TiePoint {
                    body: c,
                    arm: [r.x, r.y, r.z],
                    stiffness: self.alpha * h * self.tie_stiffness[i],
                    weights: row.iter().map(|(j, &w)| (j, w)).collect(),
                });
            }
        }
        RigidTie { bodies: cells.positions.len(), points }
    }

    /// Sets the implicit terms of a step of length `h` at transfer `t`.
    fn set_implicit_terms(&mut self, t: &Transfer, h: f64) -> Result<(), CoreError> {
        let drag = self.tether_drag(t, h);
        if self.tied {
            let tie = self.rigid_tie(t, h);
            self.flow.set_added_terms_tied(&drag, &tie)?;
            self.counters.factorizations += 1;
            return Ok(());
        }
        let kappa = self.stiffening(t, h);
        let groups = self.rigid_groups(t);
        self.flow.set_added_terms_with_groups(&kappa, &drag, &groups)?;
        self.counters.factorizations += 1;
        Ok(())
    }

    /// Fluid velocity of a solve, on the masters.
    fn master_velocity(&self, f: &FlowField) -> Vec<[f64; 3]> {
        let n = self
            .cloud
            .as_ref()
            .map_or(0, |_| self.flow.disc.dofs.master.iter().copied().max().map_or(0, |m| m + 1));
        f.velocity[..n].to_vec()
    }

    /// λ_max(h B⁻¹ K_f), `K_f = Wᵀ (K_el − Sᵀ J_agg S) W`, by power iteration with the current
    /// fluid operator `B` (one solve per iteration).
    fn stiff_spectral_radius(&mut self, t: &Transfer, h: f64) -> Result<f64, CoreError> {
        let t0 = Instant::now();
        let cells = self.cells.as_ref().expect("cells");
        let model = cells.model.clone();
        let n = model.n_nodes();
        let tangents: Result<Vec<_>, CoreError> = if cells.elasticity {
            cells
                .positions
                .par_iter()
                .map(|x| Ok(model.solid.tangent(&cells.material, x, Parallelism::Serial)?))
                .collect()
        } else {
            Ok(Vec::new())
        };
        let tangents = tangents?;
        let jac = match &self.aggregation {
            Some(agg) => {
                let (points, areas, ids) = self.surface_arrays()?;
                self.counters.neighbour_searches += 1;
                Some(agg.jacobian(&Surface::new(&points, &areas, &ids))?)
            }
            None => None,
        };
        let background = self.flow.solve(None)?;
        self.counters.fluid_solves += 1;
        let u0 = self.master_velocity(&background);
        let nm = u0.len();
        // deterministic start vector with all components
        let mut v: Vec<[f64; 3]> = (0..nm)
            .map(|j| {
                let s = (j as f64 * 0.618_033_988_75).fract();
                [s - 0.5, (s * 7.0).fract() - 0.5, (s * 13.0).fract() - 0.5]
            })
            .collect();
        let norm = |v: &[[f64; 3]]| v.iter().flatten().map(|a| a * a).sum::<f64>().sqrt();
        let mut lambda = 0.0;
        for _ in 0..self.options.power_iterations {
            let nv = norm(&v);
            if nv == 0.0 {
                break;
            }
            let s = t.interpolate(&v)?;
            let mut k = vec![[0.0; 3]; s.len()];
            for (c, tan) in tangents.iter().enumerate() {
                let sc: Vec<Vector3<f64>> = s[c * n..(c + 1) * n].iter().map(|a| Vector3::from(*a)).collect();
                let kc = tan.mul_vec(&sc)?;
                for (i, kv) in kc.iter().enumerate() {
                    k[c * n + i] = [kv.x, kv.y, kv.z];
                }
            }
            for tether in &cells.tethers {
                for d in 0..3 {
                    k[tether.particle][d] += tether.stiffness * s[tether.particle][d];
                }
            }
            if let Some(jac) = &jac {
                // −Sᵀ J S s
                let ss: Vec<[f64; 3]> = cells
                    .positions
                    .iter()
                    .enumerate()
                    .flat_map(|(c, _)| {
                        let sc: Vec<Point3<f64>> =
                            s[c * n..(c + 1) * n].iter().map(|a| Point3::from(*a)).collect();
                        model.surface_positions(&sc).into_iter().map(|p| [p.x, p.y, p.z])
                    })
                    .collect();
                let js = jac.apply(&ss)?;
                let ns = model.n_surface();
                let mut kv: Vec<Vector3<f64>> = vec![Vector3::zeros(); s.len()];
                for (c, chunk) in js.chunks(ns).enumerate() {
                    let neg: Vec<[f64; 3]> = chunk.iter().map(|a| [-a[0], -a[1], -a[2]]).collect();
                    model.add_surface_forces(&neg, &mut kv[c * n..(c + 1) * n]);
                }
                for (a, b) in k.iter_mut().zip(&kv) {
                    for d in 0..3 {
                        a[d] += b[d];
                    }
                }
            }
            // F = −K s is the force increment; the response velocity is B⁻¹ Wᵀ(K s) up to sign
            let b = self.pad(t.spread(&k)?);
            let f = self.flow.solve(Some(&b))?;
            self.counters.fluid_solves += 1;
            let u = self.master_velocity(&f);
            let w: Vec<[f64; 3]> = u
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
        self.counters.stability_checks += 1;
        self.breakdown.stability += t0.elapsed().as_secs_f64();
        Ok(lambda)
    }

    /// The stability number λ_max(Δt B⁻¹ K_f) at the current state and operator.
    pub fn stability_number(&mut self) -> Result<f64, CoreError> {
        let x = self.all_positions();
        let t = self.cloud.as_ref().expect("cells").transfer(&x)?;
        if self.options.integrator == Integrator::SemiImplicit {
            self.set_implicit_terms(&t, self.options.dt)?;
        }
        self.stiff_spectral_radius(&t, self.options.dt)
    }

    /// Why a step can blow up, when the last stability number says it must.
    fn unstable(&self) -> Option<String> {
        self.last_lambda.filter(|l| *l >= 2.0).map(|l| {
            format!(
                "the coupling is unstable (stability number {l:.3} ≥ 2 at α = {:.3}); raise time.stiffening or leave adapt_stiffening on",
                self.alpha
            )
        })
    }

    /// Advances one step of Δt (explicit mode: in sub-steps).
    pub fn step(&mut self) -> Result<StepReport, CoreError> {
        if self.cells.is_none() {
            let t0 = Instant::now();
            if self.plain_field.is_none() {
                self.plain_field = Some(self.flow.solve(None)?);
                self.counters.fluid_solves += 1;
            }
            self.breakdown.fluid += t0.elapsed().as_secs_f64();
            self.time += self.options.dt;
            self.steps += 1;
            let f = self.plain_field.as_ref().expect("solved");
            let (mu, q) = self.mu_eff(f)?;
            self.last_fields = Some(StepFields {
                velocity: f.velocity.clone(),
                pressure: f.pressure.clone(),
                particle_velocity: Vec::new(),
                tractions: Vec::new(),
            });
            return Ok(self.report(mu, q, 0.0, 0.0, Vec::new(), 1));
        }
        let dt = self.options.dt;
        let check_due = self.steps % self.options.stability_check_every.max(1) == 0;
        let (substeps, h) = match self.options.integrator {
            Integrator::SemiImplicit => (1, dt),
            Integrator::Explicit => {
                if check_due || self.explicit_substeps.is_none() {
                    let x = self.all_positions();
                    let t = self.cloud.as_ref().expect("cells").transfer(&x)?;
                    self.counters.transfers += 1;
                    let lambda1 = self.stiff_spectral_radius(&t, 1.0)?;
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
                    self.explicit_substeps = Some(m as usize);
                    self.last_lambda = Some(dt / m * lambda1);
                }
                let m = self.explicit_substeps.expect("set");
                (m, dt / m as f64)
            }
        };
        let mut last = None;
        for _ in 0..substeps {
            last = Some(self.substep(h, check_due).map_err(|e| match (&e, self.unstable()) {
                // a cell torn inside out by an unstable step: say why
                (CoreError::Rkpm(_), Some(why)) => CoreError::Diverged {
                    step: self.steps + 1,
                    time: self.time,
                    cause: format!("{e}: {why}"),
                },
                _ => e,
            })?);
        }
        let Substep { mu, flow_rate, adhesion, elastic, spins, fields } =
            last.expect("at least one sub-step");
        self.time += dt;
        self.steps += 1;
        let report = self.report(mu, flow_rate, adhesion, elastic, spins, substeps);
        if let Some((c, v)) = report
            .relative_volumes
            .iter()
            .enumerate()
            .find(|(_, v)| (*v - 1.0).abs() > self.options.max_volume_drift)
        {
            return Err(CoreError::Diverged {
                step: self.steps,
                time: self.time,
                cause: format!(
                    "cell {c} changed its volume by {:+.2} % (bound {} %): {}",
                    100.0 * (v - 1.0),
                    100.0 * self.options.max_volume_drift,
                    self.unstable().unwrap_or_else(|| "a cell closer to a wall or another cell than the transfer support (1.6 fluid elements) is torn by the flow there; refine the mesh or move the cell".into())
                ),
            });
        }
        if let (Geometry::Tube(t), Some(cells)) = (self.geometry, &self.cells) {
            if t.drive == TubeDrive::Inflow {
                let margin = SUPPORT_FACTOR * max_extent(&self.flow.disc.mesh)[0];
                for (c, x) in cells.positions.iter().enumerate() {
                    if let Some(why) = cells
                        .model
                        .surface_positions(x)
                        .iter()
                        .find_map(|p| self.geometry.forbidden(p, margin))
                    {
                        return Err(CoreError::LeftDomain {
                            step: self.steps,
                            time: self.time,
                            cell: c,
                            reason: why,
                        });
                    }
                }
            }
        }
        self.last_fields = Some(fields);
        Ok(report)
    }

    /// The fields of the last completed step (`None` before the first step after set-up or a
    /// restore from a checkpoint).
    pub fn last_fields(&self) -> Option<&StepFields> {
        self.last_fields.as_ref()
    }

    /// Every cell's centre at set-up (µm).
    pub fn initial_centers(&self) -> &[Point3<f64>] {
        &self.initial_centers
    }

    /// Every cell's outer-surface vertices at set-up (µm), for displacements.
    pub fn initial_surfaces(&self) -> &[Vec<Point3<f64>>] {
        &self.initial_surface
    }

    /// The evolving state (see [`SimState`]).
    pub fn state(&self) -> SimState {
        SimState {
            time: self.time,
            steps: self.steps,
            stiffening: self.alpha,
            explicit_substeps: self.explicit_substeps,
            stability_number: self.last_lambda,
            positions: self
                .cells
                .as_ref()
                .map(|c| c.positions.iter().map(|x| x.iter().map(|p| [p.x, p.y, p.z]).collect()).collect())
                .unwrap_or_default(),
            warm_start: self.flow.warm_start().to_vec(),
            counters: self.counters,
            breakdown: self.breakdown,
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
        if let Some(cells) = self.cells.as_mut() {
            let n = cells.model.n_nodes();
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
            for (dst, src) in cells.positions.iter_mut().zip(&s.positions) {
                for (p, q) in dst.iter_mut().zip(src) {
                    *p = Point3::from(*q);
                }
            }
        }
        self.flow.set_warm_start(&s.warm_start)?;
        self.time = s.time;
        self.steps = s.steps;
        self.alpha = s.stiffening;
        self.explicit_substeps = s.explicit_substeps;
        self.last_lambda = s.stability_number;
        self.counters = s.counters;
        self.breakdown = s.breakdown;
        Ok(())
    }

    /// One coupled update of length `h`.
    fn substep(&mut self, h: f64, check_due: bool) -> Result<Substep, CoreError> {
        let x = self.all_positions();
        let t0 = Instant::now();
        let t = self.cloud.as_ref().expect("cells").transfer(&x)?;
        self.counters.transfers += 1;
        self.breakdown.transfer += t0.elapsed().as_secs_f64();
        let forces = self.forces()?;
        let t1 = Instant::now();
        let loads = self.pad(t.spread(&forces.particles)?);
        self.breakdown.transfer += t1.elapsed().as_secs_f64();
        let stiff = self.cells.as_ref().is_some_and(|c| c.elasticity || !c.tethers.is_empty());
        if self.options.integrator == Integrator::SemiImplicit && stiff {
            let t2 = Instant::now();
            self.set_implicit_terms(&t, h)?;
            self.breakdown.fluid += t2.elapsed().as_secs_f64();
            if check_due {
                let mut previous: Option<(f64, f64)> = None;
                for _ in 0..6 {
                    let lambda = self.stiff_spectral_radius(&t, h)?;
                    if let Some((alpha, before)) = previous {
                        if lambda > 0.8 * before {
                            // raising α did not help: the mode is not the cells' elasticity (the
                            // aggregation between cells, which no per-cell stiffness touches);
                            // keep the smaller α, whose operator is better conditioned
                            self.alpha = alpha;
                            self.set_implicit_terms(&t, h)?;
                            self.last_lambda = Some(before);
                            break;
                        }
                    }
                    self.last_lambda = Some(lambda);
                    if lambda <= 1.0 || !self.options.adapt_stiffening {
                        break;
                    }
                    previous = Some((self.alpha, lambda));
                    self.alpha *= 1.5 * lambda;
                    let t3 = Instant::now();
                    self.set_implicit_terms(&t, h)?;
                    self.breakdown.fluid += t3.elapsed().as_secs_f64();
                }
                if let Some(l) = self.last_lambda.filter(|l| *l >= 2.0) {
                    return Err(CoreError::Diverged {
                        step: self.steps + 1,
                        time: self.time,
                        cause: format!(
                            "the coupling is unstable at dt = {h} s (stability number {l:.3} ≥ 2 at α = {:.3}, and raising α does not lower it: the aggregation between cells is too stiff for this step); reduce time.dt_s",
                            self.alpha
                        ),
                    });
                }
            }
        }
        let t4 = Instant::now();
        let field = self.flow.solve(Some(&loads))?;
        self.counters.fluid_solves += 1;
        self.breakdown.fluid += t4.elapsed().as_secs_f64();
        let t5 = Instant::now();
        let v = t.interpolate(&self.master_velocity(&field))?;
        self.breakdown.transfer += t5.elapsed().as_secs_f64();
        let (mu, flow_rate) = self.mu_eff(&field)?;
        let cells = self.cells.as_mut().expect("cells");
        let n = cells.model.n_nodes();
        let mut spins = Vec::with_capacity(cells.positions.len());
        for (c, xc) in cells.positions.iter_mut().enumerate() {
            let vc = &v[c * n..(c + 1) * n];
            let w = move_particles(&cells.model, xc, vc, h);
            spins.push([w.x, w.y, w.z]);
        }
        if cells.positions.iter().flatten().any(|p| !p.iter().all(|c| c.is_finite())) || !mu.is_finite() {
            return Err(CoreError::Diverged {
                step: self.steps,
                time: self.time,
                cause: "non-finite particle position or wall force".into(),
            });
        }
        let fields = StepFields {
            velocity: field.velocity,
            pressure: field.pressure,
            particle_velocity: v,
            tractions: forces.tractions,
        };
        Ok(Substep {
            mu,
            flow_rate,
            adhesion: forces.adhesion_energy,
            elastic: forces.elastic_energy,
            spins,
            fields,
        })
    }

    /// The viscosity observable and the flow rate (tube) of a solved field.
    fn mu_eff(&self, f: &FlowField) -> Result<(f64, Option<f64>), CoreError> {
        self.geometry.viscosity_observable(&self.flow.disc, f)
    }

    fn report(
        &self,
        mu_eff: f64,
        flow_rate: Option<f64>,
        adhesion_energy: f64,
        elastic_energy: f64,
        spins: Vec<[f64; 3]>,
        substeps: usize,
    ) -> StepReport {
        let (mut relative_volumes, mut centers, mut axes) = (Vec::new(), Vec::new(), Vec::new());
        let (mut radial_distance, mut cell_free) = (None, None);
        if let Some(cells) = &self.cells {
            let mut points = Vec::new();
            let mut c_pts = Vec::new();
            for (x, v0) in cells.positions.iter().zip(&self.initial_volumes) {
                relative_volumes.push(cells.model.enclosed_volume(x) / v0);
                let c = cells.model.center(x);
                centers.push([c.x, c.y, c.z]);
                c_pts.push(c);
                let a = cells.model.axis(x);
                axes.push([a.x, a.y, a.z]);
                if let Geometry::Tube(_) = self.geometry {
                    points.extend(cells.model.surface_positions(x));
                }
            }
            if let Geometry::Tube(t) = self.geometry {
                radial_distance = Some(radial_average_distance(&c_pts));
                cell_free = cell_free_layer(&points, t.radius(), t.length, 1.0);
            }
        }
        StepReport {
            time: self.time,
            mu_eff,
            adhesion_energy,
            elastic_energy,
            relative_volumes,
            centers,
            axes,
            spins,
            substeps,
            stiffening: self.alpha,
            stability_number: self.last_lambda,
            flow_rate,
            radial_distance,
            cell_free_layer: cell_free,
        }
    }

    /// The total force the current configuration's particles exert, and the total load it puts on
    /// the fluid (pN): equal, since spreading is the adjoint of interpolation.
    pub fn force_balance(&mut self) -> Result<([f64; 3], [f64; 3]), CoreError> {
        let x = self.all_positions();
        let t = self.cloud.as_ref().expect("cells").transfer(&x)?;
        let f = self.forces()?;
        let b = t.spread(&f.particles)?;
        let sum = |v: &[[f64; 3]]| {
            v.iter().fold([0.0; 3], |mut s, a| {
                for d in 0..3 {
                    s[d] += a[d];
                }
                s
            })
        };
        Ok((sum(&f.particles), sum(&b)))
    }
}

/// Moves a cell's particles with velocities `v` over `h` (eq. 18 integrated in time) and returns
/// the cell's rigid angular velocity. The velocity is split into the least-squares rigid part
/// `V + ω × (x − c)` and the rest; the rigid part is applied exactly (rotation by `|ω| h` about
/// `ω`), the rest by forward Euler. A plain Euler update `x += h v` would stretch a rotating cell
/// by `(1 + (ω h)²)` in area per step — at ω = 1 1/s and h = 20 ms a 0.9 % volume gain in
/// 40 steps, measured before this split.
pub fn move_particles(model: &CellModel, x: &mut [Point3<f64>], v: &[[f64; 3]], h: f64) -> Vector3<f64> {
    let c = model.center(x);
    let w = model.angular_velocity(x, v);
    let vols = &model.membrane.volumes;
    let total: f64 = vols.iter().sum();
    let vc: Vector3<f64> =
        v.iter().zip(vols).map(|(a, m)| Vector3::from(*a) * *m).sum::<Vector3<f64>>() / total;
    let rot = nalgebra::Rotation3::new(w * h);
    for (p, vi) in x.iter_mut().zip(v) {
        let r = *p - c;
        let deformation = Vector3::from(*vi) - vc - w.cross(&r);
        *p = c + vc * h + rot * r + deformation * h;
    }
    w
}

/// Refuses a mesh too coarse for the transfer kernel: the support (1.6 × the local element
/// extent, [`SUPPORT_FACTOR`]) of the fluid nodes inside any cell's bounding box must not exceed
/// the cell radius along any axis, else the delta function (eqs. 18–19) smears a cell's forces
/// over more than the cell and interpolates a velocity averaged over a region larger than it.
pub fn check_resolution(
    mesh: &ifem_fluid::mesh::Mesh,
    cells: &[Vec<Point3<f64>>],
    radius: f64,
    geometry: &Geometry,
) -> Result<(), CoreError> {
    let extent = node_extents(mesh);
    for (c, x) in cells.iter().enumerate() {
        let (lo, hi) = x
            .iter()
            .fold((Vector3::repeat(f64::INFINITY), Vector3::repeat(f64::NEG_INFINITY)), |(lo, hi), p| {
                (lo.inf(&p.coords), hi.sup(&p.coords))
            });
        let (mid, half) = ((lo + hi) * 0.5, (hi - lo) * 0.5);
        let mut support = Vector3::<f64>::zeros();
        for (n, p) in mesh.nodes.iter().enumerate() {
            let d = geometry.minimum_image(Vector3::from(*p) - mid);
            if (0..3).all(|k| d[k].abs() <= half[k]) {
                support = support.sup(&(extent[n] * SUPPORT_FACTOR));
            }
        }
        if let Some(k) = (0..3).find(|&k| support[k] > radius) {
            let h = support[k] / SUPPORT_FACTOR;
            return Err(CoreError::invalid(
                "domain.elements",
                format!(
                    "mesh too coarse for the transfer kernel at cell {c}: its support along {} is {:.3} µm ({SUPPORT_FACTOR} × the local element size {h:.3} µm), more than the cell radius {radius} µm; refine the mesh to elements of at most {:.3} µm there",
                    ["x", "y", "z"][k],
                    support[k],
                    radius / SUPPORT_FACTOR
                ),
            ));
        }
    }
    Ok(())
}

/// The largest element extent along each axis over the mesh (µm).
fn max_extent(mesh: &ifem_fluid::mesh::Mesh) -> Vector3<f64> {
    node_extents(mesh).iter().fold(Vector3::zeros(), |m, e| m.sup(e))
}

/// Refuses a cell whose stiffened region touches a wall: the implicit stiffness goes on every
/// element around a node the cell's particles interpolate from, and if such an element has a
/// node of prescribed velocity (a no-slip or moving wall, an inlet) the wall holds the whole cell
/// — measured: three discs 2 µm from a tube wall moved at 0.2 µm/s in a 10 µm/s flow, and the
/// blocked flow leaked through the pressure stabilization. A cell needs about 2.6 local element
/// sizes (transfer support 1.6 + one element) of clearance: refine the mesh near the wall or move
/// the cell.
fn check_clear_of_walls(
    disc: &ifem_fluid::problem::Discretization,
    cloud: &FluidCloud,
    cells: &[Vec<Point3<f64>>],
    elements_of: &[Vec<usize>],
) -> Result<(), CoreError> {
    use ifem_fluid::dofmap::Dof;
    let held = |n: usize| (0..3).all(|c| matches!(disc.dofs.dof(n, c), Dof::Fixed(_)));
    for (c, x) in cells.iter().enumerate() {
        let t = cloud.transfer(x)?;
        for i in 0..t.w.rows() {
            let row = t.w.outer_view(i).expect("row");
            for &j in row.indices() {
                let wall = elements_of[j]
                    .iter()
                    .flat_map(|&e| disc.mesh.element(e).iter().copied())
                    .find(|&n| held(n));
                if let Some(n) = wall {
                    let (p, q) = (x[i], disc.mesh.nodes[n]);
                    return Err(CoreError::invalid(
                        &format!("cells[{c}]"),
                        format!(
                            "cell {c} is too close to a wall for this mesh: its particle at ({:.3}, {:.3}, {:.3}) µm stiffens an element with the wall node ({:.3}, {:.3}, {:.3}) µm, so the wall would hold the cell; keep about 2.6 local element sizes between cell and wall (move the cell or refine the mesh near the wall)",
                            p.x, p.y, p.z, q[0], q[1], q[2]
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}
