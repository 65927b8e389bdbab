//! The cytoplasm's own viscosity (`cells.viscosity_ratio`, λ = µ_in/µ): a capsule's inside
//! resists its deformation in proportion to λ, so from rest, within the membrane's relaxation
//! time, it deforms faster the smaller λ is; a contrast set again only once its region has moved
//! by a share of its weight deforms it as one set every step; and the ratio is refused where it
//! cannot act.

use nalgebra::Point3;

use ifem_core::CoreError;
use ifem_core::cells::{CellSpec, Placement};
use ifem_core::coupling::{ShearBox, Simulation, StepOptions, StiffeningForm};
use ifem_fluid::SolverOptions;
use ifem_rkpm::cell::{EvansFung, PhysiologicalCell};

/// The physiological shell on a sphere of R0 = 3.91 µm (only the volume constrained), 400
/// particles, at the centre of a 24 × 16 × 12 µm box on 16 × 12 × 8 elements, in shear at 1 1/s
/// in a fluid of 0.12 Pa·s: Ca = µγ̇a/G_s = 0.089, relaxation time µa/G_s ≈ 0.09 s.
fn capsule(lambda: f64, form: StiffeningForm) -> Result<Simulation, CoreError> {
    capsule_with(lambda, StepOptions { dt: 0.01, form, ..Default::default() })
}

fn capsule_with(lambda: f64, opts: StepOptions) -> Result<Simulation, CoreError> {
    capsule_in(lambda, 0.0, (1.0, 0.12), opts)
}

/// The capsule at height `y` (µm) in shear at `(γ̇ (1/s), µ (Pa·s))`.
fn capsule_in(
    lambda: f64,
    y: f64,
    (shear_rate, viscosity): (f64, f64),
    opts: StepOptions,
) -> Result<Simulation, CoreError> {
    let cell = PhysiologicalCell { shape: EvansFung::sphere(3.91)?, area_modulus: 0.0, ..Default::default() };
    let placement = Placement::new([12.0, y, 0.0], [0.0, 0.0, 1.0])?;
    let mut spec = CellSpec::physiological(&cell, 400, vec![placement])?;
    spec.viscosity_ratio = lambda;
    let geometry = ShearBox {
        size: [24.0, 16.0, 12.0],
        elements: [16, 12, 8],
        band_half_width: 0.0,
        band_ratio: 1.0,
        shear_rate,
        viscosity,
    };
    Simulation::new(geometry, Some(spec), None, opts, &SolverOptions::default())
}

fn taylor(sim: &Simulation) -> f64 {
    let cells = sim.cells().unwrap();
    let x: &[Point3<f64>] = &cells.positions[0];
    cells.model.taylor_deformation(x).0
}

#[test]
fn a_capsule_deforms_the_slower_the_more_viscous_its_inside() {
    let run = |lambda: f64| {
        let opts = StepOptions {
            dt: 0.01,
            form: StiffeningForm::ImplicitElastic,
            contrast_lag: 0.0,
            ..Default::default()
        };
        let mut sim = capsule_with(lambda, opts).unwrap();
        for _ in 0..3 {
            sim.step().unwrap();
        }
        let c = sim.counters;
        eprintln!(
            "λ = {lambda}: D = {:.5}, solves {}, factorizations {}",
            taylor(&sim),
            c.fluid_solves,
            c.factorizations
        );
        (taylor(&sim), c.factorizations)
    };
    let (low, high) = (run(0.2), run(5.0));
    let (one, once) = run(1.0);
    assert_eq!(once, 1, "λ = 1: the plain operator, factored once");
    assert!(low.1 == 4 && high.1 == 4, "λ ≠ 1 without a lag: refactored each of the 3 steps");
    // within a third of the relaxation time, D grows like t/(τ(λ)): the contrast must show
    assert!(low.0 > 1.05 * one && one > 1.05 * high.0, "D: λ 0.2 {}, 1 {one}, 5 {}", low.0, high.0);
}

#[test]
fn a_viscosity_ratio_is_refused_where_it_cannot_act() {
    for (lambda, form) in [(0.0, StiffeningForm::ImplicitElastic), (5.0, StiffeningForm::RigidCells)] {
        match capsule(lambda, form) {
            Err(CoreError::Invalid { field, .. }) => assert_eq!(field, "cells.viscosity_ratio"),
            Err(e) => panic!("λ = {lambda}: {e}"),
            Ok(_) => panic!("λ = {lambda} accepted"),
        }
    }
}

/// The capsule of [`capsule`] at y = 0.3 µm, sheared at 10 1/s in 0.012 Pa·s (the same Ca), so
/// that it drifts along x by ~0.035 µm a step of 10 ms (a share ~0.05 of its contrast's weight,
/// 2·A/V = 1.5/µm): its cytoplasm's region moves with it.
fn drifting_capsule(lag: f64) -> Simulation {
    let opts = StepOptions {
        dt: 0.01,
        form: StiffeningForm::ImplicitElastic,
        contrast_lag: lag,
        ..Default::default()
    };
    capsule_in(0.2, 0.3, (10.0, 0.012), opts).unwrap()
}

#[test]
fn a_lagged_contrast_deforms_the_capsule_as_one_set_every_step() {
    const STEPS: usize = 10;
    let run = |lag: f64| {
        let mut sim = drifting_capsule(lag);
        for _ in 0..STEPS {
            sim.step().unwrap();
        }
        let x = sim.cells().unwrap().model.center(&sim.cells().unwrap().positions[0]);
        eprintln!(
            "lag {lag}: D = {:.6}, x = {:.3}, factorizations {}",
            taylor(&sim),
            x.x,
            sim.counters.factorizations
        );
        (taylor(&sim), sim.counters.factorizations)
    };
    let (exact, every) = run(0.0);
    let (lagged, fewer) = run(0.05);
    let (never, once) = run(1e9);
    assert_eq!(
        (every, once),
        (STEPS + 1, 2),
        "every step; once (the plain operator, then the first contrast)"
    );
    assert!(fewer < every, "{fewer} factorizations");
    let (lag_error, never_error) = ((lagged / exact - 1.0).abs(), (never / exact - 1.0).abs());
    // measured (2026-12-24): 5 factorizations, D 2.6e-4 off; never set again, 5.2e-3 off
    assert!(
        lag_error < 1e-3 && lag_error < 0.1 * never_error,
        "D: every step {exact}, lag 0.05 {lagged}, never {never}"
    );
}
