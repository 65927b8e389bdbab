//! Block-triangular preconditioner for the stabilized Stokes / Oseen saddle point
//! `[A Bᵀ; B −C]` (Elman, Silvester & Wathen, *Finite Elements and Fast Iterative Solvers*,
//! 2nd ed. 2014, §9.2):
//!
//! ```text
//! P = [A  Bᵀ; 0  −S̃],   S̃ = M̃_p / μ   (lumped pressure mass over viscosity)
//! ```
//!
//! `S̃` is spectrally equivalent to the Schur complement `C + B A⁻¹ Bᵀ` for Stokes, so FGMRES
//! iteration counts do not grow with the mesh. The velocity block of the gradient-form viscous
//! operator is block diagonal, one scalar Laplacian per component; `A⁻¹` is replaced by one
//! smoothed-aggregation AMG V-cycle per component ([`ifem_linalg::Amg`]), so the cost and
//! memory of an application grow linearly with the mesh (a sparse factorization of the scalar
//! blocks was measured first: its fill made the 88k-node application 1.05 s against 0.05 s at
//! 17k, see `benches/RESULTS.md`). When all three components have the same free nodes and
//! values — walls fix all components, periodic pairs identify all — one hierarchy serves all
//! three. FGMRES (flexible) tolerates the inexact, fixed V-cycle.

use ifem_linalg::{Amg, AmgOptions, CsMat, Preconditioner};

use crate::FluidError;
use crate::dofmap::{Dof, DofMap, NDOF};
use crate::mesh::Mesh;

/// The preconditioner, built from the assembled `K_ff`.
pub struct BlockPreconditioner {
    /// Free indices of each velocity component, in node order.
    comp_dofs: [Vec<usize>; 3],
    /// Free pressure indices and their `1 / s̃` (µ / lumped nodal volume).
    p_dofs: Vec<usize>,
    p_inv: Vec<f64>,
    /// One hierarchy shared by the three components, or one per component.
    factors: Vec<Amg>,
    /// `Bᵀ`: the velocity rows × pressure columns of the operator.
    bt: CsMat<f64>,
    symmetric: bool,
    amg: AmgOptions,
}

impl BlockPreconditioner {
    /// Builds the velocity-block hierarchies of `k` (free × free operator of `dofs`) with
    /// options `amg`. `symmetric` records whether `k` is the symmetric Stokes operator (kept for
    /// rebuilds).
    pub fn new(
        k: &CsMat<f64>,
        mesh: &Mesh,
        dofs: &DofMap,
        viscosity: f64,
        symmetric: bool,
        amg: &AmgOptions,
    ) -> Result<Self, FluidError> {
        let n = k.rows();
        let mut kind = vec![u8::MAX; n]; // component of every free unknown
        let mut comp_dofs: [Vec<usize>; 3] = Default::default();
        let mut p_dofs = Vec::new();
        let mut volume = vec![0.0; mesh.n_nodes()];
        let nn = mesh.kind.n_nodes();
        let mut x = [[0.0; 3]; 8];
        for conn in mesh.elements() {
            for (a, &node) in conn.iter().enumerate() {
                x[a] = mesh.nodes[node];
            }
            let v = crate::assembly::element_volume(mesh.kind, &x[..nn]) / nn as f64;
            for &node in conn {
                volume[dofs.master[node]] += v;
            }
        }
        let mut p_inv = Vec::new();
        for node in 0..mesh.n_nodes() {
            if dofs.master[node] != node {
                continue;
            }
            for c in 0..NDOF {
                if let Dof::Free(i) = dofs.dof(node, c) {
                    kind[i] = c as u8;
                    if c < 3 {
                        comp_dofs[c].push(i);
                    } else {
                        p_dofs.push(i);
                        p_inv.push(viscosity / volume[node]);
                    }
                }
            }
        }
        let blocks: Vec<CsMat<f64>> =
            (0..3).map(|c| extract_block(k, &comp_dofs[c], &kind, c as u8)).collect();
        let same = |a: &CsMat<f64>, b: &CsMat<f64>| {
            a.indptr().raw_storage() == b.indptr().raw_storage()
                && a.indices() == b.indices()
                && a.data().iter().zip(b.data()).all(|(x, y)| (x - y).abs() <= 1e-14 * x.abs().max(y.abs()))
        };
        let shared = same(&blocks[0], &blocks[1]) && same(&blocks[0], &blocks[2]);
        let factor = |a: &CsMat<f64>| Amg::new(a, amg);
        let factors = if shared {
            vec![factor(&blocks[0])?]
        } else {
            blocks.iter().map(factor).collect::<Result<Vec<_>, _>>()?
        };
        let bt = extract_coupling(k, &kind);
        Ok(Self { comp_dofs, p_dofs, p_inv, factors, bt, symmetric, amg: amg.clone() })
    }

    /// Rebuilds for new values of `k` on the same pattern.
    pub fn rebuild(
        &mut self,
        k: &CsMat<f64>,
        mesh: &Mesh,
        dofs: &DofMap,
        viscosity: f64,
    ) -> Result<(), FluidError> {
        *self = Self::new(k, mesh, dofs, viscosity, self.symmetric, &self.amg.clone())?;
        Ok(())
    }

    /// Whether one hierarchy serves all three velocity components.
    pub fn shared_velocity_factor(&self) -> bool {
        self.factors.len() == 1
    }

    fn apply_impl(&self, r: &[f64], z: &mut [f64]) -> Result<(), FluidError> {
        // pressure: z_p = −S̃⁻¹ r_p
        z.fill(0.0);
        for (&i, &s) in self.p_dofs.iter().zip(&self.p_inv) {
            z[i] = -s * r[i];
        }
        // velocity: A z_u = r_u − Bᵀ z_p  (Bᵀ z_p = velocity rows of K [0; z_p])
        let mut bt = vec![0.0; r.len()];
        ifem_linalg::spmv(&self.bt, z, &mut bt)?;
        for c in 0..3 {
            let amg = &self.factors[c.min(self.factors.len() - 1)];
            let rhs: Vec<f64> = self.comp_dofs[c].iter().map(|&i| r[i] - bt[i]).collect();
            let mut sol = vec![0.0; rhs.len()];
            amg.vcycle(&rhs, &mut sol)?;
            for (j, &i) in self.comp_dofs[c].iter().enumerate() {
                z[i] = sol[j];
            }
        }
        Ok(())
    }

    /// The velocity hierarchies (one shared, or one per component).
    pub fn hierarchies(&self) -> &[Amg] {
        &self.factors
    }
}

impl Preconditioner for BlockPreconditioner {
    fn apply(&self, r: &[f64], z: &mut [f64]) {
        if self.apply_impl(r, z).is_err() {
            z.fill(f64::NAN);
        }
    }
}

/// The rows `rows` of `k` restricted to the columns of component `comp`, renumbered.
fn extract_block(k: &CsMat<f64>, rows: &[usize], kind: &[u8], comp: u8) -> CsMat<f64> {
    let mut local = vec![usize::MAX; k.cols()];
    for (j, &i) in rows.iter().enumerate() {
        local[i] = j;
    }
    let mut indptr = Vec::with_capacity(rows.len() + 1);
    let mut indices = Vec::new();
    let mut data = Vec::new();
    indptr.push(0);
    for &i in rows {
        let row = k.outer_view(i).expect("row in range");
        for (col, &v) in row.iter() {
            if kind[col] == comp {
                indices.push(local[col]);
                data.push(v);
            }
        }
        indptr.push(indices.len());
    }
    CsMat::new((rows.len(), rows.len()), indptr, indices, data)
}

/// The velocity-row × pressure-column entries of `k` (`Bᵀ`), same dimensions as `k`.
fn extract_coupling(k: &CsMat<f64>, kind: &[u8]) -> CsMat<f64> {
    let mut indptr = Vec::with_capacity(k.rows() + 1);
    let mut indices = Vec::new();
    let mut data = Vec::new();
    indptr.push(0);
    for i in 0..k.rows() {
        if kind[i] < 3 {
            let row = k.outer_view(i).expect("row in range");
            for (col, &v) in row.iter() {
                if kind[col] == 3 {
                    indices.push(col);
                    data.push(v);
                }
            }
        }
        indptr.push(indices.len());
    }
    CsMat::new((k.rows(), k.cols()), indptr, indices, data)
}
