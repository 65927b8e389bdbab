//! Stop and resume (issue [outputs+reliability] items 2 and 6): a run killed with SIGKILL in the
//! middle and resumed with `--resume` ends in the same state as an uninterrupted run — bit for
//! bit: the observables file, the last ParaView frames and the checkpointed particle positions
//! are identical. (Everything the step reads is in the checkpoint or rebuilt deterministically
//! from the scene; the parallel loops collect in order, and faer's factorization is the same for
//! the same matrix, so there is no round-off difference to allow for.) A write that fails in the
//! middle of a run stops it with the path named and the last checkpoint intact.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use ifem_core::checkpoint::Checkpoint;

/// The rouleau held by the tie on a coarse mesh: 40 steps of ~0.2 s, a checkpoint every step.
fn scene(dir: &Path) -> PathBuf {
    let text = include_str!("../scenes/rouleau-tie.toml")
        .replace("elements = [24, 24, 8]", "elements = [16, 16, 6]")
        .replace("end_s = 1.6", "end_s = 0.8")
        .replace("average_from_s = 0.4", "average_from_s = 0.2")
        .replace("every = 1", "every = 1\nfields_every = 4\ncheckpoint_every = 1");
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// The default rouleau (rigid cells at markers) on a coarse mesh: 12 steps, a checkpoint every
/// step — the constraint's kept block, warm start and bookkeeping go through the checkpoint.
fn rigid_scene(dir: &Path) -> PathBuf {
    let text = include_str!("../scenes/default.toml")
        .replace("elements = [24, 24, 8]", "elements = [16, 16, 6]")
        .replace("end_s = 1.68", "end_s = 1.44")
        .replace("every = 1", "every = 1\nfields_every = 4\ncheckpoint_every = 1");
    assert!(text.contains("rigid-cells") && text.contains("end_s = 1.44"), "the default scene changed");
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("shear-app-resume-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_shear-app"));
    c.env("RUST_BACKTRACE", "0");
    c
}

fn run_to_end(args: &[&str]) {
    let out = bin().args(args).arg("--quiet").output().unwrap();
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

/// Waits until the checkpoint in `dir` has at least `steps` steps.
fn wait_for_checkpoint(dir: &Path, steps: usize, child: &mut std::process::Child) -> usize {
    let t0 = Instant::now();
    loop {
        if let Ok(ck) = Checkpoint::read(dir) {
            if ck.sim.steps >= steps {
                return ck.sim.steps;
            }
        }
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the run ended ({status}) before its checkpoint reached step {steps}");
        }
        assert!(t0.elapsed() < Duration::from_secs(600), "no checkpoint after 10 minutes");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn a_killed_run_resumes_to_the_same_final_state() {
    let dir = tmp("kill");
    let scene = scene(&dir);
    kill_and_resume(&dir, &scene, 40, 5);
}

#[test]
fn a_killed_run_of_rigid_cells_resumes_to_the_same_final_state() {
    let dir = tmp("kill-rigid");
    let scene = rigid_scene(&dir);
    kill_and_resume(&dir, &scene, 12, 3);
}

/// Runs `scene` (`steps` steps, frames every 4) whole and, in another directory, killed once its
/// checkpoint reaches step `kill_at` and resumed: the two end bit for bit alike.
fn kill_and_resume(dir: &Path, scene: &Path, steps: usize, kill_at: usize) {
    let (a, b) = (dir.join("uninterrupted"), dir.join("killed"));
    run_to_end(&["--scene", scene.to_str().unwrap(), "--out", a.to_str().unwrap()]);

    let mut child = bin()
        .args(["--scene", scene.to_str().unwrap(), "--out", b.to_str().unwrap(), "--quiet"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let at = wait_for_checkpoint(&b, kill_at, &mut child);
    child.kill().unwrap(); // SIGKILL: no chance to clean up
    child.wait().unwrap();
    let ck = Checkpoint::read(&b).unwrap();
    assert!(!ck.finished() && ck.sim.steps >= at, "killed mid-run at step {}", ck.sim.steps);
    // a plain restart into the same directory is refused, naming --resume
    let out =
        bin().args(["--scene", scene.to_str().unwrap(), "--out", b.to_str().unwrap()]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--resume"));

    run_to_end(&["--resume", b.to_str().unwrap()]);
    let (ca, cb) = (Checkpoint::read(&a).unwrap(), Checkpoint::read(&b).unwrap());
    assert!(ca.finished() && cb.finished());
    assert_eq!(ca.sim.steps, steps);
    assert_eq!(ca.sim.positions, cb.sim.positions, "particle positions bit for bit");
    assert_eq!(ca.sim.warm_start, cb.sim.warm_start);
    assert_eq!(ca.sim.constraint, cb.sim.constraint);
    assert_eq!(ca.run.mu_history, cb.run.mu_history);
    let last = [format!("fields/fluid_{steps:06}.vtu"), format!("fields/cells_{steps:06}.vtu")];
    for f in ["observables.csv", "fluid.pvd", "cells.pvd", &last[0], &last[1]] {
        let (x, y) = (std::fs::read(a.join(f)).unwrap(), std::fs::read(b.join(f)).unwrap());
        assert!(x == y, "{f} differs between the uninterrupted and the resumed run");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(b.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["steps"], steps);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_failed_write_mid_run_stops_with_the_last_checkpoint_intact() {
    let dir = tmp("write");
    let scene = scene(&dir);
    let out = dir.join("out");
    let mut child = bin()
        .args(["--scene", scene.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for_checkpoint(&out, 4, &mut child);
    // the frames directory becomes a plain file: the next frame cannot be written
    // (the run may recreate the directory between the two calls: try again)
    for attempt in 0.. {
        let _ = std::fs::remove_dir_all(out.join("fields"));
        if std::fs::write(out.join("fields"), b"in the way").is_ok() {
            break;
        }
        assert!(attempt < 100, "could not replace the fields directory");
    }
    let result = child.wait_with_output().unwrap();
    assert!(!result.status.success(), "the run must stop");
    let err = String::from_utf8_lossy(&result.stderr);
    assert!(err.contains("fields") && !err.contains("panicked"), "{err}");
    let ck = Checkpoint::read(&out).expect("the last checkpoint is intact");
    assert!(!ck.finished() && ck.sim.steps >= 4, "step {}", ck.sim.steps);
    let _ = std::fs::remove_dir_all(&dir);
}
