//! The settled start of the deforming physiological cases: the doublet settled once at small
//! steps, each case started from its state ([`settle`], [`start_from`]).

use std::path::Path;

use anyhow::Result;
use ifem_core::checkpoint::Checkpoint;
use ifem_core::coupling::SimState;
use ifem_core::run::Run;

use crate::{Case, Cells, Holding, at_shear_rate, run_case, shear_scene};

/// Length (s), step (s) and shear rate (1/s) of the settling run. The coarse-grained well pulls
/// the rims together on a time scale µ/(2β D_e) ≈ 15 µs in plasma and zips the faces up over
/// a few ms (measured on this settling: E_ad −83 aJ at 0.4 ms, −154 at 1.6, −190 at 2.8, −202 at
/// 5 ms; the longer doublet runs end near −220). At the low rates' steps (20 ms at 0.5 1/s)
/// the implicit step's Newton iteration fails on that attraction and splits the step down to
/// ~20 µs (measured: the first step's residual 733 µm, GMRES at its 408 cap). Settled once at
/// 40 µs steps (5 1/s: a strain of 0.025), every deforming case starts from the zipped doublet.
pub const SETTLE: (f64, f64, f64) = (5.0e-3, 4.0e-5, 5.0);

/// What the settled cases' titles say of their start (so that another settling is another scene).
pub(crate) fn settled_from() -> String {
    format!(" (from the doublet settled {} s at {} 1/s)", SETTLE.0, SETTLE.2)
}

/// Settles the physiological doublet ([`SETTLE`]) in `dir`, resumed or read back like a case,
/// and returns its final state.
pub fn settle(dir: &Path) -> Result<SimState> {
    let mut s = shear_scene(Cells::Physiological, Holding::ImplicitElastic)?;
    at_shear_rate(&mut s, SETTLE.2, Holding::ImplicitElastic);
    (s.time.end_s, s.time.dt_s) = (SETTLE.0, SETTLE.1);
    s.time.average_from_s = 0.5 * SETTLE.0;
    // small steps: the preconditioner would not pay (README, the implicit elastic step)
    s.time.elastic_preconditioner = false;
    s.title = format!("settling the doublet ({} s at {} s steps, {} 1/s)", SETTLE.0, SETTLE.1, SETTLE.2);
    let case = Case { label: "settle".into(), value: SETTLE.2, scene: s, settled: false };
    run_case(&case, dir, None)?;
    Ok(Checkpoint::read(dir)?.sim)
}

/// Starts a fresh `run` from the settled state `s`: its positions, multipliers and fluid warm
/// start, with the time, the step count, the counters, the predictor's velocities and the
/// split memory of a fresh run. The volume and area references stay the placements' (the settling's drift counts).
pub fn start_from(run: &mut Run, s: &SimState) -> Result<()> {
    let fresh = run.sim.state();
    run.sim.restore(&SimState {
        time: 0.0,
        steps: 0,
        counters: fresh.counters,
        breakdown: fresh.breakdown,
        particle_velocities: None,
        elastic_split: fresh.elastic_split,
        ..s.clone()
    })?;
    Ok(())
}
