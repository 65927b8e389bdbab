//! Scene files (TOML): what to simulate, with every quantity's unit in its key.
//!
//! Unknown keys are rejected with the key's name; every field has a default (the paper's value
//! where the paper gives one) except the cells, which a scene places explicitly or as rouleaux.
//! Conversions from the paper's CGS units happen here, once: Morse `de_uj_per_m2` (µJ/m² =
//! pN/µm), `beta_per_nm`, `r0_nm`; densities in g/cm³ (× 1e-9 → pN·s²/µm⁴).
//!
//! ```
//! let scene = ifem_core::scene::Scene::from_toml(r#"
//!     [flow]
//!     shear_rate_per_s = 0.5
//!     [[cells.rouleau]]
//!     count = 2
//! "#).unwrap();
//! assert_eq!(scene.placements().unwrap().len(), 2);
//! assert!(ifem_core::scene::Scene::from_toml("[flow]\nshear_rate = 1.0").is_err()); // unknown key
//! ```

use serde::{Deserialize, Serialize};

use ifem_aggregation::{InteractionRange, Morse};
use ifem_rkpm::cell::{EvansFung, MembraneParams};
use ifem_rkpm::material::{MooneyRivlin, Stiffness};

use crate::CoreError;
use crate::cells::Placement;
use crate::coupling::{Integrator, ShearBox, StepOptions, StiffeningForm};
use crate::geometry::{Geometry, Tube, TubeDrive};

/// A complete scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Scene {
    /// Free text shown in logs and summaries.
    pub title: String,
    /// The sheared box.
    pub domain: Domain,
    /// Plasma and shear.
    pub flow: Flow,
    /// Time stepping.
    pub time: Time,
    /// Red cells.
    pub cells: Cells,
    /// Cell–cell aggregation (absent: no aggregation).
    pub aggregation: Option<Aggregation>,
    /// Which effects to simulate.
    pub effects: EffectsChoice,
    /// Outputs.
    pub output: Output,
    /// A tube instead of the sheared box (paper §3.4); with it, `[domain]` and
    /// `flow.shear_rate_per_s` are not used and must be left out.
    pub tube: Option<TubeSection>,
}

/// The tube of the paper's §3.4 (Fig. 18): along x from 0 to L, axis y = z = 0, no-slip wall.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TubeSection {
    /// Diameter D (µm). Default 15 (the paper's Fig. 18–20 case; Table 3: 11, 15, 20, 30).
    pub diameter_um: f64,
    /// Length L (µm). Default 40.
    pub length_um: f64,
    /// Mean velocity ū (µm/s): of the inflow, or of plasma alone under the periodic drive.
    /// Default 10 (the paper's inflow).
    pub mean_velocity_um_s: f64,
    /// `"inflow"` (the paper's: Poiseuille inflow, traction-free outlet) or `"periodic"`
    /// (pressure-driven, no entrance effects). Default inflow.
    pub drive: TubeDrive,
    /// Elements along each side of the O-grid's central block. Default 6.
    pub core_elements: usize,
    /// Element layers of the O-ring toward the wall. Default 4.
    pub ring_layers: usize,
    /// Thickness ratio of consecutive ring layers, inner over outer (finer at the wall). Default 1.2.
    pub ring_ratio: f64,
    /// Elements along the axis. Default 40.
    pub axial_elements: usize,
}

impl Default for TubeSection {
    fn default() -> Self {
        Self {
            diameter_um: 15.0,
            length_um: 40.0,
            mean_velocity_um_s: 10.0,
            drive: TubeDrive::Inflow,
            core_elements: 6,
            ring_layers: 4,
            ring_ratio: 1.2,
            axial_elements: 40,
        }
    }
}

/// The box `[0, Lx] × [−H/2, H/2] × [−Lz/2, Lz/2]`, walls at `y = ±H/2`, periodic in x and z.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Domain {
    /// Box size (µm). Default: the paper's 32 × 20 × 10 µm (§3.2).
    pub size_um: [f64; 3],
    /// Hex8 elements along x, y, z. Default 24 × 24 × 8.
    pub elements: [usize; 3],
    /// Half width (µm) of the band around the shear plane refined along y (paper Fig. 4a). Default 3.
    pub band_half_width_um: f64,
    /// Element size ratio outside/inside the band; 1 = uniform. Default 3.
    pub band_ratio: f64,
}

impl Default for Domain {
    fn default() -> Self {
        Self { size_um: [32.0, 20.0, 10.0], elements: [24, 24, 8], band_half_width_um: 3.0, band_ratio: 3.0 }
    }
}

/// Plasma and wall motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Flow {
    /// Shear rate γ̇ (1/s); walls at ±γ̇H/2. Default 0.5 (the paper's Table 2).
    pub shear_rate_per_s: f64,
    /// Plasma viscosity (Pa·s). Default 1e-3 (the paper's 0.01 poise).
    pub viscosity_pa_s: f64,
    /// Plasma density (g/cm³). Default 1 (paper Table 1).
    pub density_g_cm3: f64,
}

impl Default for Flow {
    fn default() -> Self {
        Self { shear_rate_per_s: 0.5, viscosity_pa_s: 1e-3, density_g_cm3: 1.0 }
    }
}

/// Integrator choice in a scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IntegratorChoice {
    /// Semi-implicit when Δt·G/μ > 1 (always at the paper's values), explicit otherwise.
    Auto,
    /// [`Integrator::SemiImplicit`].
    SemiImplicit,
    /// [`Integrator::Explicit`].
    Explicit,
}

/// Time stepping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Time {
    /// Time step (s). Default 1e-3 (the paper's §3.2).
    pub dt_s: f64,
    /// End time (s). Default 0.1.
    pub end_s: f64,
    /// µ_eff is averaged over `t ≥ average_from_s` (after the transient). Default 0.
    pub average_from_s: f64,
    /// Integrator. Default auto.
    pub integrator: IntegratorChoice,
    /// Largest number of explicit sub-steps per step. Default 1000.
    pub max_substeps: usize,
    /// Steps between stability measurements. Default 50.
    pub stability_check_every: usize,
    /// Initial factor α of the semi-implicit stiffness κ_e = α Δt G ψ_e (dimensionless).
    /// Default 1; raised automatically when the measured stability number exceeds 1.
    pub stiffening: f64,
    /// Raise α when the stability number exceeds 1. Default true; `false` keeps α fixed (for
    /// studying the stability bound: λ > 2 diverges).
    pub adapt_stiffening: bool,
    /// Largest allowed |V/V₀ − 1| of any cell before the run stops as diverged. Default 0.05.
    pub max_volume_drift: f64,
    /// Form of the semi-implicit stiffness: "auto" (default: rigid tie with the direct solver),
    /// "rigid-tie" or "element-viscosity" ([`crate::coupling::StiffeningForm`]).
    pub stiffening_form: StiffeningForm,
}

impl Default for Time {
    fn default() -> Self {
        Self {
            dt_s: 1e-3,
            end_s: 0.1,
            average_from_s: 0.0,
            integrator: IntegratorChoice::Auto,
            max_substeps: 1000,
            stability_check_every: 50,
            stiffening: 1.0,
            adapt_stiffening: true,
            max_volume_drift: 0.05,
            stiffening_form: StiffeningForm::Auto,
        }
    }
}

/// A cell placed explicitly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlacedCell {
    /// Centre (µm).
    pub center_um: [f64; 3],
    /// Disc axis (symmetry axis of the biconcave shape). Default y (disc in the shear plane).
    #[serde(default = "axis_y")]
    pub axis: [f64; 3],
    /// Tether the particles within this depth (µm) of the cell's lowest point (−y) to where they
    /// start: the paper's §3.1 cell "adhered to a flat surface, rotation prohibited". Default: free.
    #[serde(default)]
    pub anchor_depth_um: Option<f64>,
}

fn axis_y() -> [f64; 3] {
    [0.0, 1.0, 0.0]
}

/// A rouleau: `count` cells stacked face to face along `axis`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Rouleau {
    /// Number of cells.
    pub count: usize,
    /// Centre-to-centre spacing (µm). Default 3.96 (paper §3.2).
    pub spacing_um: f64,
    /// Stacking axis (= every cell's disc axis). Default y (the paper's "vertical").
    pub axis: [f64; 3],
    /// Centre of the rouleau (µm). Default the box centre (16, 0, 0).
    pub center_um: [f64; 3],
}

impl Default for Rouleau {
    fn default() -> Self {
        Self { count: 2, spacing_um: 3.96, axis: axis_y(), center_um: [16.0, 0.0, 0.0] }
    }
}

/// Red cells.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Cells {
    /// Cell radius R0 (µm). Default 5 (paper: D = 10 µm).
    pub radius_um: f64,
    /// Outer shape: "biconcave" (Evans–Fung, eq. 1; default) or "sphere" (Einstein's check, eq. 21).
    pub shape: ShapeName,
    /// Particles per cell (target). Default 1743 (paper Table 1).
    pub nodes: usize,
    /// Membrane shell thickness (µm). Default 0.2 (the paper does not state it; DESIGN §4).
    pub thickness_um: f64,
    /// Stiffness preset of §3.3: "hardened", "normal", "soft". Default normal.
    pub stiffness: StiffnessName,
    /// Overrides C1 (Pa) of the preset.
    pub c1_pa: Option<f64>,
    /// Overrides C2 (Pa) of the preset.
    pub c2_pa: Option<f64>,
    /// Cell density (g/cm³). Default 1 (paper Table 1: neutrally buoyant).
    pub density_g_cm3: f64,
    /// Cells placed one by one.
    pub place: Vec<PlacedCell>,
    /// Rouleaux.
    pub rouleau: Vec<Rouleau>,
}

impl Default for Cells {
    fn default() -> Self {
        Self {
            radius_um: 5.0,
            shape: ShapeName::Biconcave,
            nodes: 1743,
            thickness_um: 0.2,
            stiffness: StiffnessName::Normal,
            c1_pa: None,
            c2_pa: None,
            density_g_cm3: 1.0,
            place: Vec::new(),
            rouleau: Vec::new(),
        }
    }
}

/// Cell shape names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShapeName {
    /// The Evans–Fung biconcave disc (paper eq. 1).
    Biconcave,
    /// A sphere of radius R0.
    Sphere,
}

/// Stiffness preset names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StiffnessName {
    /// 5 × normal.
    Hardened,
    /// C1 = 2.57e5 Pa, C2 = 2.57e4 Pa.
    Normal,
    /// normal / 5.
    Soft,
}

/// Interaction range in a scene.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RangeName {
    /// The Morse potential as printed (range of a few nm).
    Printed,
    /// Similarity-scaled to `coarse_grained_width_um`, keeping De (DESIGN §5).
    CoarseGrained,
}

/// Cell–cell aggregation: Morse potential (paper eqs. 9–10, 15).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Aggregation {
    /// Well depth De (µJ/m² = pN/µm). Default 4.1 (paper §2.2).
    pub de_uj_per_m2: f64,
    /// Decay β (1/nm). Default 0.39.
    pub beta_per_nm: f64,
    /// Equilibrium separation r0 (nm). Default 13.
    pub r0_nm: f64,
    /// Printed or coarse-grained range. Default printed.
    pub range: RangeName,
    /// Range (µm) of the coarse-grained potential. Default 0.5.
    pub coarse_grained_width_um: f64,
    /// Cutoff of the surface force (µm). Default 0.5 (paper §2.3).
    pub cutoff_um: f64,
}

impl Default for Aggregation {
    fn default() -> Self {
        Self {
            de_uj_per_m2: 4.1,
            beta_per_nm: 0.39,
            r0_nm: 13.0,
            range: RangeName::Printed,
            coarse_grained_width_um: 0.5,
            cutoff_um: 0.5,
        }
    }
}

/// Effects: `"auto"` or an explicit list.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum EffectsChoice {
    /// `"auto"`: the dimensionless numbers decide.
    Auto(AutoWord),
    /// e.g. `["elasticity", "aggregation", "walls", "periodicity"]`.
    List(Vec<EffectName>),
}

impl Default for EffectsChoice {
    fn default() -> Self {
        EffectsChoice::Auto(AutoWord::Auto)
    }
}

/// The word `auto`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AutoWord {
    /// auto
    Auto,
}

/// One physical effect (DESIGN §6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EffectName {
    /// Fluid inertia (Navier–Stokes).
    Inertia,
    /// Cell elasticity (eq. 14).
    Elasticity,
    /// Cell–cell aggregation (eq. 15).
    Aggregation,
    /// Moving walls (the Couette drive).
    Walls,
    /// Periodic x and z.
    Periodicity,
    /// Buoyancy of cells denser than plasma.
    Gravity,
}

/// Outputs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Output {
    /// Output directory. Default "out/shear".
    pub dir: String,
    /// Observables row every this many steps. Default 1.
    pub every: usize,
    /// ParaView fields (`fields/*.vtu`, `fluid.pvd`, `cells.pvd`) every this many steps and at
    /// the end; 0 = none. Default 10.
    pub fields_every: usize,
    /// Checkpoint (`checkpoint.msgpack`) every this many steps and at the end. Default 10.
    pub checkpoint_every: usize,
}

impl Default for Output {
    fn default() -> Self {
        Self { dir: "out/shear".into(), every: 1, fields_every: 10, checkpoint_every: 10 }
    }
}

/// Largest accepted counts (a typo must not exhaust memory before an error).
const MAX_ELEMENTS: usize = 20_000_000;
const MAX_CELLS: usize = 10_000;
const MAX_PARTICLES: usize = 100_000;

fn positive(field: &str, v: f64, unit: &str) -> Result<f64, CoreError> {
    if v > 0.0 && v.is_finite() {
        Ok(v)
    } else {
        Err(CoreError::invalid(field, format!("must be positive and finite ({unit}), got {v}")))
    }
}

impl Scene {
    /// Parses and validates a scene.
    pub fn from_toml(text: &str) -> Result<Self, CoreError> {
        let scene: Scene = toml::from_str(text)
            .map_err(|e| CoreError::invalid("scene", e.to_string().trim_end().to_string()))?;
        scene.validate()?;
        Ok(scene)
    }

    /// Checks every value (names the field and the reason).
    pub fn validate(&self) -> Result<(), CoreError> {
        if self.tube.is_some() {
            if self.domain != Domain::default() {
                return Err(CoreError::invalid(
                    "domain",
                    "a scene has either a [domain] (the sheared box) or a [tube], not both",
                ));
            }
            if self.flow.shear_rate_per_s != Flow::default().shear_rate_per_s {
                return Err(CoreError::invalid(
                    "flow.shear_rate_per_s",
                    "a tube is driven by tube.mean_velocity_um_s, not by a shear rate",
                ));
            }
            self.geometry().validate()?;
            let n = self.tube.as_ref().map_or(0, |t| {
                (t.core_elements.pow(2) + 4 * t.core_elements * t.ring_layers)
                    .saturating_mul(t.axial_elements)
            });
            if n > MAX_ELEMENTS {
                return Err(CoreError::invalid("tube", format!("{n} elements is more than {MAX_ELEMENTS}")));
            }
        }
        for (i, &l) in self.domain.size_um.iter().enumerate() {
            positive(&format!("domain.size_um[{i}]"), l, "µm")?;
        }
        if let Some(i) = self.domain.elements.iter().position(|&n| n == 0) {
            return Err(CoreError::invalid(&format!("domain.elements[{i}]"), "need at least one element"));
        }
        let total = self.domain.elements.iter().try_fold(1usize, |a, &n| a.checked_mul(n));
        if total.is_none_or(|t| t > MAX_ELEMENTS) {
            return Err(CoreError::invalid(
                "domain.elements",
                format!("{:?} is more than {MAX_ELEMENTS} elements", self.domain.elements),
            ));
        }
        if !(self.domain.band_ratio >= 1.0 && self.domain.band_ratio.is_finite()) {
            return Err(CoreError::invalid(
                "domain.band_ratio",
                format!("must be a finite ratio ≥ 1, got {}", self.domain.band_ratio),
            ));
        }
        if !(self.domain.band_half_width_um >= 0.0 && self.domain.band_half_width_um.is_finite()) {
            return Err(CoreError::invalid("domain.band_half_width_um", "must be finite and ≥ 0 (µm)"));
        }
        positive("flow.shear_rate_per_s", self.flow.shear_rate_per_s, "1/s")?;
        positive("flow.viscosity_pa_s", self.flow.viscosity_pa_s, "Pa·s")?;
        positive("flow.density_g_cm3", self.flow.density_g_cm3, "g/cm³")?;
        positive("time.dt_s", self.time.dt_s, "s")?;
        positive("time.end_s", self.time.end_s, "s")?;
        if self.time.dt_s > self.time.end_s {
            return Err(CoreError::invalid(
                "time.dt_s",
                format!("time step {} s exceeds the end time {} s", self.time.dt_s, self.time.end_s),
            ));
        }
        if !(self.time.average_from_s >= 0.0 && self.time.average_from_s < self.time.end_s) {
            return Err(CoreError::invalid(
                "time.average_from_s",
                format!("must lie in [0, end_s = {}) s, got {}", self.time.end_s, self.time.average_from_s),
            ));
        }
        if self.time.max_substeps == 0 {
            return Err(CoreError::invalid("time.max_substeps", "must be at least 1"));
        }
        if self.time.stability_check_every == 0 {
            return Err(CoreError::invalid("time.stability_check_every", "must be at least 1"));
        }
        positive("cells.radius_um", self.cells.radius_um, "µm")?;
        positive("cells.thickness_um", self.cells.thickness_um, "µm")?;
        positive("cells.density_g_cm3", self.cells.density_g_cm3, "g/cm³")?;
        if !(40..=MAX_PARTICLES).contains(&self.cells.nodes) {
            return Err(CoreError::invalid(
                "cells.nodes",
                format!("need 40 to {MAX_PARTICLES} particles per cell, got {}", self.cells.nodes),
            ));
        }
        let n_cells = self
            .cells
            .place
            .len()
            .saturating_add(self.cells.rouleau.iter().fold(0usize, |a, r| a.saturating_add(r.count)));
        if n_cells > MAX_CELLS {
            return Err(CoreError::invalid("cells", format!("{n_cells} cells is more than {MAX_CELLS}")));
        }
        positive("time.stiffening", self.time.stiffening, "dimensionless")?;
        positive("time.max_volume_drift", self.time.max_volume_drift, "dimensionless")?;
        for (k, v) in [("cells.c1_pa", self.cells.c1_pa), ("cells.c2_pa", self.cells.c2_pa)] {
            if let Some(v) = v {
                if !(v >= 0.0 && v.is_finite()) {
                    return Err(CoreError::invalid(k, format!("must be finite and ≥ 0 (Pa), got {v}")));
                }
            }
        }
        self.material()?;
        for (i, r) in self.cells.rouleau.iter().enumerate() {
            if r.count == 0 {
                return Err(CoreError::invalid(&format!("cells.rouleau[{i}].count"), "must be at least 1"));
            }
            positive(&format!("cells.rouleau[{i}].spacing_um"), r.spacing_um, "µm")?;
        }
        if let Some(a) = &self.aggregation {
            positive("aggregation.de_uj_per_m2", a.de_uj_per_m2, "µJ/m²")?;
            positive("aggregation.beta_per_nm", a.beta_per_nm, "1/nm")?;
            positive("aggregation.r0_nm", a.r0_nm, "nm")?;
            positive("aggregation.cutoff_um", a.cutoff_um, "µm")?;
            positive("aggregation.coarse_grained_width_um", a.coarse_grained_width_um, "µm")?;
            let half = 0.5 * self.domain.size_um[0].min(self.domain.size_um[2]);
            if a.cutoff_um > half {
                return Err(CoreError::invalid(
                    "aggregation.cutoff_um",
                    format!("{} µm exceeds half the periodic box ({half} µm)", a.cutoff_um),
                ));
            }
        }
        if self.output.every == 0 {
            return Err(CoreError::invalid("output.every", "must be at least 1"));
        }
        if self.output.checkpoint_every == 0 {
            return Err(CoreError::invalid("output.checkpoint_every", "must be at least 1"));
        }
        if self.output.dir.trim().is_empty() {
            return Err(CoreError::invalid("output.dir", "must not be empty"));
        }
        let geometry = self.geometry();
        for (i, p) in self.placements()?.iter().enumerate() {
            let c = p.center;
            if !geometry.contains(&c) {
                let domain = match geometry {
                    Geometry::Shear(b) => {
                        let [lx, ly, lz] = b.size;
                        format!("the box [0, {lx}) × (−{0}, {0}) × [−{1}, {1}) µm", 0.5 * ly, 0.5 * lz)
                    }
                    Geometry::Tube(t) => format!("the tube 0 ≤ x ≤ {} µm, r < {} µm", t.length, t.radius()),
                };
                return Err(CoreError::invalid(
                    &format!("cells[{i}]"),
                    format!("centre ({:.3}, {:.3}, {:.3}) µm lies outside {domain}", c.x, c.y, c.z),
                ));
            }
        }
        Ok(())
    }

    /// The flow domain: the tube when the scene has one, else the sheared box.
    pub fn geometry(&self) -> Geometry {
        match &self.tube {
            Some(t) => Geometry::Tube(Tube {
                diameter: t.diameter_um,
                length: t.length_um,
                mean_velocity: t.mean_velocity_um_s,
                drive: t.drive,
                viscosity: self.flow.viscosity_pa_s,
                core_elements: t.core_elements,
                ring_layers: t.ring_layers,
                ring_ratio: t.ring_ratio,
                axial_elements: t.axial_elements,
            }),
            None => Geometry::Shear(self.shear_box()),
        }
    }

    /// The characteristic shear rate (1/s): the box's γ̇, or the tube's mean wall shear rate of
    /// plasma alone, `4 ū / R` (Poiseuille).
    pub fn shear_rate_scale(&self) -> f64 {
        match &self.tube {
            Some(t) => 4.0 * t.mean_velocity_um_s / (0.5 * t.diameter_um),
            None => self.flow.shear_rate_per_s,
        }
    }

    /// Velocity and length scales of the Reynolds number (µm/s, µm): the box's wall speed and
    /// height, or the tube's mean velocity and diameter.
    pub fn reynolds_scales(&self) -> (f64, f64) {
        match &self.tube {
            Some(t) => (t.mean_velocity_um_s, t.diameter_um),
            None => (0.5 * self.flow.shear_rate_per_s * self.domain.size_um[1], self.domain.size_um[1]),
        }
    }

    /// The sheared box.
    pub fn shear_box(&self) -> ShearBox {
        ShearBox {
            size: self.domain.size_um,
            elements: self.domain.elements,
            band_half_width: self.domain.band_half_width_um,
            band_ratio: self.domain.band_ratio,
            shear_rate: self.flow.shear_rate_per_s,
            viscosity: self.flow.viscosity_pa_s,
        }
    }

    /// The cell material (preset with overrides).
    pub fn material(&self) -> Result<MooneyRivlin, CoreError> {
        let preset = MooneyRivlin::preset(match self.cells.stiffness {
            StiffnessName::Hardened => Stiffness::Hardened,
            StiffnessName::Normal => Stiffness::Normal,
            StiffnessName::Soft => Stiffness::Soft,
        });
        Ok(MooneyRivlin::new(self.cells.c1_pa.unwrap_or(preset.c1), self.cells.c2_pa.unwrap_or(preset.c2))?)
    }

    /// The membrane parameters of every cell.
    pub fn membrane(&self) -> Result<MembraneParams, CoreError> {
        Ok(MembraneParams {
            shape: match self.cells.shape {
                ShapeName::Biconcave => EvansFung::new(self.cells.radius_um)?,
                ShapeName::Sphere => EvansFung::sphere(self.cells.radius_um)?,
            },
            thickness: self.cells.thickness_um,
            target_nodes: self.cells.nodes,
            ..Default::default()
        })
    }

    /// All cell placements: explicit ones first, then the rouleaux.
    pub fn placements(&self) -> Result<Vec<Placement>, CoreError> {
        let mut out = Vec::new();
        for (i, c) in self.cells.place.iter().enumerate() {
            if let Some(d) = c.anchor_depth_um {
                positive(&format!("cells.place[{i}].anchor_depth_um"), d, "µm")?;
            }
            out.push(
                Placement::new(c.center_um, c.axis)
                    .map_err(|e| CoreError::invalid(&format!("cells.place[{i}]"), e.to_string()))?,
            );
        }
        for (i, r) in self.cells.rouleau.iter().enumerate() {
            let a = nalgebra::Vector3::from(r.axis);
            if !(a.norm() > 0.0 && a.iter().all(|v| v.is_finite())) {
                return Err(CoreError::invalid(
                    &format!("cells.rouleau[{i}].axis"),
                    "must be a non-zero finite vector",
                ));
            }
            let a = a.normalize();
            for k in 0..r.count {
                let off = (k as f64 - 0.5 * (r.count as f64 - 1.0)) * r.spacing_um;
                let c = nalgebra::Vector3::from(r.center_um) + a * off;
                out.push(Placement::new([c.x, c.y, c.z], r.axis)?);
            }
        }
        Ok(out)
    }

    /// Anchor depth of every placement, in the order of [`Self::placements`].
    pub fn anchors(&self) -> Vec<Option<f64>> {
        let placed = self.cells.place.iter().map(|c| c.anchor_depth_um);
        let rouleaux = self.cells.rouleau.iter().flat_map(|r| std::iter::repeat_n(None, r.count));
        placed.chain(rouleaux).collect()
    }

    /// The Morse potential in use and its cutoff, if aggregation is configured.
    pub fn morse(&self) -> Result<Option<(Morse, f64, String)>, CoreError> {
        let Some(a) = &self.aggregation else { return Ok(None) };
        let base = Morse::from_paper_units(a.de_uj_per_m2, a.beta_per_nm, a.r0_nm)?;
        let range = match a.range {
            RangeName::Printed => InteractionRange::Printed,
            RangeName::CoarseGrained => {
                InteractionRange::CoarseGrained { width_um: a.coarse_grained_width_um }
            }
        };
        let m = range.apply(&base)?;
        Ok(Some((m, a.cutoff_um, range.describe(&base)?)))
    }

    /// Step options for the chosen integrator (resolved by the effects).
    pub fn step_options(&self, integrator: Integrator) -> StepOptions {
        StepOptions {
            dt: self.time.dt_s,
            integrator,
            max_substeps: self.time.max_substeps,
            stability_check_every: self.time.stability_check_every,
            stiffening: self.time.stiffening,
            adapt_stiffening: self.time.adapt_stiffening,
            max_volume_drift: self.time.max_volume_drift,
            form: self.time.stiffening_form,
            ..Default::default()
        }
    }
}
