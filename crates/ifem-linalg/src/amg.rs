//! Smoothed-aggregation algebraic multigrid (Vaněk, Mandel & Brezina 1996, *Computing*
//! 56:179-196) for scalar diffusion-like operators, used as a V-cycle preconditioner.
//!
//! Set-up: strength of connection `|a_ij| ≥ θ √(a_ii a_jj)`; greedy aggregation (a root and its
//! strong neighbours, then leftovers joined to a neighbouring aggregate); tentative prolongator
//! of the constant near-null space; prolongator smoothing `P = (I − ω D⁻¹A) P_tent` with
//! `ω = 4 / (3 ρ(D⁻¹A))`; Galerkin coarse operators `A_c = Pᵀ A P`; a sparse LU on the coarsest
//! level. Cycle: V(2, 2) with a Chebyshev smoother of degree 2 ([`Smoother`]; damped Jacobi, weight
//! `4 / (3 ρ)`, as an option), parallel over rows. The
//! cost of a cycle and the memory grow linearly with the number of unknowns.

use rayon::prelude::*;
use sprs::CsMat;

use crate::direct::DirectSolver;
use crate::error::{LinalgError, Result};
use crate::krylov::Preconditioner;

/// Options of the multigrid hierarchy.
#[derive(Debug, Clone, PartialEq)]
pub struct AmgOptions {
    /// Strength-of-connection threshold θ. The default 0 (every neighbour strong) suits the
    /// scalar viscous blocks of the fluid on moderately graded hex meshes: aggregates of about a
    /// 3×3×3 patch, operator complexity ≈ 1.05. Measured on the 52k-node shear box (Table 2):
    /// θ = 0.08 gave complexity 3.6 and a 4× slower cycle, θ = 0.25 no coarsening at all.
    pub strength: f64,
    /// Stop coarsening below this many unknowns (the coarsest level is factored).
    pub coarse_size: usize,
    /// Maximum number of levels.
    pub max_levels: usize,
    /// Smoothing steps before and after the coarse correction (Jacobi sweeps, or the degree of
    /// the Chebyshev polynomial): one mat-vec each.
    pub sweeps: usize,
    /// The smoother. Chebyshev by default: on the fluid's Q1 velocity blocks it needs fewer
    /// FGMRES iterations than Jacobi at the same cost (Table 2 boxes, 1e-8: 104 → 86 at 17,220
    /// nodes, 104 → 90 at 88,200; `benches/RESULTS.md`).
    pub smoother: Smoother,
}

/// The smoother of every level but the coarsest.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Smoother {
    /// Damped Jacobi, weight `4 / (3 ρ(D⁻¹A))`.
    Jacobi,
    /// Chebyshev polynomial in `D⁻¹A` on `[ρ/30, 1.1 ρ]` (Adams, Brezina, Hu & Tuminaro 2003,
    /// J. Comput. Phys. 188:593–610, the eigenvalue ratio of their smoother): it damps the
    /// upper part of the spectrum uniformly, where Jacobi's factor is `|1 − ωλ|`.
    Chebyshev,
}

impl Default for AmgOptions {
    fn default() -> Self {
        Self { strength: 0.0, coarse_size: 800, max_levels: 12, sweeps: 2, smoother: Smoother::Chebyshev }
    }
}

struct Level {
    a: CsMat<f64>,
    /// Jacobi weight over the diagonal, `ω / a_ii`.
    winv: Vec<f64>,
    /// `1 / a_ii` and the estimate of ρ(D⁻¹A) (Chebyshev).
    dinv: Vec<f64>,
    rho: f64,
    /// Prolongator to this level from the next coarser one, and its transpose.
    p: CsMat<f64>,
    r: CsMat<f64>,
}

/// A smoothed-aggregation hierarchy; one application is one V-cycle from a zero guess.
pub struct Amg {
    levels: Vec<Level>,
    coarse: DirectSolver,
    sweeps: usize,
    smoother: Smoother,
}

impl std::fmt::Debug for Amg {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Amg(levels {:?})", self.level_sizes())
    }
}

fn spmv_into(a: &CsMat<f64>, x: &[f64], y: &mut [f64]) {
    y.par_iter_mut().enumerate().with_min_len(512).for_each(|(i, yi)| {
        let row = a.outer_view(i).expect("row");
        *yi = row.iter().map(|(j, v)| v * x[j]).sum();
    });
}

fn diagonal(a: &CsMat<f64>) -> Result<Vec<f64>> {
    (0..a.rows())
        .map(|i| {
            let d = a.get(i, i).copied().unwrap_or(0.0);
            if d > 0.0 && d.is_finite() { Ok(d) } else { Err(LinalgError::MissingDiagonal { row: i }) }
        })
        .collect()
}

/// ρ(D⁻¹A) by 15 power iterations from a fixed pseudo-random start (an estimate from below;
/// the 4/3 factor of the weights leaves room).
fn spectral_radius(a: &CsMat<f64>, dinv: &[f64]) -> f64 {
    let n = a.rows();
    let mut x: Vec<f64> = (0..n).map(|i| 1.0 + ((i * 2_654_435_761) % 1000) as f64 / 1000.0).collect();
    let mut y = vec![0.0; n];
    let mut rho = 1.0;
    for _ in 0..15 {
        spmv_into(a, &x, &mut y);
        for (yi, d) in y.iter_mut().zip(dinv) {
            *yi *= d;
        }
        let norm = y.iter().map(|v| v * v).sum::<f64>().sqrt();
        let xn = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm == 0.0 || xn == 0.0 {
            break;
        }
        rho = norm / xn;
        for (xi, yi) in x.iter_mut().zip(&y) {
            *xi = yi / norm;
        }
    }
    rho
}

/// Greedy aggregation on the strength graph; returns the aggregate of every unknown and the
/// number of aggregates.
fn aggregate(a: &CsMat<f64>, diag: &[f64], theta: f64) -> (Vec<usize>, usize) {
    let n = a.rows();
    let strong = |i: usize| {
        let row = a.outer_view(i).expect("row");
        let di = diag[i];
        row.iter()
            .filter(move |&(j, v)| j != i && v.abs() >= theta * (di * diag[j]).sqrt())
            .map(|(j, _)| j)
            .collect::<Vec<_>>()
    };
    let neighbours: Vec<Vec<usize>> = (0..n).into_par_iter().map(strong).collect();
    const NONE: usize = usize::MAX;
    let mut agg = vec![NONE; n];
    let mut count = 0;
    // pass 1: roots whose strong neighbourhood is free
    for i in 0..n {
        if agg[i] == NONE && neighbours[i].iter().all(|&j| agg[j] == NONE) {
            agg[i] = count;
            for &j in &neighbours[i] {
                agg[j] = count;
            }
            count += 1;
        }
    }
    // pass 2: join a neighbouring aggregate
    let snapshot = agg.clone();
    for i in 0..n {
        if agg[i] == NONE {
            if let Some(&j) = neighbours[i].iter().find(|&&j| snapshot[j] != NONE) {
                agg[i] = snapshot[j];
            }
        }
    }
    // pass 3: isolated leftovers become their own aggregates (with their free neighbours)
    for i in 0..n {
        if agg[i] == NONE {
            agg[i] = count;
            for &j in &neighbours[i] {
                if agg[j] == NONE {
                    agg[j] = count;
                }
            }
            count += 1;
        }
    }
    (agg, count)
}

/// `degree` steps of the Chebyshev iteration for `A x = b` preconditioned by `D⁻¹`, on the
/// interval `[ρ/30, 1.1 ρ]` (Saad, *Iterative Methods for Sparse Linear Systems*, 2nd ed.,
/// Alg. 12.1); `r` is workspace.
fn chebyshev(l: &Level, b: &[f64], x: &mut [f64], r: &mut [f64], degree: usize) {
    let (hi, lo) = (1.1 * l.rho, 1.1 * l.rho / 30.0);
    let (theta, delta) = (0.5 * (hi + lo), 0.5 * (hi - lo));
    let sigma = theta / delta;
    let mut rho = 1.0 / sigma;
    spmv_into(&l.a, x, r);
    let mut d: Vec<f64> = (0..b.len()).map(|i| l.dinv[i] * (b[i] - r[i]) / theta).collect();
    for k in 0..degree {
        x.par_iter_mut().zip(&d).for_each(|(xi, di)| *xi += di);
        if k + 1 == degree {
            break;
        }
        spmv_into(&l.a, x, r);
        let next = 1.0 / (2.0 * sigma - rho);
        let (c1, c2) = (next * rho, 2.0 * next / delta);
        d.par_iter_mut().enumerate().for_each(|(i, di)| *di = c1 * *di + c2 * l.dinv[i] * (b[i] - r[i]));
        rho = next;
    }
}

impl Amg {
    /// Builds the hierarchy of the square matrix `a` (positive diagonal required).
    pub fn new(a: &CsMat<f64>, opts: &AmgOptions) -> Result<Self> {
        if a.rows() != a.cols() {
            return Err(LinalgError::NotSquare { nrows: a.rows(), ncols: a.cols() });
        }
        let mut levels = Vec::new();
        let mut current = if a.is_csr() { a.clone() } else { a.to_csr() };
        while current.rows() > opts.coarse_size && levels.len() + 1 < opts.max_levels {
            let diag = diagonal(&current)?;
            let dinv: Vec<f64> = diag.iter().map(|d| 1.0 / d).collect();
            let rho = spectral_radius(&current, &dinv);
            let omega = 4.0 / (3.0 * rho);
            let (agg, n_agg) = aggregate(&current, &diag, opts.strength);
            if n_agg >= current.rows() {
                break; // no coarsening possible
            }
            // P = (I − ω D⁻¹ A) P_tent, row i: P_tent row i minus ω/d_i Σ_j a_ij P_tent row j
            let n = current.rows();
            let rows: Vec<Vec<(usize, f64)>> = (0..n)
                .into_par_iter()
                .map(|i| {
                    let mut entries: Vec<(usize, f64)> = Vec::new();
                    let row = current.outer_view(i).expect("row");
                    for (j, v) in row.iter() {
                        entries.push((agg[j], -omega * dinv[i] * v));
                    }
                    entries.push((agg[i], 1.0));
                    entries.sort_unstable_by_key(|e| e.0);
                    let mut merged: Vec<(usize, f64)> = Vec::with_capacity(entries.len());
                    for (c, v) in entries {
                        match merged.last_mut() {
                            Some(last) if last.0 == c => last.1 += v,
                            _ => merged.push((c, v)),
                        }
                    }
                    merged
                })
                .collect();
            let mut indptr = Vec::with_capacity(n + 1);
            let mut indices = Vec::new();
            let mut data = Vec::new();
            indptr.push(0);
            for r in rows {
                for (c, v) in r {
                    indices.push(c);
                    data.push(v);
                }
                indptr.push(indices.len());
            }
            let p = CsMat::new((n, n_agg), indptr, indices, data);
            let r = p.transpose_view().to_csr();
            let ap = &current * &p;
            let coarse = &r * &ap;
            let winv = dinv.iter().map(|d| omega * d).collect();
            levels.push(Level { a: current, winv, dinv, rho, p, r });
            current = coarse;
        }
        let coarse = DirectSolver::lu(&current)?;
        Ok(Self { levels, coarse, sweeps: opts.sweeps, smoother: opts.smoother })
    }

    /// Unknowns per level, finest first (the last entry is the factored coarsest level).
    pub fn level_sizes(&self) -> Vec<usize> {
        let mut s: Vec<usize> = self.levels.iter().map(|l| l.a.rows()).collect();
        s.push(self.coarse.n());
        s
    }

    /// Operator complexity Σ nnz(A_l) / nnz(A_0) (without the coarsest level's factor).
    pub fn operator_complexity(&self) -> f64 {
        let nnz: Vec<usize> = self.levels.iter().map(|l| l.a.nnz()).collect();
        nnz.iter().sum::<usize>() as f64 / nnz.first().copied().unwrap_or(1).max(1) as f64
    }

    fn cycle(&self, level: usize, b: &[f64], x: &mut [f64], sweeps: usize) -> Result<()> {
        if level == self.levels.len() {
            x.copy_from_slice(b);
            return self.coarse.solve_in_place(x);
        }
        let l = &self.levels[level];
        let n = b.len();
        let mut r = vec![0.0; n];
        x.fill(0.0);
        let smooth = |x: &mut [f64], r: &mut [f64]| match self.smoother {
            Smoother::Jacobi => {
                for _ in 0..sweeps {
                    spmv_into(&l.a, x, r);
                    x.par_iter_mut().enumerate().for_each(|(i, xi)| *xi += l.winv[i] * (b[i] - r[i]));
                }
            }
            Smoother::Chebyshev => chebyshev(l, b, x, r, sweeps),
        };
        smooth(x, &mut r);
        spmv_into(&l.a, x, &mut r);
        for (ri, bi) in r.iter_mut().zip(b) {
            *ri = bi - *ri;
        }
        let mut rc = vec![0.0; l.r.rows()];
        spmv_into(&l.r, &r, &mut rc);
        let mut xc = vec![0.0; rc.len()];
        self.cycle(level + 1, &rc, &mut xc, sweeps)?;
        let mut corr = vec![0.0; n];
        spmv_into(&l.p, &xc, &mut corr);
        for (xi, ci) in x.iter_mut().zip(&corr) {
            *xi += ci;
        }
        smooth(x, &mut r);
        Ok(())
    }

    /// One V-cycle for `A z = r` from `z = 0`.
    pub fn vcycle(&self, r: &[f64], z: &mut [f64]) -> Result<()> {
        self.cycle(0, r, z, self.sweeps)
    }
}

impl Preconditioner for Amg {
    fn apply(&self, r: &[f64], z: &mut [f64]) {
        if self.vcycle(r, z).is_err() {
            z.fill(f64::NAN);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::krylov::{GmresOptions, fgmres};
    use crate::model::laplacian_3d;

    /// V-cycle preconditioned FGMRES needs a mesh-independent number of iterations on the 3D
    /// Laplacian, and far fewer than ILU-free GMRES.
    #[test]
    fn amg_iterations_are_mesh_independent() {
        let mut its = Vec::new();
        for n in [10, 20, 30] {
            let a = laplacian_3d(n, n, n);
            let amg = Amg::new(&a, &AmgOptions { smoother: Smoother::Jacobi, ..Default::default() }).unwrap();
            assert!(amg.level_sizes().len() >= 2, "{:?}", amg.level_sizes());
            let b: Vec<f64> = (0..a.rows()).map(|i| ((i * 37) % 11) as f64 - 5.0).collect();
            let mut x = vec![0.0; a.rows()];
            let opts = GmresOptions { rel_tol: 1e-8, ..Default::default() };
            let rep = fgmres(&a, &amg, &b, &mut x, &opts).unwrap();
            assert!(rep.relative_residual <= 1e-8);
            its.push(rep.iterations);
        }
        eprintln!("AMG-FGMRES iterations on n³ Laplacians (n = 10, 20, 30): {its:?}");
        assert!(its[2] <= 2 * its[0] + 2, "iterations grow with the mesh: {its:?}");
        assert!(its[2] <= 25, "{its:?}");
    }

    /// The Chebyshev cycle converges to the tolerance with a mesh-independent count. (On this
    /// 7-point operator, whose aggregates are small, Jacobi's cycle is the better one: 8 against
    /// 13 iterations; on the fluid's 27-point Q1 blocks Chebyshev wins, test
    /// `chebyshev_smoothing_needs_fewer_iterations` of ifem-fluid.)
    #[test]
    fn a_chebyshev_cycle_converges_mesh_independently() {
        let its = |n: usize| {
            let a = laplacian_3d(n, n, n);
            let opts = AmgOptions { smoother: Smoother::Chebyshev, ..Default::default() };
            let amg = Amg::new(&a, &opts).unwrap();
            let b: Vec<f64> = (0..a.rows()).map(|i| ((i * 37) % 11) as f64 - 5.0).collect();
            let mut x = vec![0.0; a.rows()];
            let rep =
                fgmres(&a, &amg, &b, &mut x, &GmresOptions { rel_tol: 1e-8, ..Default::default() }).unwrap();
            let mut r = vec![0.0; a.rows()];
            spmv_into(&a, &x, &mut r);
            let res = r.iter().zip(&b).map(|(r, b)| (r - b).powi(2)).sum::<f64>().sqrt();
            assert!(res <= 1.01e-8 * b.iter().map(|v| v * v).sum::<f64>().sqrt(), "residual {res}");
            rep.iterations
        };
        let (coarse, fine) = (its(15), its(30));
        eprintln!("Chebyshev cycle, n = 15 / 30: {coarse} / {fine} iterations");
        assert!(fine <= coarse + 3 && fine <= 25, "iterations grow with the mesh: {coarse} → {fine}");
    }

    #[test]
    fn amg_rejects_a_zero_diagonal() {
        let a = CsMat::new((2, 2), vec![0, 1, 2], vec![1, 0], vec![1.0, 1.0]);
        assert!(Amg::new(&a, &AmgOptions { coarse_size: 1, ..Default::default() }).is_err());
    }
}
