//! Cost of the coupled IFEM step (issue 4, benches/RESULTS.md "Coupled step"): runs N steps of a
//! scene and prints, per step and on average, the wall-clock seconds with the breakdown of
//! `Simulation::breakdown` (fluid = implicit-term assembly + refactorization + solves,
//! transfer, solid, aggregation, stability), the work counters (Stokes solves, factorizations)
//! and the peak RSS.
//!
//! ```text
//! cargo run --release -p ifem-benches --example coupled_breakdown -- <steps> [scene.toml]
//!     [--solver auto|direct|iterative] [--elements NX,NY,NZ] [--limit-gib G] [--limit-min M]
//!     [--power-iterations K]
//! ```
//!
//! `--power-iterations K` changes the power iterations per stability measurement (default 12,
//! each one a Stokes solve): a cheaper step 0 for timing the plain steps on a slow solver; the
//! stability number it reports is then only a lower bound.
//!
//! Without a scene file `apps/shear-app/scenes/rouleau-tie.toml` (the default rouleau with the tie) is used. A watchdog stops the process (exit
//! code 3) when the resident set exceeds `--limit-gib` (default 20) or the run exceeds
//! `--limit-min` minutes (default 40), after printing what it had measured.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use ifem_benches::peak_rss_mib;
use ifem_core::coupling::{Breakdown, Counters};
use ifem_core::run::Run;
use ifem_core::scene::Scene;
use ifem_fluid::solver::LinearSolver;
use ifem_fluid::{SolverKind, SolverOptions};
use ifem_linalg::{DirectOptions, DirectSolver, FactorKind};

const TIE_SCENE: &str = include_str!("../../apps/shear-app/scenes/rouleau-tie.toml");

fn rss_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// CPU seconds (user + system, all threads) of this process so far, from `/proc/self/stat`
/// (clock ticks of 10 ms): robust to other processes competing for the cores, unlike wall time.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // fields after the parenthesized command name; utime and stime are fields 14 and 15
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<&str> = rest.split_whitespace().collect();
    let tick = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(f64::NAN);
    (tick(11) + tick(12)) / 100.0
}

/// Load average over the last minute.
fn load1() -> f64 {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|x| x.parse().ok()))
        .unwrap_or(f64::NAN)
}

fn usage(msg: &str) -> ! {
    eprintln!("{msg}");
    eprintln!(
        "usage: coupled_breakdown <steps> [scene.toml] [--solver auto|direct|iterative] [--elements NX,NY,NZ] [--limit-gib G] [--limit-min M] [--power-iterations K]"
    );
    std::process::exit(2);
}

fn line(label: &str, wall: f64, b: &Breakdown, c: &Counters, per: f64) -> String {
    format!(
        "{label:>10} | {:8.3} s | fluid {:8.3} | transfer {:7.4} | solid {:7.4} | aggregation {:7.4} | stability {:8.3} | solves {:5.1} | factorizations {:4.1}",
        wall / per,
        b.fluid / per,
        b.transfer / per,
        b.solid / per,
        b.aggregation / per,
        b.stability / per,
        c.fluid_solves as f64 / per,
        c.factorizations as f64 / per,
    )
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut steps: Option<usize> = None;
    let mut scene_path: Option<PathBuf> = None;
    let mut kind = SolverKind::Auto;
    let mut elements: Option<[usize; 3]> = None;
    let mut limit_gib = 20.0;
    let mut limit_min = 40.0;
    let mut power_iterations: Option<usize> = None;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = || it.next().unwrap_or_else(|| usage(&format!("{a} needs a value"))).clone();
        match a.as_str() {
            "--solver" => {
                kind = match value().as_str() {
                    "auto" => SolverKind::Auto,
                    "direct" => SolverKind::Direct,
                    "iterative" => SolverKind::Iterative,
                    o => usage(&format!("unknown solver `{o}`")),
                }
            }
            "--elements" => {
                let v: Vec<usize> = value().split(',').filter_map(|s| s.trim().parse().ok()).collect();
                if v.len() != 3 || v.contains(&0) {
                    usage("--elements needs NX,NY,NZ");
                }
                elements = Some([v[0], v[1], v[2]]);
            }
            "--limit-gib" => limit_gib = value().parse().unwrap_or_else(|_| usage("--limit-gib: number")),
            "--power-iterations" => {
                power_iterations =
                    Some(value().parse().unwrap_or_else(|_| usage("--power-iterations: integer")))
            }
            "--limit-min" => limit_min = value().parse().unwrap_or_else(|_| usage("--limit-min: number")),
            s if steps.is_none() && !s.starts_with("--") => {
                steps = Some(s.parse().unwrap_or_else(|_| usage("steps: a positive integer")));
            }
            s if scene_path.is_none() && !s.starts_with("--") => scene_path = Some(PathBuf::from(s)),
            s => usage(&format!("unexpected argument `{s}`")),
        }
    }
    let steps = steps.unwrap_or(20).max(1);
    let (text, name) = match &scene_path {
        Some(p) => (
            std::fs::read_to_string(p).unwrap_or_else(|e| usage(&format!("{}: {e}", p.display()))),
            p.display().to_string(),
        ),
        None => (TIE_SCENE.to_string(), "apps/shear-app/scenes/rouleau-tie.toml".into()),
    };
    let mut scene = Scene::from_toml(&text).unwrap_or_else(|e| usage(&format!("{name}: {e}")));
    if let Some(e) = elements {
        match scene.domain_mut() {
            Some(d) => d.elements = e,
            None => usage("--elements needs a sheared-box scene ([domain])"),
        }
    }
    // run as many steps as asked, whatever the scene's end time
    scene.time.end_s = scene.time.end_s.max(scene.time.dt_s * (steps as f64 + 1.0));

    // watchdog: memory and wall-clock limits, with the progress so far
    let started = Instant::now();
    let progress = Arc::new(Mutex::new(String::from("set-up")));
    {
        let progress = progress.clone();
        std::thread::spawn(move || {
            loop {
                std::thread::sleep(Duration::from_secs(2));
                let rss = rss_mib().unwrap_or(0.0);
                let minutes = started.elapsed().as_secs_f64() / 60.0;
                if rss > limit_gib * 1024.0 || minutes > limit_min {
                    println!(
                        "WATCHDOG: stopped at {minutes:.1} min, RSS {:.2} GiB (peak {:.2} GiB), limits {limit_gib} GiB / {limit_min} min; last state: {}",
                        rss / 1024.0,
                        peak_rss_mib().unwrap_or(f64::NAN) / 1024.0,
                        progress.lock().map(|p| p.clone()).unwrap_or_default()
                    );
                    std::process::exit(3);
                }
            }
        });
    }

    println!("scene: {name} ({})", scene.title);
    println!(
        "domain {:?}; shear {} 1/s; dt {} s; stability check every {} steps ({} power iterations); solver {kind:?}",
        scene.region,
        scene.flow.shear_rate_per_s,
        scene.time.dt_s,
        scene.time.stability_check_every,
        power_iterations.unwrap_or(12)
    );
    let solver = SolverOptions { kind, ..Default::default() };
    let t0 = Instant::now();
    let mut run = Run::new(scene, None, &solver).unwrap_or_else(|e| {
        println!("set-up failed: {e}");
        std::process::exit(1);
    });
    let setup = t0.elapsed().as_secs_f64();
    if let Some(k) = power_iterations {
        run.sim.options.power_iterations = k.max(1);
    }
    let direct = matches!(run.sim.flow.linear_solver(), LinearSolver::Direct(_));
    let particles = run.sim.cells().map_or(0, |c| c.model.n_nodes());
    println!(
        "{} fluid nodes, {} unknowns ({}), nnz(K) {}; {} cells × {} particles; set-up (incl. first factorization) {setup:.2} s; peak RSS {:.0} MiB",
        run.sim.flow.disc.mesh.n_nodes(),
        run.sim.flow.disc.dofs.n_free,
        if direct { "direct LDLᵀ" } else { "iterative FGMRES" },
        run.sim.flow.operator().nnz(),
        run.sim.n_cells(),
        particles,
        peak_rss_mib().unwrap_or(f64::NAN)
    );
    for r in &run.effects.reasons {
        println!("effect: {r}");
    }
    println!("parameter set: {}", run.parameter_set);
    println!(
        "{:>10} | {:>10} | per-part seconds (Simulation::breakdown) | counts per step | RSS now / peak",
        "step", "wall"
    );

    let mut walls = Vec::with_capacity(steps);
    let mut cpus = Vec::with_capacity(steps);
    let mut parts: Vec<(Breakdown, Counters)> = Vec::with_capacity(steps);
    let (mut b_prev, mut c_prev) = (run.sim.breakdown, run.sim.counters);
    let (b_setup, c_setup) = (b_prev, c_prev);
    for k in 0..steps {
        if let Ok(mut p) = progress.lock() {
            *p = format!("in step {k} after {:.1} s of stepping", walls.iter().sum::<f64>());
        }
        let t = Instant::now();
        let cpu0 = cpu_seconds();
        let r = match run.step() {
            Ok(r) => r.clone(),
            Err(e) => {
                println!("step {k} failed after {:.1} s: {e}", t.elapsed().as_secs_f64());
                let c = run.sim.counters - c_prev;
                println!("  work in the failed step: {c:?}");
                println!("peak RSS {:.0} MiB", peak_rss_mib().unwrap_or(f64::NAN));
                std::process::exit(1);
            }
        };
        let wall = t.elapsed().as_secs_f64();
        let cpu = cpu_seconds() - cpu0;
        walls.push(wall);
        cpus.push(cpu);
        let (b, c) = (run.sim.breakdown, run.sim.counters);
        let (db, dc) = (b - b_prev, c - c_prev);
        parts.push((db, dc));
        println!(
            "{} | CPU {cpu:7.2} s | load {:.2} | RSS {:.0} / {:.0} MiB | µ_eff {:.4e} Pa·s, α {:.3e}, λ {:?}",
            line(&format!("{k}"), wall, &db, &dc, 1.0),
            load1(),
            rss_mib().unwrap_or(f64::NAN),
            peak_rss_mib().unwrap_or(f64::NAN),
            r.viscosity,
            r.stiffening,
            r.stability_number
        );
        (b_prev, c_prev) = (b, c);
    }

    // averages: all steps, and the steps without a stability measurement
    let every = run.scene.time.stability_check_every.max(1);
    let checked: Vec<bool> = (0..steps).map(|k| k % every == 0).collect();
    println!("--- averages per step ---");
    let all_b = run.sim.breakdown - b_setup;
    let all_c = run.sim.counters - c_setup;
    println!("{}", line("all", walls.iter().sum(), &all_b, &all_c, steps as f64));
    let plain: Vec<usize> = (0..steps).filter(|&k| !checked[k]).collect();
    if !plain.is_empty() {
        let mut b = Breakdown::default();
        let mut c = Counters::default();
        for &k in &plain {
            let (pb, pc) = &parts[k];
            b.fluid += pb.fluid;
            b.transfer += pb.transfer;
            b.solid += pb.solid;
            b.aggregation += pb.aggregation;
            b.stability += pb.stability;
            c.fluid_solves += pc.fluid_solves;
            c.factorizations += pc.factorizations;
        }
        let wall: f64 = plain.iter().map(|&k| walls[k]).sum();
        println!("{}", line("plain", wall, &b, &c, plain.len() as f64));
        println!(
            "{:>10}   ({} steps without a stability check; CPU {:.2} s/step; wall min {:.3} s, max {:.3} s)",
            "",
            plain.len(),
            plain.iter().map(|&k| cpus[k]).sum::<f64>() / plain.len() as f64,
            plain.iter().map(|&k| walls[k]).fold(f64::INFINITY, f64::min),
            plain.iter().map(|&k| walls[k]).fold(0.0, f64::max)
        );
    }
    // one extra solve with the last operator, and (small meshes) a separate numeric
    // refactorization of it: splits "fluid" into implicit-term assembly, refactorization, solve
    if let LinearSolver::Direct(d) = run.sim.flow.linear_solver() {
        let st = d.stats();
        println!(
            "LDLᵀ factor: {} entries, {:.0} MiB (values + indices), pivots +{} / -{}",
            st.factor_nnz.unwrap_or(0),
            st.factor_bytes.unwrap_or(0) as f64 / 1048576.0,
            st.positive_pivots.unwrap_or(0),
            st.negative_pivots.unwrap_or(0)
        );
    }
    if !direct {
        let t = Instant::now();
        match run.sim.flow.solve(None) {
            Ok(f) => println!(
                "one iterative solve with the last operator (wall loads only): {:.3} s, {} FGMRES iterations, relative residual {:.2e}",
                t.elapsed().as_secs_f64(),
                f.stats.iterations,
                f.stats.relative_residual.unwrap_or(f64::NAN)
            ),
            Err(e) => println!("one iterative solve with the last operator failed: {e}"),
        }
    }
    if direct {
        let t = Instant::now();
        let _ = run.sim.flow.solve(None);
        println!(
            "one direct solve with the last operator (2 refinement steps): {:.3} s",
            t.elapsed().as_secs_f64()
        );
        let k = run.sim.flow.operator();
        if k.rows() <= 100_000 {
            let t = Instant::now();
            let mut d =
                DirectSolver::analyze(k, FactorKind::Ldlt, DirectOptions::default()).expect("symbolic");
            let t_symbolic = t.elapsed().as_secs_f64();
            let t = Instant::now();
            d.refactor(k).expect("numeric");
            println!(
                "separate LDLᵀ of the last operator: symbolic {t_symbolic:.3} s, numeric refactorization (with checks) {:.3} s",
                t.elapsed().as_secs_f64()
            );
        }
    }
    println!(
        "peak RSS {:.0} MiB; total {:.1} s (set-up {setup:.1} s)",
        peak_rss_mib().unwrap_or(f64::NAN),
        started.elapsed().as_secs_f64()
    );
}
