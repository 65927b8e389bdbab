//! A penalty tie of interpolated fluid velocities to rigid-body velocities: the rigid limit of a
//! stiff immersed solid, added to the Stokes operator as extra unknowns.
//!
//! Each tie point `p` of body `b` has interpolation weights `w_pj` onto mesh nodes, an arm
//! `r_p` from the body's reference point and a stiffness `k_p` (pN·s/µm). With the body's
//! translation `V_b` and angular velocity `Ω_b` as six extra unknowns, the tie adds the energy
//!
//! `E = ½ Σ_p k_p |Σ_j w_pj u_j − (V_b + Ω_b × r_p)|²`
//!
//! to the Stokes functional. Minimized over `V, Ω` it is `½ Σ_b |(I − P_b) W u|²_k`, P_b the
//! k-orthogonal projection on the body's rigid motions: velocities whose interpolation at the
//! points is rigid cost nothing, whatever they do between the points. The augmented system stays
//! sparse (six rows per body couple to the nodes its points interpolate from) and symmetric.

use sprs::{CsMat, TriMat};

use crate::dofmap::{Dof, DofMap};
use crate::error::FluidError;
use crate::rigid_motion::arm_matrix;

/// One tied point.
#[derive(Debug, Clone, PartialEq)]
pub struct TiePoint {
    /// Body index (< [`RigidTie::bodies`]).
    pub body: usize,
    /// Arm `r_p` (µm) from the body's reference point.
    pub arm: [f64; 3],
    /// Penalty stiffness `k_p` (pN·s/µm, i.e. force per velocity), ≥ 0.
    pub stiffness: f64,
    /// Interpolation weights `(mesh node, w_pj)`.
    pub weights: Vec<(usize, f64)>,
}

/// The tie of a set of points to rigid bodies.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RigidTie {
    /// Number of bodies (six extra unknowns each: V then Ω).
    pub bodies: usize,
    /// Tied points.
    pub points: Vec<TiePoint>,
}

/// Per node of one body: `(Σ_p k_p w_pj, Σ_p k_p w_pj M_p)`, `M_p` the arm matrix of point `p`
/// ([`arm_matrix`]: `Ω × r_p = M_p Ω`).
type NodeCoupling = std::collections::BTreeMap<usize, (f64, [[f64; 3]; 3])>;

impl RigidTie {
    /// Extra unknowns of the augmented system.
    pub fn extra_unknowns(&self) -> usize {
        6 * self.bodies
    }

    /// Checks the points against the numbering: valid body, finite data, every weighted node a
    /// free velocity (a tie to a prescribed velocity would need its share on the right-hand side
    /// and in the reactions; the coupling keeps stiff regions clear of such nodes).
    pub fn validate(&self, dofs: &DofMap, n_nodes: usize) -> Result<(), FluidError> {
        let bad = |reason: String| Err(FluidError::InvalidParameter { field: "rigid tie".into(), reason });
        for (i, p) in self.points.iter().enumerate() {
            if p.body >= self.bodies {
                return bad(format!("point {i}: body {} of {}", p.body, self.bodies));
            }
            if !(p.stiffness.is_finite() && p.stiffness >= 0.0) || p.arm.iter().any(|a| !a.is_finite()) {
                return bad(format!(
                    "point {i}: stiffness {} and arm {:?} must be finite, k ≥ 0",
                    p.stiffness, p.arm
                ));
            }
            for &(j, w) in &p.weights {
                if j >= n_nodes || !w.is_finite() {
                    return bad(format!("point {i}: node {j} (of {n_nodes}) with weight {w}"));
                }
                if (0..3).any(|c| matches!(dofs.dof(j, c), Dof::Fixed(_))) {
                    return bad(format!(
                        "point {i} interpolates from node {j}, whose velocity is prescribed (a wall or an inflow)"
                    ));
                }
            }
        }
        let mut held = vec![0usize; self.bodies];
        for p in self.points.iter().filter(|p| p.stiffness > 0.0) {
            held[p.body] += 1;
        }
        if let Some(b) = held.iter().position(|&n| n < 3) {
            return bad(format!(
                "body {b} is tied by {} points with stiffness > 0; its rotation needs at least 3",
                held[b]
            ));
        }
        Ok(())
    }

    /// The augmented operator `[[K + T_uu, T_uV S], [S T_Vu, S T_VV S]]` of `k` (free unknowns,
    /// square) and the tie, and the scaling `S` of the extra unknowns (`S = diag(T_VV)^{-1/2}`,
    /// so their diagonal is 1: without it the body rows, sums over all of a body's points, sit
    /// orders of magnitude above the fluid's and the factorization loses the digits that carry
    /// the body's viscous resistance). The extra unknowns follow the free ones, body by body
    /// (V, then Ω); the body velocity is `S` times the solved extra unknowns.
    pub fn augment(&self, k: &CsMat<f64>, dofs: &DofMap) -> (CsMat<f64>, Vec<f64>) {
        let n = k.rows();
        let size = n + self.extra_unknowns();
        let vel = |j: usize, a: usize| match dofs.dof(j, a) {
            Dof::Free(i) => i,
            Dof::Fixed(_) => unreachable!("validated: tied nodes are free"),
        };
        // node level first: S = Wᵀ diag(k) W (scalar, the same for each component) by a sparse
        // product, and per node and body c_j = Σ_p k_p w_pj, m_j = Σ_p k_p w_pj M_p
        let n_nodes = self.points.iter().flat_map(|p| p.weights.iter().map(|w| w.0 + 1)).max().unwrap_or(0);
        let mut w = TriMat::new((self.points.len(), n_nodes));
        let mut dw = TriMat::new((self.points.len(), n_nodes));
        for (i, p) in self.points.iter().enumerate() {
            for &(j, wj) in &p.weights {
                w.add_triplet(i, j, wj);
                dw.add_triplet(i, j, p.stiffness * wj);
            }
        }
        let w: CsMat<f64> = w.to_csr();
        let dw: CsMat<f64> = dw.to_csr();
        let wt: CsMat<f64> = w.transpose_view().to_csr();
        let s: CsMat<f64> = &wt * &dw;
        let mut coupling: Vec<NodeCoupling> = vec![Default::default(); self.bodies];
        let mut vv = vec![[[0.0; 6]; 6]; self.bodies];
        for p in &self.points {
            let m = arm_matrix(p.arm);
            for &(j, wj) in &p.weights {
                let e = coupling[p.body].entry(j).or_insert((0.0, [[0.0; 3]; 3]));
                e.0 += p.stiffness * wj;
                for a in 0..3 {
                    for c in 0..3 {
                        e.1[a][c] += p.stiffness * wj * m[a][c];
                    }
                }
            }
            // T_VV = k [[I, M], [Mᵀ, MᵀM]]
            let b = &mut vv[p.body];
            for a in 0..3 {
                b[a][a] += p.stiffness;
                for c in 0..3 {
                    b[a][3 + c] += p.stiffness * m[a][c];
                    b[3 + c][a] += p.stiffness * m[a][c];
                    b[3 + a][3 + c] += p.stiffness * (0..3).map(|d| m[d][a] * m[d][c]).sum::<f64>();
                }
            }
        }
        // S = diag(T_VV)^{-1/2}
        let scale: Vec<f64> = vv
            .iter()
            .flat_map(|b| (0..6).map(move |a| b[a][a]))
            .map(|d| if d > 0.0 { 1.0 / d.sqrt() } else { 1.0 })
            .collect();
        let mut tri = TriMat::with_capacity((size, size), 3 * s.nnz() + self.bodies * 36);
        for (v, (i, j)) in s.iter() {
            for a in 0..3 {
                tri.add_triplet(vel(i, a), vel(j, a), *v);
            }
        }
        for (body, nodes) in coupling.iter().enumerate() {
            let base = n + 6 * body;
            let sc = &scale[6 * body..6 * body + 6];
            // T_uV = −Σ_p k w [I | M] (scaled), and its transpose
            for (&j, (c, m)) in nodes {
                for a in 0..3 {
                    let r = vel(j, a);
                    tri.add_triplet(r, base + a, -c * sc[a]);
                    tri.add_triplet(base + a, r, -c * sc[a]);
                    for d in 0..3 {
                        if m[a][d] != 0.0 {
                            let v = -m[a][d] * sc[3 + d];
                            tri.add_triplet(r, base + 3 + d, v);
                            tri.add_triplet(base + 3 + d, r, v);
                        }
                    }
                }
            }
            for a in 0..6 {
                for c in 0..6 {
                    tri.add_triplet(base + a, base + c, vv[body][a][c] * sc[a] * sc[c]);
                }
            }
        }
        // K on the augmented size (empty extra rows), plus the tie: a sorted merge
        let csr = k.to_csr();
        let mut indptr = csr.indptr().raw_storage().to_vec();
        indptr.resize(size + 1, *indptr.last().unwrap_or(&0));
        let k_big = CsMat::new((size, size), indptr, csr.indices().to_vec(), csr.data().to_vec());
        let t: CsMat<f64> = tri.to_csr();
        let sum = &k_big + &t;
        (if k.is_csr() { sum } else { sum.to_csc() }, scale)
    }
}
