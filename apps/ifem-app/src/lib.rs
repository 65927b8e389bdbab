//! The shared front end of the ifem-blood apps (`shear-app`, `tube-app`): the options every app
//! has, the progress display, and the run loop with resume, the last good state on failure and
//! the JSON summary. An app adds its own scene overrides and calls [`main`].
//!
//! Progress goes to stderr: a bar (steps, steps per second, ETA, simulated time, the viscosity
//! observable, the adhesion energy) on a terminal, a log line every 5 % otherwise, nothing with
//! `--quiet`. With `--json` stdout carries only the summary.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use clap::parser::ValueSource;
use clap::{Args, Parser, ValueEnum};
use ifem_core::run::Run;
use ifem_core::scene::Scene;
use ifem_fluid::{SolverKind, SolverOptions};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Options every app has.
#[derive(Debug, Args)]
pub struct CommonArgs {
    /// Scene file (TOML); default: the app's embedded scene.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Output directory (overrides the scene's output.dir).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Overrides time.end_s (s).
    #[arg(long, allow_negative_numbers = true)]
    pub end_time: Option<f64>,
    /// Overrides time.dt_s (s).
    #[arg(long, allow_negative_numbers = true)]
    pub dt: Option<f64>,
    /// Overrides flow.viscosity_pa_s (Pa·s).
    #[arg(long, allow_negative_numbers = true)]
    pub viscosity: Option<f64>,
    /// Linear solver.
    #[arg(long, value_enum, default_value_t = Solver::Auto)]
    pub solver: Solver,
    /// Remove all cells (plasma only: the viscosity observable is the plasma's, up to the mesh's
    /// error in a tube).
    #[arg(long)]
    pub no_cells: bool,
    /// Print one JSON object on stdout (progress stays on stderr).
    #[arg(long)]
    pub json: bool,
    /// No progress bar and no log lines on stderr (errors still go there).
    #[arg(long)]
    pub quiet: bool,
    /// Continue the run checkpointed in DIR (its scene and outputs; no scene options allowed).
    #[arg(long, value_name = "DIR")]
    pub resume: Option<PathBuf>,
    /// Start again in an output directory that holds the checkpoint of an unfinished run.
    #[arg(long)]
    pub overwrite: bool,
}

/// The fluid solver (`--solver`), [`SolverKind`] on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Solver {
    /// Direct up to 130,000 unknowns, iterative above.
    Auto,
    /// Sparse LDLᵀ kept for the run.
    Direct,
    /// FGMRES with the block AMG preconditioner.
    Iterative,
}

impl From<Solver> for SolverKind {
    fn from(s: Solver) -> Self {
        match s {
            Solver::Auto => SolverKind::Auto,
            Solver::Direct => SolverKind::Direct,
            Solver::Iterative => SolverKind::Iterative,
        }
    }
}

/// An app's own scene options: how they change the scene (after the common ones).
pub trait SceneOptions {
    /// Applies the given options to `scene`.
    fn apply(&self, scene: &mut Scene) -> Result<()>;
}

/// Options that may go with `--resume` (they do not change the checkpointed scene).
const RESUMABLE: [&str; 4] = ["resume", "solver", "json", "quiet"];

/// Parses the command line of an app; returns the options and the names (`--name`) of the scene
/// options given on it (refused with `--resume`: every option but [`RESUMABLE`]).
pub fn parse<P: Parser>() -> (P, Vec<String>) {
    let command = P::command();
    let matches = command.clone().get_matches();
    let given = matches
        .ids()
        .filter(|id| matches.value_source(id.as_str()) == Some(ValueSource::CommandLine))
        .filter(|id| !RESUMABLE.contains(&id.as_str()))
        .filter_map(|id| command.get_arguments().find(|a| a.get_id() == id))
        .map(|a| format!("--{}", a.get_long().unwrap_or(a.get_id().as_str())))
        .collect();
    match P::from_arg_matches(&matches) {
        Ok(p) => (p, given),
        Err(e) => e.exit(),
    }
}

/// Sets `field` to the command-line value `v` when given, if it is positive and finite.
pub fn set_positive(field: &mut f64, name: &str, v: Option<f64>, unit: &str) -> Result<()> {
    if let Some(v) = v {
        anyhow::ensure!(v > 0.0 && v.is_finite(), "{name} must be positive and finite ({unit}), got {v}");
        *field = v;
    }
    Ok(())
}

impl CommonArgs {
    /// The scene: the file given or the embedded default, with the common overrides and then
    /// the app's own (`own`) applied.
    pub fn scene(&self, embedded: &str, own: &impl SceneOptions) -> Result<Scene> {
        let text = match &self.scene {
            Some(p) => {
                std::fs::read_to_string(p).with_context(|| format!("reading scene {}", p.display()))?
            }
            None => embedded.to_string(),
        };
        let name = self.scene.as_ref().map_or("embedded default scene".into(), |p| p.display().to_string());
        let mut s = Scene::from_toml(&text).with_context(|| format!("scene {name}"))?;
        set_positive(&mut s.flow.viscosity_pa_s, "--viscosity", self.viscosity, "Pa·s")?;
        set_positive(&mut s.time.end_s, "--end-time", self.end_time, "s")?;
        if self.end_time.is_some() {
            s.time.average_from_s = s.time.average_from_s.min(0.5 * s.time.end_s);
        }
        set_positive(&mut s.time.dt_s, "--dt", self.dt, "s")?;
        own.apply(&mut s)?;
        if self.no_cells {
            s.cells.place.clear();
            s.cells.rouleau.clear();
        }
        Ok(s)
    }
}

/// Progress on stderr: a bar on a terminal, log lines otherwise; nothing with `--quiet`.
pub struct Progress {
    app: &'static str,
    bar: ProgressBar,
    quiet: bool,
}

impl Progress {
    /// A progress display for `app`.
    pub fn new(app: &'static str, quiet: bool) -> Self {
        let target = if quiet { ProgressDrawTarget::hidden() } else { ProgressDrawTarget::stderr() };
        Self { app, bar: ProgressBar::with_draw_target(None, target), quiet }
    }

    /// A log line that does not garble the bar.
    pub fn log(&self, s: impl AsRef<str>) {
        if self.quiet {
        } else if self.bar.is_hidden() {
            eprintln!("{}: {}", self.app, s.as_ref());
        } else {
            self.bar.println(format!("{}: {}", self.app, s.as_ref()));
        }
    }

    fn setting_up(&self) {
        let style =
            ProgressStyle::with_template("{spinner} [{elapsed_precise}] {msg}").expect("valid template");
        self.bar.set_style(style);
        self.bar.set_message("setting up (mesh, cells, factorization of the fluid operator)");
        self.bar.enable_steady_tick(Duration::from_millis(250));
    }

    fn start(&self, done: usize, total: usize) {
        self.bar.disable_steady_tick();
        self.bar.set_message("");
        self.bar.set_length(total as u64);
        self.bar.set_position(done as u64);
        self.bar.reset_eta();
        let style = ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} steps ({per_sec}, ETA {eta}) {msg}",
        )
        .expect("valid template");
        self.bar.set_style(style);
    }
}

/// The error and its causes joined by ": ", each cause left out when the message before it
/// already ends with it (the library's errors print their source in their own message).
pub fn chain(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if !out.ends_with(&text) {
            if !out.is_empty() {
                out.push_str(": ");
            }
            out.push_str(&text);
        }
    }
    out
}

/// Runs an app on its `embedded` default scene (or `--scene`), with the common options and the
/// app's own (`own`); `given` names the scene options given on the command line ([`parse`]),
/// refused with `--resume`. Errors are printed on stderr and give exit status 1.
pub fn main(
    app: &'static str,
    common: &CommonArgs,
    own: &impl SceneOptions,
    given: &[String],
    embedded: &str,
) -> ExitCode {
    let progress = Progress::new(app, common.quiet);
    match execute(common, own, given, embedded, &progress) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            progress.bar.abandon();
            eprintln!("{app}: error: {}", chain(&e));
            ExitCode::FAILURE
        }
    }
}

fn execute(
    common: &CommonArgs,
    own: &impl SceneOptions,
    given: &[String],
    embedded: &str,
    progress: &Progress,
) -> Result<()> {
    let t0 = Instant::now();
    let mut run = match &common.resume {
        Some(dir) => {
            anyhow::ensure!(
                given.is_empty(),
                "the argument '--resume <DIR>' cannot be used with {}: a resumed run continues its checkpointed scene",
                given.join(", ")
            );
            progress.setting_up();
            let solver = (common.solver != Solver::Auto).then_some(common.solver.into());
            let run =
                Run::resume(dir, solver).with_context(|| format!("resuming the run in {}", dir.display()))?;
            progress.log(format!(
                "resumed at step {} of {} (t = {:.4} s)",
                run.sim.steps,
                run.total_steps(),
                run.sim.time
            ));
            run
        }
        None => {
            let scene = common.scene(embedded, own)?;
            scene.validate().context("scene after command-line overrides")?;
            let out = common.out.clone().unwrap_or_else(|| PathBuf::from(&scene.output.dir));
            progress
                .log(format!("scene: {}", if scene.title.is_empty() { "(untitled)" } else { &scene.title }));
            if common.overwrite {
                let ck = out.join(ifem_core::checkpoint::FILE_NAME);
                if ck.exists() {
                    std::fs::remove_file(&ck).with_context(|| format!("removing {}", ck.display()))?;
                }
            }
            progress.setting_up();
            let solver = SolverOptions { kind: common.solver.into(), ..Default::default() };
            Run::new(scene, Some(out), &solver).context("setting up the run")?
        }
    };
    let out = run.out_dir().map(|p| p.to_path_buf()).unwrap_or_default();
    progress.log(format!(
        "{} fluid nodes, {} cells, dt = {} s, end {} s; set up in {:.2} s",
        run.sim.flow.disc.mesh.n_nodes(),
        run.sim.n_cells(),
        run.scene.time.dt_s,
        run.scene.time.end_s,
        t0.elapsed().as_secs_f64()
    ));
    for r in &run.effects.reasons {
        progress.log(r);
    }
    if let Some(c) = run.sim.constraint() {
        progress.log(format!(
            "rigid cells: {} markers per cell, at least {} element extents ({:.3} × {:.3} × {:.3} µm) apart; fluid operator {} once",
            c.markers.len(),
            c.spacing.0,
            c.spacing.1.x,
            c.spacing.1.y,
            c.spacing.1.z,
            if run.sim.flow.linear_solver().is_direct() { "factored" } else { "preconditioned (AMG)" }
        ));
    }
    if let Some(i) = &run.interaction {
        progress.log(format!("interaction: {i}"));
    }
    progress.log(format!("parameter set: {}", run.parameter_set));
    let total = run.total_steps();
    let every = (total / 20).max(1);
    let first = run.sim.steps;
    let symbol = if run.scene.tube().is_some() { "µ_app" } else { "µ_eff" };
    progress.start(first, total);
    while !run.finished() {
        let next = run.sim.steps + 1;
        let r = run.step().with_context(|| format!("step {next} (outputs in {})", out.display()))?;
        let (time, mu, ead) = (r.time, r.viscosity, r.adhesion_energy);
        let drift = r.relative_volumes.iter().map(|v| (v - 1.0).abs()).fold(0.0, f64::max);
        let area = r.relative_areas.iter().map(|a| (a - 1.0).abs()).fold(0.0, f64::max);
        let radial = r.radial_distance.map(|d| format!("  r̄ = {d:.3} µm")).unwrap_or_default();
        let solve = r
            .constraint
            .map(|c| {
                let local =
                    if c.local_solves > 0 { format!(" (+{} local)", c.local_solves) } else { String::new() };
                format!("  constraint: {} its, {} Stokes solves{local}", c.iterations, c.stokes_solves)
            })
            .unwrap_or_default();
        let solve = match run.sim.last_elastic() {
            Some(e) => {
                format!("  max |ΔA/A| = {area:.1e}  implicit: {} Newton, {} GMRES its", e.newton, e.krylov)
            }
            None => solve,
        };
        let k = run.sim.steps;
        progress
            .bar
            .set_message(format!("t = {time:.4} s, {symbol} = {mu:.4e} Pa·s, E_ad = {ead:.3e} aJ{radial}"));
        progress.bar.set_position(k as u64);
        if progress.bar.is_hidden() && (k % every == 0 || k == total) {
            let per = run.elapsed() / (k - first) as f64;
            progress.log(format!(
                "step {k}/{total}  t = {time:.4} s  {symbol} = {mu:.4e} Pa·s  E_ad = {ead:.3e} aJ{radial}  max |ΔV/V| = {drift:.1e}{solve}  {per:.2} s/step  ETA {:.0} s",
                per * (total - k) as f64
            ));
        }
    }
    progress.bar.finish_and_clear();
    let summary = run.finish().context("writing the summary")?;
    let tube = summary.tube.as_ref().map(|t| {
        format!(
            "; µ_app/µ_app(plasma) = {:.4}, radial distance {:.3} → {:.3} µm, cell-free layer {:.3} µm",
            t.mu_rel, t.radial_distance_initial_um, t.radial_distance_final_um, t.cell_free_layer_um
        )
    });
    progress.log(format!(
        "{symbol} = {:.6e} Pa·s ({symbol}/µ = {:.4}, averaged over t ≥ {} s){}, adhesion energy {:.4e} aJ, max volume drift {:.2e}, {:.2} s/step; outputs in {}",
        summary.mu_eff_pa_s,
        summary.mu_relative,
        run.scene.time.average_from_s,
        tube.unwrap_or_default(),
        summary.adhesion_energy_final,
        summary.max_volume_drift,
        summary.seconds_per_step,
        out.display()
    ));
    if common.json {
        println!("{}", serde_json::to_string(&summary)?);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_cause_already_in_its_parents_message_is_printed_once() {
        #[derive(Debug)]
        struct Inner;
        impl std::fmt::Display for Inner {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "the factor needs 17.6 GB")
            }
        }
        impl std::error::Error for Inner {}
        #[derive(Debug)]
        struct Outer(Inner);
        impl std::fmt::Display for Outer {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "linear solver: {}", self.0)
            }
        }
        impl std::error::Error for Outer {
            fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
                Some(&self.0)
            }
        }
        let e = anyhow::Error::new(Outer(Inner)).context("setting up the run");
        assert_eq!(super::chain(&e), "setting up the run: linear solver: the factor needs 17.6 GB");
        let plain = anyhow::anyhow!("no file").context("reading the scene");
        assert_eq!(super::chain(&plain), "reading the scene: no file");
    }
}
