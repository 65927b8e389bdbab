//! Re-judging a stored full report (`--rejudge`): the verdicts recomputed by the current code
//! from the numbers a full run measured, and the plots redrawn; no simulation runs.
//!
//! A report written by this version keeps what its trend cases, Einstein's plot and the accuracy
//! tables need in `report.json` (`trends`, `einstein`, `accuracy`, `accuracy_not_measured`). One
//! written before kept only its cases and accuracy rows there: its sweep numbers are read from
//! the sweep tables it read (`validation/sweeps/*.csv`, six decimals, each case's step from its
//! parameter set), checked against the ratios it stored, and the rest from its text (the α = 5
//! control at four decimals, Einstein's rows at three, the settings not measured from
//! `report.md`). Every source is named in the re-judged report.

use std::path::Path;

use anyhow::{Context, Result};
use serde_json::Value;

use crate::Case;
use crate::accuracy::{self, Accuracy, Knob, NotMeasured};
use crate::cells::EinsteinRow;
use crate::trends::{self, Row};

/// A stored full report.
pub struct Stored {
    /// Its cases, as measured.
    pub cases: Vec<Case>,
    /// The same as stored, as text: copied cases are written back as they are (serde_json reads
    /// a float to within an ulp, so a number read and written again may move).
    pub raw_cases: Vec<String>,
    /// The accuracy rows as stored, as text.
    pub raw_accuracy: String,
    /// Its accuracy tables.
    pub accuracy: Accuracy,
    /// Einstein's rows.
    pub einstein: Vec<EinsteinRow>,
    /// The trend cases' numbers.
    pub trends: trends::Data,
    /// When, where and how long the measuring run took.
    pub date: String,
    /// Its machine.
    pub machine: String,
    /// Its run time (s).
    pub seconds: f64,
    /// Where each part was read from.
    pub sources: Vec<String>,
}

/// The number that follows `key` in `text`.
pub fn number_after(text: &str, key: &str) -> Option<f64> {
    let rest = &text[text.find(key)? + key.len()..];
    let end = rest
        .char_indices()
        .find(|&(i, c)| !(c.is_ascii_digit() || c == '.' || ((c == '-' || c == '+') && i == 0) || c == 'e'))
        .map_or(rest.len(), |(i, _)| i);
    rest[..end].trim_end_matches(['.', 'e']).parse().ok()
}

/// The fields of one CSV line (double quotes around fields holding commas).
pub fn split_csv(line: &str) -> Vec<String> {
    let (mut fields, mut cur, mut quoted) = (Vec::new(), String::new(), false);
    for c in line.chars() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => fields.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    fields.push(cur);
    fields
}

/// A knob from its debug form (`Mesh([16, 16, 6])`, `Dt(0.04)`, `Particles(600)`).
pub fn knob_from_debug(s: &str) -> Option<Knob> {
    let (name, rest) = s.trim().split_once('(')?;
    let inner = rest.strip_suffix(')')?;
    match name {
        "Mesh" => {
            let v: Vec<usize> = inner
                .trim_matches(['[', ']'])
                .split(',')
                .map(|x| x.trim().parse().ok())
                .collect::<Option<_>>()?;
            Some(Knob::Mesh(v.try_into().ok()?))
        }
        "Dt" => Some(Knob::Dt(inner.parse().ok()?)),
        "Particles" => Some(Knob::Particles(inner.parse().ok()?)),
        _ => None,
    }
}

/// Scans JSON text: calls `f(byte offset, byte, depth before it)` for every byte outside strings
/// (and for each string's opening quote), until `f` returns false.
fn scan(text: &str, mut f: impl FnMut(usize, u8, usize) -> bool) {
    let (mut depth, mut in_string, mut escaped) = (0usize, false, false);
    for (i, b) in text.bytes().enumerate() {
        if in_string {
            match b {
                _ if escaped => escaped = false,
                b'\\' => escaped = true,
                b'"' => in_string = false,
                _ => {}
            }
            continue;
        }
        if !f(i, b, depth) {
            return;
        }
        match b {
            b'"' => in_string = true,
            b'{' | b'[' => depth += 1,
            b'}' | b']' => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
}

/// The text of the value of the top-level key `key` of a JSON object, as written.
pub fn raw_value(text: &str, key: &str) -> Option<String> {
    let quoted = format!("\"{key}\"");
    let mut at = None;
    scan(text, |i, b, depth| {
        if b == b'"' && depth == 1 && text[i..].starts_with(&quoted) {
            let rest = text[i + quoted.len()..].trim_start();
            if rest.starts_with(':') {
                at = Some(text.len() - rest.len() + 1);
                return false;
            }
        }
        true
    });
    let start = at?;
    let start = start + (text[start..].len() - text[start..].trim_start().len());
    let mut end = None;
    let sub = &text[start..];
    scan(sub, |i, b, depth| {
        if depth == 0 && i > 0 && matches!(b, b',' | b'}') {
            end = Some(i);
            return false;
        }
        true
    });
    Some(sub[..end.unwrap_or(sub.len())].trim_end().to_string())
}

/// The elements of a JSON array, each as written.
pub fn split_array(raw: &str) -> Option<Vec<String>> {
    let inner = raw.trim().strip_prefix('[')?.strip_suffix(']')?;
    let mut items = Vec::new();
    let mut last = 0;
    scan(inner, |i, b, depth| {
        if depth == 0 && b == b',' {
            items.push(inner[last..i].trim().to_string());
            last = i + 1;
        }
        true
    });
    let tail = inner[last..].trim();
    if !tail.is_empty() {
        items.push(tail.to_string());
    }
    Some(items)
}

/// The rows `labels` of a sweep table (`sweep`'s CSV).
pub fn read_sweep(path: &Path, labels: &[&str]) -> Result<Vec<Row>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header = split_csv(lines.next().context("an empty sweep table")?);
    let col =
        |name: &str| header.iter().position(|h| h == name).with_context(|| format!("no column `{name}`"));
    let (c_case, c_value, c_mu, c_phi, c_status, c_set) = (
        col("case")?,
        col("value")?,
        col("mu_relative")?,
        col("haematocrit")?,
        col("status")?,
        col("parameter_set")?,
    );
    let all: Vec<Vec<String>> = lines.map(split_csv).collect();
    let mut rows = Vec::new();
    for label in labels {
        let f = all
            .iter()
            .find(|f| f.get(c_case).is_some_and(|c| c == label))
            .with_context(|| format!("{}: no case `{label}`", path.display()))?;
        anyhow::ensure!(f[c_status] == "ok", "{}: case `{label}` {}", path.display(), f[c_status]);
        let num = |c: usize| f[c].parse::<f64>().with_context(|| format!("{}: `{}`", path.display(), f[c]));
        let set = f[c_set].clone();
        let dt =
            number_after(&set, "dt = ").with_context(|| format!("{}: no step in `{set}`", path.display()))?;
        rows.push(Row {
            label: label.to_string(),
            value: num(c_value)?,
            mu_rel: num(c_mu)?,
            dt_s: dt,
            haematocrit: num(c_phi)?,
            parameter_set: set,
        });
    }
    Ok(rows)
}

fn case<'a>(cases: &'a [Case], prefix: &str) -> Result<&'a Case> {
    cases.iter().find(|c| c.name.starts_with(prefix)).with_context(|| format!("no stored case `{prefix}…`"))
}

/// `a` and `b` agree to `rel`.
fn agrees(a: f64, b: f64, rel: f64) -> bool {
    (a / b - 1.0).abs() <= rel
}

/// Einstein's rows from the stored case's text.
fn einstein_from_text(c: &Case) -> Result<Vec<EinsteinRow>> {
    let phi = number_after(&c.name, "φ = ").context("Einstein's φ")? / 100.0;
    let rows: Vec<EinsteinRow> = c
        .detail
        .split("; ")
        .filter(|item| item.starts_with("h "))
        .map(|item| {
            Some(EinsteinRow {
                h_um: number_after(item, "h ")?,
                intrinsic: number_after(item, "[µ] ")?,
                haematocrit: phi,
                seconds_per_step: number_after(item, "(")?,
            })
        })
        .collect::<Option<_>>()
        .context("Einstein's rows")?;
    anyhow::ensure!(rows.len() >= 2, "fewer than two Einstein rows in the stored detail");
    Ok(rows)
}

/// The settings not measured, from the stored markdown.
fn not_measured_from_md(md: &str) -> Vec<NotMeasured> {
    md.lines()
        .filter_map(|l| l.strip_prefix("Not measured: "))
        .filter_map(|rest| {
            let (knob, reason) = rest.split_once("): ")?;
            Some(NotMeasured { knob: knob_from_debug(&format!("{knob})"))?, reason: reason.to_string() })
        })
        .collect()
}

/// The trend numbers of a report written before `trends` was kept in its JSON.
fn trends_from_tables(cases: &[Case], sweeps: &Path, sources: &mut Vec<String>) -> Result<trends::Data> {
    let shear_rate = read_sweep(&sweeps.join("shear-rate.csv"), &["0.5", "1", "3"])?;
    let stiffness = read_sweep(&sweeps.join("stiffness.csv"), &["hardened", "normal", "soft"])?;
    let diameter = read_sweep(&sweeps.join("diameter.csv"), &["20", "25"])?;
    // the tables must be the ones the stored report read: its ratios, recomputed
    let st = case(cases, "shear thinning")?;
    anyhow::ensure!(
        agrees(shear_rate[2].mu_rel / shear_rate[0].mu_rel, st.measured, 1e-5),
        "the shear-rate table is not the one the stored report read (ratio {} against {})",
        shear_rate[2].mu_rel / shear_rate[0].mu_rel,
        st.measured
    );
    let fl = case(cases, "Fahraeus–Lindqvist trend")?;
    anyhow::ensure!(
        agrees(diameter[1].mu_rel / diameter[0].mu_rel, fl.measured, 1e-5),
        "the diameter table is not the one the stored report read"
    );
    let sc = case(cases, "stiffness trend")?;
    for (r, key) in stiffness.iter().zip(["hardened: ", "normal: ", "soft: "]) {
        let stored = number_after(&sc.detail, key).context("the stored stiffness rows")?;
        anyhow::ensure!(
            (r.mu_rel - stored).abs() <= 5e-5,
            "the stiffness table is not the one the stored report read"
        );
    }
    let normal5 = number_after(&sc.detail, "normal (α = 5) ").context("the stored α = 5 control")?;
    // hardened / soft(α = 25) is stored at full precision
    let soft25 = stiffness[0].mu_rel / sc.measured;
    let control = |r: &Row, label: &str, mu: f64| Row { label: label.into(), mu_rel: mu, ..r.clone() };
    let equal_damping = vec![
        control(&stiffness[1], "normal-alpha-5", normal5),
        control(&stiffness[2], "soft-alpha-25", soft25),
    ];
    sources.push(format!(
        "sweep numbers from {} (shear-rate.csv, stiffness.csv, diameter.csv: six decimals, each case's step from its parameter set; checked against the stored ratios)",
        sweeps.strip_prefix(env!("CARGO_MANIFEST_DIR")).map_or(sweeps.display().to_string(), |p| format!("validation/{}", p.display()))
    ));
    sources.push(format!(
        "the equal-damping controls from the stored stiffness case: normal (α = 5) {normal5} from its text (four decimals), soft (α = 25) {soft25:.6} = hardened / the stored ratio"
    ));
    Ok(trends::Data { shear_rate, stiffness, equal_damping, diameter })
}

/// Loads the full report stored in `dir` (`report.json`, `report.md`); `sweeps` holds the sweep
/// tables a report from before the `trends` field read.
pub fn load(dir: &Path, sweeps: &Path) -> Result<Stored> {
    let path = dir.join("report.json");
    let text = std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let json: Value = serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
    anyhow::ensure!(
        json["mode"] == "full",
        "{} is a {} report: only a full one has trends to re-judge",
        path.display(),
        json["mode"]
    );
    let field = |k: &str| json.get(k).filter(|v| !v.is_null()).cloned();
    let raw_cases = split_array(&raw_value(&text, "cases").context("no cases")?).context("the cases")?;
    let cases: Vec<Case> = raw_cases.iter().map(|c| serde_json::from_str(c)).collect::<Result<_, _>>()?;
    let raw_accuracy = raw_value(&text, "accuracy").context("no accuracy rows")?;
    let rows: Vec<accuracy::Row> = serde_json::from_str(&raw_accuracy)?;
    let mut sources = vec![format!(
        "analytic, RK, Morse and Einstein cases and the accuracy rows from {}",
        path.strip_prefix(env!("CARGO_MANIFEST_DIR"))
            .map_or(path.display().to_string(), |p| format!("validation/{}", p.display()))
    )];
    let not_measured = match field("accuracy_not_measured") {
        Some(v) => serde_json::from_value(v)?,
        None => {
            let md = std::fs::read_to_string(dir.join("report.md")).unwrap_or_default();
            sources.push("the settings not measured from the stored report.md".into());
            not_measured_from_md(&md)
        }
    };
    let einstein = match field("einstein") {
        Some(v) => serde_json::from_value(v)?,
        None => {
            sources.push("Einstein's rows from the stored case's text (three decimals)".into());
            einstein_from_text(case(&cases, "Einstein")?)?
        }
    };
    let trends = match field("trends") {
        Some(v) => serde_json::from_value(v)?,
        None => trends_from_tables(&cases, sweeps, &mut sources)?,
    };
    // re-judged before: the numbers are where that re-judging found them
    if let Some(prev) = json["rejudged"]["sources"].as_array() {
        sources = prev.iter().filter_map(|v| v.as_str().map(String::from)).collect();
    }
    Ok(Stored {
        cases,
        raw_cases,
        raw_accuracy,
        accuracy: Accuracy { rows, not_measured },
        einstein,
        trends,
        date: json["date"].as_str().unwrap_or("unknown date").to_string(),
        machine: json["machine"].as_str().unwrap_or("unknown machine").to_string(),
        seconds: json["seconds"].as_f64().unwrap_or(f64::NAN),
        sources,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_csv_fields_and_knobs_are_read_back() {
        assert_eq!(number_after("normal (α = 5) 1.6195, soft", "normal (α = 5) "), Some(1.6195));
        assert_eq!(number_after("dt = 0.05 s (paper 1e-3)", "dt = "), Some(0.05));
        assert_eq!(number_after("h 1.500 µm: [µ] 9.321 (0.9 s/step)", "[µ] "), Some(9.321));
        assert_eq!(number_after("difference -0.144 nm", "difference "), Some(-0.144));
        assert_eq!(number_after("x", "y"), None);
        assert_eq!(split_csv(r#"a,1,"p, q",ok"#), ["a", "1", "p, q", "ok"]);
        assert_eq!(knob_from_debug("Mesh([16, 16, 6])"), Some(Knob::Mesh([16, 16, 6])));
        assert_eq!(knob_from_debug("Dt(0.04)"), Some(Knob::Dt(0.04)));
        assert_eq!(knob_from_debug("Particles(600)"), Some(Knob::Particles(600)));
        let nm = not_measured_from_md("x\n\nNot measured: Particles(600): Error: RKPM: det F = -1.4\n");
        assert_eq!(nm.len(), 1);
        assert_eq!(nm[0].knob, Knob::Particles(600));
        assert_eq!(nm[0].reason, "Error: RKPM: det F = -1.4");
        let doc = r#"{ "a": [ { "x": "],{", "y": 1.5e-16 }, 2 ], "b": { "c": [1] }, "d": "e" }"#;
        assert_eq!(raw_value(doc, "a").as_deref(), Some(r#"[ { "x": "],{", "y": 1.5e-16 }, 2 ]"#));
        assert_eq!(raw_value(doc, "b").as_deref(), Some(r#"{ "c": [1] }"#));
        assert_eq!(raw_value(doc, "d").as_deref(), Some(r#""e""#));
        assert_eq!(raw_value(doc, "c"), None, "only top-level keys");
        assert_eq!(
            split_array(&raw_value(doc, "a").unwrap()).unwrap(),
            [r#"{ "x": "],{", "y": 1.5e-16 }"#, "2"]
        );
    }

    /// The committed report and sweep tables load, and their trends re-judge as FAIL.
    #[test]
    fn the_committed_report_rejudges() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let s = load(&root.join("report"), &root.join("sweeps")).unwrap();
        assert_eq!(s.trends.shear_rate.len(), 3);
        assert_eq!(s.trends.shear_rate[0].dt_s, 0.05);
        assert_eq!(s.trends.shear_rate[2].dt_s, 0.02);
        assert!(s.einstein.len() >= 2);
        let c = trends::cases(&s.trends, &s.accuracy.rows).unwrap();
        assert!(c.iter().all(|c| !c.pass), "{:#?}", c.iter().map(|c| &c.detail).collect::<Vec<_>>());
    }
}
