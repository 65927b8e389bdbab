//! The fill-reducing order of the fluid's LDLᵀ: faer's approximate minimum degree against the
//! geometric nested dissection of `ifem_linalg::ordering`, on a scene's cell-free operator.
//!
//! ```text
//! cargo run --release -p ifem-benches --example ordering -- [scene.toml] [--numeric] [--skip-amd] [--elements NX,NY,NZ] [--threads N]
//! ```
//!
//! `--threads N` sets the factorization's and the solves' threads alike (0 = the rayon pool,
//! 1 = sequential); without it the library's defaults (parallel factorization, sequential solves).
//!
//! Prints, per order, the symbolic analysis time, the factor's entries and bytes, and with
//! `--numeric` the numeric factorization time, one single and one 32-column batched solve and
//! the solve's agreement between the orders.

use std::time::Instant;

use ifem_core::run::Run;
use ifem_core::scene::Scene;
use ifem_fluid::{SolverKind, SolverOptions};
use ifem_linalg::ordering::nested_dissection;
use ifem_linalg::{DirectOptions, DirectSolver, FactorKind};

const DEFAULT_SCENE: &str = include_str!("../../apps/shear-app/scenes/default.toml");

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let numeric = args.iter().any(|a| a == "--numeric");
    let skip_amd = args.iter().any(|a| a == "--skip-amd");
    let threads: Option<usize> =
        args.iter().position(|a| a == "--threads").map(|i| args[i + 1].parse().expect("--threads N"));
    let elements = args.iter().position(|a| a == "--elements").map(|i| {
        let v: Vec<usize> = args[i + 1].split(',').map(|x| x.parse().expect("--elements NX,NY,NZ")).collect();
        [v[0], v[1], v[2]]
    });
    let text = match args.iter().enumerate().find(|(i, a)| {
        !a.starts_with("--") && (*i == 0 || !["--elements", "--threads"].contains(&args[i - 1].as_str()))
    }) {
        Some((_, p)) => std::fs::read_to_string(p).expect("scene file"),
        None => DEFAULT_SCENE.to_string(),
    };
    let mut scene = Scene::from_toml(&text).expect("scene");
    if let Some(e) = elements {
        scene.domain_mut().expect("--elements needs a sheared-box scene").elements = e;
    }
    // the iterative solver, so that the set-up does not factor
    let solver = SolverOptions { kind: SolverKind::Iterative, ..Default::default() };
    let run = Run::new(scene, None, &solver).expect("run set-up");
    let flow = &run.sim.flow;
    let a = flow.operator();
    let nodes = flow.disc.dofs.free_nodes();
    println!("{} nodes, {} unknowns, nnz(A) {}", flow.disc.mesh.n_nodes(), a.rows(), a.nnz());
    let t0 = Instant::now();
    let point: Vec<Option<usize>> = nodes.iter().map(|&n| Some(n)).collect();
    let nd = nested_dissection(a, &point, &flow.disc.mesh.nodes).expect("nested dissection");
    println!("nested dissection order: {:.3} s", t0.elapsed().as_secs_f64());
    let b: Vec<f64> = (0..a.rows()).map(|i| ((i * 7919) % 1000) as f64 / 1000.0 - 0.5).collect();
    let mut answers = Vec::new();
    for (name, ordering) in [("AMD", None), ("nested dissection", Some(nd))] {
        if skip_amd && ordering.is_none() {
            continue;
        }
        let mut opts = DirectOptions { ordering, ..Default::default() };
        if let Some(t) = threads {
            (opts.threads, opts.solve_threads) = (t, t);
        }
        let t0 = Instant::now();
        let mut d = DirectSolver::analyze(a, FactorKind::Ldlt, opts).expect("symbolic");
        let symbolic = t0.elapsed().as_secs_f64();
        let st = d.stats().clone();
        println!(
            "{name}: symbolic {symbolic:.3} s, factor {:.1} M entries, {:.0} MiB",
            st.factor_nnz.unwrap_or(0) as f64 / 1e6,
            st.factor_bytes.unwrap_or(0) as f64 / 1048576.0
        );
        if !numeric {
            continue;
        }
        let t0 = Instant::now();
        d.refactor(a).expect("numeric");
        let fact = t0.elapsed().as_secs_f64();
        let mut x = b.clone();
        let t0 = Instant::now();
        d.solve_in_place(&mut x).expect("solve");
        let single = t0.elapsed().as_secs_f64();
        let mut x = b.clone();
        let t0 = Instant::now();
        for _ in 0..5 {
            x.copy_from_slice(&b);
            d.solve_in_place(&mut x).expect("solve");
        }
        let single5 = t0.elapsed().as_secs_f64() / 5.0;
        let mut many: Vec<f64> = (0..32).flat_map(|_| b.iter().copied()).collect();
        let t0 = Instant::now();
        d.solve_many_in_place(&mut many, 32).expect("solve many");
        let batched = t0.elapsed().as_secs_f64() / 32.0;
        println!(
            "{name}: numeric {fact:.3} s, solve {:.1} ms (first {:.1} ms), batched {:.1} ms per column",
            1e3 * single5,
            1e3 * single,
            1e3 * batched
        );
        answers.push(x);
    }
    if answers.len() == 2 {
        let diff = answers[0].iter().zip(&answers[1]).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
        let size = answers[0].iter().map(|p| p.abs()).fold(0.0, f64::max);
        println!("max |x_AMD − x_ND| / max |x| = {:.2e}", diff / size);
    }
    println!("peak RSS {:.0} MiB", ifem_benches::peak_rss_mib().unwrap_or(f64::NAN));
}
