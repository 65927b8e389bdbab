//! shear-app: red cells in the paper's sheared box (§3.1–3.2) and the effective viscosity of
//! eq. 20, the adhesion energy and the cells' motion over time.
//!
//! `cargo run --release -p shear-app` runs the embedded default scene (`scenes/default.toml`);
//! `--scene FILE` runs any scene; `--resume DIR` continues a checkpointed run. Progress (a bar on
//! a terminal, log lines otherwise) goes to stderr; `--json` prints one JSON summary on stdout.
//! Outputs in `<out>/`: `observables.csv`, `fluid.pvd` + `cells.pvd` with `fields/*.vtu`
//! (ParaView), `checkpoint.msgpack`, `mu_eff.png`, `adhesion_energy.png`, `summary.json`.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Parser;
use ifem_core::run::Run;
use ifem_core::scene::Scene;
use ifem_fluid::{SolverKind, SolverOptions};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// The embedded default scene.
const DEFAULT_SCENE: &str = include_str!("../scenes/default.toml");

/// Red cells in a sheared box: effective viscosity (eq. 20), adhesion energy, cell motion.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Args {
    /// Scene file (TOML); default: the embedded 2-cell rouleau (scenes/default.toml).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Output directory (overrides the scene's output.dir).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Overrides flow.shear_rate_per_s (1/s).
    #[arg(long, allow_negative_numbers = true)]
    shear_rate: Option<f64>,
    /// Overrides flow.viscosity_pa_s (Pa·s).
    #[arg(long, allow_negative_numbers = true)]
    viscosity: Option<f64>,
    /// Overrides domain.elements: NX,NY,NZ.
    #[arg(long, value_delimiter = ',')]
    elements: Option<Vec<usize>>,
    /// Overrides domain.band_ratio (element size ratio outside/inside the refined band; 1 = uniform).
    #[arg(long, allow_negative_numbers = true)]
    band_refinement: Option<f64>,
    /// Overrides time.end_s (s).
    #[arg(long, allow_negative_numbers = true)]
    end_time: Option<f64>,
    /// Overrides time.dt_s (s).
    #[arg(long, allow_negative_numbers = true)]
    dt: Option<f64>,
    /// Remove all cells (plasma only: µ_eff = µ).
    #[arg(long)]
    no_cells: bool,
    /// Linear solver: auto, direct or iterative.
    #[arg(long, default_value = "auto", value_parser = parse_solver)]
    solver: SolverKind,
    /// Print one JSON object on stdout (logs stay on stderr).
    #[arg(long)]
    json: bool,
    /// No progress bar and no log lines on stderr (errors still go there).
    #[arg(long)]
    quiet: bool,
    /// Continue the run checkpointed in DIR (its scene and outputs; no scene options allowed).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["scene", "out", "shear_rate", "viscosity", "elements", "band_refinement", "end_time", "dt", "no_cells", "overwrite"])]
    resume: Option<PathBuf>,
    /// Start again in an output directory that holds the checkpoint of an unfinished run.
    #[arg(long)]
    overwrite: bool,
}

fn parse_solver(s: &str) -> Result<SolverKind, String> {
    match s {
        "auto" => Ok(SolverKind::Auto),
        "direct" => Ok(SolverKind::Direct),
        "iterative" => Ok(SolverKind::Iterative),
        other => Err(format!("unknown solver `{other}` (expected auto, direct or iterative)")),
    }
}

fn positive(name: &str, v: Option<f64>, unit: &str) -> Result<()> {
    if let Some(v) = v {
        anyhow::ensure!(v > 0.0 && v.is_finite(), "{name} must be positive and finite ({unit}), got {v}");
    }
    Ok(())
}

fn scene(args: &Args) -> Result<Scene> {
    let text = match &args.scene {
        Some(p) => std::fs::read_to_string(p).with_context(|| format!("reading scene {}", p.display()))?,
        None => DEFAULT_SCENE.to_string(),
    };
    let name = args.scene.as_ref().map_or("embedded default scene".into(), |p| p.display().to_string());
    let mut s = Scene::from_toml(&text).with_context(|| format!("scene {name}"))?;
    positive("--shear-rate", args.shear_rate, "1/s")?;
    positive("--viscosity", args.viscosity, "Pa·s")?;
    positive("--end-time", args.end_time, "s")?;
    positive("--dt", args.dt, "s")?;
    if let Some(r) = args.band_refinement {
        anyhow::ensure!(r >= 1.0 && r.is_finite(), "--band-refinement must be a finite ratio >= 1, got {r}");
        s.domain.band_ratio = r;
    }
    if let Some(e) = &args.elements {
        anyhow::ensure!(
            e.len() == 3 && e.iter().all(|&n| n >= 1),
            "--elements needs three positive counts NX,NY,NZ, got {e:?}"
        );
        s.domain.elements = [e[0], e[1], e[2]];
    }
    if let Some(v) = args.shear_rate {
        s.flow.shear_rate_per_s = v;
    }
    if let Some(v) = args.viscosity {
        s.flow.viscosity_pa_s = v;
    }
    if let Some(v) = args.end_time {
        s.time.end_s = v;
        s.time.average_from_s = s.time.average_from_s.min(0.5 * v);
    }
    if let Some(v) = args.dt {
        s.time.dt_s = v;
    }
    if args.no_cells {
        s.cells.place.clear();
        s.cells.rouleau.clear();
    }
    s.validate().context("scene after command-line overrides")?;
    Ok(s)
}

/// Progress on stderr: a bar on a terminal, log lines otherwise; nothing with `--quiet`.
struct Progress {
    bar: ProgressBar,
    quiet: bool,
}

impl Progress {
    fn new(quiet: bool) -> Self {
        let target = if quiet { ProgressDrawTarget::hidden() } else { ProgressDrawTarget::stderr() };
        let bar = ProgressBar::with_draw_target(None, target);
        Self { bar, quiet }
    }

    /// A log line that does not garble the bar.
    fn log(&self, s: impl AsRef<str>) {
        if self.quiet {
        } else if self.bar.is_hidden() {
            eprintln!("shear-app: {}", s.as_ref());
        } else {
            self.bar.println(format!("shear-app: {}", s.as_ref()));
        }
    }

    /// A spinner while the run is set up (meshes, cell model, the first factorization).
    fn setting_up(&self) {
        let style =
            ProgressStyle::with_template("{spinner} [{elapsed_precise}] {msg}").expect("valid template");
        self.bar.set_style(style);
        self.bar.set_message("setting up (mesh, cells, factorization of the fluid operator)");
        self.bar.enable_steady_tick(std::time::Duration::from_millis(250));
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

fn main() -> ExitCode {
    let args = Args::parse();
    let progress = Progress::new(args.quiet);
    match run(&args, &progress) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            progress.bar.abandon();
            eprintln!("shear-app: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &Args, progress: &Progress) -> Result<()> {
    let t0 = Instant::now();
    progress.setting_up();
    let mut run = match &args.resume {
        Some(dir) => {
            let solver = (args.solver != SolverKind::Auto).then_some(args.solver);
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
            let scene = scene(args)?;
            let out = args.out.clone().unwrap_or_else(|| PathBuf::from(&scene.output.dir));
            progress
                .log(format!("scene: {}", if scene.title.is_empty() { "(untitled)" } else { &scene.title }));
            if args.overwrite {
                let ck = out.join(ifem_core::checkpoint::FILE_NAME);
                if ck.exists() {
                    std::fs::remove_file(&ck).with_context(|| format!("removing {}", ck.display()))?;
                }
            }
            let solver = SolverOptions { kind: args.solver, ..Default::default() };
            Run::new(scene, Some(out), &solver).context("setting up the run")?
        }
    };
    let out = run.out_dir().map(|p| p.to_path_buf()).unwrap_or_default();
    progress.log(format!(
        "box {:?} µm, {} fluid nodes, {} cells, shear rate {} 1/s, dt = {} s, end {} s; set up in {:.2} s",
        run.scene.domain.size_um,
        run.sim.flow.disc.mesh.n_nodes(),
        run.sim.n_cells(),
        run.scene.flow.shear_rate_per_s,
        run.scene.time.dt_s,
        run.scene.time.end_s,
        t0.elapsed().as_secs_f64()
    ));
    for r in &run.effects.reasons {
        progress.log(r);
    }
    if let Some(i) = &run.interaction {
        progress.log(format!("interaction: {i}"));
    }
    progress.log(format!("parameter set: {}", run.parameter_set));
    let total = run.total_steps();
    let every = (total / 20).max(1);
    let first = run.sim.steps;
    progress.start(first, total);
    while !run.finished() {
        let next = run.sim.steps + 1;
        let r = run.step().with_context(|| format!("step {next} (outputs in {})", out.display()))?;
        let (time, mu, ead) = (r.time, r.mu_eff, r.adhesion_energy);
        let drift = r.relative_volumes.iter().map(|v| (v - 1.0).abs()).fold(0.0, f64::max);
        let k = run.sim.steps;
        progress.bar.set_message(format!("t = {time:.4} s, µ_eff = {mu:.4e} Pa·s, E_ad = {ead:.3e} aJ"));
        progress.bar.set_position(k as u64);
        if progress.bar.is_hidden() && (k % every == 0 || k == total) {
            let per = run.elapsed() / (k - first) as f64;
            progress.log(format!(
                "step {k}/{total}  t = {time:.4} s  µ_eff = {mu:.4e} Pa·s  E_ad = {ead:.3e} aJ  max |ΔV/V| = {drift:.1e}  {per:.2} s/step  ETA {:.0} s",
                per * (total - k) as f64
            ));
        }
    }
    progress.bar.finish_and_clear();
    let summary = run.finish().context("writing the summary")?;
    progress.log(format!(
        "µ_eff = {:.6e} Pa·s (µ_eff/µ = {:.4}, averaged over t ≥ {} s), adhesion energy {:.4e} aJ, max volume drift {:.2e}, {:.2} s/step; outputs in {}",
        summary.mu_eff_pa_s,
        summary.mu_relative,
        run.scene.time.average_from_s,
        summary.adhesion_energy_final,
        summary.max_volume_drift,
        summary.seconds_per_step,
        out.display()
    ));
    if args.json {
        println!("{}", serde_json::to_string(&summary)?);
    }
    Ok(())
}
