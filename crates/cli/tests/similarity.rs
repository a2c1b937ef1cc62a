//! `cqhb similarity` at scale (issue #16 items 2 and 5): the eigenbasis
//! cache, resuming a killed run from its journal, and shards merged into
//! the matrix of a single run, bit for bit. The landmark mode on TOSCA
//! shapes (fast), the automatic mode on small synthetic shapes (slow
//! enough per pair to be killed in the middle of a run).
#![allow(clippy::unwrap_used)] // Tests unwrap: a failure is the assertion.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{Run, cqhb, s, tmp_dir};
use cqhb_testdata::data_or_skip;

/// Five TOSCA shapes (5,000 vertices each) of two classes, with their
/// landmark lists: the arguments before `--out`.
fn tosca_args(data: &Path) -> Vec<String> {
    let names = ["cat0", "cat1", "dog0", "dog1", "dog2"];
    let dir = data.join("tosca-iso");
    let mut a: Vec<String> = vec!["similarity".into()];
    a.extend(
        names
            .iter()
            .map(|n| s(&dir.join(format!("{n}.off"))).to_string()),
    );
    a.push("--landmarks".into());
    a.extend(
        names
            .iter()
            .map(|n| s(&dir.join(format!("corres/{n}.vts"))).to_string()),
    );
    a.extend(["--landmarks-one-based".into(), "--quiet".into()]);
    a
}

fn run_with(args: &[String], extra: &[&str]) -> Run {
    let mut v: Vec<&str> = args.iter().map(String::as_str).collect();
    v.extend_from_slice(extra);
    cqhb(&v)
}

fn bytes(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The two matrix files of a result folder are those of `reference`.
fn assert_same_matrix(dir: &Path, reference: &Path) {
    for f in ["dissimilarity.npy", "dissimilarity.csv"] {
        assert!(
            bytes(&dir.join(f)) == bytes(&reference.join(f)),
            "{f} of {} differs from {}",
            dir.display(),
            reference.display()
        );
    }
}

/// Starts every command at once (as separate processes, output captured)
/// and asserts that each succeeds.
fn run_at_once(what: &str, commands: Vec<Command>) {
    let children: Vec<_> = commands
        .into_iter()
        .map(|mut c| {
            c.stdout(Stdio::piped()).stderr(Stdio::piped());
            c.spawn().unwrap()
        })
        .collect();
    for c in children {
        let out = c.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "{what}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

fn cache_entries(cache: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(cache)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "basis"))
        .collect();
    v.sort();
    v
}

#[test]
fn cached_bases_give_the_same_bytes_and_damaged_entries_are_recomputed() {
    let data = data_or_skip!();
    let d = tmp_dir("sim-cache");
    let args = tosca_args(&data);
    let plain = d.join("plain");
    let r = run_with(&args, &["--out", s(&plain)]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let cache = d.join("cache");
    let first = d.join("first");
    let r = run_with(&args, &["--out", s(&first), "--cache", s(&cache)]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_same_matrix(&first, &plain);
    let entries = cache_entries(&cache);
    assert_eq!(entries.len(), 5, "one entry per mesh");
    // A second run reads them all, and writes the same bytes.
    let again = d.join("again");
    let stamps: Vec<_> = entries
        .iter()
        .map(|e| std::fs::metadata(e).unwrap().modified().unwrap())
        .collect();
    let r = run_with(&args, &["--out", s(&again), "--cache", s(&cache)]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_same_matrix(&again, &plain);
    for (e, t) in entries.iter().zip(&stamps) {
        assert_eq!(std::fs::metadata(e).unwrap().modified().unwrap(), *t);
    }
    // Another parameter of the basis is another key: new entries.
    let other = d.join("other");
    let r = run_with(
        &args,
        &["--out", s(&other), "--cache", s(&cache), "--k-prime", "30"],
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(cache_entries(&cache).len(), 10);
    // A truncated entry and a flipped byte: a warning naming the entry,
    // the basis computed again, the entry repaired, the same result.
    let cut = &entries[1];
    let full = bytes(cut);
    std::fs::write(cut, &full[..full.len() / 2]).unwrap();
    let flipped = &entries[3];
    let mut b = bytes(flipped);
    b[1000] ^= 0x10;
    std::fs::write(flipped, &b).unwrap();
    let repaired = d.join("repaired");
    let mut v: Vec<&str> = args.iter().map(String::as_str).collect();
    v.retain(|a| *a != "--quiet");
    v.extend(["--out", s(&repaired), "--cache", s(&cache)]);
    let r = cqhb(&v);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(
        r.stderr.contains(s(cut)) && r.stderr.contains("truncated"),
        "{}",
        r.stderr
    );
    assert!(
        r.stderr.contains(s(flipped)) && r.stderr.contains("checksum"),
        "{}",
        r.stderr
    );
    assert!(
        r.stderr.contains("3 from the cache, 2 to compute"),
        "{}",
        r.stderr
    );
    assert_same_matrix(&repaired, &plain);
    assert!(bytes(cut) == full, "the truncated entry is written again");
    // A cache path that is a file: refused before any work.
    let file = d.join("file");
    std::fs::write(&file, "x").unwrap();
    let r = run_with(&args, &["--out", s(&d.join("x")), "--cache", s(&file)]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("--cache") && r.stderr.contains("not a folder"));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn three_shards_merge_into_the_single_run_and_bad_sets_are_named() {
    let data = data_or_skip!();
    let d = tmp_dir("sim-shards");
    let args = tosca_args(&data);
    let single = d.join("single");
    let r = run_with(&args, &["--out", s(&single)]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    // Three processes at once, sharing one cache, as an array job does.
    let cache = d.join("cache");
    let shards = (0..3)
        .map(|i| {
            let mut c = Command::new(env!("CARGO_BIN_EXE_cqhb"));
            c.args(&args)
                .args(["--shard", &format!("{i}/3"), "--cache", s(&cache)])
                .arg("--out")
                .arg(d.join(format!("shard-{i}")));
            c
        })
        .collect();
    run_at_once("shard", shards);
    let shard = |i: usize| d.join(format!("shard-{i}"));
    let sizes: Vec<usize> = (0..3)
        .map(|i| {
            let j: serde_json::Value =
                serde_json::from_slice(&bytes(&shard(i).join("shard.json"))).unwrap();
            j["pairs"].as_array().unwrap().len()
        })
        .collect();
    assert_eq!(sizes, [4, 3, 3], "10 pairs, balanced");
    let merged = d.join("merged");
    let r = cqhb(&[
        "similarity",
        "--merge",
        s(&shard(2)),
        s(&shard(0)),
        s(&shard(1)),
        "--out",
        s(&merged),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_same_matrix(&merged, &single);
    let report = |p: &Path| -> serde_json::Value {
        serde_json::from_slice(&bytes(&p.join("similarity.json"))).unwrap()
    };
    let (a, b) = (report(&merged), report(&single));
    for k in [
        "meshes",
        "classes",
        "points",
        "k",
        "k_prime",
        "dissimilarity",
    ] {
        assert_eq!(a[k], b[k], "{k}");
    }
    // Missing, duplicate, from another run, another N: refused, named.
    let bad = d.join("bad");
    let merge = |dirs: &[&Path]| {
        let mut v = vec!["similarity", "--merge"];
        v.extend(dirs.iter().map(|p| s(p)));
        v.extend(["--out", s(&bad)]);
        cqhb(&v)
    };
    let r = merge(&[&shard(0), &shard(2)]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("shard 1/3 missing"), "{}", r.stderr);
    let r = merge(&[&shard(0), &shard(1), &shard(1), &shard(2)]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("shard 1/3 given twice"), "{}", r.stderr);
    let other = d.join("other-1");
    let r = run_with(
        &args,
        &["--shard", "1/3", "--k-prime", "30", "--out", s(&other)],
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    let r = merge(&[&shard(0), &other, &shard(2)]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr.contains("different parameters") && r.stderr.contains(s(&other)),
        "{}",
        r.stderr
    );
    let mut swapped = args.clone();
    swapped.swap(1, 2);
    swapped.swap(7, 8);
    let r = run_with(&swapped, &["--shard", "1/3", "--out", s(&other)]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let r = merge(&[&shard(0), &other, &shard(2)]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr.contains("different collections") && r.stderr.contains("mesh 0 differs"),
        "{}",
        r.stderr
    );
    let four = d.join("four-0");
    let r = run_with(&args, &["--shard", "0/4", "--out", s(&four)]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let r = merge(&[&four, &shard(1), &shard(2)]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("share N"), "{}", r.stderr);
    let r = merge(&[&shard(0), &d]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("no shard.json"), "{}", r.stderr);
    assert!(!bad.exists(), "no output from a refused merge");
    // Shard numbers are 0-based: I = N is refused before any work.
    let r = run_with(&args, &["--shard", "3/3", "--out", s(&d.join("x"))]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("numbered from 0"), "{}", r.stderr);
    // More shards than pairs: the extra shards are empty, and still merge.
    let many: Vec<PathBuf> = (0..12).map(|i| d.join(format!("many-{i}"))).collect();
    for (i, p) in many.iter().enumerate() {
        let r = run_with(&args, &["--shard", &format!("{i}/12"), "--out", s(p)]);
        assert_eq!(r.code, 0, "{}", r.stderr);
    }
    let many_merged = d.join("many-merged");
    let mut v = vec!["similarity", "--merge"];
    v.extend(many.iter().map(|p| s(p)));
    v.extend(["--out", s(&many_merged)]);
    let r = cqhb(&v);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_same_matrix(&many_merged, &single);
    std::fs::remove_dir_all(&d).unwrap();
}

/// Six small synthetic shapes (two classes), for the automatic mode.
fn synthetic_args(d: &Path) -> Vec<String> {
    let shapes: [(&[&str], &str); 6] = [
        (
            &["ellipsoid", "--level", "3", "--axes", "1,0.8,0.6"],
            "e1.off",
        ),
        (
            &["ellipsoid", "--level", "3", "--axes", "1,0.78,0.62"],
            "e2.off",
        ),
        (
            &["ellipsoid", "--level", "3", "--axes", "1,0.82,0.58"],
            "e3.off",
        ),
        (&["bumpy", "--level", "3"], "b1.off"),
        (&["bumpy", "--level", "3", "--amplitude", "0.33"], "b2.off"),
        (&["bumpy", "--level", "3", "--amplitude", "0.27"], "b3.off"),
    ];
    let mut a = vec!["similarity".to_string()];
    for (g, file) in shapes {
        let p = d.join(file);
        let mut v = vec!["generate"];
        v.extend_from_slice(g);
        v.push(s(&p));
        assert_eq!(cqhb(&v).code, 0);
        a.push(s(&p).to_string());
    }
    a
}

/// Records in a journal file (48-byte header, 49-byte records).
fn journal_records(p: &Path) -> usize {
    std::fs::metadata(p).map_or(0, |m| (m.len() as usize).saturating_sub(48) / 49)
}

#[cfg(unix)]
#[test]
fn a_killed_run_resumes_from_its_journal_to_the_same_bytes() {
    use std::os::unix::process::ExitStatusExt;

    let d = tmp_dir("sim-resume");
    let args = synthetic_args(&d);
    let clean = d.join("clean");
    let r = run_with(&args, &["--out", s(&clean), "--quiet"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    // SIGTERM (the staging folder's handler runs, the journal stays) and
    // SIGKILL, each after a few of the 15 pairs.
    for (signal, name) in [(libc_sigterm(), "term"), (9, "kill")] {
        let out = d.join(format!("out-{name}"));
        let journal = d.join(format!(".out-{name}.cqhb-similarity-journal"));
        let mut child = Command::new(env!("CARGO_BIN_EXE_cqhb"))
            .args(&args)
            .args(["--quiet", "--out"])
            .arg(&out)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let t0 = Instant::now();
        while journal_records(&journal) < 3 {
            assert!(
                t0.elapsed() < Duration::from_secs(120),
                "no pairs journaled"
            );
            if child.try_wait().unwrap().is_some() {
                panic!("the run ended before it could be killed");
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        let status = Command::new("kill")
            .args([&format!("-{signal}"), &child.id().to_string()])
            .status()
            .unwrap();
        assert!(status.success());
        let st = child.wait().unwrap();
        assert!(!st.success(), "{name}: {st:?}");
        if signal == 9 {
            assert_eq!(st.signal(), Some(9));
        }
        assert!(!out.exists(), "{name}: no output folder from a killed run");
        let done = journal_records(&journal);
        assert!((3..15).contains(&done), "{name}: {done} pairs journaled");
        let mut v: Vec<&str> = args.iter().map(String::as_str).collect();
        v.extend(["--out", s(&out)]);
        let r = cqhb(&v);
        assert_eq!(r.code, 0, "{}", r.stderr);
        assert!(
            r.stderr.contains("resuming from") && r.stderr.contains("of 15 pairs already done"),
            "{}",
            r.stderr
        );
        assert_same_matrix(&out, &clean);
        assert!(
            !journal.exists(),
            "{name}: the journal goes with the commit"
        );
        let hidden: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .filter(|n| n.starts_with('.'))
            .collect();
        assert!(hidden.is_empty(), "{name}: {hidden:?}");
    }
    // A journal of another run (other parameters) is discarded with a note.
    let out = d.join("out-other");
    let journal = d.join(".out-other.cqhb-similarity-journal");
    std::fs::write(
        &journal,
        [b"CQHB-JOURNAL v1\0".as_slice(), &[0u8; 32]].concat(),
    )
    .unwrap();
    let r = run_with(&args, &["--out", s(&out), "--quiet"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.stderr.contains("starting afresh"), "{}", r.stderr);
    assert_same_matrix(&out, &clean);
    std::fs::remove_dir_all(&d).unwrap();
}

fn libc_sigterm() -> i32 {
    15
}

/// The shell lines of `manifest` between `# BEGIN {what}` and `# END
/// {what}`, unindented: what the container runs.
fn manifest_snippet(manifest: &str, what: &str) -> String {
    let text = std::fs::read_to_string(manifest).unwrap();
    let begin = format!("# BEGIN {what}");
    let end = format!("# END {what}");
    let lines: Vec<&str> = text
        .lines()
        .skip_while(|l| l.trim() != begin)
        .skip(1)
        .take_while(|l| l.trim() != end)
        .collect();
    assert!(!lines.is_empty(), "{manifest}: no {begin}");
    let indent = lines[0].len() - lines[0].trim_start().len();
    lines
        .iter()
        .map(|l| l.get(indent..).unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The manifests of docs/scaling run here as they would on a cluster: the
/// N shard commands as separate processes at once (the Slurm script with
/// SLURM_ARRAY_TASK_ID, the Indexed Job's command with
/// JOB_COMPLETION_INDEX), then the merge; both merges give the bytes of a
/// single run.
#[cfg(unix)]
#[test]
fn the_scaling_manifests_run_as_separate_processes_and_merge_to_a_single_run() {
    let data = data_or_skip!();
    let d = tmp_dir("sim-manifests");
    let args = tosca_args(&data);
    let single = d.join("single");
    let r = run_with(&args, &["--out", s(&single)]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    // The lists the manifests read: meshes, landmarks.
    let n = args.iter().position(|a| a == "--landmarks").unwrap();
    let meshes = d.join("meshes.txt");
    std::fs::write(&meshes, args[1..n].join("\n") + "\n").unwrap();
    let landmarks = d.join("landmarks.txt");
    std::fs::write(&landmarks, args[n + 1..n + 6].join("\n") + "\n").unwrap();
    let docs = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/scaling");
    let bin_dir = Path::new(env!("CARGO_BIN_EXE_cqhb")).parent().unwrap();
    let path = format!(
        "{}:{}",
        bin_dir.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    const N: usize = 3;
    let run_all = |what: &str, commands: Vec<Command>| {
        run_at_once(
            what,
            commands
                .into_iter()
                .map(|mut c| {
                    c.env("PATH", &path);
                    c
                })
                .collect(),
        );
    };
    // Slurm: the array's tasks, then the merge job.
    let work = d.join("slurm");
    let tasks = (0..N)
        .map(|i| {
            let mut c = Command::new("bash");
            c.arg(format!("{docs}/slurm-similarity.sbatch"))
                .env("SLURM_ARRAY_TASK_ID", i.to_string())
                .env("SLURM_ARRAY_TASK_COUNT", N.to_string())
                .env("MESHES", &meshes)
                .env("LANDMARKS", &landmarks)
                .env("ARGS", "--landmarks-one-based")
                .env("WORK", &work);
            c
        })
        .collect();
    run_all("slurm task", tasks);
    let mut merge = Command::new("bash");
    merge
        .arg(format!("{docs}/slurm-merge.sbatch"))
        .env("SHARDS", N.to_string())
        .env("WORK", &work);
    run_all("slurm merge", vec![merge]);
    assert_same_matrix(&work.join("result"), &single);
    // Kubernetes: the Indexed Job's pods, then the merge Job.
    let work = d.join("k8s");
    std::fs::create_dir_all(&work).unwrap();
    let shard_cmd = manifest_snippet(
        &format!("{docs}/similarity-indexed-job.yaml"),
        "shard command",
    );
    let lm: Vec<&str> = args[n..n + 6].iter().map(String::as_str).collect();
    let pods = (0..N)
        .map(|i| {
            let mut c = Command::new("sh");
            c.args(["-c", &shard_cmd])
                .env("JOB_COMPLETION_INDEX", i.to_string())
                .env("SHARDS", N.to_string())
                .env("MESHES", &meshes)
                .env("ARGS", format!("{} --landmarks-one-based", lm.join(" ")))
                .env("WORK", &work);
            c
        })
        .collect();
    run_all("indexed job pod", pods);
    let merge_cmd = manifest_snippet(
        &format!("{docs}/similarity-merge-job.yaml"),
        "merge command",
    );
    let mut merge = Command::new("sh");
    merge
        .args(["-c", &merge_cmd])
        .env("SHARDS", N.to_string())
        .env("WORK", &work);
    run_all("merge job", vec![merge]);
    assert_same_matrix(&work.join("result"), &single);
    std::fs::remove_dir_all(&d).unwrap();
}

/// An optimization stopped by its budget is counted in `similarity.json`
/// and said on stderr, even with `--quiet`.
#[test]
fn unconverged_couplings_are_counted_and_warned_about() {
    let data = data_or_skip!();
    let out = tmp_dir("similarity-unconverged").join("out");
    let r = run_with(
        &tosca_args(&data),
        &["--max-iterations", "1", "--out", s(&out)],
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(
        r.stderr
            .contains("of 10 pairs stopped on its iteration budget"),
        "{}",
        r.stderr
    );
    let json: serde_json::Value =
        serde_json::from_slice(&bytes(&out.join("similarity.json"))).unwrap();
    assert_eq!(json["optimizations"]["runs"], 10);
    let unconverged = json["unconverged_pairs"].as_array().unwrap().len();
    assert!(unconverged > 0);
    assert_eq!(
        json["optimizations"]["pairs_with_an_unconverged_run"],
        unconverged
    );
}
