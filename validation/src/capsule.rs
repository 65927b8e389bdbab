//! A spherical capsule of the physiological cell's membrane in simple shear at a small
//! capillary number (issue 15 item 4), held by the implicit elastic step: its Taylor deformation
//! and inclination against small-deformation theory, with the observed convergence in the fluid
//! mesh.
//!
//! Theory (Barthès-Biesel & Rallison 1981, a Hookean membrane of surface Poisson ratio ν_s; the
//! leading order does not depend on the membrane law or the viscosity ratio):
//! D = (5/4) (2 + ν_s)/(1 + ν_s) Ca, Ca = μγ̇a/G_s (25/12 Ca for ν_s = 1/2), and the long axis at
//! 45° to the flow as Ca → 0. A thin plane-stress shell of a 3D material of Poisson ratio ν has
//! ν_s = ν (0.4 here). The shell's bending (κ/(G_s a²) = 2.3e-3) changes D by far less than the
//! tolerance.
//!
//! Set-up: R0 = 3.91 µm, the preset's shell (G_s = 5.3 µN/m, t = 0.32 µm, ν = 0.4, Yeoh C3/C1 =
//! 0.2), only the volume constrained (a sphere of fixed area and volume cannot deform), 1000
//! particles; γ̇ = 10 1/s, μ = 1.2 mPa·s (Ca = 8.85e-3); a 24 µm cube (walls at ±3.07 a, periodic
//! images 6.1 a apart) on n³ elements; dt = 10 ms (the step's fixed point does not depend on dt:
//! `crates/ifem-core/tests/elastic_step.rs`), 8 steps, D and θ averaged over the last 3.

use std::f64::consts::PI;

use anyhow::Result;
use ifem_core::cells::{CellSpec, Placement};
use ifem_core::coupling::{ShearBox, Simulation, StepOptions, StiffeningForm};
use ifem_fluid::SolverOptions;
use ifem_rkpm::cell::{EvansFung, PhysiologicalCell};

use crate::Case;

/// Box edge (µm).
const BOX: f64 = 24.0;
/// Shear rate (1/s) and plasma viscosity (Pa·s).
const RATE: f64 = 10.0;
const VISCOSITY: f64 = 1.2e-3;
/// Particles of the capsule.
const NODES: usize = 1000;

/// One mesh's measurement.
#[derive(Debug, Clone, Copy)]
struct Point {
    elements: usize,
    deformation: f64,
    inclination_deg: f64,
    seconds: f64,
    solves: usize,
}

fn capsule() -> Result<PhysiologicalCell> {
    Ok(PhysiologicalCell {
        shape: EvansFung::sphere(3.91)?,
        area_modulus: 0.0,
        ..PhysiologicalCell::default()
    })
}

fn measure(elements: usize) -> Result<Point> {
    let t0 = std::time::Instant::now();
    let placement = Placement::new([0.5 * BOX, 0.0, 0.0], [0.0, 0.0, 1.0])?;
    let spec = CellSpec::physiological(&capsule()?, NODES, vec![placement])?;
    let model = spec.model.clone();
    let geometry = ShearBox {
        size: [BOX; 3],
        elements: [elements; 3],
        band_half_width: 0.0,
        band_ratio: 1.0,
        shear_rate: RATE,
        viscosity: VISCOSITY,
    };
    let opts = StepOptions { dt: 0.01, form: StiffeningForm::ImplicitElastic, ..Default::default() };
    let mut sim = Simulation::new(geometry, Some(spec), None, opts, &SolverOptions::default())?;
    let (mut d, mut theta) = (0.0, 0.0);
    for k in 0..8 {
        sim.step()?;
        if k >= 5 {
            let (dk, tk) = model.taylor_deformation(&sim.cells().expect("cells").positions[0]);
            d += dk / 3.0;
            theta += tk / 3.0;
        }
    }
    Ok(Point {
        elements,
        deformation: d,
        inclination_deg: theta * 180.0 / PI,
        seconds: t0.elapsed().as_secs_f64(),
        solves: sim.counters.fluid_solves,
    })
}

/// The cases (full run only: three meshes of 20³–30³ elements, about 10 minutes).
pub fn cases(quick: bool) -> Result<Vec<Case>> {
    if quick {
        return Ok(Vec::new());
    }
    let cell = capsule()?;
    let ca = VISCOSITY * RATE * cell.shape.radius / cell.shear_modulus_2d;
    let nu = cell.poisson;
    let theory = 1.25 * (2.0 + nu) / (1.0 + nu) * ca;
    let points: Vec<Point> = [20, 24, 30].iter().map(|&n| measure(n)).collect::<Result<_>>()?;
    let h: Vec<f64> = points.iter().map(|p| BOX / p.elements as f64).collect();
    let d: Vec<f64> = points.iter().map(|p| p.deformation).collect();
    // observed order from three meshes of unequal ratios: solve (d1 − d2)/(d2 − d3) =
    // (h1^p − h2^p)/(h2^p − h3^p) for p by bisection; Richardson from the two finest
    let ratio = (d[0] - d[1]) / (d[1] - d[2]);
    let f = |p: f64| (h[0].powf(p) - h[1].powf(p)) / (h[1].powf(p) - h[2].powf(p)) - ratio;
    let order = if ratio > 0.0 && f(0.1) * f(30.0) < 0.0 {
        let (mut lo, mut hi) = (0.1, 30.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if f(lo) * f(mid) <= 0.0 { hi = mid } else { lo = mid }
        }
        Some(0.5 * (lo + hi))
    } else {
        None
    };
    let extrapolated = match order {
        Some(p) => d[2] + (d[2] - d[1]) / ((h[1] / h[2]).powf(p) - 1.0),
        None => d[2],
    };
    let rows: Vec<String> = points
        .iter()
        .zip(&h)
        .map(|(p, h)| {
            format!(
                "h = {h:.2} µm: D = {:.5}, θ = {:.2}° ({:.0} s, {} Stokes solves)",
                p.deformation, p.inclination_deg, p.seconds, p.solves
            )
        })
        .collect();
    let detail = format!(
        "capsule R0 = 3.91 µm, physiological shell (G_s = {} µN/m, t = {} µm, ν = {nu}), volume constrained, {NODES} particles; \
         γ̇ = {RATE} 1/s, μ = {VISCOSITY} Pa·s, Ca = {ca:.3e}; {BOX} µm cube; implicit elastic step, dt = 10 ms, 8 steps; {}; \
         observed order {}; parameter set: physiological (not the paper's cells)",
        cell.shear_modulus_2d,
        cell.thickness,
        rows.join("; "),
        order.map_or("none (not monotone)".into(), |p| format!(
            "{p:.2}{}",
            if p > 4.0 { " (far above the scheme's 2: the coarsest mesh is not yet asymptotic)" } else { "" }
        ))
    );
    let rel = extrapolated / theory - 1.0;
    let theta = points[2].inclination_deg;
    Ok(vec![
        Case {
            name: "capsule in shear, Taylor deformation (h → 0)".into(),
            quantity: "D = (L − B)/(L + B), extrapolated in the fluid mesh".into(),
            reference: format!(
                "{theory:.5} = (5/4)(2 + ν_s)/(1 + ν_s) Ca, ν_s = {nu} (Barthès-Biesel & Rallison 1981)"
            ),
            measured: extrapolated,
            tolerance: "±10 % (walls at 3.07 a confine the capsule)".into(),
            pass: rel.abs() <= 0.10 && order.is_some(),
            detail: format!("{detail}; relative deviation {:+.1} %", 100.0 * rel),
        },
        Case {
            name: "capsule in shear, inclination".into(),
            quantity: "θ of the long axis to the flow (°), finest mesh".into(),
            reference: "45° as Ca → 0 (Barthès-Biesel & Rallison 1981)".into(),
            measured: theta,
            tolerance: "±3°".into(),
            pass: (theta - 45.0).abs() <= 3.0,
            detail,
        },
    ])
}
