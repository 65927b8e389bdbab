//! The red cells of a run: one reference membrane shared by all cells (ifem-rkpm, paper §2.1),
//! and every cell's particle positions, kept continuous (unwrapped) across periodic faces
//! (DESIGN §4) so deformation gradients never see the periodic jump.
//!
//! A cell is placed by a centre and a disc axis: the reference shell (axis `z`) is rotated so
//! that its `z` axis becomes the given axis. The SCNI solid is total Lagrangian and its
//! Mooney–Rivlin energy is frame invariant, so a rigidly placed cell is stress free and one
//! [`MeshfreeSolid`] serves every cell.

use nalgebra::{Matrix3, Point3, Rotation3, Unit, Vector3};
use rayon::prelude::*;

use ifem_rkpm::cell::{EvansFung, Membrane, MembraneParams};
use ifem_rkpm::shape::ShapeTable;
use ifem_rkpm::solid::MeshfreeSolid;

use crate::CoreError;

/// The shared reference cell: particles, integration, outer surface.
#[derive(Debug)]
pub struct CellModel {
    /// The membrane shell (reference configuration, axis z, centred at the origin).
    pub membrane: Membrane,
    /// Its SCNI solid.
    pub solid: MeshfreeSolid,
    /// RK shape functions of the particles at the outer-surface vertices.
    pub surface: ShapeTable,
}

/// Placement of one cell: centre (µm) and rotation taking the reference axis z to the disc axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    /// Centre, µm.
    pub center: Point3<f64>,
    /// Rotation of the reference cell.
    pub rotation: Rotation3<f64>,
}

impl Placement {
    /// A cell centred at `center` whose disc axis (the symmetry axis of the biconcave shape) is `axis`.
    pub fn new(center: [f64; 3], axis: [f64; 3]) -> Result<Self, CoreError> {
        let a = Vector3::from(axis);
        if !(a.iter().all(|v| v.is_finite()) && a.norm() > 0.0) || center.iter().any(|v| !v.is_finite()) {
            return Err(CoreError::invalid(
                "cells.axis",
                format!("need a finite centre and a non-zero finite axis, got {center:?}, {axis:?}"),
            ));
        }
        let rotation = Rotation3::rotation_between(&Vector3::z(), &a).unwrap_or_else(|| {
            // a = −z: half turn about x
            Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        });
        Ok(Self { center: Point3::from(center), rotation })
    }

    /// Whether `p` lies strictly inside the reference shape `shape` placed here.
    pub fn contains(&self, shape: &EvansFung, p: &Point3<f64>) -> bool {
        let q = self.rotation.inverse() * (p - self.center);
        let r = q.x.hypot(q.y);
        r < shape.radius && q.z.abs() < shape.half_thickness(r)
    }
}

impl CellModel {
    /// Builds the reference membrane, its solid and its surface shape functions.
    pub fn new(params: MembraneParams) -> Result<Self, CoreError> {
        let membrane = Membrane::new(params)?;
        let solid = membrane.solid()?;
        let surface = membrane.surface_shapes()?;
        Ok(Self { membrane, solid, surface })
    }

    /// Particles per cell.
    pub fn n_nodes(&self) -> usize {
        self.membrane.len()
    }

    /// Outer-surface vertices per cell.
    pub fn n_surface(&self) -> usize {
        self.membrane.surface_len()
    }

    /// Particle positions of a cell placed at `p`.
    pub fn place(&self, p: &Placement) -> Vec<Point3<f64>> {
        self.membrane.nodes.iter().map(|x| p.center + p.rotation * x.coords).collect()
    }

    /// Outer-surface vertex positions from particle positions `x` (RK interpolation).
    pub fn surface_positions(&self, x: &[Point3<f64>]) -> Vec<Point3<f64>> {
        (0..self.surface.len())
            .map(|p| {
                let (idx, val, _) = self.surface.row(p);
                Point3::from(idx.iter().zip(val).map(|(&i, &n)| x[i].coords * n).sum::<Vector3<f64>>())
            })
            .collect()
    }

    /// Adds the surface vertex forces `fs` to the particle forces `f` (transpose of
    /// [`Self::surface_positions`], so the work is the same on both sides).
    pub fn add_surface_forces(&self, fs: &[[f64; 3]], f: &mut [Vector3<f64>]) {
        for (p, fp) in fs.iter().enumerate() {
            let (idx, val, _) = self.surface.row(p);
            for (&i, &n) in idx.iter().zip(val) {
                f[i] += Vector3::from(*fp) * n;
            }
        }
    }

    /// Volume enclosed by the outer surface (µm³) at particle positions `x`.
    pub fn enclosed_volume(&self, x: &[Point3<f64>]) -> f64 {
        let s = self.surface_positions(x);
        let c = centroid_of(&s);
        self.membrane
            .surface
            .triangles
            .iter()
            .map(|t| (s[t[0]] - c).dot(&(s[t[1]] - c).cross(&(s[t[2]] - c))) / 6.0)
            .sum()
    }

    /// Volume-weighted centre of the particles (µm, unwrapped).
    pub fn center(&self, x: &[Point3<f64>]) -> Point3<f64> {
        let v = &self.membrane.volumes;
        let total: f64 = v.iter().sum();
        Point3::from(x.iter().zip(v).map(|(p, w)| p.coords * *w).sum::<Vector3<f64>>() / total)
    }

    /// Best-fit rotation from the reference particles to `x` (Kabsch, volume weighted).
    pub fn rotation(&self, x: &[Point3<f64>]) -> Rotation3<f64> {
        let v = &self.membrane.volumes;
        let c = self.center(x);
        let mut h = Matrix3::zeros();
        for ((p, q), w) in self.membrane.nodes.iter().zip(x).zip(v) {
            h += (p.coords * (q - c).transpose()) * *w;
        }
        let svd = h.svd(true, true);
        let (u, vt) = (svd.u.expect("u"), svd.v_t.expect("v_t"));
        let mut d = Matrix3::identity();
        if (vt.transpose() * u.transpose()).determinant() < 0.0 {
            d[(2, 2)] = -1.0;
        }
        Rotation3::from_matrix_unchecked(vt.transpose() * d * u.transpose())
    }

    /// Disc axis (unit) of a cell at positions `x`.
    pub fn axis(&self, x: &[Point3<f64>]) -> Unit<Vector3<f64>> {
        Unit::new_normalize(self.rotation(x) * Vector3::z())
    }

    /// Least-squares rigid angular velocity (1/s) of a cell with particle velocities `v`:
    /// ω = I⁻¹ Σ V_I r_I × v_I, I = Σ V_I (|r|² 1 − r rᵀ).
    pub fn angular_velocity(&self, x: &[Point3<f64>], v: &[[f64; 3]]) -> Vector3<f64> {
        let c = self.center(x);
        let mut inertia = Matrix3::zeros();
        let mut l = Vector3::zeros();
        for ((p, vi), w) in x.iter().zip(v).zip(&self.membrane.volumes) {
            let r = p - c;
            inertia += (Matrix3::identity() * r.norm_squared() - r * r.transpose()) * *w;
            l += r.cross(&Vector3::from(*vi)) * *w;
        }
        inertia.try_inverse().map_or(Vector3::zeros(), |i| i * l)
    }
}

fn centroid_of(p: &[Point3<f64>]) -> Point3<f64> {
    Point3::from(p.iter().map(|q| q.coords).sum::<Vector3<f64>>() / p.len().max(1) as f64)
}

/// Checks placements before a run: every cell must lie inside the slab `|y| < half_height`
/// and no two cells may overlap (a surface vertex of one inside the other, with the periodic
/// images along the periodic lengths `periods` = (x, z)).
pub fn check_placements(
    model: &CellModel,
    placements: &[Placement],
    half_height: f64,
    periods: [f64; 2],
) -> Result<(), CoreError> {
    let wall = |v: &Point3<f64>| {
        (v.y.abs() >= half_height).then(|| {
            format!("crosses a wall: surface point at y = {:.3} µm, walls at ±{half_height} µm", v.y)
        })
    };
    check_cells_fit(model, placements, &wall, [Some(periods[0]), None, Some(periods[1])])
}

/// Checks placements before a run in any domain: no surface vertex of a cell may be
/// `forbidden` (the reason is returned: a wall crossed, an inlet too close), and no two cells may
/// overlap (a surface vertex of one inside the other), periodic images along `periods` included.
pub fn check_cells_fit(
    model: &CellModel,
    placements: &[Placement],
    forbidden: &(dyn Fn(&Point3<f64>) -> Option<String> + Sync),
    periods: [Option<f64>; 3],
) -> Result<(), CoreError> {
    let shape = &model.membrane.params.shape;
    let surfaces: Vec<Vec<Point3<f64>>> = placements
        .par_iter()
        .map(|p| model.membrane.surface.vertices.iter().map(|v| p.center + p.rotation * v.coords).collect())
        .collect();
    for (c, s) in surfaces.iter().enumerate() {
        if let Some(why) = s.iter().find_map(forbidden) {
            return Err(CoreError::invalid(&format!("cells[{c}]"), format!("cell {c} {why} at start")));
        }
    }
    let reach = 2.0 * shape.radius;
    let range = |p: Option<f64>| if p.is_some() { -1..=1 } else { 0..=0 };
    for a in 0..placements.len() {
        for b in 0..placements.len() {
            if a == b {
                continue;
            }
            for ix in range(periods[0]) {
                for iy in range(periods[1]) {
                    for iz in range(periods[2]) {
                        let shift = Vector3::new(
                            ix as f64 * periods[0].unwrap_or(0.0),
                            iy as f64 * periods[1].unwrap_or(0.0),
                            iz as f64 * periods[2].unwrap_or(0.0),
                        );
                        let pb = Placement { center: placements[b].center + shift, ..placements[b] };
                        if (pb.center - placements[a].center).norm() >= reach {
                            continue;
                        }
                        if let Some(v) = surfaces[a].iter().find(|v| pb.contains(shape, v)) {
                            return Err(CoreError::invalid(
                                &format!("cells[{a}]"),
                                format!(
                                    "cells {a} and {b} overlap at start (a surface point of cell {a} at ({:.3}, {:.3}, {:.3}) µm lies inside cell {b}{})",
                                    v.x,
                                    v.y,
                                    v.z,
                                    if shift.norm() > 0.0 { ", periodic image" } else { "" }
                                ),
                            ));
                        }
                    }
                }
            }
        }
    }
    Ok(())
}

/// Per-particle volumes of all cells in order (µm³), for the implicit stiffness.
pub fn particle_volumes(model: &CellModel, n_cells: usize) -> Vec<f64> {
    (0..n_cells).flat_map(|_| model.membrane.volumes.iter().copied()).collect()
}
