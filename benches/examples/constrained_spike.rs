//! Measurement spike for issue 14 (the coupled step at linear cost), results in
//! `benches/SPIKE-constrained-tie.md`: the rigid tie of today's step solved as a regularized
//! constraint with the cell-free Stokes operator `A` factored once, against today's answer (the
//! tied operator `A + WᵀCW` augmented with six rigid unknowns per cell and factored).
//!
//! ```text
//! cargo run --release -p ifem-benches --example constrained_spike -- [scene.toml] [--max-iter N]
//!     [--skip-exact] [--subsets-only] [--lumped-all] [--spacings 2,1.5,1]
//! ```
//!
//! On the scene's first configuration (default: the shear-app default scene, 2 cells × 1744
//! particles, 5,625 nodes, direct solver) it builds the transfer `W`, the particle forces `F`
//! (elastic + aggregation, as the step does) and the tie stiffness `k_p = α h d_p`, then solves
//!
//! ```text
//! A u − Wᵀλ = f              (f = f_walls + Wᵀ F)
//! W u − K U + C⁻¹ λ = 0       (C = diag k_p per component, K_p = [I, M(r_p)])
//! Kᵀ λ = 0
//! ```
//!
//! in the Schur form `(W A⁻¹ Wᵀ + C⁻¹) λ − K U = −W A⁻¹ f`, `Kᵀλ = 0`, `u = A⁻¹(f + Wᵀλ)` by
//! FGMRES (`ifem_linalg::krylov`), one triangular solve with the fixed factor of `A` per operator
//! application. The sign follows from the tie's energy `½ Σ k_p |W_p u − K_p U|²`:
//! `∂/∂u = Wᵀ C (W u − K U)`, so with `λ = −C (W u − K U)` the fluid row is `A u − Wᵀλ = f` and the
//! body row `Kᵀλ = 0`. The outer unknowns are scaled: `U' = (V, R Ω)` (R: the cell's RMS arm)
//! and the body row is multiplied by a reference mobility `m0`, so both rows are velocities.
//!
//! Preconditioners (right, block per cell, with the exact 6×6 body Schur step of IBAMR's
//! CIBSaddlePointSolver): none; diagonal `m0 + 1/k_p`; per-cell dense regularized
//! Rotne–Prager–Yamakawa mobility (radius calibrated on `m0`) + C⁻¹; per-cell exact
//! `W_c A⁻¹ W_cᵀ + C⁻¹` (from unit solves on the nodes the cell touches). Then the same with
//! tie points: a greedy subset spaced `s` mesh elements on the reference shape, the dropped
//! particles' stiffness lumped on their nearest kept point (total stiffness per cell kept).

#![allow(clippy::needless_range_loop)] // component loops over [f64; 3], as in ifem-core

use std::cell::Cell;
use std::time::Instant;

use ifem_core::coupling::Implicit;
use ifem_core::run::Run;
use ifem_core::scene::Scene;
use ifem_core::transfer::{FluidCloud, SUPPORT_FACTOR, node_extents};
use ifem_fluid::dofmap::Dof;
use ifem_fluid::rigid_motion::arm_matrix;
use ifem_fluid::solver::LinearSolver;
use ifem_fluid::tie::{RigidTie, TiePoint};
use ifem_fluid::{FlowField, StokesFlow};
use ifem_linalg::krylov::{Fgmres, FnOperator, GmresOptions, Identity};
use ifem_linalg::{CsMat, DirectOptions, DirectSolver, FactorKind};

const DEFAULT_SCENE: &str = include_str!("../../apps/shear-app/scenes/default.toml");

/// The tie points of one solve.
#[derive(Clone)]
struct Ties {
    name: String,
    bodies: usize,
    body: Vec<usize>,
    arm: Vec<[f64; 3]>,
    k: Vec<f64>,
    /// interpolation weights on master nodes
    rows: Vec<Vec<(usize, f64)>>,
    /// rotation scale per body (µm)
    radius: Vec<f64>,
    /// the weights of the same points shifted by half an element per axis (a lagged mobility)
    shifted_rows: Vec<Vec<(usize, f64)>>,
    /// the particle forces reduced to each cell's net force and torque and applied at the tie
    /// points (k-weighted rigid distribution) instead of spread at every particle
    lumped: bool,
}

impl Ties {
    fn n(&self) -> usize {
        self.k.len()
    }
    /// The same points with the weights of the shifted positions.
    fn shifted(&self) -> Ties {
        Ties { rows: self.shifted_rows.clone(), ..self.clone() }
    }
    fn of_body(&self, b: usize) -> Vec<usize> {
        (0..self.n()).filter(|&p| self.body[p] == b).collect()
    }
    fn rigid_tie(&self) -> RigidTie {
        RigidTie {
            bodies: self.bodies,
            points: (0..self.n())
                .map(|p| TiePoint {
                    body: self.body[p],
                    arm: self.arm[p],
                    stiffness: self.k[p],
                    weights: self.rows[p].clone(),
                })
                .collect(),
        }
    }
    /// (K'U')_p = V + M(r_p) Ω'/R
    fn ku(&self, p: usize, u: &[f64]) -> [f64; 3] {
        let b = self.body[p];
        let m = arm_matrix(self.arm[p]);
        let r = self.radius[b];
        [0, 1, 2].map(|a| u[6 * b + a] + (0..3).map(|c| m[a][c] * u[6 * b + 3 + c]).sum::<f64>() / r)
    }
    /// K'ᵀλ: per body (Σ λ_p, Σ M(r_p)ᵀ λ_p / R)
    fn ktl(&self, lam: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; 6 * self.bodies];
        for p in 0..self.n() {
            let b = self.body[p];
            let m = arm_matrix(self.arm[p]);
            let r = self.radius[b];
            for a in 0..3 {
                out[6 * b + a] += lam[3 * p + a];
                for c in 0..3 {
                    out[6 * b + 3 + c] += m[a][c] * lam[3 * p + a] / r;
                }
            }
        }
        out
    }
}

/// Stokes solves with the fixed factorization of the cell-free operator.
struct Fluid<'a> {
    d: &'a DirectSolver,
    n_free: usize,
    dof: Vec<[Option<usize>; 3]>,
    solves: Cell<usize>,
    seconds: Cell<f64>,
}

impl Fluid<'_> {
    fn spread(&self, t: &Ties, lam: &[f64], b: &mut [f64]) {
        for p in 0..t.n() {
            for &(j, w) in &t.rows[p] {
                for c in 0..3 {
                    if let Some(i) = self.dof[j][c] {
                        b[i] += w * lam[3 * p + c];
                    }
                }
            }
        }
    }
    fn interp(&self, t: &Ties, x: &[f64], out: &mut [f64]) {
        for p in 0..t.n() {
            let mut v = [0.0; 3];
            for &(j, w) in &t.rows[p] {
                for c in 0..3 {
                    if let Some(i) = self.dof[j][c] {
                        v[c] += w * x[i];
                    }
                }
            }
            out[3 * p..3 * p + 3].copy_from_slice(&v);
        }
    }
    /// W A⁻¹ Wᵀ λ (one triangular solve)
    fn mobility(&self, t: &Ties, lam: &[f64]) -> Vec<f64> {
        let mut b = vec![0.0; self.n_free];
        self.spread(t, lam, &mut b);
        let t0 = Instant::now();
        self.d.solve_in_place(&mut b).expect("solve");
        self.seconds.set(self.seconds.get() + t0.elapsed().as_secs_f64());
        self.solves.set(self.solves.get() + 1);
        let mut out = vec![0.0; 3 * t.n()];
        self.interp(t, &b, &mut out);
        out
    }
    /// Columns of A⁻¹ for the free unknowns `cols` (batched solves), each restricted to `cols`:
    /// G[i][j] = (A⁻¹)_{cols[i], cols[j]}, row-major.
    fn inverse_block(&self, cols: &[usize]) -> Vec<f64> {
        let nb = 64;
        let n = self.n_free;
        let m = cols.len();
        let mut g = vec![0.0; m * m];
        let mut buf = vec![0.0; n * nb];
        for start in (0..m).step_by(nb) {
            let cnt = nb.min(m - start);
            buf[..n * cnt].fill(0.0);
            for q in 0..cnt {
                buf[q * n + cols[start + q]] = 1.0;
            }
            let t0 = Instant::now();
            self.d.solve_many_in_place(&mut buf[..n * cnt], cnt).expect("solve many");
            self.seconds.set(self.seconds.get() + t0.elapsed().as_secs_f64());
            self.solves.set(self.solves.get() + cnt);
            for q in 0..cnt {
                for (i, &ci) in cols.iter().enumerate() {
                    g[i * m + start + q] = buf[q * n + ci];
                }
            }
        }
        // symmetrize (A is symmetric: steady Stokes)
        for i in 0..m {
            for j in 0..i {
                let v = 0.5 * (g[i * m + j] + g[j * m + i]);
                g[i * m + j] = v;
                g[j * m + i] = v;
            }
        }
        g
    }
}

/// A dense symmetric matrix factored by the sparse LDLᵀ (faer's supernodal kernels on a full
/// pattern).
fn dense_factor(a: &[f64], n: usize) -> DirectSolver {
    let indptr: Vec<usize> = (0..=n).map(|i| i * n).collect();
    let indices: Vec<usize> = (0..n * n).map(|e| e % n).collect();
    let m = CsMat::new((n, n), indptr, indices, a.to_vec());
    let opts = DirectOptions { probe_residual_tol: 1e-3, symmetry_tol: 1e-10, ..Default::default() };
    DirectSolver::new(&m, FactorKind::Ldlt, opts).expect("dense LDLᵀ")
}

/// How a cell's `S̃ = M̃ + C⁻¹` is inverted.
enum CellInverse {
    Diag(Vec<f64>),
    Dense(std::rc::Rc<DirectSolver>),
}

impl CellInverse {
    fn apply(&self, r: &mut [f64]) {
        match self {
            CellInverse::Diag(d) => r.iter_mut().zip(d).for_each(|(x, d)| *x *= d),
            CellInverse::Dense(s) => s.solve_in_place(r).expect("cell solve"),
        }
    }
}

/// Block preconditioner of the (λ, U') system: per cell S̃⁻¹ and the exact 6×6 body step.
struct BlockPrec {
    cells: Vec<(Vec<usize>, CellInverse)>,
    /// per body: S̃⁻¹ K' columns (6 × 3P_c, column-major by mode)
    sk: Vec<Vec<f64>>,
    /// per body: N = (K'ᵀ S̃⁻¹ K')⁻¹, 6×6 row-major
    nb: Vec<[f64; 36]>,
    m0: f64,
}

fn invert6(a: &[f64; 36]) -> [f64; 36] {
    // Gauss–Jordan with partial pivoting
    let mut m = *a;
    let mut inv = [0.0; 36];
    for i in 0..6 {
        inv[i * 6 + i] = 1.0;
    }
    for c in 0..6 {
        let p = (c..6).max_by(|&x, &y| m[x * 6 + c].abs().total_cmp(&m[y * 6 + c].abs())).unwrap();
        for j in 0..6 {
            m.swap(c * 6 + j, p * 6 + j);
            inv.swap(c * 6 + j, p * 6 + j);
        }
        let d = m[c * 6 + c];
        for j in 0..6 {
            m[c * 6 + j] /= d;
            inv[c * 6 + j] /= d;
        }
        for r in 0..6 {
            if r != c {
                let f = m[r * 6 + c];
                for j in 0..6 {
                    m[r * 6 + j] -= f * m[c * 6 + j];
                    inv[r * 6 + j] -= f * inv[c * 6 + j];
                }
            }
        }
    }
    inv
}

impl BlockPrec {
    fn new(t: &Ties, cells: Vec<(Vec<usize>, CellInverse)>, m0: f64) -> Self {
        let mut sk = Vec::new();
        let mut nb = Vec::new();
        for (b, (idx, inv)) in cells.iter().enumerate() {
            let np = idx.len();
            let mut cols = vec![0.0; 6 * 3 * np];
            for mode in 0..6 {
                let col = &mut cols[mode * 3 * np..(mode + 1) * 3 * np];
                let mut u = vec![0.0; 6 * t.bodies];
                u[6 * b + mode] = 1.0;
                for (q, &p) in idx.iter().enumerate() {
                    col[3 * q..3 * q + 3].copy_from_slice(&t.ku(p, &u));
                }
                inv.apply(col);
            }
            // K'ᵀ S̃⁻¹ K' (6×6)
            let mut a = [0.0; 36];
            for mode in 0..6 {
                let col = &cols[mode * 3 * np..(mode + 1) * 3 * np];
                let mut lam = vec![0.0; 3 * t.n()];
                for (q, &p) in idx.iter().enumerate() {
                    lam[3 * p..3 * p + 3].copy_from_slice(&col[3 * q..3 * q + 3]);
                }
                let k = t.ktl(&lam);
                for r in 0..6 {
                    a[r * 6 + mode] = k[6 * b + r];
                }
            }
            nb.push(invert6(&a));
            sk.push(cols);
        }
        Self { cells, sk, nb, m0 }
    }

    fn apply(&self, t: &Ties, r: &[f64], z: &mut [f64]) {
        let p3 = 3 * t.n();
        z.fill(0.0);
        let mut z1 = vec![0.0; p3];
        for (idx, inv) in &self.cells {
            let mut loc: Vec<f64> =
                idx.iter().flat_map(|&p| [r[3 * p], r[3 * p + 1], r[3 * p + 2]]).collect();
            inv.apply(&mut loc);
            for (q, &p) in idx.iter().enumerate() {
                z1[3 * p..3 * p + 3].copy_from_slice(&loc[3 * q..3 * q + 3]);
            }
        }
        let kt = t.ktl(&z1);
        for (b, (idx, _)) in self.cells.iter().enumerate() {
            let g: Vec<f64> = (0..6).map(|a| -r[p3 + 6 * b + a] / self.m0 - kt[6 * b + a]).collect();
            let n = &self.nb[b];
            let u: Vec<f64> = (0..6).map(|i| (0..6).map(|j| n[i * 6 + j] * g[j]).sum()).collect();
            z[p3 + 6 * b..p3 + 6 * b + 6].copy_from_slice(&u);
            let np = idx.len();
            for mode in 0..6 {
                let col = &self.sk[b][mode * 3 * np..(mode + 1) * 3 * np];
                for (q, &p) in idx.iter().enumerate() {
                    for a in 0..3 {
                        z1[3 * p + a] += col[3 * q + a] * u[mode];
                    }
                }
            }
        }
        z[..p3].copy_from_slice(&z1);
    }
}

/// The regularized RPY mobility (µm/(pN·s)) between points at separation `d`, radius `a`,
/// viscosity `mu` (pN·s/µm²).
fn rpy(d: [f64; 3], a: f64, mu: f64) -> [[f64; 3]; 3] {
    let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let mut out = [[0.0; 3]; 3];
    if r < 1e-12 {
        let s = 1.0 / (6.0 * std::f64::consts::PI * mu * a);
        for i in 0..3 {
            out[i][i] = s;
        }
        return out;
    }
    let e = [d[0] / r, d[1] / r, d[2] / r];
    let (ci, cr) = if r >= 2.0 * a {
        let f = 1.0 / (8.0 * std::f64::consts::PI * mu * r);
        (f * (1.0 + 2.0 * a * a / (3.0 * r * r)), f * (1.0 - 2.0 * a * a / (r * r)))
    } else {
        let f = 1.0 / (6.0 * std::f64::consts::PI * mu * a);
        (f * (1.0 - 9.0 * r / (32.0 * a)), f * (3.0 * r / (32.0 * a)))
    };
    for i in 0..3 {
        for j in 0..3 {
            out[i][j] = cr * e[i] * e[j] + if i == j { ci } else { 0.0 };
        }
    }
    out
}

/// Outcome of one constrained solve.
struct Outcome {
    label: String,
    iterations: usize,
    solves: usize,
    residual: f64,
    mu: f64,
    bodies: Vec<f64>,
    lambda: Vec<f64>,
    seconds: f64,
    setup_seconds: f64,
    history: Vec<f64>,
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

#[allow(clippy::too_many_arguments)]
fn constrained_solve(
    label: &str,
    fl: &Fluid,
    t: &Ties,
    wuf: &[f64],
    m0: f64,
    prec: Option<&BlockPrec>,
    max_iter: usize,
    setup_seconds: f64,
    setup_solves: usize,
) -> (Outcome, Vec<f64>) {
    let p3 = 3 * t.n();
    let n = p3 + 6 * t.bodies;
    let op = FnOperator::new(n, |x: &[f64], y: &mut [f64]| {
        let lam = &x[..p3];
        let u = &x[p3..];
        let ml = fl.mobility(t, lam);
        for p in 0..t.n() {
            let ku = t.ku(p, u);
            for a in 0..3 {
                y[3 * p + a] = ml[3 * p + a] + lam[3 * p + a] / t.k[p] - ku[a];
            }
        }
        let kt = t.ktl(lam);
        for (yi, k) in y[p3..].iter_mut().zip(kt) {
            *yi = -m0 * k;
        }
    });
    let mut b = vec![0.0; n];
    for (bi, w) in b[..p3].iter_mut().zip(wuf) {
        *bi = -w;
    }
    let mut x = vec![0.0; n];
    let opts = GmresOptions { restart: max_iter, max_iter, rel_tol: 1e-8, abs_tol: 0.0 };
    let mut ws = Fgmres::new();
    let solves0 = fl.solves.get();
    let t0 = Instant::now();
    let rep = match prec {
        None => ws.solve(&op, &Identity, &b, &mut x, &opts),
        Some(p) => {
            let pc = |r: &[f64], z: &mut [f64]| p.apply(t, r, z);
            ws.solve(&op, &pc, &b, &mut x, &opts)
        }
    };
    let seconds = t0.elapsed().as_secs_f64();
    let outer_solves = fl.solves.get() - solves0;
    let (iterations, history) = match &rep {
        Ok(r) => (r.iterations, r.residual_history.clone()),
        Err(e) => {
            println!("  {label}: FGMRES stopped: {e}");
            (max_iter, Vec::new())
        }
    };
    // true residual
    let mut y = vec![0.0; n];
    use ifem_linalg::krylov::LinearOperator;
    op.apply(&x, &mut y);
    let res = norm(&y.iter().zip(&b).map(|(a, b)| a - b).collect::<Vec<_>>()) / norm(&b);
    let bodies: Vec<f64> = (0..t.bodies)
        .flat_map(|bd| {
            let u = &x[p3 + 6 * bd..p3 + 6 * bd + 6];
            let r = t.radius[bd];
            [u[0], u[1], u[2], u[3] / r, u[4] / r, u[5] / r]
        })
        .collect();
    (
        Outcome {
            label: label.to_string(),
            iterations,
            solves: outer_solves + setup_solves,
            residual: res,
            mu: f64::NAN,
            bodies,
            lambda: x[..p3].to_vec(),
            seconds,
            setup_seconds,
            history,
        },
        x,
    )
}

fn spread_masters(t: &Ties, lam: &[f64], n_nodes: usize) -> Vec<[f64; 3]> {
    let mut out = vec![[0.0; 3]; n_nodes];
    for p in 0..t.n() {
        for &(j, w) in &t.rows[p] {
            for c in 0..3 {
                out[j][c] += w * lam[3 * p + c];
            }
        }
    }
    out
}

fn body_diff(a: &[f64], r: &[f64]) -> (f64, f64) {
    let mut dv: f64 = 0.0;
    let mut dw: f64 = 0.0;
    for b in 0..r.len() / 6 {
        let s = &r[6 * b..6 * b + 6];
        let q = &a[6 * b..6 * b + 6];
        let d = |i: std::ops::Range<usize>| {
            let num: f64 = i.clone().map(|k| (q[k] - s[k]).powi(2)).sum::<f64>().sqrt();
            let den: f64 = i.map(|k| s[k].powi(2)).sum::<f64>().sqrt();
            num / den
        };
        dv = dv.max(d(0..3));
        dw = dw.max(d(3..6));
    }
    (dv, dw)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut scene_path = None;
    let mut max_iter = 600;
    let mut skip_exact = false;
    let mut subsets_only = false;
    let mut lumped_all = false;
    let mut spacings: Vec<f64> = vec![2.0, 1.0];
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--max-iter" => max_iter = it.next().and_then(|v| v.parse().ok()).expect("--max-iter N"),
            "--skip-exact" => skip_exact = true,
            "--subsets-only" => subsets_only = true,
            "--lumped-all" => lumped_all = true,
            "--spacings" => {
                spacings = it
                    .next()
                    .expect("--spacings S1,S2")
                    .split(',')
                    .map(|v| v.parse().expect("spacing"))
                    .collect()
            }
            s => scene_path = Some(s.to_string()),
        }
    }
    let text = match &scene_path {
        Some(p) => std::fs::read_to_string(p).expect("scene file"),
        None => DEFAULT_SCENE.to_string(),
    };
    let scene = Scene::from_toml(&text).expect("scene");
    let t_setup = Instant::now();
    let mut run = Run::new(scene, None, &ifem_fluid::SolverOptions::default()).expect("run set-up");
    println!("set-up (incl. first factorization of A) {:.2} s", t_setup.elapsed().as_secs_f64());
    let dt = run.sim.options.dt;
    let alpha = run.sim.stiffening();
    let mu = run.sim.geometry.viscosity();
    let row_sums = match run.sim.implicit() {
        Some(Implicit::RigidTie { row_sums }) => row_sums.clone(),
        other => panic!("the scene's implicit term is not the rigid tie: {other:?}"),
    };
    // everything taken from the cells and the numbering is copied out, so that the flow can be
    // solved (mutably) afterwards
    let (loads, fp, all, h, same_shape, np, n_cells, n_nodes, n_masters, dof) = {
        let cells = run.sim.cells().expect("cells");
        assert!(cells.tethers.is_empty(), "tethers: their drag is not modelled in this spike");
        let n_cells = cells.len();
        let np = cells.model.n_nodes();
        let flow: &StokesFlow = &run.sim.flow;
        let mesh = &flow.disc.mesh;
        let dofs = &flow.disc.dofs;
        let n_nodes = mesh.n_nodes();
        let cloud = FluidCloud::new(mesh, &dofs.master, &run.sim.geometry.periodic_axes(), SUPPORT_FACTOR)
            .expect("cloud");
        let transfer = cloud.transfer(&cells.all_positions()).expect("transfer");
        // the step's forces: elastic (+ buoyancy) then aggregation
        let (mut f, _) = cells.solid_forces().expect("solid forces");
        if let Some(agg) = run.sim.aggregation() {
            cells.add_aggregation(agg, &mut f).expect("aggregation");
        }
        let fp: Vec<[f64; 3]> = f.iter().map(|v| [v.x, v.y, v.z]).collect();
        let mut loads = transfer.spread(&fp).expect("spread");
        loads.resize(n_nodes, [0.0; 3]);
        let fmax = fp.iter().map(|v| norm(v)).fold(0.0, f64::max);
        println!(
            "{} nodes, {} free unknowns; {} cells × {} particles; dt {dt} s, α {alpha}, µ {mu} Pa·s; max |F_p| {fmax:.3e} pN",
            n_nodes, dofs.n_free, n_cells, np
        );

        // all-particle ties, exactly as coupling/implicit.rs::rigid_tie
        let ah = alpha * dt;
        let mut all = Ties {
            name: "all".into(),
            bodies: n_cells,
            body: Vec::new(),
            arm: Vec::new(),
            k: Vec::new(),
            rows: Vec::new(),
            radius: Vec::new(),
            shifted_rows: Vec::new(),
            lumped: false,
        };
        for (c, x) in cells.positions.iter().enumerate() {
            let centre = cells.model.center(x);
            let mut r2 = 0.0;
            for (i, p) in x.iter().enumerate() {
                let r = p - centre;
                r2 += r.norm_squared();
                let row = transfer.w.outer_view(c * np + i).expect("row");
                all.body.push(c);
                all.arm.push([r.x, r.y, r.z]);
                all.k.push(ah * row_sums[i]);
                all.rows.push(row.iter().map(|(j, &w)| (j, w)).collect());
            }
            all.radius.push((r2 / np as f64).sqrt());
        }
        // same reference shape in every cell? (then one body-frame factor serves all)
        let same_shape = (1..n_cells)
            .all(|c| (0..np).all(|i| (0..3).all(|a| (all.arm[c * np + i][a] - all.arm[i][a]).abs() < 1e-9)));
        // element sizes where the cells are (median per axis over the nodes cell 0 touches)
        let ext = node_extents(mesh);
        let mut h = [0.0; 3];
        let mut nodes: Vec<usize> = all.rows[..np].iter().flat_map(|r| r.iter().map(|e| e.0)).collect();
        nodes.sort_unstable();
        nodes.dedup();
        for a in 0..3 {
            let mut v: Vec<f64> = nodes.iter().map(|&j| ext[j][a]).collect();
            v.sort_by(f64::total_cmp);
            h[a] = v[v.len() / 2];
        }
        println!("element size at the cells h = {h:.3?} µm; cell 0 touches {} master nodes", nodes.len());
        let mut xs = cells.all_positions();
        for x in xs.iter_mut() {
            x.x += 0.5 * h[0];
            x.y += 0.5 * h[1];
            x.z += 0.5 * h[2];
        }
        let ts = cloud.transfer(&xs).expect("shifted transfer");
        all.shifted_rows = (0..xs.len())
            .map(|i| ts.w.outer_view(i).expect("row").iter().map(|(j, &w)| (j, w)).collect())
            .collect();
        let n_masters = dofs.master.iter().copied().max().unwrap() + 1;
        let dof: Vec<[Option<usize>; 3]> = (0..n_masters)
            .map(|j| {
                [0, 1, 2].map(|c| match dofs.dof(j, c) {
                    Dof::Free(i) => Some(i),
                    Dof::Fixed(_) => None,
                })
            })
            .collect();
        (loads, fp, all, h, same_shape, np, n_cells, n_nodes, n_masters, dof)
    };
    let kmin = all.k.iter().copied().fold(f64::INFINITY, f64::min);
    let kmax = all.k.iter().copied().fold(0.0, f64::max);
    let ksum: f64 = all.k[..np].iter().sum();
    println!(
        "tie stiffness k_p = α h d_p: {kmin:.3e} .. {kmax:.3e} pN·s/µm, Σ per cell {ksum:.3e}; RMS arm {:.3} µm",
        all.radius[0]
    );
    println!("cells share the reference shape and orientation: {same_shape}");

    // the wall-driven flow with the particle forces, plain operator: u_f = A⁻¹ f
    let fmaster = |field: &FlowField| field.velocity[..n_masters].to_vec();
    let t0 = Instant::now();
    let uf_field = run.sim.flow.solve(Some(&loads)).expect("plain solve");
    println!("plain solve via StokesFlow::solve: {:.3} s", t0.elapsed().as_secs_f64());
    let (mu_plain, _) = run.sim.geometry.viscosity_observable(&run.sim.flow.disc, &uf_field).unwrap();
    println!("µ_eff without the tie (cells invisible): {mu_plain:.6e} Pa·s");
    let uf_master = fmaster(&uf_field);
    let wuf_of = |t: &Ties| -> Vec<f64> {
        let mut out = vec![0.0; 3 * t.n()];
        for p in 0..t.n() {
            for &(j, w) in &t.rows[p] {
                for c in 0..3 {
                    out[3 * p + c] += w * uf_master[j][c];
                }
            }
        }
        out
    };

    let walls_master = fmaster(&run.sim.flow.solve(None).expect("walls-only solve"));
    // the particle forces as the tie-point loads G_q = k_q K_q (Σ k K ᵀK)⁻¹ Σ_p K_pᵀ F_p per cell
    let lumped_g = |t: &Ties| -> Vec<f64> {
        let mut g = vec![0.0; 3 * t.n()];
        for b in 0..t.bodies {
            let mut f6 = [0.0; 6];
            for i in 0..np {
                let p = b * np + i;
                let m = arm_matrix(all.arm[p]);
                for a in 0..3 {
                    f6[a] += fp[p][a];
                    for c in 0..3 {
                        f6[3 + c] += m[a][c] * fp[p][a];
                    }
                }
            }
            let mut a6 = [0.0; 36];
            let idx = t.of_body(b);
            for &q in &idx {
                let m = arm_matrix(t.arm[q]);
                let kq = |r: usize, mode: usize| {
                    if mode < 3 { if r == mode { 1.0 } else { 0.0 } } else { m[r][mode - 3] }
                };
                for i in 0..6 {
                    for j in 0..6 {
                        a6[i * 6 + j] += t.k[q] * (0..3).map(|r| kq(r, i) * kq(r, j)).sum::<f64>();
                    }
                }
            }
            let inv = invert6(&a6);
            let y: Vec<f64> = (0..6).map(|i| (0..6).map(|j| inv[i * 6 + j] * f6[j]).sum()).collect();
            for &q in &idx {
                let m = arm_matrix(t.arm[q]);
                for r in 0..3 {
                    g[3 * q + r] = t.k[q] * (y[r] + (0..3).map(|c| m[r][c] * y[3 + c]).sum::<f64>());
                }
            }
        }
        g
    };
    let set_loads = |t: &Ties| -> Vec<[f64; 3]> {
        if t.lumped { spread_masters(t, &lumped_g(t), n_nodes) } else { loads.clone() }
    };
    let flow: &StokesFlow = &run.sim.flow;
    let LinearSolver::Direct(d) = flow.linear_solver() else { panic!("needs the direct solver") };
    let n_free = flow.disc.dofs.n_free;
    let fl = Fluid { d, n_free, dof, solves: Cell::new(0), seconds: Cell::new(0.0) };

    // --- 4. time per Stokes solve with the fixed factor
    {
        let mut b: Vec<f64> = (0..n_free).map(|i| ((i * 7919) % 1000) as f64 / 1000.0 - 0.5).collect();
        let b0 = b.clone();
        let reps = 10;
        let t0 = Instant::now();
        for _ in 0..reps {
            b.copy_from_slice(&b0);
            d.solve_in_place(&mut b).unwrap();
        }
        let single = t0.elapsed().as_secs_f64() / reps as f64;
        let mut r = vec![0.0; n_free];
        ifem_linalg::spmv(flow.operator(), &b, &mut r).unwrap();
        let rel = norm(&r.iter().zip(&b0).map(|(a, b)| a - b).collect::<Vec<_>>()) / norm(&b0);
        let t1 = Instant::now();
        let mut x = b0.clone();
        d.solve_refined(flow.operator(), &mut x, 2).unwrap();
        let refined = t1.elapsed().as_secs_f64();
        let nb = 64;
        let mut many: Vec<f64> = (0..nb).flat_map(|_| b0.iter().copied()).collect();
        let t2 = Instant::now();
        d.solve_many_in_place(&mut many, nb).unwrap();
        let per_many = t2.elapsed().as_secs_f64() / nb as f64;
        println!(
            "Stokes solve with the fixed factor: {:.1} ms (triangular, rel. residual {rel:.1e}); {:.1} ms with 2 refinement steps; {:.2} ms per rhs in a batch of {nb}",
            1e3 * single,
            1e3 * refined,
            1e3 * per_many
        );
    }

    // reference self-mobility: unit x-force at particle 0 of cell 0
    let m0 = {
        let mut lam = vec![0.0; 3 * all.n()];
        lam[0] = 1.0;
        let ml = fl.mobility(&all, &lam);
        let far = ml[3 * np]; // particle 0 of cell 1
        let near = ml[3]; // particle 1 of cell 0
        println!(
            "probe: self-mobility m0 = {:.4e} µm/(pN·s) (RPY radius {:.3} µm); response at particle 1: {:.3e}, at cell 1's particle 0: {:.3e}",
            ml[0],
            1.0 / (6.0 * std::f64::consts::PI * mu * ml[0]),
            near,
            far
        );
        ml[0]
    };
    let a_rpy = 1.0 / (6.0 * std::f64::consts::PI * mu * m0);
    println!(
        "regularizer C⁻¹ = 1/k_p: {:.3e} .. {:.3e} µm/(pN·s) (m0 k_p = {:.2e} .. {:.2e})",
        1.0 / kmax,
        1.0 / kmin,
        m0 * kmin,
        m0 * kmax
    );

    // --- tie subsets: greedy spacing filter on the reference shape (cell 0's arms)
    let subset = |spacing: f64| -> Ties {
        let scale = [0, 1, 2].map(|a| 1.0 / (spacing * h[a]));
        let dist2 = |i: usize, j: usize| -> f64 {
            (0..3).map(|a| ((all.arm[i][a] - all.arm[j][a]) * scale[a]).powi(2)).sum()
        };
        let mut kept: Vec<usize> = Vec::new();
        for i in 0..np {
            if kept.iter().all(|&j| dist2(i, j) >= 1.0) {
                kept.push(i);
            }
        }
        // lump every particle's stiffness on its nearest kept point
        let mut kk = vec![0.0; kept.len()];
        for i in 0..np {
            let q = (0..kept.len()).min_by(|&x, &y| dist2(i, kept[x]).total_cmp(&dist2(i, kept[y]))).unwrap();
            kk[q] += all.k[i];
        }
        let mut t = Ties {
            name: format!("subset {spacing} h ({} pts/cell, forces lumped)", kept.len()),
            lumped: true,
            bodies: n_cells,
            body: Vec::new(),
            arm: Vec::new(),
            k: Vec::new(),
            rows: Vec::new(),
            radius: all.radius.clone(),
            shifted_rows: Vec::new(),
        };
        for c in 0..n_cells {
            for (q, &i) in kept.iter().enumerate() {
                let p = c * np + i;
                t.body.push(c);
                t.arm.push(all.arm[p]);
                t.k.push(kk[q]);
                t.rows.push(all.rows[p].clone());
                t.shifted_rows.push(all.shifted_rows[p].clone());
            }
        }
        t
    };
    let mut sets = vec![all.clone()];
    if lumped_all {
        sets.push(Ties { name: "all (forces lumped)".into(), lumped: true, ..all.clone() });
    }
    sets.extend(spacings.iter().map(|&sp| subset(sp)));

    let mut results: Vec<(String, Vec<Outcome>)> = Vec::new();
    for t in &sets {
        println!("\n=== tie set: {} ({} points, {} outer unknowns)", t.name, t.n(), 3 * t.n() + 6 * t.bodies);
        let wuf = if t.lumped {
            // W (u_walls + A⁻¹ Wᵀ G)
            let g = lumped_g(t);
            let mg = fl.mobility(t, &g);
            let mut out = vec![0.0; 3 * t.n()];
            for p in 0..t.n() {
                for &(j, w) in &t.rows[p] {
                    for c in 0..3 {
                        out[3 * p + c] += w * walls_master[j][c];
                    }
                }
            }
            out.iter().zip(mg).map(|(a, b)| a + b).collect()
        } else {
            wuf_of(t)
        };
        let mut outs = Vec::new();
        let heavy = !(subsets_only && t.name.starts_with("all"));
        // (a) none
        if heavy {
            let (o, _) = constrained_solve("none", &fl, t, &wuf, m0, None, max_iter, 0.0, 0);
            println!("  none: {} its, res {:.1e}, {:.2} s", o.iterations, o.residual, o.seconds);
            outs.push(o);
        }
        // (b) diagonal
        if heavy {
            let ts = Instant::now();
            let cells_inv = (0..t.bodies)
                .map(|b| {
                    let idx = t.of_body(b);
                    let dg: Vec<f64> = idx.iter().flat_map(|&p| [1.0 / (m0 + 1.0 / t.k[p]); 3]).collect();
                    (idx, CellInverse::Diag(dg))
                })
                .collect();
            let pc = BlockPrec::new(t, cells_inv, m0);
            let setup = ts.elapsed().as_secs_f64();
            let (o, _) = constrained_solve("diagonal", &fl, t, &wuf, m0, Some(&pc), max_iter, setup, 1);
            println!("  diagonal: {} its, res {:.1e}, {:.2} s", o.iterations, o.residual, o.seconds);
            outs.push(o);
        }
        // (c) per-cell dense RPY + C⁻¹
        if heavy {
            let ts = Instant::now();
            let mut factors: Vec<(Vec<usize>, CellInverse)> = Vec::new();
            for b in 0..t.bodies {
                let idx = t.of_body(b);
                let n3 = 3 * idx.len();
                let build = |idx: &[usize]| {
                    let mut s = vec![0.0; n3 * n3];
                    for (qi, &pi) in idx.iter().enumerate() {
                        for (qj, &pj) in idx.iter().enumerate().skip(qi) {
                            let dd = [0, 1, 2].map(|a| t.arm[pi][a] - t.arm[pj][a]);
                            let m = rpy(dd, a_rpy, mu);
                            for a in 0..3 {
                                for c in 0..3 {
                                    s[(3 * qi + a) * n3 + 3 * qj + c] = m[a][c];
                                    s[(3 * qj + c) * n3 + 3 * qi + a] = m[a][c];
                                }
                            }
                        }
                        for a in 0..3 {
                            s[(3 * qi + a) * n3 + 3 * qi + a] += 1.0 / t.k[pi];
                        }
                    }
                    s
                };
                if let (true, Some((_, CellInverse::Dense(f0)))) = (same_shape, factors.first()) {
                    // body frame: the factor of cell 0 serves every cell of the same shape and
                    // orientation (RPY and C⁻¹ depend on the arms only)
                    let f0 = f0.clone();
                    factors.push((idx, CellInverse::Dense(f0)));
                } else {
                    let s = build(&idx);
                    let tf = Instant::now();
                    let f = dense_factor(&s, n3);
                    println!("  RPY: cell {b} dense {n3}×{n3} LDLᵀ {:.2} s", tf.elapsed().as_secs_f64());
                    factors.push((idx, CellInverse::Dense(std::rc::Rc::new(f))));
                }
                if b == 0 {
                    println!("  RPY: cell 0 built and factored in {:.2} s", ts.elapsed().as_secs_f64());
                }
            }
            let setup_one = ts.elapsed().as_secs_f64();
            let pc = BlockPrec::new(t, factors, m0);
            let (o, _) = constrained_solve("RPY", &fl, t, &wuf, m0, Some(&pc), max_iter, setup_one, 1);
            println!("  RPY: {} its, res {:.1e}, {:.2} s", o.iterations, o.residual, o.seconds);
            outs.push(o);
        }
        // (d) per-cell exact W_c A⁻¹ W_cᵀ + C⁻¹
        for (label, tm) in [("exact per-cell", t.clone()), ("exact, lagged (½-element shift)", t.shifted())]
        {
            if skip_exact
                || (subsets_only && t.name.starts_with("all"))
                || (label != "exact per-cell" && t.name.starts_with("all"))
            {
                continue;
            }
            let ts = Instant::now();
            let solves0 = fl.solves.get();
            let mut factors = Vec::new();
            for b in 0..tm.bodies {
                let idx = tm.of_body(b);
                let n3 = 3 * idx.len();
                let mut cols: Vec<usize> = idx
                    .iter()
                    .flat_map(|&p| tm.rows[p].iter().flat_map(|&(j, _)| fl.dof[j].iter().flatten().copied()))
                    .collect();
                cols.sort_unstable();
                cols.dedup();
                let tb = Instant::now();
                let mut s = vec![0.0; n3 * n3];
                if n3 <= cols.len() {
                    // particle level: one solve per particle component (batched)
                    let nb = 64;
                    let mut buf = vec![0.0; fl.n_free * nb];
                    for start in (0..n3).step_by(nb) {
                        let cnt = nb.min(n3 - start);
                        buf[..fl.n_free * cnt].fill(0.0);
                        for q in 0..cnt {
                            let (qi, a) = ((start + q) / 3, (start + q) % 3);
                            let mut lam = vec![0.0; 3 * tm.n()];
                            lam[3 * idx[qi] + a] = 1.0;
                            fl.spread(&tm, &lam, &mut buf[q * fl.n_free..(q + 1) * fl.n_free]);
                        }
                        fl.d.solve_many_in_place(&mut buf[..fl.n_free * cnt], cnt).unwrap();
                        fl.solves.set(fl.solves.get() + cnt);
                        let mut out = vec![0.0; 3 * tm.n()];
                        for q in 0..cnt {
                            fl.interp(&tm, &buf[q * fl.n_free..(q + 1) * fl.n_free], &mut out);
                            for (qj, &pj) in idx.iter().enumerate() {
                                for c in 0..3 {
                                    s[(3 * qj + c) * n3 + start + q] = out[3 * pj + c];
                                }
                            }
                        }
                    }
                    for i in 0..n3 {
                        for j in 0..i {
                            let v = 0.5 * (s[i * n3 + j] + s[j * n3 + i]);
                            s[i * n3 + j] = v;
                            s[j * n3 + i] = v;
                        }
                    }
                } else {
                    // node level: G = (A⁻¹) on the free velocity unknowns the cell touches
                    let g = fl.inverse_block(&cols);
                    let m = cols.len();
                    let pos: std::collections::HashMap<usize, usize> =
                        cols.iter().enumerate().map(|(i, &c)| (c, i)).collect();
                    // sparse W_c rows on local unknowns: (local col, weight) per (particle, comp)
                    let wrow: Vec<Vec<(usize, f64)>> = idx
                        .iter()
                        .flat_map(|&p| {
                            let rows = &tm.rows[p];
                            let dof = &fl.dof;
                            let pos = &pos;
                            (0..3).map(move |c| {
                                rows.iter().filter_map(|&(j, w)| dof[j][c].map(|i| (pos[&i], w))).collect()
                            })
                        })
                        .collect();
                    // T = G W_cᵀ (m × n3), then S = W_c T
                    let mut tm = vec![0.0; m * n3];
                    for (col, wr) in wrow.iter().enumerate() {
                        for &(l, w) in wr {
                            for i in 0..m {
                                tm[i * n3 + col] += w * g[i * m + l];
                            }
                        }
                    }
                    for (row, wr) in wrow.iter().enumerate() {
                        for &(l, w) in wr {
                            let src = &tm[l * n3..(l + 1) * n3];
                            let dst = &mut s[row * n3..(row + 1) * n3];
                            for (d, v) in dst.iter_mut().zip(src) {
                                *d += w * v;
                            }
                        }
                    }
                    for i in 0..n3 {
                        for j in 0..i {
                            let v = 0.5 * (s[i * n3 + j] + s[j * n3 + i]);
                            s[i * n3 + j] = v;
                            s[j * n3 + i] = v;
                        }
                    }
                }
                let built = tb.elapsed().as_secs_f64();
                for (q, &p) in idx.iter().enumerate() {
                    for a in 0..3 {
                        s[(3 * q + a) * n3 + 3 * q + a] += 1.0 / t.k[p];
                    }
                }
                let tf = Instant::now();
                let f = dense_factor(&s, n3);
                println!(
                    "  {label}: cell {b}: {} unit solves ({} unknowns touched, {} particle components), mobility built in {built:.2} s, {n3}×{n3} LDLᵀ {:.2} s",
                    n3.min(cols.len()),
                    cols.len(),
                    n3,
                    tf.elapsed().as_secs_f64()
                );
                factors.push((idx, CellInverse::Dense(std::rc::Rc::new(f))));
            }
            let pc = BlockPrec::new(t, factors, m0);
            let setup = ts.elapsed().as_secs_f64();
            let setup_solves = fl.solves.get() - solves0;
            let (o, _) = constrained_solve(label, &fl, t, &wuf, m0, Some(&pc), max_iter, setup, setup_solves);
            println!(
                "  {label}: {} its, res {:.1e}, {:.2} s (+ set-up {setup:.2} s)",
                o.iterations, o.residual, o.seconds
            );
            outs.push(o);
        }
        results.push((t.name.clone(), outs));
    }

    let (total_solves, total_solve_seconds) = (fl.solves.get(), fl.seconds.get());
    drop(fl);
    // --- observables of each constrained answer: u = A⁻¹(f + Wᵀλ) through StokesFlow::solve
    for ((_, outs), t) in results.iter_mut().zip(&sets) {
        for o in outs.iter_mut() {
            let mut l = spread_masters(t, &o.lambda, n_nodes);
            for (a, b) in l.iter_mut().zip(&set_loads(t)) {
                for c in 0..3 {
                    a[c] += b[c];
                }
            }
            let field = run.sim.flow.solve(Some(&l)).expect("final solve");
            o.mu = run.sim.geometry.viscosity_observable(&run.sim.flow.disc, &field).unwrap().0;
        }
    }

    // --- 1. references: today's tied factorization, per tie set (changes run.sim.flow: last)
    let mut refs = Vec::new();
    for t in &sets {
        let t0 = Instant::now();
        run.sim.flow.set_added_terms_tied(&[], &t.rigid_tie()).expect("tied factorization");
        let tf = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let field = run.sim.flow.solve(Some(&set_loads(t))).expect("tied solve");
        let ts = t1.elapsed().as_secs_f64();
        let mu_ref = run.sim.geometry.viscosity_observable(&run.sim.flow.disc, &field).unwrap().0;
        let bodies = run.sim.flow.tied_body_velocities().unwrap().to_vec();
        // λ = −C (W u − K U) of the reference, and its body balance Kᵀλ
        let um = fmaster(&field);
        let mut lam = vec![0.0; 3 * t.n()];
        for p in 0..t.n() {
            let mut wu = [0.0; 3];
            for &(j, w) in &t.rows[p] {
                for c in 0..3 {
                    wu[c] += w * um[j][c];
                }
            }
            let b = t.body[p];
            let u: Vec<f64> = (0..6)
                .map(|i| if i < 3 { bodies[6 * b + i] } else { bodies[6 * b + i] * t.radius[b] })
                .collect();
            let mut uu = vec![0.0; 6 * t.bodies];
            uu[6 * b..6 * b + 6].copy_from_slice(&u);
            let ku = t.ku(p, &uu);
            for c in 0..3 {
                lam[3 * p + c] = -t.k[p] * (wu[c] - ku[c]);
            }
        }
        let ktl = t.ktl(&lam);
        let fsum: f64 = (0..t.n()).map(|p| norm(&lam[3 * p..3 * p + 3])).sum();
        println!(
            "\nreference [{}]: tied LDLᵀ (symbolic + numeric) {tf:.2} s, solve {ts:.2} s, rel. residual {:?}; µ_eff {mu_ref:.8e}; |Kᵀλ|/Σ|λ_p| = {:.1e}",
            t.name,
            field.stats.relative_residual,
            norm(&ktl) / fsum
        );
        for b in 0..t.bodies {
            let f = |v: &[f64]| v.iter().map(|x| format!("{x:.6e}")).collect::<Vec<_>>().join(", ");
            println!(
                "  body {b}: V = [{}] µm/s, Ω = [{}] 1/s",
                f(&bodies[6 * b..6 * b + 3]),
                f(&bodies[6 * b + 3..6 * b + 6])
            );
        }
        refs.push((mu_ref, bodies, lam, tf + ts));
    }

    let all_ref = refs[0].clone();
    println!(
        "\n| tie set | preconditioner | outer its | Stokes solves | rel. residual | |Δµ|/µ vs same-set ref | |Δµ|/µ vs all-particle ref | max rel ΔV | max rel ΔΩ | ‖Δλ‖/‖λ‖ | solve s | set-up s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (((name, outs), r), t) in results.iter().zip(&refs).zip(&sets) {
        let _ = t;
        println!(
            "| {name} | today: tied LDLᵀ | – | 1 factorization + 1 | – | 0 | {:.1e} | {:.1e} | {:.1e} | – | {:.2} | – |",
            (r.0 - all_ref.0).abs() / all_ref.0,
            body_diff(&r.1, &all_ref.1).0,
            body_diff(&r.1, &all_ref.1).1,
            r.3
        );
        for o in outs {
            let (dv, dw) = body_diff(&o.bodies, &r.1);
            let (dva, dwa) = body_diff(&o.bodies, &all_ref.1);
            let dl = norm(&o.lambda.iter().zip(&r.2).map(|(a, b)| a - b).collect::<Vec<_>>()) / norm(&r.2);
            println!(
                "| {name} | {} | {} | {} | {:.1e} | {:.1e} | {:.1e} | {:.1e} ({:.1e} vs all) | {:.1e} ({:.1e} vs all) | {:.1e} | {:.2} | {:.2} |",
                o.label,
                o.iterations,
                o.solves,
                o.residual,
                (o.mu - r.0).abs() / r.0,
                (o.mu - all_ref.0).abs() / all_ref.0,
                dv,
                dva,
                dw,
                dwa,
                dl,
                o.seconds,
                o.setup_seconds
            );
        }
    }
    println!("\nresidual histories (relative residual every 5 iterations):");
    for (name, outs) in &results {
        for o in outs {
            let h: Vec<String> = o.history.iter().step_by(5).map(|v| format!("{v:.0e}")).collect();
            println!("  {name} / {}: {}", o.label, h.join(" "));
        }
    }
    println!(
        "\ntotal triangular solves {} taking {:.2} s; µ_eff all-particle reference {:.8e} Pa·s",
        total_solves, total_solve_seconds, all_ref.0
    );
}
