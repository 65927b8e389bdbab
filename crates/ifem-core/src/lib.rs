//! The immersed finite element coupling of ifem-blood (paper §2.3): the delta-function transfer
//! between cell particles and plasma nodes ([`transfer`], eqs. 18–19), the cells of a run
//! ([`cells`]), the coupled step with its semi-implicit treatment of the stiff elastic forces
//! ([`coupling`], eqs. 12–17), the flow domains ([`geometry`]), scene files ([`scene`]), effects
//! and dimensionless numbers ([`effects`]), runs with their observables ([`run`]), outputs
//! ([`output`]) and checkpoints ([`checkpoint`]).
//!
//! # How a step flows
//!
//! 1. **Scene → set-up.** A [`scene::Scene`] (TOML, `scene/`) gives the region (`[domain]` or
//!    `[tube]`), the plasma, the time stepping, the cells and the aggregation; [`run::Run::new`]
//!    (`run.rs`) resolves the effects (`effects.rs`) and builds a [`coupling::Simulation`]
//!    (`coupling/mod.rs`): the [`geometry::Geometry`] and its mesh and boundary conditions
//!    (`geometry.rs`), the Stokes operator prepared once ([`ifem_fluid::StokesFlow`]), the cells
//!    placed and checked ([`cells::CellSet`], `cells/`; `coupling/admission.rs`: resolution, wall
//!    clearance), the transfer's search structure (`transfer.rs`) and the implicit term resolved
//!    ([`coupling::Implicit`], `coupling/implicit.rs`).
//! 2. **One step** ([`coupling::Simulation::step`], `coupling/step.rs`): forces at the
//!    particles (elastic eq. 14, tethers, buoyancy, aggregation eq. 15: `cells/set.rs`) →
//!    spread to the fluid nodes with `Wᵀ` (eq. 19, `transfer.rs`) → the implicit term `K̃` for the
//!    step (`coupling/implicit.rs`), its stability measured and α raised when due
//!    (`coupling/stability.rs`) → the Stokes solve (eqs. 16–17, `ifem-fluid`) → the velocity
//!    interpolated at the particles with `W` (eq. 18) → the particles moved, rigid part exactly
//!    (`cells/set.rs`).
//! 3. **Observables** ([`coupling::StepReport`], `coupling/record.rs`): the viscosity observable
//!    of the region (µ_eff of eq. 20 or µ_app of eq. 23, `geometry.rs`), energies, volumes,
//!    centres, axes, spins, the tube's radial distance and cell-free layer.
//! 4. **Outputs** ([`run::Run::step`], `run.rs`): the CSV row, ParaView frames
//!    (`output/fields.rs`, `output/vtk.rs`), checkpoints (`checkpoint.rs`); at the end the plots
//!    (`output/plot.rs`) and the summary. A failed step restores and writes the last good state.
//!
//! A scene in a few lines (plasma only here, so µ_eff is the plasma viscosity):
//!
//! ```
//! use ifem_core::{run::Run, scene::Scene};
//! let scene = Scene::from_toml("[domain]\nelements = [8, 6, 3]\n[time]\ndt_s = 0.01\nend_s = 0.02").unwrap();
//! let mut run = Run::new(scene, None, &Default::default()).unwrap();
//! while !run.finished() {
//!     run.step().unwrap();
//! }
//! assert!((run.summary().mu_eff_pa_s / 1e-3 - 1.0).abs() < 1e-9);
//! ```
//!
//! The transfer on its own:
//!
//! ```
//! use ifem_core::transfer::{FluidCloud, PeriodicAxis};
//! use ifem_fluid::dofmap::DofMap;
//! use ifem_fluid::{BoundaryConditions, BoxMesh};
//! use nalgebra::Point3;
//!
//! let mesh = BoxMesh::centered([32.0, 20.0, 10.0], [8, 6, 3]).unwrap().build();
//! let dofs = DofMap::new(&mesh, &BoundaryConditions::couette_box(5.0, [16.0, 0.0, 0.0])).unwrap();
//! let periodic = [PeriodicAxis { axis: 0, lo: 0.0, length: 32.0 }, PeriodicAxis { axis: 2, lo: -5.0, length: 10.0 }];
//! let cloud = FluidCloud::new(&mesh, &dofs.master, &periodic, 1.6).unwrap();
//! // a particle beyond the periodic seam, and a unit force on it
//! let t = cloud.transfer(&[Point3::new(33.0, 1.0, 4.9)]).unwrap();
//! let b = t.spread(&[[1.0, 0.0, 0.0]]).unwrap();
//! let total: f64 = b.iter().map(|f| f[0]).sum();
//! assert!((total - 1.0).abs() < 1e-12); // spreading conserves the force
//! ```

#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

pub mod cells;
pub mod checkpoint;
pub mod coupling;
pub mod effects;
pub mod geometry;
pub mod output;
pub mod run;
pub mod scene;
pub mod transfer;

use thiserror::Error;

/// Errors of the coupling.
#[derive(Debug, Error)]
pub enum CoreError {
    /// A parameter or input is out of range.
    #[error("invalid `{field}`: {reason}")]
    Invalid {
        /// The field.
        field: String,
        /// Why.
        reason: String,
    },
    /// The RK approximation or the solid failed (too few nodes in a support, inverted element, ...).
    #[error("RKPM: {0}")]
    Rkpm(#[from] ifem_rkpm::RkpmError),
    /// The fluid failed (mesh, conditions, linear solver).
    #[error("fluid: {0}")]
    Fluid(#[from] ifem_fluid::FluidError),
    /// The aggregation force failed (coincident nodes, cutoff too large for the box, ...).
    #[error("aggregation: {0}")]
    Aggregation(#[from] ifem_aggregation::AggregationError),
    /// The explicit step would need more sub-steps than allowed.
    #[error(
        "explicit coupling: the stable step is {stable:.3e} s, so dt = {dt:.3e} s needs {substeps:.3e} sub-steps \
         (more than max_substeps = {max}); use integrator = \"semi-implicit\" or a smaller dt"
    )]
    ExplicitStepTooLarge {
        /// Requested step (s).
        dt: f64,
        /// Measured stable step (s).
        stable: f64,
        /// Sub-steps needed.
        substeps: f64,
        /// Allowed sub-steps.
        max: usize,
    },
    /// A file could not be written or read.
    #[error("{path}: {reason}")]
    Io {
        /// The file or directory.
        path: String,
        /// The system's reason.
        reason: String,
    },
    /// The mesh is too coarse for the transfer kernel at a cell: the support (1.6 × the local
    /// element extent) exceeds the cell radius, so the delta function (eqs. 18–19) would smear
    /// the cell's forces over more than the cell.
    #[error(
        "invalid `{field}`: mesh too coarse for the transfer kernel at cell {cell}: its support along {axis} is {support:.3} µm ({factor} × the local element size {element:.3} µm), more than the cell radius {radius} µm; refine the mesh to elements of at most {needed:.3} µm there"
    )]
    MeshTooCoarse {
        /// The scene field that sets the mesh.
        field: &'static str,
        /// The cell.
        cell: usize,
        /// The axis (`x`, `y` or `z`).
        axis: char,
        /// The kernel support along that axis (µm).
        support: f64,
        /// Support over element size.
        factor: f64,
        /// The local element size (µm).
        element: f64,
        /// The cell radius (µm).
        radius: f64,
        /// The largest element size that fits (µm).
        needed: f64,
    },
    /// A cell whose stiffened region (or, where `B = A`, whose transfer support)
    /// reaches a node of prescribed velocity: the wall would hold the cell, or take its forces.
    #[error(
        "invalid `cells[{cell}]`: cell {cell} is too close to a wall for this mesh: its particle at {} µm {}; keep about {} local element sizes between cell and wall (move the cell or refine the mesh near the wall)",
        point(.particle),
        reach.what(.wall_node),
        reach.clearance()
    )]
    TooCloseToWall {
        /// The cell.
        cell: usize,
        /// The particle whose support reaches the wall (µm).
        particle: [f64; 3],
        /// The wall node (µm).
        wall_node: [f64; 3],
        /// How the particle reaches it.
        reach: WallReach,
    },
    /// A cell reached a part of the domain it may not enter (the outlet of a tube with inflow).
    #[error(
        "run stopped at step {step} (t = {time:.6e} s): cell {cell} {reason}; lengthen the tube, shorten the run or use the periodic drive"
    )]
    LeftDomain {
        /// Step index.
        step: usize,
        /// Time (s).
        time: f64,
        /// The cell.
        cell: usize,
        /// Where it went.
        reason: String,
    },
    /// A step produced a state that must not be carried forward.
    #[error(
        "run diverged at step {step} (t = {time:.6e} s): {cause}{}",
        .last_good.as_ref().map(|s| format!("; {s}")).unwrap_or_default()
    )]
    Diverged {
        /// Step index.
        step: usize,
        /// Time (s).
        time: f64,
        /// What was detected.
        cause: Divergence,
        /// Where the last good state went (a run with an output directory), or why it could not.
        last_good: Option<String>,
    },
}

/// Why a step diverged ([`CoreError::Diverged`]).
#[derive(Debug, Error)]
pub enum Divergence {
    /// NaN or infinity in the named quantity.
    #[error("non-finite {0}")]
    NonFinite(&'static str),
    /// The measured stability number stays ≥ 2 although α was raised: the unstable mode is not
    /// the cells' elasticity (the aggregation between cells, which no per-cell stiffness touches).
    #[error(
        "the coupling is unstable at dt = {dt} s (stability number {stability:.3} ≥ 2 at α = {alpha:.3}, and raising α does not lower it: the aggregation between cells is too stiff for this step); reduce time.dt_s"
    )]
    Unstable {
        /// The step (s).
        dt: f64,
        /// λ_max(Δt B⁻¹ K_f).
        stability: f64,
        /// The factor α of the implicit stiffness.
        alpha: f64,
    },
    /// Two rigid cells overlap after the step: nothing kept them apart (no repulsive core
    /// between them, and the coarse mesh resolves no lubrication in the gap).
    #[error(
        "cells {a} and {b} overlap after the step ({points} outer-surface points of cell {a} inside cell {b}) at dt = {dt} s: nothing holds rigid cells apart but the aggregation's repulsive core and the resolved flow in the gap; reduce time.dt_s or refine the mesh"
    )]
    Overlap {
        /// The cell whose surface entered the other.
        a: usize,
        /// The cell entered.
        b: usize,
        /// Outer-surface points of `a` inside `b`.
        points: usize,
        /// The step (s).
        dt: f64,
    },
    /// A rigid cell moved more than half its radius in one step, farther than the step's
    /// transfer and markers (those of its start) describe.
    #[error(
        "cell {cell} moved {distance:.3} µm in one step of {dt} s (more than half its radius; the step's transfer and markers are those of its start); reduce time.dt_s"
    )]
    Runaway {
        /// The cell.
        cell: usize,
        /// How far its centre moved (µm).
        distance: f64,
        /// The step (s).
        dt: f64,
    },
    /// A cell's enclosed volume left its bound (`time.max_volume_drift`).
    #[error(
        "cell {cell} changed its volume by {:+.2} % (bound {} %): {}",
        100.0 * .change,
        100.0 * .bound,
        volume_reason(.unstable)
    )]
    VolumeBound {
        /// The cell.
        cell: usize,
        /// V/V₀ − 1.
        change: f64,
        /// The bound on |V/V₀ − 1|.
        bound: f64,
        /// The last stability number and α when they say the step was unstable.
        unstable: Option<(f64, f64)>,
    },
    /// The implicit elastic step's Newton iteration did not reach its tolerance.
    #[error(
        "the implicit elastic step did not converge at dt = {dt} s: max |R| = {residual:.3e} µm > {tol:.3e} µm after {newton} Newton iterations; reduce time.dt_s"
    )]
    Unconverged {
        /// Newton iterations done.
        newton: usize,
        /// Final max |R| (µm).
        residual: f64,
        /// Tolerance (µm).
        tol: f64,
        /// The step (s).
        dt: f64,
    },
    /// The solid failed (a cell torn inside out) while the last stability number was ≥ 2.
    #[error("{error}: {}", unstable_reason(*.stability, *.alpha))]
    Torn {
        /// What the solid reported.
        error: Box<CoreError>,
        /// The last stability number.
        stability: f64,
        /// α.
        alpha: f64,
    },
    /// Another error stopped the step.
    #[error("{0}")]
    Failed(Box<CoreError>),
}

/// How a particle near a wall reaches a node of prescribed velocity ([`CoreError::TooCloseToWall`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WallReach {
    /// The holdings that stiffen elements (the tie, the element viscosity): the particle
    /// stiffens an element with the wall node, so the wall would hold the whole cell.
    Stiffens,
    /// The implicit elastic step and rigid cells at markers (`B = A`): the particle interpolates
    /// from and spreads onto the wall node, so the wall would take part of its force.
    Spreads,
}

impl WallReach {
    fn what(&self, node: &[f64; 3]) -> String {
        match self {
            Self::Stiffens => format!(
                "stiffens an element with the wall node {} µm, so the wall would hold the cell",
                point(node)
            ),
            Self::Spreads => {
                format!("spreads its force onto the wall node {} µm, so the wall would take it", point(node))
            }
        }
    }

    /// The clearance that avoids it, in local element sizes: the transfer support
    /// ([`transfer::SUPPORT_FACTOR`]), plus one element where the support's elements are stiffened.
    fn clearance(&self) -> f64 {
        match self {
            Self::Stiffens => transfer::SUPPORT_FACTOR + 1.0,
            Self::Spreads => transfer::SUPPORT_FACTOR,
        }
    }
}

fn point(p: &[f64; 3]) -> String {
    format!("({:.3}, {:.3}, {:.3})", p[0], p[1], p[2])
}

fn unstable_reason(stability: f64, alpha: f64) -> String {
    format!(
        "the coupling is unstable (stability number {stability:.3} ≥ 2 at α = {alpha:.3}); raise time.stiffening or leave adapt_stiffening on"
    )
}

fn volume_reason(unstable: &Option<(f64, f64)>) -> String {
    match unstable {
        Some((l, a)) => unstable_reason(*l, *a),
        None => "a cell closer to a wall or another cell than the transfer support (1.6 fluid elements) is torn by the flow there; refine the mesh or move the cell".into(),
    }
}

impl CoreError {
    pub(crate) fn invalid(field: &str, reason: impl Into<String>) -> Self {
        CoreError::Invalid { field: field.into(), reason: reason.into() }
    }
}

/// `v` if it is positive and finite, else the error naming `field` and its `unit`.
pub(crate) fn positive(field: &str, v: f64, unit: &str) -> Result<f64, CoreError> {
    if v > 0.0 && v.is_finite() {
        Ok(v)
    } else {
        Err(CoreError::invalid(field, format!("must be positive and finite ({unit}), got {v}")))
    }
}
