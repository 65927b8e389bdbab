//! shear-app: red cells in the paper's sheared box (§3.1–3.2) and the effective viscosity of
//! eq. 20, the adhesion energy and the cells' motion over time.
//!
//! `cargo run --release -p shear-app` runs the embedded default scene (`scenes/default.toml`);
//! `--scene FILE` runs any scene; `--resume DIR` continues a checkpointed run. Progress (a bar on
//! a terminal, log lines otherwise) goes to stderr; `--json` prints one JSON summary on stdout.
//! Outputs in `<out>/`: `observables.csv`, `fluid.pvd` + `cells.pvd` with `fields/*.vtu`
//! (ParaView), `checkpoint.msgpack`, `mu_eff.png`, `adhesion_energy.png`, `summary.json`.

use std::process::ExitCode;

use anyhow::{Context, Result};

use ifem_app::{CommonArgs, SceneOptions, set_positive};
use ifem_core::scene::Scene;

/// The embedded default scene.
const DEFAULT_SCENE: &str = include_str!("../scenes/default.toml");

/// Red cells in a sheared box: effective viscosity (eq. 20), adhesion energy, cell motion.
#[derive(Debug, clap::Parser)]
#[command(version, about)]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    #[command(flatten)]
    own: BoxOptions,
}

/// The sheared box's own scene options.
#[derive(Debug, clap::Args)]
struct BoxOptions {
    /// Overrides flow.shear_rate_per_s (1/s).
    #[arg(long, allow_negative_numbers = true)]
    shear_rate: Option<f64>,
    /// Overrides domain.elements: NX,NY,NZ.
    #[arg(long, value_delimiter = ',')]
    elements: Option<Vec<usize>>,
    /// Overrides domain.band_ratio (element size ratio outside/inside the refined band; 1 = uniform).
    #[arg(long, allow_negative_numbers = true)]
    band_refinement: Option<f64>,
}

impl SceneOptions for BoxOptions {
    fn apply(&self, s: &mut Scene) -> Result<()> {
        set_positive(&mut s.flow.shear_rate_per_s, "--shear-rate", self.shear_rate, "1/s")?;
        if self.elements.is_none() && self.band_refinement.is_none() {
            return Ok(());
        }
        let d =
            s.domain_mut().context("--elements and --band-refinement need a sheared-box scene ([domain])")?;
        if let Some(r) = self.band_refinement {
            anyhow::ensure!(
                r >= 1.0 && r.is_finite(),
                "--band-refinement must be a finite ratio >= 1, got {r}"
            );
            d.band_ratio = r;
        }
        if let Some(e) = &self.elements {
            anyhow::ensure!(
                e.len() == 3 && e.iter().all(|&n| n >= 1),
                "--elements needs three positive counts NX,NY,NZ, got {e:?}"
            );
            d.elements = [e[0], e[1], e[2]];
        }
        Ok(())
    }
}

fn main() -> ExitCode {
    let (args, given) = ifem_app::parse::<Args>();
    ifem_app::main("shear-app", &args.common, &args.own, &given, DEFAULT_SCENE)
}
