//! The sweep's cases and the settled start.

use super::*;

fn options(cells: Cells, holding: Option<Holding>) -> Options {
    Options {
        kind: Kind::ShearRate,
        values: None,
        out: PathBuf::from("unused"),
        end_time: None,
        strain: None,
        dt_factor: None,
        jobs: 1,
        holding,
        cells,
    }
}

#[test]
fn physiological_cases_are_the_doublet_in_plasma_at_equal_strain_per_step() {
    let all = cases(&options(Cells::Physiological, None)).unwrap();
    let rates: Vec<f64> = all.iter().map(|c| c.value).collect();
    assert_eq!(rates, [0.5, 1.6, 5.0, 16.0, 50.0]);
    for c in &all {
        let s = &c.scene;
        assert_eq!(s.cells.stiffness, StiffnessName::Physiological);
        assert_eq!(s.time.stiffening_form, StiffeningForm::ImplicitElastic);
        assert_eq!(s.flow.viscosity_pa_s, PLASMA_PA_S);
        assert_eq!(s.cells.rouleau[0].spacing_um, SWEEP_DOUBLET_SPACING_UM);
        assert!(s.aggregation.is_some());
        // the shipped scene's strain per step (0.01) and total strain (5)
        assert!((s.time.dt_s * c.value - 0.01).abs() < 1e-12, "{}", s.time.dt_s);
        assert!((s.time.end_s * c.value - 5.0).abs() < 1e-9, "{}", s.time.end_s);
    }
    assert!(all.iter().all(|c| c.settled && c.scene.title.contains(&settled_from())));
    let rigid = cases(&options(Cells::Physiological, Some(Holding::Markers))).unwrap();
    assert!(rigid.iter().all(|c| c.scene.time.stiffening_form == StiffeningForm::RigidCells && !c.settled));
    // the printed cells keep their scenes
    let printed = cases(&options(Cells::Printed, None)).unwrap();
    assert!(printed.iter().all(|c| c.scene.cells.stiffness == StiffnessName::Normal));
    // --strain sets every case's total strain, its averaging window in proportion
    let short = cases(&Options { strain: Some(3.0), ..options(Cells::Physiological, None) }).unwrap();
    for c in &short {
        let t = &c.scene.time;
        assert!((t.end_s * c.value - 3.0).abs() < 1e-9 && (t.average_from_s * c.value - 0.6).abs() < 1e-9);
    }
    let both = Options { strain: Some(3.0), end_time: Some(1.0), ..options(Cells::Physiological, None) };
    assert!(cases(&both).err().unwrap().to_string().contains("give one of them"));
    // --dt-factor halves every step and labels the cases apart
    let half = cases(&Options { dt_factor: Some(0.5), ..options(Cells::Physiological, None) }).unwrap();
    for (h, c) in half.iter().zip(&all) {
        assert_eq!((h.scene.time.dt_s, h.scene.time.end_s), (0.5 * c.scene.time.dt_s, c.scene.time.end_s));
        assert_eq!(h.label, format!("{}-dt0.5", c.label));
    }
}

#[test]
fn deforming_cases_with_long_steps_are_preconditioned() {
    let all = cases(&options(Cells::Physiological, None)).unwrap();
    // 0.5 and 1.6 1/s: steps of 20 and 6.25 ms; 5, 16, 50 1/s: 2 ms and below
    let on: Vec<bool> = all.iter().map(|c| c.scene.time.elastic_preconditioner).collect();
    assert_eq!(on, [true, true, false, false, false]);
    // decided on the step the case runs with: halved, 1.6 1/s (3.1 ms) keeps it, --end-time caps it
    let half = cases(&Options { dt_factor: Some(0.5), ..options(Cells::Physiological, None) }).unwrap();
    assert!(half[1].scene.time.elastic_preconditioner && !half[2].scene.time.elastic_preconditioner);
    let short = cases(&Options { end_time: Some(2e-3), ..options(Cells::Physiological, None) }).unwrap();
    assert!(short.iter().all(|c| !c.scene.time.elastic_preconditioner));
    // the rigid cells have no elastic step to precondition
    let rigid = cases(&options(Cells::Physiological, Some(Holding::Markers))).unwrap();
    assert!(rigid.iter().all(|c| !c.scene.time.elastic_preconditioner));
}

/// A small box with one physiological cell (400 particles) at `rate`.
fn small(rate: f64) -> Scene {
    Scene::from_toml(&format!(
        "[domain]\nsize_um = [24.0, 20.0, 12.0]\nelements = [16, 14, 8]\nband_ratio = 1.0\n\
         [flow]\nshear_rate_per_s = {rate}\nviscosity_pa_s = 1.2e-3\n[time]\ndt_s = 1e-3\nend_s = 0.01\n\
         [cells]\nstiffness = \"physiological\"\nnodes = 400\n\
         [[cells.place]]\ncenter_um = [12.0, 1.0, 0.0]\naxis = [0.0, 0.0, 1.0]"
    ))
    .unwrap()
}

#[test]
fn a_case_started_settled_takes_the_positions_and_a_fresh_clock() {
    let mut settling = Run::new(small(50.0), None, &Default::default()).unwrap();
    let placed = settling.sim.state();
    settling.step().unwrap();
    settling.step().unwrap();
    let settled = settling.sim.state();
    assert_ne!(settled.positions, placed.positions, "two steps at 50 1/s move the cell");
    let mut case = Run::new(small(10.0), None, &Default::default()).unwrap();
    let fresh = case.sim.state();
    start_from(&mut case, &settled).unwrap();
    let s = case.sim.state();
    assert_eq!(s.positions, settled.positions);
    assert_eq!(s.multipliers, settled.multipliers);
    assert_eq!((s.time, s.steps, s.counters), (0.0, 0, fresh.counters));
    assert!(s.particle_velocities.is_none());
    let t = case.step().unwrap().time;
    assert!((t - 1e-3).abs() < 1e-15 && case.sim.steps == 1, "t = {t}");
}
