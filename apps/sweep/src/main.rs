//! The sweep command (library: [`sweep`]): one command each for the paper's three curves.
//!
//! ```text
//! cargo run --release -p sweep -- shear-rate   # µ_eff against γ̇, 0.125 … 24 1/s (Fig. 12)
//! cargo run --release -p sweep -- stiffness    # µ_eff for hardened / normal / soft cells at 2.5 1/s (Fig. 17)
//! cargo run --release -p sweep -- diameter     # µ_rel against the tube diameter (Fig. 21)
//! cargo run --release -p sweep -- shear-rate --cells physiological   # Fig. 12 with deforming cells
//! ```
//!
//! Every case is a full run (its own directory under `<out>/<sweep>/`, with the outputs of a
//! shear-app / tube-app run); cases run in parallel (`--jobs`, default 2). A sweep that is
//! stopped resumes where it was: finished cases (a finished checkpoint) are read back, unfinished
//! ones continue from their checkpoint. Shear-rate cases keep the strain per step and the total
//! strain of the base scene (dt and end time scale with 1/γ̇). The table `<out>/<sweep>.csv` and the plot
//! `<out>/<sweep>.png` are written at the end. The base scenes: shear-app's default (rigid cells
//! at markers) for the shear rate, its `rouleau-tie.toml` for the stiffness and `--holding tie`,
//! tube-app's default for the diameter (coarse meshes; the parameter set of every case is in the
//! table); `--end-time` shortens every case.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use sweep::{Cells, Holding, Kind, Options};

/// Parameter sweeps of the paper's Figs. 12, 17 and 21.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Args {
    /// The sweep.
    kind: Kind,
    /// Values to sweep (default: shear-rate 0.125,0.5,1,3,12,24; diameter 20,25,30; stiffness
    /// always hardened, normal, soft).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    values: Option<Vec<f64>>,
    /// Output directory.
    #[arg(long, default_value = "out/sweeps")]
    out: PathBuf,
    /// Overrides every case's end time (s).
    #[arg(long)]
    end_time: Option<f64>,
    /// Shear-rate sweep: every case's total strain (default: the base scene's: 5.04 for the
    /// printed cells at markers, 4.8 with the tie, 5 for the physiological doublet); averaging
    /// from the same fraction of it. Not with --end-time.
    #[arg(long)]
    strain: Option<f64>,
    /// Every case's time step times this (the time-step uncertainty of a sweep's values; the
    /// cases are labelled `<value>-dt<factor>`).
    #[arg(long)]
    dt_factor: Option<f64>,
    /// Cases run at once.
    #[arg(long, default_value_t = 2)]
    jobs: usize,
    /// How the sheared box's cells are held (default: for the shear rate markers with the
    /// printed cells, implicit-elastic with the physiological ones; the tie for the stiffness).
    #[arg(long)]
    holding: Option<Holding>,
    /// The cells of the shear-rate sweep: the paper's printed ones (default) or the
    /// physiological preset's doublet in plasma (default values 0.5,1.6,5,16,50 1/s, deforming;
    /// `--holding markers` holds the same cells rigid).
    #[arg(long, value_enum, default_value_t = Cells::Printed)]
    cells: Cells,
}

fn main() -> ExitCode {
    let a = Args::parse();
    let opts = Options {
        kind: a.kind,
        values: a.values,
        out: a.out,
        end_time: a.end_time,
        strain: a.strain,
        dt_factor: a.dt_factor,
        jobs: a.jobs,
        holding: a.holding,
        cells: a.cells,
    };
    let run = sweep::sweep(&opts).and_then(|results| {
        let failed = results.iter().filter(|(_, r)| r.is_err()).count();
        anyhow::ensure!(failed == 0, "{failed} of {} cases failed (see the table)", results.len());
        Ok(())
    });
    match run {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("sweep: error: {}", ifem_app::chain(&e));
            ExitCode::FAILURE
        }
    }
}
