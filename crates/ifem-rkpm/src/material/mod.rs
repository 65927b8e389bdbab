//! Hyperelastic materials as pointwise kernels: F ↦ (W, P, ∂P/∂F).
//!
//! The cell materials are isochoric (deviatoric) in the modified invariants
//! Ī1 = J^{-2/3} I1, Ī2 = J^{-4/3} I2 (Flory split), so they resist shape change only: in the
//! coupled model incompressibility comes from the fluid (DESIGN §4). An optional volumetric term
//! U(J) = κ/2 (ln J)² is available for standalone solid problems (e.g. the stretch test), where a
//! purely isochoric solid would have a zero-energy dilatation mode.

pub mod invariants;
pub mod mooney_rivlin;
pub mod neo_hookean;
pub mod prestrained;
pub mod yeoh;

pub use mooney_rivlin::{MooneyRivlin, Stiffness};
pub use neo_hookean::NeoHookean;
pub use prestrained::Prestrained;
pub use yeoh::Yeoh;

use nalgebra::{Matrix3, SMatrix};

/// Material tangent A_{iJkL} = ∂P_{iJ}/∂F_{kL}, stored as a 9×9 matrix with row 3i + J and
/// column 3k + L.
pub type Tangent = SMatrix<f64, 9, 9>;

/// A hyperelastic material: strain energy per reference volume W(F) (Pa = pN/µm²), first
/// Piola–Kirchhoff stress P = ∂W/∂F and its consistent tangent. Callers guarantee det F > 0.
pub trait Material: Send + Sync {
    /// W(F).
    fn energy(&self, f: &Matrix3<f64>) -> f64;
    /// P(F) = ∂W/∂F.
    fn stress(&self, f: &Matrix3<f64>) -> Matrix3<f64>;
    /// ∂P/∂F.
    fn tangent(&self, f: &Matrix3<f64>) -> Tangent;
    /// Small-strain shear modulus μ (Pa), for time-step and stiffness estimates.
    fn shear_modulus(&self) -> f64;
}

/// A borrowed material is a material (so kernels can wrap one without owning it).
impl<T: Material + ?Sized> Material for &T {
    fn energy(&self, f: &Matrix3<f64>) -> f64 {
        (**self).energy(f)
    }
    fn stress(&self, f: &Matrix3<f64>) -> Matrix3<f64> {
        (**self).stress(f)
    }
    fn tangent(&self, f: &Matrix3<f64>) -> Tangent {
        (**self).tangent(f)
    }
    fn shear_modulus(&self) -> f64 {
        (**self).shear_modulus()
    }
}

/// 1 dyn/cm² in Pa (= pN/µm²).
pub const DYN_PER_CM2: f64 = 0.1;
