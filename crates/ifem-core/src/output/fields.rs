//! The ParaView frames of a run: the fluid on the mesh and the cells' outer surfaces.
//!
//! Fluid (`fluid_NNNNNN.vtu`): the mesh's hex8/tet4 elements with point data `velocity` (µm/s)
//! and `pressure` (Pa) of the step's solve; periodic image nodes carry their master's values.
//! Cells (`cells_NNNNNN.vtu`): every cell's outer-surface triangles with point data
//! `displacement` (µm, from the placed shape), `velocity` (µm/s, the RK interpolant of the
//! particle velocities), `adhesion_traction` (eq. 15, pN/µm²) and `cell_id`. A cell that moved
//! through a periodic face is drawn shifted by whole periods so that its centre lies in the box
//! (cells keep unwrapped coordinates internally, DESIGN §4).

use nalgebra::Vector3;

use crate::CoreError;
use crate::coupling::Simulation;
use crate::output::vtk::{CellType, DataArray, UnstructuredGrid};
use ifem_fluid::element::ElementKind;

/// The fluid frame of the last completed step (`None` before the first step).
pub fn fluid_grid(sim: &Simulation) -> Result<Option<UnstructuredGrid>, CoreError> {
    let Some(f) = sim.last_fields() else { return Ok(None) };
    let mesh = &sim.flow.disc.mesh;
    let mut g = UnstructuredGrid::new(mesh.nodes.clone());
    let kind = match mesh.kind {
        ElementKind::Hex8 => CellType::Hexahedron,
        ElementKind::Tet4 => CellType::Tetra,
    };
    g.add_cells(kind, &mesh.connectivity)?;
    g.point_data.push(DataArray::vectors("velocity", &f.velocity));
    g.point_data.push(DataArray::f64("pressure", 1, f.pressure.clone()));
    Ok(Some(g))
}

/// The cells frame of the current state (`None` without cells).
pub fn cells_grid(sim: &Simulation) -> Result<Option<UnstructuredGrid>, CoreError> {
    let Some(cells) = sim.cells() else { return Ok(None) };
    let model = &cells.model;
    let (n, ns) = (model.n_nodes(), model.n_surface());
    let fields = sim.last_fields();
    let (mut points, mut disp, mut vel, mut trac, mut ids, mut tris) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (c, x) in cells.positions.iter().enumerate() {
        let s = model.surface_positions(x);
        let centre = model.center(x);
        let shift = sim.geometry.wrap_shift(&centre);
        let base = points.len();
        for (j, p) in s.iter().enumerate() {
            let q = p + shift;
            points.push([q.x, q.y, q.z]);
            let d = p - sim.initial_surfaces()[c][j];
            disp.push([d.x, d.y, d.z]);
            ids.push(c as i32);
        }
        match fields.filter(|f| f.particle_velocity.len() == n * cells.positions.len()) {
            Some(f) => {
                let v: Vec<Vector3<f64>> =
                    f.particle_velocity[c * n..(c + 1) * n].iter().map(|v| Vector3::from(*v)).collect();
                let vs = model.surface.interpolate(&v)?;
                vel.extend(vs.iter().map(|v| [v.x, v.y, v.z]));
            }
            None => vel.extend(std::iter::repeat_n([0.0; 3], ns)),
        }
        match fields.filter(|f| f.tractions.len() == ns * cells.positions.len()) {
            Some(f) => trac.extend_from_slice(&f.tractions[c * ns..(c + 1) * ns]),
            None => trac.extend(std::iter::repeat_n([0.0; 3], ns)),
        }
        tris.extend(model.membrane.surface.triangles.iter().flat_map(|t| t.map(|v| base + v)));
    }
    let mut g = UnstructuredGrid::new(points);
    g.add_cells(CellType::Triangle, &tris)?;
    g.point_data.push(DataArray::vectors("displacement", &disp));
    g.point_data.push(DataArray::vectors("velocity", &vel));
    g.point_data.push(DataArray::vectors("adhesion_traction", &trac));
    g.point_data.push(DataArray::i32("cell_id", 1, ids));
    Ok(Some(g))
}
