//! Hard cases for deformable cells (issue 15 item 6), each held by the implicit elastic step with
//! the physiological preset: the run stays finite, the cells do not interpenetrate, and every
//! cell keeps its volume within 0.5 % and its area within 1 % (the bounds item 3 asks for).

use ifem_core::run::Run;
use ifem_core::scene::Scene;
use ifem_fluid::SolverOptions;

/// A 24 × 20 × 12 µm box on 16 × 14 × 8 elements with `cells` (TOML) of the physiological preset
/// (400 particles), `extra` appended.
fn run(shear_rate: f64, viscosity: f64, dt: f64, cells: &str, extra: &str) -> Run {
    set_up(shear_rate, viscosity, dt, cells, extra).unwrap()
}

/// [`run`]'s set-up, with its error.
fn set_up(
    shear_rate: f64,
    viscosity: f64,
    dt: f64,
    cells: &str,
    extra: &str,
) -> Result<Run, ifem_core::CoreError> {
    let text = format!(
        "[domain]\nsize_um = [24.0, 20.0, 12.0]\nelements = [16, 14, 8]\nband_ratio = 1.0\n\
         [flow]\nshear_rate_per_s = {shear_rate}\nviscosity_pa_s = {viscosity}\n\
         [time]\ndt_s = {dt}\nend_s = 1.0\n\
         [cells]\nstiffness = \"physiological\"\nnodes = 400\n{cells}\n{extra}"
    );
    Run::new(Scene::from_toml(&text).unwrap(), None, &SolverOptions::default())
}

/// Takes `steps` steps and checks the bounds after each.
fn holds(run: &mut Run, steps: usize) {
    for _ in 0..steps {
        let r = run.step().unwrap_or_else(|e| panic!("step failed: {e}")).clone();
        for (v, a) in r.relative_volumes.iter().zip(&r.relative_areas) {
            assert!((v - 1.0).abs() < 5e-3, "volume {v} at t = {}", r.time);
            assert!((a - 1.0).abs() < 1e-2, "area {a} at t = {}", r.time);
        }
        let cells = run.sim.cells().unwrap();
        assert!(cells.positions.iter().flatten().all(|p| p.iter().all(|c| c.is_finite())));
        for (i, x) in cells.positions.iter().enumerate() {
            for (j, y) in cells.positions.iter().enumerate() {
                if i != j {
                    let inside = cells.model.vertices_inside(x, y);
                    assert_eq!(inside, 0, "{inside} vertices of cell {i} inside cell {j} at t = {}", r.time);
                }
            }
        }
    }
}

/// Two cells stacked along y, `spacing` (µm) centre to centre, at the box centre.
fn doublet(spacing: f64) -> String {
    format!(
        "[[cells.rouleau]]\ncount = 2\nspacing_um = {spacing}\naxis = [0.0, 1.0, 0.0]\ncenter_um = [12.0, 0.0, 0.0]"
    )
}

/// One cell at `center` (µm), its disc's axis along `axis`.
fn one_cell(center: [f64; 3], axis: [f64; 3]) -> String {
    format!("[[cells.place]]\ncenter_um = {center:?}\naxis = {axis:?}")
}

const MORSE: &str =
    "[aggregation]\nrange = \"coarse-grained\"\ncoarse_grained_width_um = 1.0\ncutoff_um = 1.2";

#[test]
fn two_cells_pressed_below_the_wells_minimum_push_apart_without_crossing() {
    // rims 0.39 µm apart against the well's r0 = 0.49 µm: the repulsive side
    let mut r = run(100.0, 1.2e-2, 1e-4, &doublet(2.8), MORSE);
    holds(&mut r, 6);
}

#[test]
fn a_cell_squeezed_near_a_wall_keeps_its_volume() {
    // the flat cell's upper face 2.6 µm (1.8 element sizes) under the wall at y = 10 µm: the
    // implicit elastic step needs only its transfer support (1.6 element sizes) clear of the
    // wall; the stiffened holdings would refuse it (2.6, `CoreError::TooCloseToWall`)
    let mut r = run(50.0, 1.2e-3, 1e-3, &one_cell([12.0, 6.2, 0.0], [0.0, 1.0, 0.0]), "");
    holds(&mut r, 8);
}

#[test]
fn a_cell_whose_transfer_support_reaches_the_wall_is_refused() {
    // face 1.6 µm (1.1 element sizes) under the wall: the wall would take part of its force
    let cells = one_cell([12.0, 7.2, 0.0], [0.0, 1.0, 0.0]);
    let e = set_up(50.0, 1.2e-3, 1e-3, &cells, "").err().expect("refused").to_string();
    assert!(
        e.contains("cells[0]")
            && e.contains("spreads its force onto the wall node")
            && e.contains("1.6 local element sizes"),
        "{e}"
    );
}

#[test]
fn a_cell_crossing_the_periodic_face_stays_whole() {
    // centred on the periodic face x = 0, carried across it at 75 µm/s
    let mut r = run(50.0, 1.2e-3, 1e-3, &one_cell([0.2, 1.5, 0.0], [0.0, 0.0, 1.0]), "");
    holds(&mut r, 10);
    let x = r.sim.cells().unwrap().model.center(&r.sim.cells().unwrap().positions[0]).x;
    assert!(x > 0.2 + 0.5, "the cell moved with the flow (centre x = {x} µm)");
}

#[test]
fn a_cytoplasm_of_its_own_viscosity_follows_its_cell_across_the_periodic_face() {
    // λ = 5 (a human cell's cytoplasm in plasma): the contrast marks the elements on both sides
    // of the face, as many as for the same cell away from it
    let lambda = "viscosity_ratio = 5.0\n";
    let cell = |x: f64| format!("{lambda}{}", one_cell([x, 1.5, 0.0], [0.0, 0.0, 1.0]));
    let mut across = run(50.0, 1.2e-3, 1e-3, &cell(0.2), "");
    let mut away = run(50.0, 1.2e-3, 1e-3, &cell(12.0), "");
    holds(&mut across, 3);
    holds(&mut away, 1);
    let (a, b) = (across.sim.flow.contrast_elements(), away.sim.flow.contrast_elements());
    assert!(b > 30 && (a as f64 / b as f64 - 1.0).abs() < 0.25, "{a} elements across the face, {b} away");
    // one at set-up, then one per step at most: the contrast follows the cell at a lag
    // (`time.contrast_lag`), here 75 µm/s × 1 ms a step
    let f = across.sim.counters.factorizations;
    assert!((2..=4).contains(&f), "{f} factorizations");
}

#[test]
fn a_doublet_at_fifty_per_second_stays_bounded() {
    let mut r = run(50.0, 1.2e-3, 2e-4, &doublet(2.9), MORSE);
    holds(&mut r, 5);
}

#[test]
fn the_interpenetration_check_sees_a_cell_inside_another() {
    let r = run(10.0, 1.2e-3, 1e-3, &one_cell([12.0, 0.0, 0.0], [0.0, 1.0, 0.0]), "");
    let cells = r.sim.cells().unwrap();
    let x = &cells.positions[0];
    let moved = |d: [f64; 3]| -> Vec<nalgebra::Point3<f64>> {
        x.iter().map(|p| p + nalgebra::Vector3::from(d)).collect()
    };
    let n = cells.model.n_surface();
    // 1 µm along the disc's plane: most of the surface lies inside the other
    let inside = cells.model.vertices_inside(&moved([1.0, 0.0, 0.0]), x);
    assert!(inside > n / 4 && inside < n, "{inside} of {n}");
    // 9 µm apart: none
    assert_eq!(cells.model.vertices_inside(&moved([9.0, 0.0, 0.0]), x), 0);
    // shrunk about its centre by 10 %: every vertex inside
    let c = cells.model.center(x);
    let shrunk: Vec<_> = x.iter().map(|p| c + (p - c) * 0.9).collect();
    assert_eq!(cells.model.vertices_inside(&shrunk, x), n);
}

#[test]
fn a_prestressed_cell_starts_at_its_rest_shape_and_stays_within_the_bounds() {
    // the skeleton unstressed on a near-sphere: the scene key reaches the run's solid, and the
    // cell is placed at the shape it relaxes to at zero load, with the multipliers that hold it
    // (measured: 6.227 aJ at the start, +0.3 % in 6 steps of 1 ms at Ca = 0.009; placed in the
    // disc before 2026-12-24, it started at 10.42 aJ and fell 7 % in the same 6 ms)
    let cell = one_cell([12.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
    let (_, start) = run(10.0, 1.2e-3, 1e-3, &cell, "").sim.cells().unwrap().solid_forces().unwrap();
    assert!(start.abs() < 1e-9, "the disc is unstressed by default: {start}");
    let line = "stress_free = { kind = \"spheroid\", reduced_volume = 0.96 }\n";
    let mut r = run(10.0, 1.2e-3, 1e-3, &format!("{line}{cell}"), "");
    let model = &r.sim.cells().unwrap().model;
    let moved = model.rest.iter().zip(&model.membrane.nodes).map(|(a, b)| (a - b).norm()).fold(0.0, f64::max);
    assert!(moved > 0.05, "the rest shape is not the disc: {moved} µm at most");
    let prestressed = |r: &Run| r.sim.cells().unwrap().solid_forces().unwrap().1;
    let mut energy = vec![prestressed(&r)];
    assert!(energy[0] > 0.1, "the prestress: {} aJ", energy[0]);
    for _ in 0..6 {
        holds(&mut r, 1);
        energy.push(prestressed(&r));
    }
    println!("strain energy (aJ) step by step: {energy:?}");
    // at rest already: the flow's own strain (Ca = 0.009) moves it by well under 1 %
    assert!((energy[6] / energy[0] - 1.0).abs() < 0.01, "{energy:?}");
}
