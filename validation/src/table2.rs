//! The paper's Table 2 replica (`validation/table2/`): µ_eff of the 10-cell cluster at 0.5 1/s on
//! the paper's four meshes, read from the committed runs — each `runs/<run>.json` as
//! `shear-app --json` printed it, and `runs/costs.csv` with the wall time and peak memory measured
//! around it — and set beside the paper's values. The runs take 1–25 minutes each on two cores,
//! so the report reads them rather than running them.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};
use serde_json::Value;

use crate::stored::split_csv;

/// The paper's Table 2: fluid nodes and µ_eff (poise) at 0.5 1/s.
pub const PAPER: [(usize, f64); 4] = [(17_220, 0.088), (52_521, 0.117), (88_200, 0.124), (172_081, 0.126)];

/// One committed run.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Its name (`runs/<name>.json`).
    pub name: String,
    /// Fluid mesh nodes.
    pub nodes: usize,
    /// How the cells were held: `rigid-cells` (at markers), `rigid-tie` or `element-viscosity`.
    pub holding: String,
    /// Time step (s).
    pub dt: f64,
    /// µ_eff / µ_plasma averaged over the run.
    pub mu_relative: f64,
    /// Plasma viscosity (Pa·s).
    pub mu_plasma: f64,
    /// Wall time of the whole run (s) and its peak RSS (GiB; NaN: not measured), from `costs.csv`.
    pub wall_s: f64,
    pub peak_rss_gib: f64,
}

/// The holdings in the table's order, with their column titles.
const HOLDINGS: [(&str, &str); 3] = [
    ("rigid-cells", "rigid cells at markers"),
    ("rigid-tie", "rigid tie"),
    ("element-viscosity", "element viscosity"),
];

/// Reads every run listed in `dir/runs/costs.csv` (columns `run,holding,wall_s,peak_rss_gib`),
/// checking the holding against the run's own record (its `holding`, or for runs from before
/// that field, whether the constraint iterated: only rigid cells do).
pub fn load(dir: &Path) -> Result<Vec<Run>> {
    let costs = dir.join("runs/costs.csv");
    let text = std::fs::read_to_string(&costs).with_context(|| format!("reading {}", costs.display()))?;
    let mut runs = Vec::new();
    for line in text.lines().skip(1).filter(|l| !l.trim().is_empty()) {
        let f = split_csv(line);
        anyhow::ensure!(f.len() == 4, "{}: `{line}` has {} fields, expected 4", costs.display(), f.len());
        let path = dir.join(format!("runs/{}.json", f[0]));
        let j: Value = serde_json::from_str(
            &std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?,
        )
        .with_context(|| format!("parsing {}", path.display()))?;
        let num =
            |key: &str| j[key].as_f64().with_context(|| format!("{}: no number `{key}`", path.display()));
        let iterations = j["counters"]["constraint_iterations"].as_u64().unwrap_or(0);
        let holding = f[1].trim().to_string();
        let recorded = j["holding"].as_str().map_or(iterations > 0, |h| h == "rigid-cells");
        anyhow::ensure!(
            HOLDINGS.iter().any(|h| h.0 == holding) && recorded == (holding == "rigid-cells"),
            "{}: {} is listed as held by `{holding}`, which its record does not bear out",
            costs.display(),
            f[0]
        );
        if let Some(h) = j["holding"].as_str() {
            anyhow::ensure!(
                h == holding,
                "{}: {} was held by `{h}`, listed as `{holding}`",
                costs.display(),
                f[0]
            );
        }
        runs.push(Run {
            name: f[0].clone(),
            nodes: num("mesh_nodes")? as usize,
            holding,
            dt: num("dt_s")?,
            mu_relative: num("mu_relative")?,
            mu_plasma: num("mu_plasma_pa_s")?,
            wall_s: f[2]
                .trim()
                .parse()
                .with_context(|| format!("{}: wall_s of {}", costs.display(), f[0]))?,
            peak_rss_gib: f[3]
                .trim()
                .parse()
                .with_context(|| format!("{}: peak_rss_gib of {}", costs.display(), f[0]))?,
        });
    }
    Ok(runs)
}

/// µ_eff in poise (1 poise = 0.1 Pa·s).
fn poise(r: &Run) -> f64 {
    10.0 * r.mu_relative * r.mu_plasma
}

/// The report's table: one row per paper mesh, the runs at the replica's step (the first run of
/// each holding at that mesh).
pub fn markdown(runs: &[Run]) -> Result<String> {
    let mut md = String::new();
    writeln!(md, "\n#### The paper's Table 2: ten cells at 0.5 1/s on its four meshes (committed runs)\n")?;
    writeln!(
        md,
        "Read from `validation/table2/runs/` (see its README for the set-up, the step error and the reading): printed parameters, dt = 0.05 s for 0.2 s, uniform meshes with the paper's node and element counts, direct solves (the element viscosity's and the rigid cells' at 172,081 nodes: iterative); µ_eff in poise (plasma 0.01).\n"
    )?;
    let titles: Vec<&str> = HOLDINGS.iter().map(|h| h.1).collect();
    writeln!(md, "| fluid nodes | paper | {} | run, peak RSS |", titles.join(" | "))?;
    writeln!(md, "|---|---|---|---|---|---|")?;
    let replica = |r: &&Run| (r.dt - 0.05).abs() < 1e-12;
    for (nodes, paper) in PAPER {
        let at =
            |holding: &str| runs.iter().filter(replica).find(|r| r.nodes == nodes && r.holding == holding);
        let mut cells = Vec::new();
        let mut costs = Vec::new();
        for (holding, _) in HOLDINGS {
            match at(holding) {
                Some(r) => {
                    cells.push(format!("{:.4} ({:.3} ×)", poise(r), r.mu_relative));
                    let rss = if r.peak_rss_gib.is_nan() {
                        "peak RSS not measured".to_string()
                    } else {
                        format!("{:.1} GiB", r.peak_rss_gib)
                    };
                    costs.push(format!("{}: {:.0} s, {rss}", holding, r.wall_s));
                }
                None => cells.push("not run".into()),
            }
        }
        let costs = if costs.is_empty() { "–".to_string() } else { costs.join("; ") };
        writeln!(md, "| {nodes} | {paper:.3} | {} | {costs} |", cells.join(" | "))?;
    }
    let mut dt: Vec<&Run> =
        runs.iter().filter(|r| r.nodes == PAPER[0].0 && r.holding == "rigid-cells").collect();
    dt.sort_by(|a, b| b.dt.total_cmp(&a.dt));
    if dt.len() > 1 {
        let list: Vec<String> = dt.iter().map(|r| format!("{} s: {:.5}", r.dt, r.mu_relative)).collect();
        writeln!(md, "\nStep check, rigid cells at {} nodes (µ_eff/µ): {}.", PAPER[0].0, list.join(", "))?;
    }
    Ok(md)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The committed runs load, and the table puts each at its mesh and holding.
    #[test]
    fn the_committed_runs_fill_the_table() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("table2");
        let runs = load(&dir).unwrap();
        assert!(runs.iter().any(|r| r.nodes == 88_200 && r.holding == "rigid-cells"), "{runs:?}");
        let md = markdown(&runs).unwrap();
        let row = md.lines().find(|l| l.starts_with("| 52521 |")).unwrap();
        let cols: Vec<&str> = row.split('|').map(str::trim).collect();
        for (k, (holding, _)) in HOLDINGS.iter().enumerate() {
            let run = runs
                .iter()
                .find(|r| r.nodes == 52_521 && r.holding == *holding && (r.dt - 0.05).abs() < 1e-12);
            // columns: "", nodes, paper, then one per holding
            match run {
                Some(r) => assert!(cols[3 + k].starts_with(&format!("{:.4}", poise(r))), "{row}"),
                None => assert_eq!(cols[3 + k], "not run", "{row}"),
            }
        }
        // the finest mesh: rigid cells only (iterative inner solves, the block from a local problem)
        assert!(
            md.contains(
                "| 172081 | 0.126 | 0.0182 (1.823 ×) | not run | not run | rigid-cells: 2913 s, 3.9 GiB |"
            ),
            "{md}"
        );
    }
}
