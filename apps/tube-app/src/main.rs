//! tube-app: red cells flowing through a tube (paper §3.4, Figs. 18–21): the apparent viscosity of
//! eq. 23, `µ_app = (Δp/ΔL) π r⁴ / (8 Q)`, the relative viscosity, the radial average distance of
//! the cells from the axis (Fig. 20a) and the cell-free layer, over time.
//!
//! `cargo run --release -p tube-app` runs the embedded default scene (`scenes/default.toml`: a
//! 15 µm tube with three cells, the paper's inflow of mean 10 µm/s); `--scene FILE` runs any tube
//! scene (`[tube]` table), `--resume DIR` continues a checkpointed run, `--json` prints the
//! summary (`mu_app_pa_s`, `mu_rel`, `radial_distance_final_um`, `cell_free_layer_um`,
//! `parameter_set`, …) on stdout. Outputs as shear-app's, with `mu_app.png` and
//! `radial_distance.png`.

use std::process::ExitCode;

use anyhow::Result;
use clap::ValueEnum;
use ifem_app::{CommonArgs, SceneOptions, set_positive};
use ifem_core::geometry::TubeDrive;
use ifem_core::scene::Scene;

/// The embedded default scene.
const DEFAULT_SCENE: &str = include_str!("../scenes/default.toml");

/// Red cells in a tube: apparent viscosity (eq. 23), radial migration, cell-free layer.
#[derive(Debug, clap::Parser)]
#[command(version, about)]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    #[command(flatten)]
    own: TubeOptions,
}

/// The tube's drive (`--drive`), [`TubeDrive`] on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Drive {
    /// The paper's: Poiseuille inflow, traction-free outlet.
    Inflow,
    /// Pressure-driven, periodic along the axis.
    Periodic,
}

/// The tube's own scene options.
#[derive(Debug, clap::Args)]
struct TubeOptions {
    /// Overrides tube.mean_velocity_um_s (µm/s).
    #[arg(long, allow_negative_numbers = true)]
    mean_velocity: Option<f64>,
    /// Overrides tube.drive.
    #[arg(long, value_enum)]
    drive: Option<Drive>,
    /// Overrides tube.axial_elements.
    #[arg(long)]
    axial_elements: Option<usize>,
}

impl SceneOptions for TubeOptions {
    fn apply(&self, s: &mut Scene) -> Result<()> {
        let Some(tube) = s.tube_mut() else {
            anyhow::bail!("the scene has no [tube] table (a sheared-box scene is run by shear-app)");
        };
        set_positive(&mut tube.mean_velocity_um_s, "--mean-velocity", self.mean_velocity, "µm/s")?;
        if let Some(d) = self.drive {
            tube.drive = match d {
                Drive::Inflow => TubeDrive::Inflow,
                Drive::Periodic => TubeDrive::Periodic,
            };
        }
        if let Some(n) = self.axial_elements {
            anyhow::ensure!(n >= 1, "--axial-elements must be at least 1");
            tube.axial_elements = n;
        }
        Ok(())
    }
}

fn main() -> ExitCode {
    let (args, given) = ifem_app::parse::<Args>();
    ifem_app::main("tube-app", &args.common, &args.own, &given, DEFAULT_SCENE)
}
