//! The immersed finite element coupling of ifem-blood (paper §2.3): the delta-function transfer
//! between cell particles and plasma nodes ([`transfer`], eqs. 18–19), the cells of a run
//! ([`cells`]), the coupled step with its semi-implicit treatment of the stiff elastic forces
//! ([`coupling`], eqs. 12–17), scene files ([`scene`]), effects and dimensionless numbers
//! ([`effects`]) and runs with their observables ([`run`]).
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
    /// NaN or divergence detected during a run.
    #[error("run diverged at step {step} (t = {time:.6e} s): {cause}")]
    Diverged {
        /// Step index.
        step: usize,
        /// Time (s).
        time: f64,
        /// What was detected.
        cause: String,
    },
}

impl CoreError {
    pub(crate) fn invalid(field: &str, reason: impl Into<String>) -> Self {
        CoreError::Invalid { field: field.into(), reason: reason.into() }
    }
}
