//! The leaderboard's outputs: `MATCHING.md` (tables and curves),
//! `matching/match-bench.json`, and the pyFM worker whose rows join them.

use std::fmt::Write as _;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};

use anyhow::{Context, Result, bail};
use cqhb_render::plot::{PlotParams, Series, render_plot};
use serde_json::{Value, json};

use super::PairResult;
use super::metrics::{self, Summary};
use super::pairs::Set;

/// One method's results over the pairs run.
pub struct Row {
    pub name: String,
    pub about: String,
    /// A peer (pyFM), not cqhb.
    pub peer: bool,
    pub pairs: Vec<PairResult>,
}

pub struct Setup {
    pub landmarks: usize,
    pub canonical: bool,
    pub out: PathBuf,
    pub seconds: f64,
    pub geodesics: String,
    /// The heat method against the exact distances.
    pub heat: Vec<super::geodesics::Validation>,
}

/// A set's pooled summary of one row, with its timing and worst pair.
struct SetStats {
    summary: Summary,
    seconds: f64,
    worst: (String, f64),
    pairs: usize,
    sorted: Vec<f64>,
}

fn set_stats(row: &Row, set: Set) -> Option<SetStats> {
    let pairs: Vec<&PairResult> = row.pairs.iter().filter(|p| p.set == set).collect();
    if pairs.is_empty() {
        return None;
    }
    let mut all: Vec<f64> = pairs
        .iter()
        .flat_map(|p| p.errors.iter().copied())
        .collect();
    let summary = metrics::summarize(&all);
    all.sort_by(f64::total_cmp);
    let worst = pairs
        .iter()
        .max_by(|a, b| a.summary.mean.total_cmp(&b.summary.mean))
        .map(|p| (p.pair.clone(), p.summary.mean))
        .unwrap_or_default();
    Some(SetStats {
        summary,
        seconds: pairs.iter().map(|p| p.seconds).sum::<f64>() / pairs.len() as f64,
        worst,
        pairs: pairs.len(),
        sorted: all,
    })
}

/// Per pair, the best (lowest mean) of the peer rows.
fn peer_best(rows: &[Row]) -> std::collections::HashMap<String, f64> {
    let mut best = std::collections::HashMap::new();
    for r in rows.iter().filter(|r| r.peer) {
        for p in &r.pairs {
            let e = best.entry(p.pair.clone()).or_insert(f64::INFINITY);
            *e = f64::min(*e, p.summary.mean);
        }
    }
    best
}

/// How many of `row`'s pairs of `set` have a mean error above 1.1 × the
/// best peer's on that pair.
fn pairs_over_peer(row: &Row, set: Set, best: &std::collections::HashMap<String, f64>) -> usize {
    row.pairs
        .iter()
        .filter(|p| p.set == set)
        .filter(|p| best.get(&p.pair).is_some_and(|b| p.summary.mean > 1.1 * b))
        .count()
}

/// A Targets row's verdict.
fn mark(ok: bool) -> &'static str {
    if ok { "yes" } else { "**no**" }
}

/// The two Targets rows against pyFM for `set`: no pair more than 1.1 ×
/// pyFM's best variant on it, and the mean below every variant's.
fn peer_targets(
    out: &mut String,
    rows: &[Row],
    default: &Row,
    set: Set,
    best: &std::collections::HashMap<String, f64>,
    mean: f64,
) {
    let label = match set {
        Set::HeldOut => "held-out",
        Set::Isometric => "isometric",
        Set::NonIsometric => "non-isometric",
    };
    let worse = pairs_over_peer(default, set, best);
    let _ = writeln!(
        out,
        "| no {label} pair > 1.1 × pyFM's best variant | {worse} pairs | {} |",
        mark(worse == 0)
    );
    let peer_mean = peer_mean(rows, set);
    let _ = writeln!(
        out,
        "| {label} mean below every pyFM variant's | {mean:.4} vs {peer_mean:.4} | {} |",
        mark(mean < peer_mean)
    );
}

/// The lowest pooled mean error of the peer rows on `set` (∞ without any).
fn peer_mean(rows: &[Row], set: Set) -> f64 {
    rows.iter()
        .filter(|r| r.peer)
        .filter_map(|r| set_stats(r, set))
        .map(|s| s.summary.mean)
        .fold(f64::INFINITY, f64::min)
}

/// A set's section title (the pair count follows it), what the section says
/// beyond the table, and its curve file.
fn section(set: Set) -> (&'static str, &'static str, &'static str) {
    match set {
        Set::NonIsometric => (
            "Non-isometric: TOSCA man → gorilla",
            "",
            "curves-noniso.png",
        ),
        Set::Isometric => (
            "Isometric: TOSCA within a class, first pose → other poses",
            "",
            "curves-iso.png",
        ),
        Set::HeldOut => (
            "Held out: TOSCA gorilla → man, the non-isometric pairs reversed",
            "The non-isometric pairs with MESH_1 and MESH_2 swapped, so the matchers land on the gorilla and the errors are geodesic \
             distances on it, divided by its √area. The defaults were chosen on the two sets above; these pairs were used once, to \
             reject a heavier signature weight that improved man → gorilla and made this direction worse (docs/PERFORMANCE.md).\n\n",
            "curves-held-out.png",
        ),
    }
}

pub fn write(rows: &[Row], setup: &Setup) -> Result<()> {
    let dir = setup.out.join("matching");
    std::fs::create_dir_all(&dir).with_context(|| dir.display().to_string())?;
    let best = peer_best(rows);
    let mut md = String::from(
        "# Matching leaderboard\n\n\
         Generated by `cargo xtask match-bench",
    );
    if !setup.canonical {
        md += " (a partial run)";
    }
    write!(
        md,
        "`; do not edit by hand.\n\n\
         Every method is given only {} ground-truth rows of each pair (rows $r = i\\lfloor N/{}\\rfloor$, 0-based) \
         and scored on all $N$ rows: the geodesic distance on MESH_1 between the matched and the true vertex, \
         divided by √area of MESH_1. Distances: {}. *gross*: fraction of rows with error > {}; \
         *AUC*: area under the cumulative curve on [0, {}] (1 = perfect); *s/pair*: wall time per pair, \
         eigenbases included; *worst*: the pair with the largest mean error.\n\n",
        setup.landmarks,
        setup.landmarks,
        setup.geodesics,
        metrics::GROSS,
        metrics::GROSS
    )?;
    let mut json_rows = Vec::new();
    for set in Set::ALL {
        let (title, note, file) = section(set);
        let stats: Vec<(&Row, SetStats)> = rows
            .iter()
            .filter_map(|r| set_stats(r, set).map(|s| (r, s)))
            .collect();
        if stats.is_empty() {
            continue;
        }
        writeln!(md, "## {title} ({} pairs)\n", stats[0].1.pairs)?;
        md += note;
        let peers = !best.is_empty();
        md += "| method | mean | median | gross | AUC | s/pair | worst pair |";
        if peers {
            md += " pairs > 1.1 × pyFM's best |";
        }
        md += "\n|---|---:|---:|---:|---:|---:|---|";
        if peers {
            md += "---:|";
        }
        md += "\n";
        for (r, s) in &stats {
            write!(
                md,
                "| {}{} | {:.4} | {:.4} | {:.2} % | {:.3} | {:.2} | {} ({:.3}) |",
                r.name,
                if r.peer { " (peer)" } else { "" },
                s.summary.mean,
                s.summary.median,
                100.0 * s.summary.gross,
                s.summary.auc,
                s.seconds,
                s.worst.0,
                s.worst.1
            )?;
            if peers {
                write!(md, " {} |", pairs_over_peer(r, set, &best))?;
            }
            md += "\n";
        }
        let t = metrics::thresholds();
        let series: Vec<Series> = stats
            .iter()
            .map(|(r, s)| {
                let c = metrics::curve(&s.sorted);
                Series::new(
                    r.name.clone(),
                    t.iter().zip(c).map(|(x, y)| [*x, y]).collect(),
                )
            })
            .collect();
        let plot = render_plot(
            &series,
            &PlotParams {
                width: 760,
                height: 520,
                title: Some(format!("{title}, {} landmarks", setup.landmarks)),
                x_label: "geodesic error / sqrt(area)".into(),
                y_label: "fraction of rows".into(),
                x_range: Some((0.0, metrics::GROSS)),
                y_range: Some((0.0, 1.0)),
                ..PlotParams::default()
            },
        )?;
        plot.save_png(dir.join(file))?;
        writeln!(md, "\n![cumulative error curves](matching/{file})\n")?;
    }
    md += &verdict(rows, &best);
    md += "## Methods\n\n";
    for r in rows {
        writeln!(md, "- `{}`: {}", r.name, r.about)?;
        let mut row = json!({"name": r.name, "about": r.about, "peer": r.peer});
        for set in Set::ALL {
            row[set.key()] = set_json(r, set).unwrap_or(Value::Null);
        }
        row["pairs"] = serde_json::to_value(&r.pairs)?;
        json_rows.push(row);
    }
    if !setup.heat.is_empty() {
        md += "\n## The heat method against exact geodesics\n\n\
               `cqhb eval` and the landmark distances of the anchored matcher use the heat method \
               (`cqhb_apps::geodesic`, t = h²); here it is compared with the exact distances from 20 spread sources \
               (units of √area):\n\n\
               | mesh | mean abs. error | mean abs. error where exact ≤ 0.25 | mean relative error (exact ≥ 0.05) | max abs. error |\n\
               |---|---:|---:|---:|---:|\n";
        for v in &setup.heat {
            writeln!(
                md,
                "| `{}` | {:.4} | {:.4} | {:.1} % | {:.3} |",
                v.mesh,
                v.mean_abs,
                v.mean_abs_near,
                100.0 * v.mean_relative,
                v.max_abs
            )?;
        }
    }
    writeln!(md, "\nWhole run: {:.0} s.", setup.seconds)?;
    let report = json!({
        "landmarks": setup.landmarks,
        "geodesics": setup.geodesics,
        "gross_threshold": metrics::GROSS,
        "heat_method_vs_exact": setup.heat,
        "methods": Value::Array(json_rows),
    });
    let mut bytes = serde_json::to_vec_pretty(&report)?;
    bytes.push(b'\n');
    cqhb_mesh::io::write_atomic(&dir.join("match-bench.json"), &bytes)?;
    let md_path = setup.out.join("MATCHING.md");
    cqhb_mesh::io::write_atomic(&md_path, md.as_bytes())?;
    println!("wrote {} and {}", md_path.display(), dir.display());
    Ok(())
}

/// A row's pooled numbers on `set` for `match-bench.json` (`null` when the
/// set did not run).
fn set_json(row: &Row, set: Set) -> Option<Value> {
    set_stats(row, set)
        .map(|s| json!({"summary": s.summary, "seconds_per_pair": s.seconds, "worst": s.worst}))
}

/// What the pyFM rows are.
pub fn pyfm_about(name: &str) -> String {
    let base = "pyFM 1.3.1 at its documented defaults (xtask/python/pyfm_bench.py): WKS + landmark WKS, k = 20, area-normalized meshes";
    match name {
        "pyfm" => format!("{base}, functional map only"),
        "pyfm+icp" => format!("{base}, then its ICP"),
        "pyfm+zoomout" => format!("{base}, then its ZoomOut 20 → 60"),
        other => format!("{base}: {other}"),
    }
}

/// The running pyFM worker (`xtask/python/pyfm_bench.py` in a venv).
pub struct PyfmWorker {
    child: Child,
    stdin: ChildStdin,
    stdout: BufReader<ChildStdout>,
}

impl Drop for PyfmWorker {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The venv with pyFM (`target/pyfm-venv`), created and filled from
/// `xtask/python/requirements-pyfm.txt` when absent; `None` (with a
/// message) when there is no `python3`.
pub fn venv_python() -> Result<Option<PathBuf>> {
    let root = cqhb_testdata::workspace_root();
    let venv = root.join("target/pyfm-venv");
    let python = venv.join("bin/python");
    let requirements = root.join("xtask/python/requirements-pyfm.txt");
    let stamp = venv.join("requirements.installed");
    let wanted = std::fs::read_to_string(&requirements)
        .with_context(|| requirements.display().to_string())?;
    if python.exists() && std::fs::read_to_string(&stamp).is_ok_and(|s| s == wanted) {
        return Ok(Some(python));
    }
    let system = ["python3", "python"].into_iter().find(|p| {
        Command::new(p)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    });
    let Some(system) = system else {
        println!("--pyfm: no python3 on PATH; the pyFM rows are skipped");
        return Ok(None);
    };
    println!(
        "--pyfm: creating {} (pip install -r {})",
        venv.display(),
        requirements.display()
    );
    run_ok(Command::new(system).args(["-m", "venv"]).arg(&venv))?;
    run_ok(
        Command::new(&python)
            .args(["-m", "pip", "install", "--quiet", "-r"])
            .arg(&requirements),
    )?;
    std::fs::write(&stamp, wanted)?;
    Ok(Some(python))
}

fn run_ok(cmd: &mut Command) -> Result<()> {
    let status = cmd.status().with_context(|| format!("{cmd:?}"))?;
    if !status.success() {
        bail!("{cmd:?} failed: {status}");
    }
    Ok(())
}

pub fn pyfm_worker() -> Result<Option<PyfmWorker>> {
    let Some(python) = venv_python()? else {
        return Ok(None);
    };
    let script = cqhb_testdata::workspace_root().join("xtask/python/pyfm_bench.py");
    let mut child = Command::new(&python)
        .arg(&script)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .with_context(|| format!("{} {}", python.display(), script.display()))?;
    let stdin = child.stdin.take().context("worker stdin")?;
    let stdout = BufReader::new(child.stdout.take().context("worker stdout")?);
    Ok(Some(PyfmWorker {
        child,
        stdin,
        stdout,
    }))
}

impl PyfmWorker {
    /// pyFM's three variants on one pair: (row name, `p2p_21`, seconds).
    pub fn run(
        &mut self,
        mesh_1: &Path,
        mesh_2: &Path,
        landmarks: &[[u32; 2]],
    ) -> Result<Vec<(String, Vec<usize>, f64)>> {
        let request = json!({
            "mesh_1": mesh_1, "mesh_2": mesh_2, "landmarks": landmarks, "k": 20, "seed": 0,
        });
        writeln!(self.stdin, "{request}")?;
        self.stdin.flush()?;
        let mut line = String::new();
        if self.stdout.read_line(&mut line)? == 0 {
            bail!("the pyFM worker exited");
        }
        let v: Value = serde_json::from_str(&line).context("the pyFM worker's answer")?;
        if let Some(e) = v.get("error") {
            bail!("pyFM on {}: {e}", mesh_2.display());
        }
        let mut out = Vec::new();
        for (variant, name) in [
            ("fmap", "pyfm"),
            ("icp", "pyfm+icp"),
            ("zoomout", "pyfm+zoomout"),
        ] {
            let p2p: Vec<usize> = serde_json::from_value(v["p2p_21"][variant].clone())
                .with_context(|| format!("pyFM's p2p_21 {variant}"))?;
            let seconds = v["seconds"][variant].as_f64().unwrap_or(f64::NAN);
            out.push((name.to_string(), p2p, seconds));
        }
        Ok(out)
    }
}

/// The targets of the matching issue, checked on the default method's
/// numbers (a criterion per line: met or not).
fn verdict(rows: &[Row], best: &std::collections::HashMap<String, f64>) -> String {
    let Some(default) = rows.iter().find(|r| r.name == "anchored") else {
        return String::new();
    };
    let mut out = String::from(
        "## Targets\n\nThe default method (`anchored`) against the targets it is held to:\n\n| criterion | value | met |\n|---|---:|---|\n",
    );
    if let Some(s) = set_stats(default, Set::NonIsometric) {
        for (what, value, ok) in [
            (
                "non-isometric mean ≤ 0.065",
                s.summary.mean,
                s.summary.mean <= 0.065,
            ),
            (
                "non-isometric median ≤ 0.05",
                s.summary.median,
                s.summary.median <= 0.05,
            ),
            (
                "non-isometric gross errors ≤ 1 %",
                100.0 * s.summary.gross,
                s.summary.gross <= 0.01,
            ),
        ] {
            let _ = writeln!(out, "| {what} | {value:.4} | {} |", mark(ok));
        }
        if !best.is_empty() {
            peer_targets(
                &mut out,
                rows,
                default,
                Set::NonIsometric,
                best,
                s.summary.mean,
            );
        }
    }
    if let Some(s) = set_stats(default, Set::Isometric) {
        let _ = writeln!(
            out,
            "| isometric mean ≤ 0.015 | {:.4} | {} |",
            s.summary.mean,
            mark(s.summary.mean <= 0.015)
        );
    }
    // the held-out pairs are held to pyFM only: no absolute threshold was
    // set for them
    if let (Some(s), false) = (set_stats(default, Set::HeldOut), best.is_empty()) {
        peer_targets(&mut out, rows, default, Set::HeldOut, best, s.summary.mean);
    }
    // whether coupled bases are part of the best method
    let coupled: Vec<(&str, f64)> = rows
        .iter()
        .filter(|r| r.name == "eq19" || r.name == "coupled-full")
        .filter_map(|r| set_stats(r, Set::NonIsometric).map(|s| (r.name.as_str(), s.summary.mean)))
        .collect();
    if let (Some(s), false) = (set_stats(default, Set::NonIsometric), coupled.is_empty()) {
        let list: Vec<String> = coupled
            .iter()
            .map(|(n, m)| format!("`{n}` {m:.4}"))
            .collect();
        let _ = writeln!(
            out,
            "\nCoupled bases are not part of the default method: the methods built on them reach {} on the non-isometric pairs, against {:.4} for `anchored` in the Laplacian eigenbases.\n",
            list.join(", "),
            s.summary.mean
        );
    }
    // the matcher that is given no points
    if let Some(auto) = rows.iter().find(|r| r.name == "auto") {
        let part = |set| {
            set_stats(auto, set).map_or("—".to_string(), |s| {
                format!(
                    "{:.4} (median {:.4}, gross {:.2} %)",
                    s.summary.mean,
                    s.summary.median,
                    100.0 * s.summary.gross
                )
            })
        };
        let _ = writeln!(
            out,
            "\nWith no points at all (`cqhb match --auto`), `auto` reaches {} on the non-isometric pairs, {} within class and {} held out; the ground-truth rows only score it.\n",
            part(Set::NonIsometric),
            part(Set::Isometric),
            part(Set::HeldOut)
        );
    }
    // a blank line before the next section when the paragraph above is absent
    if !out.ends_with("\n\n") {
        out.push('\n');
    }
    out
}
