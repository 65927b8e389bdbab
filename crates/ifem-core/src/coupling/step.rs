//! One coupled step (paper §2.3): forces at the particles (eqs. 14–15) → spread to the fluid
//! (eq. 19) → Stokes solve with the implicit term (eqs. 16–17) → interpolate the velocity at the
//! particles (eq. 18) → move them; then the observables and the checks that stop a run
//! (non-finite values, a cell's volume bound, a cell at a tube's outlet).

use std::time::Instant;

use super::admission::check_inside;
use super::constraint::{RigidConstraint, Step};
use super::{Coupled, Implicit, Integrator, Simulation, StepFields, StepReport, master_velocity, pad};
use crate::cells::{CellSet, Forces, Placement};
use crate::geometry::{Geometry, cell_free_layer, radial_average_distance};
use crate::transfer::Transfer;
use crate::{CoreError, Divergence};

/// What a sub-step measured.
pub(super) struct Substep {
    viscosity: f64,
    flow_rate: Option<f64>,
    adhesion: f64,
    elastic: f64,
    spins: Vec<[f64; 3]>,
    fields: StepFields,
}

impl Substep {
    /// What a sub-step with fluid `field`, particle velocities `v` and `forces` measured.
    pub(super) fn new(
        (viscosity, flow_rate): (f64, Option<f64>),
        field: ifem_fluid::FlowField,
        v: Vec<[f64; 3]>,
        forces: Forces,
        spins: Vec<[f64; 3]>,
    ) -> Self {
        Substep {
            viscosity,
            flow_rate,
            adhesion: forces.adhesion_energy,
            elastic: forces.elastic_energy,
            spins,
            fields: StepFields {
                velocity: field.velocity,
                pressure: field.pressure,
                particle_velocity: v,
                tractions: forces.tractions,
            },
        }
    }
}

impl Simulation {
    /// Advances one step of Δt (explicit mode: in sub-steps).
    pub fn step(&mut self) -> Result<StepReport, CoreError> {
        let Some(mut c) = self.coupled() else { return self.plasma_step() };
        let check_due = c.steps % c.options.stability_check_every.max(1) == 0;
        // rigid cells have no explicit elastic part to sub-step
        let one_step = c.im.constraint.is_some() || c.im.implicit == Implicit::ImplicitElastic;
        let (substeps, h) = match c.options.integrator {
            Integrator::Explicit if !one_step => c.explicit_substeps(check_due)?,
            _ => (1, c.options.dt),
        };
        let mut last = None;
        for _ in 0..substeps {
            last = Some(c.substep(h, check_due).map_err(|e| match (e, c.im.unstable()) {
                // a cell torn inside out by an unstable step: say why
                (e @ CoreError::Rkpm(_), Some((stability, alpha))) => CoreError::Diverged {
                    step: c.steps + 1,
                    time: c.time,
                    cause: Divergence::Torn { error: Box::new(e), stability, alpha },
                    last_good: None,
                },
                (e, _) => e,
            })?);
        }
        let Substep { viscosity, flow_rate, adhesion, elastic, spins, fields } =
            last.expect("at least one sub-step");
        // the implicit elastic step splits itself where Newton fails
        let substeps = self.last_elastic().map_or(substeps, |e| e.substeps);
        self.time += self.options.dt;
        self.steps += 1;
        let report = self.report(viscosity, flow_rate, adhesion, elastic, spins, substeps);
        let bound = self.options.max_volume_drift;
        if let Some(im) = &self.immersed {
            let drifted = report.relative_volumes.iter().enumerate().find(|(_, v)| (*v - 1.0).abs() > bound);
            if let Some((c, v)) = drifted {
                return Err(CoreError::Diverged {
                    step: self.steps,
                    time: self.time,
                    cause: Divergence::VolumeBound {
                        cell: c,
                        change: v - 1.0,
                        bound,
                        unstable: im.unstable(),
                    },
                    last_good: None,
                });
            }
            check_inside(&self.geometry, &im.cells, im.margin, self.steps, self.time)?;
        }
        self.last_fields = Some(fields);
        Ok(report)
    }

    /// A step of plasma alone: the operator never changes, so one solve serves every step.
    fn plasma_step(&mut self) -> Result<StepReport, CoreError> {
        let t0 = Instant::now();
        let f = match self.plain_field.take() {
            Some(f) => f,
            None => {
                self.counters.fluid_solves += 1;
                self.flow.solve(None)?
            }
        };
        self.breakdown.fluid += t0.elapsed().as_secs_f64();
        self.time += self.options.dt;
        self.steps += 1;
        let (viscosity, q) = self.geometry.viscosity_observable(&self.flow.disc, &f)?;
        self.last_fields = Some(StepFields {
            velocity: f.velocity.clone(),
            pressure: f.pressure.clone(),
            particle_velocity: Vec::new(),
            tractions: Vec::new(),
        });
        self.plain_field = Some(f);
        Ok(self.report(viscosity, q, 0.0, 0.0, Vec::new(), 1))
    }

    fn report(
        &self,
        viscosity: f64,
        flow_rate: Option<f64>,
        adhesion_energy: f64,
        elastic_energy: f64,
        spins: Vec<[f64; 3]>,
        substeps: usize,
    ) -> StepReport {
        let (mut relative_volumes, mut centers, mut axes) = (Vec::new(), Vec::new(), Vec::new());
        let mut relative_areas = Vec::new();
        let (mut radial_distance, mut cell_free) = (None, None);
        if let Some(im) = &self.immersed {
            let model = &im.cells.model;
            let mut points = Vec::new();
            let mut c_pts = Vec::new();
            for ((x, v0), a0) in im.cells.positions.iter().zip(&im.initial_volumes).zip(&im.initial_areas) {
                relative_volumes.push(model.enclosed_volume(x) / v0);
                relative_areas.push(model.surface_area(x) / a0);
                let c = model.center(x);
                centers.push([c.x, c.y, c.z]);
                c_pts.push(c);
                let a = model.axis(x);
                axes.push([a.x, a.y, a.z]);
                if let Geometry::Tube(_) = self.geometry {
                    points.extend(model.surface_positions(x));
                }
            }
            if let Geometry::Tube(t) = self.geometry {
                radial_distance = Some(radial_average_distance(&c_pts));
                cell_free = cell_free_layer(&points, t.radius(), t.length, 1.0);
            }
        }
        let im = self.immersed.as_ref();
        StepReport {
            time: self.time,
            viscosity,
            adhesion_energy,
            elastic_energy,
            relative_volumes,
            relative_areas,
            centers,
            axes,
            spins,
            substeps,
            stiffening: self.stiffening(),
            stability_number: im.and_then(|im| im.last_lambda),
            flow_rate,
            radial_distance,
            cell_free_layer: cell_free,
            constraint: im.and_then(|im| im.last_constraint),
        }
    }

    /// The total force the current configuration's particles exert, and the total load it puts on
    /// the fluid (pN): equal, since spreading is the adjoint of interpolation (zero without cells).
    pub fn force_balance(&mut self) -> Result<([f64; 3], [f64; 3]), CoreError> {
        let Some(mut c) = self.coupled() else { return Ok(([0.0; 3], [0.0; 3])) };
        let t = c.transfer()?;
        let f = c.forces()?;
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

impl Coupled<'_> {
    /// One coupled update of length `h`.
    fn substep(&mut self, h: f64, check_due: bool) -> Result<Substep, CoreError> {
        if let Some(mut rc) = self.im.constraint.take() {
            let result = self.rigid_substep(&mut rc, h);
            self.im.constraint = Some(rc);
            return result;
        }
        if self.im.implicit == Implicit::ImplicitElastic {
            return self.elastic_step(h);
        }
        let t = self.transfer()?;
        let forces = self.forces()?;
        let t1 = Instant::now();
        let loads = pad(self.flow, t.spread(&forces.particles)?);
        self.breakdown.transfer += t1.elapsed().as_secs_f64();
        if self.im.implicit != Implicit::None {
            self.set_implicit_terms(&t, h)?;
            if check_due {
                self.control_stability(&t, h)?;
            }
        }
        let t4 = Instant::now();
        let field = self.flow.solve(Some(&loads))?;
        self.counters.fluid_solves += 1;
        self.breakdown.fluid += t4.elapsed().as_secs_f64();
        let v = self.interpolate(&t, &field)?;
        let (viscosity, flow_rate) = self.geometry.viscosity_observable(&self.flow.disc, &field)?;
        let spins = self.im.cells.advance(&v, h);
        let cells: &CellSet = &self.im.cells;
        if cells.positions.iter().flatten().any(|p| !p.iter().all(|c| c.is_finite()))
            || !viscosity.is_finite()
        {
            return Err(CoreError::Diverged {
                step: self.steps,
                time: self.time,
                cause: Divergence::NonFinite("particle position or wall force"),
                last_good: None,
            });
        }
        Ok(Substep::new((viscosity, flow_rate), field, v, forces, spins))
    }

    /// One update of rigid cells ([`super::constraint`]): forces → their net force and torque per
    /// cell → the constrained solve with the fixed operator → the field of the markers' forces →
    /// every cell moved rigidly.
    fn rigid_substep(&mut self, rc: &mut RigidConstraint, h: f64) -> Result<Substep, CoreError> {
        let t = self.transfer()?;
        let forces = self.forces()?;
        let im = &mut *self.im;
        // the loads of the moved cells, timed as aggregation
        let (agg, start) = (im.aggregation.as_ref(), &im.cells);
        let load_time = std::cell::Cell::new(0.0);
        let loads = |bodies: &[[f64; 6]], stiff: bool| {
            let t1 = Instant::now();
            let l = if bodies.iter().flatten().all(|v| *v == 0.0) {
                start.rigid_loads(agg, stiff)
            } else {
                let mut moved = start.clone();
                moved.advance_rigid(bodies, h);
                moved.rigid_loads(agg, stiff)
            };
            load_time.set(load_time.get() + t1.elapsed().as_secs_f64());
            l
        };
        let t0 = Instant::now();
        let motion = rc.solve(&Step { flow: self.flow, cells: start, t: &t, loads: &loads, h })?;
        self.breakdown.aggregation += load_time.get();
        self.breakdown.fluid -= load_time.get();
        let loads = pad(self.flow, rc.spread(&t, &im.cells, &motion.marker_forces));
        let field = self.flow.solve(Some(&loads))?;
        self.counters.fluid_solves += motion.stats.stokes_solves + 1;
        self.counters.constraint_iterations += motion.stats.iterations;
        self.breakdown.fluid += t0.elapsed().as_secs_f64();
        let (viscosity, flow_rate) = self.geometry.viscosity_observable(&self.flow.disc, &field)?;
        let cells = &mut im.cells;
        let v = cells.rigid_velocities(&motion.bodies);
        cells.advance_rigid(&motion.bodies, h);
        if motion.bodies.iter().flatten().any(|u| !u.is_finite()) || !viscosity.is_finite() {
            return Err(CoreError::Diverged {
                step: self.steps,
                time: self.time,
                cause: Divergence::NonFinite("rigid cell velocity or wall force"),
                last_good: None,
            });
        }
        let radius = cells.model.membrane.params.shape.radius;
        let moved = motion.bodies.iter().map(|u| h * (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt());
        if let Some((cell, distance)) = moved.enumerate().find(|(_, d)| *d > 0.5 * radius) {
            return Err(CoreError::Diverged {
                step: self.steps + 1,
                time: self.time + h,
                cause: Divergence::Runaway { cell, distance, dt: h },
                last_good: None,
            });
        }
        if let Some((a, b, points)) = overlap(cells) {
            return Err(CoreError::Diverged {
                step: self.steps + 1,
                time: self.time + h,
                cause: Divergence::Overlap { a, b, points, dt: h },
                last_good: None,
            });
        }
        let spins = motion.bodies.iter().map(|u| [u[3], u[4], u[5]]).collect();
        self.im.last_constraint = Some(motion.stats);
        Ok(Substep::new((viscosity, flow_rate), field, v, forces, spins))
    }

    /// The fluid velocity of `field` at the particles (eq. 18).
    fn interpolate(
        &mut self,
        t: &Transfer,
        field: &ifem_fluid::FlowField,
    ) -> Result<Vec<[f64; 3]>, CoreError> {
        let t0 = Instant::now();
        let v = t.interpolate(&master_velocity(self.flow, field))?;
        self.breakdown.transfer += t0.elapsed().as_secs_f64();
        Ok(v)
    }

    /// Forces on all particles at the current positions (pN): solid, then aggregation.
    pub(super) fn forces(&mut self) -> Result<Forces, CoreError> {
        let cells = &self.im.cells;
        let t0 = Instant::now();
        let (mut f, elastic_energy) = cells.solid_forces()?;
        if cells.elasticity {
            self.counters.solid_evaluations += 1;
        }
        self.breakdown.solid += t0.elapsed().as_secs_f64();
        let (mut adhesion_energy, mut tractions) = (0.0, Vec::new());
        if let Some(agg) = &self.im.aggregation {
            let t1 = Instant::now();
            (adhesion_energy, tractions) = cells.add_aggregation(agg, &mut f)?;
            self.counters.neighbour_searches += 1;
            self.breakdown.aggregation += t1.elapsed().as_secs_f64();
        }
        if f.iter().any(|v| !v.iter().all(|c| c.is_finite())) {
            return Err(CoreError::Diverged {
                step: self.steps,
                time: self.time,
                cause: Divergence::NonFinite("solid force"),
                last_good: None,
            });
        }
        Ok(Forces {
            particles: f.iter().map(|v| [v.x, v.y, v.z]).collect(),
            adhesion_energy,
            elastic_energy,
            tractions,
        })
    }
}

/// The first pair of rigid cells whose shapes overlap, with the number of outer-surface points of
/// the one inside the other (exact for rigid cells: each keeps its reference shape; pairs across
/// a periodic face are not looked at).
fn overlap(cells: &CellSet) -> Option<(usize, usize, usize)> {
    let model = &cells.model;
    let shape = &model.membrane.params.shape;
    let reach = 2.0 * shape.radius;
    let placed: Vec<Placement> = cells
        .positions
        .iter()
        .map(|x| Placement { center: model.center(x), rotation: model.rotation(x) })
        .collect();
    for (a, xa) in cells.positions.iter().enumerate() {
        let surface = model.surface_positions(xa);
        for (b, pb) in placed.iter().enumerate() {
            if a == b || (placed[a].center - pb.center).norm() > reach {
                continue;
            }
            let points = surface.iter().filter(|p| pb.contains(shape, p)).count();
            if points > 0 {
                return Some((a, b, points));
            }
        }
    }
    None
}
