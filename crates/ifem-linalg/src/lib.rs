//! Sparse linear algebra shared by the ifem-blood crates: the global CSR matrix
//! ([`sprs::CsMat<f64>`]) and its pattern, faer sparse direct factorizations kept and
//! refactored on a fixed pattern, restarted flexible GMRES, and ILU(0) / Jacobi
//! preconditioners.
//!
//! ```
//! use ifem_linalg::{DirectSolver, GmresOptions, Ilu0, fgmres, model};
//!
//! // symmetric quasi-definite Stokes-like matrix [A Bᵀ; B −C], pressure pinned
//! let sp = model::stokes_saddle_point(4, 0.1, true);
//! let a = &sp.matrix;
//! let b = vec![1.0; a.rows()];
//!
//! // direct: LDLᵀ without pivoting (symbolic analysis once, refactor on new values)
//! let ldlt = DirectSolver::ldlt(a).unwrap();
//! let mut x_direct = b.clone();
//! ldlt.solve_in_place(&mut x_direct).unwrap();
//!
//! // iterative: FGMRES preconditioned by ILU(0), cold start
//! let ilu = Ilu0::new(a).unwrap();
//! let mut x = vec![0.0; a.rows()];
//! let opts = GmresOptions { rel_tol: 1e-10, ..Default::default() };
//! let report = fgmres(a, &ilu, &b, &mut x, &opts).unwrap();
//! assert!(report.relative_residual <= 1e-10);
//! let diff = x.iter().zip(&x_direct).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
//! assert!(diff < 1e-6);
//! ```
//!
//! Modules: [`csr`] (pattern building, entry lookup, zero-copy faer views, parallel
//! mat-vec), [`direct`] ([`DirectSolver`]: LDLᵀ and LU), [`krylov`] (FGMRES, the
//! [`LinearOperator`] and [`Preconditioner`] traits), [`ilu0`] ([`Ilu0`], [`Jacobi`]),
//! [`model`] (model matrices for tests and benchmarks).

pub mod amg;
pub mod csr;
pub mod direct;
pub mod error;
pub mod ilu0;
pub mod krylov;
pub mod model;
pub mod ordering;

pub use amg::{Amg, AmgOptions, Smoother};
pub use csr::{
    ElementScatter, SKIP, add_to, as_faer_csc_transpose, as_faer_csr, check_symmetric, find_position,
    pattern_from_element_blocks, pattern_from_elements, spmv, spmv_serial,
};
pub use direct::{DirectOptions, DirectSolver, FactorKind, FactorStats};
pub use error::{LinalgError, Result};
pub use ilu0::{Ilu0, Jacobi};
pub use krylov::{
    Fgmres, FnOperator, GmresOptions, GmresReport, Identity, LinearOperator, Preconditioner, fgmres,
};
pub use sprs::CsMat;
