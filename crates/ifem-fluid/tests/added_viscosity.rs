//! The element-wise added viscosity in symmetric-gradient form (the implicit solid stiffness of
//! the coupled step): uniform κ in Couette flow gives μ + κ exactly; a layered κ gives the
//! series (harmonic) viscosity of a layered Couette flow; rigid rotations cost nothing.

#![allow(clippy::needless_range_loop)]

use ifem_fluid::assembly::{Pattern, add_symmetric_viscosity};
use ifem_fluid::dofmap::DofMap;
use ifem_fluid::observables::couette_effective_viscosity;
use ifem_fluid::{BoundaryConditions, BoxMesh, FluidParams, SolverOptions, StokesFlow};

const L: [f64; 3] = [32.0, 20.0, 10.0];
const U0: f64 = 5.0;

fn flow() -> StokesFlow {
    let mesh = BoxMesh::centered(L, [8, 10, 2]).unwrap().build();
    let bc = BoundaryConditions::couette_box(U0, [16.0, 0.0, 0.0]);
    StokesFlow::new(mesh, bc, FluidParams::default(), None, &SolverOptions::default()).unwrap()
}

fn mu_eff(flow: &mut StokesFlow) -> f64 {
    let f = flow.solve(None).unwrap();
    let top = flow.disc.reaction_on(&f, "y+").unwrap();
    let bottom = flow.disc.reaction_on(&f, "y-").unwrap();
    couette_effective_viscosity(top[0], bottom[0], 10.0, L[0] * L[2], U0)
}

#[test]
fn uniform_added_viscosity_adds_to_the_plasma_viscosity() {
    let mut flow = flow();
    let all: Vec<_> = (0..flow.disc.mesh.n_elements()).map(|e| (e, 2e-3)).collect();
    flow.set_added_viscosity(&all).unwrap();
    let mu = mu_eff(&mut flow);
    assert!((mu / 3e-3 - 1.0).abs() < 1e-9, "mu_eff = {mu}");
    // and back to plasma
    flow.set_added_viscosity(&[]).unwrap();
    let mu = mu_eff(&mut flow);
    assert!((mu / 1e-3 - 1.0).abs() < 1e-9, "mu_eff = {mu}");
}

#[test]
fn layered_added_viscosity_gives_the_series_viscosity() {
    // elements of the middle y-layers (|y| < 4 µm, 4 of 10 layers) get κ = 9e-3: layered Couette,
    // H / μ_eff = Σ h_k / μ_k
    let mut flow = flow();
    let mesh = &flow.disc.mesh;
    let layer: Vec<_> = (0..mesh.n_elements())
        .filter(|&e| {
            let yc: f64 = mesh.element(e).iter().map(|&n| mesh.nodes[n][1]).sum::<f64>() / 8.0;
            yc.abs() < 4.0
        })
        .map(|e| (e, 9e-3))
        .collect();
    flow.set_added_viscosity(&layer).unwrap();
    let mu = mu_eff(&mut flow);
    let exact = 20.0 / (12.0 / 1e-3 + 8.0 / 1e-2);
    assert!((mu / exact - 1.0).abs() < 1e-9, "mu_eff = {mu}, series {exact}");
}

#[test]
fn rigid_motions_cost_nothing() {
    let mesh = BoxMesh::centered([4.0, 4.0, 4.0], [3, 3, 3]).unwrap().build();
    // no velocity conditions (one face traction-free): every velocity unknown is free
    let bc = BoundaryConditions { traction_free: vec!["y-".into()], ..Default::default() };
    let dofs = DofMap::new(&mesh, &bc).unwrap();
    let (pattern, mut m) = Pattern::new(&mesh, &dofs);
    let mut r =
        ifem_fluid::assembly::Residual { r_free: vec![0.0; dofs.n_free], r_fixed: vec![0.0; dofs.n_fixed()] };
    let all: Vec<_> = (0..mesh.n_elements()).map(|e| (e, 1.0)).collect();
    add_symmetric_viscosity(&mesh, &dofs, &pattern, &all, &mut m, &mut r);
    let omega = [0.3, -0.7, 1.1];
    let mut x = vec![0.0; dofs.n_free];
    for (n, p) in mesh.nodes.iter().enumerate() {
        let v = [
            1.0 + omega[1] * p[2] - omega[2] * p[1],
            -2.0 + omega[2] * p[0] - omega[0] * p[2],
            0.5 + omega[0] * p[1] - omega[1] * p[0],
        ];
        for c in 0..3 {
            if let ifem_fluid::dofmap::Dof::Free(i) = dofs.dof(n, c) {
                x[i] = v[c];
            }
        }
    }
    let mut y = vec![0.0; dofs.n_free];
    ifem_linalg::spmv(&m.k_ff, &x, &mut y).unwrap();
    let norm = y.iter().map(|v| v * v).sum::<f64>().sqrt();
    assert!(norm < 1e-12, "rigid motion residual {norm}");
    // a pure shear is not free
    let mut s = vec![0.0; dofs.n_free];
    for (n, p) in mesh.nodes.iter().enumerate() {
        if let ifem_fluid::dofmap::Dof::Free(i) = dofs.dof(n, 0) {
            s[i] = p[1];
        }
    }
    ifem_linalg::spmv(&m.k_ff, &s, &mut y).unwrap();
    let energy: f64 = s.iter().zip(&y).map(|(a, b)| a * b).sum();
    assert!((energy / 64.0 - 1.0).abs() < 1e-9, "shear energy {energy}, expected κ γ̇² V = 64");
}

#[test]
fn deflation_is_exact_on_its_coarse_space() {
    // P_def (K Z y) = Z y whatever the inner preconditioner: here a zero one
    use ifem_fluid::deflation::{Deflation, RigidGroup};
    let mut flow = flow();
    let mesh = &flow.disc.mesh;
    let inner: Vec<usize> = (0..mesh.n_nodes()).filter(|&n| mesh.nodes[n][1].abs() < 5.0).collect();
    let kappa: Vec<_> = (0..mesh.n_elements()).map(|e| (e, 1e3)).collect();
    let group = RigidGroup {
        positions: inner.iter().map(|&n| mesh.nodes[n]).collect(),
        nodes: inner.iter().map(|&n| flow.disc.dofs.master[n]).collect(),
    };
    flow.set_added_viscosity(&kappa).unwrap();
    let k = flow.operator().clone();
    let mut g = group.clone();
    // masters only, once each (periodic slaves map onto masters)
    let mut seen = std::collections::HashSet::new();
    let keep: Vec<bool> = g.nodes.iter().map(|n| seen.insert(*n)).collect();
    g.nodes = g.nodes.iter().zip(&keep).filter(|(_, k)| **k).map(|(n, _)| *n).collect();
    g.positions = g.positions.iter().zip(&keep).filter(|(_, k)| **k).map(|(p, _)| *p).collect();
    let d = Deflation::new(&k, &flow.disc.dofs, &[g.clone()]).unwrap().expect("coarse space");
    assert_eq!(d.len(), 6);
    // a rigid rotation about z of the group's nodes, y = e_6
    let mut zy = vec![0.0; k.rows()];
    let c: [f64; 3] = {
        let m = g.positions.len() as f64;
        let mut c = [0.0; 3];
        for p in &g.positions {
            for a in 0..3 {
                c[a] += p[a] / m;
            }
        }
        c
    };
    for (&n, p) in g.nodes.iter().zip(&g.positions) {
        let v = [-(p[1] - c[1]), p[0] - c[0], 0.0];
        for comp in 0..3 {
            if let ifem_fluid::dofmap::Dof::Free(i) = flow.disc.dofs.dof(n, comp) {
                zy[i] = v[comp];
            }
        }
    }
    let mut r = vec![0.0; k.rows()];
    ifem_linalg::spmv(&k, &zy, &mut r).unwrap();
    let mut z = vec![0.0; k.rows()];
    d.apply(&r, &mut z, |_, out| out.fill(0.0));
    let err = z.iter().zip(&zy).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt();
    let norm = zy.iter().map(|a| a * a).sum::<f64>().sqrt();
    assert!(err < 1e-8 * norm, "coarse correction error {err} (norm {norm})");
}
