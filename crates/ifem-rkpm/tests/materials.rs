//! Material kernels: P = ∂W/∂F and A = ∂P/∂F by central finite differences (also measured from
//! a stress-free state that is not the reference), zero stress at F = I, objectivity (energy
//! invariant under rotation), presets.

use ifem_rkpm::material::{Material, MooneyRivlin, NeoHookean, Prestrained, Stiffness, Yeoh};
use nalgebra::{Matrix3, Rotation3, Vector3};
use proptest::prelude::*;

fn materials() -> Vec<(&'static str, Box<dyn Material>)> {
    vec![
        ("MR normal", Box::new(MooneyRivlin::preset(Stiffness::Normal))),
        ("MR + bulk", Box::new(MooneyRivlin::new(3.0, 1.5).unwrap().with_bulk_modulus(20.0).unwrap())),
        ("NH", Box::new(NeoHookean::new(2.0).unwrap())),
        ("NH + bulk", Box::new(NeoHookean::new(2.0).unwrap().with_bulk_modulus(7.0).unwrap())),
        ("Yeoh + bulk", Box::new(Yeoh::new(1.0, 0.4, 0.7).unwrap().with_bulk_modulus(7.0).unwrap())),
    ]
}

/// The materials and two of them measured from a stress-free state that is not the reference
/// (not zero at F = I).
fn with_prestrained() -> Vec<(&'static str, Box<dyn Material>)> {
    let mr = MooneyRivlin::new(3.0, 1.5).unwrap().with_bulk_modulus(20.0).unwrap();
    let nh = NeoHookean::new(2.0).unwrap();
    let mut all = materials();
    all.push(("MR + bulk, prestrained", Box::new(Prestrained::new(mr, &stress_free()).unwrap())));
    all.push(("NH, prestrained", Box::new(Prestrained::new(nh, &stress_free()).unwrap())));
    all
}

/// A map to a stress-free state: stretched, sheared and shrunk (det ≈ 0.94).
fn stress_free() -> Matrix3<f64> {
    Matrix3::new(1.2, 0.15, -0.05, 0.0, 0.85, 0.1, 0.08, -0.02, 0.93)
}

#[test]
fn a_prestrained_material_is_stress_free_at_its_stress_free_state_only() {
    let m = MooneyRivlin::new(3.0, 1.5).unwrap().with_bulk_modulus(20.0).unwrap();
    let f0 = stress_free();
    let p = Prestrained::new(m, &f0).unwrap();
    assert!(p.energy(&f0).abs() < 1e-12 && p.stress(&f0).norm() < 1e-12);
    // at the reference it carries the energy of F₀⁻¹ per stress-free volume
    let w = f0.determinant() * m.energy(&f0.try_inverse().unwrap());
    assert!(w > 0.1 && (p.energy(&Matrix3::identity()) - w).abs() < 1e-12 * w);
    assert!(p.stress(&Matrix3::identity()).norm() > 0.1);
    // the identity map changes nothing
    let same = Prestrained::new(m, &Matrix3::identity()).unwrap();
    let f = Matrix3::new(1.1, 0.2, 0.0, -0.1, 0.95, 0.05, 0.0, 0.1, 1.02);
    assert_eq!(same.stress(&f), m.stress(&f));
    // an inverted stress-free map is refused, naming the field
    let e = Prestrained::new(m, &Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0))).unwrap_err();
    assert!(e.to_string().contains("stress_free"), "{e}");
}

fn deformation() -> impl Strategy<Value = Matrix3<f64>> {
    proptest::array::uniform9(-0.35f64..0.35)
        .prop_map(|a| Matrix3::identity() + Matrix3::from_row_slice(&a))
        .prop_filter("det F > 0.3", |f| f.determinant() > 0.3)
}

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale.max(1e-300)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn stress_is_fd_of_energy_and_tangent_is_fd_of_stress(f in deformation()) {
        for (name, m) in with_prestrained() {
            let p = m.stress(&f);
            let a = m.tangent(&f);
            let h = 1e-6;
            let pscale = p.norm().max(m.shear_modulus() * 1e-3);
            let ascale = a.norm();
            for k in 0..3 {
                for l in 0..3 {
                    let mut e = Matrix3::zeros();
                    e[(k, l)] = h;
                    let fd = (m.energy(&(f + e)) - m.energy(&(f - e))) / (2.0 * h);
                    prop_assert!(rel(fd, p[(k, l)], pscale) < 1e-6, "{name}: dW/dF_{k}{l} fd {fd} an {}", p[(k, l)]);
                    let dp = (m.stress(&(f + e)) - m.stress(&(f - e))) / (2.0 * h);
                    for i in 0..3 {
                        for j in 0..3 {
                            let an = a[(3 * i + j, 3 * k + l)];
                            prop_assert!(rel(dp[(i, j)], an, ascale) < 1e-6,
                                "{name}: dP_{i}{j}/dF_{k}{l} fd {} an {an}", dp[(i, j)]);
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn energy_is_objective(f in deformation(), axis in proptest::array::uniform3(-1.0f64..1.0), angle in -3.1f64..3.1) {
        let ax = Vector3::from(axis);
        prop_assume!(ax.norm() > 1e-3);
        let r = Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(ax), angle).into_inner();
        for (name, m) in with_prestrained() {
            let w = m.energy(&f);
            let wr = m.energy(&(r * f));
            prop_assert!((w - wr).abs() <= 1e-10 * (w.abs() + m.shear_modulus()), "{name}: {w} vs {wr}");
            // P transforms as R P
            let pr = m.stress(&(r * f));
            prop_assert!((pr - r * m.stress(&f)).norm() <= 1e-9 * (m.stress(&f).norm() + m.shear_modulus()));
        }
    }
}

#[test]
fn zero_stress_and_energy_at_identity() {
    for (name, m) in materials() {
        let i = Matrix3::identity();
        assert!(m.energy(&i).abs() < 1e-9 * m.shear_modulus(), "{name}");
        assert!(m.stress(&i).norm() < 1e-9 * m.shear_modulus(), "{name}");
    }
}

#[test]
fn isochoric_energy_ignores_dilatation_and_small_strain_shear_modulus_is_right() {
    let m = MooneyRivlin::preset(Stiffness::Normal);
    let f = Matrix3::identity() * 1.3;
    assert!(m.energy(&f).abs() < 1e-9 * m.shear_modulus());
    assert!(m.stress(&f).norm() < 1e-9 * m.shear_modulus());
    // simple shear γ: W ≈ μ γ² / 2
    let g = 1e-4;
    let mut f = Matrix3::identity();
    f[(0, 1)] = g;
    let mu = 2.0 * m.energy(&f) / (g * g);
    assert!((mu / m.shear_modulus() - 1.0).abs() < 1e-6, "{mu}");
}

#[test]
fn presets_follow_the_paper_in_pascal() {
    let n = MooneyRivlin::preset(Stiffness::Normal);
    assert_eq!((n.c1, n.c2), (2.57e5, 2.57e4));
    let from_cgs = MooneyRivlin::from_dyn_per_cm2(2.57e6, 0.257e6).unwrap();
    assert!((from_cgs.c1 - n.c1).abs() < 1e-6 && (from_cgs.c2 - n.c2).abs() < 1e-6);
    let h = MooneyRivlin::preset(Stiffness::Hardened);
    let s = MooneyRivlin::preset(Stiffness::Soft);
    assert!((h.c1 - 12.85e5).abs() < 1e-6 && (h.c2 - 1.285e5).abs() < 1e-6);
    assert!((s.c1 - 0.514e5).abs() < 1e-6 && (s.c2 - 0.0514e5).abs() < 1e-6);
    assert!(MooneyRivlin::new(-1.0, 0.0).is_err());
    assert!(NeoHookean::new(f64::NAN).is_err());
}
