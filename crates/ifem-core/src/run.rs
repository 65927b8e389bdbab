//! A run of a scene: set-up from the scene, the step loop's observables written to
//! `observables.csv`, and the summary.
//!
//! CSV columns (one row every `output.every` steps and at the last step): `step, time_s,
//! mu_eff_pa_s, adhesion_energy_aj, elastic_energy_aj`, then per cell `c`: `vol_rel_c`
//! (enclosed volume / initial), `x_c, y_c, z_c` (centre, µm, unwrapped), `ax_c, ay_c, az_c`
//! (disc axis), `spin_z_c` (rigid angular velocity about z, 1/s).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use serde::Serialize;

use ifem_fluid::SolverOptions;

use crate::CoreError;
use crate::cells::CellModel;
use crate::coupling::{Breakdown, CellSpec, Counters, Integrator, ShearSimulation, StepReport};
use crate::effects::{Effects, GRAVITY_UM_S2, Numbers};
use crate::scene::{RangeName, Scene};

/// Fluid nodes of the paper's Table 1 mesh.
pub const PAPER_TABLE1_NODES: usize = 88_200;

/// The end-of-run summary.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Scene title.
    pub title: String,
    /// Which parameters were used (printed paper values or coarse-grained, and deviations).
    pub parameter_set: String,
    /// µ_eff of eq. 20 averaged over `t ≥ average_from_s` (Pa·s).
    pub mu_eff_pa_s: f64,
    /// Plasma viscosity (Pa·s).
    pub mu_plasma_pa_s: f64,
    /// µ_eff / µ.
    pub mu_relative: f64,
    /// Adhesion energy at the end (aJ).
    pub adhesion_energy_final: f64,
    /// Largest |V/V0 − 1| of any cell at any step.
    pub max_volume_drift: f64,
    /// Steps taken.
    pub steps: usize,
    /// Wall-clock seconds per step.
    pub seconds_per_step: f64,
    /// Simulated time (s).
    pub time_s: f64,
    /// Cells.
    pub cells: usize,
    /// Haematocrit (enclosed cell volume / box volume).
    pub haematocrit: f64,
    /// Fluid mesh nodes.
    pub mesh_nodes: usize,
    /// Shear rate (1/s).
    pub shear_rate_per_s: f64,
    /// Time step (s).
    pub dt_s: f64,
    /// Integrator used.
    pub integrator: Integrator,
    /// Final factor α of the implicit stiffness.
    pub stiffening: f64,
    /// Last stability number λ_max(Δt B⁻¹ K_f) (< 2 stable).
    pub stability_number: Option<f64>,
    /// Dimensionless numbers.
    pub numbers: Numbers,
    /// Effect decisions.
    pub effects: Vec<String>,
    /// Work done.
    pub counters: Counters,
    /// Seconds per part.
    pub breakdown: Breakdown,
}

/// A scene being run.
pub struct Run {
    /// The scene.
    pub scene: Scene,
    /// Its numbers.
    pub numbers: Numbers,
    /// Its effects.
    pub effects: Effects,
    /// The simulation.
    pub sim: ShearSimulation,
    /// The parameter set, for every result.
    pub parameter_set: String,
    /// Interaction description (log).
    pub interaction: Option<String>,
    out_dir: Option<PathBuf>,
    csv: Option<BufWriter<File>>,
    mu_history: Vec<(f64, f64)>,
    max_drift: f64,
    last: Option<StepReport>,
    started: Instant,
    stepping_seconds: f64,
    cell_volume: f64,
}

fn io(path: &Path, e: std::io::Error) -> CoreError {
    CoreError::Io { path: path.display().to_string(), reason: e.to_string() }
}

impl Run {
    /// Sets up `scene`; observables go to `out_dir/observables.csv` when `out_dir` is given.
    pub fn new(scene: Scene, out_dir: Option<PathBuf>, solver: &SolverOptions) -> Result<Self, CoreError> {
        scene.validate()?;
        let placements = scene.placements()?;
        let (effects, numbers) = Effects::resolve(&scene, placements.len())?;
        let morse = scene.morse()?;
        let interaction = morse.as_ref().map(|m| m.2.clone());
        let mut cell_volume = 0.0;
        let cells = if placements.is_empty() {
            None
        } else {
            let model = Arc::new(CellModel::new(scene.membrane()?)?);
            cell_volume = model.membrane.enclosed_volume();
            let buoyancy = if effects.gravity {
                (scene.cells.density_g_cm3 - scene.flow.density_g_cm3) * 1e-9 * cell_volume * GRAVITY_UM_S2
            } else {
                0.0
            };
            Some(CellSpec {
                model,
                material: scene.material()?,
                placements,
                elasticity: effects.elasticity,
                buoyancy,
                anchors: scene.anchors(),
            })
        };
        let aggregation = if effects.aggregation { morse.map(|(m, cutoff, _)| (m, cutoff)) } else { None };
        let options = scene.step_options(effects.integrator);
        let sim = ShearSimulation::new(scene.shear_box(), cells, aggregation, options, solver)?;
        let parameter_set = parameter_set(&scene, &sim, effects.aggregation);
        let csv = match &out_dir {
            Some(dir) => {
                std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
                let path = dir.join("observables.csv");
                let mut w = BufWriter::new(File::create(&path).map_err(|e| io(&path, e))?);
                let mut header = "step,time_s,mu_eff_pa_s,adhesion_energy_aj,elastic_energy_aj".to_string();
                for c in 0..sim.n_cells() {
                    header.push_str(&format!(
                        ",vol_rel_{c},x_{c}_um,y_{c}_um,z_{c}_um,ax_{c},ay_{c},az_{c},spin_z_{c}_per_s"
                    ));
                }
                writeln!(w, "# {}", parameter_set).map_err(|e| io(&path, e))?;
                writeln!(w, "{header}").map_err(|e| io(&path, e))?;
                Some(w)
            }
            None => None,
        };
        Ok(Self {
            scene,
            numbers,
            effects,
            sim,
            parameter_set,
            interaction,
            out_dir,
            csv,
            mu_history: Vec::new(),
            max_drift: 0.0,
            last: None,
            started: Instant::now(),
            stepping_seconds: 0.0,
            cell_volume,
        })
    }

    /// Steps to reach the end time.
    pub fn total_steps(&self) -> usize {
        (self.scene.time.end_s / self.scene.time.dt_s - 1e-9).ceil() as usize
    }

    /// Whether the end time is reached.
    pub fn finished(&self) -> bool {
        self.sim.steps >= self.total_steps()
    }

    /// One step; writes the CSV row when due.
    pub fn step(&mut self) -> Result<&StepReport, CoreError> {
        let t0 = Instant::now();
        let r = self.sim.step()?;
        self.stepping_seconds += t0.elapsed().as_secs_f64();
        self.mu_history.push((r.time, r.mu_eff));
        for v in &r.relative_volumes {
            self.max_drift = self.max_drift.max((v - 1.0).abs());
        }
        let finished = self.finished();
        let due = self.sim.steps % self.scene.output.every == 0 || finished;
        if let (Some(w), true) = (self.csv.as_mut(), due) {
            let mut line = format!(
                "{},{:.9e},{:.12e},{:.9e},{:.9e}",
                self.sim.steps, r.time, r.mu_eff, r.adhesion_energy, r.elastic_energy
            );
            for c in 0..r.relative_volumes.len() {
                let (p, a) = (r.centers[c], r.axes[c]);
                let spin = r.spins.get(c).map_or(0.0, |s| s[2]);
                line.push_str(&format!(
                    ",{:.12e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e}",
                    r.relative_volumes[c], p[0], p[1], p[2], a[0], a[1], a[2], spin
                ));
            }
            let path = self.out_dir.clone().unwrap_or_default().join("observables.csv");
            writeln!(w, "{line}").map_err(|e| io(&path, e))?;
            if self.sim.steps % (50 * self.scene.output.every) == 0 || finished {
                w.flush().map_err(|e| io(&path, e))?;
            }
        }
        self.last = Some(r);
        Ok(self.last.as_ref().expect("just set"))
    }

    /// The summary so far.
    pub fn summary(&self) -> Summary {
        let from = self.scene.time.average_from_s;
        let window: Vec<f64> =
            self.mu_history.iter().filter(|(t, _)| *t >= from - 1e-12).map(|(_, m)| *m).collect();
        let mu = if window.is_empty() {
            self.mu_history.last().map_or(f64::NAN, |m| m.1)
        } else {
            window.iter().sum::<f64>() / window.len() as f64
        };
        let box_volume: f64 = self.scene.domain.size_um.iter().product();
        let steps = self.sim.steps;
        Summary {
            title: self.scene.title.clone(),
            parameter_set: self.parameter_set.clone(),
            mu_eff_pa_s: mu,
            mu_plasma_pa_s: self.scene.flow.viscosity_pa_s,
            mu_relative: mu / self.scene.flow.viscosity_pa_s,
            adhesion_energy_final: self.last.as_ref().map_or(0.0, |r| r.adhesion_energy),
            max_volume_drift: self.max_drift,
            steps,
            seconds_per_step: if steps > 0 { self.stepping_seconds / steps as f64 } else { 0.0 },
            time_s: self.sim.time,
            cells: self.sim.n_cells(),
            haematocrit: self.sim.n_cells() as f64 * self.cell_volume / box_volume,
            mesh_nodes: self.sim.flow.disc.mesh.n_nodes(),
            shear_rate_per_s: self.scene.flow.shear_rate_per_s,
            dt_s: self.scene.time.dt_s,
            integrator: self.effects.integrator,
            stiffening: self.last.as_ref().map_or(self.sim.options.stiffening, |r| r.stiffening),
            stability_number: self.last.as_ref().and_then(|r| r.stability_number),
            numbers: self.numbers,
            effects: self.effects.reasons.clone(),
            counters: self.sim.counters,
            breakdown: self.sim.breakdown,
        }
    }

    /// Wall-clock seconds since set-up finished.
    pub fn elapsed(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    /// Flushes the CSV and writes `summary.json` next to it.
    pub fn finish(&mut self) -> Result<Summary, CoreError> {
        let s = self.summary();
        if let Some(dir) = &self.out_dir {
            let csv_path = dir.join("observables.csv");
            if let Some(w) = self.csv.as_mut() {
                w.flush().map_err(|e| io(&csv_path, e))?;
            }
            let path = dir.join("summary.json");
            let text =
                serde_json::to_string_pretty(&s).map_err(|e| CoreError::invalid("summary", e.to_string()))?;
            std::fs::write(&path, text).map_err(|e| io(&path, e))?;
        }
        Ok(s)
    }
}

/// Describes the parameter set: aggregation printed or coarse-grained, stiffness, and where the
/// run departs from the paper's Table 1 values.
fn parameter_set(scene: &Scene, sim: &ShearSimulation, aggregation: bool) -> String {
    let agg = match (&scene.aggregation, aggregation) {
        (Some(a), true) if a.range == RangeName::CoarseGrained => format!(
            "coarse-grained aggregation (Morse De = {} µJ/m², range {} µm, cutoff {} µm)",
            a.de_uj_per_m2, a.coarse_grained_width_um, a.cutoff_um
        ),
        (Some(a), true) => format!(
            "paper printed values (Morse De = {} µJ/m², β = {} 1/nm, r0 = {} nm, cutoff {} µm)",
            a.de_uj_per_m2, a.beta_per_nm, a.r0_nm, a.cutoff_um
        ),
        _ => "paper printed values (no aggregation)".into(),
    };
    let m = scene.material().map(|m| (m.c1, m.c2)).unwrap_or((f64::NAN, f64::NAN));
    format!(
        "{agg}; cells {:?} C1 = {:.4e} Pa, C2 = {:.4e} Pa, R0 = {} µm, {} particles; μ = {} Pa·s; dt = {} s (paper 1e-3); fluid mesh {} nodes (paper Table 1: {PAPER_TABLE1_NODES})",
        scene.cells.stiffness,
        m.0,
        m.1,
        scene.cells.radius_um,
        sim.cells.as_ref().map_or(0, |c| c.model.n_nodes()),
        scene.flow.viscosity_pa_s,
        scene.time.dt_s,
        sim.flow.disc.mesh.n_nodes()
    )
}
