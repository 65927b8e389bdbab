//! Probe: a short coupled run, printing cost and stability (development aid).
use std::sync::Arc;
use std::time::Instant;

use ifem_aggregation::{InteractionRange, Morse};
use ifem_core::cells::{CellModel, Placement};
use ifem_core::coupling::{Integrator, ShearBox, ShearSimulation, StepOptions};
use ifem_fluid::SolverOptions;
use ifem_rkpm::cell::MembraneParams;
use ifem_rkpm::material::{MooneyRivlin, Stiffness};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let ne: Vec<usize> =
        a.get(1).map_or("26,16,8".into(), |s| s.clone()).split(',').map(|v| v.parse().unwrap()).collect();
    let nodes: usize = a.get(2).map_or(1743, |s| s.parse().unwrap());
    let dt: f64 = a.get(3).map_or(1e-3, |s| s.parse().unwrap());
    let steps: usize = a.get(4).map_or(5, |s| s.parse().unwrap());
    let explicit = a.get(5).is_some_and(|s| s == "explicit");
    let spacing: f64 = a.get(6).map_or(3.96, |s| s.parse().unwrap());
    let t0 = Instant::now();
    let model =
        Arc::new(CellModel::new(MembraneParams { target_nodes: nodes, ..Default::default() }).unwrap());
    eprintln!("model {} nodes in {:.2} s", model.n_nodes(), t0.elapsed().as_secs_f64());
    let width: f64 = a.get(7).map_or(0.0, |s| s.parse().unwrap());
    let rate: f64 = a.get(8).map_or(1.0, |s| s.parse().unwrap());
    let every: usize = a.get(9).map_or(1, |s| s.parse().unwrap());
    let pl = vec![
        Placement::new([16.0, -0.5 * spacing, 0.0], [0.0, 1.0, 0.0]).unwrap(),
        Placement::new([16.0, 0.5 * spacing, 0.0], [0.0, 1.0, 0.0]).unwrap(),
    ];
    let agg = (width > 0.0).then(|| {
        (InteractionRange::CoarseGrained { width_um: width }.apply(&Morse::paper()).unwrap(), 1.2 * width)
    });
    let shear = ShearBox {
        size: [32.0, 20.0, 10.0],
        elements: [ne[0], ne[1], ne[2]],
        band_half_width: 3.0,
        band_ratio: a.get(10).map_or(1.0, |s| s.parse().unwrap()),
        shear_rate: rate,
        viscosity: 1e-3,
    };
    let opts = StepOptions {
        dt,
        integrator: if explicit { Integrator::Explicit } else { Integrator::SemiImplicit },
        ..Default::default()
    };
    let t1 = Instant::now();
    let mut sim = ShearSimulation::new(
        shear,
        Some(ifem_core::coupling::CellSpec {
            model,
            material: MooneyRivlin::preset(Stiffness::Normal),
            placements: pl,
            elasticity: true,
            buoyancy: 0.0,
        }),
        agg,
        opts,
        &SolverOptions::default(),
    )
    .unwrap();
    eprintln!("setup {:.2} s, {} unknowns", t1.elapsed().as_secs_f64(), sim.flow.disc.dofs.n_free);
    for k in 0..steps {
        let t = Instant::now();
        match sim.step() {
            Ok(r) if k % every == 0 || k + 1 == steps => eprintln!(
                "t={:.4} mu={:.5e} Ead={:.3e} Eel={:.3e} vol={:.6?} c0={:.3?} c1={:.3?} ax0={:.3?} ax1={:.3?} spin0={:.3?} sub={} alpha={:.3} lam={:?} {:.2}s",
                r.time,
                r.mu_eff,
                r.adhesion_energy,
                r.elastic_energy,
                r.relative_volumes,
                r.centers[0],
                r.centers[1],
                r.axes[0],
                r.axes[1],
                r.spins[0][2],
                r.substeps,
                r.stiffening,
                r.stability_number,
                t.elapsed().as_secs_f64()
            ),
            Ok(_) => {}
            Err(e) => {
                eprintln!("error: {e}");
                break;
            }
        }
    }
    eprintln!("{:?}\n{:?}", sim.counters, sim.breakdown);
}
