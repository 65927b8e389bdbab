//! Cell–cell surface forces (paper eq. 15) as the exact gradient of a pair energy.
//!
//! Input: plain arrays — surface node positions (µm), node areas (µm²), cell ids, optional normals.
//! Energy (aJ = pN·µm), with u_c the truncated pair kernel of [`crate::pair_kernel`]:
//!
//! E = ½ Σ_i Σ_{j: cell(j) ≠ cell(i), |x_i − x_j| < r_c} A_i A_j u_c(|x_i − x_j|)
//!
//! Nodal force F_i = −∂E/∂x_i = −Σ_j A_i A_j u_c'(s) (x_i − x_j)/s (pN); traction F_i/A_i (pN/µm²)
//! is eq. (15)'s force per area at node i. Each pair contributes exactly opposite forces, so
//! Newton's third law holds to round-off. Distances use the minimum image in x and/or z when the
//! box is periodic; coordinates may be unwrapped (continuous). Neighbours are found with a cell list
//! (O(N)); nodes of the same cell never interact.
//!
//! The potential must provide φ', φ'', φ''' ([`SmoothInteraction`]): use a [`crate::Morse`]
//! (printed, fitted to the full model, or coarse-grained). The full Neu–Meiselman energy has a
//! kink at the edge of the depletion zone and is therefore not used pointwise here.
//!
//! The Jacobian ∂F/∂x is returned as one 3×3 block per interacting pair (i < j):
//! ∂F_i/∂x_i = ∂F_j/∂x_j = B,  ∂F_i/∂x_j = ∂F_j/∂x_i = −B,  with
//! B = −A_i A_j [u_c''(s) e eᵀ + (u_c'(s)/s)(I − e eᵀ)],  e = (x_i − x_j)/s,
//! and, for surfaces whose areas move with them, the derivative with respect to the areas:
//! the pair adds A_i A_j g to F_i and −A_i A_j g to F_j, g = −u_c'(s) e, so
//! δF_i = (A_j δA_i + A_i δA_j) g = −δF_j ([`ForceJacobian::apply_areas`]; the caller chains it
//! with the areas' own derivative ∂A/∂x).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::cell_list::{CellList, Periodicity};
use crate::error::{AggregationError, Result, positive};
use crate::pair_kernel::PairKernel;
use crate::potential::SmoothInteraction;

/// Default cutoff of the paper (§2.3): 0.5 µm.
pub const DEFAULT_CUTOFF_UM: f64 = 0.5;

/// Surface nodes of all cells, as plain arrays (one entry per node).
#[derive(Clone, Copy, Debug)]
pub struct Surface<'a> {
    /// Node positions, µm.
    pub points: &'a [[f64; 3]],
    /// Node (tributary) areas, µm².
    pub areas: &'a [f64],
    /// Cell id of each node.
    pub cell_ids: &'a [usize],
    /// Optional outward unit normals (used to report normal tractions).
    pub normals: Option<&'a [[f64; 3]]>,
}

impl<'a> Surface<'a> {
    /// Surface without normals.
    pub fn new(points: &'a [[f64; 3]], areas: &'a [f64], cell_ids: &'a [usize]) -> Self {
        Self { points, areas, cell_ids, normals: None }
    }

    /// Check lengths, finiteness and positive areas.
    pub fn validate(&self) -> Result<()> {
        let n = self.points.len();
        if self.areas.len() != n {
            return Err(AggregationError::LengthMismatch {
                field: "areas",
                expected: n,
                got: self.areas.len(),
            });
        }
        if self.cell_ids.len() != n {
            return Err(AggregationError::LengthMismatch {
                field: "cell_ids",
                expected: n,
                got: self.cell_ids.len(),
            });
        }
        for (i, p) in self.points.iter().enumerate() {
            if let Some(v) = p.iter().find(|v| !v.is_finite()) {
                return Err(AggregationError::NonFiniteEntry { field: "points", index: i, value: *v });
            }
        }
        for (i, &a) in self.areas.iter().enumerate() {
            if !a.is_finite() {
                return Err(AggregationError::NonFiniteEntry { field: "areas", index: i, value: a });
            }
            if a <= 0.0 {
                return Err(AggregationError::NonPositiveEntry { field: "areas", index: i, value: a });
            }
        }
        if let Some(nr) = self.normals {
            if nr.len() != n {
                return Err(AggregationError::LengthMismatch {
                    field: "normals",
                    expected: n,
                    got: nr.len(),
                });
            }
            for (i, p) in nr.iter().enumerate() {
                if let Some(v) = p.iter().find(|v| !v.is_finite()) {
                    return Err(AggregationError::NonFiniteEntry { field: "normals", index: i, value: *v });
                }
            }
        }
        Ok(())
    }
}

/// Options of the surface interaction.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SurfaceForceOptions {
    /// Cutoff distance, µm (default 0.5, the paper's).
    pub cutoff: f64,
    /// Periodic box (minimum image) along x and/or z.
    pub periodicity: Periodicity,
    /// Use rayon threads (the result is identical to the serial one).
    pub parallel: bool,
}

impl Default for SurfaceForceOptions {
    fn default() -> Self {
        Self { cutoff: DEFAULT_CUTOFF_UM, periodicity: Periodicity::none(), parallel: true }
    }
}

/// Forces, tractions and energy of one evaluation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SurfaceForces {
    /// Total adhesion (interaction) energy E, aJ = pN·µm.
    pub energy: f64,
    /// Nodal forces F_i = −∂E/∂x_i, pN.
    pub forces: Vec<[f64; 3]>,
    /// Tractions F_i/A_i (eq. 15, force per area), pN/µm².
    pub tractions: Vec<[f64; 3]>,
    /// Traction · normal per node, when normals were given, pN/µm².
    pub normal_tractions: Option<Vec<f64>>,
    /// Number of interacting pairs (i < j).
    pub n_pairs: usize,
}

/// One pair's Jacobian block B (see the module docs for where it goes).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairBlock {
    /// First node (i < j).
    pub i: usize,
    /// Second node.
    pub j: usize,
    /// B = ∂F_i/∂x_i contribution of this pair, pN/µm.
    pub block: [[f64; 3]; 3],
    /// g = −u_c'(s) e, the pair's force on i per unit area product A_i A_j, pN/µm⁴.
    pub unit_force: [f64; 3],
}

/// Sparse force Jacobian ∂F/∂x as pair blocks.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ForceJacobian {
    /// Number of nodes (the matrix is 3n × 3n).
    pub n_nodes: usize,
    /// One block per interacting pair, sorted by (i, j).
    pub pairs: Vec<PairBlock>,
    /// The node areas it was taken at, µm².
    pub areas: Vec<f64>,
}

impl ForceJacobian {
    /// y = (∂F/∂x) v for a nodal vector v.
    pub fn apply(&self, v: &[[f64; 3]]) -> Result<Vec<[f64; 3]>> {
        if v.len() != self.n_nodes {
            return Err(AggregationError::LengthMismatch {
                field: "v",
                expected: self.n_nodes,
                got: v.len(),
            });
        }
        let mut y = vec![[0.0; 3]; self.n_nodes];
        for p in &self.pairs {
            let dv = [v[p.i][0] - v[p.j][0], v[p.i][1] - v[p.j][1], v[p.i][2] - v[p.j][2]];
            for (a, row) in p.block.iter().enumerate() {
                let s = row[0] * dv[0] + row[1] * dv[1] + row[2] * dv[2];
                y[p.i][a] += s;
                y[p.j][a] -= s;
            }
        }
        Ok(y)
    }

    /// y = (∂F/∂A) δA for node-area changes δA (µm²), pN: the change of the forces when the
    /// areas change at fixed positions (module docs).
    pub fn apply_areas(&self, da: &[f64]) -> Result<Vec<[f64; 3]>> {
        if da.len() != self.n_nodes {
            return Err(AggregationError::LengthMismatch {
                field: "da",
                expected: self.n_nodes,
                got: da.len(),
            });
        }
        let a = &self.areas;
        let mut y = vec![[0.0; 3]; self.n_nodes];
        for p in &self.pairs {
            let c = a[p.j] * da[p.i] + a[p.i] * da[p.j];
            for (d, g) in p.unit_force.iter().enumerate() {
                y[p.i][d] += c * g;
                y[p.j][d] -= c * g;
            }
        }
        Ok(y)
    }

    /// Scalar triplets (row, col, value) of the 3n × 3n matrix (duplicates are to be summed).
    pub fn triplets(&self) -> Vec<(usize, usize, f64)> {
        let mut t = Vec::with_capacity(self.pairs.len() * 36);
        for p in &self.pairs {
            for a in 0..3 {
                for b in 0..3 {
                    let v = p.block[a][b];
                    t.push((3 * p.i + a, 3 * p.i + b, v));
                    t.push((3 * p.j + a, 3 * p.j + b, v));
                    t.push((3 * p.i + a, 3 * p.j + b, -v));
                    t.push((3 * p.j + a, 3 * p.i + b, -v));
                }
            }
        }
        t
    }
}

/// The surface interaction: a pair kernel, a cutoff and a periodic box.
#[derive(Clone, Debug)]
pub struct SurfaceInteraction<P> {
    kernel: PairKernel<P>,
    options: SurfaceForceOptions,
}

struct NodeResult {
    force: [f64; 3],
    energy: f64,
    pairs: usize,
}

impl<P: SmoothInteraction> SurfaceInteraction<P> {
    /// Interaction with energy-per-area `potential` (e.g. a [`crate::Morse`]).
    pub fn new(potential: P, options: SurfaceForceOptions) -> Result<Self> {
        positive("cutoff", options.cutoff)?;
        options.periodicity.validate(options.cutoff)?;
        Ok(Self { kernel: PairKernel::new(potential, options.cutoff)?, options })
    }

    /// The pair kernel in use.
    pub fn kernel(&self) -> &PairKernel<P> {
        &self.kernel
    }

    /// The options in use.
    pub fn options(&self) -> &SurfaceForceOptions {
        &self.options
    }

    fn node(&self, i: usize, s: &Surface, list: &CellList, scratch: &mut Vec<usize>) -> Result<NodeResult> {
        let rc2 = self.options.cutoff * self.options.cutoff;
        let per = &self.options.periodicity;
        let mut force = [0.0; 3];
        let mut energy = 0.0;
        let mut pairs = 0;
        let mut err = None;
        let xi = s.points[i];
        let ci = s.cell_ids[i];
        let ai = s.areas[i];
        list.for_each_candidate(i, scratch, |j| {
            if s.cell_ids[j] == ci || err.is_some() {
                return;
            }
            let d = per.separation(&xi, &s.points[j]);
            let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            if r2 >= rc2 {
                return;
            }
            let r = r2.sqrt();
            if r <= 1e-12 * self.options.cutoff {
                err = Some(AggregationError::CoincidentNodes { i: i.min(j), j: i.max(j), distance: r });
                return;
            }
            let [u, du, _] = self.kernel.eval(r);
            let w = ai * s.areas[j];
            energy += w * u;
            let c = -w * du / r;
            for a in 0..3 {
                force[a] += c * d[a];
            }
            if j > i {
                pairs += 1;
            }
        });
        match err {
            Some(e) => Err(e),
            None => Ok(NodeResult { force, energy, pairs }),
        }
    }

    /// Energy, nodal forces and tractions.
    pub fn compute(&self, surface: &Surface) -> Result<SurfaceForces> {
        surface.validate()?;
        let list = CellList::new(surface.points, self.options.cutoff, &self.options.periodicity)?;
        let n = surface.points.len();
        let results: Vec<NodeResult> = if self.options.parallel {
            (0..n)
                .into_par_iter()
                .map_init(|| Vec::with_capacity(125), |scratch, i| self.node(i, surface, &list, scratch))
                .collect::<Result<_>>()?
        } else {
            let mut scratch = Vec::with_capacity(125);
            (0..n).map(|i| self.node(i, surface, &list, &mut scratch)).collect::<Result<_>>()?
        };
        let energy = 0.5 * results.iter().map(|r| r.energy).sum::<f64>();
        let n_pairs = results.iter().map(|r| r.pairs).sum();
        let forces: Vec<[f64; 3]> = results.iter().map(|r| r.force).collect();
        let tractions: Vec<[f64; 3]> =
            forces.iter().zip(surface.areas).map(|(f, &a)| [f[0] / a, f[1] / a, f[2] / a]).collect();
        let normal_tractions = surface.normals.map(|nr| {
            tractions.iter().zip(nr).map(|(t, n)| t[0] * n[0] + t[1] * n[1] + t[2] * n[2]).collect()
        });
        Ok(SurfaceForces { energy, forces, tractions, normal_tractions, n_pairs })
    }

    /// Total adhesion energy only, aJ.
    pub fn energy(&self, surface: &Surface) -> Result<f64> {
        Ok(self.compute(surface)?.energy)
    }

    fn node_blocks(
        &self,
        i: usize,
        s: &Surface,
        list: &CellList,
        scratch: &mut Vec<usize>,
    ) -> Result<Vec<PairBlock>> {
        let rc2 = self.options.cutoff * self.options.cutoff;
        let per = &self.options.periodicity;
        let mut out = Vec::new();
        let mut err = None;
        list.for_each_candidate(i, scratch, |j| {
            if j < i || s.cell_ids[j] == s.cell_ids[i] || err.is_some() {
                return;
            }
            let d = per.separation(&s.points[i], &s.points[j]);
            let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            if r2 >= rc2 {
                return;
            }
            let r = r2.sqrt();
            if r <= 1e-12 * self.options.cutoff {
                err = Some(AggregationError::CoincidentNodes { i, j, distance: r });
                return;
            }
            let [_, du, d2u] = self.kernel.eval(r);
            let w = s.areas[i] * s.areas[j];
            let e = [d[0] / r, d[1] / r, d[2] / r];
            let mut block = [[0.0; 3]; 3];
            for a in 0..3 {
                for b in 0..3 {
                    let id = if a == b { 1.0 } else { 0.0 };
                    block[a][b] = -w * (d2u * e[a] * e[b] + du / r * (id - e[a] * e[b]));
                }
            }
            out.push(PairBlock { i, j, block, unit_force: [-du * e[0], -du * e[1], -du * e[2]] });
        });
        match err {
            Some(e) => Err(e),
            None => {
                out.sort_unstable_by_key(|p| p.j);
                Ok(out)
            }
        }
    }

    /// Force Jacobian ∂F/∂x as pair blocks (for implicit coupling).
    pub fn jacobian(&self, surface: &Surface) -> Result<ForceJacobian> {
        surface.validate()?;
        let list = CellList::new(surface.points, self.options.cutoff, &self.options.periodicity)?;
        let n = surface.points.len();
        let per_node: Vec<Vec<PairBlock>> = if self.options.parallel {
            (0..n)
                .into_par_iter()
                .map_init(
                    || Vec::with_capacity(125),
                    |scratch, i| self.node_blocks(i, surface, &list, scratch),
                )
                .collect::<Result<_>>()?
        } else {
            let mut scratch = Vec::with_capacity(125);
            (0..n).map(|i| self.node_blocks(i, surface, &list, &mut scratch)).collect::<Result<_>>()?
        };
        Ok(ForceJacobian {
            n_nodes: n,
            pairs: per_node.into_iter().flatten().collect(),
            areas: surface.areas.to_vec(),
        })
    }
}
