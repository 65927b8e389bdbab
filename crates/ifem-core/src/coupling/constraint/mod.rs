//! Rigid cells whose no-slip condition is a constraint solved with the cell-free fluid operator
//! `A` prepared once per run (issue 14; `../shared/research/coupling-and-cells.md` §1–2).
//!
//! Cell c moves rigidly with `U_c = (V_c, Ω_c)` about its centre. At its markers q (outer-sheet
//! particles about one element apart, [`select_markers`]) the interpolated fluid velocity (eq. 18)
//! equals the rigid one; the multipliers λ_q (pN) are the forces the markers put on the fluid
//! (spread with eq. 19):
//!
//! ```text
//! A u − Wᵀλ = f_walls         Stokes (eqs. 16–17), the markers' forces as loads
//! W u − K U + δ λ = 0          no slip at the markers; δ = ε m₀ a floor on their mobility
//! Kᵀλ = F(xⁿ + h U)            each cell's net force and torque (aggregation, tethers,
//!                              buoyancy) at the end of the step (backward Euler)
//! ```
//!
//! `K_q U = V + Ω × r_q`. With `u = u₀ + A⁻¹Wᵀλ` (`u₀` the cell-free flow, one solve per run):
//!
//! ```text
//! [M + δ  −K  ] [λ]   [−W u₀      ]
//! [Kᵀ    h J₊] [U] = [F̄ + h J₊ U*]       M = W A⁻¹ Wᵀ, the markers' mobility
//! ```
//!
//! the loads linearized about `U*`, the bodies' step alone with the block's resistance
//! (`S U* + g = F̄`, [`super::body_step`]: the minimizing movement, `F̄` its loads, `J₊` the
//! positive part of their stiffness at its end), solved by FGMRES, one Stokes solve with the
//! fixed `A` per product, with the block preconditioner of the rigid-body immersed codes
//! (Kallemov et al. 2016; IBAMR's CIBSaddlePointSolver): per cell the dense
//! `M̃_c = W_c A⁻¹ W_cᵀ + δ` (3 solves per marker, batched; over all cells' markers at once
//! while that is small, else for one cell, from a local problem around it ([`LocalStokes`]),
//! and rotated into each; rebuilt when the iterations it costs beyond a fresh one's outweigh a
//! rebuild), then
//! the exact body step `U = (Kᵀ M̃⁻¹ K + h J₊)⁻¹ (F − Kᵀ M̃⁻¹ r)`. The unknowns are scaled to
//! velocities, `(m₀ λ, V, R Ω)` with `R` the markers' RMS arm, so one relative tolerance means the
//! same in both rows. The previous step's solution is the initial guess.
//!
//! With `δ = 1/k` and no `J₊` this is today's penalty tie ([`ifem_fluid::tie`]) with the markers
//! as tie points and the cell forces put at the markers as `k K_q G⁻¹ F` (`G = Σ_q k K_qᵀK_q`):
//! the same λ, and the body velocity shifted by the penalty's slip `G⁻¹F` (test
//! `constrained_cells_match_the_tie_with_the_same_points`).

use std::cell::{Cell, RefCell};

use nalgebra::{DMatrix, DVector, Rotation3, Vector3};

use ifem_fluid::problem::LocalStokes;
use ifem_fluid::{Mesh, StokesFlow};
use ifem_linalg::krylov::{Fgmres, FnOperator, GmresOptions};

mod frame;
mod markers;
mod mobility;

pub use markers::select_markers;

use frame::CellFrame;
use markers::extents_near;
pub use mobility::BlockState;
use mobility::{Block, Fluid, add_spread, interpolate_rows, responses, support_nodes};

use super::body_step::{self, Loads, NoMovement};
use crate::CoreError;
use crate::cells::{CellSet, RigidLoads};
use crate::transfer::Transfer;

/// Relative floor ε of the markers' mobility: `δ = ε m₀`.
pub const MOBILITY_FLOOR: f64 = 1e-6;

/// How many times cheaper a column of a batched solve is than a single solve (measured on the
/// default scene: 11.6 against 74 ms, `benches/SPIKE-constrained-tie.md`).
const BATCH_GAIN: usize = 6;

/// Most outer iterations of one step.
const MAX_OUTER: usize = 400;

/// Relative gradient to which the bodies' implicit step is solved. Its `U*` is only the point
/// the loads are linearized about: the constrained solve that follows is one more Newton step
/// with the exact resistance, which squares the error left here. Tighter does not pay: the
/// loads are sums over particle pairs cut off at a finite range, not smooth to rounding, and at
/// the bottom of an aggregation well Newton stalls at 1e-4–4e-3 (the rigid-cells rouleau at dt =
/// 0.12 s, markers two elements apart: at 1e-6, 152–574 evaluations of the loads a step after
/// the first, 1.9–8.4 s, the steps split into sub-steps; at 1e-3, 24–244, 0.3–2.7 s; markers one
/// element apart: µ_eff 1.333135e-3 → 1.333132e-3; 2026-12-17).
const BODY_TOL: f64 = 1e-3;

/// The cells' loads when they move rigidly with `(V, Ω)` (µm/s, 1/s; one per cell) over the
/// step from its start, with their stiffness when asked (all zero: the loads at the start).
pub type LoadsAt<'a> = dyn Fn(&[[f64; 6]], bool) -> Result<RigidLoads, CoreError> + 'a;

/// What one step's constrained solve needs.
#[derive(Clone, Copy)]
pub struct Step<'a> {
    /// The fluid, its plain operator prepared.
    pub flow: &'a StokesFlow,
    /// The cells at the start of the step.
    pub cells: &'a CellSet,
    /// The transfer at the cells' particles.
    pub t: &'a Transfer,
    /// The cells' loads along the step ([`CellSet::rigid_loads`] of the moved cells).
    pub loads: &'a LoadsAt<'a>,
    /// Step length (s).
    pub h: f64,
}

/// A failed attempt: its error and the Stokes solves it spent.
struct Unconverged {
    solves: usize,
    error: CoreError,
}

impl From<CoreError> for Unconverged {
    fn from(error: CoreError) -> Self {
        Self { solves: 0, error }
    }
}

/// Default largest outer size (3 × markers × cells) for which the block is built over all cells
/// at once ([`RigidConstraint::joint_max`]).
pub const JOINT_MAX: usize = 3000;

/// What one constrained solve did.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ConstraintStats {
    /// Outer FGMRES iterations.
    pub iterations: usize,
    /// Stokes solves (outer products and, when rebuilt, the mobility block's columns; the
    /// step adds one for the field).
    pub stokes_solves: usize,
    /// Relative residual of the constrained system reached.
    pub residual: f64,
    /// Whether the mobility block was (re)built this step.
    pub rebuilt: bool,
    /// Newton iterations of the bodies' implicit step ([`super::body_step`]), over all its
    /// sub-steps.
    #[serde(default)]
    pub body_iterations: usize,
    /// Sub-steps the bodies' step was split into.
    #[serde(default)]
    pub body_substeps: usize,
    /// Solves of the local problem a per-shape block was built with
    /// ([`RigidConstraint::local_rings`]; not counted in `stokes_solves`).
    #[serde(default)]
    pub local_solves: usize,
}

/// The solution of one step: the markers' forces on the fluid and every cell's rigid velocity.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidMotion {
    /// λ at every marker, cell after cell (pN).
    pub marker_forces: Vec<[f64; 3]>,
    /// `(V, Ω)` of every cell (µm/s, 1/s).
    pub bodies: Vec<[f64; 6]>,
    /// What the solve did.
    pub stats: ConstraintStats,
}

/// The constrained coupling of rigid cells: markers, the cell-free flow, the mobility block of
/// their shape and the warm start.
#[derive(Debug)]
pub struct RigidConstraint {
    /// Marker particles of a cell (indices into its particles).
    pub markers: Vec<usize>,
    /// Their least spacing in element extents, and the extents per axis (µm) it was measured in.
    pub spacing: (f64, Vector3<f64>),
    /// Relative tolerance of the outer solve.
    pub tol: f64,
    /// Largest outer size (3 × markers × cells) for which the mobility block is built over all
    /// cells at once; above, one block per shape, rotated into each cell. Default [`JOINT_MAX`].
    pub joint_max: usize,
    /// A per-shape block from a local problem ([`LocalStokes`]: the operator on the unknowns
    /// within this many element rings of the cell's markers' supports, no-slip beyond) instead
    /// of the whole operator; `None`: the whole operator. The block preconditions the outer
    /// solve and gives the bodies' step its resistance: without cell loads the answer is the
    /// same; with aggregation the loads are linearized about that step's `U*`, so it moves at
    /// the linearization's order (default rouleau, per-shape blocks: µ_eff 8e-5, E_ad 0.5 %).
    pub local_rings: Option<usize>,
    /// Reference mobility m₀ (µm/(pN·s)): the markers' mean self-mobility when first built.
    m0: Option<f64>,
    /// The cell-free velocity `u₀` on the fluid masters.
    free_flow: Vec<[f64; 3]>,
    /// The shape's block, built on cell 0 and rotated into every cell.
    block: Option<Block>,
    last: Option<Vec<f64>>,
    fresh_iterations: Option<usize>,
    /// Outer iterations beyond the fresh count since the block was built.
    excess: usize,
}

/// What a checkpoint keeps of the constraint, so that a resumed run repeats the uninterrupted
/// one bit for bit: the reference mobility, the kept block, the warm start and the rebuild's
/// bookkeeping (the markers and the cell-free flow are rebuilt from the scene).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ConstraintState {
    m0: Option<f64>,
    block: Option<BlockState>,
    last: Option<Vec<f64>>,
    fresh_iterations: Option<usize>,
    excess: usize,
}

impl RigidConstraint {
    /// Sets up the constraint with `markers` ([`select_markers`] at
    /// `spacing`: elements, extents), around the cell-free flow `free_flow` (µm/s, every mesh node: the walls'
    /// flow without cells), to relative tolerance `tol`.
    pub fn new(
        markers: Vec<usize>,
        spacing: (f64, Vector3<f64>),
        free_flow: Vec<[f64; 3]>,
        tol: f64,
    ) -> Result<Self, CoreError> {
        if markers.len() < 3 {
            return Err(CoreError::invalid(
                "time.marker_spacing",
                format!("{} markers per cell; a cell's rotation needs at least 3", markers.len()),
            ));
        }
        Ok(Self {
            markers,
            spacing,
            tol,
            joint_max: JOINT_MAX,
            local_rings: None,
            m0: None,
            free_flow,
            block: None,
            last: None,
            fresh_iterations: None,
            excess: 0,
        })
    }

    /// Sets up rigid `cells` on `mesh`: markers on the outer sheet [`select_markers`] `spacing`
    /// element extents apart, the extents measured where the first cell is, placed as it is.
    pub fn for_cells(
        mesh: &Mesh,
        cells: &CellSet,
        spacing: f64,
        free_flow: Vec<[f64; 3]>,
        tol: f64,
    ) -> Result<Self, CoreError> {
        let model = &cells.model;
        let x0 = &cells.positions[0];
        let h = extents_near(mesh, model.center(x0), model.membrane.params.shape.radius);
        let markers = select_markers(x0, model.n_surface(), h, spacing);
        Self::new(markers, (spacing, h), free_flow, tol)
    }

    /// What a checkpoint keeps ([`ConstraintState`]).
    pub fn state(&self) -> ConstraintState {
        ConstraintState {
            m0: self.m0,
            block: self.block.as_ref().map(Block::state),
            last: self.last.clone(),
            fresh_iterations: self.fresh_iterations,
            excess: self.excess,
        }
    }

    /// Restores a checkpoint's state for `cells` cells; refuses one that does not fit them.
    pub fn restore(&mut self, s: &ConstraintState, cells: usize) -> Result<(), CoreError> {
        let size = self.size(cells);
        let block = match &s.block {
            Some(b) => Some(Block::from_state(b).ok_or_else(|| {
                CoreError::invalid("checkpoint.constraint.block", "sizes or values do not hold together")
            })?),
            None => None,
        };
        let fits = block.as_ref().is_none_or(|b| {
            let dim = b.factor.l_dirty().nrows();
            let covered = if b.joint { cells } else { 1 };
            dim == covered * 3 * self.markers.len() && b.rotations.len() == covered
        });
        let last_fits = s.last.as_ref().is_none_or(|x| x.len() == size && x.iter().all(|v| v.is_finite()));
        if !(fits && last_fits && s.m0.is_none_or(|m| m.is_finite() && m > 0.0)) {
            return Err(CoreError::invalid(
                "checkpoint.constraint",
                format!("does not fit {cells} cells of {} markers", self.markers.len()),
            ));
        }
        self.m0 = s.m0;
        self.block = block;
        self.last = s.last.clone();
        self.fresh_iterations = s.fresh_iterations;
        self.excess = s.excess;
        Ok(())
    }

    /// The regularization δ = ε m₀ of the markers' mobility (µm/(pN·s)): `1/δ` is the penalty
    /// stiffness of the equivalent tie (`None` before the first solve).
    pub fn regularization(&self) -> Option<f64> {
        self.m0.map(|m0| MOBILITY_FLOOR * m0)
    }

    /// Number of unknowns of the outer system.
    fn size(&self, cells: usize) -> usize {
        cells * (3 * self.markers.len() + 6)
    }

    fn frames(&self, cells: &CellSet) -> Vec<CellFrame> {
        let n = cells.model.n_nodes();
        cells
            .positions
            .iter()
            .enumerate()
            .map(|(c, x)| {
                let centre = cells.model.center(x);
                let arms: Vec<Vector3<f64>> = self.markers.iter().map(|&i| x[i] - centre).collect();
                let radius = (arms.iter().map(|r| r.norm_squared()).sum::<f64>() / arms.len() as f64).sqrt();
                CellFrame {
                    rows: self.markers.iter().map(|&i| c * n + i).collect(),
                    arms,
                    radius,
                    rotation: cells.model.rotation(x),
                }
            })
            .collect()
    }

    /// Solves one step of length `h` at transfer `t`: the markers' forces on the fluid and every
    /// cell's rigid velocity, the cells' loads taken at the end of the step (backward Euler).
    /// First the bodies' step alone, with the resistance `S = K'ᵀ M̃⁻¹ K'` of the block: the
    /// minimizing movement of [`body_step`] finds `U*` with `S U* + g = F(xⁿ + h U*)` whatever
    /// the attraction's stiffness; then the full constrained system with the loads linearized
    /// about `U*`, `F ≈ F* − h J₊ (U − U*)` (`J₊` the positive part of `J`: a negative
    /// stiffness in the operator could turn the step against the force far from `U*`), which
    /// corrects for what the block gets wrong. Kept blocks that no longer let the outer solve
    /// converge are rebuilt once and the solve repeated.
    pub fn solve(&mut self, step: &Step<'_>) -> Result<RigidMotion, CoreError> {
        let fresh = self.block.is_none();
        match self.try_solve(step) {
            Err(Unconverged { solves, .. }) if !fresh => {
                self.block = None;
                let mut m = self.try_solve(step).map_err(|u| u.error)?;
                m.stats.stokes_solves += solves;
                Ok(m)
            }
            r => r.map_err(|u| u.error),
        }
    }

    fn try_solve(&mut self, step: &Step<'_>) -> Result<RigidMotion, Unconverged> {
        let Step { flow, cells, t, loads, h } = *step;
        let frames = self.frames(cells);
        let q = self.markers.len();
        let nc = frames.len();
        let mut solves = 0;
        let rebuilt = self.block.is_none();
        let plain = |l: &[[f64; 3]], n: usize| flow.plain_response(l, n);
        let whole = Fluid { nodes: flow.disc.mesh.n_nodes(), response: &plain };
        let mut local_solves = 0;
        let block = match self.block.take() {
            Some(b) => b,
            None => {
                // over every cell's markers while small, else cell 0's (the shape's)
                let joint = nc * 3 * q <= self.joint_max;
                let covered = if joint { &frames[..] } else { &frames[..1] };
                let rows: Vec<usize> = covered.iter().flat_map(|f| f.rows.iter().copied()).collect();
                let rotations = covered.iter().map(|f| f.rotation).collect();
                // the joint block stays on the whole operator: fresh, it is exact (1 outer
                // iteration on the default rouleau against 3 from a local problem, whose
                // cheaper columns saved 4 of 31 s)
                match self.local_rings.filter(|_| !joint) {
                    Some(rings) => {
                        let local = LocalStokes::new(flow, &support_nodes(t, &rows), rings)
                            .map_err(CoreError::from)?;
                        let respond = |l: &[[f64; 3]], n: usize| local.response(flow, l, n);
                        let fluid = Fluid { nodes: whole.nodes, response: &respond };
                        Block::build(&mut self.m0, fluid, t, &rows, rotations, joint, &mut local_solves)?
                    }
                    None => Block::build(&mut self.m0, whole, t, &rows, rotations, joint, &mut solves)?,
                }
            }
        };
        let m0 = block.m0;
        let lam_len = nc * 3 * q;
        // M̃⁻¹ on all markers: the joint block, or the shape's block, turned with the cells
        let now: Vec<Rotation3<f64>> = frames.iter().map(|f| f.rotation).collect();
        let minv = |r: &[f64]| block.solve(&now, q, r);
        let reduce_all = |s: &[f64]| -> DVector<f64> {
            let mut out = DVector::zeros(6 * nc);
            for (c, fr) in frames.iter().enumerate() {
                out.rows_mut(6 * c, 6).copy_from(&fr.reduce(&s[c * 3 * q..(c + 1) * 3 * q]));
            }
            out
        };
        // Z = M̃⁻¹K' (one column per rigid mode of each cell) and the body step's matrix
        // K'ᵀZ + h m₀ D J D (D = diag(1, 1/R): the bodies' scaled stiffness)
        let nb = 6 * nc;
        let mut zmat = DMatrix::<f64>::zeros(lam_len, nb);
        let mut schur = DMatrix::<f64>::zeros(nb, nb);
        for (c, fr) in frames.iter().enumerate() {
            for j in 0..6 {
                let mut e = [0.0; 6];
                e[j] = 1.0;
                let mut col = vec![0.0; lam_len];
                for m in 0..q {
                    let v = fr.rigid(m, &e);
                    col[c * 3 * q + 3 * m..c * 3 * q + 3 * m + 3].copy_from_slice(v.as_slice());
                }
                let zc = minv(&col);
                schur.set_column(6 * c + j, &reduce_all(&zc));
                zmat.set_column(6 * c + j, &DVector::from_column_slice(&zc));
            }
        }
        // right-hand side of the markers' rows: −W u₀
        let size = self.size(nc);
        let mut b = vec![0.0; size];
        for (c, fr) in frames.iter().enumerate() {
            let u0 = interpolate_rows(t, &fr.rows, &self.free_flow);
            for (m, v) in u0.iter().enumerate() {
                for a in 0..3 {
                    b[c * 3 * q + 3 * m + a] = -v[a];
                }
            }
        }
        // the bodies' implicit step with the block's resistance, in the scaled unknowns
        // U' = (V, R Ω): loads m₀ D (F, T), energy m₀ E, stiffness m₀ D J D (D = diag(1, 1/R))
        let scale = |i: usize| if i % 6 < 3 { 1.0 } else { 1.0 / frames[i / 6].radius };
        // d' = h U' the scaled displacement; the torque balanced is the energy's gradient in the
        // rotation vector h Ω
        let velocities = |d: &DVector<f64>| -> Vec<[f64; 6]> {
            (0..nc).map(|c| std::array::from_fn(|i| d[6 * c + i] * scale(6 * c + i) / h)).collect()
        };
        let scaled = |bodies: &[[f64; 6]], l: RigidLoads| {
            let mut force = DVector::zeros(nb);
            for (c, (net, w)) in l.net.iter().zip(bodies).enumerate() {
                let theta = Vector3::new(w[3], w[4], w[5]) * h;
                let torque = body_step::rotation_gradient(theta, Vector3::new(net[3], net[4], net[5]));
                for a in 0..3 {
                    force[6 * c + a] = m0 * net[a];
                    force[6 * c + 3 + a] = m0 * torque[a] * scale(6 * c + 3);
                }
            }
            Loads {
                energy: m0 * l.energy,
                force,
                stiffness: l
                    .stiffness
                    .map(|j| DMatrix::from_fn(nb, nb, |r, c| m0 * j[r * nb + c] * scale(r) * scale(c))),
            }
        };
        let g = reduce_all(&minv(&b[..lam_len]));
        let movement = body_step::advance(&schur, &g, h, BODY_TOL, |d, stiff| {
            let bodies = velocities(d);
            loads(&bodies, stiff).map(|l| scaled(&bodies, l))
        })?
        .map_err(|e| {
            let why = match e {
                NoMovement::Unconverged(r) => format!(
                    "not converged in {} sub-steps of {} Newton iterations (gradient {r:.1e})",
                    body_step::MAX_SPLIT,
                    body_step::MAX_NEWTON
                ),
                NoMovement::NonFinite => "the loads are not finite".to_string(),
            };
            CoreError::invalid(
                "time.dt_s",
                format!("the rigid cells' implicit step: {why}; reduce time.dt_s"),
            )
        })?;
        let k_star = movement.loads.stiffness.as_ref().expect("stiffness at the minimum");
        let body = body_step::positive_part(&(k_star * h));
        let body_rhs = &movement.loads.force + &body * &movement.u;
        b[lam_len..].copy_from_slice(body_rhs.as_slice());
        schur += &body;
        let schur = schur.lu();
        if !schur.is_invertible() {
            return Err(CoreError::invalid(
                "time.marker_spacing",
                "the markers cannot hold the cells' rigid motions",
            )
            .into());
        }
        let all_rows: Vec<usize> = frames.iter().flat_map(|f| f.rows.iter().copied()).collect();
        let products = Cell::new(0usize);
        let failure: RefCell<Option<CoreError>> = RefCell::new(None);
        let op = FnOperator::new(size, |x: &[f64], y: &mut [f64]| {
            products.set(products.get() + 1);
            // fluid: M λ = W A⁻¹ Wᵀ λ, λ = x/m₀
            let lam: Vec<f64> = x[..lam_len].iter().map(|l| l / m0).collect();
            let wv = match responses(whole, t, &all_rows, &[lam]) {
                Ok(mut v) => v.remove(0),
                Err(e) => {
                    failure.borrow_mut().get_or_insert(e);
                    y.fill(f64::NAN);
                    return;
                }
            };
            for (c, fr) in frames.iter().enumerate() {
                let lam = &x[c * 3 * q..(c + 1) * 3 * q];
                let u = &x[lam_len + 6 * c..lam_len + 6 * c + 6];
                for m in 0..q {
                    let rig = fr.rigid(m, u);
                    for a in 0..3 {
                        let i = c * 3 * q + 3 * m + a;
                        y[i] = wv[i] + MOBILITY_FLOOR * lam[3 * m + a] - rig[a];
                    }
                }
                let red = fr.reduce(lam);
                y[lam_len + 6 * c..lam_len + 6 * c + 6].copy_from_slice(red.as_slice());
            }
            let u = DVector::from_column_slice(&x[lam_len..]);
            let ju = &body * u;
            for (yi, v) in y[lam_len..].iter_mut().zip(ju.iter()) {
                *yi += v;
            }
        });
        let prec = |r: &[f64], z: &mut [f64]| {
            let sol = minv(&r[..lam_len]);
            let rhs = DVector::from_column_slice(&r[lam_len..]) - reduce_all(&sol);
            let u = schur.solve(&rhs).unwrap_or_else(|| DVector::from_element(nb, f64::NAN));
            let zu = &zmat * &u;
            for i in 0..lam_len {
                z[i] = sol[i] + zu[i];
            }
            z[lam_len..].copy_from_slice(u.as_slice());
        };
        let mut x = match &self.last {
            Some(last) if last.len() == size => last.clone(),
            _ => vec![0.0; size],
        };
        let opts = GmresOptions { restart: MAX_OUTER, max_iter: MAX_OUTER, rel_tol: self.tol, abs_tol: 0.0 };
        let result = Fgmres::new().solve(&op, &prec, &b, &mut x, &opts);
        solves += products.get();
        if let Some(error) = failure.into_inner() {
            return Err(Unconverged { solves, error });
        }
        let report = result.map_err(|e| Unconverged {
            solves,
            error: CoreError::invalid(
                "time.marker_spacing",
                format!("the rigid cells' constrained solve: {e} (markers too dense for the fluid mesh?)"),
            ),
        })?;
        let iterations = report.iterations;
        // rebuild the kept block once the iterations it has cost beyond a fresh one's outweigh a
        // rebuild (its columns, batched, at about 1/BATCH_GAIN of a single solve each)
        let fresh = *self.fresh_iterations.get_or_insert(iterations);
        if rebuilt {
            self.fresh_iterations = Some(fresh.min(iterations));
            self.excess = 0;
        } else {
            self.excess += iterations.saturating_sub(fresh);
        }
        let stale = self.excess * BATCH_GAIN > block.factor.l_dirty().nrows();
        self.block = (!stale).then_some(block);
        let marker_forces = x[..lam_len].chunks(3).map(|l| [l[0] / m0, l[1] / m0, l[2] / m0]).collect();
        let bodies = frames
            .iter()
            .enumerate()
            .map(|(c, fr)| {
                let u = &x[lam_len + 6 * c..lam_len + 6 * c + 6];
                [u[0], u[1], u[2], u[3] / fr.radius, u[4] / fr.radius, u[5] / fr.radius]
            })
            .collect();
        self.last = Some(x);
        Ok(RigidMotion {
            marker_forces,
            bodies,
            stats: ConstraintStats {
                iterations,
                stokes_solves: solves,
                residual: report.relative_residual,
                rebuilt,
                body_iterations: movement.iterations,
                body_substeps: movement.substeps,
                local_solves,
            },
        })
    }

    /// The markers' loads on the fluid masters for `marker_forces` (pN per marker, cell after
    /// cell; eq. 19).
    pub fn spread(&self, t: &Transfer, cells: &CellSet, marker_forces: &[[f64; 3]]) -> Vec<[f64; 3]> {
        let n = cells.model.n_nodes();
        let mut loads = vec![[0.0; 3]; t.w.cols()];
        for (c, chunk) in marker_forces.chunks(self.markers.len()).enumerate() {
            for (&i, f) in self.markers.iter().zip(chunk) {
                add_spread(t, c * n + i, *f, &mut loads);
            }
        }
        loads
    }
}
