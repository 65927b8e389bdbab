//! Global area and volume penalties on the cell's outer surface (Fedosov, Caswell & Karniadakis
//! 2010, Biophys. J. 98, eq. 5; Discher et al. 1998):
//!
//! E = k_a (A − A0)² / (2 A0) + k_v (V − V0)² / (2 V0) [+ λ_a (A − A0) + λ_v (V − V0)],
//!
//! A and V the area and enclosed volume of the outer surface p_v = Σ_J N_J(X_v) x_J (the RK
//! interpolant at its vertices). They stand for the two constraints a shell alone lacks: the
//! cytoplasm it encloses is incompressible, and the lipid bilayer resists dilation ~10⁵ times
//! more than shear. k_a in pN/µm (= µN/m), k_v in Pa (= pN/µm²).
//!
//! The bracket is the augmented Lagrangian (Nocedal & Wright 2006, §17.3): with multipliers
//! updated to the converged tension and pressure, λ ← λ + k (X − X0)/X0, the constraints are met to
//! any tolerance with moderate moduli. Stiff penalties alone make Newton crawl: a step that bends
//! the thin shell changes its area at second order, at a cost k_a (measured: 5–6 iterations per
//! increment at k_a = 50 pN/µm, 14–51 at 5000).
//!
//! With u = Nᵀ∇_p A, w = Nᵀ∇_p V (node space), the Hessian is
//! (k_a/A0) u uᵀ + (k_v/V0) w wᵀ + Nᵀ [σ ∇²A + Π ∇²V] N, σ = λ_a + k_a (A − A0)/A0 the tension and
//! Π = λ_v + k_v (V − V0)/V0 the pressure: two dense rank-one terms (kept as vectors) and a sparse one.

use super::Membrane;
use crate::error::{Result, invalid};
use crate::shape::ShapeTable;
use crate::solid::BlockSparse;
use nalgebra::{Matrix3, Point3, Vector3};
use rayon::prelude::*;

/// The penalties of one cell, with the surface interpolation built once.
#[derive(Debug, Clone)]
pub struct AreaVolume {
    table: ShapeTable,
    triangles: Vec<[usize; 3]>,
    /// Each node's surface vertices: (vertex, N_J(X_v)).
    node_rows: Vec<Vec<(usize, f64)>>,
    /// Each vertex's neighbours through a triangle (itself included), ascending.
    vertex_pairs: Vec<Vec<usize>>,
    n_nodes: usize,
    /// Reference area A0 (µm²).
    pub area0: f64,
    /// Reference volume V0 (µm³).
    pub volume0: f64,
    /// Area modulus k_a (pN/µm).
    pub k_area: f64,
    /// Volume modulus k_v (Pa).
    pub k_volume: f64,
    /// Multiplier λ_a of the area constraint, a tension (pN/µm).
    pub lambda_area: f64,
    /// Multiplier λ_v of the volume constraint, a pressure difference (Pa).
    pub lambda_volume: f64,
}

/// A, V, the penalty energy and its derivatives at one configuration.
#[derive(Debug, Clone)]
pub struct AreaVolumeState {
    /// Outer-surface area (µm²).
    pub area: f64,
    /// Enclosed volume (µm³).
    pub volume: f64,
    /// Penalty energy (pN·µm).
    pub energy: f64,
    /// ∂E/∂x_J (pN).
    pub force: Vec<Vector3<f64>>,
}

/// Area and volume of a closed triangulation (µm², µm³).
pub fn area_and_volume(p: &[Vector3<f64>], triangles: &[[usize; 3]]) -> (f64, f64) {
    triangles.iter().fold((0.0, 0.0), |(a, v), &[i, j, k]| {
        let n = p[i].cross(&p[j]) + p[j].cross(&p[k]) + p[k].cross(&p[i]);
        (a + 0.5 * n.norm(), v + p[i].dot(&p[j].cross(&p[k])) / 6.0)
    })
}

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// A rank-one term c u uᵀ of a Hessian: (c, u).
pub type RankOne = (f64, Vec<Vector3<f64>>);

/// ∇A and ∇V of one triangle per corner, and its Hessian blocks σ∇²A + Π∇²V.
type TriangleTerms = ([Vector3<f64>; 3], [Vector3<f64>; 3], [[Matrix3<f64>; 3]; 3]);

/// The [`TriangleTerms`] of the triangle with corners `q`.
fn triangle_terms(q: [Vector3<f64>; 3], sigma: f64, pi: f64) -> TriangleTerms {
    let [a, b, c] = q;
    let n = a.cross(&b) + b.cross(&c) + c.cross(&a);
    let len = n.norm();
    let nh = n / len;
    // ∂n/∂p_i = skew(·): a ↦ c − b, b ↦ a − c, c ↦ b − a
    let jac = [skew(&(c - b)), skew(&(a - c)), skew(&(b - a))];
    let ga = jac.map(|j| j.transpose() * nh * 0.5);
    let gv = [b.cross(&c) / 6.0, c.cross(&a) / 6.0, a.cross(&b) / 6.0];
    let proj = (Matrix3::identity() - nh * nh.transpose()) / len;
    let corner = [a, b, c];
    let mut h = [[Matrix3::zeros(); 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let mut blk = jac[i].transpose() * proj * jac[j] * (0.5 * sigma);
            if i != j {
                // w · (δp_i × δp_j) for the cyclic pair (i, j) is δp_iᵀ (−skew w) δp_j
                let s = if (i + 1) % 3 == j { -1.0 } else { 1.0 };
                blk += skew(&nh) * (0.5 * sigma * s);
                // a·(b × c): block (i, j) is s · (−skew(p_k)) / 6 with k the third corner
                let k = 3 - i - j;
                blk += skew(&corner[k]) * (s * pi / 6.0);
            }
            h[i][j] = blk;
        }
    }
    (ga, gv, h)
}

impl AreaVolume {
    /// Penalties on `membrane`'s outer surface with moduli k_a (pN/µm) and k_v (Pa), measured
    /// from its reference (interpolated) surface.
    pub fn new(membrane: &Membrane, k_area: f64, k_volume: f64) -> Result<Self> {
        for (field, v) in [("k_area", k_area), ("k_volume", k_volume)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(invalid(field, format!("must be finite and ≥ 0, got {v}")));
            }
        }
        let table = membrane.surface_shapes()?;
        let triangles = membrane.surface.triangles.clone();
        let n_nodes = membrane.len();
        let mut node_rows = vec![Vec::new(); n_nodes];
        for v in 0..table.len() {
            let (idx, val, _) = table.row(v);
            for (&j, &nv) in idx.iter().zip(val) {
                node_rows[j].push((v, nv));
            }
        }
        let mut vertex_pairs = vec![Vec::new(); table.len()];
        for t in &triangles {
            for &v in t {
                vertex_pairs[v].extend_from_slice(t);
            }
        }
        for p in &mut vertex_pairs {
            p.sort_unstable();
            p.dedup();
        }
        let mut s = AreaVolume {
            table,
            triangles,
            node_rows,
            vertex_pairs,
            n_nodes,
            area0: 0.0,
            volume0: 0.0,
            k_area,
            k_volume,
            lambda_area: 0.0,
            lambda_volume: 0.0,
        };
        let (a0, v0) = s.measure(&membrane.nodes)?;
        s.area0 = a0;
        s.volume0 = v0;
        Ok(s)
    }

    fn surface(&self, x: &[Point3<f64>]) -> Result<Vec<Vector3<f64>>> {
        if x.len() != self.n_nodes {
            return Err(invalid("x", format!("{} positions for {} nodes", x.len(), self.n_nodes)));
        }
        self.table.interpolate(&x.iter().map(|p| p.coords).collect::<Vec<_>>())
    }

    /// Number of particles of the cell these constraints are built on.
    pub fn n_nodes(&self) -> usize {
        self.n_nodes
    }

    /// Area and volume of the outer surface at node positions `x`.
    pub fn measure(&self, x: &[Point3<f64>]) -> Result<(f64, f64)> {
        Ok(area_and_volume(&self.surface(x)?, &self.triangles))
    }

    fn tension_pressure(&self, area: f64, volume: f64) -> (f64, f64) {
        (
            self.lambda_area + self.k_area * (area - self.area0) / self.area0,
            self.lambda_volume + self.k_volume * (volume - self.volume0) / self.volume0,
        )
    }

    /// Relative area and volume errors (A/A0 − 1, V/V0 − 1) at `x`.
    pub fn errors(&self, x: &[Point3<f64>]) -> Result<(f64, f64)> {
        let (a, v) = self.measure(x)?;
        Ok((a / self.area0 - 1.0, v / self.volume0 - 1.0))
    }

    /// The augmented-Lagrangian update at a converged `x`: λ ← the tension and pressure there.
    pub fn update_multipliers(&mut self, x: &[Point3<f64>]) -> Result<()> {
        let (a, v) = self.measure(x)?;
        (self.lambda_area, self.lambda_volume) = self.tension_pressure(a, v);
        Ok(())
    }

    /// Maps surface vectors g_v to node space, Σ_v N_J(X_v) g_v.
    fn to_nodes(&self, g: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
        self.node_rows.iter().map(|r| r.iter().map(|&(v, n)| g[v] * n).sum()).collect()
    }

    /// A, V, E and ∂E/∂x at `x`.
    pub fn state(&self, x: &[Point3<f64>]) -> Result<AreaVolumeState> {
        let p = self.surface(x)?;
        let (area, volume) = area_and_volume(&p, &self.triangles);
        let (sigma, pi) = self.tension_pressure(area, volume);
        let mut g = vec![Vector3::zeros(); p.len()];
        for t in &self.triangles {
            let (ga, gv, _) = triangle_terms(t.map(|v| p[v]), 0.0, 0.0);
            for c in 0..3 {
                g[t[c]] += ga[c] * sigma + gv[c] * pi;
            }
        }
        let (da, dv) = (area - self.area0, volume - self.volume0);
        let energy = 0.5 * self.k_area * da * da / self.area0
            + 0.5 * self.k_volume * dv * dv / self.volume0
            + self.lambda_area * da
            + self.lambda_volume * dv;
        Ok(AreaVolumeState { area, volume, energy, force: self.to_nodes(&g) })
    }

    /// The Hessian at `x`: its sparse part Nᵀ[σ∇²A + Π∇²V]N and the rank-one terms
    /// (coefficient, vector) = (k_a/A0, Nᵀ∇A) and (k_v/V0, Nᵀ∇V).
    pub fn hessian(&self, x: &[Point3<f64>]) -> Result<(BlockSparse, [RankOne; 2])> {
        let p = self.surface(x)?;
        let (area, volume) = area_and_volume(&p, &self.triangles);
        let (sigma, pi) = self.tension_pressure(area, volume);
        let nv = p.len();
        let mut ga = vec![Vector3::zeros(); nv];
        let mut gv = vec![Vector3::zeros(); nv];
        // surface-space blocks H_vw, stored per vertex row in `vertex_pairs` order
        let mut hs: Vec<Vec<Matrix3<f64>>> =
            self.vertex_pairs.iter().map(|r| vec![Matrix3::zeros(); r.len()]).collect();
        for t in &self.triangles {
            let (a, v, h) = triangle_terms(t.map(|i| p[i]), sigma, pi);
            for i in 0..3 {
                ga[t[i]] += a[i];
                gv[t[i]] += v[i];
                for j in 0..3 {
                    let pos = self.vertex_pairs[t[i]].binary_search(&t[j]).expect("pair of a triangle");
                    hs[t[i]][pos] += h[i][j];
                }
            }
        }
        // node row J: Σ_v N_vJ Σ_w H_vw Σ_K N_wK, gathered by column in an ordered map
        let rows: Vec<(Vec<usize>, Vec<Matrix3<f64>>)> = (0..self.n_nodes)
            .into_par_iter()
            .map(|j| {
                let mut acc: std::collections::BTreeMap<usize, Matrix3<f64>> = Default::default();
                for &(v, nvj) in &self.node_rows[j] {
                    for (w, hvw) in self.vertex_pairs[v].iter().zip(&hs[v]) {
                        let (idx, val, _) = self.table.row(*w);
                        let b = hvw * nvj;
                        for (&k, &nwk) in idx.iter().zip(val) {
                            *acc.entry(k).or_insert_with(Matrix3::zeros) += b * nwk;
                        }
                    }
                }
                acc.into_iter().unzip()
            })
            .collect();
        let mut k = BlockSparse { row_ptr: vec![0], ..Default::default() };
        for (c, b) in rows {
            k.cols.extend(c);
            k.blocks.extend(b);
            k.row_ptr.push(k.cols.len());
        }
        let low = [
            (self.k_area / self.area0, self.to_nodes(&ga)),
            (self.k_volume / self.volume0, self.to_nodes(&gv)),
        ];
        Ok((k, low))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cell::MembraneParams;

    fn perturbed(m: &Membrane, amp: f64) -> Vec<Point3<f64>> {
        m.nodes
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let s = i as f64;
                p + Vector3::new((0.7 * s).sin(), (1.3 * s).cos(), (0.37 * s).sin()) * amp
                    + Vector3::new(0.1 * p.x, -0.05 * p.y, 0.2 * p.z)
            })
            .collect()
    }

    #[test]
    fn force_and_hessian_are_the_derivatives_of_the_energy() {
        let m = Membrane::new(MembraneParams { target_nodes: 300, ..Default::default() }).unwrap();
        let mut av = AreaVolume::new(&m, 40.0, 300.0).unwrap();
        (av.lambda_area, av.lambda_volume) = (3.0, -7.0);
        let x = perturbed(&m, 0.05);
        let s = av.state(&x).unwrap();
        let (ks, low) = av.hessian(&x).unwrap();
        let dir: Vec<Vector3<f64>> =
            (0..x.len()).map(|i| Vector3::new((2.1 * i as f64).cos(), (0.3 * i as f64).sin(), 0.5)).collect();
        let eps = 1e-6;
        let shift = |h: f64| -> Vec<Point3<f64>> { x.iter().zip(&dir).map(|(p, d)| p + d * h).collect() };
        let (sp, sm) = (av.state(&shift(eps)).unwrap(), av.state(&shift(-eps)).unwrap());
        // energy: dE/dε = f · dir
        let fd = (sp.energy - sm.energy) / (2.0 * eps);
        let an: f64 = s.force.iter().zip(&dir).map(|(f, d)| f.dot(d)).sum();
        assert!((fd - an).abs() <= 1e-6 * an.abs().max(1.0), "energy FD {fd} vs force {an}");
        // force: df/dε = H dir
        let mut hd = ks.mul_vec(&dir).unwrap();
        for (c, u) in &low {
            let ud: f64 = u.iter().zip(&dir).map(|(a, b)| a.dot(b)).sum();
            for (h, ui) in hd.iter_mut().zip(u) {
                *h += ui * (c * ud);
            }
        }
        let err: f64 = sp
            .force
            .iter()
            .zip(&sm.force)
            .zip(&hd)
            .map(|((a, b), h)| ((a - b) / (2.0 * eps) - h).norm_squared())
            .sum::<f64>()
            .sqrt();
        let norm: f64 = hd.iter().map(|h| h.norm_squared()).sum::<f64>().sqrt();
        assert!(err <= 1e-5 * norm, "Hessian FD error {err} of {norm}");
        // and the sparse part alone matters (σ, Π ≠ 0 here): dropping it breaks the check
        let sparse_norm: f64 = ks.mul_vec(&dir).unwrap().iter().map(|h| h.norm_squared()).sum::<f64>().sqrt();
        assert!(sparse_norm > 1e3 * err, "sparse part {sparse_norm} vs error {err}");
    }

    #[test]
    fn the_reference_surface_is_unloaded_and_a_rigid_motion_costs_nothing() {
        let m = Membrane::new(MembraneParams { target_nodes: 300, ..Default::default() }).unwrap();
        let av = AreaVolume::new(&m, 40.0, 300.0).unwrap();
        assert!(
            (av.volume0 / m.enclosed_volume() - 1.0).abs() < 0.02,
            "{} vs {}",
            av.volume0,
            m.enclosed_volume()
        );
        let rot = nalgebra::Rotation3::from_euler_angles(0.3, -0.2, 0.7);
        let moved: Vec<Point3<f64>> = m.nodes.iter().map(|p| rot * p + Vector3::new(1.0, 2.0, 3.0)).collect();
        for x in [&m.nodes, &moved] {
            let s = av.state(x).unwrap();
            assert!(s.energy.abs() < 1e-12 && s.force.iter().all(|f| f.norm() < 1e-9), "E {}", s.energy);
        }
    }
}
