//! The implicit term of the semi-implicit step, `B = A + K̃` (module docs of [`crate::coupling`]):
//! the form resolved once at set-up ([`Implicit`]), the elements a cell stiffens
//! ([`NodeElements`]), and the assembly of `K̃` for a step — the rigid tie, or the element
//! viscosity with its rigid coarse space, plus the tethers' drag.

use std::ops::Range;

use nalgebra::Point3;
use sprs::CsMat;

use ifem_fluid::StokesFlow;
use ifem_fluid::deflation::RigidGroup;
use ifem_fluid::mesh::Mesh;
use ifem_fluid::tie::{RigidTie, TiePoint};
use ifem_rkpm::material::Material;
use ifem_rkpm::solid::Parallelism;

use super::options::{Integrator, StepOptions, StiffeningForm};
use crate::CoreError;
use crate::cells::CellSet;
use crate::geometry::Geometry;
use crate::transfer::Transfer;

/// The implicit stiffness in use, resolved at set-up from [`StiffeningForm`], the integrator,
/// the fluid solver and the cells.
#[derive(Debug, Clone, PartialEq)]
pub enum Implicit {
    /// `B = A`: the explicit integrator, or cells with neither elasticity nor tethers.
    None,
    /// Each cell's particle velocities tied to its rigid motion with stiffness `α Δt d_p`.
    RigidTie {
        /// Row sums `d_p = Σ_q ‖K_pq‖_F` of the reference cell's elastic tangent (pN/µm):
        /// `vᵀ K v ≤ Σ_p d_p |v_p|²` (Cauchy–Schwarz), so the tie bounds `Δt K` and the step is
        /// stable for α ≥ 1.
        row_sums: Vec<f64>,
    },
    /// Rigid cells held by the no-slip constraint at their markers ([`super::constraint`]):
    /// `B = A`, prepared once.
    RigidCells,
    /// Deformable cells, backward Euler in the particle positions ([`super::elastic_step`]):
    /// `B = A`, prepared once.
    ImplicitElastic,
    /// κ_e = α Δt G ψ_e on the elements the particles' supports touch (with the tethers' drag).
    ElementViscosity {
        /// Shear modulus G of the cells (Pa); `None`: passive cells, only the tethers' drag.
        modulus: Option<f64>,
        /// Volume of every fluid element (µm³).
        element_volume: Vec<f64>,
    },
}

impl Implicit {
    /// How the cells are held, as the run's summary names it: `"rigid-cells"`, `"rigid-tie"`,
    /// `"element-viscosity"`, `"implicit-elastic"` or `"none"` (the scene's
    /// `time.stiffening_form` values).
    pub fn holding(&self) -> &'static str {
        match self {
            Implicit::None => "none",
            Implicit::RigidTie { .. } => "rigid-tie",
            Implicit::RigidCells => "rigid-cells",
            Implicit::ImplicitElastic => "implicit-elastic",
            Implicit::ElementViscosity { .. } => "element-viscosity",
        }
    }

    /// Whether the form stiffens the fluid elements around the cells (the tie, the element
    /// viscosity); the others leave `B = A`.
    pub fn stiffens_elements(&self) -> bool {
        matches!(self, Implicit::RigidTie { .. } | Implicit::ElementViscosity { .. })
    }

    /// Resolves the form asked for in `options` with a direct (`direct`) or iterative fluid
    /// solver on `mesh`, for `cells`.
    pub fn resolve(
        options: &StepOptions,
        direct: bool,
        cells: &CellSet,
        mesh: &Mesh,
    ) -> Result<Self, CoreError> {
        let tied = match options.form {
            StiffeningForm::RigidCells => return Ok(Implicit::RigidCells),
            StiffeningForm::ImplicitElastic if !cells.elasticity => {
                return Err(CoreError::invalid(
                    "time.stiffening_form",
                    "implicit-elastic needs elastic cells (elasticity is off)",
                ));
            }
            StiffeningForm::ImplicitElastic => return Ok(Implicit::ImplicitElastic),
            StiffeningForm::Auto => direct && cells.elasticity,
            StiffeningForm::RigidTie if !direct => {
                return Err(CoreError::invalid(
                    "time.stiffening_form",
                    "rigid-tie needs the direct fluid solver; use element-viscosity with the iterative one",
                ));
            }
            StiffeningForm::RigidTie => cells.elasticity,
            StiffeningForm::ElementViscosity => false,
        };
        if options.integrator == Integrator::Explicit || !cells.is_stiff() {
            return Ok(Implicit::None);
        }
        if tied {
            let tangent =
                cells.model.solid.tangent(&cells.material, &cells.positions[0], Parallelism::Rayon)?;
            let row_sums = (0..tangent.n_rows())
                .map(|i| (tangent.row_ptr[i]..tangent.row_ptr[i + 1]).map(|b| tangent.blocks[b].norm()).sum())
                .collect();
            return Ok(Implicit::RigidTie { row_sums });
        }
        let element_volume = (0..mesh.n_elements())
            .map(|e| {
                let x: Vec<[f64; 3]> = mesh.element(e).iter().map(|&n| mesh.nodes[n]).collect();
                ifem_fluid::assembly::element_volume(mesh.kind, &x)
            })
            .collect();
        Ok(Implicit::ElementViscosity {
            modulus: cells.elasticity.then(|| cells.material.shear_modulus()),
            element_volume,
        })
    }
}

/// The elements around every master node: where a particle interpolating from that node puts
/// its implicit stiffness (the transfer support plus one element).
#[derive(Debug, Clone, PartialEq)]
pub struct NodeElements {
    of: Vec<Vec<usize>>,
}

impl NodeElements {
    /// The elements around each master node of `mesh` (`master`: node → master node).
    pub fn new(mesh: &Mesh, master: &[usize]) -> Self {
        let mut of = vec![Vec::new(); mesh.n_nodes()];
        for e in 0..mesh.n_elements() {
            for &n in mesh.element(e) {
                of[master[n]].push(e);
            }
        }
        for list in &mut of {
            list.sort_unstable();
            list.dedup();
        }
        Self { of }
    }

    /// For particle (row) `i` of `w`: each node it interpolates from, with its weight and the
    /// elements around that node — the elements the particle stiffens.
    pub fn reach<'a>(&'a self, w: &'a CsMat<f64>, i: usize) -> impl Iterator<Item = (f64, &'a [usize])> + 'a {
        debug_assert!(w.is_csr(), "the transfer has a row per particle");
        let r = w.indptr().outer_inds_sz(i);
        w.indices()[r.clone()].iter().zip(&w.data()[r]).map(move |(&j, &wj)| (wj, self.of[j].as_slice()))
    }

    /// The elements the particles `rows` of `w` stiffen, sorted, each once.
    pub fn stiffened(&self, w: &CsMat<f64>, rows: Range<usize>) -> Vec<usize> {
        let mut elements: Vec<usize> =
            rows.flat_map(|i| self.reach(w, i).flat_map(|(_, els)| els.iter().copied())).collect();
        elements.sort_unstable();
        elements.dedup();
        elements
    }
}

/// Sets the implicit term `K̃` of a step of length `h` at transfer `t` with factor α into `flow`
/// (one refactorization; `ah` = α h); nothing for [`Implicit::None`]. Returns whether it factored.
pub fn set_terms(
    flow: &mut StokesFlow,
    implicit: &Implicit,
    cells: &CellSet,
    elements: &NodeElements,
    geometry: &Geometry,
    t: &Transfer,
    ah: f64,
) -> Result<bool, CoreError> {
    let drag = tether_drag(cells, t, ah);
    match implicit {
        Implicit::None | Implicit::RigidCells | Implicit::ImplicitElastic => return Ok(false),
        Implicit::RigidTie { row_sums } => {
            flow.set_added_terms_tied(&drag, &rigid_tie(cells, t, ah, row_sums))?;
        }
        Implicit::ElementViscosity { modulus, element_volume } => {
            let kappa = match modulus {
                Some(g) => element_viscosity(cells, elements, element_volume, t, ah * g),
                None => Vec::new(),
            };
            let groups = if flow.linear_solver().is_direct() {
                Vec::new()
            } else {
                rigid_groups(flow, cells, elements, geometry, t)
            };
            flow.set_added_terms_with_groups(&kappa, &drag, &groups)?;
        }
    }
    Ok(true)
}

/// The element viscosity κ_e = α Δt G ψ_e (Pa·s, `scale` = α Δt G) on the elements the
/// particles stiffen: each particle's volume shared over them with its transfer weights.
fn element_viscosity(
    cells: &CellSet,
    elements: &NodeElements,
    element_volume: &[f64],
    t: &Transfer,
    scale: f64,
) -> Vec<(usize, f64)> {
    let vols = &cells.model.membrane.volumes;
    let n = vols.len();
    let mut acc = vec![0.0; element_volume.len()];
    for i in 0..t.w.rows() {
        let total: f64 = elements.reach(&t.w, i).map(|(w, _)| w.abs()).sum();
        if total == 0.0 {
            continue;
        }
        let share = scale * vols[i % n] / total;
        for (w, els) in elements.reach(&t.w, i) {
            let c = share * w.abs() / els.len() as f64;
            for &e in els {
                acc[e] += c;
            }
        }
    }
    acc.iter().enumerate().filter(|(_, k)| **k > 0.0).map(|(e, k)| (e, k / element_volume[e])).collect()
}

/// The implicit drag of the tethers, `β_J = α h Σ_I k_I S_I |w_IJ|` (S_I = Σ_J |w_IJ|, `ah` = α h),
/// which bounds the tethers' stiffness seen by the fluid, `h Wᵀ k W ≤ diag β` (Cauchy–Schwarz).
fn tether_drag(cells: &CellSet, t: &Transfer, ah: f64) -> Vec<(usize, f64)> {
    let mut beta = std::collections::BTreeMap::new();
    for tether in &cells.tethers {
        let row = t.w.outer_view(tether.particle).expect("row");
        let s: f64 = row.iter().map(|(_, w)| w.abs()).sum();
        for (j, &w) in row.iter() {
            *beta.entry(j).or_insert(0.0) += ah * tether.stiffness * s * w.abs();
        }
    }
    beta.into_iter().collect()
}

/// The stiff region of every cell as a rigid group for the iterative solver's coarse space:
/// all nodes of the elements the cell stiffens, with positions taken as minimum images about
/// the cell centre (continuous across periodic faces).
fn rigid_groups(
    flow: &StokesFlow,
    cells: &CellSet,
    elements: &NodeElements,
    geometry: &Geometry,
    t: &Transfer,
) -> Vec<RigidGroup> {
    let mesh = &flow.disc.mesh;
    let master = &flow.disc.dofs.master;
    let n = cells.model.n_nodes();
    cells
        .positions
        .iter()
        .enumerate()
        .map(|(c, x)| {
            let centre = cells.model.center(x);
            let mut nodes: Vec<usize> = elements
                .stiffened(&t.w, c * n..(c + 1) * n)
                .iter()
                .flat_map(|&e| mesh.element(e).iter().map(|&v| master[v]))
                .collect();
            nodes.sort_unstable();
            nodes.dedup();
            let positions = nodes
                .iter()
                .map(|&j| {
                    let p = centre + geometry.minimum_image(Point3::from(mesh.nodes[j]) - centre);
                    [p.x, p.y, p.z]
                })
                .collect();
            RigidGroup { nodes, positions }
        })
        .collect()
}

/// The rigid tie of a step: every particle to its cell's rigid motion about the cell centre,
/// stiffness `k_p = α h d_p` (`ah` = α h).
fn rigid_tie(cells: &CellSet, t: &Transfer, ah: f64, row_sums: &[f64]) -> RigidTie {
    let n = cells.model.n_nodes();
    let mut points = Vec::with_capacity(n * cells.len());
    for (c, x) in cells.positions.iter().enumerate() {
        let centre = cells.model.center(x);
        for (i, p) in x.iter().enumerate() {
            let r = p - centre;
            let row = t.w.outer_view(c * n + i).expect("row");
            points.push(TiePoint {
                body: c,
                arm: [r.x, r.y, r.z],
                stiffness: ah * row_sums[i],
                weights: row.iter().map(|(j, &w)| (j, w)).collect(),
            });
        }
    }
    RigidTie { bodies: cells.len(), points }
}
