//! The README's table of rejected input, one test per row: each bad input fails before any work
//! with an error naming the field (or file) and the reason, exit status non-zero, no panic; a run
//! that diverges mid-way stops with the step and the cause and writes its last good state.

use std::path::PathBuf;
use std::process::Command;

/// A valid small scene (one cell, coarse mesh) that each row breaks in one place.
const BASE: &str = r#"
[domain]
size_um = [24.0, 20.0, 8.0]
elements = [16, 15, 6]
band_ratio = 1.0
[time]
dt_s = 0.02
end_s = 0.1
[[cells.place]]
center_um = [12.0, 0.0, 0.0]
axis = [0.0, 0.0, 1.0]
"#;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("shear-app-bad-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs shear-app on `scene` (written to a file) with `args`; returns stderr of the failure.
fn fails(name: &str, scene: &str, args: &[&str]) -> String {
    let dir = tmp(name);
    let path = dir.join("scene.toml");
    std::fs::write(&path, scene).unwrap();
    let out_dir = dir.join("out");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_shear-app"));
    cmd.env("RUST_BACKTRACE", "0").args(args);
    if !args.contains(&"--resume") {
        cmd.args(["--scene", path.to_str().unwrap()]);
        if !args.contains(&"--out") {
            cmd.args(["--out", out_dir.to_str().unwrap()]);
        }
    }
    let out = cmd.output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!out.status.success(), "{name}: should fail\n{err}");
    assert!(!err.contains("panicked"), "{name}: panicked\n{err}");
    let _ = std::fs::remove_dir_all(&dir);
    err
}

fn expect(err: &str, needles: &[&str]) {
    for n in needles {
        assert!(err.contains(n), "missing `{n}` in:\n{err}");
    }
}

#[test]
fn malformed_toml() {
    expect(&fails("toml", "[time\ndt_s = 0.02", &[]), &["scene", "TOML parse error", "line 1"]);
}

#[test]
fn unknown_key() {
    let e = fails("key", &BASE.replace("dt_s", "time_step_s"), &[]);
    expect(&e, &["unknown field", "time_step_s"]);
}

#[test]
fn non_positive_viscosity() {
    let e = fails("visc", &format!("{BASE}\n[flow]\nviscosity_pa_s = 0.0"), &[]);
    expect(&e, &["flow.viscosity_pa_s", "must be positive"]);
}

#[test]
fn non_positive_size() {
    let e = fails("size", &BASE.replace("[24.0, 20.0, 8.0]", "[24.0, -20.0, 8.0]"), &[]);
    expect(&e, &["domain.size_um[1]", "must be positive"]);
}

#[test]
fn non_positive_time_step() {
    let e = fails("dt", &BASE.replace("dt_s = 0.02", "dt_s = 0.0"), &[]);
    expect(&e, &["time.dt_s", "must be positive"]);
}

#[test]
fn cells_overlapping_each_other() {
    let two = format!("{BASE}\n[[cells.place]]\ncenter_um = [13.0, 0.0, 0.0]\naxis = [0.0, 0.0, 1.0]");
    expect(&fails("overlap", &two, &[]), &["cells", "overlap"]);
}

#[test]
fn cell_overlapping_a_wall() {
    let e = fails("wall", &BASE.replace("[12.0, 0.0, 0.0]", "[12.0, 6.0, 0.0]"), &[]);
    expect(&e, &["cells", "wall"]);
}

#[test]
fn cell_too_close_to_a_wall_for_the_mesh() {
    let e = fails("close", &BASE.replace("[12.0, 0.0, 0.0]", "[12.0, 3.5, 0.0]"), &[]);
    expect(&e, &["cells[0]", "too close to a wall for this mesh", "2.6 local element sizes"]);
}

#[test]
fn cell_outside_the_domain() {
    let e = fails("outside", &BASE.replace("[12.0, 0.0, 0.0]", "[30.0, 0.0, 0.0]"), &[]);
    expect(&e, &["cells[0]", "outside the box"]);
}

#[test]
fn mesh_too_coarse_for_the_kernel_support() {
    let e = fails("coarse", &BASE.replace("[16, 15, 6]", "[4, 15, 6]"), &[]);
    expect(&e, &["domain.elements", "too coarse", "support along x"]);
}

#[test]
fn time_step_above_the_explicit_bound() {
    let e = fails("explicit", &BASE.replace("end_s = 0.1", "end_s = 0.1\nintegrator = \"explicit\""), &[]);
    expect(&e, &["explicit coupling", "stable step", "max_substeps"]);
}

#[test]
fn unwritable_output_directory() {
    let dir = tmp("unwritable-target");
    let file = dir.join("a-file");
    std::fs::write(&file, b"x").unwrap();
    let target = file.join("out");
    let e = fails("unwritable", BASE, &["--out", target.to_str().unwrap()]);
    expect(&e, &["a-file/out", "cannot create the output directory"]);
    // reported before the set-up: no step ran
    assert!(!e.contains("step 1"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn resume_without_a_checkpoint() {
    let dir = tmp("nock-target");
    let e = fails("nock", BASE, &["--resume", dir.to_str().unwrap()]);
    expect(&e, &["checkpoint.msgpack", "cannot read the checkpoint"]);
    std::fs::write(dir.join("checkpoint.msgpack"), b"\x00\x01garbage").unwrap();
    let e = fails("nock2", BASE, &["--resume", dir.to_str().unwrap()]);
    expect(&e, &["not an ifem-blood checkpoint"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn resume_with_scene_options() {
    let e = fails("conflict", BASE, &["--resume", "x", "--dt", "0.1"]);
    expect(&e, &["--resume", "cannot be used with"]);
}

#[test]
fn divergence_mid_run_writes_the_last_good_state() {
    // α fixed far below the stable value: the stability number is ~30 (> 2), the cell blows up
    let unstable = BASE.replace(
        "end_s = 0.1",
        "end_s = 0.4\nintegrator = \"semi-implicit\"\nstiffening = 0.02\nadapt_stiffening = false",
    );
    let dir = tmp("diverge");
    let path = dir.join("scene.toml");
    std::fs::write(&path, unstable).unwrap();
    let out_dir = dir.join("out");
    let out = Command::new(env!("CARGO_BIN_EXE_shear-app"))
        .args(["--scene", path.to_str().unwrap(), "--out", out_dir.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && !err.contains("panicked"), "{err}");
    expect(&err, &["diverged at step", "unstable", "stability number", "last good state"]);
    let ck = ifem_core::checkpoint::Checkpoint::read(&out_dir).unwrap();
    let failed: usize =
        err.split("diverged at step ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
    assert_eq!(ck.sim.steps + 1, failed, "the checkpoint is the state before the failed step");
    assert!(ck.sim.positions.iter().flatten().flatten().all(|v| v.is_finite()));
    let cells = std::fs::read_to_string(out_dir.join("fields/cells_last_good.vtu")).unwrap();
    ifem_core::output::vtk::read_vtu(&cells).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_unbounded_end_time() {
    // a typo for 1.2: 5e13 steps, refused at once (before the mesh or the cells are built)
    let t0 = std::time::Instant::now();
    let scene = BASE.replace("end_s = 0.1", "end_s = 1e12");
    let err = fails("unbounded", &scene, &[]);
    expect(&err, &["invalid `time.end_s`", "5.000e13 steps", "time.max_steps = 1000000"]);
    assert!(t0.elapsed().as_secs_f64() < 5.0, "refused at once, took {:?}", t0.elapsed());
}

#[test]
fn outputs_larger_than_the_free_space() {
    // raised on purpose, but 2e10 frames of a 3,000-node mesh do not fit on any disk
    let scene =
        BASE.replace("end_s = 0.1", "end_s = 4e8\nmax_steps = 100000000000") + "[output]\nfields_every = 1\n";
    let err = fails("disk", &scene, &[]);
    expect(&err, &["would write about", "frames", "are free", "output.fields_every"]);
}
