//! What a run reports at its end: the summary (µ_eff or µ_app with the parameter set it was
//! measured with, the work done, the tube's results) and the description of the parameter set.

use serde::Serialize;

use super::Run;
use crate::cells::CellMaterial;
use crate::coupling::{Breakdown, Counters, Integrator, Simulation};
use crate::effects::Numbers;
use crate::geometry::{Geometry, radial_average_distance};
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
    /// Largest |A/A0 − 1| of any cell's outer surface at any step.
    pub max_area_drift: f64,
    /// Steps taken.
    pub steps: usize,
    /// Wall-clock seconds per step.
    pub seconds_per_step: f64,
    /// Simulated time (s).
    pub time_s: f64,
    /// Cells.
    pub cells: usize,
    /// Haematocrit (enclosed cell volume / domain volume).
    pub haematocrit: f64,
    /// Fluid mesh nodes.
    pub mesh_nodes: usize,
    /// Shear rate (1/s).
    pub shear_rate_per_s: f64,
    /// Time step (s).
    pub dt_s: f64,
    /// Integrator used.
    pub integrator: Integrator,
    /// How the cells were held ([`crate::coupling::Implicit::holding`]; `"none"` without cells).
    pub holding: String,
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
    /// `"shear box"` or `"tube"`.
    pub geometry: String,
    /// Tube results (absent for the box).
    #[serde(flatten)]
    pub tube: Option<TubeSummary>,
}

/// What a tube run measured (paper §3.4).
#[derive(Debug, Clone, Serialize)]
pub struct TubeSummary {
    /// Apparent viscosity of eq. 23, averaged over `t ≥ average_from_s` (Pa·s).
    pub mu_app_pa_s: f64,
    /// Relative viscosity μ_app / μ_app(plasma alone, same mesh): the mesh's own error in eq. 23
    /// (polygonal section, discrete flow rate) cancels.
    pub mu_rel: f64,
    /// μ_app of plasma alone on the same mesh (Pa·s): μ up to the discretization error.
    pub mu_app_plasma_pa_s: f64,
    /// Radial average distance of the cells at the start (µm).
    pub radial_distance_initial_um: f64,
    /// Radial average distance of the cells at the end (µm, Fig. 20a).
    pub radial_distance_final_um: f64,
    /// Cell-free layer thickness at the end (µm).
    pub cell_free_layer_um: f64,
    /// Flow rate at the end (µm³/s).
    pub flow_rate_um3_s: f64,
    /// Tube diameter (µm).
    pub diameter_um: f64,
    /// Drive.
    pub drive: crate::geometry::TubeDrive,
}

impl Run {
    /// The summary so far.
    pub fn summary(&self) -> Summary {
        let from = self.scene.time.average_from_s;
        let history = &self.state.mu_history;
        let window: Vec<f64> = history.iter().filter(|(t, _)| *t >= from - 1e-12).map(|(_, m)| *m).collect();
        let mu = if window.is_empty() {
            history.last().map_or(f64::NAN, |m| m.1)
        } else {
            window.iter().sum::<f64>() / window.len() as f64
        };
        let box_volume = self.sim.geometry.volume();
        let cell_volume = self.sim.cells().map_or(0.0, |c| c.model.membrane.enclosed_volume());
        let steps = self.sim.steps;
        let last = self.state.last.as_ref();
        Summary {
            title: self.scene.title.clone(),
            parameter_set: self.parameter_set.clone(),
            mu_eff_pa_s: mu,
            mu_plasma_pa_s: self.scene.flow.viscosity_pa_s,
            mu_relative: mu / self.scene.flow.viscosity_pa_s,
            adhesion_energy_final: last.map_or(0.0, |r| r.adhesion_energy),
            max_volume_drift: self.state.max_drift,
            max_area_drift: self.state.max_area_drift,
            steps,
            seconds_per_step: if steps > 0 { self.state.stepping_seconds / steps as f64 } else { 0.0 },
            time_s: self.sim.time,
            cells: self.sim.n_cells(),
            haematocrit: self.sim.n_cells() as f64 * cell_volume / box_volume,
            mesh_nodes: self.sim.flow.disc.mesh.n_nodes(),
            shear_rate_per_s: self.scene.shear_rate_scale(),
            dt_s: self.scene.time.dt_s,
            integrator: self.effects.integrator,
            holding: self.sim.implicit().map_or("none", |i| i.holding()).into(),
            stiffening: last.map_or(self.sim.stiffening(), |r| r.stiffening),
            stability_number: last.and_then(|r| r.stability_number),
            numbers: self.numbers,
            effects: self.effects.reasons.clone(),
            counters: self.sim.counters,
            breakdown: self.sim.breakdown,
            geometry: match self.sim.geometry {
                Geometry::Shear(_) => "shear box".into(),
                Geometry::Tube(_) => "tube".into(),
            },
            tube: match self.sim.geometry {
                Geometry::Tube(t) => {
                    let plasma = self.sim.plasma_observable.unwrap_or(f64::NAN);
                    Some(TubeSummary {
                        mu_app_pa_s: mu,
                        mu_rel: mu / plasma,
                        mu_app_plasma_pa_s: plasma,
                        radial_distance_initial_um: radial_average_distance(self.sim.initial_centers()),
                        radial_distance_final_um: last.and_then(|r| r.radial_distance).unwrap_or(f64::NAN),
                        cell_free_layer_um: last.and_then(|r| r.cell_free_layer).unwrap_or(f64::NAN),
                        flow_rate_um3_s: last.and_then(|r| r.flow_rate).unwrap_or(f64::NAN),
                        diameter_um: t.diameter,
                        drive: t.drive,
                    })
                }
                Geometry::Shear(_) => None,
            },
        }
    }
}

/// Describes the parameter set: aggregation printed or coarse-grained, stiffness, and where the
/// run departs from the paper's Table 1 values.
pub(super) fn parameter_set(scene: &Scene, sim: &Simulation, aggregation: bool) -> String {
    let agg = match (&scene.aggregation, aggregation) {
        (Some(a), true) if a.range == RangeName::CoarseGrained => format!(
            "coarse-grained aggregation (Morse De = {} µJ/m², range {} µm, cutoff {} µm)",
            a.de_uj_per_m2, a.coarse_grained_width_um, a.cutoff_um
        ),
        (Some(a), true) => format!(
            "paper printed values (Morse De = {} µJ/m², β = {} 1/nm, r0 = {} nm, cutoff {} µm)",
            a.de_uj_per_m2, a.beta_per_nm, a.r0_nm, a.cutoff_um
        ),
        _ if scene.cells.is_physiological() => "no aggregation".into(),
        _ => "paper printed values (no aggregation)".into(),
    };
    let agg = if scene.cells.is_physiological() {
        format!("physiological cells (a calibrated preset, not the paper's printed cells); {agg}")
    } else {
        agg
    };
    let material = match scene.material() {
        Ok(CellMaterial::MooneyRivlin(m)) => format!("C1 = {:.4e} Pa, C2 = {:.4e} Pa", m.c1, m.c2),
        Ok(CellMaterial::Yeoh(m)) => format!(
            "Yeoh C1 = {:.4} Pa, C3 = {:.4} Pa, t = {} µm (G_s = {:.2} µN/m)",
            m.c1,
            m.c3,
            scene.cells.thickness(),
            scene.cells.membrane_shear_modulus().unwrap_or(f64::NAN)
        ),
        Err(_) => "material invalid".into(),
    };
    let mesh = match scene.tube() {
        Some(t) => format!(
            "tube D = {} µm, L = {} µm, {:?} drive, ū = {} µm/s; fluid mesh {} nodes (paper Table 3: 25,098–75,678)",
            t.diameter_um,
            t.length_um,
            t.drive,
            t.mean_velocity_um_s,
            sim.flow.disc.mesh.n_nodes()
        ),
        None => {
            format!("fluid mesh {} nodes (paper Table 1: {PAPER_TABLE1_NODES})", sim.flow.disc.mesh.n_nodes())
        }
    };
    format!(
        "{agg}; cells {:?} {material}, R0 = {} µm, {} particles; μ = {} Pa·s; dt = {} s (paper 1e-3); {mesh}",
        scene.cells.stiffness,
        scene.cells.radius(),
        sim.cells().map_or(0, |c| c.model.n_nodes()),
        scene.flow.viscosity_pa_s,
        scene.time.dt_s,
    )
}
