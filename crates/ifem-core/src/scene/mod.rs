//! Scene files (TOML): what to simulate, with every quantity's unit in its key. A scene has a
//! `[domain]` (the sheared box, the default) or a `[tube]`, never both ([`Region`]).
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

use crate::cells::CellMaterial;
use ifem_aggregation::{InteractionRange, Morse};
use ifem_rkpm::cell::{EvansFung, MembraneParams};

use crate::cells::Placement;
use crate::coupling::{Integrator, StepOptions};
use crate::geometry::{Geometry, ShearBox, Tube};
use crate::{CoreError, positive};

mod cells;
mod region;
mod sections;

pub use cells::{Aggregation, Cells, PlacedCell, RangeName, Rouleau, ShapeName, StiffnessName};
pub use region::{Domain, Region, TubeSection};
pub use sections::{AutoWord, EffectName, EffectsChoice, Flow, IntegratorChoice, Output, Time};

/// A complete scene.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(try_from = "SceneFile", into = "SceneFile")]
pub struct Scene {
    /// Free text shown in logs and summaries.
    pub title: String,
    /// The sheared box or the tube.
    pub region: Region,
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
}

/// A scene as its file writes it: `[domain]` and `[tube]` as two optional tables.
#[derive(Debug, Clone, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
struct SceneFile {
    title: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    domain: Option<Domain>,
    flow: Flow,
    time: Time,
    cells: Cells,
    #[serde(skip_serializing_if = "Option::is_none")]
    aggregation: Option<Aggregation>,
    effects: EffectsChoice,
    output: Output,
    /// A tube instead of the sheared box (paper §3.4); with it, `[domain]` and
    /// `flow.shear_rate_per_s` are not used and must be left out.
    #[serde(skip_serializing_if = "Option::is_none")]
    tube: Option<TubeSection>,
}

impl TryFrom<SceneFile> for Scene {
    type Error = String;
    fn try_from(f: SceneFile) -> Result<Self, String> {
        let region = match (f.domain, f.tube) {
            (Some(_), Some(_)) => {
                return Err("a scene has either a [domain] (the sheared box) or a [tube], not both".into());
            }
            (_, Some(t)) => Region::Tube(t),
            (d, None) => Region::Box(d.unwrap_or_default()),
        };
        let SceneFile { title, flow, time, cells, aggregation, effects, output, .. } = f;
        Ok(Scene { title, region, flow, time, cells, aggregation, effects, output })
    }
}

impl From<Scene> for SceneFile {
    fn from(s: Scene) -> Self {
        let (domain, tube) = match s.region {
            Region::Box(d) => (Some(d), None),
            Region::Tube(t) => (None, Some(t)),
        };
        let Scene { title, flow, time, cells, aggregation, effects, output, .. } = s;
        SceneFile { title, domain, flow, time, cells, aggregation, effects, output, tube }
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

    /// Checks every value, section by section (names the field and the reason).
    pub fn validate(&self) -> Result<(), CoreError> {
        match &self.region {
            Region::Box(d) => d.validate()?,
            Region::Tube(t) => {
                if self.flow.shear_rate_per_s != Flow::default().shear_rate_per_s {
                    return Err(CoreError::invalid(
                        "flow.shear_rate_per_s",
                        "a tube is driven by tube.mean_velocity_um_s, not by a shear rate",
                    ));
                }
                t.validate()?;
            }
        }
        self.flow.validate()?;
        self.geometry().validate()?;
        self.time.validate()?;
        self.cells.validate()?;
        let geometry = self.geometry();
        if let Some(a) = &self.aggregation {
            a.validate(geometry.periods())?;
        }
        self.output.validate()?;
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

    /// The sheared box's table (`None` for a tube).
    pub fn domain(&self) -> Option<&Domain> {
        match &self.region {
            Region::Box(d) => Some(d),
            Region::Tube(_) => None,
        }
    }

    /// See [`Self::domain`].
    pub fn domain_mut(&mut self) -> Option<&mut Domain> {
        match &mut self.region {
            Region::Box(d) => Some(d),
            Region::Tube(_) => None,
        }
    }

    /// The tube's table (`None` for the sheared box).
    pub fn tube(&self) -> Option<&TubeSection> {
        match &self.region {
            Region::Tube(t) => Some(t),
            Region::Box(_) => None,
        }
    }

    /// See [`Self::tube`].
    pub fn tube_mut(&mut self) -> Option<&mut TubeSection> {
        match &mut self.region {
            Region::Tube(t) => Some(t),
            Region::Box(_) => None,
        }
    }

    /// The flow domain: the tube or the sheared box.
    pub fn geometry(&self) -> Geometry {
        match &self.region {
            Region::Tube(t) => Geometry::Tube(Tube {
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
            Region::Box(d) => Geometry::Shear(ShearBox {
                size: d.size_um,
                elements: d.elements,
                band_half_width: d.band_half_width_um,
                band_ratio: d.band_ratio,
                shear_rate: self.flow.shear_rate_per_s,
                viscosity: self.flow.viscosity_pa_s,
            }),
        }
    }

    /// The characteristic shear rate (1/s): the box's γ̇, or the tube's mean wall shear rate of
    /// plasma alone, `4 ū / R` (Poiseuille).
    pub fn shear_rate_scale(&self) -> f64 {
        match &self.region {
            Region::Tube(t) => 4.0 * t.mean_velocity_um_s / (0.5 * t.diameter_um),
            Region::Box(_) => self.flow.shear_rate_per_s,
        }
    }

    /// Velocity and length scales of the Reynolds number (µm/s, µm): the box's wall speed and
    /// height, or the tube's mean velocity and diameter.
    pub fn reynolds_scales(&self) -> (f64, f64) {
        match &self.region {
            Region::Tube(t) => (t.mean_velocity_um_s, t.diameter_um),
            Region::Box(d) => (0.5 * self.flow.shear_rate_per_s * d.size_um[1], d.size_um[1]),
        }
    }

    /// The cell material (preset with overrides).
    pub fn material(&self) -> Result<CellMaterial, CoreError> {
        self.cells.material()
    }

    /// The membrane parameters of every cell.
    pub fn membrane(&self) -> Result<MembraneParams, CoreError> {
        Ok(MembraneParams {
            shape: match self.cells.shape {
                ShapeName::Biconcave => EvansFung::new(self.cells.radius())?,
                ShapeName::Sphere => EvansFung::sphere(self.cells.radius())?,
            },
            thickness: self.cells.thickness(),
            target_nodes: self.cells.nodes(),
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
            marker_spacing: self.time.marker_spacing,
            local_mobility_rings: Some(self.time.local_mobility_rings),
            elastic_preconditioner: self.time.elastic_preconditioner,
            contrast_lag: self.time.contrast_lag,
            ..Default::default()
        }
    }
}
