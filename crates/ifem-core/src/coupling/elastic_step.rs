//! Deformable cells without the tie's damping: backward Euler in the particle positions
//! (Newren, Fogelson, Guy & Kirby 2007; `../shared/research/coupling-and-cells.md` §3), with the
//! cell-free operator `A` prepared once per run.
//!
//! From xⁿ, with the transfer `W = W(xⁿ)` of the step's start (spreading and interpolation at
//! one configuration, the condition for unconditional stability), the step's end x solves
//!
//! ```text
//! x = Φ_h(xⁿ, v(x)),    v(x) = W u₀ + W A⁻¹ Wᵀ F(x)
//! ```
//!
//! `u₀` the cell-free flow (the walls alone: one solve per run, or per step with a viscosity
//! contrast, [`super::contrast`]), `F` the solid forces at the step's end (eq. 14, the area and
//! volume constraints, tethers, buoyancy, and the aggregation of eq. 15), `Φ_h` the particle
//! motion of [`crate::cells::move_particles`] (rigid part exact, the rest forward). Newton on `R(x) = x − Φ_h(xⁿ, v(x))`:
//!
//! ```text
//! (I + h M K) δ = −R,    M = W A⁻¹ Wᵀ,  K = −∂F/∂x
//! ```
//!
//! (`∂Φ_h/∂v = h` but for the rotation's curvature), solved by GMRES with one Stokes solve of
//! the fixed `A` per product. For `K ≥ 0`, `M K` is similar to `M^½ K M^½`: its spectrum is real
//! and non-negative, so the eigenvalues of `I + h M K` lie in `[1, 1 + h λ_max(MK)]`, and the
//! modes the fluid mesh cannot carry (`M` singular on them) stay where they are. The fixed point
//! is the exact backward Euler step, so a steady deformation does not depend on `h`: nothing
//! damps it (the rigid tie adds `α h d_p`, the element viscosity `α h G ψ_e`). After each step
//! the area and volume multipliers take their augmented-Lagrangian update.
//!
//! `K` is exact (`tests/stiffness.rs`), the aggregation's vertex areas moving with the membrane
//! included (a part that is not symmetric), so Newton converges quadratically; GMRES stops at
//! the Eisenstat–Walker tolerance ([`super::elastic_control`]). Where the zipped faces of an
//! aggregate attract (negative stiffness, an attraction's time scale µ/(2βD_e) ~ 10 µs), `K` is
//! not `≥ 0`: Newton can then fail on a long step and the step is halved, and the halving is
//! remembered. Measured on the settled physiological doublet (2026-12-20): Newton fails on
//! steps above 1.5–3 ms at 1.6 and 0.5 1/s, so such a case costs about its time over 1.5 ms
//! in sub-steps, whatever its shear rate.

use std::cell::{Cell, RefCell};
use std::time::Instant;

use nalgebra::Point3;

use ifem_fluid::StokesFlow;
use ifem_linalg::krylov::{Fgmres, FnOperator, GmresOptions};

use super::elastic_control::forcing;
use super::elastic_precond::ElasticPreconditioner;
use super::step::Substep;
use super::{Coupled, pad};
use crate::cells::{CellSet, Forces, SolidStiffness, move_particles};
use crate::transfer::Transfer;
use crate::{CoreError, Divergence};

/// Most Newton iterations of one step.
const MAX_NEWTON: usize = 25;

/// Halvings of a Newton step before the step is given up.
const MAX_HALVINGS: usize = 7;

/// Most GMRES iterations (Stokes solves) of one Newton iteration.
const MAX_KRYLOV: usize = 400;

/// Largest relative area or volume error a step may end with before its multipliers are
/// updated within the step (the bounds asked are 1 % and 0.5 %).
const CONSTRAINT_TOL: f64 = 1e-3;

/// Most multiplier updates within one step.
const MAX_UPDATES: usize = 10;

/// Most halvings of a step whose Newton iteration fails: the step is then taken as up to
/// 2^MAX_SPLITS sub-steps (a membrane snapping into an adhesive well moves on a time scale
/// µ/(2βD_e) ~ 10 µs, far below a millisecond step; afterwards the step grows back).
pub(super) const MAX_SPLITS: u32 = 10;

/// What an implicit elastic step did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ElasticStats {
    /// Newton iterations.
    pub newton: usize,
    /// GMRES iterations over all Newton iterations (one Stokes solve each).
    pub krylov: usize,
    /// Stokes solves in all (GMRES, residuals, the final field).
    pub stokes_solves: usize,
    /// Final max |R| (µm).
    pub residual: f64,
    /// Sub-steps the step was taken in (1 unless Newton failed on the whole step, or the split
    /// memory started it split).
    pub substeps: usize,
}

impl ElasticStats {
    /// The counts of two consecutive parts of one step; the residual of the later.
    fn then(self, later: Self) -> Self {
        Self {
            newton: self.newton + later.newton,
            krylov: self.krylov + later.krylov,
            stokes_solves: self.stokes_solves + later.stokes_solves,
            residual: later.residual,
            substeps: self.substeps + later.substeps,
        }
    }
}

/// One evaluation of the residual at trial end positions.
struct Evaluation {
    forces: Forces,
    /// Particle velocities v(x) (µm/s).
    velocity: Vec<[f64; 3]>,
    /// Rigid spins of the motion Φ_h.
    spins: Vec<[f64; 3]>,
    /// Φ_h(xⁿ, v(x)), flattened.
    end: Vec<f64>,
    /// R = x − Φ_h(xⁿ, v(x)), flattened.
    residual: Vec<f64>,
}

impl Evaluation {
    fn max_norm(&self) -> f64 {
        self.residual.iter().fold(0.0, |m, r| m.max(r.abs()))
    }

    fn norm(&self) -> f64 {
        self.residual.iter().map(|r| r * r).sum::<f64>().sqrt()
    }
}

/// Whether `IFEM_CORE_TRACE` asks for the Newton iterations on stderr.
pub(super) fn trace() -> bool {
    std::env::var_os("IFEM_CORE_TRACE").is_some()
}

/// `M f = W A⁻¹ Wᵀ f`: the particles' velocity under particle forces `f` (homogeneous walls).
fn mobility(flow: &StokesFlow, t: &Transfer, f: &[[f64; 3]]) -> Result<Vec<[f64; 3]>, CoreError> {
    let loads = pad(flow, t.spread(f)?);
    let u = flow.plain_response(&loads, 1)?;
    t.interpolate(&u[..t.w.cols()])
}

/// `DΦ_h(xⁿ, v)[w]` (flattened) by a forward difference: the perturbed velocities move the
/// particles by about 1e-4 µm more, far above round-off and far below the rotation's curvature.
fn motion_derivative(
    cells: &CellSet,
    start: &[Vec<Point3<f64>>],
    eval: &Evaluation,
    w: &[[f64; 3]],
    h: f64,
) -> Vec<f64> {
    let wmax = w.iter().flatten().fold(0.0f64, |m, a| m.max(a.abs()));
    if wmax == 0.0 {
        return vec![0.0; eval.end.len()];
    }
    let eps = 1e-4 / (h * wmax);
    let v: Vec<[f64; 3]> = eval
        .velocity
        .iter()
        .zip(w)
        .map(|(a, b)| [a[0] + eps * b[0], a[1] + eps * b[1], a[2] + eps * b[2]])
        .collect();
    motion(cells, start, &v, h).0.iter().zip(&eval.end).map(|(a, b)| (a - b) / eps).collect()
}

/// Φ_h(xⁿ, v) flattened, and each cell's rigid spin: `start` moved with the velocities `v`.
fn motion(cells: &CellSet, start: &[Vec<Point3<f64>>], v: &[[f64; 3]], h: f64) -> (Vec<f64>, Vec<[f64; 3]>) {
    let n = cells.model.n_nodes();
    let mut end = Vec::with_capacity(3 * n * start.len());
    let mut spins = Vec::with_capacity(start.len());
    for (c, x) in start.iter().enumerate() {
        let mut x = x.clone();
        let w = move_particles(&cells.model, &mut x, &v[c * n..(c + 1) * n], h);
        spins.push([w.x, w.y, w.z]);
        end.extend(x.iter().flat_map(|p| [p.x, p.y, p.z]));
    }
    (end, spins)
}

fn flat(x: &[Vec<Point3<f64>>]) -> Vec<f64> {
    x.iter().flatten().flat_map(|p| [p.x, p.y, p.z]).collect()
}

fn set_flat(cells: &mut CellSet, y: &[f64]) {
    for (p, c) in cells.positions.iter_mut().flatten().zip(y.chunks(3)) {
        *p = Point3::new(c[0], c[1], c[2]);
    }
}

impl Coupled<'_> {
    /// One implicit elastic step of length `h`, halved (recursively, at most [`MAX_SPLITS`]
    /// times) where Newton does not converge on it: backward Euler's fixed point exists for any
    /// step, but Newton from the predictor need not reach it when an attraction's negative
    /// stiffness outweighs the mobility's damping (`h |M K_attr| ≫ 1`).
    /// The step starts as the sub-steps the last steps needed ([`super::SplitMemory`]).
    pub(super) fn elastic_step(&mut self, h: f64) -> Result<Substep, CoreError> {
        let memory = self.im.split_memory;
        let (pieces, time) = (1u32 << memory.depth, self.time);
        let mut done: Option<(Substep, ElasticStats)> = None;
        let mut reached = memory.depth;
        for k in 0..pieces {
            self.time = time + f64::from(k) * h / f64::from(pieces);
            let piece = self.elastic_split(h / f64::from(pieces), memory.depth);
            self.time = time;
            let (sub, stats, depth) = piece?;
            reached = reached.max(depth);
            done = Some(match done {
                Some((_, before)) => (sub, before.then(stats)),
                None => (sub, stats),
            });
        }
        let (sub, stats) = done.expect("at least one sub-step");
        self.im.split_memory = memory.after(reached);
        self.im.last_elastic = Some(stats);
        Ok(sub)
    }

    /// [`Self::elastic_substep`], split in two halves where it fails; with the deepest split
    /// reached.
    fn elastic_split(&mut self, h: f64, depth: u32) -> Result<(Substep, ElasticStats, u32), CoreError> {
        let saved =
            (self.im.cells.positions.clone(), self.im.cells.multipliers(), self.im.last_velocity.clone());
        match self.elastic_substep(h) {
            Err(CoreError::Diverged { cause: Divergence::Unconverged { .. }, .. }) if depth < MAX_SPLITS => {
                if trace() {
                    eprintln!("implicit elastic: Newton failed at h = {h:e} s: two steps of h/2");
                }
                let (positions, multipliers, velocity) = saved;
                self.im.cells.positions = positions;
                self.im.cells.set_multipliers(&multipliers)?;
                self.im.last_velocity = velocity;
                let (_, first, d1) = self.elastic_split(0.5 * h, depth + 1)?;
                self.time += 0.5 * h;
                let second = self.elastic_split(0.5 * h, depth + 1);
                self.time -= 0.5 * h;
                let (sub, second, d2) = second?;
                Ok((sub, first.then(second), d1.max(d2)))
            }
            r => r.map(|(sub, stats)| (sub, stats, depth)),
        }
    }

    /// One implicit elastic step of length `h` (module docs), without splitting.
    fn elastic_substep(&mut self, h: f64) -> Result<(Substep, ElasticStats), CoreError> {
        let t = self.transfer()?;
        let tol = self.options.newton_tol * self.im.cells.model.membrane.params.shape.radius;
        self.contrast_free_flow()?;
        let free = self.im.free_velocity.as_deref().ok_or_else(|| {
            CoreError::invalid("time.stiffening_form", "the implicit elastic step has no cell-free flow")
        })?;
        let v0 = t.interpolate(&free[..t.w.cols()])?;
        let start = self.im.cells.positions.clone();
        let mut stats = ElasticStats { substeps: 1, ..ElasticStats::default() };
        let mut eval = self.predict(&t, &start, &v0, h, &mut stats)?;
        let mut updates = 0;
        loop {
            eval = self.newton(&t, (&start, &v0), eval, h, tol, &mut stats)?;
            // a load that strains the area or volume past the bound within the step: the
            // multipliers' update inside it (Uzawa), Newton again from the converged positions
            if updates == MAX_UPDATES || self.im.cells.constraint_error()? <= CONSTRAINT_TOL {
                break;
            }
            self.im.cells.update_multipliers()?;
            updates += 1;
            eval = self.evaluate(&t, &start, &v0, h, &mut stats)?;
        }
        stats.residual = eval.max_norm();
        // the field of the step's end: u = A⁻¹(f_walls + Wᵀ F(x))
        let t0 = Instant::now();
        let loads = pad(self.flow, t.spread(&eval.forces.particles)?);
        let field = self.flow.solve(Some(&loads))?;
        stats.stokes_solves += 1;
        self.breakdown.fluid += t0.elapsed().as_secs_f64();
        self.counters.fluid_solves += stats.stokes_solves;
        self.counters.newton_iterations += stats.newton;
        self.counters.krylov_iterations += stats.krylov;
        let (viscosity, flow_rate) = self.geometry.viscosity_observable(&self.flow.disc, &field)?;
        if !viscosity.is_finite() {
            return Err(CoreError::Diverged {
                step: self.steps,
                time: self.time,
                cause: Divergence::NonFinite("wall force"),
                last_good: None,
            });
        }
        self.im.cells.update_multipliers()?;
        self.im.last_velocity = Some(eval.velocity.clone());
        Ok((Substep::new((viscosity, flow_rate), field, eval.velocity, eval.forces, eval.spins), stats))
    }

    /// Newton's start: the first of the motion with the last step's particle velocities and the
    /// cell-free motion whose residual is below the cell-free motion's displacement in the step
    /// (one Stokes solve each); where neither is, the one with the smallest residual of them and
    /// the step's start. In a stiff contact (an attraction's time scale µ/(2βD_e) ~ 10 µs against a
    /// millisecond step) either motion can move the zipped faces far out of their balance: at
    /// 5 1/s with the settled doublet their residuals were 3–80 times the start's.
    fn predict(
        &mut self,
        t: &Transfer,
        start: &[Vec<Point3<f64>>],
        v0: &[[f64; 3]],
        h: f64,
        stats: &mut ElasticStats,
    ) -> Result<Evaluation, CoreError> {
        let last = self.im.last_velocity.take().filter(|v| v.len() == v0.len());
        let scale = h * v0.iter().flatten().fold(0.0f64, |m, a| m.max(a.abs()));
        let mut best: Option<(Evaluation, Vec<Vec<Point3<f64>>>)> = None;
        for guess in [last.as_deref(), Some(v0)].into_iter().flatten() {
            self.im.cells.positions = start.to_vec();
            self.im.cells.advance(guess, h);
            // a guess that tears a cell or leaves the box is no start
            let Ok(e) = self.evaluate(t, start, v0, h, stats) else { continue };
            let good = e.max_norm() <= scale;
            if best.as_ref().is_none_or(|(b, _)| e.max_norm() < b.max_norm()) {
                best = Some((e, self.im.cells.positions.clone()));
            }
            if good {
                break;
            }
        }
        if best.as_ref().is_none_or(|(b, _)| b.max_norm() > scale) {
            self.im.cells.positions = start.to_vec();
            match self.evaluate(t, start, v0, h, stats) {
                Ok(e) if best.as_ref().is_none_or(|(b, _)| e.max_norm() < b.max_norm()) => {
                    best = Some((e, start.to_vec()));
                }
                // the step fails only where no start could be evaluated
                Err(e) if best.is_none() => return Err(e),
                _ => {}
            }
        }
        let (eval, positions) = best.expect("a start was evaluated");
        if trace() {
            eprintln!("implicit elastic: predictor max |R| {:.3e} µm", eval.max_norm());
        }
        self.im.cells.positions = positions;
        Ok(eval)
    }

    /// Newton with a halving line search from `eval` (the residual at the present positions)
    /// to `max |R| ≤ tol`; at most [`MAX_NEWTON`] iterations.
    fn newton(
        &mut self,
        t: &Transfer,
        (start, v0): (&[Vec<Point3<f64>>], &[[f64; 3]]),
        mut eval: Evaluation,
        h: f64,
        tol: f64,
        stats: &mut ElasticStats,
    ) -> Result<Evaluation, CoreError> {
        let mut newton = 0;
        let mut previous = None;
        while eval.max_norm() > tol {
            if newton == MAX_NEWTON {
                return Err(self.unconverged(*stats, eval.max_norm(), tol, h));
            }
            stats.newton += 1;
            newton += 1;
            let krylov = stats.krylov;
            let eta = forcing(eval.norm(), eval.max_norm(), tol, previous);
            previous = Some(eval.norm());
            let delta = self.newton_direction(t, (start, &eval), h, (eta, tol), stats)?;
            let found = self.line_search(t, (start, v0), &eval, &delta, (h, tol), stats);
            let s;
            (eval, s) = found.ok_or_else(|| self.unconverged(*stats, eval.max_norm(), tol, h))?;
            if trace() {
                eprintln!(
                    "implicit elastic: Newton {}: max |R| {:.3e} µm, GMRES {} (η {eta:.1e}), step {s}",
                    stats.newton,
                    eval.max_norm(),
                    stats.krylov - krylov
                );
            }
        }
        Ok(eval)
    }

    /// The first of the steps `s = 1, ½, … 2^−MAX_HALVINGS` along `delta` from the present positions
    /// that lowers ‖R‖ below `eval`'s (or meets `tol`), with its residual; `None`, the positions
    /// unchanged, where none does.
    #[allow(clippy::too_many_arguments)]
    fn line_search(
        &mut self,
        t: &Transfer,
        (start, v0): (&[Vec<Point3<f64>>], &[[f64; 3]]),
        eval: &Evaluation,
        delta: &[f64],
        (h, tol): (f64, f64),
        stats: &mut ElasticStats,
    ) -> Option<(Evaluation, f64)> {
        let y = flat(&self.im.cells.positions);
        let mut s = 1.0;
        for _ in 0..=MAX_HALVINGS {
            let trial: Vec<f64> = y.iter().zip(delta).map(|(a, d)| a + s * d).collect();
            set_flat(&mut self.im.cells, &trial);
            let tried = self.evaluate(t, start, v0, h, stats);
            if trace() {
                match &tried {
                    Ok(e) => {
                        eprintln!("  line search s {s}: |R| {:.3e} against {:.3e}", e.norm(), eval.norm())
                    }
                    Err(err) => eprintln!("  line search s {s}: {err}"),
                }
            }
            match tried {
                Ok(e) if e.norm() < eval.norm() || e.max_norm() <= tol => return Some((e, s)),
                _ => s *= 0.5,
            }
        }
        set_flat(&mut self.im.cells, &y);
        None
    }

    /// The residual at the cells' present (trial) positions: forces there, their velocity with
    /// the start's transfer, and the motion Φ_h from `start`.
    fn evaluate(
        &mut self,
        t: &Transfer,
        start: &[Vec<Point3<f64>>],
        v0: &[[f64; 3]],
        h: f64,
        stats: &mut ElasticStats,
    ) -> Result<Evaluation, CoreError> {
        let forces = self.forces()?;
        let t0 = Instant::now();
        let mut velocity = mobility(self.flow, t, &forces.particles)?;
        stats.stokes_solves += 1;
        self.breakdown.fluid += t0.elapsed().as_secs_f64();
        for (v, a) in velocity.iter_mut().zip(v0) {
            for d in 0..3 {
                v[d] += a[d];
            }
        }
        let cells = &self.im.cells;
        let (end, spins) = motion(cells, start, &velocity, h);
        let residual: Vec<f64> = flat(&cells.positions).iter().zip(&end).map(|(y, p)| y - p).collect();
        if residual.iter().any(|r| !r.is_finite()) {
            return Err(CoreError::Diverged {
                step: self.steps,
                time: self.time,
                cause: Divergence::NonFinite("particle position"),
                last_good: None,
            });
        }
        Ok(Evaluation { forces, velocity, spins, end, residual })
    }

    /// GMRES for `J δ = −R` at the present positions, `J δ = δ + DΦ_h[M K δ]` (the velocity
    /// changes by `−M K δ`). `DΦ_h` is `h` but for the exact rotation of the rigid part, whose
    /// turn `ω h` (0.05 at 10 1/s and h = 10 ms) would otherwise cap Newton's contraction near
    /// `ω h`: it is taken as a difference quotient of the cheap particle motion.
    fn newton_direction(
        &mut self,
        t: &Transfer,
        (start, eval): (&[Vec<Point3<f64>>], &Evaluation),
        h: f64,
        (eta, tol): (f64, f64),
        stats: &mut ElasticStats,
    ) -> Result<Vec<f64>, CoreError> {
        let t0 = Instant::now();
        let k = self.im.cells.stiffness(self.im.aggregation.as_ref())?;
        self.breakdown.solid += t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        self.refresh_preconditioner(t, &k, h);
        let (cells, flow) = (&self.im.cells, &*self.flow);
        let pre = self.im.elastic_precond.as_ref();
        let n = eval.residual.len();
        let failure = RefCell::new(None);
        let products = Cell::new(0usize);
        let op = FnOperator::new(n, |x: &[f64], y: &mut [f64]| {
            products.set(products.get() + 1);
            let s: Vec<[f64; 3]> = x.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
            let mv = cells.apply_stiffness(&k, &s).and_then(|ks| mobility(flow, t, &ks));
            match mv {
                Ok(w) => {
                    let dphi = motion_derivative(cells, start, eval, &w, h);
                    for ((yi, xi), di) in y.iter_mut().zip(x).zip(dphi) {
                        *yi = xi + di;
                    }
                }
                Err(e) => {
                    failure.borrow_mut().get_or_insert(e);
                    y.fill(0.0);
                }
            }
        });
        let precondition = |r: &[f64], z: &mut [f64]| match pre.map(|p| p.apply(flow, r)) {
            Some(Ok(v)) => z.copy_from_slice(&v),
            Some(Err(e)) => {
                failure.borrow_mut().get_or_insert(e);
                z.copy_from_slice(r);
            }
            None => z.copy_from_slice(r),
        };
        let b: Vec<f64> = eval.residual.iter().map(|r| -r).collect();
        let mut delta = vec![0.0; n];
        let opts = GmresOptions { restart: 60, max_iter: MAX_KRYLOV, rel_tol: eta, abs_tol: 0.1 * tol };
        let result = Fgmres::new().solve(&op, &precondition, &b, &mut delta, &opts);
        let seconds = t1.elapsed().as_secs_f64();
        stats.krylov += products.get();
        stats.stokes_solves += products.get();
        self.breakdown.fluid += seconds;
        if let Some(p) = self.im.elastic_precond.as_mut() {
            p.record(products.get());
        }
        if let Some(e) = failure.into_inner() {
            return Err(e);
        }
        match result {
            Ok(_) => Ok(delta),
            // a direction short of the tolerance is still a descent direction: the line search decides
            Err(ifem_linalg::LinalgError::NotConverged { .. }) => Ok(delta),
            Err(e) => Err(ifem_fluid::FluidError::from(e).into()),
        }
    }

    /// Builds the Newton systems' preconditioner at transfer `t`, stiffness `k` and step `h`
    /// where there is none or it is no longer worth its cost ([`ElasticPreconditioner`]);
    /// with the iterative fluid solver (no factor to stiffen) or where the stiffened operator
    /// cannot be factored, GMRES runs without one.
    fn refresh_preconditioner(&mut self, t: &Transfer, k: &SolidStiffness, h: f64) {
        let direct = matches!(self.flow.linear_solver(), ifem_fluid::solver::LinearSolver::Direct(_));
        if !self.options.elastic_preconditioner
            || !direct
            || self.im.elastic_precond.as_ref().is_some_and(|p| p.usable(h))
        {
            return;
        }
        let t0 = Instant::now();
        self.im.elastic_precond = match ElasticPreconditioner::build(self.flow, &self.im.cells, t, k, h) {
            Ok(p) => Some(p),
            Err(e) => {
                if trace() {
                    eprintln!("implicit elastic: no preconditioner ({e})");
                }
                None
            }
        };
        self.counters.preconditioner_builds += 1;
        self.breakdown.fluid += t0.elapsed().as_secs_f64();
        if trace() {
            eprintln!("implicit elastic: preconditioner built in {:.2} s", t0.elapsed().as_secs_f64());
        }
    }

    fn unconverged(&self, stats: ElasticStats, residual: f64, tol: f64, h: f64) -> CoreError {
        CoreError::Diverged {
            step: self.steps + 1,
            time: self.time,
            cause: Divergence::Unconverged { newton: stats.newton, residual, tol, dt: h },
            last_good: None,
        }
    }
}
