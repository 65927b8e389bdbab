//! A physiological red cell in simple shear (issue 15 item 4): tumbling at low shear stress,
//! tank-treading (with swinging) at high, and the shear stress of the transition against the
//! published one.
//!
//! Reference: Abkarian, Faivre & Viallat 2007 (PRL 98, 188302): red cells in dextran solutions
//! (suspending viscosity 9–47 mPa·s, so cytoplasm-to-suspension viscosity ratios λ ≈ 0.1–0.7)
//! swing and tank-tread above a shear stress µγ̇ of the order of 0.1 Pa and tumble below it, with a
//! narrow intermittent range between. Here λ = 1 (the immersed cell's inside is the same fluid as
//! its outside) and the membrane has no viscosity; both shift the transition (a larger λ and a
//! membrane viscosity favour tumbling), so the tolerance is a factor 3 around 0.1 Pa, fixed before
//! the run.
//!
//! Set-up: the preset's cell (Evans–Fung, R0 = 3.91 µm, G_s = 5.3 µN/m, global area and volume
//! constraints), 600 particles, its disc axis along the shear gradient y (the disc lying in the
//! flow), in a 24 × 20 × 12 µm box on 16 × 14 × 8 elements; γ̇ = 10 1/s, the viscosity set for each
//! shear stress; implicit elastic step, dt = 2 ms (a strain of 0.02 a step), 20 strain units (one
//! tumble of a rigid disc of the cell's aspect ratio takes about 23).
//!
//! How a run is judged, from the disc's shape and its material: the shape's axis is the shortest
//! axis of the equivalent ellipsoid ([`ifem_core::cells::CellModel::equivalent_ellipsoid`]); the
//! material's axis is the reference disc axis turned by the particles' best rigid rotation
//! ([`ifem_core::cells::CellModel::axis`]). **Tumbling**: the shape turns by more than 135°.
//! **Tank-treading**: over the second half of the run the shape turns by less than 45° while the
//! material turns by more than 90°. Anything else is reported as intermediate.

use std::f64::consts::PI;
use std::path::Path;

use anyhow::Result;
use ifem_core::cells::{CellModel, CellSpec, Placement};
use ifem_core::coupling::{ShearBox, Simulation, StepOptions, StiffeningForm};
use ifem_core::output::plot::{Figure, Series, Style, figure};
use ifem_fluid::SolverOptions;
use ifem_rkpm::cell::PhysiologicalCell;

use crate::Case;

/// Shear rate (1/s); the viscosity is the shear stress over it.
const RATE: f64 = 10.0;
/// The shear stresses run (Pa). The first run (2026-12-20) had 0.01–0.3 Pa and found every
/// cell tumbling; 1 Pa (Ca = 0.74) was added then to look for the transition further up.
const STRESSES: [f64; 5] = [0.01, 0.03, 0.1, 0.3, 1.0];
/// The published transition stress (Pa) and the factor allowed around it.
const REFERENCE: f64 = 0.1;
const FACTOR: f64 = 3.0;
/// Particles of the cell.
const NODES: usize = 600;
/// Box (µm) and elements.
const SIZE: [f64; 3] = [24.0, 20.0, 12.0];
const ELEMENTS: [usize; 3] = [16, 14, 8];
/// Step (s) and strain units run.
const DT: f64 = 2e-3;
const STRAIN: f64 = 20.0;

/// How a cell moved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    Tumbling,
    TankTreading,
    Intermediate,
}

impl Mode {
    fn name(self) -> &'static str {
        match self {
            Mode::Tumbling => "tumbling",
            Mode::TankTreading => "tank-treading",
            Mode::Intermediate => "intermediate",
        }
    }
}

/// One run: the unwrapped angles (rad) in the shear plane against strain.
struct Run {
    stress: f64,
    /// (strain, shape angle, material angle).
    angles: Vec<(f64, f64, f64)>,
    seconds: f64,
    solves_per_step: f64,
    max_volume_drift: f64,
}

/// `a` moved by a multiple of `period` to within half a period of `previous`.
fn unwrap(a: f64, previous: f64, period: f64) -> f64 {
    a - period * ((a - previous) / period).round()
}

/// The shape's angle in the shear plane (its shortest axis; defined modulo π) and the material
/// axis's angle (modulo 2π).
fn angles(model: &CellModel, x: &[nalgebra::Point3<f64>]) -> (f64, f64) {
    let (axes, dirs) = model.equivalent_ellipsoid(x);
    let short = (0..3).min_by(|&a, &b| axes[a].total_cmp(&axes[b])).unwrap_or(0);
    let m = model.axis(x);
    (dirs[(1, short)].atan2(dirs[(0, short)]), m.y.atan2(m.x))
}

fn run(stress: f64) -> Result<Run> {
    let t0 = std::time::Instant::now();
    let placement = Placement::new([0.5 * SIZE[0], 0.0, 0.0], [0.0, 1.0, 0.0])?;
    let spec = CellSpec::physiological(&PhysiologicalCell::default(), NODES, vec![placement])?;
    let model = spec.model.clone();
    let geometry = ShearBox {
        size: SIZE,
        elements: ELEMENTS,
        band_half_width: 0.0,
        band_ratio: 1.0,
        shear_rate: RATE,
        viscosity: stress / RATE,
    };
    let opts = StepOptions { dt: DT, form: StiffeningForm::ImplicitElastic, ..Default::default() };
    let mut sim = Simulation::new(geometry, Some(spec), None, opts, &SolverOptions::default())?;
    let x = |sim: &Simulation| sim.cells().expect("cells").positions[0].clone();
    let (s0, m0) = angles(&model, &x(&sim));
    let mut out = vec![(0.0, s0, m0)];
    let steps = (STRAIN / (RATE * DT)).round() as usize;
    let mut drift = 0.0f64;
    for k in 1..=steps {
        let r = sim.step()?;
        drift = r.relative_volumes.iter().fold(drift, |m, v| m.max((v - 1.0).abs()));
        let (s, m) = angles(&model, &x(&sim));
        let &(_, ps, pm) = out.last().expect("start");
        out.push((k as f64 * RATE * DT, unwrap(s, ps, PI), unwrap(m, pm, 2.0 * PI)));
    }
    Ok(Run {
        stress,
        angles: out,
        seconds: t0.elapsed().as_secs_f64(),
        solves_per_step: sim.counters.fluid_solves as f64 / steps as f64,
        max_volume_drift: drift,
    })
}

impl Run {
    /// The largest turn of the shape from its start, and over the second half the turns of the
    /// shape (largest excursion) and of the material (net).
    fn turns(&self) -> (f64, f64, f64) {
        let s0 = self.angles[0].1;
        let whole = self.angles.iter().fold(0.0f64, |m, a| m.max((a.1 - s0).abs()));
        let half = &self.angles[self.angles.len() / 2..];
        let (lo, hi) = half.iter().fold((f64::MAX, f64::MIN), |(lo, hi), a| (lo.min(a.1), hi.max(a.1)));
        let material = (half[half.len() - 1].2 - half[0].2).abs();
        (whole, hi - lo, material)
    }

    fn mode(&self) -> Mode {
        let (whole, shape, material) = self.turns();
        if whole > 0.75 * PI {
            Mode::Tumbling
        } else if shape < 0.25 * PI && material > 0.5 * PI {
            Mode::TankTreading
        } else {
            Mode::Intermediate
        }
    }
}

/// The cases (full run only: five runs of 1,000 steps, about 30 minutes), and the plot of the
/// shape's angle against strain in `out/rbc_modes.png`.
pub fn cases(quick: bool, out: &Path) -> Result<Vec<Case>> {
    if quick {
        return Ok(Vec::new());
    }
    let runs: Vec<Run> = STRESSES.iter().map(|&s| run(s)).collect::<Result<_>>()?;
    let cell = PhysiologicalCell::default();
    let modes: Vec<Mode> = runs.iter().map(Run::mode).collect();
    let rows: Vec<String> = runs
        .iter()
        .zip(&modes)
        .map(|(r, m)| {
            let (whole, shape, material) = r.turns();
            format!(
                "µγ̇ = {} Pa (Ca = {:.3}): {} (shape turned {:.0}° at most; second half: shape {:.0}°, material {:.0}°; \
                 max |ΔV/V| {:.1e}; {:.1} Stokes solves/step, {:.0} s)",
                r.stress,
                r.stress * cell.shape.radius / cell.shear_modulus_2d,
                m.name(),
                whole.to_degrees(),
                shape.to_degrees(),
                material.to_degrees(),
                r.max_volume_drift,
                r.solves_per_step,
                r.seconds
            )
        })
        .collect();
    // the transition: between the last tumbling stress and the first tank-treading one above it,
    // if every tumbling run lies below every tank-treading run
    let last_tumbling = modes.iter().rposition(|m| *m == Mode::Tumbling);
    let first_tt = modes.iter().position(|m| *m == Mode::TankTreading);
    let (measured, ordered) = match (last_tumbling, first_tt) {
        (Some(a), Some(b)) if a < b => ((STRESSES[a] * STRESSES[b]).sqrt(), true),
        _ => (f64::NAN, false),
    };
    let pass = ordered && (REFERENCE / FACTOR..=REFERENCE * FACTOR).contains(&measured);
    plot(&runs, &modes, &out.join("rbc_modes.png"))?;
    Ok(vec![Case {
        name: "red cell in shear, tumbling to tank-treading".into(),
        quantity: "shear stress µγ̇ of the transition (Pa), geometric mean of the bracketing runs".into(),
        reference: format!(
            "of the order of {REFERENCE} Pa (Abkarian, Faivre & Viallat 2007, λ ≈ 0.1–0.7; here λ = 1, no membrane viscosity)"
        ),
        measured,
        tolerance: format!("within a factor {FACTOR}, every tumbling run below every tank-treading one"),
        pass,
        detail: format!(
            "physiological cell (G_s = {} µN/m, t = {} µm), {NODES} particles, disc axis along y at start; \
             {}×{}×{} µm box on {}×{}×{} elements; γ̇ = {RATE} 1/s; implicit elastic step, dt = {DT} s, {STRAIN} strain units; {}; \
             plot rbc_modes.png; parameter set: physiological (not the paper's cells)",
            cell.shear_modulus_2d,
            cell.thickness,
            SIZE[0],
            SIZE[1],
            SIZE[2],
            ELEMENTS[0],
            ELEMENTS[1],
            ELEMENTS[2],
            rows.join("; ")
        ),
    }])
}

fn plot(runs: &[Run], modes: &[Mode], path: &Path) -> Result<()> {
    let series = runs
        .iter()
        .zip(modes)
        .map(|(r, m)| {
            let pts: Vec<(f64, f64)> =
                r.angles.iter().map(|a| (a.0, (a.1 - r.angles[0].1).to_degrees())).collect();
            Series::new(format!("µγ̇ = {} Pa: {}", r.stress, m.name()), &pts, Style::Line)
        })
        .collect();
    let fig = Figure {
        title: "red cell in shear: the disc's turn against strain".into(),
        caption: "physiological preset (G_s = 5.3 µN/m), 600 particles, λ = 1, γ̇ = 10 1/s, dt = 2 ms".into(),
        x_label: "strain γ̇t".into(),
        y_label: "turn of the shape's short axis (°)".into(),
        series,
        notes: vec![
            "Tumbling: the shape turns past 135°. Tank-treading: it stays within 45° over the second half while the membrane turns."
                .into(),
        ],
    };
    figure(path, &fig)?;
    Ok(())
}
