//! Accuracy against time (DESIGN §7): the fluid mesh (after the paper's Table 2), the time step
//! and the particles per cell, each a table of value, µ_eff/µ, difference from the finest,
//! seconds per step and peak memory.
//!
//! Every row runs in a child process (this binary with `--accuracy-case`), so that its peak
//! resident set size (`VmHWM` of `/proc/self/status`) is its own. Base: shear-app's
//! `rouleau-tie.toml` (the 2-cell rouleau held by the tie, its default until 2026-12-17;
//! coarse-grained aggregation, 3 1/s) for 0.2 s; the paper's Table 2 used ten
//! cells at 0.5 1/s, which the wall-clearance rule refuses on the coarse meshes here.

use std::fmt::Write as _;
use std::process::Command;

use anyhow::{Context, Result};
use ifem_core::run::Run;
use ifem_core::scene::Scene;
use ifem_fluid::SolverOptions;
use serde::{Deserialize, Serialize};

const SHEAR_SCENE: &str = include_str!("../../apps/shear-app/scenes/rouleau-tie.toml");

/// One knob setting.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Knob {
    /// Hex8 elements along x, y, z.
    Mesh([usize; 3]),
    /// Time step (s).
    Dt(f64),
    /// Particles per cell (target).
    Particles(usize),
}

/// What one row measured.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Row {
    /// The setting.
    pub knob: Knob,
    /// µ_eff/µ averaged over the run.
    pub mu_relative: f64,
    /// Fluid mesh nodes.
    pub mesh_nodes: usize,
    /// Wall seconds per step.
    pub seconds_per_step: f64,
    /// Peak resident set size (MB).
    pub peak_rss_mb: f64,
}

fn scene(knob: Knob) -> Result<Scene> {
    let mut s = Scene::from_toml(SHEAR_SCENE)?;
    s.time.end_s = 0.2;
    s.time.average_from_s = 0.0;
    match knob {
        Knob::Mesh(e) => s.domain_mut().expect("the default shear scene is a box").elements = e,
        Knob::Dt(dt) => s.time.dt_s = dt,
        Knob::Particles(n) => s.cells.nodes = Some(n),
    }
    s.validate()?;
    Ok(s)
}

fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1).and_then(|v| v.parse::<f64>().ok()))
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

/// Runs one setting in this process and prints its row as JSON (the child side).
pub fn run_case(spec: &str) -> Result<()> {
    let knob: Knob = serde_json::from_str(spec).context("--accuracy-case takes a JSON knob")?;
    let mut run = Run::new(scene(knob)?, None, &SolverOptions::default())?;
    while !run.finished() {
        run.step()?;
    }
    let s = run.finish()?;
    let row = Row {
        knob,
        mu_relative: s.mu_relative,
        mesh_nodes: s.mesh_nodes,
        seconds_per_step: s.seconds_per_step,
        peak_rss_mb: peak_rss_mb(),
    };
    println!("{}", serde_json::to_string(&row)?);
    Ok(())
}

fn child(knob: Knob) -> Result<Row> {
    let exe = std::env::current_exe()?;
    let out = Command::new(exe)
        .arg("--accuracy-case")
        .arg(serde_json::to_string(&knob)?)
        .env("RUST_BACKTRACE", "0")
        .output()?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        let why = err.lines().find(|l| l.starts_with("Error")).unwrap_or("killed (out of memory?)");
        anyhow::bail!("{why}");
    }
    let row: Row = serde_json::from_slice(&out.stdout).context("reading an accuracy row")?;
    eprintln!(
        "  accuracy {knob:?}: µ_eff/µ = {:.4}, {:.2} s/step, {:.0} MB",
        row.mu_relative, row.seconds_per_step, row.peak_rss_mb
    );
    Ok(row)
}

/// A setting that could not be measured, and why.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct NotMeasured {
    /// The setting.
    pub knob: Knob,
    /// The child's error.
    pub reason: String,
}

/// What the three tables measured.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Accuracy {
    /// One row per measured setting.
    pub rows: Vec<Row>,
    /// The settings that failed (memory, stability).
    pub not_measured: Vec<NotMeasured>,
}

/// The three tables: title, column, settings (finest last).
fn groups() -> [(&'static str, &'static str, Vec<Knob>); 3] {
    [
        (
            "Fluid mesh (after the paper's Table 2: 0.088, 0.117, 0.124, 0.126 poise at 17,220 / 52,521 / 88,200 / 172,081 nodes)",
            "elements",
            [[16, 16, 6], [20, 20, 7], [24, 24, 8], [32, 32, 10]].map(Knob::Mesh).to_vec(),
        ),
        ("Time step (default mesh)", "dt (s)", [0.04, 0.02, 0.01, 0.005].map(Knob::Dt).to_vec()),
        (
            "Particles per cell (default mesh)",
            "particles",
            [600, 1000, 1743, 3000].map(Knob::Particles).to_vec(),
        ),
    ]
}

/// Which table a setting belongs to.
fn group_of(k: &Knob) -> usize {
    match k {
        Knob::Mesh(_) => 0,
        Knob::Dt(_) => 1,
        Knob::Particles(_) => 2,
    }
}

/// Runs every setting of the three tables, one child process each.
pub fn measure() -> Accuracy {
    let mut a = Accuracy::default();
    for (_, _, knobs) in groups() {
        // a setting that fails (memory, stability) is reported, not fatal
        for k in knobs {
            match child(k) {
                Ok(r) => a.rows.push(r),
                Err(e) => a.not_measured.push(NotMeasured { knob: k, reason: format!("{e:#}") }),
            }
        }
    }
    a
}

/// The three tables as markdown.
pub fn markdown(a: &Accuracy) -> Result<String> {
    let mut md = String::new();
    for (g, (title, column, _)) in groups().into_iter().enumerate() {
        let rows: Vec<&Row> = a.rows.iter().filter(|r| group_of(&r.knob) == g).collect();
        // the finest setting: the last of each list
        let finest = rows.last().map_or(f64::NAN, |r| r.mu_relative);
        writeln!(md, "\n#### {title}\n")?;
        writeln!(
            md,
            "| {column} | fluid nodes | µ_eff/µ | difference from the finest | s/step | peak RSS (MB) |"
        )?;
        writeln!(md, "|---|---|---|---|---|---|")?;
        for r in &rows {
            let value = match r.knob {
                Knob::Mesh(e) => format!("{} × {} × {}", e[0], e[1], e[2]),
                Knob::Dt(dt) => format!("{dt}"),
                Knob::Particles(n) => format!("{n}"),
            };
            writeln!(
                md,
                "| {value} | {} | {:.4} | {:+.2} % | {:.2} | {:.0} |",
                r.mesh_nodes,
                r.mu_relative,
                100.0 * (r.mu_relative / finest - 1.0),
                r.seconds_per_step,
                r.peak_rss_mb
            )?;
        }
        for f in a.not_measured.iter().filter(|f| group_of(&f.knob) == g) {
            writeln!(md, "\nNot measured: {:?}: {}", f.knob, f.reason)?;
        }
    }
    Ok(md)
}
