//! Global assembly with a symbolic/numeric split.
//!
//! The symbolic part ([`Pattern`]) is built once per mesh and boundary conditions: the graph of
//! neighbouring master nodes and, from it, three CSR matrices — `K_ff` (free rows × free columns,
//! the solved operator), `K_x` (fixed rows × all unknowns, for the consistent reaction force) —
//! and, for every element, the block slot of each of its node pairs. The numeric part refills
//! the values without any search: free unknowns are numbered node by node, so every row of one
//! node shares its column layout and a position is `row_ptr + offset(block) + rank(component)`.

use rayon::prelude::*;
use sprs::CsMat;

use crate::dofmap::{Dof, DofMap, NDOF};
use crate::formulation::{ElementData, MAX_LOCAL, Physics, element_residual};
use crate::mesh::Mesh;
use crate::stabilization;

/// Symbolic structure of the global system.
#[derive(Debug, Clone)]
pub struct Pattern {
    node_ptr: Vec<usize>,
    node_adj: Vec<usize>,
    /// Free unknowns of neighbours before this block, within the rows of the block's row node.
    free_offset: Vec<u32>,
    /// Block slot of local pair (a, b) of every element: `elem_slots[e * nn * nn + a * nn + b]`.
    elem_slots: Vec<u32>,
    /// Row pointers of `K_ff` (n_free + 1).
    ff_ptr: Vec<usize>,
    /// Row pointers of `K_x` (n_fixed + 1); every fixed row holds all 4 unknowns of each neighbour.
    x_ptr: Vec<usize>,
    /// Free components of each master node, as a 4-bit mask.
    free_mask: Vec<u8>,
    nn: usize,
}

impl Pattern {
    /// Builds the symbolic structure and the zeroed matrices it fills.
    pub fn new(mesh: &Mesh, dofs: &DofMap) -> (Self, Matrices) {
        let n_nodes = mesh.n_nodes();
        let nn = mesh.kind.n_nodes();
        // node graph over masters
        let mut adj: Vec<Vec<usize>> = vec![Vec::new(); n_nodes];
        for conn in mesh.elements() {
            for &a in conn {
                let ma = dofs.master[a];
                for &b in conn {
                    adj[ma].push(dofs.master[b]);
                }
            }
        }
        let mut node_ptr = Vec::with_capacity(n_nodes + 1);
        let mut node_adj = Vec::new();
        node_ptr.push(0);
        for list in adj.iter_mut() {
            list.sort_unstable();
            list.dedup();
            node_adj.extend_from_slice(list);
            node_ptr.push(node_adj.len());
        }
        drop(adj);
        let free_mask: Vec<u8> = (0..n_nodes)
            .map(|n| {
                (0..NDOF).fold(0u8, |m, c| {
                    if dofs.master[n] == n && matches!(dofs.dof(n, c), Dof::Free(_)) {
                        m | (1 << c)
                    } else {
                        m
                    }
                })
            })
            .collect();
        let mut free_offset = vec![0u32; node_adj.len()];
        let mut row_free_len = vec![0usize; n_nodes];
        for n in 0..n_nodes {
            let mut acc = 0u32;
            for k in node_ptr[n]..node_ptr[n + 1] {
                free_offset[k] = acc;
                acc += free_mask[node_adj[k]].count_ones();
            }
            row_free_len[n] = acc as usize;
        }
        // rows in free/fixed numbering order (node-major)
        let mut ff_ptr = vec![0usize; dofs.n_free + 1];
        let mut x_ptr = vec![0usize; dofs.n_fixed() + 1];
        for n in 0..n_nodes {
            if dofs.master[n] != n {
                continue;
            }
            for c in 0..NDOF {
                match dofs.dof(n, c) {
                    Dof::Free(i) => ff_ptr[i + 1] = row_free_len[n],
                    Dof::Fixed(i) => x_ptr[i + 1] = NDOF * (node_ptr[n + 1] - node_ptr[n]),
                }
            }
        }
        for i in 0..dofs.n_free {
            ff_ptr[i + 1] += ff_ptr[i];
        }
        for i in 0..dofs.n_fixed() {
            x_ptr[i + 1] += x_ptr[i];
        }
        let mut ff_cols = vec![0usize; ff_ptr[dofs.n_free]];
        let mut x_cols = vec![0usize; x_ptr[dofs.n_fixed()]];
        for n in 0..n_nodes {
            if dofs.master[n] != n {
                continue;
            }
            for c in 0..NDOF {
                match dofs.dof(n, c) {
                    Dof::Free(i) => {
                        let mut pos = ff_ptr[i];
                        for &m in &node_adj[node_ptr[n]..node_ptr[n + 1]] {
                            for d in 0..NDOF {
                                if let Dof::Free(j) = dofs.dof(m, d) {
                                    ff_cols[pos] = j;
                                    pos += 1;
                                }
                            }
                        }
                    }
                    Dof::Fixed(i) => {
                        let mut pos = x_ptr[i];
                        for &m in &node_adj[node_ptr[n]..node_ptr[n + 1]] {
                            for d in 0..NDOF {
                                x_cols[pos] = NDOF * m + d;
                                pos += 1;
                            }
                        }
                    }
                }
            }
        }
        let mut elem_slots = Vec::with_capacity(mesh.n_elements() * nn * nn);
        for conn in mesh.elements() {
            for &a in conn {
                let ma = dofs.master[a];
                let row = &node_adj[node_ptr[ma]..node_ptr[ma + 1]];
                for &b in conn {
                    let k = row.binary_search(&dofs.master[b]).expect("neighbour in pattern");
                    elem_slots.push((node_ptr[ma] + k) as u32);
                }
            }
        }
        let n_all = NDOF * n_nodes;
        let ff_vals = vec![0.0; ff_cols.len()];
        let x_vals = vec![0.0; x_cols.len()];
        let k_ff = CsMat::new((dofs.n_free, dofs.n_free), ff_ptr.clone(), ff_cols, ff_vals);
        let k_x = CsMat::new((dofs.n_fixed(), n_all), x_ptr.clone(), x_cols, x_vals);
        (
            Self { node_ptr, node_adj, free_offset, elem_slots, ff_ptr, x_ptr, free_mask, nn },
            Matrices { k_ff, k_x },
        )
    }
}

/// The assembled Jacobian, allocated once by [`Pattern::new`] and refilled in place.
#[derive(Debug, Clone)]
pub struct Matrices {
    /// Jacobian restricted to free rows and columns, CSR (n_free × n_free): the solved operator.
    pub k_ff: CsMat<f64>,
    /// Jacobian rows of the fixed unknowns over all unknowns `4 * master + c`, CSR; used for the
    /// consistent reaction force.
    pub k_x: CsMat<f64>,
}

/// The assembled residual for one state.
#[derive(Debug, Clone)]
pub struct Residual {
    /// Residual at the free unknowns.
    pub r_free: Vec<f64>,
    /// Residual at the fixed unknowns (the negative of the reaction before external loads).
    pub r_fixed: Vec<f64>,
}

/// Everything the element loop needs about the state.
pub struct State<'a> {
    /// Free unknowns (fixed ones come from the dof map).
    pub free: &'a [f64],
    /// Velocity at the previous step, per node (may be empty when steady).
    pub u_old: &'a [[f64; 3]],
    /// Velocity per node from which τ is computed (lagged); empty means zero.
    pub tau_velocity: &'a [[f64; 3]],
}

const CHUNK: usize = 2048;

/// Assembles the residual and, if `matrices` is given, refills the Jacobian, in parallel over element chunks
/// (element kernels run in parallel, the scatter of each chunk is serial, so the result does not
/// depend on the thread count).
pub fn assemble(
    mesh: &Mesh,
    dofs: &DofMap,
    pattern: &Pattern,
    phys: &Physics,
    state: &State<'_>,
    mut matrices: Option<&mut Matrices>,
) -> Residual {
    let nn = pattern.nn;
    let with_matrix = matrices.is_some();
    if let Some(m) = matrices.as_deref_mut() {
        m.k_ff.data_mut().fill(0.0);
        m.k_x.data_mut().fill(0.0);
    }
    let mut r_free = vec![0.0; dofs.n_free];
    let mut r_fixed = vec![0.0; dofs.n_fixed()];
    let n_el = mesh.n_elements();
    let mut jac_buf: Vec<[[f64; MAX_LOCAL]; MAX_LOCAL]> = Vec::new();
    let mut res_buf: Vec<[f64; MAX_LOCAL]> = vec![[0.0; MAX_LOCAL]; CHUNK.min(n_el)];
    if with_matrix {
        jac_buf = vec![[[0.0; MAX_LOCAL]; MAX_LOCAL]; CHUNK.min(n_el)];
    }
    for start in (0..n_el).step_by(CHUNK) {
        let end = (start + CHUNK).min(n_el);
        let count = end - start;
        let kernel = |e: usize,
                      res: &mut [f64; MAX_LOCAL],
                      jac: Option<&mut [[f64; MAX_LOCAL]; MAX_LOCAL]>| {
            let conn = mesh.element(e);
            let mut x = [[0.0; 3]; 8];
            let mut u = [[0.0; 3]; 8];
            let mut uo = [[0.0; 3]; 8];
            let mut p = [0.0; 8];
            let mut speed: f64 = 0.0;
            for (a, &node) in conn.iter().enumerate() {
                x[a] = mesh.nodes[node];
                for c in 0..3 {
                    u[a][c] = dofs.value(state.free, node, c);
                }
                p[a] = dofs.value(state.free, node, 3);
                if !state.u_old.is_empty() {
                    uo[a] = state.u_old[node];
                }
                if !state.tau_velocity.is_empty() {
                    let v = state.tau_velocity[node];
                    speed += (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() / nn as f64;
                }
            }
            let vol = element_volume(mesh.kind, &x[..nn]);
            let h = stabilization::element_length(mesh.kind, vol);
            let tau = stabilization::tau(
                phys.density,
                phys.viscosity,
                h,
                if phys.inertia { speed } else { 0.0 },
                phys.dt,
            );
            let el =
                ElementData { kind: mesh.kind, x: &x[..nn], u: &u[..nn], p: &p[..nn], u_old: &uo[..nn], tau };
            element_residual(phys, &el, res, jac);
        };
        if with_matrix {
            res_buf[..count]
                .par_iter_mut()
                .zip(jac_buf[..count].par_iter_mut())
                .enumerate()
                .for_each(|(i, (r, j))| kernel(start + i, r, Some(j)));
        } else {
            res_buf[..count].par_iter_mut().enumerate().for_each(|(i, r)| kernel(start + i, r, None));
        }
        for i in 0..count {
            let jac = if with_matrix { Some(&jac_buf[i]) } else { None };
            scatter(
                mesh,
                dofs,
                pattern,
                start + i,
                &res_buf[i],
                jac,
                &mut r_free,
                &mut r_fixed,
                matrices.as_deref_mut(),
            );
        }
    }
    Residual { r_free, r_fixed }
}

/// Adds element `e`'s local residual `res` and, if given, its local matrix `jac` (local index
/// `4 a + c`) into the global residual and matrices.
#[allow(clippy::too_many_arguments)]
fn scatter(
    mesh: &Mesh,
    dofs: &DofMap,
    pattern: &Pattern,
    e: usize,
    res: &[f64; MAX_LOCAL],
    jac: Option<&[[f64; MAX_LOCAL]; MAX_LOCAL]>,
    r_free: &mut [f64],
    r_fixed: &mut [f64],
    mut matrices: Option<&mut Matrices>,
) {
    let nn = pattern.nn;
    let conn = mesh.element(e);
    let slots = &pattern.elem_slots[e * nn * nn..(e + 1) * nn * nn];
    for a in 0..nn {
        let na = dofs.master[conn[a]];
        for c in 0..NDOF {
            let v = res[NDOF * a + c];
            let row = dofs.dof(na, c);
            match row {
                Dof::Free(r) => r_free[r] += v,
                Dof::Fixed(r) => r_fixed[r] += v,
            }
            let (Some(m), Some(jac)) = (matrices.as_deref_mut(), jac) else { continue };
            let jrow = &jac[NDOF * a + c];
            for b in 0..nn {
                let slot = slots[a * nn + b] as usize;
                let mb = pattern.node_adj[slot];
                match row {
                    Dof::Free(r) => {
                        let base = pattern.ff_ptr[r] + pattern.free_offset[slot] as usize;
                        let mask = pattern.free_mask[mb];
                        let mut rank = 0;
                        for d in 0..NDOF {
                            if mask & (1 << d) != 0 {
                                m.k_ff.data_mut()[base + rank] += jrow[NDOF * b + d];
                                rank += 1;
                            }
                        }
                    }
                    Dof::Fixed(r) => {
                        let base = pattern.x_ptr[r] + NDOF * (slot - pattern.node_ptr[na]);
                        for d in 0..NDOF {
                            m.k_x.data_mut()[base + d] += jrow[NDOF * b + d];
                        }
                    }
                }
            }
        }
    }
}

/// Adds an element-wise viscosity `κ_e` in the symmetric-gradient form,
/// `Σ_e κ_e ∫_e 2 ε(w):ε(u) = Σ_e κ_e ∫_e (∇w:∇u + ∇w:∇uᵀ)`, to matrices and residual that were
/// assembled at zero free unknowns (so the residual gains `K_κ` times the prescribed values).
///
/// Rigid motions cost nothing under this term. It is how an immersed solid's elastic stiffness
/// enters the fluid operator in the semi-implicit coupling of `ifem-core` (κ = α Δt G).
///
/// The PSPG parameter keeps the plasma τ(μ): recomputing it with μ + κ_e (tried) leaves the
/// pressure inside a stiffened region nearly undetermined (rigid motions are divergence free),
/// which gave near-zero pivots and twice the volume drift in the coupled step.
pub fn add_symmetric_viscosity(
    mesh: &Mesh,
    dofs: &DofMap,
    pattern: &Pattern,
    kappa: &[(usize, f64)],
    matrices: &mut Matrices,
    residual: &mut Residual,
) {
    let nn = pattern.nn;
    let local: Vec<([f64; MAX_LOCAL], [[f64; MAX_LOCAL]; MAX_LOCAL])> = kappa
        .par_iter()
        .map(|&(e, k)| {
            let conn = mesh.element(e);
            let mut x = [[0.0; 3]; 8];
            let mut u = [[0.0; 3]; 8];
            for (a, &node) in conn.iter().enumerate() {
                x[a] = mesh.nodes[node];
                for c in 0..3 {
                    if let Dof::Fixed(i) = dofs.dof(node, c) {
                        u[a][c] = dofs.fixed_values[i];
                    }
                }
            }
            let mut jac = [[0.0; MAX_LOCAL]; MAX_LOCAL];
            let mut res = [0.0; MAX_LOCAL];
            for &(xi, w) in mesh.kind.quadrature() {
                let pp = crate::element::physical_point(mesh.kind, &x[..nn], xi, w);
                let (g, dv) = (&pp.dn, pp.dv);
                for a in 0..nn {
                    for b in 0..nn {
                        let gg = g[a][0] * g[b][0] + g[a][1] * g[b][1] + g[a][2] * g[b][2];
                        for i in 0..3 {
                            jac[NDOF * a + i][NDOF * b + i] += k * gg * dv;
                            for j in 0..3 {
                                jac[NDOF * a + i][NDOF * b + j] += k * g[a][j] * g[b][i] * dv;
                            }
                        }
                    }
                }
            }
            for r in 0..NDOF * nn {
                res[r] +=
                    (0..nn).map(|b| (0..3).map(|c| jac[r][NDOF * b + c] * u[b][c]).sum::<f64>()).sum::<f64>();
            }
            (res, jac)
        })
        .collect();
    for (&(e, _), (res, jac)) in kappa.iter().zip(&local) {
        scatter(
            mesh,
            dofs,
            pattern,
            e,
            res,
            Some(jac),
            &mut residual.r_free,
            &mut residual.r_fixed,
            Some(matrices),
        );
    }
}

/// Adds a lumped drag `β_J u_J` (β in pN·s/µm, per master node `J`, all three velocity
/// components) to matrices and residual assembled at zero free unknowns: a Brinkman-like pull
/// toward rest. In `ifem-core` it carries, implicitly, the stiffness of cells tethered in place.
pub fn add_nodal_drag(
    dofs: &DofMap,
    drag: &[(usize, f64)],
    matrices: &mut Matrices,
    residual: &mut Residual,
) {
    let add = |m: &mut CsMat<f64>, row: usize, col: usize, v: f64| {
        let (start, end) = (m.indptr().raw_storage()[row], m.indptr().raw_storage()[row + 1]);
        let pos = m.indices()[start..end].binary_search(&col).expect("diagonal in the pattern");
        m.data_mut()[start + pos] += v;
    };
    for &(j, beta) in drag {
        for c in 0..3 {
            match dofs.dof(j, c) {
                Dof::Free(r) => add(&mut matrices.k_ff, r, r, beta),
                Dof::Fixed(r) => {
                    add(&mut matrices.k_x, r, NDOF * j + c, beta);
                    residual.r_fixed[r] += beta * dofs.fixed_values[r];
                }
            }
        }
    }
}

/// Volume of one element (µm³) by its quadrature rule.
pub fn element_volume(kind: crate::element::ElementKind, x: &[[f64; 3]]) -> f64 {
    kind.quadrature().iter().map(|&(xi, w)| crate::element::physical_point(kind, x, xi, w).dv).sum()
}
