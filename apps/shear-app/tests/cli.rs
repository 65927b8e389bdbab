//! The shear-app binary: plasma only gives µ_eff = µ; the embedded default rouleau finishes with
//! µ_eff above the plasma viscosity and a volume drift below 0.5 %, and leaves ParaView frames
//! that read back, a checkpoint and two plots; every shipped scene parses
//! and places its cells validly; bad options and bad scenes fail with a message naming them,
//! without a panic.

use std::path::PathBuf;
use std::process::Command;

fn run(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_shear-app"))
        .args(args)
        .env("RUST_BACKTRACE", "0")
        .output()
        .expect("run shear-app")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("shear-app-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn plasma_only_gives_the_plasma_viscosity() {
    let out_dir = tmp("plasma");
    for solver in ["direct", "iterative"] {
        let out = run(&[
            "--no-cells",
            "--elements",
            "8,6,3",
            "--end-time",
            "0.003",
            "--dt",
            "0.001",
            "--solver",
            solver,
            "--json",
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("stdout is one JSON object");
        let mu = v["mu_eff_pa_s"].as_f64().expect("mu_eff_pa_s");
        assert!((mu / 1e-3 - 1.0).abs() < 1e-9, "{solver}: mu_eff = {mu}");
        assert_eq!(v["cells"], 0);
        assert_eq!(v["steps"], 3);
        assert!(v["parameter_set"].as_str().is_some());
    }
    let _ = std::fs::remove_dir_all(&out_dir);
}

#[test]
fn default_rouleau_is_more_viscous_than_plasma_and_keeps_its_volume() {
    let out_dir = tmp("default");
    let out = run(&["--json", "--quiet", "--out", out_dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.stderr.is_empty(), "--quiet: {}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("stdout is one JSON object");
    let mu = v["mu_eff_pa_s"].as_f64().unwrap();
    assert!(mu > 1.2e-3 && mu < 1e-2, "mu_eff = {mu}");
    let drift = v["max_volume_drift"].as_f64().unwrap();
    assert!(drift < 5e-3, "volume drift {drift}");
    assert_eq!(v["cells"], 2);
    assert_eq!(v["steps"], 14);
    // rigid cells at markers: the fluid operator factored once for the whole run
    assert_eq!(v["holding"], "rigid-cells");
    assert_eq!(v["counters"]["factorizations"], 1);
    let ead = v["adhesion_energy_final"].as_f64().unwrap();
    assert!(ead < 0.0, "the rouleau is still bound at the end: {ead}");
    assert!(v["seconds_per_step"].as_f64().unwrap() > 0.0);
    assert!(v["parameter_set"].as_str().unwrap().contains("coarse-grained"));
    let csv = std::fs::read_to_string(out_dir.join("observables.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().filter(|l| !l.starts_with('#')).collect();
    assert!(rows[0].starts_with("step,time_s,mu_eff_pa_s,adhesion_energy_aj"), "{}", rows[0]);
    assert_eq!(rows.len(), 15, "header + one row per step");
    assert!(out_dir.join("summary.json").exists());
    // ParaView: both collections list frames every 10 steps and the last, each a readable .vtu of
    // the right size
    for (pvd, points) in [("fluid.pvd", v["mesh_nodes"].as_u64().unwrap() as usize), ("cells.pvd", 2 * 872)] {
        let text = std::fs::read_to_string(out_dir.join(pvd)).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{pvd}: {e}"));
        let files: Vec<&str> = doc.descendants().filter_map(|n| n.attribute("file")).collect();
        assert_eq!(files.len(), 2, "{pvd}: frames at steps 10 and 14");
        for f in files {
            let g = ifem_core::output::vtk::read_vtu(&std::fs::read_to_string(out_dir.join(f)).unwrap())
                .unwrap_or_else(|e| panic!("{f}: {e}"));
            assert_eq!(g.points.len(), points, "{f}");
        }
    }
    // the final checkpoint and the two plots
    let ck = ifem_core::checkpoint::Checkpoint::read(&out_dir).unwrap();
    assert!(ck.finished() && ck.sim.steps == 14);
    for png in ["mu_eff.png", "adhesion_energy.png"] {
        let bytes = std::fs::read(out_dir.join(png)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n") && bytes.len() > 10_000, "{png}");
    }
    let _ = std::fs::remove_dir_all(&out_dir);
}

#[test]
fn shipped_scenes_parse_and_place_their_cells() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let scene =
            ifem_core::scene::Scene::from_toml(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let placements = scene.placements().unwrap();
        assert!(!placements.is_empty(), "{}: no cells", path.display());
        let model = ifem_core::cells::CellModel::new(scene.membrane().unwrap()).unwrap();
        let g = scene.geometry();
        ifem_core::cells::check_cells_fit(&model, &placements, &|p| g.forbidden(p, 0.0), g.periods())
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let (effects, _) = ifem_core::effects::Effects::resolve(&scene, placements.len()).unwrap();
        assert!(effects.elasticity);
        n += 1;
    }
    assert_eq!(
        n, 13,
        "default (rigid cells), the rouleau with the tie, §3.1 adhered cell and rouleau, 6 cells × 3 rates, 10 cells × 3 rates, one physiological cell, the physiological doublet and rouleau"
    );
}

#[test]
fn bad_options_and_scenes_are_named() {
    let dir = tmp("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let unknown = dir.join("unknown.toml");
    std::fs::write(&unknown, "[flow]\nshear_rate = 2.0\n").unwrap();
    let overlap = dir.join("overlap.toml");
    std::fs::write(&overlap, "[[cells.rouleau]]\ncount = 2\nspacing_um = 2.0\n").unwrap();
    let missing = dir.join("missing.toml");
    for (args, needle) in [
        (vec!["--shear-rate", "-1"], "--shear-rate"),
        (vec!["--viscosity", "0"], "--viscosity"),
        (vec!["--elements", "4,4"], "--elements"),
        (vec!["--band-refinement", "0.5"], "--band-refinement"),
        (vec!["--solver", "fast"], "solver"),
        (vec!["--dt", "0"], "--dt"),
        (vec!["--scene", unknown.to_str().unwrap()], "shear_rate"),
        (vec!["--scene", overlap.to_str().unwrap(), "--out", dir.join("o").to_str().unwrap()], "overlap"),
        (vec!["--scene", missing.to_str().unwrap()], "missing.toml"),
    ] {
        let out = run(&args);
        assert!(!out.status.success(), "{args:?} should fail");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
