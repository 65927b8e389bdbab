//! The markers' mobility block `M̃ = W A⁻¹ Wᵀ + δ` of the rigid-cells constraint: built from
//! batched Stokes solves with the fixed operator, factored, turned with the cells (the
//! preconditioner of [`super::RigidConstraint`]), and the transfer's spread and interpolation at
//! marker rows (eqs. 18–19).

use nalgebra::{Cholesky, DMatrix, DVector, Dyn, Rotation3, Vector3};

use ifem_fluid::FluidError;

use super::MOBILITY_FLOOR;
use crate::CoreError;
use crate::transfer::Transfer;

/// Columns per batched solve while a mobility block is built (128, with the sequential
/// triangular solves: the default rouleau's first step, its block of 1,077 columns, 5.0–5.1 s of
/// fluid against 6.2–6.5 s at 64 and 6.1–7.4 s at 256, 2026-12-17; at 32 against 64 with the
/// parallel solves: 8.6 against 7.0 s).
const BATCH: usize = 128;

/// The factored mobility block of a cell shape, in the orientation it was computed at, with the
/// reference mobility m₀ it is scaled by.
#[derive(Debug, Clone)]
pub(super) struct Block {
    /// The orientation of each cell it covers when it was computed.
    pub(super) rotations: Vec<Rotation3<f64>>,
    pub(super) factor: Cholesky<f64, Dyn>,
    pub(super) m0: f64,
    /// Built over every cell's markers at once (their hydrodynamic coupling included), or over
    /// cell 0's and rotated into each cell.
    pub(super) joint: bool,
}

/// A block as a checkpoint keeps it: the orientations it was computed at (row-major 3 × 3), its
/// Cholesky factor `L` (column-major, `dim × dim`), m₀ and whether it is joint.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BlockState {
    rotations: Vec<[f64; 9]>,
    dim: usize,
    lower: Vec<f64>,
    m0: f64,
    joint: bool,
}

impl Block {
    /// What a checkpoint keeps of the block.
    pub(super) fn state(&self) -> BlockState {
        let l = self.factor.l();
        BlockState {
            rotations: self.rotations.iter().map(|r| std::array::from_fn(|i| r[(i / 3, i % 3)])).collect(),
            dim: l.nrows(),
            lower: l.as_slice().to_vec(),
            m0: self.m0,
            joint: self.joint,
        }
    }

    /// The block of a checkpoint (`None` when its sizes or values do not hold together).
    pub(super) fn from_state(s: &BlockState) -> Option<Block> {
        let fine = s.lower.len() == s.dim * s.dim
            && s.lower.iter().chain(s.rotations.iter().flatten()).all(|v| v.is_finite())
            && s.m0.is_finite()
            && s.m0 > 0.0;
        fine.then(|| Block {
            rotations: s
                .rotations
                .iter()
                .map(|r| Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_row_slice(r)))
                .collect(),
            factor: Cholesky::pack_dirty(DMatrix::from_column_slice(s.dim, s.dim, &s.lower)),
            m0: s.m0,
            joint: s.joint,
        })
    }

    /// `M̃⁻¹ r` on every cell's markers (segments of `3q`): each segment turned back by its
    /// cell's rotation since the block was computed, solved, turned forward (`T M̃⁻¹ Tᵀ`). For
    /// the joint block this carries the cells' coupling along when they turn together, as a
    /// tumbling aggregate does; for the per-shape block it is the shape's block in each cell.
    pub(super) fn solve(&self, now: &[Rotation3<f64>], q: usize, r: &[f64]) -> Vec<f64> {
        let turn = |c: usize| now[c] * self.rotations[if self.joint { c } else { 0 }].inverse();
        let mut out = Vec::with_capacity(r.len());
        if self.joint {
            let turns: Vec<_> = (0..now.len()).map(turn).collect();
            let back = turned(&turns, q, r, true);
            let s = self.factor.solve(&DVector::from_column_slice(&back));
            out.extend(turned(&turns, q, s.as_slice(), false));
        } else {
            for c in 0..now.len() {
                let seg = &r[c * 3 * q..(c + 1) * 3 * q];
                let back = turned(&[turn(c)], q, seg, true);
                let s = self.factor.solve(&DVector::from_column_slice(&back));
                out.extend(turned(&[turn(c)], q, s.as_slice(), false));
            }
        }
        out
    }

    /// Builds the block `M̃ / m₀ = W A⁻¹ Wᵀ / m₀ + ε` (dimensionless) of the markers at transfer
    /// rows `rows` (cell 0's, or all cells' when `joint`; their `rotations`) with the responses of
    /// `fluid` (the whole operator's, or a local problem's) and factors it, scaled by the
    /// reference mobility `m0` (set from this block's mean self-mobility when unset).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn build(
        m0: &mut Option<f64>,
        fluid: Fluid<'_>,
        t: &Transfer,
        rows: &[usize],
        rotations: Vec<Rotation3<f64>>,
        joint: bool,
        solves: &mut usize,
    ) -> Result<Block, CoreError> {
        let cols = 3 * rows.len();
        let mut m = DMatrix::<f64>::zeros(cols, cols);
        for start in (0..cols).step_by(BATCH) {
            let k = BATCH.min(cols - start);
            let units: Vec<Vec<f64>> = (start..start + k)
                .map(|j| {
                    let mut e = vec![0.0; cols];
                    e[j] = 1.0;
                    e
                })
                .collect();
            for (j, v) in responses(fluid, t, rows, &units)?.iter().enumerate() {
                m.set_column(start + j, &DVector::from_column_slice(v));
            }
            *solves += k;
        }
        let m0 = *m0.get_or_insert_with(|| m.diagonal().mean());
        let mut s = (&m + m.transpose()) * (0.5 / m0);
        for i in 0..cols {
            s[(i, i)] += MOBILITY_FLOOR;
        }
        let factor = Cholesky::new(s).ok_or_else(|| {
            CoreError::invalid(
                "time.marker_spacing",
                "the markers' mobility is not positive definite: markers too close for the fluid mesh",
            )
        })?;
        Ok(Block { rotations, factor, m0, joint })
    }
}

/// Marker values `r` (segments of `3q`, one per turn) rotated marker by marker by `turns`
/// (`back`: by their inverses).
fn turned(turns: &[Rotation3<f64>], q: usize, r: &[f64], back: bool) -> Vec<f64> {
    let mut out = vec![0.0; r.len()];
    for (m, chunk) in r.chunks(3).enumerate() {
        let turn = &turns[m / q];
        let v = Vector3::new(chunk[0], chunk[1], chunk[2]);
        let w = if back { turn.inverse() * v } else { turn * v };
        out[3 * m..3 * m + 3].copy_from_slice(w.as_slice());
    }
    out
}

/// Nodal velocities (µm/s) for `nrhs` sets of nodal loads (pN) back to back, over mesh nodes
/// `nodes`: [`ifem_fluid::StokesFlow::plain_response`] or a local problem's
/// ([`ifem_fluid::problem::LocalStokes::response`]).
#[derive(Clone, Copy)]
pub(super) struct Fluid<'a> {
    pub(super) nodes: usize,
    pub(super) response: &'a Response<'a>,
}

/// Nodal velocities for `nrhs` sets of nodal loads ([`Fluid`]).
pub(super) type Response<'a> = dyn Fn(&[[f64; 3]], usize) -> Result<Vec<[f64; 3]>, FluidError> + 'a;

/// `W A⁻¹ Wᵀ f` for each of `forces` (pN, three per transfer row of `rows`, marker after marker):
/// the velocities (µm/s) the markers' forces give at the markers, batched solves of `fluid`,
/// `BATCH` at a time.
pub(super) fn responses(
    fluid: Fluid<'_>,
    t: &Transfer,
    rows: &[usize],
    forces: &[Vec<f64>],
) -> Result<Vec<Vec<f64>>, CoreError> {
    let n_nodes = fluid.nodes;
    let mut out = Vec::with_capacity(forces.len());
    for batch in forces.chunks(BATCH) {
        let mut loads = vec![[0.0; 3]; n_nodes * batch.len()];
        for (j, f) in batch.iter().enumerate() {
            let set = &mut loads[j * n_nodes..(j + 1) * n_nodes];
            for (m, &row) in rows.iter().enumerate() {
                let fm = [f[3 * m], f[3 * m + 1], f[3 * m + 2]];
                // a block's unit columns load one marker each
                if fm != [0.0; 3] {
                    add_spread(t, row, fm, set);
                }
            }
        }
        let v = (fluid.response)(&loads, batch.len())?;
        for j in 0..batch.len() {
            let wv = interpolate_rows(t, rows, &v[j * n_nodes..(j + 1) * n_nodes]);
            out.push(wv.into_iter().flatten().collect());
        }
    }
    Ok(out)
}

/// Adds the force `f` (pN) of transfer row `row` to the nodal loads `loads` (eq. 19).
pub(super) fn add_spread(t: &Transfer, row: usize, f: [f64; 3], loads: &mut [[f64; 3]]) {
    for (j, &w) in t.w.outer_view(row).expect("row").iter() {
        for a in 0..3 {
            loads[j][a] += w * f[a];
        }
    }
}

/// The fluid nodes transfer rows `rows` interpolate from (eq. 18's supports).
pub(super) fn support_nodes(t: &Transfer, rows: &[usize]) -> Vec<usize> {
    let mut nodes: Vec<usize> =
        rows.iter().flat_map(|&i| t.w.outer_view(i).expect("row").indices().to_vec()).collect();
    nodes.sort_unstable();
    nodes.dedup();
    nodes
}

/// Velocity at transfer rows `rows` from nodal values `v` (masters first).
pub(super) fn interpolate_rows(t: &Transfer, rows: &[usize], v: &[[f64; 3]]) -> Vec<[f64; 3]> {
    rows.iter()
        .map(|&i| {
            let mut out = [0.0; 3];
            for (j, &w) in t.w.outer_view(i).expect("row").iter() {
                for a in 0..3 {
                    out[a] += w * v[j][a];
                }
            }
            out
        })
        .collect()
}
