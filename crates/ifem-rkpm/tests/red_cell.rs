//! The red cell: Evans–Fung volume and area, shell volume ≈ area × t, no support across the
//! dimple, closed outer surface with outward normals, consistent SCNI gradients.

use ifem_rkpm::cell::{EvansFung, Membrane, MembraneParams};
use nalgebra::{Matrix3, Point3, Vector3};

fn cell(shape: EvansFung, thickness: f64, target: usize) -> Membrane {
    Membrane::new(MembraneParams { shape, thickness, target_nodes: target, ..Default::default() }).unwrap()
}

#[test]
fn enclosed_volume_and_area_match_analytic() {
    for (shape, v_ref, a_ref) in
        [(EvansFung::physiological(), Some(94.1), Some(134.1)), (EvansFung::paper(), Some(196.7), None)]
    {
        let m = cell(shape, 0.15, 1743);
        assert_eq!(m.len(), 1744, "2 sheets × 872");
        let three = Membrane::new(MembraneParams { shape, thickness: 0.15, layers: 3, ..Default::default() })
            .unwrap();
        assert_eq!(three.len(), 1743, "3 sheets × 581: the paper's node count exactly");
        let (v, a) = (m.enclosed_volume(), m.outer_area());
        println!(
            "R0 = {}: nodes {}, enclosed volume {v:.2} µm³ (exact {:.2}), area {a:.2} µm² (exact {:.2}), shell volume {:.2} µm³",
            shape.radius,
            m.len(),
            shape.volume(),
            shape.area(),
            m.shell_volume()
        );
        if let Some(v_ref) = v_ref {
            assert!((v / v_ref - 1.0).abs() < 0.01, "V {v} vs {v_ref}");
        }
        if let Some(a_ref) = a_ref {
            assert!((a / a_ref - 1.0).abs() < 0.01, "A {a} vs {a_ref}");
        }
        assert!((v / shape.volume() - 1.0).abs() < 0.01);
        assert!((a / shape.area() - 1.0).abs() < 0.01);
    }
}

#[test]
fn shell_volume_is_area_times_thickness_to_first_order() {
    // V_shell(t) = A0 t + c t²: V/t is linear in t. Its limit A0 is the outer area up to the
    // faceting of the surface (offset directions are vertex normals, not face normals), which
    // vanishes under surface refinement.
    let mut facet_defects = Vec::new();
    for target in [600, 2400] {
        let vt: Vec<(f64, f64, f64)> = [0.2, 0.1, 0.05]
            .iter()
            .map(|&t| {
                let m = cell(EvansFung::physiological(), t, target);
                (t, m.shell_volume(), m.outer_area())
            })
            .collect();
        let area = vt[0].2;
        // Richardson extrapolation of V/t to t = 0 from t = 0.1 and 0.05
        let a0 = 2.0 * vt[2].1 / vt[2].0 - vt[1].1 / vt[1].0;
        let rem: Vec<f64> = vt.iter().map(|&(t, v, _)| v - a0 * t).collect();
        println!("{target} nodes: area {area:.3} µm², lim V/t = {a0:.3} µm², remainders V − A0 t = {rem:?}");
        // remainder is second order: it drops by 4 when t halves
        let ratio = rem[0] / rem[1];
        assert!((3.5..4.5).contains(&ratio), "remainder ratio {ratio}");
        facet_defects.push((a0 / area - 1.0).abs());
    }
    println!("relative faceting defect of lim V/t vs area: {facet_defects:?}");
    assert!(facet_defects[0] < 0.05);
    // O(h²) under refinement: 4× the nodes halves h and quarters the defect
    assert!(facet_defects[1] < 0.4 * facet_defects[0], "{facet_defects:?}");
}

#[test]
fn no_support_crosses_the_dimple() {
    for shape in [EvansFung::paper(), EvansFung::physiological()] {
        let m = cell(shape, 0.2, 1743);
        let r0 = shape.radius;
        let mut checked = 0;
        let mut crossing_without_filter = 0;
        for i in 0..m.len() {
            let x = m.nodes[i];
            if (x.x * x.x + x.y * x.y).sqrt() > 0.5 * r0 {
                continue;
            }
            checked += 1;
            for j in m.neighbours(i) {
                assert!(
                    x.z * m.nodes[j].z > 0.0,
                    "node {i} at {x:?} has neighbour {j} at {:?} on the other face",
                    m.nodes[j]
                );
            }
            // the test can fail: plain Euclidean supports do reach the other face
            crossing_without_filter +=
                m.rk.covering(&x).iter().filter(|&&j| x.z * m.nodes[j].z < 0.0).count();
        }
        assert!(checked > 50);
        assert!(crossing_without_filter > 0, "supports never reach across: the dimple test would be vacuous");
        println!(
            "R0 = {r0}: {checked} dimple nodes, {crossing_without_filter} cross-dimple pairs removed by the filter"
        );
    }
}

#[test]
fn outer_surface_is_closed_with_outward_normals() {
    let m = cell(EvansFung::paper(), 0.2, 1743);
    let s = &m.surface;
    assert!(s.edge_valences().values().all(|&v| v == 2));
    let (normals, areas) = m.surface_normals_and_areas(&s.vertices).unwrap();
    assert!(m.surface_normals_and_areas(&s.vertices[1..]).is_err());
    assert!((areas.iter().sum::<f64>() - m.outer_area()).abs() < 1e-9 * m.outer_area());
    for (j, n) in normals.iter().enumerate() {
        assert!(n.dot(&s.normals[j]) > 0.9, "vertex {j}: discrete normal {n:?} vs exact {:?}", s.normals[j]);
    }
    // the surface interpolation reproduces the reference outer surface (linear reproduction)
    let table = m.surface_shapes().unwrap();
    let pos = table.interpolate(&m.nodes.iter().map(|p| p.coords).collect::<Vec<_>>()).unwrap();
    assert!(table.interpolate(&[]).is_err());
    for (j, p) in pos.iter().enumerate() {
        assert!((p - s.vertices[j].coords).norm() < 1e-9, "vertex {j}");
    }
}

/// The vertex areas' derivative is their central difference along a smooth displacement.
#[test]
fn vertex_area_derivative_matches_finite_differences() {
    let m = cell(EvansFung::paper(), 0.2, 900);
    let x = &m.surface.vertices;
    let d: Vec<Vector3<f64>> =
        x.iter().map(|p| Vector3::new((2.0 * p.y).sin(), p.x * p.z, (1.3 * p.x).cos())).collect();
    let da = m.surface_area_derivative(x, &d).unwrap();
    assert!(m.surface_area_derivative(x, &d[1..]).is_err());
    let h = 1e-6;
    let areas = |s: f64| {
        let moved: Vec<Point3<f64>> = x.iter().zip(&d).map(|(p, v)| p + s * v).collect();
        m.surface_normals_and_areas(&moved).unwrap().1
    };
    let (ap, am) = (areas(h), areas(-h));
    let scale = da.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(scale > 0.0);
    for (j, v) in da.iter().enumerate() {
        let fd = (ap[j] - am[j]) / (2.0 * h);
        assert!((fd - v).abs() < 1e-6 * scale, "vertex {j}: {v} vs finite difference {fd}");
    }
}

#[test]
fn shell_integration_cells_are_closed_and_scni_is_consistent() {
    let m = cell(EvansFung::paper(), 0.2, 900);
    let vmax = m.volumes.iter().cloned().fold(0.0, f64::max);
    for d in m.faces.closure_defects() {
        assert!(d.norm() < 1e-12 * vmax.cbrt().powi(2) * 100.0, "{d:?}");
    }
    let g = m.smoothed_gradients().unwrap();
    for l in 0..g.len() {
        let (idx, b) = g.cell(l);
        let mut sum = nalgebra::Vector3::zeros();
        let mut xb = Matrix3::zeros();
        for (&i, bi) in idx.iter().zip(b) {
            sum += bi;
            xb += m.nodes[i].coords * bi.transpose();
        }
        assert!(sum.norm() < 1e-8, "cell {l}: Σ b = {sum:?}");
        assert!((xb - Matrix3::identity()).norm() < 1e-8, "cell {l}: Σ x ⊗ b = {xb}");
    }
}

#[test]
fn bad_parameters_are_named_errors() {
    let e = Membrane::new(MembraneParams { thickness: 0.6, ..Default::default() }).unwrap_err();
    assert!(e.to_string().contains("thickness"), "{e}");
    let e = Membrane::new(MembraneParams { layers: 1, ..Default::default() }).unwrap_err();
    assert!(e.to_string().contains("layers"), "{e}");
}

#[test]
fn membrane_solid_has_zero_net_force_and_moment_and_passes_the_affine_patch_test() {
    use ifem_rkpm::material::{Material, MooneyRivlin, Stiffness};
    use ifem_rkpm::solid::Parallelism;
    use nalgebra::{Point3, Rotation3, Vector3};
    let m = cell(EvansFung::paper(), 0.2, 600);
    let solid = m.solid().unwrap();
    let mat = MooneyRivlin::preset(Stiffness::Normal);
    // affine: uniform F = A in every integration cell
    let a = Matrix3::new(1.08, 0.05, 0.0, -0.02, 0.95, 0.03, 0.01, 0.0, 1.02);
    let xa: Vec<Point3<f64>> = solid.reference().iter().map(|p| Point3::from(a * p.coords)).collect();
    for l in 0..solid.n_cells() {
        assert!((solid.deformation_gradient(&xa, l) - a).norm() < 1e-9, "cell {l}");
    }
    let pa = solid.stresses(&mat, &xa, Parallelism::Rayon).unwrap();
    assert!(pa.iter().all(|p| (p - mat.stress(&a)).norm() < 1e-8 * mat.stress(&a).norm()));
    // a large non-affine deformation: rotation + bending + wiggle
    let r = Rotation3::from_euler_angles(0.4, -0.7, 1.9);
    let x: Vec<Point3<f64>> = solid
        .reference()
        .iter()
        .map(|p| {
            let q = p.coords;
            Point3::from(r * (q + Vector3::new(0.02 * q.y * q.y, 0.1 * (q.x).sin(), 0.03 * q.x * q.y)))
        })
        .collect();
    let f = solid.internal_force(&mat, &x, Parallelism::Rayon).unwrap();
    let scale: f64 = f.iter().map(|v| v.norm()).sum();
    let net: Vector3<f64> = f.iter().sum();
    let moment: Vector3<f64> = x.iter().zip(&f).map(|(p, v)| p.coords.cross(v)).sum();
    assert!(scale > 0.0);
    assert!(net.norm() < 1e-11 * scale, "net force {net:?} vs {scale}");
    assert!(moment.norm() < 1e-11 * scale * 6.0, "net moment {moment:?}");
}
