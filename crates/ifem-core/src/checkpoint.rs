//! Checkpoints: the full state of a run in MessagePack (rmp-serde), with a format version,
//! written atomically ([`crate::output::write_atomic`]: temporary file, fsync, rename), so a
//! crash mid-write leaves the previous checkpoint intact.
//!
//! What is stored: the scene as run (after command-line overrides), the solver kind, the
//! simulation's evolving state ([`SimState`]: particle positions, time, steps, stiffening,
//! iterative warm start, counters) and the run's ([`RunState`]: observable histories, the CSV
//! length at the checkpoint, the ParaView frames). Everything else (mesh, operators, cell
//! model, transfer) is rebuilt from the scene, deterministically, so a resumed run continues
//! bit for bit (the kill-and-resume test checks it).

use std::path::Path;

use serde::{Deserialize, Serialize};

use ifem_fluid::SolverKind;

use crate::CoreError;
use crate::coupling::{SimState, StepReport};
use crate::output::vtk::PvdEntry;
use crate::output::{io_error, write_atomic};
use crate::scene::Scene;

/// Identifies the file type.
pub const MAGIC: &str = "ifem-blood checkpoint";
/// Version of the layout; a reader refuses any other.
pub const FORMAT_VERSION: u32 = 1;
/// File name inside the output directory.
pub const FILE_NAME: &str = "checkpoint.msgpack";

/// What a run accumulated besides the simulation state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct RunState {
    /// (time s, µ_eff Pa·s) of every step.
    pub mu_history: Vec<(f64, f64)>,
    /// (time s, adhesion energy aJ) of every step.
    pub adhesion_history: Vec<(f64, f64)>,
    /// (time s, radial average distance µm) of every step (tube).
    #[serde(default)]
    pub radial_history: Vec<(f64, f64)>,
    /// Largest |V/V₀ − 1| so far.
    pub max_drift: f64,
    /// Largest |A/A₀ − 1| of the outer surface so far.
    #[serde(default)]
    pub max_area_drift: f64,
    /// The last step's report.
    pub last: Option<StepReport>,
    /// Wall-clock seconds spent stepping so far.
    pub stepping_seconds: f64,
    /// Bytes of `observables.csv` written up to this checkpoint (the file is cut back to this
    /// length on resume: rows written after the checkpoint are redone).
    pub csv_bytes: u64,
    /// ParaView frames of the fluid and of the cells written so far.
    pub fluid_frames: Vec<PvdEntry>,
    /// See `fluid_frames`.
    pub cell_frames: Vec<PvdEntry>,
}

/// A checkpoint file's content.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// [`MAGIC`].
    pub magic: String,
    /// [`FORMAT_VERSION`].
    pub format_version: u32,
    /// Program that wrote it (name and version).
    pub writer: String,
    /// The scene as run.
    pub scene: Scene,
    /// Linear solver kind.
    pub solver: SolverKind,
    /// Steps of the whole run.
    pub total_steps: usize,
    /// The simulation state.
    pub sim: SimState,
    /// The run's accumulated observables and files.
    pub run: RunState,
}

impl Checkpoint {
    /// Whether the run it records had reached its end.
    pub fn finished(&self) -> bool {
        self.sim.steps >= self.total_steps
    }

    /// Writes `dir/checkpoint.msgpack` atomically.
    pub fn write(&self, dir: &Path) -> Result<(), CoreError> {
        let path = dir.join(FILE_NAME);
        let bytes = rmp_serde::to_vec_named(self).map_err(|e| io_error(&path, format!("encoding: {e}")))?;
        write_atomic(&path, &bytes)
    }

    /// Reads `dir/checkpoint.msgpack`, checking the magic and the format version.
    pub fn read(dir: &Path) -> Result<Self, CoreError> {
        let path = dir.join(FILE_NAME);
        let bytes =
            std::fs::read(&path).map_err(|e| io_error(&path, format!("cannot read the checkpoint: {e}")))?;
        // the header first, so a file of another version is named as such, not as corrupt
        #[derive(Deserialize)]
        struct Header {
            magic: String,
            format_version: u32,
        }
        let h: Header = rmp_serde::from_slice(&bytes)
            .map_err(|e| io_error(&path, format!("not an ifem-blood checkpoint (or damaged): {e}")))?;
        if h.magic != MAGIC {
            return Err(io_error(&path, format!("not an ifem-blood checkpoint (magic `{}`)", h.magic)));
        }
        if h.format_version != FORMAT_VERSION {
            return Err(io_error(
                &path,
                format!(
                    "checkpoint format version {} is not supported (this build reads version {FORMAT_VERSION})",
                    h.format_version
                ),
            ));
        }
        rmp_serde::from_slice(&bytes).map_err(|e| io_error(&path, format!("damaged checkpoint: {e}")))
    }
}
