//! The cells' stiffness `K = −∂F/∂x`, which the implicit elastic step's Newton iteration uses,
//! is the derivative of the forces it linearizes: the elastic shell, the area and volume
//! constraints and the aggregation of eq. (15), whose vertex areas move with the membrane.

use ifem_core::cells::CellSet;
use ifem_core::run::Run;
use ifem_core::scene::Scene;
use ifem_fluid::SolverOptions;
use nalgebra::Vector3;

/// A physiological doublet, rims 0.49 µm apart (the coarse-grained well's minimum), with
/// the coarse-grained Morse aggregation, then dented by a smooth displacement so that the
/// faces in contact are neither flat nor evenly meshed.
fn dented_doublet() -> (Run, CellSet) {
    let text = "[domain]\nsize_um = [24.0, 20.0, 12.0]\nelements = [12, 10, 6]\nband_ratio = 1.0\n\
         [flow]\nshear_rate_per_s = 5.0\nviscosity_pa_s = 1.2e-3\n\
         [time]\ndt_s = 1e-3\nend_s = 1.0\n\
         [cells]\nstiffness = \"physiological\"\nnodes = 400\n\
         [[cells.rouleau]]\ncount = 2\nspacing_um = 2.9\naxis = [0.0, 1.0, 0.0]\ncenter_um = [12.0, 0.0, 0.0]\n\
         [aggregation]\nrange = \"coarse-grained\"\ncoarse_grained_width_um = 1.0\ncutoff_um = 1.2";
    let run = Run::new(Scene::from_toml(text).unwrap(), None, &SolverOptions::default()).unwrap();
    let mut cells = run.sim.cells().unwrap().clone();
    for p in cells.positions.iter_mut().flatten() {
        p.y += 0.04 * (0.9 * p.x).sin() * (0.7 * p.z).cos();
    }
    (run, cells)
}

/// `F(x)`: the elastic and constraint forces where `elastic`, the aggregation where `agg`.
fn forces(run: &Run, cells: &CellSet, elastic: bool, agg: bool) -> Vec<Vector3<f64>> {
    let n = cells.positions.iter().map(Vec::len).sum();
    let (mut f, _) = if elastic { cells.solid_forces().unwrap() } else { (vec![Vector3::zeros(); n], 0.0) };
    if agg {
        cells.add_aggregation(run.sim.aggregation().unwrap(), &mut f).unwrap();
    }
    f
}

#[test]
fn the_stiffness_is_the_derivative_of_the_forces_of_a_doublet_in_contact() {
    let (run, cells) = dented_doublet();
    let n: usize = cells.positions.iter().map(Vec::len).sum();
    let s: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let a = i as f64;
            [(0.37 * a).sin(), (0.71 * a + 1.0).cos(), (1.13 * a).sin()]
        })
        .collect();
    let moved = |eps: f64, elastic: bool| {
        let mut c = cells.clone();
        c.elasticity = elastic;
        for (p, d) in c.positions.iter_mut().flatten().zip(&s) {
            *p += eps * Vector3::from(*d);
        }
        c
    };
    for (part, elastic, agg) in [("elastic", true, false), ("aggregation", false, true), ("all", true, true)]
    {
        let here = moved(0.0, elastic);
        let k = here.stiffness(if agg { run.sim.aggregation() } else { None }).unwrap();
        let ks = here.apply_stiffness(&k, &s).unwrap();
        let eps = 1e-5;
        let (fp, fm) = (
            forces(&run, &moved(eps, elastic), elastic, agg),
            forces(&run, &moved(-eps, elastic), elastic, agg),
        );
        let (mut err, mut norm) = (0.0, 0.0);
        for ((a, b), k) in fp.iter().zip(&fm).zip(&ks) {
            let fd = -(a - b) / (2.0 * eps);
            err += (fd - Vector3::from(*k)).norm_squared();
            norm += fd.norm_squared();
        }
        let rel = (err / norm).sqrt();
        assert!(norm > 0.0, "{part}: no force change");
        // central differences at 1e-5 µm are good to ~1e-8; the aggregation with its areas
        // held fixed is 3 % off here
        assert!(rel < 1e-6, "{part}: |K s + dF| / |dF| = {rel:e}");
    }
}
