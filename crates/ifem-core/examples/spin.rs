//! Spin of a centred stiff sphere against mesh and box size (development aid).
use ifem_core::cells::{CellModel, Placement};
use ifem_core::coupling::{CellSpec, ShearBox, ShearSimulation, StepOptions};
use ifem_fluid::SolverOptions;
use ifem_rkpm::cell::{EvansFung, MembraneParams};
use ifem_rkpm::material::{MooneyRivlin, Stiffness};
use std::sync::Arc;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let l: f64 = a[1].parse().unwrap();
    let n: usize = a[2].parse().unwrap();
    let r0: f64 = a[3].parse().unwrap();
    let model = Arc::new(
        CellModel::new(MembraneParams {
            shape: EvansFung { radius: r0, coefficients: [2.0, 0.0, 0.0] },
            target_nodes: 500,
            ..Default::default()
        })
        .unwrap(),
    );
    let pl = vec![Placement::new([0.5 * l, 0.0, 0.0], [0.0, 0.0, 1.0]).unwrap()];
    let spec = CellSpec {
        model,
        material: MooneyRivlin::preset(Stiffness::Hardened),
        placements: pl,
        elasticity: true,
        buoyancy: 0.0,
    };
    let sh = ShearBox {
        size: [l, l, l],
        elements: [n, n, n],
        band_half_width: 0.0,
        band_ratio: 1.0,
        shear_rate: 1.0,
        viscosity: 1e-3,
    };
    let mut s = ShearSimulation::new(
        sh,
        Some(spec),
        None,
        StepOptions { dt: 0.01, ..Default::default() },
        &SolverOptions::default(),
    )
    .unwrap();
    for _ in 0..3 {
        let r = s.step().unwrap();
        println!("L={l} n={n} h={:.2} spin={:.4} mu={:.4e}", l / n as f64, r.spins[0][2], r.mu_eff);
    }
}
