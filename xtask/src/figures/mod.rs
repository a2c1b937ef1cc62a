//! `cargo xtask reproduce-figures [--only N] [--data DIR] [--out DIR] [--quick]`:
//! the experiment behind each of the paper's figures, one PNG per figure,
//! `figures.json` with every number, and `FIGURES.md` (per figure: the
//! picture, the parameters, our numbers beside the paper's, the verdict on
//! the paper's claim). The paper's parameters live in [`params`].
//!
//! Verdicts are computed, never typed: each figure states its claim as a
//! list of [`Check`]s, each a measurable form of what the paper says (where
//! the paper reports numbers: ours within a factor
//! [`params::PAPER_FACTOR`] of them; where it shows pictures: the property
//! the picture is meant to show, with the threshold stated), and
//! [`Verdict::of`] turns them into holds (every check passes), does not
//! hold (none does) or partly. Every joint diagonalization a figure runs
//! is counted, and the ones that stopped on their budget are reported.
//!
//! All nine figures, one module each (`fig5.rs` holds Figs. 5 and 6, which
//! share their experiment). Where the paper used data we lack (elephants),
//! the substitute is named in the figure's parameters.

mod common;
mod fig1;
mod fig2;
mod fig3;
mod fig4;
mod fig5;
mod fig7;
mod fig8;
mod fig9;
pub mod params;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use serde_json::{Value, json};

/// What a figure's experiment produced.
pub struct Figure {
    pub number: u32,
    pub title: String,
    pub png: PathBuf,
    pub parameters: Value,
    pub numbers: Value,
    pub paper: String,
    /// How the checks make the verdict, and what they measure.
    pub criterion: String,
    /// The measurable forms of the paper's claim.
    pub checks: Vec<Check>,
    /// What the numbers say, in words (generated from them).
    pub claim: String,
    /// The joint diagonalizations run, and how many stopped on their budget.
    pub optimizations: common::Runs,
}

/// One measurable part of a figure's claim.
pub struct Check {
    /// What is required, with the numbers found.
    pub what: String,
    pub passed: bool,
}

impl Check {
    pub fn new(passed: bool, what: String) -> Self {
        Self { what, passed }
    }
}

/// Whether a figure's claim holds, from its checks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Every check passes.
    Holds,
    /// Some checks pass, some fail.
    Partly,
    /// No check passes.
    DoesNotHold,
}

impl Verdict {
    /// The verdict of `checks`: holds when all pass, does not hold when
    /// none does (or there are none), partly otherwise.
    pub fn of(checks: &[Check]) -> Self {
        let passed = checks.iter().filter(|c| c.passed).count();
        if passed == checks.len() && passed > 0 {
            Verdict::Holds
        } else if passed == 0 {
            Verdict::DoesNotHold
        } else {
            Verdict::Partly
        }
    }

    pub fn label(self) -> &'static str {
        match self {
            Verdict::Holds => "holds",
            Verdict::Partly => "partly",
            Verdict::DoesNotHold => "does not hold",
        }
    }
}

impl Figure {
    pub fn verdict(&self) -> Verdict {
        Verdict::of(&self.checks)
    }
}

/// Options of a run.
pub struct Options {
    pub out: PathBuf,
    pub quick: bool,
    /// Fig. 9: couple only the first this many tosca-iso shapes of each
    /// class (the whole collection by default).
    pub fig9_per_class: Option<usize>,
}

type Experiment = fn(&Path, &Options) -> Result<Figure>;

/// The figures reproduced, in order.
const FIGURES: &[(u32, Experiment)] = &[
    (1, fig1::run),
    (2, fig2::run),
    (3, fig3::run),
    (4, fig4::run),
    (5, fig5::run),
    (6, fig5::run_fig6),
    (7, fig7::run),
    (8, fig8::run),
    (9, fig9::run),
];

/// Runs the figures (all, or `only`), writes the outputs and returns them.
pub fn run(data: &Path, options: &Options, only: Option<u32>) -> Result<Vec<Figure>> {
    std::fs::create_dir_all(&options.out)
        .with_context(|| format!("cannot create {}", options.out.display()))?;
    let mut out = Vec::new();
    let mut seconds = Vec::new();
    for &(number, experiment) in FIGURES {
        if only.is_some_and(|n| n != number) {
            continue;
        }
        let t = Instant::now();
        let fig = experiment(data, options).with_context(|| format!("figure {number}"))?;
        seconds.push((number, t.elapsed().as_secs_f64()));
        out.push(fig);
    }
    if let Some(n) = only.filter(|_| out.is_empty()) {
        bail!(
            "figure {n} is not reproduced yet (reproduced: {:?})",
            FIGURES.iter().map(|f| f.0).collect::<Vec<_>>()
        );
    }
    let json = json!({
        "quick": options.quick,
        "figures": out.iter().zip(&seconds).map(|(f, (_, s))| json!({
            "figure": f.number,
            "title": f.title,
            "png": f.png.file_name().map(|n| n.to_string_lossy().into_owned()),
            "parameters": f.parameters,
            "numbers": f.numbers,
            "paper": f.paper,
            "verdict": f.verdict().label(),
            "criterion": f.criterion,
            "checks": f.checks.iter().map(|c| json!({"check": c.what, "passed": c.passed})).collect::<Vec<_>>(),
            "claim": f.claim,
            "optimizations": {"runs": f.optimizations.total, "unconverged": f.optimizations.unconverged},
            "seconds": s,
        })).collect::<Vec<_>>(),
    });
    let mut bytes = serde_json::to_vec_pretty(&json)?;
    bytes.push(b'\n');
    cqhb_mesh::io::write_atomic(&options.out.join("figures.json"), &bytes)?;
    Ok(out)
}

/// `FIGURES.md` for `figures`, with pictures linked relative to `md_dir`.
pub fn markdown(figures: &[Figure], md_dir: &Path, total_seconds: f64) -> Result<String> {
    let mut md = String::from(
        "# The paper's figures, reproduced\n\n\
         Generated by `cargo xtask reproduce-figures` (do not edit by hand); every number is in\n\
         `figures/figures.json`. Parameters: `xtask/src/figures/params.rs`. Machine: 2 cores.\n\n",
    );
    writeln!(
        md,
        "The full run took {total_seconds:.0} s (`--quick`, a reduced run for CI, a few seconds).\n"
    )?;
    for f in figures {
        let rel = f.png.strip_prefix(md_dir).unwrap_or(&f.png);
        writeln!(md, "## Figure {}: {}\n", f.number, f.title)?;
        writeln!(md, "![Figure {}]({})\n", f.number, rel.display())?;
        writeln!(md, "- Parameters: `{}`", f.parameters)?;
        writeln!(md, "- Ours: `{}`", f.numbers)?;
        writeln!(md, "- Paper: {}", f.paper)?;
        writeln!(
            md,
            "- Verdict: **{}** ({})",
            f.verdict().label(),
            f.criterion
        )?;
        for c in &f.checks {
            writeln!(
                md,
                "  - {} {}",
                if c.passed { "passes:" } else { "fails:" },
                c.what
            )?;
        }
        writeln!(md, "- Claim: {}", f.claim)?;
        writeln!(
            md,
            "- Unconverged optimizations: {} of {}\n",
            f.optimizations.unconverged, f.optimizations.total
        )?;
    }
    Ok(md)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// All checks passing → holds, none → does not hold, some → partly.
    #[test]
    fn verdict_from_checks() {
        let c = |p: bool| Check::new(p, String::new());
        assert_eq!(Verdict::of(&[c(true), c(true)]), Verdict::Holds);
        assert_eq!(Verdict::of(&[c(true), c(false)]), Verdict::Partly);
        assert_eq!(Verdict::of(&[c(false), c(false)]), Verdict::DoesNotHold);
        assert_eq!(Verdict::of(&[]), Verdict::DoesNotHold);
    }

    /// Every figure's pipeline runs (quick) and writes a non-empty PNG.
    #[test]
    fn quick_run_writes_every_figure() {
        let data = cqhb_testdata::data_or_skip!();
        let out = std::env::temp_dir().join(format!("cqhb-figures-{}", std::process::id()));
        let figs = run(
            &data,
            &Options {
                out: out.clone(),
                quick: true,
                fig9_per_class: None,
            },
            None,
        )
        .unwrap();
        assert_eq!(figs.len(), FIGURES.len());
        for f in &figs {
            let bytes = std::fs::read(&f.png).unwrap();
            assert_eq!(&bytes[1..4], b"PNG", "figure {}", f.number);
            let width = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
            let height = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
            assert!(
                width >= 100 && height >= 100,
                "figure {}: {width}×{height}",
                f.number
            );
        }
        assert!(out.join("figures.json").is_file());
        let md = markdown(&figs, &out, 1.0).unwrap();
        assert!(md.contains("## Figure 9"));
        for f in &figs {
            assert!(!f.checks.is_empty(), "figure {}: no checks", f.number);
        }
        let numbers: Vec<u32> = figs.iter().map(|f| f.number).collect();
        assert_eq!(numbers, (1..=9).collect::<Vec<_>>());
        std::fs::remove_dir_all(&out).unwrap();
    }
}
