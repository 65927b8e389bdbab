//! How the implicit elastic step ([`super::elastic_step`]) spends its Stokes solves: the
//! inexact Newton forcing term, and the memory of how finely the last steps had to be split.

/// Tightest relative tolerance of the inner GMRES solve (inexact Newton: the linear error is
/// at least 1e-3 of the residual, so Newton loses nothing it would not lose to its own
/// linearization).
pub(super) const KRYLOV_TOL: f64 = 1e-3;

/// Loosest relative tolerance of the inner GMRES solve, far from the solution.
pub(super) const KRYLOV_TOL_MAX: f64 = 0.1;

/// Steps that needed no split beyond the one they started at, after which the next step tries
/// twice as long sub-steps ([`SplitMemory`]).
const GROW_AFTER: u32 = 4;

/// How finely the last steps had to be split: the next step starts as `2^depth` sub-steps and,
/// after [`GROW_AFTER`] steps that needed no finer split, tries one level coarser. A step
/// whose Newton iteration fails at full length (an adhesive snap, a stiff attraction at a long
/// step) thus fails once, not at every step. Checkpointed, so that a resumed run repeats the
/// same sub-steps.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct SplitMemory {
    /// Halvings the next step starts with.
    pub depth: u32,
    /// Steps since the depth last changed that needed no finer split.
    pub calm: u32,
}

impl SplitMemory {
    /// Refuses a depth beyond the splits a step may take (a checkpoint's, `field`).
    pub(super) fn checked(self, field: &str) -> Result<Self, crate::CoreError> {
        if self.depth > super::elastic_step::MAX_SPLITS {
            return Err(crate::CoreError::invalid(
                field,
                format!(
                    "split depth {} exceeds the most a step takes, {}",
                    self.depth,
                    super::elastic_step::MAX_SPLITS
                ),
            ));
        }
        Ok(self)
    }

    /// After a step that started at `self.depth` and reached `reached`.
    pub(super) fn after(self, reached: u32) -> Self {
        if reached > self.depth {
            Self { depth: reached, calm: 0 }
        } else if self.calm + 1 >= GROW_AFTER && self.depth > 0 {
            Self { depth: self.depth - 1, calm: 0 }
        } else {
            Self { depth: self.depth, calm: self.calm.saturating_add(1) }
        }
    }
}

/// The inexact Newton forcing term (Eisenstat & Walker 1996, choice 2): the relative GMRES
/// tolerance `η_k = 0.9 (‖R_k‖/‖R_{k−1}‖)²` between [`KRYLOV_TOL`] and [`KRYLOV_TOL_MAX`] (their
/// safeguard against sudden tightening, `η_k ≥ 0.9 η_{k−1}²` where that exceeds 0.1, cannot act
/// below a cap of 0.1). Far from the solution
/// GMRES stops early; near it, quadratic convergence asks for the tight tolerance. The first
/// iteration (`previous` = `None`) is tight where a tight solve alone can meet Newton's
/// tolerance (`max |R_0| ≤ tol / KRYLOV_TOL`): a single cell's steps then take one Newton
/// iteration (measured on the dt test's capsule at 1 ms, 30 steps: 13.8 Stokes solves a step, 19.2
/// starting loose, 12 before these tolerances), an attracting doublet's (`max |R_0|` 1e4 times
/// `tol`) start loose.
pub(super) fn forcing(norm: f64, max_norm: f64, tol: f64, previous: Option<f64>) -> f64 {
    match previous {
        None if max_norm * KRYLOV_TOL <= tol => KRYLOV_TOL,
        None => KRYLOV_TOL_MAX,
        Some(prev_norm) => (0.9 * (norm / prev_norm).powi(2)).clamp(KRYLOV_TOL, KRYLOV_TOL_MAX),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_split_step_is_remembered_and_grown_back_after_calm_steps() {
        let m = SplitMemory::default().after(2);
        assert_eq!(m, SplitMemory { depth: 2, calm: 0 });
        let mut grown = m;
        for _ in 0..GROW_AFTER - 1 {
            grown = grown.after(grown.depth);
            assert_eq!(grown.depth, 2);
        }
        assert_eq!(grown.after(2), SplitMemory { depth: 1, calm: 0 });
        // a step that needs a finer split starts the count again
        assert_eq!(SplitMemory { depth: 1, calm: 3 }.after(3), SplitMemory { depth: 3, calm: 0 });
        // whole steps stay whole
        assert_eq!(SplitMemory::default().after(0).depth, 0);
        // a checkpoint's depth beyond the most splits a step takes is refused, naming the field
        let deep = SplitMemory { depth: 40, calm: 0 };
        let e = deep.checked("checkpoint.elastic_split").unwrap_err().to_string();
        assert!(e.contains("checkpoint.elastic_split"), "{e}");
        assert!(SplitMemory { depth: 3, calm: 1 }.checked("x").is_ok());
    }

    #[test]
    fn the_forcing_term_tightens_as_newton_converges() {
        let tol = 1e-6;
        // the first solve: loose far from the solution, tight where a tight solve can finish
        assert_eq!(forcing(1.0, 0.1, tol, None), KRYLOV_TOL_MAX);
        assert_eq!(forcing(1.0, 1e-3, tol, None), KRYLOV_TOL);
        let later = |norm: f64, previous| forcing(norm, norm, tol, Some(previous));
        // quadratic convergence (residual 1e-2 → 1e-4) asks for the tightest tolerance
        assert_eq!(later(1e-4, 1e-2), KRYLOV_TOL);
        // a slow iteration stays loose
        assert_eq!(later(0.9, 1.0), KRYLOV_TOL_MAX);
        let mid = later(0.1, 1.0);
        assert!((mid - 9e-3).abs() < 1e-12, "{mid}");
    }
}
