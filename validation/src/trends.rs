//! The paper's three trends as validation cases, measured by the sweeps (`apps/sweep`): shear
//! thinning (Fig. 12), stiffening (Fig. 17), Fahraeus–Lindqvist (Fig. 21). The cases run in
//! `out/sweeps/` like `cargo run -p sweep`, so cases a sweep finished earlier are read back.

use std::path::Path;

use anyhow::Result;
use ifem_core::run::Summary;
use sweep::{Kind, Options};

use crate::Case;

/// (label, relative viscosity, parameter set) of every case, or the first failure.
fn measure(kind: Kind, values: Option<Vec<f64>>, out: &Path) -> Result<Vec<(String, f64, String)>> {
    let opts = Options { kind, values, out: out.to_path_buf(), end_time: None, jobs: 2 };
    // the sweep writes its table and plot under `out`; the report links a copy of the plot
    let mut rows = Vec::new();
    for (case, r) in sweep::sweep(&opts)? {
        let s: Summary = r.map_err(|e| e.context(format!("case {}", case.label)))?;
        let rel = s.tube.as_ref().map_or(s.mu_relative, |t| t.mu_rel);
        rows.push((case.label, rel, s.parameter_set));
    }
    Ok(rows)
}

fn listing(rows: &[(String, f64, String)]) -> String {
    let items: Vec<String> = rows.iter().map(|(l, v, _)| format!("{l}: {v:.4}")).collect();
    format!("{}; parameter set: {}", items.join(", "), rows.first().map_or("", |r| r.2.as_str()))
}

/// Shear thinning: µ_eff at 0.5 1/s above µ_eff at 3 1/s (paper Fig. 12, "a large drop between
/// 0.5 and 3.0 1/s").
pub fn shear_thinning(out: &Path) -> Result<Case> {
    let rows = measure(Kind::ShearRate, Some(vec![0.5, 3.0]), out)?;
    let ratio = rows[1].1 / rows[0].1;
    Ok(Case {
        name: "shear thinning, 2-cell rouleau in the sheared box".into(),
        quantity: "µ_eff(3 1/s) / µ_eff(0.5 1/s)".into(),
        reference: "< 1 (paper Fig. 12; Chien et al. 1966)".into(),
        measured: ratio,
        tolerance: "< 1".into(),
        pass: ratio < 1.0,
        detail: format!("µ_eff/µ {}; equal strain per step and total strain 4.8", listing(&rows)),
    })
}

/// Stiffness: µ_eff rises from soft to normal to hardened cells at 2.5 1/s (paper Fig. 17).
pub fn stiffness(out: &Path) -> Result<Case> {
    let rows = measure(Kind::Stiffness, None, out)?;
    let (hard, normal, soft) = (rows[0].1, rows[1].1, rows[2].1);
    Ok(Case {
        name: "stiffness trend at 2.5 1/s, hardened / normal / soft".into(),
        quantity: "µ_eff(hardened) / µ_eff(soft)".into(),
        reference: "> 1, rising monotonically (paper Fig. 17)".into(),
        measured: hard / soft,
        tolerance: "hardened > normal > soft".into(),
        pass: hard > normal && normal > soft,
        detail: format!("µ_eff/µ {}", listing(&rows)),
    })
}

/// Fahraeus–Lindqvist: the relative apparent viscosity rises with the tube diameter (paper
/// Fig. 21). Only D = 20–30 µm: the paper's 11 and 15 µm tubes with 10 µm cells need wall
/// elements of ~0.2 µm under the wall-clearance rule and are not run.
pub fn fahraeus_lindqvist(out: &Path) -> Result<Case> {
    let rows = measure(Kind::Diameter, None, out)?;
    let rising = rows.windows(2).all(|w| w[1].1 > w[0].1);
    let first = rows.first().map_or(f64::NAN, |r| r.1);
    let last = rows.last().map_or(f64::NAN, |r| r.1);
    Ok(Case {
        name: "Fahraeus–Lindqvist trend, 3 cells in tubes of D = 20, 25, 30 µm".into(),
        quantity: "µ_rel(30 µm) / µ_rel(20 µm)".into(),
        reference: "> 1, rising with D (paper Fig. 21, 11–30 µm)".into(),
        measured: last / first,
        tolerance: "µ_rel rising with D".into(),
        pass: rising,
        detail: format!(
            "µ_rel {}; the paper keeps the haematocrit near 20 % (3–24 cells), these keep 3 cells, so the haematocrit falls with D",
            listing(&rows)
        ),
    })
}
