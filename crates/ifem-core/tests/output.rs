//! Outputs a user relies on (issue [outputs+reliability]): VTK files read back equal to the state
//! written; `.pvd` collections list existing frames; checkpoints restore a simulation that then
//! continues bit for bit; writes are atomic and versioned; plots are real PNGs.

use std::path::{Path, PathBuf};

use ifem_core::checkpoint::{self, Checkpoint};
use ifem_core::output::fields::{cells_grid, fluid_grid};
use ifem_core::output::vtk::{CellType, DataArray, UnstructuredGrid, Values, read_vtu};
use ifem_core::output::{plot, write_atomic};
use ifem_core::run::Run;
use ifem_core::scene::Scene;

/// A 2-cell rouleau on a coarse mesh, a few steps of 20 ms: fast, with every output on.
const SCENE: &str = r#"
title = "output test"
[domain]
size_um = [32.0, 20.0, 10.0]
elements = [16, 16, 6]
[flow]
shear_rate_per_s = 3.0
[time]
dt_s = 0.02
end_s = 0.12
integrator = "semi-implicit"
[[cells.rouleau]]
count = 2
spacing_um = 3.96
axis = [0.0, 1.0, 0.0]
center_um = [16.0, 0.0, 0.0]
[aggregation]
range = "coarse-grained"
coarse_grained_width_um = 1.0
cutoff_um = 1.2
[output]
every = 1
fields_every = 2
checkpoint_every = 2
"#;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ifem-core-output-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn f64s(a: &DataArray) -> &[f64] {
    match &a.values {
        Values::F64(v) => v,
        Values::I32(_) => panic!("{} is not Float64", a.name),
    }
}

fn read(path: &Path) -> UnstructuredGrid {
    read_vtu(&std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())))
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn vtu_round_trip_is_exact_and_bad_documents_are_refused() {
    let points =
        vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0], [0.1, 0.2, 1.0 / 3.0]];
    let mut g = UnstructuredGrid::new(points);
    g.add_cells(CellType::Triangle, &[0, 1, 2, 0, 2, 3]).unwrap();
    g.add_cells(CellType::Tetra, &[0, 1, 2, 4]).unwrap();
    g.point_data.push(DataArray::f64("p", 1, vec![1e-300, -2.5, std::f64::consts::PI, 7e12, -0.0]));
    g.point_data.push(DataArray::i32("id", 1, vec![0, 1, 2, 3, -4]));
    g.cell_data.push(DataArray::vectors("v", &[[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [0.1, 0.2, 0.3]]));
    let back = read_vtu(&g.to_xml().unwrap()).unwrap();
    assert_eq!(back, g, "every value read back bit for bit");
    // lengths that do not match the counts are refused when writing and when reading
    let mut wrong = g.clone();
    wrong.point_data.push(DataArray::f64("short", 1, vec![1.0; 4]));
    assert!(wrong.to_xml().unwrap_err().to_string().contains("short"));
    assert!(g.clone().add_cells(CellType::Triangle, &[0, 1, 9]).is_err());
    let text = g.to_xml().unwrap();
    assert!(read_vtu(&text[..text.len() / 2]).unwrap_err().to_string().contains("malformed"));
    let cut = text.replacen("NumberOfPoints=\"5\"", "NumberOfPoints=\"6\"", 1);
    assert!(read_vtu(&cut).is_err());
}

#[test]
fn a_run_leaves_frames_equal_to_its_state_and_a_checkpoint_that_restores_it() {
    let dir = tmp("run");
    let scene = Scene::from_toml(SCENE).unwrap();
    let mut run = Run::new(scene.clone(), Some(dir.clone()), &Default::default()).unwrap();
    while !run.finished() {
        run.step().unwrap();
    }
    let summary = run.finish().unwrap();
    assert_eq!(summary.steps, 6);

    // the last fluid frame holds the last step's fields, bit for bit
    let fluid = read(&dir.join("fields/fluid_000006.vtu"));
    let f = run.sim.last_fields().unwrap();
    let mesh = &run.sim.flow.disc.mesh;
    assert_eq!(fluid.points, mesh.nodes);
    assert_eq!(fluid.offsets.len(), mesh.n_elements());
    assert!(fluid.types.iter().all(|&t| t == 12), "hex8 cells");
    let v: Vec<f64> = f.velocity.iter().flatten().copied().collect();
    assert_eq!(f64s(fluid.point_array("velocity").unwrap()), &v[..]);
    assert_eq!(f64s(fluid.point_array("pressure").unwrap()), &f.pressure[..]);
    assert!(v.iter().any(|&x| x != 0.0));

    // the cells frame: one surface per cell, ids, the displacement from the placed shape
    let cells = read(&dir.join("fields/cells_000006.vtu"));
    assert_eq!(cells, cells_grid(&run.sim).unwrap().unwrap());
    let model = &run.sim.cells().unwrap().model;
    assert_eq!(cells.points.len(), 2 * model.n_surface());
    assert_eq!(cells.offsets.len(), 2 * model.membrane.surface.triangles.len());
    let Values::I32(ids) = &cells.point_array("cell_id").unwrap().values else { panic!("ids") };
    assert_eq!(ids.iter().filter(|&&i| i == 1).count(), model.n_surface());
    let x = &run.sim.cells().unwrap().positions[0];
    let s = model.surface_positions(x);
    let d = f64s(cells.point_array("displacement").unwrap());
    let s0 = &run.sim.initial_surfaces()[0][0];
    for k in 0..3 {
        assert_eq!(d[k], s[0][k] - s0[k]);
    }
    let traction = f64s(cells.point_array("adhesion_traction").unwrap());
    assert!(traction.iter().any(|&t| t != 0.0), "the rouleau's cells attract each other");
    assert_eq!(fluid, fluid_grid(&run.sim).unwrap().unwrap());

    // the collections list the frames at steps 2, 4, 6, and every listed file exists
    let pvd = std::fs::read_to_string(dir.join("fluid.pvd")).unwrap();
    let doc = roxmltree::Document::parse(&pvd).unwrap();
    let files: Vec<&str> = doc.descendants().filter_map(|n| n.attribute("file")).collect();
    assert_eq!(files, ["fields/fluid_000002.vtu", "fields/fluid_000004.vtu", "fields/fluid_000006.vtu"]);
    for f in files {
        read(&dir.join(f));
    }

    // the checkpoint holds the final state; restored into a fresh set-up it is the same state
    let ck = Checkpoint::read(&dir).unwrap();
    assert!(ck.finished());
    assert_eq!(ck.sim, run.sim.state());
    assert_eq!(ck.run.mu_history.len(), 6);
    let csv = std::fs::metadata(dir.join("observables.csv")).unwrap().len();
    assert_eq!(ck.run.csv_bytes, csv);
    // plots and the summary
    for png in ["mu_eff.png", "adhesion_energy.png"] {
        let bytes = std::fs::read(dir.join(png)).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{png}");
        let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
        assert_eq!((w, h), plot::SIZE);
    }
    assert!(dir.join("summary.json").exists());
    let leftovers: Vec<_> =
        walk(&dir).into_iter().filter(|p| p.to_string_lossy().contains("partial")).collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}

#[test]
fn a_restored_simulation_continues_bit_for_bit() {
    let scene = Scene::from_toml(SCENE).unwrap();
    let mut a = Run::new(scene.clone(), None, &Default::default()).unwrap();
    for _ in 0..3 {
        a.step().unwrap();
    }
    let state = a.sim.state();
    let mut b = Run::new(scene, None, &Default::default()).unwrap();
    b.sim.restore(&state).unwrap();
    for _ in 0..3 {
        let ra = a.step().unwrap().clone();
        let rb = b.step().unwrap().clone();
        assert_eq!(ra, rb, "same report, bit for bit");
    }
    assert_eq!(a.sim.state().positions, b.sim.state().positions);
    // a state from another scene does not fit
    let other = Scene::from_toml(&SCENE.replace("count = 2", "count = 1")).unwrap();
    let mut c = Run::new(other, None, &Default::default()).unwrap();
    let e = c.sim.restore(&state).unwrap_err().to_string();
    assert!(e.contains("checkpoint.positions") && e.contains("2 cells"), "{e}");
}

#[test]
fn checkpoints_are_atomic_and_versioned() {
    let dir = tmp("ck");
    std::fs::create_dir_all(&dir).unwrap();
    let scene = Scene::from_toml(SCENE).unwrap();
    let mut run = Run::new(scene, Some(dir.clone()), &Default::default()).unwrap();
    run.step().unwrap();
    run.write_checkpoint().unwrap();
    let good = Checkpoint::read(&dir).unwrap();
    assert_eq!(good.sim.steps, 1);
    // a crash in the middle of the next write leaves a partial temporary file: the checkpoint
    // itself is untouched and still reads
    std::fs::write(dir.join(format!("{}.partial", checkpoint::FILE_NAME)), b"\x93garbage").unwrap();
    assert_eq!(Checkpoint::read(&dir).unwrap(), good);
    // an unfinished run's directory is not silently reused
    let e = Run::new(Scene::from_toml(SCENE).unwrap(), Some(dir.clone()), &Default::default())
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("unfinished run") && e.contains("step 1 of 6"), "{e}");
    // another format version is named as such
    let mut future = good.clone();
    future.format_version = 99;
    future.write(&dir).unwrap();
    let e = Checkpoint::read(&dir).unwrap_err().to_string();
    assert!(e.contains("format version 99"), "{e}");
    // damaged bytes are named, not a panic
    write_atomic(&dir.join(checkpoint::FILE_NAME), b"not msgpack at all").unwrap();
    let e = Checkpoint::read(&dir).unwrap_err().to_string();
    assert!(e.contains("checkpoint"), "{e}");
    // a write into a missing directory fails with the path, leaving nothing behind
    let e = write_atomic(&dir.join("missing/sub/file"), b"x").unwrap_err().to_string();
    assert!(e.contains("missing/sub/file"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn plots_refuse_empty_series() {
    let dir = tmp("plot");
    std::fs::create_dir_all(&dir).unwrap();
    let e = plot::line_plot(&dir.join("x.png"), "t", "x", "y", &[(0.0, f64::NAN)]).unwrap_err().to_string();
    assert!(e.contains("no finite points"), "{e}");
    assert!(!dir.join("x.png").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn tick_labels_are_plain_numbers() {
    // the spacing sets the decimals: 0.5 → one, 0.0005 → four; no `9.5000e0`
    assert_eq!(plot::tick_label(9.5, 8.0, 10.0), "9.5");
    assert_eq!(plot::tick_label(10.0, 8.0, 10.0), "10.0");
    assert_eq!(plot::tick_label(0.0012, 0.0, 0.002), "0.0012");
    assert_eq!(plot::tick_label(0.0, 0.0, 0.002), "0.0000");
    assert_eq!(plot::tick_label(1.6, 1.59, 1.62), "1.600");
    assert_eq!(plot::tick_label(20.0, 0.0, 100.0), "20");
    assert_eq!(plot::tick_label(-2.5, -5.0, 5.0), "-2.5");
    // a value between the ticks keeps the digits it needs, a hair below zero prints 0
    assert_eq!(plot::tick_label(1.6133, 1.59, 1.62), "1.6133");
    assert_eq!(plot::tick_label(-1e-18, -1.0, 1.0), "0.0");
    // only very large or very fine axes fall back to one exponent for the whole axis
    assert_eq!(plot::tick_label(1.5e6, 0.0, 2e6), "1.5e6");
    assert_eq!(plot::tick_label(1.2e-6, 1.0e-6, 1.4e-6), "1.2e-6");
    for (lo, hi) in [(0.0, 1.0), (0.125, 24.0), (1.05, 1.17), (0.0, 0.2), (2.0, 10.0)] {
        let f = plot::TickFormat::for_range(lo, hi);
        for k in 0..=10 {
            let v = lo + (hi - lo) * k as f64 / 10.0;
            assert!(!f.label(v).contains('e'), "{lo}..{hi}: {}", f.label(v));
        }
    }
}

#[test]
fn figures_draw_references_bars_and_notes() {
    let dir = tmp("figure");
    std::fs::create_dir_all(&dir).unwrap();
    let fig = plot::Figure {
        title: "µ_eff/µ against shear rate".into(),
        caption: "parameter set: coarse-grained aggregation".into(),
        x_label: "shear rate (1/s)".into(),
        y_label: "µ_eff/µ (–)".into(),
        series: vec![
            plot::Series::new("ours", &[(0.5, 1.61), (1.0, 1.614), (3.0, 1.608)], plot::Style::Line)
                .with_errors(vec![0.003, 0.003, 0.0026])
                .with_point_labels(vec!["dt 0.05 s".into(), "dt 0.05 s".into(), "dt 0.02 s".into()]),
            plot::Series::new("reference", &[(0.5, 1.6), (3.0, 1.6)], plot::Style::Dashed),
            plot::Series::new("point", &[(0.0, 1.605)], plot::Style::Markers),
        ],
        notes: vec!["a note long enough to wrap onto a second line under the legend, ".repeat(3)],
    };
    let path = dir.join("fig.png");
    plot::figure(&path, &fig).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    // the legend and the notes grow the plot downwards
    assert_eq!(w, plot::SIZE.0);
    assert!(h > plot::SIZE.1, "{h}");
    // a figure with nothing finite is refused like a line plot
    let empty =
        plot::Figure { series: vec![plot::Series::new("x", &[(f64::NAN, 1.0)], plot::Style::Line)], ..fig };
    assert!(
        plot::figure(&dir.join("empty.png"), &empty).unwrap_err().to_string().contains("no finite points")
    );
    assert!(!dir.join("empty.png").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn pictures_of_the_cells_are_written_when_asked() {
    let dir = tmp("pictures");
    let text = SCENE.replace("checkpoint_every = 2", "checkpoint_every = 2\npictures_every = 4");
    let mut run = Run::new(Scene::from_toml(&text).unwrap(), Some(dir.clone()), &Default::default()).unwrap();
    while !run.finished() {
        run.step().unwrap();
    }
    // every 4 steps and at the end (6): two pictures, real PNGs, nothing half-written
    let mut names: Vec<String> = std::fs::read_dir(dir.join("pictures"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["cells_000004.png", "cells_000006.png"]);
    for n in &names {
        let bytes = std::fs::read(dir.join("pictures").join(n)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n") && bytes.len() > 10_000, "{n}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
