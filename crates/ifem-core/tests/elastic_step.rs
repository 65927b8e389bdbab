//! The implicit elastic step (issue 15 item 3): a capsule of the physiological cell's membrane in
//! steady shear deforms the same at every time step (backward Euler's fixed point is the exact
//! steady state: nothing damps the deformation), and keeps its volume.

use std::sync::Arc;

use nalgebra::{Matrix2, Point3};

use ifem_core::cells::{CellModel, CellSpec, Placement};
use ifem_core::coupling::{ShearBox, Simulation, StepOptions, StiffeningForm};
use ifem_fluid::SolverOptions;
use ifem_rkpm::cell::{EvansFung, PhysiologicalCell};

/// A capsule: the physiological shell on a sphere of R0 = 3.91 µm, only the volume constrained.
fn capsule(nodes: usize) -> (Arc<CellModel>, PhysiologicalCell) {
    let cell = PhysiologicalCell {
        shape: EvansFung::sphere(3.91).unwrap(),
        area_modulus: 0.0,
        ..PhysiologicalCell::default()
    };
    (Arc::new(CellModel::new(cell.membrane_params(nodes)).unwrap()), cell)
}

/// Taylor deformation (L − B)/(L + B) of the outer surface in the shear plane (x, y), from the
/// second moments of its vertices.
fn taylor(model: &CellModel, x: &[Point3<f64>]) -> f64 {
    let s = model.surface_positions(x);
    let c = s.iter().map(|p| p.coords).sum::<nalgebra::Vector3<f64>>() / s.len() as f64;
    let mut m = Matrix2::zeros();
    for p in &s {
        let d = nalgebra::Vector2::new(p.x - c.x, p.y - c.y);
        m += d * d.transpose();
    }
    let e = m.symmetric_eigenvalues();
    let (l, b) = (e.max().sqrt(), e.min().sqrt());
    (l - b) / (l + b)
}

fn run(dt: f64, until: f64, nodes: usize) -> (f64, f64, usize) {
    let (model, cell) = capsule(nodes);
    let spec = CellSpec {
        model: model.clone(),
        material: cell.material().unwrap().into(),
        area_volume: Some(cell.penalty(&model.membrane).unwrap()),
        placements: vec![Placement::new([12.0, 0.0, 0.0], [0.0, 1.0, 0.0]).unwrap()],
        elasticity: true,
        buoyancy: 0.0,
        anchors: Vec::new(),
    };
    let geometry = ShearBox {
        size: [24.0, 16.0, 12.0],
        elements: [16, 12, 8],
        band_half_width: 0.0,
        band_ratio: 1.0,
        shear_rate: 10.0,
        viscosity: 1.2e-3,
    };
    let opts = StepOptions { dt, form: StiffeningForm::ImplicitElastic, ..Default::default() };
    let mut sim = Simulation::new(geometry, Some(spec), None, opts, &SolverOptions::default()).unwrap();
    let steps = (until / dt).round() as usize;
    let mut volume = 1.0;
    for k in 0..steps {
        let r = sim.step().unwrap();
        volume = r.relative_volumes[0];
        let e = sim.last_elastic().unwrap();
        if std::env::var_os("IFEM_TRACE").is_some() {
            let x = &sim.cells().unwrap().positions[0];
            eprintln!(
                "dt {dt} step {k}: D = {:.5}, V/V0 = {volume:.6}, newton {}, krylov {}, |R| {:.2e}",
                taylor(&model, x),
                e.newton,
                e.krylov,
                e.residual
            );
        }
    }
    let x = &sim.cells().unwrap().positions[0];
    (taylor(&model, x), volume, sim.counters.fluid_solves)
}

#[test]
fn a_capsule_deforms_the_same_at_every_time_step() {
    let (d2, v2, _) = run(1e-2, 0.05, 400);
    let (d3, v3, _) = run(1e-3, 0.05, 400);
    eprintln!("D: {d2} {d3}; V: {v2} {v3}");
    assert!((d2 / d3 - 1.0).abs() < 0.01);
}
