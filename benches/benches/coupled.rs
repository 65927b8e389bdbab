//! One coupled IFEM step (issue 4 item 9): the rouleau of `rouleau-tie.toml` (the shear-app default until it became rigid cells) (2 cells of 1744
//! particles, semi-implicit coupling at dt = 20 ms) on fluid meshes of growing size.
//!
//! `cargo bench -p ifem-benches --bench coupled` — bench names `coupled/step/<NXxNYxNZ>`, the
//! element counts of the fluid mesh (the scene's own is 24x24x8). `IFEM_BENCH_COUPLED_MESHES`
//! picks the meshes (default `16x16x6,24x24x8,32x32x10`).
//!
//! The run is set up once per mesh, outside the timed loop, and a few steps are taken before
//! timing so that the step-0 stability measurement (power iteration, ~13 Stokes solves and up
//! to 6 extra refactorizations) is excluded. The periodic measurements are switched off
//! (`stability_check_every` = 10⁹), so every timed step is the same work: transfer, forces, one
//! refactorization of the stiffened operator and one solve. The scene's state keeps evolving
//! from one iteration to the next (the cells move), as in a real run. The cost of a stability
//! measurement is in `examples/coupled_breakdown.rs`.
//!
//! `coupled/rigid-cells/<mesh>` (`IFEM_BENCH_COUPLED_FORMS` picks the groups, default
//! `tie,rigid-cells`): the same scene with `time.stiffening_form = "rigid-cells"` (markers at the
//! default spacing, the operator factored once at set-up; issue 14) at dt = 0.12 s
//! (`IFEM_BENCH_RIGID_DT` in s), stable since the bodies' loads are taken at the end of the step.
//! The warm-up steps include the first, which builds the markers' mobility block; a timed step is
//! the transfer, the forces, the bodies' implicit step (Newton on their loads), the constrained
//! FGMRES solve (one Stokes solve per iteration, warm-started), the field of the markers' forces
//! and the rigid motion — and, when the kept block went stale, its rebuild.
//!
//! `coupled/implicit-elastic/<mesh>` (`IFEM_BENCH_COUPLED_FORMS=implicit-elastic`, issue 15):
//! one physiological red cell of `physiological-cell-10.toml` (1000 particles, 10 1/s, dt = 1 ms,
//! the deformation on, so `auto` holds it with the implicit elastic step). A timed step is the
//! transfer, Newton's residuals and tangents, the GMRES products (one Stokes solve of the operator
//! factored at set-up each) and the field of the step's end.
//!
//! `coupled/implicit-elastic-contrast/<mesh>` (`IFEM_BENCH_COUPLED_FORMS=implicit-elastic-contrast`):
//! the same cell with a human cytoplasm in plasma, `cells.viscosity_ratio = 5`: a step adds
//! the contrast's element parts and, once the inside has moved by `time.contrast_lag` of the
//! contrast's weight, a numeric refactorization of the contrasted operator.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, SamplingMode, criterion_group, criterion_main};
use ifem_core::coupling::StiffeningForm;
use ifem_core::run::Run;
use ifem_core::scene::Scene;
use ifem_fluid::SolverOptions;

const TIE_SCENE: &str = include_str!("../../apps/shear-app/scenes/rouleau-tie.toml");
const PHYSIOLOGICAL_SCENE: &str = include_str!("../../apps/shear-app/scenes/physiological-cell-10.toml");

/// Steps taken before timing (step 0 carries the stability measurement).
const WARM_UP_STEPS: usize = 3;

fn meshes() -> Vec<[usize; 3]> {
    let spec =
        std::env::var("IFEM_BENCH_COUPLED_MESHES").unwrap_or_else(|_| "16x16x6,24x24x8,32x32x10".into());
    spec.split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|s| {
            let v: Vec<usize> = s
                .trim()
                .split('x')
                .map(|n| n.parse().expect("IFEM_BENCH_COUPLED_MESHES: NXxNYxNZ"))
                .collect();
            assert!(v.len() == 3 && !v.contains(&0), "IFEM_BENCH_COUPLED_MESHES: NXxNYxNZ, got {s}");
            [v[0], v[1], v[2]]
        })
        .collect()
}

fn coupled_step(c: &mut Criterion) {
    let forms = std::env::var("IFEM_BENCH_COUPLED_FORMS").unwrap_or_else(|_| "tie,rigid-cells".into());
    for form in forms.split(',').map(str::trim).filter(|f| !f.is_empty()) {
        match form {
            "tie" => bench_form(c, "coupled/step", TIE_SCENE, &|_| {}),
            "implicit-elastic" => bench_form(c, "coupled/implicit-elastic", PHYSIOLOGICAL_SCENE, &|_| {}),
            "implicit-elastic-contrast" => {
                bench_form(c, "coupled/implicit-elastic-contrast", PHYSIOLOGICAL_SCENE, &|s| {
                    s.cells.viscosity_ratio = 5.0;
                })
            }
            "rigid-cells" => {
                let dt = std::env::var("IFEM_BENCH_RIGID_DT")
                    .map_or(0.12, |v| v.parse().expect("IFEM_BENCH_RIGID_DT: s"));
                bench_form(c, "coupled/rigid-cells", TIE_SCENE, &|s| {
                    s.time.stiffening_form = StiffeningForm::RigidCells;
                    s.time.dt_s = dt;
                    s.time.end_s = 1e6 * dt;
                    s.time.average_from_s = 0.0;
                })
            }
            other => panic!(
                "IFEM_BENCH_COUPLED_FORMS: tie, rigid-cells, implicit-elastic or implicit-elastic-contrast, got {other}"
            ),
        }
    }
}

/// One group: the scene `text`, changed by `edit` (e.g. rigid cells at another step).
fn bench_form(c: &mut Criterion, group_name: &str, text: &str, edit: &dyn Fn(&mut Scene)) {
    let mut group = c.benchmark_group(group_name);
    group.sample_size(10).measurement_time(Duration::from_secs(30)).sampling_mode(SamplingMode::Flat);
    for elements in meshes() {
        let mut scene = Scene::from_toml(text).expect("shipped scene");
        scene.domain_mut().expect("the scene is a sheared box").elements = elements;
        scene.time.stability_check_every = 1_000_000_000;
        edit(&mut scene);
        let mut run = Run::new(scene, None, &SolverOptions::default()).expect("set-up");
        for _ in 0..WARM_UP_STEPS {
            run.step().expect("warm-up step");
        }
        eprintln!(
            "{group_name}/{}x{}x{}: {} fluid nodes, {} unknowns, {} cells × {} particles",
            elements[0],
            elements[1],
            elements[2],
            run.sim.flow.disc.mesh.n_nodes(),
            run.sim.flow.disc.dofs.n_free,
            run.sim.n_cells(),
            run.sim.cells().map_or(0, |c| c.model.n_nodes())
        );
        let name = format!("{}x{}x{}", elements[0], elements[1], elements[2]);
        group.bench_function(name, |b| b.iter(|| black_box(run.step().expect("coupled step").viscosity)));
    }
    group.finish();
}

criterion_group!(benches, coupled_step);
criterion_main!(benches);
