//! Degrees of freedom: periodic identification of nodes, free/fixed numbering, prescribed values.
//!
//! Four unknowns per (master) node, `(u, v, w, p)`. A periodic image node shares its master's
//! unknowns. Fixed unknowns (Dirichlet velocity, the pressure reference) are eliminated from the
//! solved system and kept for the consistent reaction force ([`crate::observables`]).

use std::collections::HashMap;

use crate::FluidError;
use crate::bc::{BoundaryConditions, PressureReference};
use crate::mesh::Mesh;
use ifem_linalg::CsMat;

/// Unknowns per node: three velocity components and the pressure.
pub const NDOF: usize = 4;

/// Where one unknown lives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dof {
    /// Index into the solved (free) unknowns.
    Free(usize),
    /// Index into the prescribed unknowns.
    Fixed(usize),
}

/// The numbering of unknowns for one mesh and one set of boundary conditions.
#[derive(Debug, Clone)]
pub struct DofMap {
    /// Master node of every node (itself unless it is a periodic image).
    pub master: Vec<usize>,
    /// `dofs[NDOF * master + c]`: the unknown of component `c` (3 = pressure) of a master node.
    dofs: Vec<Dof>,
    /// Prescribed values of the fixed unknowns (µm/s or Pa).
    pub fixed_values: Vec<f64>,
    /// The `(node, component)` of every fixed unknown.
    pub fixed_owner: Vec<(usize, usize)>,
    /// Number of free unknowns.
    pub n_free: usize,
    /// Node whose pressure is pinned, if any.
    pub pressure_node: Option<usize>,
}

impl DofMap {
    /// Builds the numbering, checking the conditions for conflicts and missing references.
    pub fn new(mesh: &Mesh, bc: &BoundaryConditions) -> Result<Self, FluidError> {
        let master = periodic_masters(mesh, bc)?;
        let nn = mesh.n_nodes();
        // prescribed value per (master, component) with the label of the condition
        let mut fixed: Vec<Option<(f64, usize)>> = vec![None; NDOF * nn];
        for (ci, d) in bc.dirichlet.iter().enumerate() {
            for &node in mesh.node_set(&d.set)? {
                let v = d.value.at(mesh.nodes[node]);
                for c in 0..3 {
                    if !d.components[c] {
                        continue;
                    }
                    if !v[c].is_finite() {
                        return Err(FluidError::InvalidParameter {
                            field: format!("dirichlet[{ci}] `{}`", d.set),
                            reason: format!("non-finite velocity at node {node}"),
                        });
                    }
                    let slot = &mut fixed[NDOF * master[node] + c];
                    match slot {
                        None => *slot = Some((v[c], ci)),
                        Some((old, oc)) => {
                            let scale = old.abs().max(v[c].abs()).max(1e-300);
                            if (*old - v[c]).abs() > 1e-12 * scale {
                                return Err(FluidError::ConflictingBoundaryConditions {
                                    node,
                                    component: c,
                                    first: format!("dirichlet `{}` = {old}", bc.dirichlet[*oc].set),
                                    second: format!("dirichlet `{}` = {}", d.set, v[c]),
                                });
                            }
                        }
                    }
                }
            }
        }
        for name in &bc.traction_free {
            mesh.node_set(name)?;
        }
        // a component fixed nowhere, with no outlet, leaves a rigid translation undetermined
        if bc.traction_free.is_empty() {
            for c in 0..3 {
                if !(0..nn).any(|n| master[n] == n && fixed[NDOF * n + c].is_some()) {
                    return Err(FluidError::InvalidParameter {
                        field: "boundary_conditions".into(),
                        reason: format!(
                            "velocity component {c} is prescribed nowhere and no boundary is traction-free: \
                             a uniform translation is undetermined"
                        ),
                    });
                }
            }
        }
        let pressure_node = match (&bc.pressure_reference, bc.traction_free.first()) {
            (Some(_), Some(outlet)) => {
                return Err(FluidError::OverdeterminedPressure { outlet: outlet.clone() });
            }
            (None, None) => return Err(FluidError::MissingPressureReference),
            (None, Some(_)) => None,
            (Some(PressureReference::At(x)), None) => {
                let best = (0..nn)
                    .filter(|&n| master[n] == n)
                    .min_by(|&a, &b| dist2(mesh.nodes[a], *x).total_cmp(&dist2(mesh.nodes[b], *x)))
                    .ok_or_else(|| FluidError::InvalidParameter {
                        field: "mesh".into(),
                        reason: "mesh has no nodes".into(),
                    })?;
                fixed[NDOF * best + 3] = Some((0.0, usize::MAX));
                Some(best)
            }
        };
        let mut dofs = vec![Dof::Free(usize::MAX); NDOF * nn];
        let (mut n_free, mut fixed_values, mut fixed_owner) = (0, Vec::new(), Vec::new());
        for n in 0..nn {
            if master[n] != n {
                continue;
            }
            for c in 0..NDOF {
                let k = NDOF * n + c;
                dofs[k] = match fixed[k] {
                    Some((v, _)) => {
                        fixed_values.push(v);
                        fixed_owner.push((n, c));
                        Dof::Fixed(fixed_values.len() - 1)
                    }
                    None => {
                        n_free += 1;
                        Dof::Free(n_free - 1)
                    }
                };
            }
        }
        Ok(Self { master, dofs, fixed_values, fixed_owner, n_free, pressure_node })
    }

    /// A fill-reducing elimination order for the direct factorization of operator `k` on these
    /// unknowns: nested dissection of the mesh ([`ifem_linalg::ordering`]); unknowns beyond the
    /// free ones (a tie's rigid-body unknowns) last.
    pub fn elimination_order(&self, k: &CsMat<f64>, mesh: &Mesh) -> Result<Vec<usize>, FluidError> {
        let nodes = self.free_nodes();
        let point: Vec<Option<usize>> = (0..k.rows()).map(|i| nodes.get(i).copied()).collect();
        Ok(ifem_linalg::ordering::nested_dissection(k, &point, &mesh.nodes)?)
    }

    /// The master node of every free unknown.
    pub fn free_nodes(&self) -> Vec<usize> {
        let mut out = vec![0; self.n_free];
        for (k, d) in self.dofs.iter().enumerate() {
            // a periodic image's entries are an unused Free(usize::MAX) (look-ups go through its
            // master): only masters number their unknowns
            match d {
                Dof::Free(i) if self.master[k / NDOF] == k / NDOF => out[*i] = k / NDOF,
                _ => {}
            }
        }
        out
    }

    /// The unknown of component `c` at node `node` (periodic images resolved).
    #[inline]
    pub fn dof(&self, node: usize, c: usize) -> Dof {
        self.dofs[NDOF * self.master[node] + c]
    }

    /// Number of fixed unknowns.
    pub fn n_fixed(&self) -> usize {
        self.fixed_values.len()
    }

    /// Value of component `c` at `node` given the free solution vector.
    #[inline]
    pub fn value(&self, free: &[f64], node: usize, c: usize) -> f64 {
        match self.dof(node, c) {
            Dof::Free(i) => free[i],
            Dof::Fixed(i) => self.fixed_values[i],
        }
    }
}

fn dist2(a: [f64; 3], b: [f64; 3]) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)
}

/// Matches every periodic pair and returns the master of every node (chains resolved, so a
/// corner image in x and z maps to the single corner master).
fn periodic_masters(mesh: &Mesh, bc: &BoundaryConditions) -> Result<Vec<usize>, FluidError> {
    let mut master: Vec<usize> = (0..mesh.n_nodes()).collect();
    let (lo, hi) = mesh.bounding_box();
    let size = (0..3).map(|d| hi[d] - lo[d]).fold(0.0, f64::max).max(1e-300);
    let tol = 1e-9 * size;
    for p in &bc.periodic {
        let err = |reason: String| FluidError::PeriodicMismatch {
            minus: p.minus.clone(),
            plus: p.plus.clone(),
            axis: p.axis,
            reason,
        };
        if p.axis > 2 {
            return Err(err("axis must be 0, 1 or 2".into()));
        }
        let minus = mesh.node_set(&p.minus)?;
        let plus = mesh.node_set(&p.plus)?;
        if minus.len() != plus.len() {
            return Err(err(format!(
                "{} nodes on the minus face, {} on the plus face",
                minus.len(),
                plus.len()
            )));
        }
        let key = |x: [f64; 3]| {
            let o: Vec<i64> =
                (0..3).filter(|&d| d != p.axis).map(|d| ((x[d] - lo[d]) / tol).round() as i64).collect();
            (o[0], o[1])
        };
        let mut by_key: HashMap<(i64, i64), usize> = HashMap::with_capacity(minus.len());
        for &n in minus {
            by_key.insert(key(mesh.nodes[n]), n);
        }
        for &n in plus {
            let x = mesh.nodes[n];
            // tolerate round-off in the transverse coordinates: try the neighbouring keys too
            let (a, b) = key(x);
            let found = [(0, 0), (-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (1, 1), (-1, 1), (1, -1)]
                .iter()
                .find_map(|(da, db)| by_key.get(&(a + da, b + db)).copied());
            match found {
                Some(m) => {
                    if m == n {
                        return Err(err(format!("node {n} lies on both faces")));
                    }
                    master[n] = m;
                }
                None => {
                    return Err(err(format!("node {n} at {x:?} has no partner on the minus face")));
                }
            }
        }
    }
    // resolve chains (x and z periodic corners)
    for n in 0..master.len() {
        let mut m = master[n];
        let mut hops = 0;
        while master[m] != m {
            m = master[m];
            hops += 1;
            if hops > 8 {
                return Err(FluidError::InvalidParameter {
                    field: "periodic".into(),
                    reason: format!("cyclic periodic identification at node {n}"),
                });
            }
        }
        master[n] = m;
    }
    Ok(master)
}
