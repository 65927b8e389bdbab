//! The per-step geometry of a rigid cell in the constrained solve: its markers' arms and the
//! scaled rigid map `K'` and its transpose.

use nalgebra::{Rotation3, Vector3, Vector6};

/// The per-step geometry of one cell: its markers' arms and the scaled rigid map.
pub(super) struct CellFrame {
    /// The transfer rows of its markers.
    pub(super) rows: Vec<usize>,
    /// Each marker's arm from the cell's centre (µm).
    pub(super) arms: Vec<Vector3<f64>>,
    /// The markers' RMS arm R (µm), the scale of the rotation unknowns.
    pub(super) radius: f64,
    /// The cell's orientation.
    pub(super) rotation: Rotation3<f64>,
}

impl CellFrame {
    /// `K' U' = V + (Ω' / R) × r` at marker `q`, `U' = (V, R Ω)`.
    pub(super) fn rigid(&self, q: usize, u: &[f64]) -> Vector3<f64> {
        let v = Vector3::new(u[0], u[1], u[2]);
        let w = Vector3::new(u[3], u[4], u[5]) / self.radius;
        v + w.cross(&self.arms[q])
    }

    /// `K'ᵀ s`: the net force and the torque over R of marker values `s`.
    pub(super) fn reduce(&self, s: &[f64]) -> Vector6<f64> {
        let mut out = Vector6::zeros();
        for (q, r) in self.arms.iter().enumerate() {
            let f = Vector3::new(s[3 * q], s[3 * q + 1], s[3 * q + 2]);
            let t = r.cross(&f) / self.radius;
            for a in 0..3 {
                out[a] += f[a];
                out[3 + a] += t[a];
            }
        }
        out
    }
}
