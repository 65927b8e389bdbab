//! The error type of every fallible operation in this crate.

/// Errors of pattern building, factorizations, preconditioners and Krylov solvers.
///
/// Nothing in this crate panics on bad numerical input (singular or non-finite
/// matrices, wrong sizes): it returns one of these.
#[derive(Debug, Clone, thiserror::Error)]
pub enum LinalgError {
    /// The operation needs a square matrix.
    #[error("matrix must be square, got {nrows} x {ncols}")]
    NotSquare {
        /// number of rows
        nrows: usize,
        /// number of columns
        ncols: usize,
    },
    /// A vector or matrix has the wrong length.
    #[error("dimension mismatch in {what}: expected {expected}, got {got}")]
    DimensionMismatch {
        /// which argument
        what: &'static str,
        /// expected length
        expected: usize,
        /// actual length
        got: usize,
    },
    /// The matrix must be stored row-major (CSR).
    #[error("matrix must be stored in CSR (row-major) order")]
    NotCsr,
    /// The CSR matrix is a sub-view whose row pointer does not start at 0.
    #[error("CSR row pointer must start at 0 (a sub-view of a larger matrix is not supported)")]
    ImproperIndptr,
    /// A degree-of-freedom index is out of range.
    #[error("index {index} out of bounds for dimension {dim}")]
    IndexOutOfBounds {
        /// the offending index
        index: usize,
        /// the dimension
        dim: usize,
    },
    /// An entry is not part of the sparsity pattern.
    #[error("entry ({row}, {col}) is not in the sparsity pattern")]
    NotInPattern {
        /// row
        row: usize,
        /// column
        col: usize,
    },
    /// A refactorization was asked for with a different sparsity pattern.
    #[error("sparsity pattern differs from the one the symbolic factorization was computed for")]
    PatternMismatch,
    /// A symmetric factorization was asked for a nonsymmetric matrix.
    #[error("matrix is not symmetric: a[{row},{col}] = {a_ij:e} but a[{col},{row}] = {a_ji:e}")]
    NotSymmetric {
        /// row
        row: usize,
        /// column
        col: usize,
        /// value at (row, col)
        a_ij: f64,
        /// value at (col, row), 0 when structurally absent
        a_ji: f64,
    },
    /// A row has no diagonal entry in its pattern (ILU(0), Jacobi).
    #[error("row {row} has no diagonal entry in the sparsity pattern")]
    MissingDiagonal {
        /// row
        row: usize,
    },
    /// A pivot is zero, non-finite, or (for LDLᵀ) below the relative pivot tolerance:
    /// the matrix is singular to working precision. For a Stokes system the usual cause
    /// is an unpinned pressure (constant-pressure null space).
    #[error(
        "zero pivot at row {index}: |pivot| = {pivot:e} <= threshold {threshold:e} (singular matrix? pressure not pinned?)"
    )]
    ZeroPivot {
        /// row (original numbering when known, elimination step otherwise)
        index: usize,
        /// the pivot value (0 or NaN when unknown)
        pivot: f64,
        /// the threshold it failed
        threshold: f64,
    },
    /// The sparsity structure itself is rank deficient (e.g. an empty row or column).
    #[error("structurally singular matrix: no pivot available at elimination step {index}")]
    StructurallySingular {
        /// elimination step
        index: usize,
    },
    /// The numerically factored matrix produced a non-finite solution: singular to
    /// working precision.
    #[error("factorization is numerically singular: the solve produced non-finite values")]
    SingularFactor,
    /// The probe solve after a factorization has a large residual: the matrix is
    /// singular or too ill-conditioned at working precision.
    #[error(
        "factorization is numerically singular: probe solve has relative residual {relative_residual:e} > {tol:e} (singular matrix? pressure not pinned?)"
    )]
    NumericallySingular {
        /// ‖A x − b‖ / ‖b‖ of the probe solve
        relative_residual: f64,
        /// the tolerance it failed
        tol: f64,
    },
    /// A memory allocation failed.
    #[error("out of memory")]
    OutOfMemory,
    /// The factor a symbolic analysis found would not fit in the memory the system has
    /// available (checked before the numeric factorization allocates it).
    #[error(
        "the direct factor needs {:.2} GB but {:.2} GB of memory are available (at most {:.0} % of it is used): use the iterative solver",
        *needed as f64 / 1e9, *available as f64 / 1e9, 100.0 * crate::direct::MEMORY_SHARE
    )]
    FactorTooLarge {
        /// bytes of the factor
        needed: u64,
        /// bytes available (`MemAvailable` of `/proc/meminfo`)
        available: u64,
    },
    /// An index did not fit the index type.
    #[error("index overflow")]
    IndexOverflow,
    /// A non-finite value (NaN or infinity) appeared.
    #[error("non-finite value in {what}")]
    NonFinite {
        /// where it appeared
        what: &'static str,
    },
    /// An iterative solver stopped at its iteration limit. The solution vector holds the
    /// last iterate.
    #[error(
        "FGMRES did not converge: {iterations} iterations, relative residual {relative_residual:e} > tolerance {rel_tol:e} (absolute {residual:e} > {abs_tol:e})"
    )]
    NotConverged {
        /// iterations done
        iterations: usize,
        /// final true residual ‖b − A x‖
        residual: f64,
        /// final ‖b − A x‖ / ‖b‖
        relative_residual: f64,
        /// requested relative tolerance
        rel_tol: f64,
        /// requested absolute tolerance
        abs_tol: f64,
        /// relative residual estimate after each iteration (index 0: initial guess)
        residual_history: Vec<f64>,
    },
    /// faer failed an internal assertion; the panic was caught and turned into this
    /// error (the matrix is probably singular or malformed).
    #[error("faer failed internally during {what} (caught panic): singular or malformed matrix?")]
    Internal {
        /// the faer operation
        what: &'static str,
    },
    /// An option has an invalid value.
    #[error("invalid option: {0}")]
    InvalidOption(&'static str),
}

impl From<faer::sparse::FaerError> for LinalgError {
    fn from(e: faer::sparse::FaerError) -> Self {
        match e {
            faer::sparse::FaerError::IndexOverflow => LinalgError::IndexOverflow,
            _ => LinalgError::OutOfMemory,
        }
    }
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, LinalgError>;
