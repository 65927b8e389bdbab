//! The material of a run's cells: the paper's Mooney–Rivlin presets (eq. 2, §3.3) or the
//! physiological cell's Yeoh shell ([`ifem_rkpm::cell::PhysiologicalCell`]).

use nalgebra::Matrix3;

use ifem_rkpm::material::{Material, MooneyRivlin, Tangent, Yeoh};

/// The cells' hyperelastic material (one per run).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CellMaterial {
    /// The paper's printed cells (eq. 2): hardened, normal, soft.
    MooneyRivlin(MooneyRivlin),
    /// The physiological cell's strain-hardening shell.
    Yeoh(Yeoh),
}

impl From<MooneyRivlin> for CellMaterial {
    fn from(m: MooneyRivlin) -> Self {
        CellMaterial::MooneyRivlin(m)
    }
}

impl From<Yeoh> for CellMaterial {
    fn from(m: Yeoh) -> Self {
        CellMaterial::Yeoh(m)
    }
}

impl Material for CellMaterial {
    fn energy(&self, f: &Matrix3<f64>) -> f64 {
        match self {
            CellMaterial::MooneyRivlin(m) => m.energy(f),
            CellMaterial::Yeoh(m) => m.energy(f),
        }
    }

    fn stress(&self, f: &Matrix3<f64>) -> Matrix3<f64> {
        match self {
            CellMaterial::MooneyRivlin(m) => m.stress(f),
            CellMaterial::Yeoh(m) => m.stress(f),
        }
    }

    fn tangent(&self, f: &Matrix3<f64>) -> Tangent {
        match self {
            CellMaterial::MooneyRivlin(m) => m.tangent(f),
            CellMaterial::Yeoh(m) => m.tangent(f),
        }
    }

    fn shear_modulus(&self) -> f64 {
        match self {
            CellMaterial::MooneyRivlin(m) => m.shear_modulus(),
            CellMaterial::Yeoh(m) => m.shear_modulus(),
        }
    }
}
