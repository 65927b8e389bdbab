//! Stabilized finite element Stokes / Navier–Stokes for the plasma of ifem-blood.
//!
//! Equal-order hex8 / tet4 elements with PSPG (+ SUPG with inertia) stabilization
//! ([`formulation`], [`stabilization`]); structured graded boxes, O-grid tubes and Gmsh MSH 4.1
//! imports ([`mesh`]); Dirichlet, periodic, traction-free and body-force conditions ([`bc`]);
//! steady / unsteady Stokes with the operator prepared once and Navier–Stokes by Newton
//! ([`problem`]); consistent reaction forces, flow rates and the paper's eq. 20 ([`observables`]).
//!
//! Plane Couette flow in the paper's 32 × 20 × 10 µm shear box gives the plasma viscosity:
//!
//! ```
//! use ifem_fluid::observables::couette_effective_viscosity;
//! use ifem_fluid::{BoundaryConditions, BoxMesh, FluidParams, SolverOptions, StokesFlow};
//!
//! let mesh = BoxMesh::centered([32.0, 20.0, 10.0], [8, 6, 3]).unwrap().build();
//! let u0 = 5.0; // µm/s: walls at ±u0, shear rate 0.5 1/s
//! let bc = BoundaryConditions::couette_box(u0, [16.0, 0.0, 0.0]);
//! let mut flow = StokesFlow::new(mesh, bc, FluidParams::default(), None, &SolverOptions::default()).unwrap();
//! let field = flow.solve(None).unwrap();
//! let top = flow.disc.reaction_on(&field, "y+").unwrap();
//! let bottom = flow.disc.reaction_on(&field, "y-").unwrap();
//! let mu = couette_effective_viscosity(top[0], bottom[0], 10.0, 32.0 * 10.0, u0);
//! assert!((mu - 1.0e-3).abs() < 1e-12);
//! ```
//!
//! Units: µm, s, pN (stress Pa, viscosity Pa·s), DESIGN §3.

// Numerical kernels index several arrays with one loop variable; `!(x > 0.0)` is the NaN-rejecting
// range check used for every user parameter.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

pub mod assembly;
pub mod bc;
pub mod block_preconditioner;
pub mod deflation;
pub mod dofmap;
pub mod element;
pub mod error;
pub mod formulation;
pub mod mesh;
pub mod observables;
pub mod problem;
pub mod rigid_motion;
pub mod solver;
pub mod stabilization;
pub mod tie;

pub use bc::{BoundaryConditions, Dirichlet, Periodic, PressureReference, VelocityValue};
pub use error::{FluidError, Result};
pub use mesh::{Axis, BoxMesh, Mesh};
pub use problem::{FlowField, FluidParams, NavierStokesFlow, NewtonOptions, NewtonReport, StokesFlow};
pub use solver::{SolverKind, SolverOptions};
