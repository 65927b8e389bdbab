//! What a scene must satisfy before (and while) cells are immersed: a mesh fine enough for the
//! transfer kernel, cells clear of the walls for their stiffened region, and (inflow tube) cells
//! that stay clear of the inlet and outlet.

use nalgebra::{Point3, Vector3};

use ifem_fluid::dofmap::Dof;
use ifem_fluid::mesh::Mesh;
use ifem_fluid::problem::Discretization;

use super::implicit::NodeElements;
use crate::cells::CellSet;
use crate::geometry::{Geometry, TubeDrive};
use crate::transfer::{FluidCloud, SUPPORT_FACTOR, node_extents};
use crate::{CoreError, WallReach};

/// Refuses a mesh too coarse for the transfer kernel: the support (1.6 × the local element
/// extent, [`SUPPORT_FACTOR`]) of the fluid nodes inside any cell's bounding box must not exceed
/// the cell radius along any axis, else the delta function (eqs. 18–19) smears a cell's forces
/// over more than the cell and interpolates a velocity averaged over a region larger than it.
pub fn check_resolution(
    mesh: &Mesh,
    cells: &[Vec<Point3<f64>>],
    radius: f64,
    geometry: &Geometry,
) -> Result<(), CoreError> {
    let extent = node_extents(mesh);
    for (c, x) in cells.iter().enumerate() {
        let (lo, hi) = x
            .iter()
            .fold((Vector3::repeat(f64::INFINITY), Vector3::repeat(f64::NEG_INFINITY)), |(lo, hi), p| {
                (lo.inf(&p.coords), hi.sup(&p.coords))
            });
        let (mid, half) = ((lo + hi) * 0.5, (hi - lo) * 0.5);
        let mut support = Vector3::<f64>::zeros();
        for (n, p) in mesh.nodes.iter().enumerate() {
            let d = geometry.minimum_image(Vector3::from(*p) - mid);
            if (0..3).all(|k| d[k].abs() <= half[k]) {
                support = support.sup(&(extent[n] * SUPPORT_FACTOR));
            }
        }
        if let Some(k) = (0..3).find(|&k| support[k] > radius) {
            return Err(CoreError::MeshTooCoarse {
                field: geometry.mesh_field(),
                cell: c,
                axis: ['x', 'y', 'z'][k],
                support: support[k],
                factor: SUPPORT_FACTOR,
                element: support[k] / SUPPORT_FACTOR,
                radius,
                needed: radius / SUPPORT_FACTOR,
            });
        }
    }
    Ok(())
}

/// The kernel support of the coarsest element along x (µm): the margin a cell keeps from an
/// inlet or outlet.
pub fn support_margin(mesh: &Mesh) -> f64 {
    SUPPORT_FACTOR * node_extents(mesh).iter().fold(0.0f64, |m, e| m.max(e[0]))
}

/// Refuses a cell that reaches a node of prescribed velocity (a no-slip or moving wall, an
/// inlet) the way `reach` says. [`WallReach::Stiffens`], the holdings that stiffen elements: the
/// implicit stiffness goes on every element around a node the cell's particles interpolate from,
/// and if such an element has a wall node the wall holds the whole cell — measured: three discs
/// 2 µm from a tube wall moved at 0.2 µm/s in a 10 µm/s flow, and the blocked flow leaked
/// through the pressure stabilization; a cell needs about 2.6 local element sizes (transfer
/// support 1.6 + one element) of clearance. [`WallReach::Spreads`], the holdings that leave the
/// operator alone (the implicit elastic step, rigid cells at markers, none): only the transfer
/// support must stay clear, or the wall would take part of the forces the particles spread (1.6
/// element sizes). The wall node is reported at its image nearest the particle.
pub fn check_clear_of_walls(
    disc: &Discretization,
    cloud: &FluidCloud,
    cells: &[Vec<Point3<f64>>],
    elements: &NodeElements,
    reach: WallReach,
    geometry: &Geometry,
) -> Result<(), CoreError> {
    let held = |n: usize| (0..3).all(|c| matches!(disc.dofs.dof(n, c), Dof::Fixed(_)));
    for (c, x) in cells.iter().enumerate() {
        let t = cloud.transfer(x)?;
        for (i, p) in x.iter().enumerate() {
            let wall = if reach == WallReach::Stiffens {
                elements
                    .reach(&t.w, i)
                    .flat_map(|(_, els)| els.iter())
                    .flat_map(|&e| disc.mesh.element(e).iter().copied())
                    .find(|&n| held(n))
            } else {
                // the columns of W are master nodes; a periodic image's values are its master's
                let r = t.w.indptr().outer_inds_sz(i);
                t.w.indices()[r].iter().copied().find(|&n| held(n))
            };
            if let Some(n) = wall {
                return Err(CoreError::TooCloseToWall {
                    cell: c,
                    particle: [p.x, p.y, p.z],
                    wall_node: {
                        let q = Vector3::from(disc.mesh.nodes[n]);
                        (p.coords + geometry.minimum_image(q - p.coords)).into()
                    },
                    reach,
                });
            }
        }
    }
    Ok(())
}

/// Stops a run whose cell came within one kernel support (`margin`) of a tube's inlet or
/// outlet (inflow drive only: the prescribed inflow would hold it).
pub fn check_inside(
    geometry: &Geometry,
    cells: &CellSet,
    margin: f64,
    step: usize,
    time: f64,
) -> Result<(), CoreError> {
    let Geometry::Tube(t) = geometry else { return Ok(()) };
    if t.drive != TubeDrive::Inflow {
        return Ok(());
    }
    for (c, x) in cells.positions.iter().enumerate() {
        if let Some(why) = cells.model.surface_positions(x).iter().find_map(|p| geometry.forbidden(p, margin))
        {
            return Err(CoreError::LeftDomain { step, time, cell: c, reason: why });
        }
    }
    Ok(())
}
