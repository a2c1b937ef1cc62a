//! Output folders are all-or-nothing: `cqhb eigs` interrupted at any moment
//! (SIGINT, SIGTERM, SIGKILL; during the eigensolve, while it writes, as it
//! moves the files into place) leaves either the previous complete result or
//! nothing new. Unix only (the signals).
#![cfg(unix)]
#![allow(clippy::unwrap_used)] // Tests unwrap: a failure is the assertion.

mod common;

use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use common::{cqhb, read_npy, s, tmp_dir};

/// Vertices of the test mesh (`generate bumpy --level 5`).
const N: usize = 10_242;

/// The two sizes the runs alternate between.
const KS: [usize; 2] = [50, 100];

/// What a folder holds of `cqhb eigs`.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Held {
    /// None of its files.
    Nothing,
    /// Data files without `eigs.json`: no result, by the rule that a folder
    /// without its report holds none (only a SIGKILL in the microseconds of
    /// a reused-folder commit leaves this).
    NoReport,
    /// A complete result of this k.
    Complete(usize),
}

/// What `dir` holds, checking that a report and both arrays agree (k
/// values, n × k vectors). Panics on a report beside missing or
/// disagreeing files.
fn held(dir: &Path) -> Held {
    let files = ["evals.npy", "evecs.npy", "eigs.json"].map(|f| dir.join(f));
    if !files[2].exists() {
        return if files.iter().any(|f| f.exists()) {
            Held::NoReport
        } else {
            Held::Nothing
        };
    }
    assert!(
        files.iter().all(|f| f.exists()),
        "{}: eigs.json beside a missing file",
        dir.display()
    );
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&files[2]).unwrap()).unwrap();
    let k = j["k"].as_u64().unwrap() as usize;
    assert_eq!(j["n"].as_u64(), Some(N as u64));
    let (shape, evals) = read_npy(&files[0]);
    assert_eq!(shape, vec![k], "evals.npy beside eigs.json with k = {k}");
    let values: Vec<f64> = j["eigenvalues"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    // The same values (JSON's decimal round trip may move the last bit).
    assert_eq!(values.len(), k);
    for (a, b) in values.iter().zip(&evals) {
        assert!(
            (a - b).abs() <= 1e-12 * b.abs().max(1.0),
            "{a} in eigs.json, {b} in evals.npy"
        );
    }
    let (shape, _) = read_npy(&files[1]);
    assert_eq!(shape, vec![N, k], "evecs.npy beside eigs.json with k = {k}");
    Held::Complete(k)
}

/// The names in `dir` that are staging folders (or any other hidden name).
fn hidden(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .map(|r| {
            r.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.starts_with('.'))
                .collect()
        })
        .unwrap_or_default()
}

fn spawn_eigs(mesh: &Path, k: usize, out: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_cqhb"))
        .args(["eigs", s(mesh), "--k", &k.to_string(), "--out", s(out)])
        .arg("--quiet")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

/// When to interrupt a run.
#[derive(Clone, Copy, Debug)]
enum When {
    /// This long after the start (during the eigensolve).
    AfterStart(Duration),
    /// This long after its staging folder appears (while it writes or
    /// moves the files into place).
    AfterStaging(Duration),
}

/// What became of an interrupted run.
struct Ended {
    status: ExitStatus,
    /// Whether its staging folder was seen before the signal.
    staged: bool,
    /// The prefix of its staging folders' PID part.
    marker: String,
}

impl Ended {
    /// Whether the run was interrupted while it wrote.
    fn during_write(&self) -> bool {
        self.staged && !self.status.success()
    }

    /// Whether `dir` holds a staging folder of this run.
    fn left_staging(&self, dir: &Path) -> bool {
        hidden(dir).iter().any(|n| n.contains(&self.marker))
    }
}

/// Runs `cqhb eigs` into `out` and sends `signal` at `when`.
fn interrupted_run(mesh: &Path, k: usize, out: &Path, signal: &str, when: When) -> Ended {
    let parent = out.parent().unwrap();
    let mut child = spawn_eigs(mesh, k, out);
    let marker = format!("cqhb-staging-{}-", child.id());
    let start = Instant::now();
    let mut staged = false;
    let deadline = match when {
        When::AfterStart(d) => Some(start + d),
        When::AfterStaging(_) => None,
    };
    let fire_at = loop {
        if let Some(status) = child.try_wait().unwrap() {
            return Ended {
                status,
                staged,
                marker,
            };
        }
        // Its own staging folder (a killed run's may be there too).
        let seen = hidden(parent)
            .iter()
            .chain(&hidden(out))
            .any(|n| n.contains(&marker));
        staged |= seen;
        match (when, deadline) {
            (_, Some(t)) if Instant::now() >= t => break Instant::now(),
            (When::AfterStaging(d), None) if seen => break Instant::now() + d,
            _ => std::thread::sleep(Duration::from_micros(200)),
        }
    };
    while Instant::now() < fire_at {
        std::hint::spin_loop();
    }
    if signal == "KILL" {
        let _ = child.kill();
    } else {
        let _ = Command::new("kill")
            .args(["-s", signal, &child.id().to_string()])
            .status()
            .unwrap();
    }
    Ended {
        status: child.wait().unwrap(),
        staged,
        marker,
    }
}

/// The run ended as the signal's default action ends a process (or with
/// 128 + the signal's number), or finished normally before it came.
fn ended_by(status: ExitStatus, signal: &str) -> bool {
    let number = match signal {
        "INT" => 2,
        "KILL" => 9,
        "TERM" => 15,
        _ => unreachable!(),
    };
    status.success() || status.signal() == Some(number) || status.code() == Some(128 + number)
}

#[test]
fn interrupted_eigs_leaves_the_previous_result_or_nothing() {
    let d = tmp_dir("interrupt");
    let mesh = d.join("bumpy.off");
    let r = cqhb(&["generate", "bumpy", "--level", "5", s(&mesh)]);
    assert_eq!(r.code, 0, "{}", r.stderr);

    // A complete run, to time the eigensolve and the writing.
    let out = d.join("fresh");
    let start = Instant::now();
    let mut child = spawn_eigs(&mesh, KS[1], &out);
    let mut staged_at = None;
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if staged_at.is_none() && hidden(&d).iter().any(|n| n.contains("cqhb-staging-")) {
            staged_at = Some(start.elapsed());
        }
        std::thread::sleep(Duration::from_micros(200));
    };
    let total = start.elapsed();
    assert!(status.success(), "{status}");
    assert_eq!(held(&out), Held::Complete(KS[1]));
    let solve = staged_at.unwrap_or(total);
    let write = total.saturating_sub(solve);
    assert!(hidden(&d).is_empty(), "{:?}", hidden(&d));

    // Interrupts spread over the run: twice during the eigensolve, then
    // from the staging folder's appearance to past the run's end.
    let mut whens = vec![When::AfterStart(solve / 3), When::AfterStart(solve * 2 / 3)];
    whens.extend(
        [0.0, 0.1, 0.25, 0.5, 0.75, 1.0, 2.0]
            .iter()
            .map(|f| When::AfterStaging(write.mul_f64(*f))),
    );
    let signals = ["INT", "TERM", "KILL"];
    let mut during_write = 0;
    // one interrupted run, ended by its signal, counted when it hit a write
    let mut interrupt = |k: usize, out: &Path, signal: &str, when: When| {
        let e = interrupted_run(&mesh, k, out, signal, when);
        assert!(
            ended_by(e.status, signal),
            "{signal} {when:?}: {}",
            e.status
        );
        during_write += usize::from(e.during_write());
        e
    };

    // A fresh folder: absent, or complete.
    for (i, &when) in whens.iter().enumerate() {
        let signal = signals[i % signals.len()];
        let _ = std::fs::remove_dir_all(&out);
        let e = interrupt(KS[1], &out, signal, when);
        // The rename of the staging folder is atomic, even under SIGKILL.
        let h = held(&out);
        assert!(
            h == Held::Complete(KS[1]) || (h == Held::Nothing && !out.exists()),
            "{signal} {when:?}: {h:?}"
        );
        if signal != "KILL" {
            // Caught: the staging folder is removed before the end.
            assert!(!e.left_staging(&d), "{signal} {when:?}: {:?}", hidden(&d));
        }
    }

    // A reused folder with a file of the user's: the previous complete
    // result (k alternating between 50 and 100) or the new one, never a mix;
    // under SIGKILL possibly no report (see Held::NoReport).
    let out = d.join("reused");
    let r = cqhb(&[
        "eigs",
        s(&mesh),
        "--k",
        &KS[0].to_string(),
        "--out",
        s(&out),
        "--quiet",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let mut current = Some(KS[0]);
    for (i, &when) in whens.iter().enumerate() {
        let signal = signals[(i + 1) % signals.len()];
        let next = if current == Some(KS[0]) { KS[1] } else { KS[0] };
        let e = interrupt(next, &out, signal, when);
        let h = held(&out);
        let ok = match h {
            Held::Complete(k) if e.status.success() => k == next,
            Held::Complete(k) => Some(k) == current || k == next,
            Held::NoReport => signal == "KILL",
            Held::Nothing => false,
        };
        assert!(ok, "{signal} {when:?}: {h:?} after {current:?}, k = {next}");
        current = match h {
            Held::Complete(k) => Some(k),
            _ => None,
        };
        assert_eq!(
            std::fs::read_to_string(out.join("notes.txt")).unwrap(),
            "mine"
        );
        if signal != "KILL" {
            assert!(
                !e.left_staging(&out),
                "{signal} {when:?}: {:?}",
                hidden(&out)
            );
        }
    }
    assert!(
        during_write > 0,
        "no run was interrupted while it wrote (solve {solve:?}, write {write:?})"
    );

    // What SIGKILL left is removed by the next run on the same folder.
    for dir in [d.join("fresh"), out.clone()] {
        let r = cqhb(&["eigs", s(&mesh), "--k", "50", "--out", s(&dir), "--quiet"]);
        assert_eq!(r.code, 0, "{}", r.stderr);
        assert_eq!(held(&dir), Held::Complete(50));
    }
    assert!(hidden(&d).is_empty(), "{:?}", hidden(&d));
    assert!(hidden(&out).is_empty(), "{:?}", hidden(&out));
    std::fs::remove_dir_all(&d).unwrap();
}

/// A nested new `--out` folder leaves nothing beside it; a failing run
/// creates no folder at all.
#[test]
fn nested_and_failed_runs_leave_no_trace() {
    let d = tmp_dir("staging-names");
    let mesh = d.join("ico.off");
    assert_eq!(
        cqhb(&["generate", "icosphere", "--level", "1", s(&mesh)]).code,
        0
    );
    let out: PathBuf = d.join("nested/out");
    let r = cqhb(&["eigs", s(&mesh), "--k", "4", "--out", s(&out), "--quiet"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(hidden(&d.join("nested")).is_empty());
    // A failing run (k > n, exit 2) creates nothing.
    let bad = d.join("other/out");
    let r = cqhb(&["eigs", s(&mesh), "--k", "1000", "--out", s(&bad), "--quiet"]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(!d.join("other").exists());
    std::fs::remove_dir_all(&d).unwrap();
}
