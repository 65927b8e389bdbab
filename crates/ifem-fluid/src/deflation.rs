//! Rigid-motion deflation for a Stokes operator with stiff inclusions (an added viscosity many
//! orders above the plasma's, as in the semi-implicit coupling of `ifem-core`).
//!
//! A block preconditioner that treats velocity components separately sees a stiff region's
//! `κ(∇w:∇u + ∇w:∇uᵀ)` as `κ ∇w:∇u`, which penalizes the region's rigid rotations that the true
//! operator leaves to the plasma: those modes get eigenvalues ~μ/κ and FGMRES crawls (measured:
//! 5000 iterations at κ/μ ~ 1e7). A coarse space spanned by the six rigid motions of every stiff
//! region removes them (the deflation of stiff inclusions in composite elasticity, e.g. Jönsthövel,
//! van Gijzen, Vuik et al. 2009): with `Z` those motions on the free velocity unknowns and
//! `E = Zᵀ K Z`, the preconditioner is `P_def r = Z E⁻¹ Zᵀ r + P (r − K Z E⁻¹ Zᵀ r)`.

use nalgebra::{DMatrix, DVector};
use sprs::CsMat;

use crate::FluidError;
use crate::dofmap::{Dof, DofMap};
use crate::rigid_motion;

/// A group of nodes that moves nearly rigidly (one stiff inclusion), with positions that are
/// continuous across periodic faces (unwrapped), so that rotations are meaningful.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RigidGroup {
    /// Master nodes.
    pub nodes: Vec<usize>,
    /// Their (unwrapped) positions, µm.
    pub positions: Vec<[f64; 3]>,
}

/// The coarse correction on the rigid motions of the groups.
#[derive(Debug, Clone)]
pub struct Deflation {
    /// Sparse columns of Z (free unknown, value).
    z: Vec<Vec<(usize, f64)>>,
    /// Sparse columns of K Z.
    kz: Vec<Vec<(usize, f64)>>,
    /// LU of E = Zᵀ K Z.
    e: nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>,
}

impl Deflation {
    /// Builds the coarse space of `groups` for operator `k` (free unknowns of `dofs`).
    pub fn new(k: &CsMat<f64>, dofs: &DofMap, groups: &[RigidGroup]) -> Result<Option<Self>, FluidError> {
        let n = k.rows();
        let mut z: Vec<Vec<(usize, f64)>> = Vec::new();
        for (g, group) in groups.iter().enumerate() {
            if group.nodes.len() != group.positions.len() {
                return Err(FluidError::InvalidParameter {
                    field: format!("rigid group {g}"),
                    reason: format!("{} nodes, {} positions", group.nodes.len(), group.positions.len()),
                });
            }
            if group.nodes.len() < 3 {
                continue;
            }
            let m = group.positions.len() as f64;
            let mut c = [0.0; 3];
            for p in &group.positions {
                for d in 0..3 {
                    c[d] += p[d] / m;
                }
            }
            for mode in 0..rigid_motion::MODES {
                let mut col = Vec::new();
                for (&node, p) in group.nodes.iter().zip(&group.positions) {
                    // translations e_a, rotations e_a × r about the group's centroid
                    let v = rigid_motion::mode_velocity(mode, [p[0] - c[0], p[1] - c[1], p[2] - c[2]]);
                    for (comp, &val) in v.iter().enumerate() {
                        if let (Dof::Free(i), true) = (dofs.dof(node, comp), val != 0.0) {
                            col.push((i, val));
                        }
                    }
                }
                if !col.is_empty() {
                    col.sort_unstable_by_key(|e| e.0);
                    z.push(col);
                }
            }
        }
        if z.is_empty() {
            return Ok(None);
        }
        let mut kz = Vec::with_capacity(z.len());
        let mut dense = vec![0.0; n];
        let mut out = vec![0.0; n];
        for col in &z {
            dense.fill(0.0);
            for &(i, v) in col {
                dense[i] = v;
            }
            ifem_linalg::spmv(k, &dense, &mut out)?;
            kz.push(
                out.iter().enumerate().filter(|(_, v)| **v != 0.0).map(|(i, v)| (i, *v)).collect::<Vec<_>>(),
            );
        }
        let m = z.len();
        let mut e = DMatrix::zeros(m, m);
        for (a, za) in z.iter().enumerate() {
            for (b, kzb) in kz.iter().enumerate() {
                e[(a, b)] = sparse_dot(za, kzb);
            }
        }
        let lu = e.lu();
        if lu.is_invertible() {
            Ok(Some(Self { z, kz, e: lu }))
        } else {
            Err(FluidError::InvalidParameter {
                field: "rigid groups".into(),
                reason: "the coarse operator Zᵀ K Z is singular (repeated or empty groups?)".into(),
            })
        }
    }

    /// Number of coarse vectors.
    pub fn len(&self) -> usize {
        self.z.len()
    }

    /// Whether the coarse space is empty.
    pub fn is_empty(&self) -> bool {
        self.z.is_empty()
    }

    /// `z = Z E⁻¹ Zᵀ r + P(r − K Z E⁻¹ Zᵀ r)` with `P` given by `inner`.
    pub fn apply(&self, r: &[f64], z: &mut [f64], inner: impl Fn(&[f64], &mut [f64])) {
        let rhs = DVector::from_iterator(
            self.z.len(),
            self.z.iter().map(|col| col.iter().map(|&(i, v)| v * r[i]).sum::<f64>()),
        );
        let y = self.e.solve(&rhs).unwrap_or_else(|| DVector::zeros(self.z.len()));
        let mut r2 = r.to_vec();
        for (col, &ya) in self.kz.iter().zip(y.iter()) {
            for &(i, v) in col {
                r2[i] -= v * ya;
            }
        }
        inner(&r2, z);
        for (col, &ya) in self.z.iter().zip(y.iter()) {
            for &(i, v) in col {
                z[i] += v * ya;
            }
        }
    }
}

fn sparse_dot(a: &[(usize, f64)], b: &[(usize, f64)]) -> f64 {
    let (mut i, mut j, mut s) = (0, 0, 0.0);
    while i < a.len() && j < b.len() {
        match a[i].0.cmp(&b[j].0) {
            std::cmp::Ordering::Less => i += 1,
            std::cmp::Ordering::Greater => j += 1,
            std::cmp::Ordering::Equal => {
                s += a[i].1 * b[j].1;
                i += 1;
                j += 1;
            }
        }
    }
    s
}
