//! Where the plasma flows: the sheared box of the paper's §3.1–3.2 (Fig. 4b) or the tube of §3.4
//! (Fig. 18), with what each one means for the coupling — mesh, boundary conditions, periodic
//! axes, walls a cell must not cross — and its viscosity observable: eq. 20 in the box, eq. 23
//! in the tube.

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

use ifem_aggregation::Periodicity;
use ifem_fluid::bc::{Dirichlet, Periodic, VelocityValue};
use ifem_fluid::mesh::{Mesh, TubeMesh};
use ifem_fluid::observables::{
    couette_effective_viscosity, flow_rate, mean_pressure, tube_apparent_viscosity,
};
use ifem_fluid::problem::Discretization;
use ifem_fluid::{Axis, BoundaryConditions, BoxMesh, FlowField};

use crate::transfer::PeriodicAxis;
use crate::{CoreError, positive};

/// The sheared box of the paper's §3 (Fig. 4b): `[0, Lx] × [−H/2, H/2] × [−Lz/2, Lz/2]`, walls
/// `y = ±H/2` moving at `±γ̇ H/2` along x, periodic in x and z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShearBox {
    /// Box size (µm).
    pub size: [f64; 3],
    /// Hex8 elements along x, y, z.
    pub elements: [usize; 3],
    /// Half width (µm) of the band `|y| < band` around the shear plane refined along y
    /// (the paper's Fig. 4a); 0 = uniform.
    pub band_half_width: f64,
    /// Element size ratio outside/inside the band (1 = uniform).
    pub band_ratio: f64,
    /// Shear rate γ̇ (1/s).
    pub shear_rate: f64,
    /// Plasma viscosity μ (Pa·s).
    pub viscosity: f64,
}

impl ShearBox {
    /// The hex8 mesh: uniform in x and z, uniform or band-refined in y.
    pub fn mesh(&self) -> Result<BoxMesh, CoreError> {
        let [lx, ly, lz] = self.size;
        let [nx, ny, nz] = self.elements;
        let y = if self.band_ratio > 1.0 && self.band_half_width > 0.0 {
            Axis::refined_band(-0.5 * ly, 0.5 * ly, ny, 0.0, self.band_half_width, self.band_ratio)?
        } else {
            Axis::uniform(-0.5 * ly, 0.5 * ly, ny)?
        };
        Ok(BoxMesh::new(Axis::uniform(0.0, lx, nx)?, y, Axis::uniform(-0.5 * lz, 0.5 * lz, nz)?))
    }

    /// Wall speed U0 = γ̇ H / 2 (µm/s).
    pub fn wall_speed(&self) -> f64 {
        0.5 * self.shear_rate * self.size[1]
    }
}

/// How the tube flow is driven.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TubeDrive {
    /// The paper's: a Poiseuille inflow of the given mean velocity at `x = 0`, a traction-free
    /// outlet at `x = L`; Δp is measured between the inlet and outlet sections.
    Inflow,
    /// Periodic along the axis, driven by the uniform pressure gradient `G = 8 μ ū / R²` that
    /// gives plasma alone the mean velocity ū (no entrance effects; cells may flow forever).
    Periodic,
}

/// A straight tube along x, `0 ≤ x ≤ L`, of diameter D with a no-slip wall (paper §3.4, Fig. 18),
/// meshed by the O-grid of [`TubeMesh`], graded toward the wall.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tube {
    /// Diameter D (µm).
    pub diameter: f64,
    /// Length L (µm).
    pub length: f64,
    /// Mean plasma velocity ū (µm/s): of the inflow, or of plasma alone under the periodic drive.
    pub mean_velocity: f64,
    /// Drive.
    pub drive: TubeDrive,
    /// Plasma viscosity μ (Pa·s).
    pub viscosity: f64,
    /// Elements along each side of the O-grid's central block.
    pub core_elements: usize,
    /// Element layers of the O-ring.
    pub ring_layers: usize,
    /// Thickness ratio of consecutive ring layers (inner over outer, ≥ 1).
    pub ring_ratio: f64,
    /// Elements along the axis.
    pub axial_elements: usize,
}

impl Tube {
    /// Radius R (µm).
    pub fn radius(&self) -> f64 {
        0.5 * self.diameter
    }

    /// The pressure gradient `G = −dp/dx = 8 μ ū / R²` (Pa/µm) of the periodic drive.
    pub fn pressure_gradient(&self) -> f64 {
        8.0 * self.viscosity * self.mean_velocity / self.radius().powi(2)
    }

    /// The O-grid mesh builder.
    pub fn mesh(&self) -> TubeMesh {
        TubeMesh {
            n_core: self.core_elements,
            n_radial: self.ring_layers,
            n_axial: self.axial_elements,
            radial_ratio: self.ring_ratio,
            ..TubeMesh::new(self.radius(), self.length)
        }
    }
}

/// The flow domain of a simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Geometry {
    /// The sheared box.
    Shear(ShearBox),
    /// The tube.
    Tube(Tube),
}

impl From<ShearBox> for Geometry {
    fn from(b: ShearBox) -> Self {
        Geometry::Shear(b)
    }
}

impl From<Tube> for Geometry {
    fn from(t: Tube) -> Self {
        Geometry::Tube(t)
    }
}

impl Geometry {
    /// Checks the parameters (the error names the scene field).
    pub fn validate(&self) -> Result<(), CoreError> {
        match self {
            Geometry::Shear(b) => {
                positive("flow.shear_rate_per_s", b.shear_rate, "1/s")?;
                positive("flow.viscosity_pa_s", b.viscosity, "Pa·s")?;
                for (i, &l) in b.size.iter().enumerate() {
                    positive(&format!("domain.size_um[{i}]"), l, "µm")?;
                }
                if b.elements.contains(&0) {
                    return Err(CoreError::invalid("domain.elements", "need at least one element per axis"));
                }
            }
            Geometry::Tube(t) => {
                positive("tube.diameter_um", t.diameter, "µm")?;
                positive("tube.length_um", t.length, "µm")?;
                positive("tube.mean_velocity_um_s", t.mean_velocity, "µm/s")?;
                positive("flow.viscosity_pa_s", t.viscosity, "Pa·s")?;
                t.mesh().validate()?;
            }
        }
        Ok(())
    }

    /// The scene field that sets the mesh (named by errors about the mesh).
    pub fn mesh_field(&self) -> &'static str {
        match self {
            Geometry::Shear(_) => "domain.elements",
            Geometry::Tube(_) => "tube",
        }
    }

    /// Volume of the domain (µm³): the box, or the tube's π R² L.
    pub fn volume(&self) -> f64 {
        match self {
            Geometry::Shear(b) => b.size.iter().product(),
            Geometry::Tube(t) => std::f64::consts::PI * t.radius().powi(2) * t.length,
        }
    }

    /// Plasma viscosity μ (Pa·s).
    pub fn viscosity(&self) -> f64 {
        match self {
            Geometry::Shear(b) => b.viscosity,
            Geometry::Tube(t) => t.viscosity,
        }
    }

    /// The fluid mesh.
    pub fn mesh(&self) -> Result<Mesh, CoreError> {
        Ok(match self {
            Geometry::Shear(b) => b.mesh()?.build(),
            Geometry::Tube(t) => t.mesh().build()?,
        })
    }

    /// The boundary conditions: moving walls (box); no-slip wall with a Poiseuille inflow and a
    /// traction-free outlet, or periodic with the pressure gradient (tube).
    pub fn boundary_conditions(&self) -> BoundaryConditions {
        match self {
            Geometry::Shear(b) => {
                BoundaryConditions::couette_box(b.wall_speed(), [0.5 * b.size[0], 0.0, 0.0])
            }
            Geometry::Tube(t) => match t.drive {
                TubeDrive::Inflow => BoundaryConditions {
                    dirichlet: vec![
                        Dirichlet::no_slip("wall"),
                        Dirichlet::profile("inlet", inflow_profile(t.radius(), t.mean_velocity)),
                    ],
                    traction_free: vec!["outlet".into()],
                    ..Default::default()
                },
                TubeDrive::Periodic => BoundaryConditions::body_force_driven(
                    &["wall"],
                    vec![Periodic { axis: 0, minus: "inlet".into(), plus: "outlet".into() }],
                    [t.pressure_gradient(), 0.0, 0.0],
                ),
            },
        }
    }

    /// Periodic axes of the fluid look-up (transfer).
    pub fn periodic_axes(&self) -> Vec<PeriodicAxis> {
        match self {
            Geometry::Shear(b) => vec![
                PeriodicAxis { axis: 0, lo: 0.0, length: b.size[0] },
                PeriodicAxis { axis: 2, lo: -0.5 * b.size[2], length: b.size[2] },
            ],
            Geometry::Tube(t) if t.drive == TubeDrive::Periodic => {
                vec![PeriodicAxis { axis: 0, lo: 0.0, length: t.length }]
            }
            Geometry::Tube(_) => Vec::new(),
        }
    }

    /// Period along x, y, z (`None`: not periodic).
    pub fn periods(&self) -> [Option<f64>; 3] {
        let mut p = [None; 3];
        for a in self.periodic_axes() {
            p[a.axis] = Some(a.length);
        }
        p
    }

    /// The aggregation's minimum-image periodicity.
    pub fn aggregation_periodicity(&self) -> Periodicity {
        let [x, _, z] = self.periods();
        Periodicity { x, z }
    }

    /// `d` reduced to its minimum image along the periodic axes.
    pub fn minimum_image(&self, mut d: Vector3<f64>) -> Vector3<f64> {
        for (k, p) in self.periods().iter().enumerate() {
            if let Some(l) = p {
                d[k] -= l * (d[k] / l).round();
            }
        }
        d
    }

    /// The shift by whole periods that brings `c` into the domain (for drawing).
    pub fn wrap_shift(&self, c: &Point3<f64>) -> Vector3<f64> {
        let mut s = Vector3::zeros();
        for a in self.periodic_axes() {
            s[a.axis] = -a.length * ((c[a.axis] - a.lo) / a.length).floor();
        }
        s
    }

    /// Why a cell surface point at `p` is not allowed (a wall crossed, an inlet or outlet too
    /// close), or `None`. `margin` (µm) is the distance kept from an inlet or outlet.
    pub fn forbidden(&self, p: &Point3<f64>, margin: f64) -> Option<String> {
        match self {
            Geometry::Shear(b) => (p.y.abs() >= 0.5 * b.size[1]).then(|| {
                format!(
                    "crosses a wall: surface point at y = {:.3} µm, walls at ±{} µm",
                    p.y,
                    0.5 * b.size[1]
                )
            }),
            Geometry::Tube(t) => {
                let r = p.y.hypot(p.z);
                if r >= t.radius() {
                    return Some(format!(
                        "crosses the tube wall: surface point at r = {r:.3} µm, tube radius {} µm",
                        t.radius()
                    ));
                }
                (t.drive == TubeDrive::Inflow && (p.x < margin || p.x > t.length - margin)).then(|| {
                    format!(
                        "is within {margin:.2} µm (one transfer support) of the inlet or outlet: surface point at x = {:.3} µm, tube 0 … {} µm",
                        p.x, t.length
                    )
                })
            }
        }
    }

    /// Whether a cell centre lies inside the domain.
    pub fn contains(&self, c: &Point3<f64>) -> bool {
        match self {
            Geometry::Shear(b) => {
                let [lx, ly, lz] = b.size;
                c.x >= 0.0 && c.x < lx && c.y.abs() < 0.5 * ly && c.z >= -0.5 * lz && c.z < 0.5 * lz
            }
            Geometry::Tube(t) => c.x >= 0.0 && c.x <= t.length && c.y.hypot(c.z) < t.radius(),
        }
    }

    /// Name of the viscosity observable.
    pub fn observable_name(&self) -> &'static str {
        match self {
            Geometry::Shear(_) => "effective viscosity µ_eff (eq. 20)",
            Geometry::Tube(_) => "apparent viscosity µ_app (eq. 23)",
        }
    }

    /// The viscosity observable of a solved field (Pa·s) and, for the tube, the flow rate
    /// (µm³/s): eq. 20 from the wall reactions in the box; eq. 23 in the tube, from the pressure
    /// drop per length (inflow: mean pressure of the inlet minus the outlet section over L;
    /// periodic: the imposed gradient G) and the flow rate through the inlet section.
    pub fn viscosity_observable(
        &self,
        disc: &Discretization,
        f: &FlowField,
    ) -> Result<(f64, Option<f64>), CoreError> {
        match self {
            Geometry::Shear(b) => {
                let top = disc.reaction_on(f, "y+")?;
                let bottom = disc.reaction_on(f, "y-")?;
                let [lx, ly, lz] = b.size;
                Ok((couette_effective_viscosity(top[0], bottom[0], 0.5 * ly, lx * lz, b.wall_speed()), None))
            }
            Geometry::Tube(t) => {
                let q = flow_rate(&disc.mesh, &f.velocity, "inlet", [1.0, 0.0, 0.0])?;
                let dp_dl = match t.drive {
                    TubeDrive::Inflow => {
                        let pin = mean_pressure(&disc.mesh, &f.pressure, "inlet")?;
                        let pout = mean_pressure(&disc.mesh, &f.pressure, "outlet")?;
                        (pin - pout) / t.length
                    }
                    TubeDrive::Periodic => t.pressure_gradient(),
                };
                Ok((tube_apparent_viscosity(dp_dl, t.radius(), q), Some(q)))
            }
        }
    }
}

/// Radial average distance of the cells (paper Fig. 20a): the mean distance of the cell centres
/// from the tube axis (µm).
pub fn radial_average_distance(centers: &[Point3<f64>]) -> f64 {
    centers.iter().map(|c| c.y.hypot(c.z)).sum::<f64>() / centers.len().max(1) as f64
}

/// Cell-free layer thickness (µm): `R − r_edge`, where `r_edge` is the mean, over axial slabs of
/// width `slab` that contain cell surface points, of the largest radial position of a surface
/// point in the slab (the outer edge of the cell core). `x` is wrapped into `[0, L)` first.
pub fn cell_free_layer(surfaces: &[Point3<f64>], radius: f64, length: f64, slab: f64) -> Option<f64> {
    let n = (length / slab).ceil().max(1.0) as usize;
    let mut edge = vec![f64::NEG_INFINITY; n];
    for p in surfaces {
        let x = p.x.rem_euclid(length);
        let k = ((x / slab) as usize).min(n - 1);
        edge[k] = edge[k].max(p.y.hypot(p.z));
    }
    let filled: Vec<f64> = edge.into_iter().filter(|e| e.is_finite()).collect();
    (!filled.is_empty()).then(|| radius - filled.iter().sum::<f64>() / filled.len() as f64)
}

/// The Poiseuille inflow `u = 2 ū (1 − r²/R²)` along x, exactly zero on the wall's rim nodes
/// (whose r²/R² misses 1 by round-off), so it agrees with the no-slip condition there.
fn inflow_profile(radius: f64, mean: f64) -> VelocityValue {
    VelocityValue::Profile(std::sync::Arc::new(move |x| {
        let s = 1.0 - (x[1] * x[1] + x[2] * x[2]) / (radius * radius);
        [if s > 1e-9 { 2.0 * mean * s } else { 0.0 }, 0.0, 0.0]
    }))
}
