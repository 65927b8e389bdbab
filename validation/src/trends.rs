//! The paper's three trends as validation cases, measured by the sweeps (`apps/sweep`): shear
//! thinning (Fig. 12), stiffening (Fig. 17), Fahraeus–Lindqvist (Fig. 21). The cases run in
//! `out/sweeps/` like `cargo run -p sweep`, so cases a sweep finished earlier are read back.

use std::path::Path;

use anyhow::Result;
use ifem_core::run::Summary;
use sweep::{Kind, Options};

use crate::Case;

/// (label, relative viscosity, parameter set with dt) of every case, or the first failure.
fn measure(
    kind: Kind,
    values: Option<Vec<f64>>,
    end_time: Option<f64>,
    out: &Path,
) -> Result<Vec<(String, f64, String)>> {
    let opts = Options { kind, values, out: out.to_path_buf(), end_time, jobs: 2 };
    // the sweep writes its table and plot under `out`; the report links a copy of the plot
    let mut rows = Vec::new();
    for (case, r) in sweep::sweep(&opts)? {
        let s: Summary = r.map_err(|e| e.context(format!("case {}", case.label)))?;
        let rel = s.tube.as_ref().map_or(s.mu_relative, |t| t.mu_rel);
        rows.push((case.label, rel, format!("{} (dt = {} s)", s.parameter_set, s.dt_s)));
    }
    Ok(rows)
}

fn listing(rows: &[(String, f64, String)]) -> String {
    let items: Vec<String> = rows.iter().map(|(l, v, p)| format!("{l}: {v:.4} [{p}]")).collect();
    items.join("; ")
}

/// Shear thinning: µ_eff at 0.5 1/s above µ_eff at 3 1/s (paper Fig. 12, "a large drop between
/// 0.5 and 3.0 1/s").
pub fn shear_thinning(out: &Path) -> Result<Case> {
    let rows = measure(Kind::ShearRate, Some(vec![0.5, 1.0, 3.0]), None, out)?;
    let ratio = rows[2].1 / rows[0].1;
    // 0.5 and 1 1/s run at the same (capped) step, hence the same tie damping α·Δt·G
    let equal_dt = rows[1].1 / rows[0].1;
    Ok(Case {
        name: "shear thinning, 2-cell rouleau in the sheared box".into(),
        quantity: "µ_eff(3 1/s) / µ_eff(0.5 1/s)".into(),
        reference: "< 1 (paper Fig. 12; Chien et al. 1966)".into(),
        measured: ratio,
        tolerance: "< 1".into(),
        pass: ratio < 1.0,
        detail: format!(
            "µ_eff/µ {}; equal total strain 4.8; the steps differ (capped at 0.05 s) and the tie's damping of deformation grows with α·Δt·G, so part of any trend is numerical: at equal dt, µ_eff(1 1/s)/µ_eff(0.5 1/s) = {equal_dt:.5}",
            listing(&rows)
        ),
    })
}

/// Stiffness: µ_eff rises from soft to normal to hardened cells at 2.5 1/s (paper Fig. 17).
///
/// The semi-implicit tie damps a cell's deformation with `α Δt d_p ∝ α G`, so the raw sweep
/// compares damping as well as stiffness. The case therefore also runs normal cells at α = 5 and
/// soft at α = 25 (every cell's tie then equals the hardened one's) and passes only if the trend
/// holds at equal damping.
pub fn stiffness(out: &Path) -> Result<Case> {
    let rows = measure(Kind::Stiffness, None, None, out)?;
    let (hard, normal, soft) = (rows[0].1, rows[1].1, rows[2].1);
    let opts =
        Options { kind: Kind::Stiffness, values: None, out: out.to_path_buf(), end_time: None, jobs: 2 };
    let mut controls: Vec<sweep::Case> = sweep::cases(&opts)?.into_iter().skip(1).collect();
    for (c, alpha) in controls.iter_mut().zip([5.0, 25.0]) {
        c.scene.time.stiffening = alpha;
        c.label = format!("{}-alpha-{alpha}", c.label);
        c.scene.title = format!("{} (tie α = {alpha})", c.scene.title);
    }
    let root = out.join("stiffness-control");
    ifem_core::output::prepare_dir(&root)?;
    let mut equal = Vec::new();
    for (c, r) in controls.iter().zip(sweep::run_cases(&controls, &root, 2)?) {
        let s = r.map_err(|e| e.context(format!("control case {}", c.label)))?;
        equal.push(s.mu_relative);
    }
    let (normal5, soft25) = (equal[0], equal[1]);
    let physical = hard > normal5 && normal5 > soft25;
    Ok(Case {
        name: "stiffness trend at 2.5 1/s, hardened / normal / soft, at equal tie damping".into(),
        quantity: "µ_eff(hardened) / µ_eff(soft, α = 25)".into(),
        reference: "> 1, rising monotonically (paper Fig. 17)".into(),
        measured: hard / soft25,
        tolerance: "hardened > normal > soft at equal α·G".into(),
        pass: physical,
        detail: format!(
            "µ_eff/µ at α = 1 (raw sweep, monotone: {}) {}; at equal damping: hardened {hard:.4}, normal (α = 5) {normal5:.4}, soft (α = 25) {soft25:.4}; raw spread hardened − soft {:+.4}, of which at equal damping {:+.4}",
            hard > normal && normal > soft,
            listing(&rows),
            hard - soft,
            hard - soft25
        ),
    })
}

/// Fahraeus–Lindqvist: the relative apparent viscosity rises with the tube diameter (paper
/// Fig. 21). Only D = 20–30 µm: the paper's 11 and 15 µm tubes with 10 µm cells need wall
/// elements of ~0.2 µm under the wall-clearance rule and are not run.
pub fn fahraeus_lindqvist(out: &Path) -> Result<Case> {
    // 0.3 s (15 steps): µ_app settles within a few steps (Stokes flow, rigid cells)
    // D = 20 and 25 µm: the 30 µm tube needs about 15 GB with the direct solver and the tie
    let rows = measure(Kind::Diameter, Some(vec![20.0, 25.0]), Some(0.3), out)?;
    let rising = rows.windows(2).all(|w| w[1].1 > w[0].1);
    let first = rows.first().map_or(f64::NAN, |r| r.1);
    let last = rows.last().map_or(f64::NAN, |r| r.1);
    Ok(Case {
        name: "Fahraeus–Lindqvist trend, 3 cells in tubes of D = 20 and 25 µm".into(),
        quantity: "µ_rel(25 µm) / µ_rel(20 µm)".into(),
        reference: "> 1, rising with D (paper Fig. 21, 11–30 µm)".into(),
        measured: last / first,
        tolerance: "µ_rel rising with D".into(),
        pass: rising,
        detail: format!(
            "µ_rel {}; 0.3 s each; the paper keeps the haematocrit near 20 % (3–24 cells), these keep 3 cells, so the haematocrit falls with D",
            listing(&rows)
        ),
    })
}
