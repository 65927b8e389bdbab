//! The cells' stiffness `K = −∂F/∂x` as one scalar sparse matrix over all particles (row and
//! column `3·particle + c`), for a preconditioner: the elastic tangents, the sparse part of the
//! area and volume constraints' Hessian (their two rank-one parts per cell are left out: they
//! would couple every particle of a cell), the tethers, and the aggregation's pair blocks carried
//! from the surface vertices to the particles (`Sᵀ (−J) S`, each pair's block made positive
//! semi-definite: an attraction's negative stiffness is left to the Krylov solver). The
//! aggregation's area part (the vertex areas move with the membrane, [`CellSet::apply_stiffness`])
//! is not symmetric and is left to the Krylov solver too.

use nalgebra::{Matrix3, SymmetricEigen};
use sprs::{CsMat, TriMat};

use super::CellSet;
use super::set::SolidStiffness;

impl CellSet {
    /// `K` at the stiffness `k` (module docs), `3N × 3N` for `N` particles in all.
    pub fn stiffness_matrix(&self, k: &SolidStiffness) -> CsMat<f64> {
        let model = &self.model;
        let n = model.n_nodes();
        let dim = 3 * n * self.len();
        let mut t = TriMat::new((dim, dim));
        let block = |t: &mut TriMat<f64>, i: usize, j: usize, b: &Matrix3<f64>| {
            for a in 0..3 {
                for c in 0..3 {
                    if b[(a, c)] != 0.0 {
                        t.add_triplet(3 * i + a, 3 * j + c, b[(a, c)]);
                    }
                }
            }
        };
        for (c, tan) in k.tangents.iter().enumerate() {
            let sparse = k.penalties.get(c).map(|p| &p.0);
            for m in std::iter::once(tan).chain(sparse) {
                for row in 0..m.n_rows() {
                    for e in m.row_ptr[row]..m.row_ptr[row + 1] {
                        block(&mut t, c * n + row, c * n + m.cols[e], &m.blocks[e]);
                    }
                }
            }
        }
        for tether in &self.tethers {
            block(&mut t, tether.particle, tether.particle, &(Matrix3::identity() * tether.stiffness));
        }
        let elastic: CsMat<f64> = t.to_csr();
        let Some(jac) = &k.aggregation else { return elastic };
        // the pairs' PSD blocks on the surface vertices, carried to the particles by S
        let ns = model.n_surface();
        let mut pairs = TriMat::new((3 * ns * self.len(), 3 * ns * self.len()));
        for p in &jac.pairs {
            // K_pair = −B on (i,i) and (j,j), +B on (i,j) and (j,i); its PSD part
            let b = Matrix3::from_fn(|a, c| -0.5 * (p.block[a][c] + p.block[c][a]));
            let mut e = SymmetricEigen::new(b);
            e.eigenvalues.iter_mut().for_each(|l| *l = l.max(0.0));
            let kp = e.recompose();
            block(&mut pairs, p.i, p.i, &kp);
            block(&mut pairs, p.j, p.j, &kp);
            block(&mut pairs, p.i, p.j, &(-kp));
            block(&mut pairs, p.j, p.i, &(-kp));
        }
        let mut s3 = TriMat::new((3 * ns * self.len(), dim));
        for v in 0..ns * self.len() {
            let (idx, val, _) = model.surface.row(v % ns);
            for (&i, &w) in idx.iter().zip(val) {
                for c in 0..3 {
                    s3.add_triplet(3 * v + c, 3 * ((v / ns) * n + i) + c, w);
                }
            }
        }
        let (pairs, s3): (CsMat<f64>, CsMat<f64>) = (pairs.to_csr(), s3.to_csr());
        let st: CsMat<f64> = s3.transpose_view().to_csr();
        let aggregation = &st * &(&pairs * &s3);
        &elastic + &aggregation
    }
}
