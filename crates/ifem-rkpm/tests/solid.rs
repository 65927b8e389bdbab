//! Meshfree solid with SCNI: patch test, zero net force and moment, f = ∂E/∂x and K = ∂f/∂x by
//! finite differences, parallel == serial.

use ifem_rkpm::integration::{SmoothedGradients, box_cells};
use ifem_rkpm::kernel::{Kernel, Support};
use ifem_rkpm::material::{Material, MooneyRivlin, NeoHookean};
use ifem_rkpm::shape::{Basis, RkApproximation};
use ifem_rkpm::solid::{MeshfreeSolid, Parallelism};
use nalgebra::{Matrix3, Point3, Rotation3, Vector3};
use proptest::prelude::*;

/// A block of n³ unit-ish box cells with one jittered node per cell.
fn block(n: usize, jitter: f64, seed: u64) -> (MeshfreeSolid, f64) {
    let h = 0.5;
    let mut s = seed.wrapping_mul(2862933555777941757).wrapping_add(3037000493);
    let mut rnd = || {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let mut nodes = Vec::new();
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let c = Vector3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * h;
                nodes.push(Point3::from(c + Vector3::new(rnd(), rnd(), rnd()) * (jitter * h)));
            }
        }
    }
    let faces = box_cells(Point3::origin(), Vector3::repeat(h), [n; 3]);
    let sup = vec![Support::isotropic(2.0 * h).unwrap(); nodes.len()];
    let rk = RkApproximation::new(nodes.clone(), sup, Kernel::CubicSpline, Basis::Linear).unwrap();
    let g = SmoothedGradients::build(&rk, &faces, |_, _| true).unwrap();
    (MeshfreeSolid::new(nodes, g).unwrap(), h)
}

fn material() -> MooneyRivlin {
    MooneyRivlin::new(1.0, 0.3).unwrap().with_bulk_modulus(5.0).unwrap()
}

#[test]
fn patch_test_affine_deformation_gives_uniform_stress_and_zero_interior_forces() {
    let (solid, h) = block(7, 0.3, 1);
    let a = Matrix3::new(1.1, 0.2, -0.05, 0.03, 0.9, 0.1, -0.1, 0.05, 1.05);
    let c = Vector3::new(0.3, -0.2, 0.1);
    let x: Vec<Point3<f64>> = solid.reference().iter().map(|p| Point3::from(a * p.coords + c)).collect();
    let m = material();
    let p_exact = m.stress(&a);
    for l in 0..solid.n_cells() {
        let f = solid.deformation_gradient(&x, l);
        assert!((f - a).norm() < 1e-12, "cell {l}: F = {f}");
    }
    let p = solid.stresses(&m, &x, Parallelism::Rayon).unwrap();
    assert!(p.iter().all(|pl| (pl - p_exact).norm() < 1e-11 * p_exact.norm()));
    let f = solid.internal_force(&m, &x, Parallelism::Rayon).unwrap();
    // nodes whose support (radius 2h) stays inside the block feel no net force: ∮ N_I P n = 0
    let side = 7.0 * h;
    let mut interior = 0;
    for (i, xi) in solid.reference().iter().enumerate() {
        if xi.coords.iter().all(|&v| v > 2.0 * h && v < side - 2.0 * h) {
            interior += 1;
            assert!(f[i].norm() < 1e-12 * p_exact.norm() * h * h, "node {i}: f = {:?}", f[i]);
        }
    }
    assert!(interior >= 8);
    // a boundary node gets the traction P·n integrated against its shape function
    assert!(f.iter().map(|v| v.norm()).fold(0.0, f64::max) > 1e-3 * p_exact.norm() * h * h);
}

fn random_state(solid: &MeshfreeSolid, h: f64, seed: [f64; 6], amp: f64) -> Vec<Point3<f64>> {
    let r = Rotation3::from_euler_angles(seed[0], seed[1], seed[2]);
    solid
        .reference()
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let q = p.coords;
            let wiggle = Vector3::new(
                (3.1 * q.y + seed[3] + i as f64).sin(),
                (2.3 * q.z + seed[4] + 0.7 * i as f64).cos(),
                (1.7 * q.x + seed[5] - 0.3 * i as f64).sin(),
            ) * (amp * h);
            Point3::from(r * (q + Vector3::new(0.1 * q.y, -0.05 * q.x, 0.08 * q.z) + wiggle))
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn zero_net_force_and_moment_under_any_deformation(
        seed in proptest::array::uniform6(-3.0f64..3.0), amp in 0.0f64..0.12, cloud in 0u64..1000
    ) {
        let (solid, h) = block(4, 0.3, cloud);
        let x = random_state(&solid, h, seed, amp);
        for m in [&material() as &dyn MaterialDyn, &NeoHookean::new(2.0).unwrap()] {
            let f = m.force(&solid, &x);
            let scale: f64 = f.iter().map(|v| v.norm()).sum::<f64>();
            let net: Vector3<f64> = f.iter().sum();
            let moment: Vector3<f64> = x.iter().zip(&f).map(|(p, v)| p.coords.cross(v)).sum();
            let lscale: f64 = x.iter().map(|p| p.coords.norm()).fold(0.0, f64::max);
            prop_assert!(net.norm() <= 1e-12 * scale, "net force {net:?} (scale {scale})");
            prop_assert!(moment.norm() <= 1e-12 * scale * lscale, "net moment {moment:?}");
        }
    }
}

trait MaterialDyn {
    fn force(&self, s: &MeshfreeSolid, x: &[Point3<f64>]) -> Vec<Vector3<f64>>;
}
impl<M: Material> MaterialDyn for M {
    fn force(&self, s: &MeshfreeSolid, x: &[Point3<f64>]) -> Vec<Vector3<f64>> {
        s.internal_force(self, x, Parallelism::Rayon).unwrap()
    }
}

#[test]
fn force_is_energy_gradient_and_tangent_is_force_gradient() {
    let (solid, h) = block(4, 0.3, 7);
    check_derivatives(&solid, h);
}

#[test]
fn with_a_stress_free_state_force_is_energy_gradient_and_tangent_is_force_gradient() {
    let (mut solid, h) = block(4, 0.3, 7);
    let x_s = random_state(&solid, h, [-0.4, 0.6, 0.2, -0.3, 0.2, 0.5], 0.08);
    solid.set_stress_free(Some(&x_s)).unwrap();
    check_derivatives(&solid, h);
}

#[test]
fn a_solid_is_unstressed_at_its_stress_free_state_and_prestressed_in_its_reference() {
    let (mut solid, _) = block(5, 0.3, 11);
    let m = material();
    let a = Matrix3::new(1.15, 0.1, 0.0, -0.05, 0.9, 0.08, 0.02, 0.0, 0.97);
    let x_s: Vec<Point3<f64>> = solid.reference().iter().map(|p| Point3::from(a * p.coords)).collect();
    let reference = solid.reference().to_vec();
    let unstressed = solid.energy(&m, &reference, Parallelism::Serial).unwrap();
    solid.set_stress_free(Some(&x_s)).unwrap();
    let e_s = solid.energy(&m, &x_s, Parallelism::Serial).unwrap();
    let f_s = solid.internal_force(&m, &x_s, Parallelism::Serial).unwrap();
    let e_ref = solid.energy(&m, &reference, Parallelism::Serial).unwrap();
    // the linear map is reproduced exactly, so the prestress energy is V det A W(A⁻¹)
    let volume: f64 = solid.gradients().volumes.iter().sum();
    let expected = volume * a.determinant() * m.energy(&a.try_inverse().unwrap());
    assert!(unstressed.abs() < 1e-12 && e_s.abs() < 1e-12 * expected, "{unstressed} {e_s}");
    assert!(f_s.iter().all(|f| f.norm() < 1e-12 * expected), "forces at the stress-free state");
    assert!((e_ref - expected).abs() < 1e-10 * expected, "{e_ref} vs {expected}");
    // a stress-free state that turns a cell inside out is a named error, and nothing changes
    let flipped: Vec<Point3<f64>> = reference.iter().map(|p| Point3::new(-p.x, p.y, p.z)).collect();
    let e = solid.set_stress_free(Some(&flipped)).unwrap_err();
    assert!(e.to_string().contains("stress_free"), "{e}");
    assert_eq!(solid.energy(&m, &x_s, Parallelism::Serial).unwrap(), e_s);
    solid.set_stress_free(None).unwrap();
    assert_eq!(solid.energy(&m, &reference, Parallelism::Serial).unwrap(), unstressed);
}

fn check_derivatives(solid: &MeshfreeSolid, h: f64) {
    let x = random_state(solid, h, [0.3, -0.2, 1.1, 0.5, 0.1, -0.7], 0.1);
    let m = material();
    let f = solid.internal_force(&m, &x, Parallelism::Serial).unwrap();
    let k = solid.tangent(&m, &x, Parallelism::Serial).unwrap();
    let fe = solid.elastic_force(&m, &x, Parallelism::Serial).unwrap();
    let fscale = f.iter().map(|v| v.norm()).fold(0.0, f64::max);
    let eps = 1e-6 * h;
    let mut kmax: f64 = 0.0;
    for b in &k.blocks {
        kmax = kmax.max(b.norm());
    }
    for node in [0, 5, 21, 42, 63] {
        for c in 0..3 {
            let mut xp = x.clone();
            let mut xm = x.clone();
            xp[node][c] += eps;
            xm[node][c] -= eps;
            let de = (solid.energy(&m, &xp, Parallelism::Serial).unwrap()
                - solid.energy(&m, &xm, Parallelism::Serial).unwrap())
                / (2.0 * eps);
            assert!(
                (de - f[node][c]).abs() < 1e-6 * fscale,
                "node {node} dir {c}: dE/dx {de} vs f {}",
                f[node][c]
            );
            assert!((de + fe[node][c]).abs() < 1e-6 * fscale, "elastic force = −∂E/∂x");
            let fp = solid.internal_force(&m, &xp, Parallelism::Serial).unwrap();
            let fm = solid.internal_force(&m, &xm, Parallelism::Serial).unwrap();
            for i in 0..solid.n_nodes() {
                let dfd = (fp[i] - fm[i]) / (2.0 * eps);
                let an = k.get(i, node).map(|b| b.column(c).into_owned()).unwrap_or_else(Vector3::zeros);
                assert!((dfd - an).norm() < 1e-6 * kmax, "K[{i},{node}] col {c}: fd {dfd:?} an {an:?}");
            }
        }
    }
    // symmetric tangent (hyperelastic)
    for i in 0..solid.n_nodes() {
        for p in k.row_ptr[i]..k.row_ptr[i + 1] {
            let j = k.cols[p];
            assert!((k.blocks[p] - k.get(j, i).unwrap().transpose()).norm() < 1e-10 * kmax);
        }
    }
}

#[test]
fn parallel_equals_serial() {
    let (solid, h) = block(5, 0.3, 3);
    let x = random_state(&solid, h, [0.1, 0.2, 0.3, 0.4, 0.5, 0.6], 0.08);
    let m = material();
    let fs = solid.internal_force(&m, &x, Parallelism::Serial).unwrap();
    let fp = solid.internal_force(&m, &x, Parallelism::Rayon).unwrap();
    assert_eq!(fs, fp);
    let ks = solid.tangent(&m, &x, Parallelism::Serial).unwrap();
    let kp = solid.tangent(&m, &x, Parallelism::Rayon).unwrap();
    assert_eq!(ks, kp);
    assert_eq!(
        solid.energy(&m, &x, Parallelism::Serial).unwrap(),
        solid.energy(&m, &x, Parallelism::Rayon).unwrap()
    );
}

#[test]
fn inverted_cell_is_a_named_error() {
    let (solid, _) = block(3, 0.0, 0);
    let x: Vec<Point3<f64>> = solid.reference().iter().map(|p| Point3::new(-p.x, p.y, p.z)).collect();
    let e = solid.internal_force(&material(), &x, Parallelism::Serial).unwrap_err();
    assert!(e.to_string().contains("det F"), "{e}");
    assert!(solid.internal_force(&material(), &x[..3], Parallelism::Serial).is_err());
}
