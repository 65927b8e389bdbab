//! The tube-app binary (paper §3.4): plasma alone gives µ_rel = 1 exactly and µ_app = µ up to the
//! mesh's error (inflow and periodic drives); a cell in the tube is carried downstream, raises the
//! apparent viscosity and keeps its volume, and the run leaves its summary keys and plots; a cell
//! too close to the wall for the mesh, and a scene without a tube, are refused with the reason.

use std::path::{Path, PathBuf};
use std::process::Command;

/// A small tube (D = 20 µm, L = 20 µm, 4.4k nodes) with one centred cell facing the flow.
const SMALL: &str = r#"
title = "test: one cell in a 20 µm tube"
[tube]
diameter_um = 20.0
length_um = 20.0
mean_velocity_um_s = 10.0
core_elements = 8
ring_layers = 4
axial_elements = 20
[time]
dt_s = 0.02
end_s = 0.06
integrator = "semi-implicit"
[[cells.place]]
center_um = [7.0, 0.0, 0.0]
axis = [1.0, 0.0, 0.0]
[output]
fields_every = 1
"#;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tube-app-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(dir: &Path, scene: &str, args: &[&str]) -> std::process::Output {
    let path = dir.join("scene.toml");
    std::fs::write(&path, scene).unwrap();
    Command::new(env!("CARGO_BIN_EXE_tube-app"))
        .args(["--scene", path.to_str().unwrap(), "--out", dir.join("out").to_str().unwrap(), "--quiet"])
        .args(args)
        .env("RUST_BACKTRACE", "0")
        .output()
        .unwrap()
}

fn json(out: &std::process::Output) -> serde_json::Value {
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON object")
}

#[test]
fn plasma_alone_has_relative_viscosity_one_for_both_drives() {
    for drive in ["inflow", "periodic"] {
        let dir = tmp(&format!("plasma-{drive}"));
        let v = json(&run(&dir, SMALL, &["--no-cells", "--drive", drive, "--json"]));
        let mu = v["mu_app_pa_s"].as_f64().unwrap();
        // measured −3.05 % (inflow) on this coarse O-grid (32 wall segments, 4 ring layers): the
        // polygonal section and the discrete flow rate; µ_rel divides it out
        assert!((mu / 1e-3 - 1.0).abs() < 0.04, "{drive}: µ_app = {mu} (mesh error above 4 %)");
        assert!((v["mu_rel"].as_f64().unwrap() - 1.0).abs() < 1e-9, "{drive}: {}", v["mu_rel"]);
        assert_eq!(v["geometry"], "tube");
        assert!(v["parameter_set"].as_str().unwrap().contains("tube D = 20"));
        // the periodic drive delivers the mean velocity asked for (up to the mesh): Q ≈ π R² ū
        let q = v["flow_rate_um3_s"].as_f64().unwrap();
        let expected = std::f64::consts::PI * 100.0 * 10.0;
        assert!((q / expected - 1.0).abs() < 0.03, "{drive}: Q = {q}, π R² ū = {expected}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn a_cell_is_carried_downstream_and_raises_the_apparent_viscosity() {
    let dir = tmp("cell");
    let v = json(&run(&dir, SMALL, &["--json"]));
    for key in ["mu_app_pa_s", "mu_rel", "radial_distance_final_um", "cell_free_layer_um", "parameter_set"] {
        assert!(!v[key].is_null(), "summary lacks {key}: {v}");
    }
    let mu_rel = v["mu_rel"].as_f64().unwrap();
    assert!(mu_rel > 1.0 && mu_rel < 5.0, "µ_rel = {mu_rel}");
    assert!(v["max_volume_drift"].as_f64().unwrap() < 1e-3);
    // a centred cell stays on the axis; its outer edge is its radius (5 µm): layer ≈ 10 − 5
    assert!(v["radial_distance_final_um"].as_f64().unwrap() < 0.05);
    let layer = v["cell_free_layer_um"].as_f64().unwrap();
    assert!((layer - 5.0).abs() < 0.3, "cell-free layer {layer}");
    // downstream at a speed between the mean and the centreline velocity (10 and 20 µm/s)
    let ck = ifem_core::checkpoint::Checkpoint::read(&dir.join("out")).unwrap();
    let last = ck.run.last.unwrap();
    let speed = (last.centers[0][0] - 7.0) / last.time;
    assert!(speed > 5.0 && speed < 20.0, "cell speed {speed} µm/s");
    for f in [
        "mu_app.png",
        "radial_distance.png",
        "adhesion_energy.png",
        "cells.pvd",
        "fluid.pvd",
        "observables.csv",
    ] {
        assert!(dir.join("out").join(f).exists(), "{f}");
    }
    let csv = std::fs::read_to_string(dir.join("out/observables.csv")).unwrap();
    assert!(csv.lines().nth(1).unwrap().contains("mu_app_pa_s,adhesion_energy_aj,elastic_energy_aj,flow_rate_um3_s,radial_distance_um,cell_free_layer_um"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_cell_too_close_to_the_wall_and_a_box_scene_are_refused() {
    let dir = tmp("bad");
    let near = SMALL.replace("center_um = [7.0, 0.0, 0.0]", "center_um = [7.0, 3.5, 0.0]");
    let out = run(&dir, &near, &[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("too close to a wall") && !err.contains("panicked"),
        "{err}"
    );
    let out = run(&dir, "[[cells.rouleau]]\ncount = 2\n", &[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("no [tube]"), "{err}");
    let both = format!("{SMALL}\n[domain]\nelements = [4, 4, 4]\n");
    let out = run(&dir, &both, &[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("either a [domain]"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
