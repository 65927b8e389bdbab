//! The disk a run will write, estimated before its set-up, and the check that the output
//! directory's file system can hold it (a typo in the time or output settings must not fill the
//! disk hours into a run).
//!
//! Upper bounds from the formats: ASCII VTU values are printed with Rust's shortest round-trip
//! form (at most 24 characters and a separator), CSV numbers as `{:.12e}` (at most 20), the
//! MessagePack checkpoint holds every particle position, the iterative warm start and the
//! observable histories (9 bytes a number), written to a temporary file beside the last one.

use std::path::Path;

use crate::CoreError;
use crate::scene::Scene;

/// Bytes of one ASCII VTU value with its separator (bound).
const VTU_VALUE: u64 = 25;
/// Bytes of one ASCII VTU integer (connectivity, offsets, types) with its separator (bound).
const VTU_INT: u64 = 12;
/// Bytes of one CSV number with its comma (bound).
const CSV_VALUE: u64 = 21;
/// Bytes of one MessagePack float (bound).
const PACKED: u64 = 9;

/// What a run will write (bytes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DiskEstimate {
    /// `observables.csv`.
    pub csv: u64,
    /// Every ParaView frame (fluid and cells), the last good state's included.
    pub frames: u64,
    /// Number of frames.
    pub frame_count: u64,
    /// The checkpoint, twice (the temporary file beside the previous one).
    pub checkpoint: u64,
}

impl DiskEstimate {
    /// The estimate for `scene` on a mesh of `nodes` nodes and `elements` hex8 elements, with
    /// `particles` per cell (each cell's surface has fewer vertices than particles).
    pub fn new(scene: &Scene, nodes: u64, elements: u64, particles: u64) -> Self {
        let steps = scene.time.steps().max(0.0) as u64;
        let cells = scene.cells.count() as u64;
        let out = &scene.output;
        let row = (8 + 8 * cells) * CSV_VALUE;
        let csv = (steps / out.every as u64 + 2) * row;
        let fluid = nodes * 7 * VTU_VALUE + elements * 10 * VTU_INT + 4096;
        let surface = cells * particles;
        let cell_frame = surface * 12 * VTU_VALUE + 2 * surface * 5 * VTU_INT + 4096;
        let frame_count = if out.fields_every == 0 { 1 } else { steps / out.fields_every as u64 + 2 };
        let histories = 3 * 2 * (steps + 1) * PACKED;
        let checkpoint =
            2 * ((cells * particles * 3 + nodes * 4) * PACKED + histories + frame_count * 80 + 65_536);
        Self { csv, frames: frame_count * (fluid + cell_frame), frame_count, checkpoint }
    }

    /// All bytes.
    pub fn total(&self) -> u64 {
        self.csv + self.frames + self.checkpoint
    }

    /// Refuses the run when `dir`'s file system has fewer than [`Self::total`] bytes free.
    pub fn check_fits(&self, dir: &Path) -> Result<(), CoreError> {
        let free = fs4::available_space(dir).map_err(|e| CoreError::Io {
            path: dir.display().to_string(),
            reason: format!("free space: {e}"),
        })?;
        if self.total() > free {
            return Err(CoreError::Io {
                path: dir.display().to_string(),
                reason: format!(
                    "the run would write about {} ({} of observables, {} frames of {} in all, checkpoints {}) but only {} are free; write fewer frames (output.fields_every), fewer rows (output.every) or shorten the run (time.end_s)",
                    bytes(self.total()),
                    bytes(self.csv),
                    self.frame_count,
                    bytes(self.frames),
                    bytes(self.checkpoint),
                    bytes(free)
                ),
            });
        }
        Ok(())
    }
}

/// `n` bytes in B, kB, MB, GB or TB (decimal).
fn bytes(n: u64) -> String {
    let units = ["B", "kB", "MB", "GB", "TB", "PB"];
    let mut v = n as f64;
    let mut u = 0;
    while v >= 1000.0 && u + 1 < units.len() {
        v /= 1000.0;
        u += 1;
    }
    if u == 0 { format!("{n} B") } else { format!("{v:.1} {}", units[u]) }
}
