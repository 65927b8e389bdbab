//! The sweep command: a two-case shear-rate sweep writes its table (one `ok` row per case, the
//! parameter set in each) and its plot; run again, it reads the finished cases back instead of
//! redoing them; bad values and a holding that does not apply are named.

use std::process::Command;

fn sweep(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sweep")).args(args).env("RUST_BACKTRACE", "0").output().unwrap()
}

#[test]
fn a_small_shear_rate_sweep_writes_its_table_and_resumes() {
    let dir = std::env::temp_dir().join(format!("sweep-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let args = ["shear-rate", "--values", "1,3", "--end-time", "0.04", "--out", dir.to_str().unwrap()];
    let out = sweep(&args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let csv = std::fs::read_to_string(dir.join("shear-rate.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().filter(|l| !l.starts_with('#')).skip(1).collect();
    assert_eq!(rows.len(), 2, "{csv}");
    for r in &rows {
        assert!(r.contains(",ok,") && r.contains("coarse-grained"), "{r}");
        let rel: f64 = r.split(',').nth(3).unwrap().parse().unwrap();
        assert!(rel > 1.0 && rel < 10.0, "{r}");
    }
    let png = std::fs::read(dir.join("shear-rate.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG"));
    // again: both cases are read back, not rerun, and the table is the same
    let out = sweep(&args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert_eq!(err.matches("finished earlier, read back").count(), 2, "{err}");
    assert_eq!(
        std::fs::read_to_string(dir.join("shear-rate.csv")).unwrap().lines().count(),
        csv.lines().count()
    );
    let bad = sweep(&["shear-rate", "--values", "-1", "--out", dir.to_str().unwrap()]);
    assert!(!bad.status.success() && String::from_utf8_lossy(&bad.stderr).contains("must be positive"));
    // rigid cells have no elasticity to sweep; the tube has no holding to choose
    let bad = sweep(&["stiffness", "--holding", "markers", "--out", dir.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(!bad.status.success() && err.contains("--holding markers") && err.contains("the tie"), "{err}");
    let bad = sweep(&["diameter", "--holding", "tie", "--out", dir.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(!bad.status.success() && err.contains("does not apply to the tube"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_physiological_sweep_runs_its_cells_held_rigid_and_refuses_the_tie() {
    // two steps of the doublet at 50 1/s (dt = 0.2 ms), its cells held rigid at markers (the
    // deforming cases' first steps, the faces zipping up, take ~1 min each: their scenes are
    // checked in the library's tests)
    let dir = std::env::temp_dir().join(format!("sweep-phys-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let d = dir.to_str().unwrap();
    let args = [
        "shear-rate",
        "--cells",
        "physiological",
        "--holding",
        "markers",
        "--values",
        "50",
        "--end-time",
        "4e-4",
        "--out",
        d,
    ];
    let r = sweep(&args);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let csv = std::fs::read_to_string(dir.join("shear-rate.csv")).unwrap();
    let row = csv.lines().find(|l| l.starts_with("50,")).unwrap_or_else(|| panic!("{csv}"));
    assert!(row.contains(",ok,") && row.contains("physiological cells"), "{row}");
    let rel: f64 = row.split(',').nth(3).unwrap().parse().unwrap();
    assert!(rel.is_finite() && rel > 0.5 && rel < 2.0, "{row}");
    let summary = std::fs::read_to_string(dir.join("shear-rate/case-50/summary.json")).unwrap();
    assert!(summary.contains("\"rigid-cells\""), "{summary}");
    let bad = sweep(&["shear-rate", "--cells", "physiological", "--holding", "tie", "--out", d]);
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(!bad.status.success() && err.contains("the tie damps the deformation"), "{err}");
    let bad = sweep(&["shear-rate", "--holding", "implicit-elastic", "--out", d]);
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(!bad.status.success() && err.contains("rigid for all purposes"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
