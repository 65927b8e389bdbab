//! The LDLᵀ factor's diagonal D (pivot counts by sign, extreme magnitudes), its storage size, and
//! the original row of an elimination step.

use faer::sparse::linalg::cholesky::{SymbolicCholesky, SymbolicCholeskyRaw, supernodal::SupernodalLdltRef};

/// What the diagonal D of an LDLᵀ factor holds.
pub(super) struct Pivots {
    /// Positive entries.
    pub(super) positive: usize,
    /// Negative entries.
    pub(super) negative: usize,
    /// min |d_k| (0 for an empty matrix).
    pub(super) min_abs: f64,
    /// max |d_k|.
    pub(super) max_abs: f64,
    /// Elimination step of the smallest |d_k|.
    pub(super) argmin: usize,
    /// Whether some d_k is not finite.
    pub(super) non_finite: bool,
}

/// Visits the diagonal D of an LDLᵀ factor in elimination (permuted) order.
fn for_each_pivot(symbolic: &SymbolicCholesky<usize>, values: &[f64], mut f: impl FnMut(usize, f64)) {
    match symbolic.raw() {
        SymbolicCholeskyRaw::Simplicial(s) => {
            // simplicial layout: the first stored entry of column k is d_k
            let col_ptr = s.col_ptr();
            for k in 0..s.nrows() {
                f(k, values[col_ptr[k]]);
            }
        }
        SymbolicCholeskyRaw::Supernodal(s) => {
            let l = SupernodalLdltRef::new(s, values);
            for sn in 0..s.n_supernodes() {
                let node = l.supernode(sn);
                let m = node.val();
                for j in 0..m.ncols() {
                    f(node.start() + j, m[(j, j)]);
                }
            }
        }
    }
}

/// Counts and extremes of the LDLᵀ pivots.
pub(super) fn ldlt_pivots(symbolic: &SymbolicCholesky<usize>, values: &[f64]) -> Pivots {
    let mut p = Pivots {
        positive: 0,
        negative: 0,
        min_abs: f64::INFINITY,
        max_abs: 0.0,
        argmin: 0,
        non_finite: false,
    };
    for_each_pivot(symbolic, values, |k, d| {
        if !d.is_finite() {
            p.non_finite = true;
        }
        if d > 0.0 {
            p.positive += 1;
        } else if d < 0.0 {
            p.negative += 1;
        }
        let a = d.abs();
        if a < p.min_abs {
            p.min_abs = a;
            p.argmin = k;
        }
        p.max_abs = p.max_abs.max(a);
    });
    if symbolic.nrows() == 0 {
        p.min_abs = 0.0;
    }
    p
}

/// Bytes of an LDLᵀ factor: values and indices.
pub(super) fn ldlt_bytes(symbolic: &SymbolicCholesky<usize>) -> usize {
    let idx = match symbolic.raw() {
        SymbolicCholeskyRaw::Simplicial(s) => s.row_idx().len() + s.col_ptr().len(),
        SymbolicCholeskyRaw::Supernodal(s) => {
            s.row_idx().len() + s.col_ptr_for_row_idx().len() + s.col_ptr_for_val().len()
        }
    };
    symbolic.len_val() * std::mem::size_of::<f64>() + idx * std::mem::size_of::<usize>()
}

/// Original row of elimination step `k` (the fill-reducing permutation maps the
/// permuted position k to the original index `fwd[k]`).
pub(super) fn original_index(symbolic: &SymbolicCholesky<usize>, k: usize) -> usize {
    match symbolic.perm() {
        Some(p) => p.arrays().0.get(k).copied().unwrap_or(k),
        None => k,
    }
}
