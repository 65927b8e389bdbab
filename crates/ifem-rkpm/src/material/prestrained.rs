//! A material measured from a stress-free state that is not the reference configuration.
//!
//! With F₀ = ∂X_s/∂X the map from the reference X to the stress-free state X_s (a membrane whose
//! cytoskeleton is unstrained on a near-spherical shape while the computation starts from the
//! biconcave disc: Cordasco, Yazdani & Bagchi 2014; Peng, Salehyar & Zhu 2015), the elastic
//! deformation is F_e = F F₀⁻¹ and the energy per reference volume
//!
//! ```text
//! W₀(F) = det F₀ · W(F F₀⁻¹),   P₀ = det F₀ · P(F_e) F₀⁻ᵀ,
//! A₀[iJ, kL] = det F₀ · Σ_MN A[iM, kN] F₀⁻¹[J, M] F₀⁻¹[L, N]
//! ```
//!
//! (the multiplicative split of growth and remodelling mechanics, Rodriguez, Hoger & McCulloch
//! 1994). W₀ is objective whenever W is, and W₀(F₀) = 0: the state X_s is stress-free.

use super::{Material, Tangent};
use crate::error::{Result, invalid};
use nalgebra::Matrix3;

/// `material` measured from the stress-free state reached from the reference by F₀.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prestrained<M> {
    /// The material of the stress-free state.
    pub material: M,
    /// F₀⁻¹.
    inverse: Matrix3<f64>,
    /// det F₀: stress-free volume per reference volume.
    volume_ratio: f64,
}

impl<M> Prestrained<M> {
    /// `material` with stress-free state X_s = F₀ X; det F₀ must be finite and > 0.
    pub fn new(material: M, stress_free: &Matrix3<f64>) -> Result<Self> {
        let volume_ratio = stress_free.determinant();
        let inverse = stress_free.try_inverse().filter(|_| volume_ratio.is_finite() && volume_ratio > 0.0);
        let inverse = inverse.ok_or_else(|| {
            invalid(
                "stress_free",
                format!("the map to the stress-free state must have det > 0, got {volume_ratio}"),
            )
        })?;
        Ok(Prestrained { material, inverse, volume_ratio })
    }

    /// Another material measured from the same stress-free state (F₀ inverted once).
    pub fn wrapping<N>(&self, material: N) -> Prestrained<N> {
        Prestrained { material, inverse: self.inverse, volume_ratio: self.volume_ratio }
    }

    /// The elastic deformation F F₀⁻¹.
    pub fn elastic(&self, f: &Matrix3<f64>) -> Matrix3<f64> {
        f * self.inverse
    }
}

impl<M: Material> Material for Prestrained<M> {
    fn energy(&self, f: &Matrix3<f64>) -> f64 {
        self.volume_ratio * self.material.energy(&self.elastic(f))
    }

    fn stress(&self, f: &Matrix3<f64>) -> Matrix3<f64> {
        self.material.stress(&self.elastic(f)) * self.inverse.transpose() * self.volume_ratio
    }

    fn tangent(&self, f: &Matrix3<f64>) -> Tangent {
        let a = self.material.tangent(&self.elastic(f));
        let g = &self.inverse;
        // contract the second index of each pair with F₀⁻¹: first over N (columns), then over M (rows)
        let mut right = Tangent::zeros();
        for r in 0..9 {
            for k in 0..3 {
                for l in 0..3 {
                    right[(r, 3 * k + l)] = (0..3).map(|n| a[(r, 3 * k + n)] * g[(l, n)]).sum();
                }
            }
        }
        let mut out = Tangent::zeros();
        for i in 0..3 {
            for j in 0..3 {
                for c in 0..9 {
                    out[(3 * i + j, c)] =
                        (0..3).map(|m| g[(j, m)] * right[(3 * i + m, c)]).sum::<f64>() * self.volume_ratio;
                }
            }
        }
        out
    }

    fn shear_modulus(&self) -> f64 {
        self.material.shear_modulus()
    }
}
