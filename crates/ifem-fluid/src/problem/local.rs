//! A local Stokes problem: the plain operator's principal sub-block on the unknowns within a
//! number of element rings of some nodes, every other unknown held at zero (a no-slip,
//! zero-pressure cavity around them), factored directly. Its response approximates the whole
//! operator's near the nodes (a point force's own velocity within 8.3 / 4.5 / 3.3 % at 1 / 3 / 5
//! rings on a 12³ box, test `a_local_problem_approaches_…`): cheap enough to build a rigid cell's markers' mobility on a mesh whose global factor does not fit
//! (DESIGN §4; Kallemov et al. 2016 precondition with such an approximate mobility).

use ifem_linalg::{CsMat, DirectOptions, DirectSolver, FactorKind};

use super::StokesFlow;
use crate::FluidError;
use crate::dofmap::{Dof, NDOF};

/// The factored principal sub-block of a [`StokesFlow`]'s operator around a set of nodes.
#[derive(Debug)]
pub struct LocalStokes {
    /// The global free unknown of each local one (ascending).
    free: Vec<usize>,
    /// The local unknown of each global free one (`usize::MAX` outside).
    local: Vec<usize>,
    solver: DirectSolver,
}

impl LocalStokes {
    /// The sub-block on the unknowns of `seeds` (mesh nodes) and of every node within `rings`
    /// element rings of them (a ring: the unknowns the operator couples to the last ring's),
    /// factored: LDLᵀ in nested-dissection order for a steady (symmetric) flow, LU otherwise.
    pub fn new(flow: &StokesFlow, seeds: &[usize], rings: usize) -> Result<Self, FluidError> {
        let (dofs, k) = (&flow.disc.dofs, flow.operator());
        let nodes = flow.disc.mesh.n_nodes();
        if seeds.is_empty() {
            return Err(invalid("seeds", "no node to centre the local problem on".into()));
        }
        let mut local = vec![usize::MAX; dofs.n_free];
        let mut front = Vec::new();
        for &node in seeds {
            if node >= nodes {
                return Err(invalid("seeds", format!("node {node} of a mesh of {nodes}")));
            }
            for c in 0..NDOF {
                if let Dof::Free(i) = dofs.dof(node, c) {
                    if local[i] == usize::MAX {
                        local[i] = 0;
                        front.push(i);
                    }
                }
            }
        }
        for _ in 0..rings {
            let mut next = Vec::new();
            for &i in &front {
                for (j, _) in k.outer_view(i).expect("row of the operator").iter() {
                    if local[j] == usize::MAX {
                        local[j] = 0;
                        next.push(j);
                    }
                }
            }
            front = next;
        }
        let free: Vec<usize> = (0..dofs.n_free).filter(|&i| local[i] != usize::MAX).collect();
        for (l, &g) in free.iter().enumerate() {
            local[g] = l;
        }
        let sub = principal_block(k, &free, &local);
        let solver = if flow.physics.dt.is_none() {
            let master = dofs.free_nodes();
            let point: Vec<Option<usize>> = free.iter().map(|&g| Some(master[g])).collect();
            let ordering = ifem_linalg::ordering::nested_dissection(&sub, &point, &flow.disc.mesh.nodes)?;
            DirectSolver::new(
                &sub,
                FactorKind::Ldlt,
                DirectOptions { ordering: Some(ordering), ..Default::default() },
            )?
        } else {
            DirectSolver::lu(&sub)?
        };
        Ok(Self { free, local, solver })
    }

    /// Number of unknowns of the local problem.
    pub fn len(&self) -> usize {
        self.free.len()
    }

    /// Whether the local problem has no unknown (never, once built).
    pub fn is_empty(&self) -> bool {
        self.free.is_empty()
    }

    /// The velocity response of the local problem to `nrhs` sets of nodal loads stored back to
    /// back in `loads` (pN, one per mesh node each; loads outside it are dropped), as
    /// [`StokesFlow::plain_response`] returns it (µm/s, zero outside).
    pub fn response(
        &self,
        flow: &StokesFlow,
        loads: &[[f64; 3]],
        nrhs: usize,
    ) -> Result<Vec<[f64; 3]>, FluidError> {
        let (nodes, m) = (flow.disc.mesh.n_nodes(), self.free.len());
        if loads.len() != nodes * nrhs {
            return Err(invalid("loads", format!("{} nodal loads for {nrhs} × {nodes} nodes", loads.len())));
        }
        let mut b = vec![0.0; m * nrhs];
        for (set, col) in loads.chunks(nodes).zip(b.chunks_mut(m)) {
            let (bf, _) = flow.disc.split_loads(Some(set))?;
            for (x, &g) in col.iter_mut().zip(&self.free) {
                *x = bf[g];
            }
        }
        self.solver.solve_many_in_place(&mut b, nrhs)?;
        if b.iter().any(|v| !v.is_finite()) {
            return Err(FluidError::NonFinite { what: "local response" });
        }
        let dofs = &flow.disc.dofs;
        let mut out = vec![[0.0; 3]; nodes * nrhs];
        for (x, set) in b.chunks(m).zip(out.chunks_mut(nodes)) {
            for (node, v) in set.iter_mut().enumerate() {
                for c in 0..3 {
                    if let Dof::Free(i) = dofs.dof(node, c) {
                        if self.local[i] != usize::MAX {
                            v[c] = x[self.local[i]];
                        }
                    }
                }
            }
        }
        Ok(out)
    }
}

/// The rows and columns `free` (ascending) of `k`, renumbered by `local`, in `k`'s storage.
fn principal_block(k: &CsMat<f64>, free: &[usize], local: &[usize]) -> CsMat<f64> {
    let mut indptr = Vec::with_capacity(free.len() + 1);
    let (mut indices, mut data) = (Vec::new(), Vec::new());
    indptr.push(0);
    for &g in free {
        for (j, &v) in k.outer_view(g).expect("row of the operator").iter() {
            if local[j] != usize::MAX {
                indices.push(local[j]);
                data.push(v);
            }
        }
        indptr.push(indices.len());
    }
    let shape = (free.len(), free.len());
    if k.is_csr() {
        CsMat::new(shape, indptr, indices, data)
    } else {
        CsMat::new_csc(shape, indptr, indices, data)
    }
}

fn invalid(field: &str, reason: String) -> FluidError {
    FluidError::InvalidParameter { field: format!("local problem: {field}"), reason }
}
