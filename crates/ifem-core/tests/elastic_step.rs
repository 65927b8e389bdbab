//! The implicit elastic step (issue 15 item 3): a capsule of the physiological cell's membrane in
//! steady shear deforms the same at every time step (backward Euler's fixed point is the exact
//! steady state: nothing damps the deformation), and keeps its volume.

use std::sync::Arc;

use nalgebra::Point3;

use ifem_core::cells::{CellModel, CellSpec, Placement};
use ifem_core::coupling::{ShearBox, Simulation, StepOptions, StiffeningForm};
use ifem_fluid::SolverOptions;
use ifem_rkpm::cell::{EvansFung, PhysiologicalCell};

/// A capsule: the physiological shell on a sphere of R0 = 3.91 µm, only the volume constrained.
fn capsule() -> PhysiologicalCell {
    PhysiologicalCell {
        shape: EvansFung::sphere(3.91).unwrap(),
        area_modulus: 0.0,
        ..PhysiologicalCell::default()
    }
}

fn taylor(model: &CellModel, x: &[Point3<f64>]) -> f64 {
    model.taylor_deformation(x).0
}

/// What a run measured: D averaged over its time (trapezoid rule over the step ends, the start
/// included, so that a run of 5 steps and one of 500 average the same function), the largest |V/V0 − 1|, the most Newton
/// iterations of a step, and the Stokes solves per step.
#[derive(Debug)]
struct Measured {
    deformation: f64,
    volume_change: f64,
    max_newton: usize,
    solves_per_step: f64,
}

/// The capsule of `nodes` particles at the box centre, axis along the vorticity, in shear at
/// 10 1/s in plasma (1.2 mPa·s; Ca = μγ̇a/G_s = 8.9e-3) with step `dt`.
fn capsule_in_shear(dt: f64, nodes: usize) -> (Simulation, Arc<CellModel>) {
    capsule_on_mesh(dt, nodes, [16, 12, 8])
}

fn capsule_on_mesh(dt: f64, nodes: usize, elements: [usize; 3]) -> (Simulation, Arc<CellModel>) {
    capsule_in_box(dt, nodes, [24.0, 16.0, 12.0], elements)
}

fn capsule_in_box(
    dt: f64,
    nodes: usize,
    size: [f64; 3],
    elements: [usize; 3],
) -> (Simulation, Arc<CellModel>) {
    capsule_with(dt, nodes, size, elements, false)
}

fn capsule_with(
    dt: f64,
    nodes: usize,
    size: [f64; 3],
    elements: [usize; 3],
    elastic_preconditioner: bool,
) -> (Simulation, Arc<CellModel>) {
    let placement = Placement::new([0.5 * size[0], 0.0, 0.0], [0.0, 0.0, 1.0]).unwrap();
    let spec = CellSpec::physiological(&capsule(), nodes, vec![placement]).unwrap();
    let model = spec.model.clone();
    let geometry = ShearBox {
        size,
        elements,
        band_half_width: 0.0,
        band_ratio: 1.0,
        shear_rate: 10.0,
        viscosity: 1.2e-3,
    };
    let opts = StepOptions {
        dt,
        form: StiffeningForm::ImplicitElastic,
        elastic_preconditioner,
        ..Default::default()
    };
    (Simulation::new(geometry, Some(spec), None, opts, &SolverOptions::default()).unwrap(), model)
}

/// The preconditioner (`elastic_precond`) changes the cost, not the answer: five steps of 10 ms
/// from rest with and without it end at the same D (Newton's tolerance, not GMRES's, sets the
/// answer) with fewer GMRES iterations (237 against 417 with the Eisenstat–Walker tolerances,
/// 2026-12-20).
#[test]
fn the_preconditioner_changes_the_cost_not_the_answer() {
    let run = |pre: bool| {
        let (mut sim, model) = capsule_with(1e-2, 400, [24.0, 16.0, 12.0], [16, 12, 8], pre);
        for _ in 0..5 {
            sim.step().unwrap();
        }
        (taylor(&model, &sim.cells().unwrap().positions[0]), sim.counters)
    };
    let ((d_plain, plain), (d_pre, pre)) = (run(false), run(true));
    eprintln!("D {d_plain} / {d_pre}; GMRES {} / {}", plain.krylov_iterations, pre.krylov_iterations);
    assert!(d_plain > 0.003, "the capsule deforms: D = {d_plain}");
    assert!((d_pre / d_plain - 1.0).abs() < 1e-4, "D {d_plain} without, {d_pre} with");
    assert_eq!(plain.preconditioner_builds, 0);
    assert!(pre.preconditioner_builds >= 1);
    assert!(
        3 * pre.krylov_iterations < 2 * plain.krylov_iterations,
        "GMRES {} with, {} without",
        pre.krylov_iterations,
        plain.krylov_iterations
    );
}

/// Runs `sim` for `duration` (s) and measures it.
fn measure(sim: &mut Simulation, model: &CellModel, duration: f64) -> Measured {
    let dt = sim.options.dt;
    let steps = (duration / dt).round() as usize;
    let d0 = taylor(model, &sim.cells().unwrap().positions[0]);
    let (mut sum, mut volume_change, mut max_newton) = (0.5 * d0, 0.0f64, 0);
    let solves0 = sim.counters.fluid_solves;
    for k in 0..steps {
        let r = sim.step().unwrap();
        volume_change = volume_change.max((r.relative_volumes[0] - 1.0).abs());
        let e = sim.last_elastic().unwrap();
        max_newton = max_newton.max(e.newton);
        let d = taylor(model, &sim.cells().unwrap().positions[0]);
        sum += if k + 1 == steps { 0.5 * d } else { d };
        if std::env::var_os("IFEM_TRACE").is_some() {
            eprintln!(
                "dt {dt} step {k}: D = {d:.5}, |V/V0 - 1| = {volume_change:.1e}, newton {}, krylov {}, |R| {:.2e}",
                e.newton, e.krylov, e.residual
            );
        }
    }
    Measured {
        deformation: sum / steps as f64,
        volume_change,
        max_newton,
        solves_per_step: (sim.counters.fluid_solves - solves0) as f64 / steps as f64,
    }
}

/// The steady deformation of the test: one spin-up of 0.1 s at dt = 1 ms (about 20
/// relaxation times μa/G_s = 0.9 ms × 5), then 0.05 s at each step from that state. D oscillates
/// by about ±1.5 % with the particle pattern as the membrane tank-treads; averaging over the
/// window makes the comparison one of the step's fixed point.
#[test]
fn a_capsule_deforms_the_same_at_every_time_step() {
    let nodes = 400;
    let (mut spin_up, model) = capsule_in_shear(1e-3, nodes);
    measure(&mut spin_up, &model, 0.1);
    let state = spin_up.state();
    let runs: Vec<Measured> = [1e-2, 1e-3, 1e-4]
        .iter()
        .map(|&dt| {
            let (mut sim, model) = capsule_in_shear(dt, nodes);
            sim.restore(&state).unwrap();
            measure(&mut sim, &model, 0.05)
        })
        .collect();
    eprintln!("{runs:#?}");
    let reference = runs[2].deformation;
    // a rigid tie or element viscosity would damp D at dt = 1e-2 by far more than this
    assert!(reference > 0.005, "the capsule deforms: D = {reference}");
    for r in &runs {
        assert!((r.deformation / reference - 1.0).abs() < 0.01, "{r:?} against D = {reference}");
        assert!(r.volume_change < 1e-4, "{r:?}");
        assert!(r.max_newton <= 8 && r.solves_per_step < 150.0, "{r:?}");
    }
}

#[test]
#[ignore]
fn explore() {
    let dt: f64 = std::env::var("DT").unwrap().parse().unwrap();
    let until: f64 = std::env::var("UNTIL").unwrap().parse().unwrap();
    let nodes: usize = std::env::var("NODES").unwrap().parse().unwrap();
    let t0 = std::time::Instant::now();
    let e: Vec<usize> = std::env::var("ELEMENTS").unwrap().split(',').map(|v| v.parse().unwrap()).collect();
    let b: Vec<f64> = std::env::var("SIZE").unwrap().split(',').map(|v| v.parse().unwrap()).collect();
    let (mut sim, model) = capsule_in_box(dt, nodes, [b[0], b[1], b[2]], [e[0], e[1], e[2]]);
    let r = measure(&mut sim, &model, until);
    eprintln!("{r:?} in {:.1} s; {:?}", t0.elapsed().as_secs_f64(), sim.breakdown);
}
