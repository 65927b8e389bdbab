//! Parameter sweeps: one command each for the paper's three curves.
//!
//! ```text
//! cargo run --release -p sweep -- shear-rate   # µ_eff against γ̇, 0.125 … 24 1/s (Fig. 12)
//! cargo run --release -p sweep -- stiffness    # µ_eff for hardened / normal / soft cells at 2.5 1/s (Fig. 17)
//! cargo run --release -p sweep -- diameter     # µ_rel against the tube diameter (Fig. 21)
//! ```
//!
//! Every case is a full run (its own directory under `<out>/<sweep>/`, with the outputs of a
//! shear-app / tube-app run); cases run in parallel (`--jobs`, default 2). A sweep that is
//! stopped resumes where it was: finished cases (a finished checkpoint) are read back, unfinished
//! ones continue from their checkpoint. Shear-rate cases keep the strain per step and the total
//! strain of the base scene (dt and end time scale with 1/γ̇). The table `<out>/<sweep>.csv` and the plot
//! `<out>/<sweep>.png` are written at the end. The base scenes are shear-app's default (rigid
//! cells at markers) for the shear rate, its `rouleau-tie.toml` (the cells held by the tie,
//! whose elasticity it sees) for the stiffness and for `--holding tie`, and tube-app's default
//! (coarse meshes; the parameter set of every case is in the table); `--end-time` shortens every
//! case.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::ValueEnum;
use ifem_core::checkpoint::Checkpoint;
use ifem_core::coupling::{SimState, StiffeningForm};
use ifem_core::output::{plot, write_atomic};
use ifem_core::run::{Run, Summary};
use ifem_core::scene::{Scene, StiffnessName};
use rayon::prelude::*;

mod settle;
use settle::settled_from;
pub use settle::{SETTLE, settle, start_from};

const SHEAR_SCENE: &str = include_str!("../../shear-app/scenes/default.toml");
const TIE_SCENE: &str = include_str!("../../shear-app/scenes/rouleau-tie.toml");
const TUBE_SCENE: &str = include_str!("../../tube-app/scenes/default.toml");
const DOUBLET_SCENE: &str = include_str!("../../shear-app/scenes/physiological-doublet.toml");

/// Plasma's viscosity (Pa·s) for the physiological doublet's cases (the shipped scene runs
/// at 12 mPa·s to reach 1.2 Pa at 100 1/s).
const PLASMA_PA_S: f64 = 1.2e-3;

/// The physiological doublet's centre distance in the sweep (µm): the rims start at the
/// coarse-grained well's r0 (0.49 µm; the rims are 2.41 µm thick), not 0.2 µm outside it as in
/// the shipped scene. Snapping that 0.2 µm in takes ~10 µs in plasma, so at the low rates' steps
/// (20 ms at 0.5 1/s) the first step would be split ~2¹⁰ times.
const SWEEP_DOUBLET_SPACING_UM: f64 = 2.9;

/// Which cells the sheared box holds (shear-rate sweep).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ValueEnum)]
pub enum Cells {
    /// The paper's printed cells (normal stiffness, rigid for all purposes: Ca ≈ 1e-8), two at
    /// 3.96 µm (shear-app's default scene, or rouleau-tie.toml with the tie).
    #[default]
    Printed,
    /// Two physiological cells (issue 15's preset, G_s = 5.3 µN/m) with the coarse-grained
    /// Morse, in plasma (shear-app's physiological-doublet.toml at 1.2 mPa·s, 2.9 µm apart).
    Physiological,
}

/// Which sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Kind {
    /// Shear rate (1/s) in the sheared box.
    ShearRate,
    /// Cell stiffness (hardened, normal, soft) at 2.5 1/s.
    Stiffness,
    /// Tube diameter (µm).
    Diameter,
}

/// How the sheared box's cells are held rigid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Holding {
    /// Rigid cells at markers (shear-app's default scene): the fluid operator factored once, the
    /// aggregation implicit, no cap on the step.
    Markers,
    /// The rigid tie on every particle (`rouleau-tie.toml`): a factorization per step, the
    /// aggregation explicit (steps capped at [`MAX_DT_S`]); the cells' elasticity is seen
    /// (damped by the tie), so the stiffness sweep runs with it.
    Tie,
    /// The cells deform, held by the implicit elastic step (backward Euler in the particle
    /// positions, the fluid operator factored once): physiological cells only.
    ImplicitElastic,
}

/// What to sweep and where.
#[derive(Debug, Clone)]
pub struct Options {
    /// The sweep.
    pub kind: Kind,
    /// Values to sweep (`None`: the defaults).
    pub values: Option<Vec<f64>>,
    /// Output directory.
    pub out: PathBuf,
    /// Overrides every case's end time (s).
    pub end_time: Option<f64>,
    /// Shear-rate sweep: every case's total strain γ̇·t_end (`None`: the base scene's), the
    /// averaging from the same fraction of it.
    pub strain: Option<f64>,
    /// Every case's time step times this (`None`: 1), for the time-step uncertainty of a
    /// sweep's values.
    pub dt_factor: Option<f64>,
    /// Cases run at once.
    pub jobs: usize,
    /// The sheared box's holding (`None`: [`default_holding`]).
    pub holding: Option<Holding>,
    /// The cells (the shear-rate sweep; the others take the printed cells).
    pub cells: Cells,
}

/// One case: its label, its swept value (for the plot), its scene and where it starts.
pub struct Case {
    /// Directory and table label.
    pub label: String,
    /// The swept value (plot abscissa).
    pub value: f64,
    /// The scene run.
    pub scene: Scene,
    /// Whether it starts from the settled doublet ([`settle`]) instead of the scene's placements.
    pub settled: bool,
}

/// The cases of a sweep.
pub fn cases(args: &Options) -> Result<Vec<Case>> {
    let mut out = Vec::new();
    match args.kind {
        Kind::ShearRate => {
            let holding = args.holding.unwrap_or(default_holding(Kind::ShearRate, args.cells));
            let defaults = match args.cells {
                Cells::Printed => vec![0.125, 0.5, 1.0, 3.0, 12.0, 24.0],
                Cells::Physiological => vec![0.5, 1.6, 5.0, 16.0, 50.0],
            };
            for v in args.values.clone().unwrap_or(defaults) {
                anyhow::ensure!(v > 0.0 && v.is_finite(), "--values: shear rates must be positive, got {v}");
                let mut s = shear_scene(args.cells, holding)?;
                at_shear_rate(&mut s, v, holding);
                s.title = format!("sweep shear rate {v} 1/s");
                let settled = holding == Holding::ImplicitElastic;
                if settled {
                    s.title.push_str(&settled_from());
                }
                out.push(Case { label: format!("{v}"), value: v, scene: s, settled });
            }
        }
        Kind::Stiffness => {
            anyhow::ensure!(args.values.is_none(), "--values does not apply to the stiffness sweep");
            anyhow::ensure!(
                args.cells == Cells::Printed,
                "--cells physiological: the stiffness sweep compares the paper's printed presets"
            );
            anyhow::ensure!(
                args.holding.is_none_or(|h| h == Holding::Tie),
                "--holding markers: the stiffness sweep needs cells whose elasticity is seen (the tie); rigid cells have none"
            );
            for (k, (name, stiff)) in [
                ("hardened", StiffnessName::Hardened),
                ("normal", StiffnessName::Normal),
                ("soft", StiffnessName::Soft),
            ]
            .into_iter()
            .enumerate()
            {
                let mut s = shear_scene(Cells::Printed, Holding::Tie)?;
                at_shear_rate(&mut s, 2.5, Holding::Tie);
                s.cells.stiffness = stiff;
                s.title = format!("sweep stiffness {name} at 2.5 1/s");
                // plotted against the shear modulus relative to normal: 5, 1, 0.2
                out.push(Case { label: name.into(), value: [5.0, 1.0, 0.2][k], scene: s, settled: false });
            }
        }
        Kind::Diameter => {
            anyhow::ensure!(
                args.holding.is_none(),
                "--holding does not apply to the tube (tube-app's default)"
            );
            anyhow::ensure!(
                args.cells == Cells::Printed,
                "--cells physiological does not apply to the tube (tube-app's default cells)"
            );
            for d in args.values.clone().unwrap_or_else(|| vec![20.0, 25.0, 30.0]) {
                anyhow::ensure!(d > 0.0 && d.is_finite(), "--values: diameters must be positive, got {d}");
                let mut s = Scene::from_toml(TUBE_SCENE)?;
                let t = s.tube_mut().context("the tube scene has a [tube]")?;
                t.diameter_um = d;
                // keep the wall elements about 1.3 µm wide (the wall-clearance check needs ~2.6 of them)
                t.core_elements = ((std::f64::consts::PI * d / (4.0 * 1.3)).round() as usize).max(4);
                s.title = format!("sweep tube diameter {d} µm");
                out.push(Case { label: format!("{d}"), value: d, scene: s, settled: false });
            }
        }
    }
    if let Some(g) = args.strain {
        anyhow::ensure!(args.kind == Kind::ShearRate, "--strain applies to the shear-rate sweep only");
        anyhow::ensure!(g > 0.0 && g.is_finite(), "--strain must be positive, got {g}");
        anyhow::ensure!(args.end_time.is_none(), "--strain and --end-time: give one of them");
    }
    if let Some(f) = args.dt_factor {
        anyhow::ensure!(f > 0.0 && f.is_finite(), "--dt-factor must be positive, got {f}");
    }
    for c in &mut out {
        if let Some(g) = args.strain {
            let t = &mut c.scene.time;
            let end = g / c.scene.flow.shear_rate_per_s;
            t.average_from_s *= end / t.end_s;
            t.end_s = end;
        }
        if let Some(f) = args.dt_factor {
            c.scene.time.dt_s *= f;
            c.label = format!("{}-dt{f}", c.label);
        }
        if let Some(t) = args.end_time {
            anyhow::ensure!(t > 0.0 && t.is_finite(), "--end-time must be positive, got {t}");
            c.scene.time.end_s = t;
            c.scene.time.dt_s = c.scene.time.dt_s.min(t);
            c.scene.time.average_from_s = c.scene.time.average_from_s.min(0.5 * t);
        }
        if c.settled {
            c.scene.time.elastic_preconditioner = c.scene.time.dt_s > PRECONDITION_ABOVE_S;
        }
        c.scene.validate().with_context(|| format!("case {}", c.label))?;
    }
    Ok(out)
}

/// The holding a sweep uses when none is asked: for the shear rate markers (printed cells) or
/// the implicit elastic step (physiological cells), the tie for the stiffness (the tube has
/// none; its figure ignores it).
pub fn default_holding(kind: Kind, cells: Cells) -> Holding {
    match (kind, cells) {
        (Kind::ShearRate, Cells::Printed) => Holding::Markers,
        (Kind::ShearRate, Cells::Physiological) => Holding::ImplicitElastic,
        _ => Holding::Tie,
    }
}

/// The sheared box's base scene for `cells` held by `holding`.
fn shear_scene(cells: Cells, holding: Holding) -> Result<Scene> {
    Ok(match (cells, holding) {
        (Cells::Printed, Holding::Markers) => Scene::from_toml(SHEAR_SCENE)?,
        (Cells::Printed, Holding::Tie) => Scene::from_toml(TIE_SCENE)?,
        (Cells::Printed, Holding::ImplicitElastic) => anyhow::bail!(
            "--holding implicit-elastic: the printed cells are rigid for all purposes (Ca ≈ 1e-8); use --cells physiological"
        ),
        (Cells::Physiological, Holding::Tie) => anyhow::bail!(
            "--holding tie with --cells physiological: the tie damps the deformation (α·Δt·G); use implicit-elastic, or markers for the same cells held rigid"
        ),
        (Cells::Physiological, h) => {
            let mut s = Scene::from_toml(DOUBLET_SCENE)?;
            s.flow.viscosity_pa_s = PLASMA_PA_S;
            for r in &mut s.cells.rouleau {
                r.spacing_um = SWEEP_DOUBLET_SPACING_UM;
            }
            s.time.stiffening_form = match h {
                Holding::Markers => StiffeningForm::RigidCells,
                _ => StiffeningForm::ImplicitElastic,
            };
            s
        }
    })
}

/// How a sweep's base scene holds its cells, in words (the plot's legend).
pub fn base_description(cells: Cells, holding: Holding) -> &'static str {
    match (cells, holding) {
        (Cells::Printed, Holding::Markers) => "shear-app's default scene (rigid cells at markers)",
        (Cells::Printed, _) => "shear-app's rouleau-tie scene",
        (Cells::Physiological, Holding::Markers) => "physiological doublet in plasma, held rigid at markers",
        (Cells::Physiological, _) => "physiological doublet in plasma, deforming (implicit elastic step)",
    }
}

/// Sets the shear rate and scales the time step, the end time and the averaging window by
/// `γ̇_base / γ̇`, so that every case sees the same strain per step and the same total strain
/// (4.8 for the rouleau-tie scene, 5.04 for the default): a rouleau's µ_eff depends on how far
/// it has turned, so cases at equal time but different strain are not comparable (measured with
/// a fixed 1.6 s end: µ_eff/µ 2.05 at 0.125 1/s, strain 0.2, against 2.81 at 12 1/s, strain 19).
/// Same number of steps and cost per case; the semi-implicit step is stable at any dt.
///
/// With the tie the step is capped at [`MAX_DT_S`]: the aggregation between the cells is coupled
/// explicitly (no per-cell stiffness controls it), and at 0.5 1/s the scaled step (0.12 s) made
/// it unstable (measured stability number 1.34 at dt = 0.06 s, above 2 at 0.12 s); below the
/// cap the case takes more steps. Rigid cells at markers take the aggregation at the end of the
/// step (backward Euler of the bodies) and need no cap.
fn at_shear_rate(s: &mut Scene, rate: f64, holding: Holding) {
    let k = s.flow.shear_rate_per_s / rate;
    s.flow.shear_rate_per_s = rate;
    s.time.dt_s *= k;
    if holding == Holding::Tie {
        s.time.dt_s = s.time.dt_s.min(MAX_DT_S);
    }
    s.time.end_s *= k;
    s.time.average_from_s *= k;
}

/// Step (s) above which a deforming case's implicit elastic step is preconditioned
/// (`time.elastic_preconditioner`). Measured on the settled doublet (2026-12-20): at 5 1/s
/// (2 ms) 8 steps cost the same with it and without (10.3 and 10.9 s/step, GMRES 800 and 2,158);
/// at 1.6 1/s (6.25 ms) GMRES without it stops at its cap of 408 iterations.
const PRECONDITION_ABOVE_S: f64 = 3e-3;

/// Largest step of a shear-rate case (s).
const MAX_DT_S: f64 = 0.05;

/// Runs (or resumes, or reads back) every case in `root/case-<label>/`, `jobs` at a time. Cases
/// that start settled and have no checkpoint of their own start from the doublet settled once
/// in `root/settle/` ([`settle`]).
pub fn run_cases(cases: &[Case], root: &Path, jobs: usize) -> Result<Vec<Result<Summary>>> {
    let dir = |c: &Case| root.join(format!("case-{}", c.label));
    let fresh = |c: &Case| !Checkpoint::read(&dir(c)).is_ok_and(|ck| ck.scene == c.scene);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(jobs).build()?;
    let start = if cases.iter().any(|c| c.settled && fresh(c)) {
        let d = root.join("settle");
        Some(
            pool.install(|| settle(&d))
                .with_context(|| format!("settling the doublet in {}", d.display()))?,
        )
    } else {
        None
    };
    Ok(pool.install(|| {
        cases
            .par_iter()
            .map(|c| run_case(c, &dir(c), if c.settled { start.as_ref() } else { None }))
            .collect()
    }))
}

/// Runs (or resumes, or reads back) one case in `dir`; a fresh one from `start` when given
/// ([`start_from`]).
fn run_case(case: &Case, dir: &Path, start: Option<&SimState>) -> Result<Summary> {
    let mut run = match Checkpoint::read(dir) {
        Ok(ck) if ck.scene == case.scene => Run::resume(dir, None)?,
        _ => {
            // no checkpoint, or one of another scene: start afresh
            let _ = std::fs::remove_file(dir.join(ifem_core::checkpoint::FILE_NAME));
            let mut run = Run::new(case.scene.clone(), Some(dir.to_path_buf()), &Default::default())?;
            if let Some(s) = start {
                start_from(&mut run, s)?;
            }
            run
        }
    };
    let resumed = run.sim.steps;
    if run.finished() {
        eprintln!("sweep: case {}: finished earlier, read back", case.label);
    } else if resumed > 0 {
        eprintln!("sweep: case {}: resumed at step {resumed} of {}", case.label, run.total_steps());
    }
    while !run.finished() {
        run.step()?;
    }
    let s = run.finish()?;
    eprintln!(
        "sweep: case {}: µ = {:.4e} Pa·s (relative {:.4}), {} steps, {:.2} s/step",
        case.label,
        s.tube.as_ref().map_or(s.mu_eff_pa_s, |t| t.mu_app_pa_s),
        s.tube.as_ref().map_or(s.mu_relative, |t| t.mu_rel),
        s.steps,
        s.seconds_per_step
    );
    Ok(s)
}

/// Runs a sweep (resuming, reading finished cases back), writes `<out>/<sweep>.csv` and
/// `<out>/<sweep>.png`, and returns every case with its summary or error.
pub fn sweep(args: &Options) -> Result<Vec<(Case, Result<Summary>)>> {
    anyhow::ensure!(args.jobs >= 1, "--jobs must be at least 1");
    let cases = cases(args)?;
    let name = args.kind.to_possible_value().expect("named").get_name().to_string();
    let root = args.out.join(&name);
    ifem_core::output::prepare_dir(&root)?;
    eprintln!("sweep: {name}: {} cases, {} at a time, in {}", cases.len(), args.jobs, root.display());
    let results: Vec<(usize, Result<Summary>)> =
        run_cases(&cases, &root, args.jobs)?.into_iter().enumerate().collect();
    let mut csv = String::from(
        "# each case is a full run; its parameter set is in the last column\ncase,value,mu_pa_s,mu_relative,adhesion_energy_final_aj,max_volume_drift,haematocrit,steps,seconds_per_step,status,parameter_set\n",
    );
    let mut points: Vec<Point> = Vec::new();
    let mut failed = 0;
    for (i, r) in &results {
        let c = &cases[*i];
        match r {
            Ok(s) => {
                let (mu, rel) =
                    s.tube.as_ref().map_or((s.mu_eff_pa_s, s.mu_relative), |t| (t.mu_app_pa_s, t.mu_rel));
                csv.push_str(&format!(
                    "{},{},{mu:.6e},{rel:.6},{:.6e},{:.3e},{:.4},{},{:.3},ok,\"{}\"\n",
                    c.label,
                    c.value,
                    s.adhesion_energy_final,
                    s.max_volume_drift,
                    s.haematocrit,
                    s.steps,
                    s.seconds_per_step,
                    s.parameter_set
                ));
                points.push(Point {
                    value: c.value,
                    mu_relative: rel,
                    dt_s: s.dt_s,
                    haematocrit: s.haematocrit,
                    parameter_set: s.parameter_set.clone(),
                });
            }
            Err(e) => {
                failed += 1;
                eprintln!("sweep: case {} failed: {e:#}", c.label);
                csv.push_str(&format!(
                    "{},{},,,,,,,,\"failed: {}\",\n",
                    c.label,
                    c.value,
                    format!("{e:#}").replace('"', "'")
                ));
            }
        }
    }
    let table = args.out.join(format!("{name}.csv"));
    write_atomic(&table, csv.as_bytes())?;
    points.sort_by(|a, b| a.value.total_cmp(&b.value));
    if !points.is_empty() {
        plot::figure(
            &args.out.join(format!("{name}.png")),
            &figure(
                args.kind,
                base_description(args.cells, args.holding.unwrap_or(default_holding(args.kind, args.cells))),
                &points,
            ),
        )?;
    }
    eprintln!("sweep: table {}, plot {}", table.display(), args.out.join(format!("{name}.png")).display());
    let _ = failed;
    let mut results = results;
    results.sort_by_key(|(i, _)| *i);
    Ok(cases.into_iter().zip(results.into_iter().map(|(_, r)| r)).collect())
}

/// One finished case as plotted.
#[derive(Debug, Clone)]
pub struct Point {
    /// The swept value (abscissa).
    pub value: f64,
    /// µ_eff/µ (box) or µ_rel (tube).
    pub mu_relative: f64,
    /// Its time step (s).
    pub dt_s: f64,
    /// Its haematocrit.
    pub haematocrit: f64,
    /// Its parameter set (`Summary::parameter_set`).
    pub parameter_set: String,
}

/// The part of a parameter set before its first `;`: which parameters (the paper's printed
/// values or coarse-grained aggregation).
fn parameter_family(p: &str) -> &str {
    p.split(';').next().unwrap_or(p).trim()
}

/// The plot of a sweep: our points (each case's step beside it when the steps differ), a caption
/// naming the parameter set, and beside ours what the paper gives for the same curve — a
/// reference line where one exists, otherwise its trend in words (Figs. 12, 17 and 21 print no
/// values).
pub fn figure(kind: Kind, base: &str, points: &[Point]) -> plot::Figure {
    let xy: Vec<(f64, f64)> = points.iter().map(|p| (p.value, p.mu_relative)).collect();
    let mut families: Vec<&str> = points.iter().map(|p| parameter_family(&p.parameter_set)).collect();
    families.dedup();
    let caption = format!("parameter set: {}", families.join(" / "));
    let steps_differ = points.windows(2).any(|w| (w[0].dt_s - w[1].dt_s).abs() > 1e-12);
    let dt_note = match points.first() {
        Some(p) if !steps_differ => format!("; dt = {} s in every case", p.dt_s),
        _ => String::new(),
    };
    let phi = points.first().map_or(f64::NAN, |p| p.haematocrit);
    let mut ours = plot::Series::new("ours", &xy, plot::Style::Line);
    if kind == Kind::Diameter {
        ours = ours
            .with_point_labels(points.iter().map(|p| format!("φ {:.1} %", 100.0 * p.haematocrit)).collect());
    } else if steps_differ {
        ours = ours.with_point_labels(points.iter().map(|p| format!("dt {} s", p.dt_s)).collect());
    }
    let (title, x_label, y_label, label, notes, reference) = match kind {
        Kind::ShearRate => (
            "µ_eff/µ against shear rate (paper Fig. 12)",
            "shear rate (1/s)",
            "µ_eff/µ (relative viscosity, –)",
            format!("ours: {base} (sheared box), φ = {:.1} %, equal total strain{dt_note}", 100.0 * phi),
            vec![
                "paper Fig. 12 (10 cells, φ ≈ 33 %): µ_eff falls with the shear rate, with a large drop between 0.5 and 3 1/s; the figure prints no values, so no paper curve is drawn".to_string(),
                "paper Table 2 (those 10 cells at 0.5 1/s, 88,200 nodes): µ_eff = 0.124 poise = 12.4 µ, far above this scale and not comparable at this φ".to_string(),
            ],
            None,
        ),
        Kind::Stiffness => (
            "µ_eff/µ against cell stiffness at 2.5 1/s (paper Fig. 17)",
            "shear modulus relative to normal cells, G/G_normal (–)",
            "µ_eff/µ (relative viscosity, –)",
            format!("ours: {base} (sheared box), φ = {:.1} %{dt_note}", 100.0 * phi),
            vec![
                "paper Fig. 17 (7 cells at 2.5 1/s): µ_eff rises with the stiffness, close to exponentially; no printed values, so no paper curve is drawn".to_string(),
                format!(
                    "for scale, paper eq. 21 (Einstein, dilute rigid spheres): 1 + 2.5φ = {:.3} at this φ, below this scale",
                    1.0 + 2.5 * phi
                ),
            ],
            None,
        ),
        Kind::Diameter => (
            "relative apparent viscosity against tube diameter (paper Fig. 21)",
            "tube diameter D (µm)",
            "µ_rel = µ_app/µ_app(plasma) (–)",
            format!("ours: tube-app's default cells in every tube, haematocrit φ beside each point{dt_note}"),
            vec![
                "paper Fig. 21 (3–24 cells at about 20 % haematocrit, D = 11–30 µm): µ_rel rises with D; no printed values, so no paper curve is drawn".to_string(),
            ],
            Some(("plasma alone (Hagen–Poiseuille, eqs. 22–23): µ_rel = 1", 1.0)),
        ),
    };
    ours.label = label;
    let mut series = vec![ours];
    if let (Some((text, y)), Some(a), Some(b)) = (reference, xy.first(), xy.last()) {
        series.push(plot::Series::new(text, &[(a.0, y), (b.0, y)], plot::Style::Dashed));
    }
    plot::Figure {
        title: title.into(),
        caption,
        x_label: x_label.into(),
        y_label: y_label.into(),
        series,
        notes,
    }
}

#[cfg(test)]
mod tests;
