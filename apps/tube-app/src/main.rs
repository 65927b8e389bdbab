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
use clap::Parser;
use ifem_app::{CommonArgs, positive};
use ifem_core::geometry::TubeDrive;
use ifem_core::scene::Scene;

/// The embedded default scene.
const DEFAULT_SCENE: &str = include_str!("../scenes/default.toml");

/// Red cells in a tube: apparent viscosity (eq. 23), radial migration, cell-free layer.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    /// Overrides tube.mean_velocity_um_s (µm/s).
    #[arg(long, allow_negative_numbers = true)]
    mean_velocity: Option<f64>,
    /// Overrides tube.drive: inflow (the paper's) or periodic (pressure-driven).
    #[arg(long, value_parser = parse_drive)]
    drive: Option<TubeDrive>,
    /// Overrides tube.axial_elements.
    #[arg(long)]
    axial_elements: Option<usize>,
    /// Remove all cells (plasma only: µ_app = µ up to the mesh's error, µ_rel = 1).
    #[arg(long)]
    no_cells: bool,
}

fn parse_drive(s: &str) -> Result<TubeDrive, String> {
    match s {
        "inflow" => Ok(TubeDrive::Inflow),
        "periodic" => Ok(TubeDrive::Periodic),
        other => Err(format!("unknown drive `{other}` (expected inflow or periodic)")),
    }
}

impl Args {
    fn overrides(&self) -> Vec<&'static str> {
        ifem_app::given(&[
            (self.mean_velocity.is_some(), "--mean-velocity"),
            (self.drive.is_some(), "--drive"),
            (self.axial_elements.is_some(), "--axial-elements"),
            (self.no_cells, "--no-cells"),
        ])
    }

    fn scene(&self) -> Result<Scene> {
        let mut s = self.common.scene(DEFAULT_SCENE)?;
        let Some(tube) = s.tube.as_mut() else {
            anyhow::bail!("the scene has no [tube] table (a sheared-box scene is run by shear-app)");
        };
        positive("--mean-velocity", self.mean_velocity, "µm/s")?;
        if let Some(v) = self.mean_velocity {
            tube.mean_velocity_um_s = v;
        }
        if let Some(d) = self.drive {
            tube.drive = d;
        }
        if let Some(n) = self.axial_elements {
            anyhow::ensure!(n >= 1, "--axial-elements must be at least 1");
            tube.axial_elements = n;
        }
        if self.no_cells {
            ifem_app::remove_cells(&mut s);
        }
        Ok(s)
    }
}

fn main() -> ExitCode {
    let args = Args::parse();
    ifem_app::main("tube-app", &args.common, &args.overrides(), || args.scene())
}
