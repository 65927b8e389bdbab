//! The paper's three trends as validation cases, measured by the sweeps (`apps/sweep`): shear
//! thinning (Fig. 12), stiffening (Fig. 17), Fahraeus–Lindqvist (Fig. 21). The cases run in
//! `out/sweeps/` like `cargo run -p sweep`, so cases a sweep finished earlier are read back.
//!
//! **A trend passes only when it exceeds its numerical uncertainty** ([`judge`]): a change of a
//! fraction of a per cent between two runs is a result only if the numerics cannot produce it.
//! The uncertainty of a comparison between two cases is measured, not assumed: the time-step
//! table of the accuracy report ([`DtTable`]) gives how much µ moves between the two cases'
//! steps when they differ, and how much it moves when the coarser step is halved (the error at
//! the compared setting, which two cases need not share: the tie damps deformation with
//! α·Δt·G, different for every stiffness and shear rate). The parts are added, not combined in
//! quadrature: they are systematic, not independent noise. Mesh and particle count are the same
//! in both cases of every comparison; their tables give the bias of µ itself, not of a ratio,
//! and are quoted, not added. The fluid solves are direct (LDLᵀ, below 130,000 unknowns), so no
//! solver tolerance enters.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};
use ifem_core::output::plot;
use ifem_core::run::Summary;
use serde::{Deserialize, Serialize};
use sweep::{Cells, Holding, Kind, Options};

use crate::Case;
use crate::accuracy::{self, Knob};

/// One case of a sweep, as judged and plotted.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The sweep's case label.
    pub label: String,
    /// The swept value.
    pub value: f64,
    /// µ_eff/µ (box) or µ_rel (tube).
    pub mu_rel: f64,
    /// Time step (s).
    pub dt_s: f64,
    /// Haematocrit.
    pub haematocrit: f64,
    /// The run's parameter set.
    pub parameter_set: String,
}

impl Row {
    fn from_summary(label: &str, value: f64, s: &Summary) -> Self {
        Self {
            label: label.into(),
            value,
            mu_rel: s.tube.as_ref().map_or(s.mu_relative, |t| t.mu_rel),
            dt_s: s.dt_s,
            haematocrit: s.haematocrit,
            parameter_set: s.parameter_set.clone(),
        }
    }

    fn point(&self) -> sweep::Point {
        sweep::Point {
            value: self.value,
            mu_relative: self.mu_rel,
            dt_s: self.dt_s,
            haematocrit: self.haematocrit,
            parameter_set: self.parameter_set.clone(),
        }
    }
}

/// Everything the three trend cases are judged from (kept in `report.json`, so that a later
/// `--rejudge` needs no run).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Data {
    /// 0.5, 1 and 3 1/s.
    pub shear_rate: Vec<Row>,
    /// Hardened, normal, soft at 2.5 1/s, tie α = 1.
    pub stiffness: Vec<Row>,
    /// Normal cells at α = 5 and soft at α = 25: every cell with the hardened cells' α·G.
    pub equal_damping: Vec<Row>,
    /// Tube diameters 20 and 25 µm.
    pub diameter: Vec<Row>,
}

/// The rows of one sweep, or the first failure.
fn measure_sweep(
    kind: Kind,
    values: Option<Vec<f64>>,
    end_time: Option<f64>,
    out: &Path,
) -> Result<Vec<Row>> {
    // the tie: the committed report's sweeps and the accuracy table that judges them were run
    // with it (rigid cells at markers are the sweep's default since 2026-12-17)
    let opts = Options {
        kind,
        values,
        out: out.to_path_buf(),
        end_time,
        strain: None,
        dt_factor: None,
        jobs: 2,
        holding: Some(Holding::Tie),
        cells: Cells::Printed,
    };
    // the sweep writes its table and plot under `out`
    let mut rows = Vec::new();
    for (case, r) in sweep::sweep(&opts)? {
        let s: Summary = r.map_err(|e| e.context(format!("case {}", case.label)))?;
        rows.push(Row::from_summary(&case.label, case.value, &s));
    }
    Ok(rows)
}

/// Runs (or reads back) the sweeps and the equal-damping controls in `out`.
pub fn measure(out: &Path) -> Result<Data> {
    let shear_rate = measure_sweep(Kind::ShearRate, Some(vec![0.5, 1.0, 3.0]), None, out)?;
    let stiffness = measure_sweep(Kind::Stiffness, None, None, out)?;
    // the semi-implicit tie damps a cell's deformation with `α Δt d_p ∝ α G`, so the raw sweep
    // compares damping as well as stiffness: normal cells at α = 5 and soft at α = 25 have the
    // hardened cells' tie
    let opts = Options {
        kind: Kind::Stiffness,
        values: None,
        out: out.to_path_buf(),
        end_time: None,
        strain: None,
        dt_factor: None,
        jobs: 2,
        holding: Some(Holding::Tie),
        cells: Cells::Printed,
    };
    let mut controls: Vec<sweep::Case> = sweep::cases(&opts)?.into_iter().skip(1).collect();
    for (c, alpha) in controls.iter_mut().zip([5.0, 25.0]) {
        c.scene.time.stiffening = alpha;
        c.label = format!("{}-alpha-{alpha}", c.label);
        c.scene.title = format!("{} (tie α = {alpha})", c.scene.title);
    }
    let root = out.join("stiffness-control");
    ifem_core::output::prepare_dir(&root)?;
    let mut equal_damping = Vec::new();
    for (c, r) in controls.iter().zip(sweep::run_cases(&controls, &root, 2)?) {
        let s = r.map_err(|e| e.context(format!("control case {}", c.label)))?;
        equal_damping.push(Row::from_summary(&c.label, c.value, &s));
    }
    // 0.3 s (15 steps): µ_app settles within a few steps (Stokes flow, rigid cells)
    // D = 20 and 25 µm: the 30 µm tube needs about 15 GB with the direct solver and the tie
    let diameter = measure_sweep(Kind::Diameter, Some(vec![20.0, 25.0]), Some(0.3), out)?;
    Ok(Data { shear_rate, stiffness, equal_damping, diameter })
}

/// One part of the numerical uncertainty of a comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct Uncertainty {
    /// Relative (0.002: 0.2 % of µ).
    pub value: f64,
    /// What it is and where it was measured.
    pub source: String,
}

/// A trend's verdict against its numerical uncertainty.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// The trend exceeds the uncertainty.
    pub pass: bool,
    /// The relative change in the expected direction (negative: the other way).
    pub trend: f64,
    /// The sum of the parts.
    pub uncertainty: f64,
    /// `trend − uncertainty`: how far the trend clears (positive) or misses it.
    pub margin: f64,
    /// The verdict in words, with the numbers and their sources.
    pub reason: String,
}

/// The measured numerical uncertainty of one comparison: its parts and where they were measured.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Budget {
    /// The parts, added.
    pub parts: Vec<Uncertainty>,
    /// Where they were measured.
    pub origin: String,
}

/// Judges a trend: `trend` is the relative change in the direction the reference expects
/// (0.003: 0.3 % that way; negative: the other way), `budget` its measured numerical
/// uncertainty. It passes only when it runs the expected way by more than the sum of the parts;
/// without a measured uncertainty it cannot pass.
pub fn judge(what: &str, trend: f64, budget: &Budget) -> Verdict {
    let parts = &budget.parts;
    let u: f64 = parts.iter().map(|p| p.value).sum();
    let margin = trend - u;
    let sources: Vec<String> =
        parts.iter().map(|p| format!("{:.3} % {}", 100.0 * p.value, p.source)).collect();
    let origin = if budget.origin.is_empty() { String::new() } else { format!("; {}", budget.origin) };
    let of = format!("{:.3} % = {}{origin}", 100.0 * u, sources.join(" + "));
    let (pass, reason) = if !trend.is_finite() {
        (false, format!("FAIL: the {what} was not measured"))
    } else if parts.is_empty() || !u.is_finite() {
        (false, format!("FAIL: no measured numerical uncertainty for the {what} ({:+.3} %)", 100.0 * trend))
    } else if trend <= 0.0 {
        (
            false,
            format!(
                "FAIL: the {what} runs the other way ({:+.3} %; numerical uncertainty {of})",
                100.0 * trend
            ),
        )
    } else if margin <= 0.0 {
        (
            false,
            format!(
                "FAIL: the {what} ({:.3} %) is within its numerical uncertainty ({of}); margin {:+.3} %",
                100.0 * trend,
                100.0 * margin
            ),
        )
    } else {
        (
            true,
            format!(
                "PASS: the {what} ({:.3} %) exceeds its numerical uncertainty ({of}) by {:.3} % ({:.1}×)",
                100.0 * trend,
                100.0 * margin,
                trend / u
            ),
        )
    };
    Verdict { pass, trend, uncertainty: u, margin, reason }
}

/// µ_eff/µ against dt from the accuracy report's time-step table (0.2 s of shear-app's default
/// scene at 3 1/s): piecewise linear between its steps, extrapolated linearly beyond them.
#[derive(Debug, Clone, PartialEq)]
pub struct DtTable {
    /// (dt, µ_eff/µ), dt ascending.
    points: Vec<(f64, f64)>,
}

/// Where the time-step table was measured.
const DT_TABLE: &str = "time-step table: 0.2 s of shear-app's default scene at 3 1/s";

impl DtTable {
    /// The table from the accuracy rows (`None` with fewer than two time steps measured).
    pub fn from_rows(rows: &[accuracy::Row]) -> Option<Self> {
        let mut points: Vec<(f64, f64)> = rows
            .iter()
            .filter_map(|r| match r.knob {
                Knob::Dt(dt) if r.mu_relative.is_finite() => Some((dt, r.mu_relative)),
                _ => None,
            })
            .collect();
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        points.dedup_by(|a, b| a.0 == b.0);
        (points.len() >= 2).then_some(Self { points })
    }

    /// µ_eff/µ at step `dt`.
    pub fn mu(&self, dt: f64) -> f64 {
        let p = &self.points;
        let k = p.partition_point(|q| q.0 < dt).clamp(1, p.len() - 1);
        let ((x0, y0), (x1, y1)) = (p[k - 1], p[k]);
        y0 + (y1 - y0) * (dt - x0) / (x1 - x0)
    }

    fn covers(&self, dt: f64) -> bool {
        let (lo, hi) = (self.points[0].0, self.points[self.points.len() - 1].0);
        dt >= lo * (1.0 - 1e-9) && dt <= hi * (1.0 + 1e-9)
    }

    /// |µ(a) − µ(b)| / µ(min(a, b)).
    pub fn change(&self, a: f64, b: f64) -> f64 {
        (self.mu(a) - self.mu(b)).abs() / self.mu(a.min(b))
    }

    /// The change of µ when step `dt` is halved: the step's error at that setting.
    pub fn halving(&self, dt: f64) -> f64 {
        self.change(dt, 0.5 * dt)
    }

    /// The numerical uncertainty of comparing a case at step `a` with one at step `b`: µ's
    /// change between the two steps when they differ, and µ's change when the coarser step is
    /// halved (the step's error at the compared setting, which the two cases need not share).
    pub fn uncertainty(&self, a: f64, b: f64) -> Budget {
        let (coarse, fine) = (a.max(b), a.min(b));
        let mut parts = Vec::new();
        if coarse - fine > 1e-9 * coarse {
            parts.push(Uncertainty {
                value: self.change(coarse, fine),
                source: format!("between the cases' steps {coarse} and {fine} s"),
            });
        }
        parts.push(Uncertainty {
            value: self.halving(coarse),
            source: format!("halving the step {coarse} s"),
        });
        let (lo, hi) = (self.points[0].0, self.points[self.points.len() - 1].0);
        let origin = if [coarse, fine, 0.5 * coarse].iter().all(|&s| self.covers(s)) {
            DT_TABLE.to_string()
        } else {
            format!("{DT_TABLE}, extrapolated beyond its {lo}–{hi} s")
        };
        Budget { parts, origin }
    }
}

/// The uncertainty of comparing steps `a` and `b`, empty without a time-step table.
fn dt_uncertainty(table: Option<&DtTable>, a: f64, b: f64) -> Budget {
    table.map_or_else(Budget::default, |t| t.uncertainty(a, b))
}

/// What the mesh and particle tables say, quoted beside every verdict (not added: both cases of
/// a comparison share mesh and particles).
fn shared_note(acc: &[accuracy::Row]) -> String {
    let spread = |pick: fn(&Knob) -> bool| {
        let rows: Vec<&accuracy::Row> = acc.iter().filter(|r| pick(&r.knob)).collect();
        let finest = rows.last().map(|r| r.mu_relative)?;
        let d: Vec<f64> = rows.iter().map(|r| 100.0 * (r.mu_relative / finest - 1.0)).collect();
        let (lo, hi) = d.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
        Some(format!("{lo:+.2} … {hi:+.2} %"))
    };
    let mesh = spread(|k| matches!(k, Knob::Mesh(_))).unwrap_or_else(|| "not measured".into());
    let particles = spread(|k| matches!(k, Knob::Particles(_))).unwrap_or_else(|| "not measured".into());
    format!(
        "not added: mesh and particles are the same in both cases, and their tables give the bias of µ itself, not of the ratio (mesh {mesh}, particles {particles} against the finest); the fluid solves are direct, so no solver tolerance enters"
    )
}

fn find<'a>(rows: &'a [Row], label: &str) -> Result<&'a Row> {
    rows.iter().find(|r| r.label == label).with_context(|| format!("no case `{label}` among the trend rows"))
}

fn listing(rows: &[Row]) -> String {
    let items: Vec<String> =
        rows.iter().map(|r| format!("{}: {:.4} (dt {} s)", r.label, r.mu_rel, r.dt_s)).collect();
    items.join("; ")
}

/// The three trend cases from their data and the accuracy rows, each with its verdict's reason.
fn judged(d: &Data, acc: &[accuracy::Row]) -> Result<Vec<(Case, String)>> {
    let table = DtTable::from_rows(acc);
    Ok(vec![
        shear_thinning(d, table.as_ref(), acc)?,
        stiffness(d, table.as_ref(), acc)?,
        fahraeus_lindqvist(d, table.as_ref(), acc)?,
    ])
}

/// The three trend cases from their data and the accuracy rows; each case's detail opens with
/// its verdict and the reason.
pub fn cases(d: &Data, acc: &[accuracy::Row]) -> Result<Vec<Case>> {
    Ok(judged(d, acc)?.into_iter().map(|(c, _)| c).collect())
}

/// Whether a stored case is one of [`cases`] (re-judged, not copied).
pub fn is_trend_case(name: &str) -> bool {
    ["shear thinning", "stiffness trend", "Fahraeus–Lindqvist trend"].iter().any(|p| name.starts_with(p))
}

/// Shear thinning: µ_eff at 3 1/s below µ_eff at 0.5 1/s (paper Fig. 12, "a large drop between
/// 0.5 and 3.0 1/s"), by more than the numerical uncertainty of the two cases' different steps.
fn shear_thinning(d: &Data, table: Option<&DtTable>, acc: &[accuracy::Row]) -> Result<(Case, String)> {
    let (low, mid, high) =
        (find(&d.shear_rate, "0.5")?, find(&d.shear_rate, "1")?, find(&d.shear_rate, "3")?);
    let ratio = high.mu_rel / low.mu_rel;
    let v =
        judge("fall of µ_eff from 0.5 to 3 1/s", 1.0 - ratio, &dt_uncertainty(table, low.dt_s, high.dt_s));
    // 0.5 and 1 1/s run at the same (capped) step: the one pair without a step difference
    let equal = mid.mu_rel / low.mu_rel;
    let ve = judge(
        &format!("fall of µ_eff from 0.5 to 1 1/s at equal dt ({} s)", low.dt_s),
        1.0 - equal,
        &dt_uncertainty(table, low.dt_s, mid.dt_s),
    );
    let case = Case {
        name: "shear thinning, 2-cell rouleau in the sheared box".into(),
        quantity: "µ_eff(3 1/s) / µ_eff(0.5 1/s)".into(),
        reference: "< 1 (paper Fig. 12; Chien et al. 1966)".into(),
        measured: ratio,
        tolerance: "< 1 by more than the measured numerical uncertainty (time-step table)".into(),
        pass: v.pass,
        detail: format!(
            "{}. At equal dt: µ_eff(1 1/s)/µ_eff(0.5 1/s) = {equal:.5}, {}. µ_eff/µ {}; equal total strain 4.8, the steps scaled with 1/γ̇ and capped at 0.05 s; {}; parameter set: {}",
            v.reason,
            ve.reason.replacen("FAIL: ", "", 1).replacen("PASS: ", "", 1),
            listing(&d.shear_rate),
            shared_note(acc),
            low.parameter_set
        ),
    };
    Ok((case, v.reason))
}

/// Stiffness: µ_eff rises from soft to normal to hardened cells at 2.5 1/s (paper Fig. 17), at
/// equal tie damping (normal cells at α = 5 and soft at α = 25 have the hardened cells' α·G),
/// by more than the numerical uncertainty at their step.
fn stiffness(d: &Data, table: Option<&DtTable>, acc: &[accuracy::Row]) -> Result<(Case, String)> {
    let (hard, normal, soft) =
        (find(&d.stiffness, "hardened")?, find(&d.stiffness, "normal")?, find(&d.stiffness, "soft")?);
    let (normal5, soft25) =
        (find(&d.equal_damping, "normal-alpha-5")?, find(&d.equal_damping, "soft-alpha-25")?);
    let monotone = hard.mu_rel > normal5.mu_rel && normal5.mu_rel > soft25.mu_rel;
    let ratio = hard.mu_rel / soft25.mu_rel;
    let v = judge(
        "rise of µ_eff from soft to hardened cells at equal tie damping",
        ratio - 1.0,
        &dt_uncertainty(table, hard.dt_s, soft25.dt_s),
    );
    let mut reason = v.reason.clone();
    if !monotone {
        reason = format!("FAIL: not monotone at equal damping (hardened > normal > soft fails); {reason}");
    }
    let raw_monotone = hard.mu_rel > normal.mu_rel && normal.mu_rel > soft.mu_rel;
    let case = Case {
        name: "stiffness trend at 2.5 1/s, hardened / normal / soft, at equal tie damping".into(),
        quantity: "µ_eff(hardened) / µ_eff(soft, α = 25)".into(),
        reference: "> 1, rising monotonically (paper Fig. 17)".into(),
        measured: ratio,
        tolerance: "hardened > normal > soft at equal α·G, by more than the measured numerical uncertainty (time-step table)".into(),
        pass: v.pass && monotone,
        detail: format!(
            "{reason}. At equal damping: hardened {:.4}, normal (α = 5) {:.4}, soft (α = 25) {:.4}; at α = 1 (raw sweep, monotone: {raw_monotone}) {}: raw spread hardened − soft {:+.4}, of which at equal damping {:+.4} (the rest is the tie's damping, α·Δt·G); {}; parameter set (normal): {}",
            hard.mu_rel,
            normal5.mu_rel,
            soft25.mu_rel,
            listing(&d.stiffness),
            hard.mu_rel - soft.mu_rel,
            hard.mu_rel - soft25.mu_rel,
            shared_note(acc),
            normal.parameter_set
        ),
    };
    Ok((case, reason))
}

/// Fahraeus–Lindqvist: the relative apparent viscosity rises with the tube diameter (paper
/// Fig. 21), by more than the numerical uncertainty. Only D = 20–30 µm: the paper's 11 and
/// 15 µm tubes with 10 µm cells need wall elements of ~0.2 µm under the wall-clearance rule and
/// are not run.
fn fahraeus_lindqvist(d: &Data, table: Option<&DtTable>, acc: &[accuracy::Row]) -> Result<(Case, String)> {
    let rows = &d.diameter;
    let (first, last) = (rows.first().context("no tube cases")?, rows.last().context("no tube cases")?);
    let rising = rows.windows(2).all(|w| w[1].mu_rel > w[0].mu_rel);
    let ratio = last.mu_rel / first.mu_rel;
    let mut budget = dt_uncertainty(table, first.dt_s, last.dt_s);
    budget.origin.push_str("; the tube has no table of its own");
    let v =
        judge(&format!("rise of µ_rel from D = {} to {} µm", first.label, last.label), ratio - 1.0, &budget);
    let mut reason = v.reason.clone();
    if !rising && v.pass {
        reason = format!("FAIL: not rising at every step; {reason}");
    }
    let phis: Vec<String> = rows.iter().map(|r| format!("{:.1} %", 100.0 * r.haematocrit)).collect();
    let case = Case {
        name: "Fahraeus–Lindqvist trend, 3 cells in tubes of D = 20 and 25 µm".into(),
        quantity: "µ_rel(25 µm) / µ_rel(20 µm)".into(),
        reference: "> 1, rising with D (paper Fig. 21, 11–30 µm)".into(),
        measured: ratio,
        tolerance: "µ_rel rising with D, by more than the measured numerical uncertainty".into(),
        pass: v.pass && rising,
        detail: format!(
            "{reason}. µ_rel {}; 0.3 s each; the paper keeps the haematocrit near 20 % (3–24 cells), these keep 3 cells, so the haematocrit falls with D ({}); {}; parameter set (D = {} µm): {}",
            listing(rows),
            phis.join(" → "),
            shared_note(acc).replace("the bias of µ itself", "the bias of the shear scene's µ"),
            first.label,
            first.parameter_set
        ),
    };
    Ok((case, reason))
}

fn sorted(rows: &[Row]) -> Vec<Row> {
    let mut r = rows.to_vec();
    r.sort_by(|a, b| a.value.total_cmp(&b.value));
    r
}

/// ± the change of µ when each case's step is halved (absolute, in µ's units).
fn bars(rows: &[Row], table: Option<&DtTable>) -> Vec<f64> {
    rows.iter().map(|r| table.map_or(0.0, |t| r.mu_rel * t.halving(r.dt_s))).collect()
}

/// The report's plots of the three trends (`sweep-shear-rate.png`, `sweep-stiffness.png`,
/// `sweep-diameter.png` in `out`): the sweep's figure (our points, the parameter set, the
/// paper's trend or reference) with each point's time-step uncertainty as a bar, the
/// equal-damping controls beside the raw stiffness sweep, and the verdict.
pub fn plots(d: &Data, acc: &[accuracy::Row], out: &Path) -> Result<()> {
    let table = DtTable::from_rows(acc);
    let cases = judged(d, acc)?;
    let bar_note = match &table {
        Some(_) => format!(
            "bars: ± µ's change when the case's step is halved ({DT_TABLE}; linear between its steps, extrapolated beyond them)"
        ),
        None => "no bars: the time-step table was not measured".into(),
    };
    for (kind, name, rows, reason) in [
        (Kind::ShearRate, "shear-rate", &d.shear_rate, &cases[0].1),
        (Kind::Stiffness, "stiffness", &d.stiffness, &cases[1].1),
        (Kind::Diameter, "diameter", &d.diameter, &cases[2].1),
    ] {
        let rows = sorted(rows);
        if rows.is_empty() {
            continue;
        }
        let points: Vec<sweep::Point> = rows.iter().map(Row::point).collect();
        let mut fig = sweep::figure(kind, sweep::base_description(Cells::Printed, Holding::Tie), &points);
        fig.series[0].y_err = bars(&rows, table.as_ref());
        if kind == Kind::Stiffness {
            // the hardened cells' point is shared: their tie is the one the controls copy
            let mut equal: Vec<Row> = d.equal_damping.clone();
            equal.extend(rows.iter().filter(|r| r.label == "hardened").cloned());
            let equal = sorted(&equal);
            let xy: Vec<(f64, f64)> = equal.iter().map(|r| (r.value, r.mu_rel)).collect();
            fig.series.insert(
                1,
                plot::Series::new(
                    "ours at equal tie damping: normal at α = 5, soft at α = 25 (the hardened cells' α·G)",
                    &xy,
                    plot::Style::Line,
                )
                .with_errors(bars(&equal, table.as_ref())),
            );
            fig.series[0].label.push_str(", tie α = 1");
        }
        fig.notes.push(bar_note.clone());
        fig.notes.push(format!("judged: {reason}"));
        plot::figure(&out.join(format!("sweep-{name}.png")), &fig)?;
    }
    Ok(())
}

/// The trend verdicts as a markdown list, one line each with its reason.
pub fn summary_md(d: &Data, acc: &[accuracy::Row]) -> Result<String> {
    let mut md = String::new();
    for (c, reason) in judged(d, acc)? {
        writeln!(md, "* **{}**: {reason}.", c.name)?;
    }
    Ok(md)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn budget(v: &[f64]) -> Budget {
        Budget {
            parts: v.iter().map(|&v| Uncertainty { value: v, source: "test".into() }).collect(),
            origin: "a table".into(),
        }
    }

    #[test]
    fn a_trend_inside_its_uncertainty_fails() {
        let v = judge("fall", 0.003, &budget(&[0.0025, 0.0021]));
        assert!(!v.pass, "{v:?}");
        assert!((v.uncertainty - 0.0046).abs() < 1e-12);
        assert!(v.margin < 0.0);
        assert!(
            v.reason.starts_with("FAIL") && v.reason.contains("within its numerical uncertainty"),
            "{}",
            v.reason
        );
        assert!(v.reason.contains("0.300 %") && v.reason.contains("0.460 %"), "{}", v.reason);
    }

    #[test]
    fn a_trend_well_outside_its_uncertainty_passes() {
        let v = judge("rise", 0.05, &budget(&[0.002]));
        assert!(v.pass, "{v:?}");
        assert!((v.margin - 0.048).abs() < 1e-12);
        assert!(v.reason.starts_with("PASS"), "{}", v.reason);
    }

    #[test]
    fn a_trend_the_wrong_way_or_without_an_uncertainty_fails() {
        let v = judge("rise", -0.075, &budget(&[0.002]));
        assert!(!v.pass && v.reason.contains("runs the other way"), "{}", v.reason);
        // even a large trend cannot pass when its uncertainty was not measured
        let v = judge("rise", 0.5, &budget(&[]));
        assert!(!v.pass && v.reason.contains("no measured numerical uncertainty"), "{}", v.reason);
        let v = judge("rise", f64::NAN, &budget(&[0.002]));
        assert!(!v.pass);
        let v = judge("rise", 0.5, &budget(&[f64::NAN]));
        assert!(!v.pass);
    }

    fn dt_rows(points: &[(f64, f64)]) -> Vec<accuracy::Row> {
        points
            .iter()
            .map(|&(dt, mu)| accuracy::Row {
                knob: Knob::Dt(dt),
                mu_relative: mu,
                mesh_nodes: 5625,
                seconds_per_step: 1.0,
                peak_rss_mb: 1.0,
            })
            .collect()
    }

    #[test]
    fn the_time_step_table_interpolates_and_extrapolates() {
        let t = DtTable::from_rows(&dt_rows(&[(0.04, 1.04), (0.01, 1.01), (0.02, 1.02)])).unwrap();
        assert!((t.mu(0.03) - 1.03).abs() < 1e-12);
        assert!((t.mu(0.05) - 1.05).abs() < 1e-12, "linear beyond the coarsest step");
        assert!((t.mu(0.005) - 1.005).abs() < 1e-12, "linear below the finest");
        // equal steps: only the halving part; different steps: both
        let same = t.uncertainty(0.02, 0.02);
        assert_eq!(same.parts.len(), 1);
        assert!(!same.origin.contains("extrapolated"), "{}", same.origin);
        let b = t.uncertainty(0.05, 0.02);
        assert_eq!(b.parts.len(), 2);
        assert!((b.parts[0].value - 0.03 / 1.02).abs() < 1e-12);
        assert!((b.parts[1].value - 0.025 / 1.025).abs() < 1e-12);
        assert!(b.origin.contains("extrapolated"), "{}", b.origin);
        assert!(DtTable::from_rows(&dt_rows(&[(0.02, 1.0)])).is_none());
    }

    fn row(label: &str, value: f64, mu: f64, dt: f64) -> Row {
        Row { label: label.into(), value, mu_rel: mu, dt_s: dt, haematocrit: 0.06, parameter_set: "p".into() }
    }

    /// The committed report's numbers (validation/sweeps, the accuracy report of 2026-12-16).
    fn committed() -> (Data, Vec<accuracy::Row>) {
        let d = Data {
            shear_rate: vec![
                row("0.5", 0.5, 1.613218, 0.05),
                row("1", 1.0, 1.614108, 0.05),
                row("3", 3.0, 1.608386, 0.02),
            ],
            stiffness: vec![
                row("hardened", 5.0, 1.620327, 0.024),
                row("normal", 1.0, 1.609695, 0.024),
                row("soft", 0.2, 1.594707, 0.024),
            ],
            equal_damping: vec![
                row("normal-alpha-5", 1.0, 1.6195, 0.024),
                row("soft-alpha-25", 0.2, 1.619275, 0.024),
            ],
            diameter: vec![row("20", 20.0, 1.160058, 0.02), row("25", 25.0, 1.072651, 0.02)],
        };
        let acc = dt_rows(&[
            (0.04, 1.4719451765723046),
            (0.02, 1.4694804404909778),
            (0.01, 1.4670956319652275),
            (0.005, 1.464665079179747),
        ]);
        (d, acc)
    }

    #[test]
    fn the_committed_trends_rejudge_as_fail_with_their_reason() {
        let (d, acc) = committed();
        let c = cases(&d, &acc).unwrap();
        assert!(!c[0].pass && c[0].detail.contains("within its numerical uncertainty"), "{}", c[0].detail);
        assert!(c[0].detail.contains("0.05 and 0.02 s"), "{}", c[0].detail);
        assert!(!c[1].pass && c[1].detail.contains("within its numerical uncertainty"), "{}", c[1].detail);
        assert!(!c[2].pass && c[2].detail.contains("runs the other way"), "{}", c[2].detail);
        // a clear trend on the same numbers passes: hardened 5 % above soft at equal damping
        let mut strong = d.clone();
        strong.equal_damping[0].mu_rel = 1.59;
        strong.equal_damping[1].mu_rel = 1.54;
        let c = cases(&strong, &acc).unwrap();
        assert!(c[1].pass, "{}", c[1].detail);
    }
}
