//! The disk estimate of a run (issue [polish] §1): an upper bound of what a run writes, close
//! enough to be useful, checked against the bytes a small run leaves.

use std::path::Path;

use ifem_core::run::{DiskEstimate, Run};
use ifem_core::scene::Scene;

fn bytes_in(dir: &Path) -> u64 {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            if e.file_type().unwrap().is_dir() { bytes_in(&e.path()) } else { e.metadata().unwrap().len() }
        })
        .sum()
}

#[test]
fn the_estimate_bounds_what_a_run_writes() {
    let dir = std::env::temp_dir().join(format!("ifem-disk-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let text = "[domain]\nsize_um = [24.0, 20.0, 8.0]\nelements = [16, 15, 6]\nband_ratio = 1.0\n\
                [time]\ndt_s = 0.02\nend_s = 0.1\n[[cells.place]]\ncenter_um = [12.0, 0.0, 0.0]\n\
                axis = [0.0, 0.0, 1.0]\n[cells]\nnodes = 300\n[output]\nfields_every = 1\ncheckpoint_every = 1\n";
    let scene = Scene::from_toml(text).unwrap();
    let mesh = scene.geometry().mesh().unwrap();
    let mut run = Run::new(scene.clone(), Some(dir.clone()), &Default::default()).unwrap();
    let particles = run.sim.cells().unwrap().model.n_nodes() as u64;
    while !run.finished() {
        run.step().unwrap();
    }
    run.finish().unwrap();
    let written = bytes_in(&dir);
    // the plots are not in the estimate (a few tens of kB at the end): leave them out
    let plots: u64 = ["mu_eff.png", "adhesion_energy.png"]
        .iter()
        .map(|p| std::fs::metadata(dir.join(p)).map_or(0, |m| m.len()))
        .sum();
    let estimate = DiskEstimate::new(&scene, mesh.n_nodes() as u64, mesh.n_elements() as u64, particles);
    eprintln!("written {} B (plots {plots} B), estimated {estimate:?} = {} B", written, estimate.total());
    assert!(estimate.total() >= written - plots, "{estimate:?} below {written}");
    assert!(estimate.total() <= 4 * written, "{estimate:?} far above {written}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_run_that_cannot_fit_is_refused_before_its_set_up_and_writes_nothing() {
    let dir = std::env::temp_dir().join(format!("ifem-disk-full-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let text = "[time]\ndt_s = 0.01\nend_s = 1e9\nmax_steps = 1000000000000\n[output]\nfields_every = 1\n";
    let scene = Scene::from_toml(text).unwrap();
    let t0 = std::time::Instant::now();
    let e = Run::new(scene, Some(dir.clone()), &Default::default()).err().expect("refused").to_string();
    assert!(e.contains("would write about") && e.contains("are free"), "{e}");
    assert!(t0.elapsed().as_secs_f64() < 5.0, "refused before the factorization: {:?}", t0.elapsed());
    assert!(!dir.join("observables.csv").exists() && !dir.join("fields").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
