//! Measures what every shipped scene costs and writes it where the README reads it (issue
//! [polish] §4): `benches/SCENE-COSTS.md` (date, machine, commit, how) and the README's scene table
//! between `<!-- scene-costs:begin -->` and `<!-- scene-costs:end -->`, so the cost column cannot
//! drift from a measurement (`shear-app`'s test `readme_scene_costs_are_the_recorded_measurement`
//! checks the two agree and cover every shipped scene).
//!
//! ```text
//! cargo build --release -p shear-app -p tube-app
//! cargo run --release -p ifem-benches --example scene_costs -- [--steps K] [--heavy]
//! ```
//!
//! Each scene runs through the real binary (`--end-time`, `--json`, outputs as the scene asks),
//! timed wall to wall with its peak RSS (VmHWM, polled), twice: its first 2 steps and its first
//! `K` (default 6). The difference is the cost of a later step (the first steps carry the
//! set-up, the stability measurement and, with rigid cells, the first mobility block, and are
//! not typical); the run's cost is the `K`-step wall time plus the remaining steps at that rate.
//! A scene of at most `3K` steps is run whole (its few steps are too uneven to extrapolate). Scenes that differ only in shear rate and end time
//! (same region, cells, step and coupling) share one measurement. Above 50,000 fluid nodes a
//! scene is measured only with `--heavy` (steps 1 and 2; the Table 1 mesh with the tie: minutes
//! and ~14 GB per step).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use ifem_core::scene::Scene;

const BEGIN: &str = "<!-- scene-costs:begin -->";
const END: &str = "<!-- scene-costs:end -->";
const HEAVY_NODES: usize = 50_000;

struct Measured {
    nodes: usize,
    cells: usize,
    steps_run: usize,
    wall: f64,
    per_step: f64,
    rss_gb: f64,
    /// The shorter run (steps, wall s) the later steps' rate is measured against.
    first: Option<(usize, f64)>,
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut steps = 6usize;
    let mut heavy = false;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--steps" => {
                steps = it
                    .next()
                    .and_then(|v| v.parse().ok())
                    .filter(|&k| k > 2)
                    .ok_or("--steps needs a count above 2")?
            }
            "--heavy" => heavy = true,
            other => return Err(format!("unknown argument {other} (expected --steps K, --heavy)")),
        }
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let bin = |app: &str| root.join("target/release").join(app);
    for app in ["shear-app", "tube-app"] {
        if !bin(app).exists() {
            return Err(format!(
                "{} missing: run `cargo build --release -p shear-app -p tube-app` first",
                bin(app).display()
            ));
        }
    }
    let mut scenes: Vec<(String, PathBuf)> = Vec::new();
    for (app, dir) in [("shear-app", "apps/shear-app/scenes"), ("tube-app", "apps/tube-app/scenes")] {
        let mut files: Vec<PathBuf> = std::fs::read_dir(root.join(dir))
            .map_err(|e| format!("{dir}: {e}"))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        files.sort();
        scenes.extend(files.into_iter().map(|p| (app.to_string(), p)));
    }
    let scratch = std::env::temp_dir().join(format!("scene-costs-{}", std::process::id()));
    let mut done: HashMap<String, (String, Measured)> = HashMap::new();
    let mut rows = Vec::new();
    for (app, path) in &scenes {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let scene = Scene::from_toml(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        let name = format!("{app}: `{}`", path.file_name().unwrap().to_string_lossy());
        let total_steps = (scene.time.end_s / scene.time.dt_s - 1e-9).ceil() as usize;
        let cells = scene.placements().map_err(|e| e.to_string())?.len();
        let mut time = scene.time.clone();
        (time.end_s, time.average_from_s) = (0.0, 0.0);
        let key = format!("{app}|{:?}|{cells}|{time:?}", scene.region);
        let shared = done.get(&key).map(|(n, _)| n.clone());
        if shared.is_none() {
            let dry = scene.geometry().mesh().map_err(|e| e.to_string())?.n_nodes();
            if dry > HEAVY_NODES && !heavy {
                rows.push(format!(
                    "| {name} | {} | {dry} | {cells} | {total_steps} × {} s | not measured in this run ({dry} nodes > {HEAVY_NODES}: `--heavy`) | | |",
                    scene.title, scene.time.dt_s
                ));
                continue;
            }
            // a short scene is run whole: its few steps are too uneven to extrapolate from
            let whole = if total_steps <= 3 * steps { total_steps } else { steps };
            let (k1, k2) = if dry > HEAVY_NODES { (1, 2) } else { (2, whole) };
            let dt = scene.time.dt_s;
            eprintln!("scene_costs: {name}: {k2} of {total_steps} steps …");
            let mut m = measure(&bin(app), path, &scratch, k2 as f64 * dt)?;
            if m.steps_run < total_steps {
                eprintln!("scene_costs: {name}: {k1} steps …");
                let first = measure(&bin(app), path, &scratch, k1 as f64 * dt)?;
                m.per_step = (m.wall - first.wall) / (m.steps_run - first.steps_run) as f64;
                m.rss_gb = m.rss_gb.max(first.rss_gb);
                m.first = Some((first.steps_run, first.wall));
            }
            done.insert(key.clone(), (name.clone(), m));
        }
        let (_, m) = &done[&key];
        let run = m.wall + (total_steps.saturating_sub(m.steps_run)) as f64 * m.per_step;
        let how = match (&shared, m.first) {
            (Some(other), _) => format!("as {other}"),
            (None, Some((k1, w1))) => format!(
                "steps {}–{}: {} steps in {:.1} s, {k1} in {w1:.1} s",
                k1 + 1,
                m.steps_run,
                m.steps_run,
                m.wall
            ),
            (None, None) => format!("the whole run, {} steps in {:.1} s", m.steps_run, m.wall),
        };
        rows.push(format!(
            "| {name} | {} | {} | {} | {total_steps} × {} s | {:.2} s/step ({how}) | {} | {:.2} GB |",
            scene.title,
            m.nodes,
            m.cells,
            scene.time.dt_s,
            m.per_step,
            human(run),
            m.rss_gb
        ));
    }
    let _ = std::fs::remove_dir_all(&scratch);
    let table = format!(
        "| scene | what | fluid nodes | cells | steps | measured | whole run (estimated) | peak RSS |\n|---|---|---|---|---|---|---|---|\n{}\n",
        rows.join("\n")
    );
    let stamp = format!(
        "Measured {} on {} ({} threads), commit {}, by `cargo run --release -p ifem-benches --example scene_costs -- --steps {steps}{}`: each scene's first steps through its app (outputs on), the rest of the run at the rate of the later steps (the difference of two runs).",
        shell(&["date", "-u", "+%Y-%m-%d %H:%M UTC"]),
        cpu_model(),
        std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
        shell(&["git", "-C", root.to_str().unwrap(), "rev-parse", "--short", "HEAD"]),
        if heavy { " --heavy" } else { "" }
    );
    let block = format!("{BEGIN}\n{stamp}\n\n{table}{END}");
    std::fs::write(
        root.join("benches/SCENE-COSTS.md"),
        format!("# What the shipped scenes cost\n\n{block}\n"),
    )
    .map_err(|e| e.to_string())?;
    let readme_path = root.join("README.md");
    let readme = std::fs::read_to_string(&readme_path).map_err(|e| e.to_string())?;
    let (a, b) = (
        readme.find(BEGIN).ok_or("README: no scene-costs:begin marker")?,
        readme.find(END).ok_or("README: no scene-costs:end marker")?,
    );
    let updated = format!("{}{block}{}", &readme[..a], &readme[b + END.len()..]);
    std::fs::write(&readme_path, updated).map_err(|e| e.to_string())?;
    println!("{block}");
    Ok(())
}

/// Runs `scene` to `end` s, timing it and polling its peak RSS.
fn measure(bin: &Path, scene: &Path, scratch: &Path, end: f64) -> Result<Measured, String> {
    let t0 = Instant::now();
    let mut child = Command::new(bin)
        .args([
            "--scene",
            scene.to_str().unwrap(),
            "--out",
            scratch.join("run").to_str().unwrap(),
            "--overwrite",
        ])
        .args(["--end-time", &format!("{end}"), "--json", "--quiet"])
        .stdout(Stdio::piped())
        .spawn()
        .map_err(|e| e.to_string())?;
    let status = format!("/proc/{}/status", child.id());
    let mut hwm_kb = 0u64;
    while child.try_wait().map_err(|e| e.to_string())?.is_none() {
        if let Ok(s) = std::fs::read_to_string(&status) {
            let kb = s
                .lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse().ok());
            hwm_kb = hwm_kb.max(kb.unwrap_or(0));
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    let out = child.wait_with_output().map_err(|e| e.to_string())?;
    let wall = t0.elapsed().as_secs_f64();
    if !out.status.success() {
        return Err(format!("{}: the run failed ({})", scene.display(), out.status));
    }
    let v: serde_json::Value =
        serde_json::from_slice(&out.stdout).map_err(|e| format!("{}: {e}", scene.display()))?;
    let num = |k: &str| v[k].as_f64().ok_or_else(|| format!("{}: no {k} in the summary", scene.display()));
    Ok(Measured {
        nodes: num("mesh_nodes")? as usize,
        cells: num("cells")? as usize,
        steps_run: num("steps")? as usize,
        wall,
        per_step: num("seconds_per_step")?,
        rss_gb: hwm_kb as f64 / 1024.0 / 1024.0,
        first: None,
    })
}

fn human(s: f64) -> String {
    match s {
        s if s < 120.0 => format!("{s:.0} s"),
        s if s < 7200.0 => format!("{:.0} min", s / 60.0),
        s if s < 172_800.0 => format!("{:.1} h", s / 3600.0),
        s => format!("{:.1} days", s / 86_400.0),
    }
}

fn shell(cmd: &[&str]) -> String {
    Command::new(cmd[0])
        .args(&cmd[1..])
        .output()
        .ok()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "?".into())
}

fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into())
}
