//! All-or-nothing output folders: a command writes every file of `--out DIR`
//! into a private staging folder, and only a complete result is moved into
//! place, so that an interrupted or failed run leaves either the previous
//! complete result or nothing new.
//!
//! # Where the staging folder is
//! - `DIR` does not exist yet: a hidden sibling, `.NAME.cqhb-staging-PID-N`
//!   in the parent of `DIR` (missing ancestors are created, and removed again
//!   if nothing is committed). The commit is one `rename` of the staging
//!   folder to `DIR`: atomic, since both are in the same folder and so on the
//!   same filesystem. Should `DIR` appear meanwhile, the commit falls back to
//!   the reused-folder case.
//! - `DIR` exists (a reused folder, which may hold the user's own files, so
//!   it is never replaced as a whole): `DIR/.cqhb-staging-PID-N`, inside
//!   `DIR` rather than beside it, so that the renames never cross a
//!   filesystem (`DIR` may be a mount point) and a writable `DIR` in a
//!   read-only parent keeps working. The commit, in this order: removes the
//!   command's reports (its [`Layout::manifests`], e.g. `eigs.json`) from
//!   `DIR`, removes the files of the command's [`Layout`] that this run does
//!   not write (a `coupled_2.npy` of an earlier run on three meshes),
//!   renames each staged data file into `DIR`, then the reports last. A
//!   report in `DIR` therefore always describes the data files beside it.
//!   A staged file that would replace a folder of the same name fails the
//!   commit before anything changes.
//!
//! # Interrupts
//! Nothing is staged before the computation ends: each command creates its
//! staging folder just before writing. On an error or an early return the
//! staging folder is removed when the [`Staging`] is dropped. On Unix, SIGINT
//! and SIGTERM are caught by a thread that waits for a commit under way to
//! finish, removes the staging folders, then ends the process as the default
//! action of the signal does (see `signal_hook::low_level`), so those
//! signals leave either the previous result or the new one, and no staging
//! folder. (A consequence: a SIGINT that the parent shell set to be ignored,
//! as `sh` does for `cmd &`, is no longer ignored once a command stages.)
//!
//! A process killed outright (SIGKILL, a crash) leaves its
//! staging folder, hidden and named for what it is, never under a name any
//! reader looks for; a fresh `DIR` stays absent. The next run on the same
//! `DIR` removes such folders whose process is gone: on Linux, whose PID has
//! no `/proc/PID`; where there is no `/proc`, every staging folder of `DIR`
//! but this process's own (two runs writing one folder at once already
//! conflict; the other then fails to commit, naming the path, rather than
//! mixing results). Only a kill during the renames of a reused-folder commit
//! (microseconds) leaves `DIR` without the command's report: readers should
//! take a folder without its report as holding no result. Durability
//! across a power cut is not addressed: the files are synced, the renames
//! and folders are not.

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, MutexGuard, PoisonError};

use anyhow::{Context, Result};

/// The files a command writes into its output folder.
#[derive(Debug, Clone, Copy)]
pub struct Layout {
    /// The reports that describe the other files (e.g. `eigs.json`): removed
    /// first from a reused folder and moved into place last, in this order.
    pub manifests: &'static [&'static str],
    /// Every other file the command may write, as patterns in which `#`
    /// stands for one or more decimal digits (`coupled_#.npy`).
    pub files: &'static [&'static str],
}

impl Layout {
    /// Whether a file named `name` is the command's.
    fn owns(&self, name: &str) -> bool {
        self.manifests.contains(&name) || self.files.iter().any(|p| matches(p, name))
    }
}

/// Whether `name` matches `pattern` (`#`: one or more digits, which take as
/// many digits as there are).
fn matches(pattern: &str, name: &str) -> bool {
    match pattern.split_once('#') {
        None => pattern == name,
        Some((head, tail)) => name.strip_prefix(head).is_some_and(|rest| {
            let digits = rest.bytes().take_while(u8::is_ascii_digit).count();
            digits > 0 && matches(tail, &rest[digits..])
        }),
    }
}

/// A staging folder of this process, for the signal thread to remove.
#[derive(Debug)]
struct Live {
    path: PathBuf,
    /// Ancestors of the output folder created for the staging folder,
    /// deepest first.
    created: Vec<PathBuf>,
}

/// The staging folders of this process. Held for the whole of a commit, so
/// that the signal thread, which takes it too, never ends the process
/// halfway through one.
static LIVE: Mutex<Vec<Live>> = Mutex::new(Vec::new());

/// Distinguishes the staging folders of one process.
static NEXT: AtomicUsize = AtomicUsize::new(0);

fn live() -> MutexGuard<'static, Vec<Live>> {
    LIVE.lock().unwrap_or_else(PoisonError::into_inner)
}

/// The marker in the name of every staging folder.
const MARKER: &str = "cqhb-staging-";

/// An output folder being written: write into [`Staging::path`], then
/// [`Staging::commit`]. Dropped without a commit, it removes what it
/// staged.
#[derive(Debug)]
pub struct Staging {
    /// The output folder, as given.
    target: PathBuf,
    /// The staging folder.
    path: PathBuf,
    /// Whether the staging folder is inside `target` (which existed).
    inside: bool,
    layout: Layout,
    committed: bool,
}

impl Staging {
    /// Creates the staging folder of the output folder `dir` (see the
    /// [module docs](self)), after removing stale ones of earlier runs.
    ///
    /// # Errors
    /// When a missing ancestor of `dir` or the staging folder cannot be
    /// created, naming the path.
    pub fn new(dir: &Path, layout: Layout) -> Result<Self> {
        #[cfg(unix)]
        signals::install();
        let mut live = live();
        let sibling = sibling_prefix(dir);
        let parent = parent_of(dir);
        if let Some(prefix) = &sibling {
            remove_stale(&parent, prefix, &live);
        }
        let inside = dir.is_dir();
        let (folder, prefix, created) = if inside {
            let prefix = format!(".{MARKER}");
            remove_stale(dir, &prefix, &live);
            (dir.to_path_buf(), prefix, Vec::new())
        } else {
            let prefix = sibling
                .ok_or_else(|| crate::input_error!("--out {}: not a folder name", dir.display()))?;
            let created = create_ancestors(&parent)?;
            (parent, prefix, created)
        };
        let name = format!(
            "{prefix}{}-{}",
            std::process::id(),
            NEXT.fetch_add(1, Ordering::Relaxed)
        );
        let path = folder.join(name);
        if let Err(source) = std::fs::create_dir(&path) {
            remove_created(&created);
            return Err(io_error(&path, source));
        }
        live.push(Live {
            path: path.clone(),
            created,
        });
        Ok(Staging {
            target: dir.to_path_buf(),
            path,
            inside,
            layout,
            committed: false,
        })
    }

    /// The folder to write the files into.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Moves the staged files into the output folder (see the
    /// [module docs](self)).
    ///
    /// # Errors
    /// When a staged file would replace a folder of the same name in a
    /// reused output folder (found before any change), or a file cannot be
    /// removed or renamed, naming it; the staging folder is then removed,
    /// and in the second case a reused output folder may be left without
    /// the command's report.
    pub fn commit(mut self) -> Result<()> {
        let mut live = live();
        let result = if self.inside {
            self.merge()
        } else {
            match std::fs::rename(&self.path, &self.target) {
                Ok(()) => Ok(()),
                // The output folder appeared meanwhile (and is not empty).
                Err(_) if self.target.is_dir() => self.merge(),
                Err(source) => Err(io_error(&self.target, source)),
            }
        };
        if result.is_ok() {
            self.committed = true;
            live.retain(|l| l.path != self.path);
        }
        // Before the drop of `self`, which takes the lock on a failure.
        drop(live);
        result
    }

    /// The commit into an existing output folder.
    fn merge(&self) -> Result<()> {
        let mut staged = Vec::new();
        for entry in read_dir(&self.path)? {
            let entry = entry.map_err(|e| io_error(&self.path, e))?;
            staged.push(entry.file_name());
        }
        staged.sort();
        let is_manifest =
            |name: &OsString| self.layout.manifests.iter().any(|m| name.as_os_str() == *m);
        debug_assert!(
            staged
                .iter()
                .all(|n| n.to_str().is_some_and(|n| self.layout.owns(n))),
            "a staged file is missing from the layout: {staged:?}"
        );
        // Everything is listed first, so that the time without a report
        // (from its removal to the new one's rename) is only that of the
        // removals and renames.
        let mut stale = Vec::new();
        for entry in read_dir(&self.target)? {
            let entry = entry.map_err(|e| io_error(&self.target, e))?;
            let name = entry.file_name();
            let owned = name.to_str().is_some_and(|n| self.layout.owns(n));
            let manifest = is_manifest(&name);
            let is_file = entry.file_type().is_ok_and(|t| t.is_file());
            if staged.contains(&name) && entry.file_type().is_ok_and(|t| t.is_dir()) {
                // Found before anything changes: the previous result stays.
                return Err(crate::input_error!(
                    "{}: is a folder, cannot replace it by a file",
                    entry.path().display()
                ));
            }
            if owned && !manifest && !staged.contains(&name) && is_file {
                stale.push(entry.path());
            }
        }
        let (manifests, data): (Vec<&OsString>, Vec<&OsString>) =
            staged.iter().partition(|n| is_manifest(n));
        for m in self.layout.manifests {
            remove_file(&self.target.join(m))?;
        }
        for path in &stale {
            remove_file(path)?;
        }
        for name in data {
            rename(&self.path.join(name), &self.target.join(name))?;
        }
        for m in self.layout.manifests {
            if let Some(name) = manifests.iter().find(|n| n.as_os_str() == *m) {
                rename(&self.path.join(name), &self.target.join(name))?;
            }
        }
        std::fs::remove_dir(&self.path).map_err(|e| io_error(&self.path, e))
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if self.committed {
            return;
        }
        let mut live = live();
        if let Some(i) = live.iter().position(|l| l.path == self.path) {
            let l = live.swap_remove(i);
            remove_live(&l);
        }
    }
}

/// The parent folder of `dir` (`.` for a bare name).
fn parent_of(dir: &Path) -> PathBuf {
    match dir.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// `.NAME.cqhb-staging-`, the prefix of the staging folders beside `dir`,
/// when `dir` ends in a name.
fn sibling_prefix(dir: &Path) -> Option<String> {
    let name = dir.file_name()?.to_str()?;
    Some(format!(".{name}.{MARKER}"))
}

/// Creates `folder` and its missing ancestors; returns those created,
/// deepest first.
fn create_ancestors(folder: &Path) -> Result<Vec<PathBuf>> {
    let mut missing = Vec::new();
    let mut a = Some(folder);
    while let Some(p) = a {
        if p.as_os_str().is_empty() || p.exists() {
            break;
        }
        missing.push(p.to_path_buf());
        a = p.parent();
    }
    for (i, p) in missing.iter().enumerate().rev() {
        match std::fs::create_dir(p) {
            Ok(()) => {}
            // Created meanwhile by someone else: not ours to remove.
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && p.is_dir() => {
                missing.truncate(i);
                break;
            }
            Err(source) => {
                remove_created(&missing[i + 1..]);
                return Err(io_error(p, source));
            }
        }
    }
    Ok(missing)
}

/// Removes the (empty) folders `created`, deepest first; best effort.
fn remove_created(created: &[PathBuf]) {
    for p in created {
        if std::fs::remove_dir(p).is_err() {
            break;
        }
    }
}

/// Removes a staging folder and the ancestors created for it; best effort
/// (a retry covers a file being created in it meanwhile by another thread).
fn remove_live(l: &Live) {
    for _ in 0..3 {
        match std::fs::remove_dir_all(&l.path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => continue,
            _ => break,
        }
    }
    remove_created(&l.created);
}

/// Removes the staging folders in `folder` named `PREFIX PID-N` whose
/// process is gone and that are not this process's; best effort.
fn remove_stale(folder: &Path, prefix: &str, live: &[Live]) {
    let Ok(entries) = std::fs::read_dir(folder) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(rest) = name.to_str().and_then(|n| n.strip_prefix(prefix)) else {
            continue;
        };
        let Some(pid) = rest.split('-').next().and_then(|p| p.parse::<u32>().ok()) else {
            continue;
        };
        let path = entry.path();
        let ours = live.iter().any(|l| l.path == path);
        let is_dir = entry.file_type().is_ok_and(|t| t.is_dir());
        if is_dir && !ours && !alive(pid) {
            let _ = std::fs::remove_dir_all(&path);
        }
    }
}

/// Whether process `pid` is running: `/proc/PID` where there is a `/proc`;
/// elsewhere, only this process counts as running.
fn alive(pid: u32) -> bool {
    if pid == std::process::id() {
        // An earlier process with this PID left it, or a staging folder of
        // this process that is not live any more: stale either way.
        return false;
    }
    Path::new("/proc/self").exists() && Path::new("/proc").join(pid.to_string()).exists()
}

fn read_dir(dir: &Path) -> Result<std::fs::ReadDir> {
    std::fs::read_dir(dir).map_err(|e| io_error(dir, e))
}

/// Removes the file `path` if it exists.
fn remove_file(path: &Path) -> Result<()> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(io_error(path, e)),
        _ => Ok(()),
    }
}

fn rename(from: &Path, to: &Path) -> Result<()> {
    std::fs::rename(from, to)
        .map_err(|e| io_error(to, e))
        .with_context(|| format!("cannot move {} into place", from.display()))
}

/// An I/O error naming `path`, of the kind every failed write of the CLI
/// reports (exit code 2).
fn io_error(path: &Path, source: std::io::Error) -> anyhow::Error {
    cqhb_mesh::Error::Io {
        path: path.to_path_buf(),
        source,
    }
    .into()
}

/// SIGINT and SIGTERM: remove the staging folders, then end as the signal's
/// default action does.
#[cfg(unix)]
mod signals {
    use signal_hook::consts::{SIGINT, SIGTERM};
    use signal_hook::iterator::Signals;

    /// Starts the signal thread, once.
    pub fn install() {
        static ONCE: std::sync::Once = std::sync::Once::new();
        ONCE.call_once(|| {
            // Without the thread, the signals keep their default action:
            // what is staged then stays, to be removed by the next run.
            let Ok(mut signals) = Signals::new([SIGINT, SIGTERM]) else {
                return;
            };
            let _ = std::thread::Builder::new()
                .name("cqhb-signals".into())
                .spawn(move || {
                    if let Some(signal) = signals.forever().next() {
                        // Waits for a commit under way; holding the lock
                        // until the end, no commit starts after this.
                        let live = super::live();
                        for l in live.iter() {
                            super::remove_live(l);
                        }
                        let _ = signal_hook::low_level::emulate_default_handler(signal);
                        std::process::exit(128 + signal);
                    }
                });
        });
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    const LAYOUT: Layout = Layout {
        manifests: &["report.json"],
        files: &["data.npy", "part_#.npy"],
    };

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("cqhb-staging-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    /// The names in `dir`, sorted.
    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        v.sort();
        v
    }

    fn stage(dir: &Path, files: &[(&str, &str)]) -> Staging {
        let s = Staging::new(dir, LAYOUT).unwrap();
        for (name, text) in files {
            std::fs::write(s.path().join(name), text).unwrap();
        }
        s
    }

    #[test]
    fn patterns() {
        assert!(matches("part_#.npy", "part_0.npy"));
        assert!(matches("part_#.npy", "part_12.npy"));
        assert!(!matches("part_#.npy", "part_.npy"));
        assert!(!matches("part_#.npy", "part_1a.npy"));
        assert!(matches("c_#_f#.glb", "c_1_f23.glb"));
        assert!(!matches("c_#_f#.glb", "c_1_f.glb"));
        assert!(matches("data.npy", "data.npy"));
        assert!(!matches("data.npy", "data.npy.bak"));
    }

    #[test]
    fn a_fresh_folder_appears_whole_at_the_commit() {
        let root = scratch("fresh");
        let dir = root.join("a/b/out");
        let s = stage(&dir, &[("data.npy", "1"), ("report.json", "{}")]);
        assert!(s.path().starts_with(root.join("a/b")), "{:?}", s.path());
        assert!(!dir.exists());
        s.commit().unwrap();
        assert_eq!(names(&dir), ["data.npy", "report.json"]);
        assert_eq!(names(&root.join("a/b")), ["out"]);
        std::fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn a_reused_folder_keeps_the_users_files_and_loses_stale_ones() {
        let root = scratch("reused");
        let dir = root.join("out");
        stage(&dir, &[("part_0.npy", "old"), ("part_1.npy", "old")])
            .commit()
            .unwrap();
        std::fs::write(dir.join("notes.txt"), "mine").unwrap();
        std::fs::write(dir.join("report.json"), "old").unwrap();
        std::fs::create_dir(dir.join("part_7.npy")).unwrap();
        let s = stage(&dir, &[("part_0.npy", "new"), ("report.json", "new")]);
        assert!(s.path().starts_with(&dir), "{:?}", s.path());
        s.commit().unwrap();
        // part_1.npy of the earlier run is gone; the user's file and folder stay.
        assert_eq!(
            names(&dir),
            ["notes.txt", "part_0.npy", "part_7.npy", "report.json"]
        );
        for (f, text) in [
            ("notes.txt", "mine"),
            ("part_0.npy", "new"),
            ("report.json", "new"),
        ] {
            assert_eq!(std::fs::read_to_string(dir.join(f)).unwrap(), text, "{f}");
        }
        std::fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn an_error_leaves_nothing_new() {
        let root = scratch("error");
        // A fresh folder: neither it nor the ancestors created stay.
        let dir = root.join("a/b/out");
        let failing = || -> Result<()> {
            let s = stage(&dir, &[("data.npy", "1")]);
            std::fs::write(s.path().join("report.json"), "{}")?;
            anyhow::bail!("the run fails before its commit");
        };
        assert!(failing().is_err());
        assert_eq!(names(&root), Vec::<String>::new());
        // A reused folder keeps its complete earlier result.
        let dir = root.join("out");
        stage(&dir, &[("data.npy", "old"), ("report.json", "old")])
            .commit()
            .unwrap();
        drop(stage(&dir, &[("data.npy", "new")]));
        assert_eq!(names(&dir), ["data.npy", "report.json"]);
        assert_eq!(
            std::fs::read_to_string(dir.join("data.npy")).unwrap(),
            "old"
        );
        assert!(live().iter().all(|l| !l.path.starts_with(&root)));
        std::fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn a_failed_commit_names_the_file_and_changes_nothing() {
        let root = scratch("failed-commit");
        let dir = root.join("out");
        std::fs::create_dir_all(dir.join("data.npy/inside")).unwrap();
        std::fs::write(dir.join("part_3.npy"), "old").unwrap();
        std::fs::write(dir.join("report.json"), "old").unwrap();
        let e = stage(&dir, &[("data.npy", "new"), ("report.json", "new")])
            .commit()
            .unwrap_err();
        assert!(format!("{e:#}").contains("data.npy"), "{e:#}");
        // The earlier files stay as they were; no staging folder.
        assert_eq!(names(&dir), ["data.npy", "part_3.npy", "report.json"]);
        assert_eq!(
            std::fs::read_to_string(dir.join("report.json")).unwrap(),
            "old"
        );
        std::fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn stale_staging_folders_of_dead_processes_are_removed() {
        let root = scratch("stale");
        // PID 0 is never a process that wrote a folder; a live PID's stays.
        let dead = [
            root.join(".out.cqhb-staging-0-0"),
            root.join("out/.cqhb-staging-0-3"),
        ];
        let other = std::process::Command::new("sleep").arg("30").spawn().ok();
        let kept = other
            .as_ref()
            .map(|c| root.join(format!(".out.cqhb-staging-{}-0", c.id())));
        for d in dead.iter().chain(&kept) {
            std::fs::create_dir_all(d).unwrap();
            std::fs::write(d.join("data.npy"), "partial").unwrap();
        }
        stage(&root.join("out"), &[("data.npy", "1")])
            .commit()
            .unwrap();
        for d in &dead {
            assert!(!d.exists(), "{}", d.display());
        }
        assert_eq!(names(&root.join("out")), ["data.npy"]);
        if let (Some(mut c), Some(k)) = (other, kept) {
            if Path::new("/proc/self").exists() {
                assert!(k.exists(), "{}", k.display());
            }
            c.kill().unwrap();
            c.wait().unwrap();
        }
        std::fs::remove_dir_all(&root).unwrap();
    }
}
