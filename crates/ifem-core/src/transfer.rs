//! Delta-function transfer between solid particles and fluid nodes, paper eqs. 18–19.
//!
//! The discrete delta function is the RK shape function of the *fluid* node cloud evaluated at a
//! solid particle: `w_IJ = N_J(x_I)` (linear basis, cubic B-spline window, per-axis supports
//! sized from the adjacent elements, so graded meshes are handled). Interpolation is
//! `v_I = Σ_J w_IJ v_J` (eq. 18) and spreading `b_J = Σ_I w_IJ F_I` (eq. 19): the same matrix `W` and
//! its transpose, so spreading is the exact adjoint of interpolation, `⟨Wᵀ F, v⟩ = ⟨F, W v⟩`.
//! Partition of unity (Σ_J w_IJ = 1) conserves the total force; linear reproduction interpolates
//! linear velocity fields exactly. Periodic axes: the particle is wrapped into the box and the
//! cloud carries ghost copies of the nodes within one support of each periodic face, so a support
//! that crosses the seam sees a continuous cloud; weights are accumulated on the fluid's master
//! nodes (DESIGN §4: cells keep unwrapped coordinates, only fluid look-ups are wrapped).

use ifem_fluid::mesh::Mesh;
use ifem_rkpm::kernel::{Kernel, Support};
use ifem_rkpm::shape::{Basis, RkApproximation};
use nalgebra::{Point3, Vector3};
use rayon::prelude::*;
use sprs::CsMat;

use crate::CoreError;

/// A periodic axis of the fluid box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodicAxis {
    /// 0 = x, 1 = y, 2 = z.
    pub axis: usize,
    /// Low end of the box along the axis (µm).
    pub lo: f64,
    /// Period (µm).
    pub length: f64,
}

/// The RK cloud over the fluid nodes (with periodic ghosts) and the master of every cloud point.
pub struct FluidCloud {
    rk: RkApproximation,
    /// Fluid master node of every cloud point.
    owner: Vec<usize>,
    periodic: Vec<PeriodicAxis>,
    n_masters: usize,
}

/// Support factor of the transfer: a node's support is this times its element extent.
pub const SUPPORT_FACTOR: f64 = 1.6;

/// The largest extent, per axis, of the elements around each node (µm).
pub fn node_extents(mesh: &Mesh) -> Vec<Vector3<f64>> {
    let mut extent = vec![Vector3::<f64>::zeros(); mesh.n_nodes()];
    for conn in mesh.elements() {
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for &n in conn {
            let p = Vector3::from(mesh.nodes[n]);
            lo = lo.inf(&p);
            hi = hi.sup(&p);
        }
        for &n in conn {
            extent[n] = extent[n].sup(&(hi - lo));
        }
    }
    extent
}

impl FluidCloud {
    /// Builds the cloud of `mesh`'s nodes; `master[n]` is node `n`'s periodic master (identity
    /// without periodicity). Supports are `factor` times the largest extent, per axis, of the
    /// elements around each node (factor ≥ 1.5 keeps the moment matrix regular on hex8 grids).
    pub fn new(
        mesh: &Mesh,
        master: &[usize],
        periodic: &[PeriodicAxis],
        factor: f64,
    ) -> Result<Self, CoreError> {
        if master.len() != mesh.n_nodes() {
            return Err(CoreError::invalid(
                "master",
                format!("{} entries for {} nodes", master.len(), mesh.n_nodes()),
            ));
        }
        if !(factor.is_finite() && factor >= 1.5) {
            return Err(CoreError::invalid("support_factor", format!("must be ≥ 1.5, got {factor}")));
        }
        let extent = node_extents(mesh);
        let mut points: Vec<Point3<f64>> = mesh.nodes.iter().map(|x| Point3::from(*x)).collect();
        let mut radius: Vec<Vector3<f64>> = extent.iter().map(|e| e * factor).collect();
        let mut owner: Vec<usize> = master.to_vec();
        for pa in periodic {
            if pa.axis > 2 || !(pa.length > 0.0) {
                return Err(CoreError::invalid("periodic", format!("bad periodic axis {pa:?}")));
            }
            let hi = pa.lo + pa.length;
            let tol = 1e-9 * pa.length;
            let n0 = points.len();
            for i in 0..n0 {
                let x = points[i][pa.axis];
                let band = radius[i][pa.axis];
                // interior nodes near a face get an image beyond the opposite face; seam nodes
                // (on either face) already exist on both sides
                let shift = if x > pa.lo + tol && x < pa.lo + band {
                    pa.length
                } else if x < hi - tol && x > hi - band {
                    -pa.length
                } else {
                    continue;
                };
                let mut p = points[i];
                p[pa.axis] += shift;
                points.push(p);
                radius.push(radius[i]);
                owner.push(owner[i]);
            }
        }
        let supports: Result<Vec<Support>, _> = radius.iter().map(|r| Support::per_axis(*r)).collect();
        let rk = RkApproximation::new(points, supports?, Kernel::CubicSpline, Basis::Linear)?;
        let n_masters = master.iter().copied().max().map_or(0, |m| m + 1);
        Ok(Self { rk, owner, periodic: periodic.to_vec(), n_masters })
    }

    /// `x` wrapped into the box along the periodic axes.
    pub fn wrap(&self, x: &Point3<f64>) -> Point3<f64> {
        let mut p = *x;
        for pa in &self.periodic {
            p[pa.axis] = pa.lo + (p[pa.axis] - pa.lo).rem_euclid(pa.length);
        }
        p
    }

    /// The transfer matrix `W` (particles × fluid masters) for particle positions `x`
    /// (unwrapped coordinates are fine).
    pub fn transfer(&self, x: &[Point3<f64>]) -> Result<Transfer, CoreError> {
        let rows: Result<Vec<Vec<(usize, f64)>>, CoreError> = x
            .par_iter()
            .map(|p| {
                if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
                    return Err(CoreError::invalid("particle position", format!("non-finite {p:?}")));
                }
                let s = self.rk.evaluate(&self.wrap(p))?;
                let mut row: Vec<(usize, f64)> =
                    s.indices.iter().zip(&s.values).map(|(&j, &v)| (self.owner[j], v)).collect();
                row.sort_unstable_by_key(|e| e.0);
                let mut merged: Vec<(usize, f64)> = Vec::with_capacity(row.len());
                for (j, v) in row {
                    match merged.last_mut() {
                        Some(last) if last.0 == j => last.1 += v,
                        _ => merged.push((j, v)),
                    }
                }
                Ok(merged)
            })
            .collect();
        let mut indptr = vec![0];
        let (mut indices, mut data) = (Vec::new(), Vec::new());
        for row in rows? {
            for (j, v) in row {
                indices.push(j);
                data.push(v);
            }
            indptr.push(indices.len());
        }
        Ok(Transfer { w: CsMat::new((x.len(), self.n_masters), indptr, indices, data) })
    }
}

/// The transfer matrix of one particle configuration.
#[derive(Debug, Clone)]
pub struct Transfer {
    /// `W`, CSR, particles × fluid masters.
    pub w: CsMat<f64>,
}

impl Transfer {
    /// Eq. 18: particle velocities from fluid master velocities.
    pub fn interpolate(&self, fluid: &[[f64; 3]]) -> Result<Vec<[f64; 3]>, CoreError> {
        if fluid.len() != self.w.cols() {
            return Err(CoreError::invalid(
                "fluid velocity",
                format!("{} values for {} masters", fluid.len(), self.w.cols()),
            ));
        }
        Ok((0..self.w.rows())
            .map(|i| {
                let mut v = [0.0; 3];
                for (j, &w) in self.w.outer_view(i).expect("row").iter() {
                    for c in 0..3 {
                        v[c] += w * fluid[j][c];
                    }
                }
                v
            })
            .collect())
    }

    /// Eq. 19: nodal forces on the fluid masters from particle forces (the transpose of eq. 18).
    pub fn spread(&self, forces: &[[f64; 3]]) -> Result<Vec<[f64; 3]>, CoreError> {
        if forces.len() != self.w.rows() {
            return Err(CoreError::invalid(
                "particle forces",
                format!("{} values for {} particles", forces.len(), self.w.rows()),
            ));
        }
        let mut b = vec![[0.0; 3]; self.w.cols()];
        for (i, f) in forces.iter().enumerate() {
            for (j, &w) in self.w.outer_view(i).expect("row").iter() {
                for c in 0..3 {
                    b[j][c] += w * f[c];
                }
            }
        }
        Ok(b)
    }
}
