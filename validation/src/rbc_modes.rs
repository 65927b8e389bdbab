//! A physiological red cell in simple shear (issue 15 item 4): tumbling at low shear stress,
//! tank-treading (with swinging) at high, and the shear stress of the transition against the
//! published one.
//!
//! Reference: Abkarian, Faivre & Viallat 2007 (PRL 98, 188302): red cells in dextran solutions
//! (suspending viscosity 9–47 mPa·s, so cytoplasm-to-suspension viscosity ratios λ ≈ 0.1–0.7)
//! swing and tank-tread above a shear stress µγ̇ of the order of 0.1 Pa and tumble below it, with a
//! narrow intermittent range between. The tolerance, a factor 3 around 0.1 Pa, was fixed before
//! the first run. This model differs from those cells in three ways, each of which raises the
//! transition: λ = 1 (the immersed cell's inside is the same fluid as its outside), no membrane
//! viscosity, and a shell whose stress-free state is the biconcave disc itself.
//!
//! What holds the transition up, in part, is the shell's barrier to tank-treading (Skotheim &
//! Secomb 2007's E₀), measured without flow since 2026-12-24
//! ([`ifem_rkpm::cell::PhysiologicalCell::tank_treading_energy`], the example
//! `tank_treading_barrier`): the energy gained when the material is carried around the disc by
//! a phase φ. For a skeleton unstressed on a sphere that is zero in the continuum; the shell
//! gains 816 aJ at φ = 90° on 600 particles, 22 on 1743, 4.3 on 3000 and 0.7 on 6000. On the
//! 600 particles this case had until then, the discretization's barrier was ten times the disc
//! skeleton's own (E₀ ≤ 77 aJ on 3000 particles, 74 on 6000, at φ = 90°: E₀/V ≈ 0.8 Pa), and
//! every probe of the stress-free state and of λ (below) ran on it. Hence 3000 particles (a
//! numerical barrier of ~4 aJ, 0.05 Pa).
//!
//! The other half is the fluid mesh across the disc's thickness (found 2026-12-24). To
//! tank-tread, the membrane's upper and lower faces move in opposite directions, and they are
//! 0.8 µm apart at the dimple and 2.4 µm at the rim: under one element of the uniform meshes
//! (h = 1 and 0.75 µm), and inside the transfer's support (1.6 h), which hands both faces
//! nearly the same velocity, as if the cell were much more viscous inside. On a mesh refined
//! along y in a band around the cell (h_y = 1/3 µm, h = 1 µm elsewhere) the disc that tumbled at
//! 1 Pa on every uniform mesh swung and settled (shape 19°, material 83° over the second half:
//! intermediate by the rule below), and a skeleton unstressed on the sphere tank-treaded at
//! 1 Pa; at h_y = 1/6 µm the disc tank-treaded at 1 Pa and tumbled at 0.3 Pa at a strain of
//! 9.5 (5.3 at h = 1 µm). Hence the band: h_y = 1/6 µm, the mesh study at 1/12. On that band a
//! cytoplasm of the reference's viscosity ratio (λ = 0.25) tumbled at 0.1 and 0.3 Pa, at strains
//! 7.7 and 9.8 against 7.5 and 9.5 at λ = 1 (scratch runs, 2026-12-24): the inside's viscosity
//! does not bring the transition below 0.3 Pa; nor does the barrier: a skeleton unstressed on
//! the sphere (E₀ 4.3 aJ) tumbled there at 0.1 and 0.3 Pa, at strains 6.0 and 6.4. With x
//! refined too (h_x = 2/3 µm, 36 × 50 × 12 elements) that skeleton tank-treaded at 0.3 Pa (a
//! wide swing: shape within 44°) and tumbled at 0.1 Pa (5.5), while the disc still tumbled at
//! 0.3 Pa (8.5): the case's h_x = 1 µm is not converged for a low-barrier skeleton.
//!
//! The probes before that (600 particles, so under the numerical barrier): with a flat bending
//! rest state, a skeleton unstressed on a v = 0.96 spheroid, or both
//! ([`ifem_rkpm::cell::StressFree`], then mapped by the outer surface's caps), the cell tumbled
//! at 0.3 and 1 Pa just as with the disc (h = 0.75 µm, 2026-12-23; shape past 135° at strains
//! 5.6–6.1 in all four); with a cytoplasm five times less viscous than the suspension
//! (`cells.viscosity_ratio` = 0.2) it tumbled at 0.3, 1 and 3 Pa (h = 1 µm, 2026-12-24); with
//! 1743 particles it still tumbled at 1 Pa but was intermediate at 3 Pa, where 600 tumble. On
//! 3000 particles (h = 1 µm, 2026-12-24) the stress-free state does matter: the disc tumbled at
//! 0.3 and 1 Pa (strains 5.3, 5.4), a skeleton unstressed on the sphere (mid-surface caps)
//! tumbled at 0.3 Pa (4.8) but swung at 1 Pa for ten strain units before tumbling at 13.2.
//!
//! Set-up: the preset's cell (Evans–Fung, R0 = 3.91 µm, G_s = 5.3 µN/m, global area and volume
//! constraints), 3000 particles, its disc axis along the shear gradient y (the disc lying in the
//! flow), in a 24 × 20 × 12 µm box; γ̇ = 10 1/s, the viscosity set for each shear stress;
//! implicit elastic step, dt = 2 ms (a strain of 0.02 a step), 20 strain units (one tumble of a
//! rigid disc of the cell's aspect ratio takes about 23). Every stress runs on 24 × 50 × 12
//! elements: h = 1 µm, except along y in the band |y| < 3 µm (the disc, 2.4 µm thick at the
//! rim, at the inclinations of tank-treading), where h_y = 1/6 µm. The mesh study: the stresses
//! of the bracket found there (its bottom, its top and any between) run again with h_y =
//! 1/12 µm in the band (24 × 86 × 12 elements), and the transition counts only if the bracket
//! is the same there. x and z stay at h = 1 µm: refining them (h = 0.75 µm, uniform) moved 3 Pa
//! from intermediate to tank-treading, which the band's y alone may also explain; not measured.
//! A run stops once the shape has turned past 135° (tumbling, whatever follows).
//!
//! History of the stresses (stated, not tuned): the first run (2026-12-20, h = 1.5 µm) had
//! 0.01–0.3 Pa as planned and found every cell tumbling; 1 Pa, added then, tumbled too. On
//! 2026-12-23 single runs at h = 1 µm found tumbling at 3 Pa and tank-treading at 10 Pa, and
//! 1 Pa tumbling at h = 1 and 0.75 µm; 3, 5 and 10 Pa were added and the mesh refined to h = 1 µm.
//! The first run of that set found the transition between 3 and 10 Pa at h = 1 µm and 3 Pa
//! tank-treading at h = 0.75 µm: the mesh check became a mesh study, and 0.01 Pa (Ca =
//! 0.007, tumbling in every run, and the dearest run: 30 Stokes solves a step) was dropped. Its
//! run (2026-12-23) put the transition between 3 and 10 Pa (5 Pa intermediate) at h = 1 µm and
//! between 1 and 3 Pa at h = 0.75 µm, so the study moved one mesh finer: 0.75 and 0.5 µm. With
//! 3000 particles (2026-12-24; five times the cost of a step at 600) it moved back to 1 and
//! 0.75 µm, and 5 Pa was dropped. With the band (2026-12-24) the stresses stayed.
//!
//! How a run is judged, from the disc's shape and its material: the shape's axis is the longest
//! direction in the shear plane of the equivalent ellipsoid
//! ([`ifem_core::cells::CellModel::equivalent_ellipsoid`]; the same as the shortest 3D axis
//! used before while z is a principal axis, as symmetry keeps it here, and defined also if that
//! axis leaves the shear plane); the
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
/// The shear stresses run (Pa); see the module's history for how they came to be.
const STRESSES: [f64; 5] = [0.1, 0.3, 1.0, 3.0, 10.0];
/// The published transition stress (Pa) and the factor allowed around it.
const REFERENCE: f64 = 0.1;
const FACTOR: f64 = 3.0;
/// Particles of the cell: on 600 the discretization's own barrier to tank-treading was ten
/// times the skeleton's (module docs); on 3000 it is ~4 aJ.
const NODES: usize = 3000;
/// Box (µm).
const SIZE: [f64; 3] = [24.0, 20.0, 12.0];
/// Half width (µm) of the band `|y| < BAND` refined along y: it holds the disc's thickness
/// (2.4 µm at the rim) at the inclinations of tank-treading.
const BAND: f64 = 3.0;
/// The case's mesh: h = 1 µm, and h_y = 1/6 µm in the band (the shell is 0.32 µm thick).
const MESH: FluidMesh = FluidMesh { elements: [24, 50, 12], ratio: 6.0 };
/// The mesh study's: h_y = 1/12 µm in the band.
const CHECK_MESH: FluidMesh = FluidMesh { elements: [24, 86, 12], ratio: 12.0 };
/// Step (s) and strain units run.
const DT: f64 = 2e-3;
const STRAIN: f64 = 20.0;
/// Steps between a run's progress lines (a strain of 2).
const PROGRESS: usize = 100;
/// The shape's turn (rad) past which a run is tumbling.
const TUMBLED: f64 = 0.75 * PI;

/// A fluid mesh of the box: its elements, and how much finer along y they are in the band.
#[derive(Debug, Clone, Copy, PartialEq)]
struct FluidMesh {
    elements: [usize; 3],
    /// Element size ratio outside/inside the band.
    ratio: f64,
}

impl FluidMesh {
    /// The element size along y (µm) outside the band and in it.
    fn h_y(&self) -> (f64, f64) {
        let outside = (SIZE[1] + (self.ratio - 1.0) * 2.0 * BAND) / self.elements[1] as f64;
        (outside, outside / self.ratio)
    }

    /// The sheared box on this mesh, at `viscosity` (Pa·s).
    fn shear_box(&self, viscosity: f64) -> ShearBox {
        ShearBox {
            size: SIZE,
            elements: self.elements,
            band_half_width: BAND,
            band_ratio: self.ratio,
            shear_rate: RATE,
            viscosity,
        }
    }

    /// "24×50×12 elements (h_y = 0.17 µm in the band)".
    fn label(&self) -> String {
        let [nx, ny, nz] = self.elements;
        format!("{nx}×{ny}×{nz} elements (h_y = {:.2} µm in the band)", self.h_y().1)
    }
}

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
    /// The strain at which the shape turned past [`TUMBLED`] and the run stopped.
    tumbled_at: Option<f64>,
    seconds: f64,
    solves_per_step: f64,
    max_volume_drift: f64,
}

/// `a` moved by a multiple of `period` to within half a period of `previous`.
fn unwrap(a: f64, previous: f64, period: f64) -> f64 {
    a - period * ((a - previous) / period).round()
}

/// The shape's inclination in the shear plane (the longest direction of the cell's section by
/// it; defined modulo π) and the material axis's angle (modulo 2π). The section's tensor is the
/// x–y block of the equivalent ellipsoid's Σ a_k² d_k d_kᵀ, whose longest direction lies at
/// ½ atan2(2T_xy, T_xx − T_yy). Unlike the shortest 3D axis, it stays defined when the cell is
/// squeezed along the vorticity until its shortest axis turns out of the shear plane. Where the
/// section passes near round (breathing), it turns fast.
fn angles(model: &CellModel, x: &[nalgebra::Point3<f64>]) -> (f64, f64) {
    let (axes, dirs) = model.equivalent_ellipsoid(x);
    let t = (0..3).fold(nalgebra::Matrix3::zeros(), |t, k| {
        t + dirs.column(k) * dirs.column(k).transpose() * axes[k].powi(2)
    });
    let m = model.axis(x);
    (0.5 * (2.0 * t[(0, 1)]).atan2(t[(0, 0)] - t[(1, 1)]), m.y.atan2(m.x))
}

fn run(stress: f64, mesh: FluidMesh) -> Result<Run> {
    let t0 = std::time::Instant::now();
    let placement = Placement::new([0.5 * SIZE[0], 0.0, 0.0], [0.0, 1.0, 0.0])?;
    let spec = CellSpec::physiological(&PhysiologicalCell::default(), NODES, vec![placement])?;
    let model = spec.model.clone();
    let geometry = mesh.shear_box(stress / RATE);
    let opts = StepOptions { dt: DT, form: StiffeningForm::ImplicitElastic, ..Default::default() };
    let mut sim = Simulation::new(geometry, Some(spec), None, opts, &SolverOptions::default())?;
    let x = |sim: &Simulation| sim.cells().expect("cells").positions[0].clone();
    let (s0, m0) = angles(&model, &x(&sim));
    let mut out = vec![(0.0, s0, m0)];
    let steps = (STRAIN / (RATE * DT)).round() as usize;
    let mut drift = 0.0f64;
    let mut tumbled_at = None;
    for k in 1..=steps {
        let r = sim.step()?;
        drift = r.relative_volumes.iter().fold(drift, |m, v| m.max((v - 1.0).abs()));
        let (s, m) = angles(&model, &x(&sim));
        let &(_, ps, pm) = out.last().expect("start");
        let strain = k as f64 * RATE * DT;
        let s = unwrap(s, ps, PI);
        out.push((strain, s, unwrap(m, pm, 2.0 * PI)));
        if (s - s0).abs() > TUMBLED {
            tumbled_at = Some(strain);
            break;
        }
        if k % PROGRESS == 0 {
            eprintln!(
                "modes:   µγ̇ = {stress} Pa on {}: strain {strain:.0} of {STRAIN}, shape turned {:.0}°, {:.0} s",
                mesh.label(),
                (s - s0).to_degrees(),
                t0.elapsed().as_secs_f64()
            );
        }
    }
    Ok(Run {
        stress,
        tumbled_at,
        seconds: t0.elapsed().as_secs_f64(),
        solves_per_step: sim.counters.fluid_solves as f64 / (out.len() - 1) as f64,
        angles: out,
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
        let (_, shape, material) = self.turns();
        if self.tumbled_at.is_some() {
            Mode::Tumbling
        } else if shape < 0.25 * PI && material > 0.5 * PI {
            Mode::TankTreading
        } else {
            Mode::Intermediate
        }
    }
}

/// Runs the cases `(stress, mesh)` side by side, one per core, each with a progress line;
/// the runs in the order given. The cases are taken from a queue, the highest stress first
/// (tank-treading runs go the whole strain, tumbling ones stop early), so that the dearest
/// runs start first; a bridged iterator keeps one long job per thread, so a thread waiting
/// inside a run's parallel loop never takes up a whole other run.
fn run_all(cases: &[(f64, FluidMesh)]) -> Result<Vec<Run>> {
    use rayon::prelude::*;
    let jobs = std::thread::available_parallelism().map_or(1, |n| n.get()).min(cases.len());
    let pool = rayon::ThreadPoolBuilder::new().num_threads(jobs).build()?;
    let mut order: Vec<usize> = (0..cases.len()).collect();
    order.sort_by(|&a, &b| cases[b].0.total_cmp(&cases[a].0));
    let done = std::sync::atomic::AtomicUsize::new(0);
    let mut runs: Vec<(usize, Run)> = pool.install(|| {
        order
            .into_iter()
            .par_bridge()
            .map(|k| {
                let (stress, e) = cases[k];
                let r = run(stress, e)?;
                let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                eprintln!(
                    "modes: µγ̇ = {stress} Pa on {}: {} ({:.0} s; {n} of {} done)",
                    e.label(),
                    r.mode().name(),
                    r.seconds,
                    cases.len()
                );
                Ok((k, r))
            })
            .collect::<Result<_>>()
    })?;
    runs.sort_by_key(|(k, _)| *k);
    Ok(runs.into_iter().map(|(_, r)| r).collect())
}

/// The bracketing pair (last tumbling, first tank-treading) of runs with `modes` in rising
/// stress, if every tumbling run lies below every tank-treading one.
fn bracket(modes: &[Mode]) -> Option<(usize, usize)> {
    let last_tumbling = modes.iter().rposition(|m| *m == Mode::Tumbling)?;
    let first_tt = modes.iter().position(|m| *m == Mode::TankTreading)?;
    (last_tumbling < first_tt).then_some((last_tumbling, first_tt))
}

/// Where the transition lies among runs at `stresses` with `modes`.
fn describe(stresses: &[f64], modes: &[Mode]) -> String {
    let has = |m: Mode| modes.contains(&m);
    match bracket(modes) {
        Some((a, b)) => format!(
            "between {} and {} Pa (geometric mean {:.2} Pa)",
            stresses[a],
            stresses[b],
            (stresses[a] * stresses[b]).sqrt()
        ),
        None if !has(Mode::Tumbling) && has(Mode::TankTreading) => {
            format!("below {} Pa (no run tumbles)", stresses[0])
        }
        None if has(Mode::Tumbling) && !has(Mode::TankTreading) => {
            format!("above {} Pa (no run tank-treads)", stresses[stresses.len() - 1])
        }
        None if has(Mode::Tumbling) => "none: tumbling and tank-treading runs interleave".to_string(),
        None => "none: every run intermediate".to_string(),
    }
}

/// One line of the report for a run.
fn row(r: &Run, cell: &PhysiologicalCell) -> String {
    let (whole, shape, material) = r.turns();
    let motion = match r.tumbled_at {
        Some(strain) => {
            format!("shape past {:.0}° at strain {strain:.1}, run stopped there", TUMBLED.to_degrees())
        }
        None => format!(
            "shape turned {:.0}° at most; second half: shape {:.0}°, material {:.0}°",
            whole.to_degrees(),
            shape.to_degrees(),
            material.to_degrees()
        ),
    };
    format!(
        "µγ̇ = {} Pa (Ca = {:.3}): {} ({motion}; max |ΔV/V| {:.1e}; {:.1} Stokes solves/step, {:.0} s)",
        r.stress,
        r.stress * cell.shape.radius / cell.shear_modulus_2d,
        r.mode().name(),
        r.max_volume_drift,
        r.solves_per_step,
        r.seconds
    )
}

/// The cases (full run only: five runs of up to 1,000 steps at h = 1 µm, 15 minutes on 2 cores
/// on 2026-12-24, then the mesh study's two or three at h = 0.75 µm, 1.1 s a step: 26 minutes),
/// and the plot of the shape's angle against strain in `out/rbc_modes.png`.
pub fn cases(quick: bool, out: &Path) -> Result<Vec<Case>> {
    if quick {
        return Ok(Vec::new());
    }
    let cell = PhysiologicalCell::default();
    // the shell's barrier to tank-treading, mapped (an upper bound), and its stress E₀/V
    let membrane = ifem_rkpm::cell::Membrane::new(cell.membrane_params(NODES))?;
    let barrier = cell.tank_treading_energy(&membrane, &cell.solid(&membrane)?, 0.5 * PI)?;
    let main: Vec<(f64, FluidMesh)> = STRESSES.iter().map(|&s| (s, MESH)).collect();
    let runs = run_all(&main)?;
    let modes: Vec<Mode> = runs.iter().map(Run::mode).collect();
    let rows: Vec<String> = runs.iter().map(|r| row(r, &cell)).collect();
    let main_bracket = bracket(&modes);
    // the mesh study: the bracket's stresses again on the finer mesh, whose bracket must bound
    // the same stresses
    let (finer, fine_describe, kept) = match main_bracket {
        Some((a, b)) => {
            let stresses = &STRESSES[a..=b];
            let cases: Vec<_> = stresses.iter().map(|&s| (s, CHECK_MESH)).collect();
            let finer = run_all(&cases)?;
            let fine_modes: Vec<Mode> = finer.iter().map(Run::mode).collect();
            let same = bracket(&fine_modes)
                .is_some_and(|(fa, fb)| stresses[fa] == STRESSES[a] && stresses[fb] == STRESSES[b]);
            (finer, describe(stresses, &fine_modes), same)
        }
        None => (Vec::new(), "not measured (no bracket on the first mesh)".to_string(), false),
    };
    let fine_rows = finer.iter().map(|r| row(r, &cell)).collect::<Vec<_>>().join("; ");
    let measured = main_bracket.map_or(f64::NAN, |(a, b)| (STRESSES[a] * STRESSES[b]).sqrt());
    let pass = kept && (REFERENCE / FACTOR..=REFERENCE * FACTOR).contains(&measured);
    plot(&runs, &finer, &out.join("rbc_modes.png"))?;
    Ok(vec![Case {
        name: "red cell in shear, tumbling to tank-treading".into(),
        quantity: "shear stress µγ̇ of the transition (Pa), geometric mean of the bracketing runs".into(),
        reference: format!(
            "of the order of {REFERENCE} Pa (Abkarian, Faivre & Viallat 2007, λ ≈ 0.1–0.7; here λ = 1, no membrane viscosity, a biconcave stress-free shell)"
        ),
        measured,
        tolerance: format!(
            "within a factor {FACTOR}, every tumbling run below every tank-treading one, the same bracket on the finer mesh"
        ),
        pass,
        detail: format!(
            "physiological cell (G_s = {} µN/m, t = {} µm), {NODES} particles, disc axis along y at start; \
             barrier to tank-treading E₀ ≤ {barrier:.1} aJ (E₀/V ≤ {:.2} Pa; the shell's energy with its material carried 90° around the disc); \
             {}×{}×{} µm box on {} (h = 1 µm elsewhere; the band |y| < {BAND} µm); γ̇ = {RATE} 1/s; implicit elastic step, dt = {DT} s, {STRAIN} strain units; {}; \
             transition on this mesh: {}; mesh study on {}: {}; transition there: {} ({}); plot rbc_modes.png; parameter set: physiological (not the paper's cells)",
            cell.shear_modulus_2d,
            cell.thickness,
            barrier / cell.shape.volume(),
            SIZE[0],
            SIZE[1],
            SIZE[2],
            MESH.label(),
            rows.join("; "),
            describe(&STRESSES, &modes),
            CHECK_MESH.label(),
            fine_rows,
            fine_describe,
            if kept {
                "the same bracket"
            } else {
                "not the same bracket: the transition is not converged in the mesh"
            }
        ),
    }])
}

fn plot(runs: &[Run], finer: &[Run], path: &Path) -> Result<()> {
    let curve = |r: &Run, mesh: &str, style: Style| {
        let pts: Vec<(f64, f64)> =
            r.angles.iter().map(|a| (a.0, (a.1 - r.angles[0].1).to_degrees())).collect();
        Series::new(format!("µγ̇ = {} Pa, h_y = {mesh} µm: {}", r.stress, r.mode().name()), &pts, style)
    };
    let h = |m: FluidMesh| format!("{:.2}", m.h_y().1);
    let (coarse, fine) = (h(MESH), h(CHECK_MESH));
    let series = runs
        .iter()
        .map(|r| curve(r, &coarse, Style::Line))
        .chain(finer.iter().map(|r| curve(r, &fine, Style::Dashed)))
        .collect();
    let fig = Figure {
        title: "red cell in shear: the disc's turn against strain".into(),
        caption: format!(
            "physiological preset (G_s = 5.3 µN/m), {NODES} particles, λ = 1, γ̇ = {RATE} 1/s, dt = {} ms; h = 1 µm, in the band |y| < {BAND} µm h_y = {coarse} µm (lines) and {fine} µm (dashed)",
            DT * 1e3
        ),
        x_label: "strain γ̇t".into(),
        y_label: "turn of the shape's long axis in the shear plane (°)".into(),
        series,
        notes: vec![
            "Tumbling: the shape turns past 135° (the run stops there). Tank-treading: it stays within 45° over the second half while the membrane turns."
                .into(),
        ],
    };
    figure(path, &fig)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Point3, Rotation3, Vector3};

    #[test]
    fn the_meshes_are_1_um_outside_the_band_and_as_fine_as_documented_in_it() -> Result<()> {
        for (mesh, inside) in [(MESH, 1.0 / 6.0), (CHECK_MESH, 1.0 / 12.0)] {
            let (out, band) = mesh.h_y();
            assert!((out - 1.0).abs() < 1e-12 && (band - inside).abs() < 1e-12, "{mesh:?}: {out}, {band}");
            // the box's own y axis agrees: its smallest and largest element
            let box_mesh = mesh.shear_box(1e-3).mesh()?;
            let widths: Vec<f64> = box_mesh.axes[1].coords().windows(2).map(|w| w[1] - w[0]).collect();
            let (lo, hi) = widths.iter().fold((f64::MAX, 0.0f64), |(l, h), w| (l.min(*w), h.max(*w)));
            assert!((lo - inside).abs() < 1e-9 && (hi - 1.0).abs() < 1e-9, "{mesh:?}: {lo}, {hi}");
        }
        Ok(())
    }

    #[test]
    fn the_bracket_needs_every_tumbling_run_below_every_tank_treading_one() {
        use Mode::*;
        assert_eq!(bracket(&[Tumbling, Tumbling, Intermediate, TankTreading]), Some((1, 3)));
        assert_eq!(bracket(&[Tumbling, TankTreading, Tumbling]), None);
        assert!(describe(&[1.0, 3.0], &[Tumbling, TankTreading]).starts_with("between 1 and 3 Pa"));
        assert!(describe(&[1.0, 3.0], &[Intermediate, TankTreading]).starts_with("below 1 Pa"));
        assert!(describe(&[1.0, 3.0], &[Tumbling, Intermediate]).starts_with("above 3 Pa"));
    }

    /// A run whose shape and material angles (degrees) follow `f` of the strain over 20 units.
    fn synthetic(f: impl Fn(f64) -> (f64, f64), tumbled_at: Option<f64>) -> Run {
        let angles = (0..=100)
            .map(|k| 0.2 * k as f64)
            .map(|g| (g, f(g).0.to_radians(), f(g).1.to_radians()))
            .collect();
        Run { stress: 1.0, angles, tumbled_at, seconds: 0.0, solves_per_step: 0.0, max_volume_drift: 0.0 }
    }

    #[test]
    fn a_run_is_judged_by_its_shape_and_its_material() {
        // stopped past 135°: tumbling, whatever the angles so far
        assert_eq!(synthetic(|g| (7.0 * g, 7.0 * g), Some(19.4)).mode(), Mode::Tumbling);
        // the shape swings by ±10° while the membrane goes round: tank-treading
        let tt = synthetic(|g| (10.0 * g.sin(), -30.0 * g), None);
        assert_eq!(tt.mode(), Mode::TankTreading);
        // the shape swings over 60° in the second half: intermediate, not tank-treading
        assert_eq!(synthetic(|g| (30.0 * g.sin(), -30.0 * g), None).mode(), Mode::Intermediate);
        // a shape that holds still with a membrane that does not turn: intermediate
        assert_eq!(synthetic(|_| (5.0, 0.0), None).mode(), Mode::Intermediate);
        assert!(row(&tt, &PhysiologicalCell::default()).contains("material 300°"));
    }

    #[test]
    fn the_shape_angle_follows_a_turned_disc_and_stays_defined_when_it_is_squeezed() -> Result<()> {
        let lying = Placement::new([0.0; 3], [0.0, 1.0, 0.0])?;
        let spec = CellSpec::physiological(&PhysiologicalCell::default(), 600, vec![lying])?;
        let turn = 30f64.to_radians();
        let rot = Rotation3::from_axis_angle(&Vector3::z_axis(), turn);
        let x: Vec<Point3<f64>> = spec.model.place(&spec.placements[0]).iter().map(|p| rot * p).collect();
        let (shape, material) = angles(&spec.model, &x);
        assert!((shape - turn).abs() < 1e-2, "shape {}°", shape.to_degrees());
        assert!((material - (turn + 0.5 * PI)).abs() < 1e-6, "material {}°", material.to_degrees());
        // squeezed along the vorticity to a quarter, the shortest 3D axis is z (no angle in the
        // shear plane), while the section's long direction is unchanged
        let squeezed: Vec<Point3<f64>> = x.iter().map(|p| Point3::new(p.x, p.y, 0.25 * p.z)).collect();
        let (axes, dirs) = spec.model.equivalent_ellipsoid(&squeezed);
        let short = (0..3).min_by(|&a, &b| axes[a].total_cmp(&axes[b])).unwrap_or(0);
        assert!(dirs[(2, short)].abs() > 0.99);
        let (squeezed_shape, _) = angles(&spec.model, &squeezed);
        assert!((squeezed_shape - shape).abs() < 1e-9);
        Ok(())
    }
}
