//! Test support: where the real shape data lives, and what it holds.
//!
//! The meshes of the benchmarks the paper used live *beside* the repository,
//! in `../shared/data` (never copied into it). [`data_dir`] finds them:
//!
//! 1. `$CQHB_DATA`, when set (it must then exist: a wrong path is a loud
//!    failure, not a silent skip);
//! 2. otherwise `<workspace>/../shared/data`, when it exists;
//! 3. otherwise `None`, and tests skip with a printed message
//!    ([`data_or_skip!`]).
//!
//! A skip must never hide a missing input where the input is promised: with
//! `CQHB_REQUIRE_DATA=1` ([`REQUIRE_DATA_ENV`], set by CI) every real-data
//! test *fails* instead of skipping when the data folder or one of its files
//! is absent, and with `CQHB_REQUIRE_PYTHON=1` ([`REQUIRE_PYTHON_ENV`]) every
//! comparison with numpy or scipy fails when `python3` cannot import them.
//! Tests route every skip through [`skip`] (or the macros over it), so the
//! rule holds in one place.
//!
//! [`CATALOGUE`] lists every mesh there with its vertex and face counts, read
//! independently from the files' headers (`OFF`) or by counting `v`/`f`
//! lines (`OBJ`).
#![deny(missing_docs)]
#![allow(clippy::print_stderr)]

use std::path::PathBuf;

#[cfg(feature = "fuzz")]
pub mod fuzz;

/// Environment variable naming the data folder.
pub const DATA_ENV: &str = "CQHB_DATA";

/// Environment variable that turns every missing-data skip into a failure.
pub const REQUIRE_DATA_ENV: &str = "CQHB_REQUIRE_DATA";

/// Environment variable that turns every missing-numpy/scipy skip into a failure.
pub const REQUIRE_PYTHON_ENV: &str = "CQHB_REQUIRE_PYTHON";

/// What a test needs and may lack, for [`skip`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Need {
    /// The shared data folder or a file in it ([`REQUIRE_DATA_ENV`]).
    Data,
    /// `python3` with numpy or scipy ([`REQUIRE_PYTHON_ENV`]).
    Python,
}

/// Whether the environment variable `name` is set to something other than
/// empty or `0`.
pub fn required(name: &str) -> bool {
    std::env::var_os(name).is_some_and(|v| !v.is_empty() && v != "0")
}

/// Records that a test (or part of one) cannot run for want of `need`:
/// prints `skipping {what}: {why}` to stderr, or panics with that message
/// when the matching `CQHB_REQUIRE_*` variable is set.
///
/// # Panics
/// When the input is required (see the crate docs).
pub fn skip(need: Need, what: &str, why: &str) {
    let var = match need {
        Need::Data => REQUIRE_DATA_ENV,
        Need::Python => REQUIRE_PYTHON_ENV,
    };
    assert!(
        !required(var),
        "{what}: {why}, and {var} is set: required inputs must be present"
    );
    eprintln!("skipping {what}: {why}");
}

/// Whether `python3` imports every module of `modules` (e.g. `["numpy"]`);
/// when it does not, [`skip`]s `what` (a failure under
/// `CQHB_REQUIRE_PYTHON=1`) and returns `false`.
///
/// # Panics
/// When python is required and missing (see [`skip`]).
pub fn python_or_skip(modules: &[&str], what: &str) -> bool {
    let ok = std::process::Command::new("python3")
        .args(["-c", &format!("import {}", modules.join(", "))])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        skip(
            Need::Python,
            what,
            &format!("python3 with {} is not available", modules.join(" and ")),
        );
    }
    ok
}

/// The shared data folder, if there is one (see the crate docs).
///
/// # Panics
/// If `$CQHB_DATA` is set to a path that is not a folder.
pub fn data_dir() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os(DATA_ENV) {
        let p = PathBuf::from(p);
        assert!(p.is_dir(), "{DATA_ENV}={} is not a folder", p.display());
        return Some(p);
    }
    let default = workspace_root().join("../shared/data");
    default.is_dir().then_some(default)
}

/// The root of this workspace (the folder of the top `Cargo.toml`).
pub fn workspace_root() -> PathBuf {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    std::fs::canonicalize(&root).unwrap_or(root)
}

/// The workspace's `fixtures/` folder.
pub fn fixtures_dir() -> PathBuf {
    workspace_root().join("fixtures")
}

/// The data folder, or `return` from the calling test after printing that it
/// skips (a failure under `CQHB_REQUIRE_DATA=1`, see [`skip`]).
#[macro_export]
macro_rules! data_or_skip {
    () => {
        match $crate::data_dir() {
            Some(d) => d,
            None => {
                $crate::skip(
                    $crate::Need::Data,
                    module_path!(),
                    &format!(
                        "no shared data (set {} or put it at ../shared/data)",
                        $crate::DATA_ENV
                    ),
                );
                return;
            }
        }
    };
}

/// `data.join(rel)` when that file exists; otherwise [`skip`]s (a failure
/// under `CQHB_REQUIRE_DATA=1`) and returns `None`.
///
/// # Panics
/// When data is required and the file is missing.
pub fn data_file(data: &std::path::Path, rel: &str) -> Option<PathBuf> {
    let path = data.join(rel);
    if path.exists() {
        Some(path)
    } else {
        skip(Need::Data, rel, "not in the data folder");
        None
    }
}

/// Every mesh of the shared data: path relative to the data folder, vertex count, face count.
pub const CATALOGUE: &[(&str, usize, usize)] = &[
    ("cat-lion/cat-01.obj", 7207, 14410),
    ("cat-lion/cat-02.obj", 7207, 14410),
    ("cat-lion/cat-03.obj", 7207, 14410),
    ("cat-lion/cat-04.obj", 7207, 14410),
    ("cat-lion/cat-05.obj", 7207, 14410),
    ("cat-lion/cat-06.obj", 7207, 14410),
    ("cat-lion/cat-07.obj", 7207, 14410),
    ("cat-lion/cat-08.obj", 7207, 14410),
    ("cat-lion/cat-09.obj", 7207, 14410),
    ("cat-lion/cat-reference.obj", 7207, 14410),
    ("cat-lion/lion-01.obj", 5000, 9996),
    ("cat-lion/lion-02.obj", 5000, 9996),
    ("cat-lion/lion-03.obj", 5000, 9996),
    ("cat-lion/lion-04.obj", 5000, 9996),
    ("cat-lion/lion-05.obj", 5000, 9996),
    ("cat-lion/lion-06.obj", 5000, 9996),
    ("cat-lion/lion-07.obj", 5000, 9996),
    ("cat-lion/lion-08.obj", 5000, 9996),
    ("cat-lion/lion-09.obj", 5000, 9996),
    ("cat-lion/lion-reference.obj", 5000, 9996),
    ("horse-camel/camel-reference.obj", 21887, 43814),
    ("horse-camel/horse-01.obj", 8431, 16843),
    ("horse-camel/horse-02.obj", 8431, 16843),
    ("horse-camel/horse-03.obj", 8431, 16843),
    ("horse-camel/horse-04.obj", 8431, 16843),
    ("horse-camel/horse-05.obj", 8431, 16843),
    ("horse-camel/horse-06.obj", 8431, 16843),
    ("horse-camel/horse-07.obj", 8431, 16843),
    ("horse-camel/horse-08.obj", 8431, 16843),
    ("horse-camel/horse-09.obj", 8431, 16843),
    ("horse-camel/horse-10.obj", 8431, 16843),
    ("horse-camel/horse-reference.obj", 8431, 16843),
    ("misc/armadillo.obj", 43243, 86482),
    ("misc/bunny.off", 3485, 6966),
    ("misc/camel_b.obj", 2032, 3576),
    ("misc/decimated-knight.off", 502, 1000),
    ("misc/fertility.off", 4494, 9000),
    ("tosca-iso/cat0.off", 5000, 9996),
    ("tosca-iso/cat1.off", 5000, 9996),
    ("tosca-iso/cat2.off", 5000, 9996),
    ("tosca-iso/cat3.off", 5000, 9996),
    ("tosca-iso/centaur0.off", 5000, 9996),
    ("tosca-iso/centaur1.off", 4999, 9994),
    ("tosca-iso/centaur2.off", 5001, 9998),
    ("tosca-iso/centaur3.off", 5000, 9996),
    ("tosca-iso/david0.off", 5000, 9996),
    ("tosca-iso/david1.off", 5000, 9996),
    ("tosca-iso/david10.off", 5000, 9996),
    ("tosca-iso/david6.off", 5000, 9996),
    ("tosca-iso/dog0.off", 5000, 9996),
    ("tosca-iso/dog1.off", 5000, 9996),
    ("tosca-iso/dog2.off", 5000, 9996),
    ("tosca-iso/dog3.off", 5000, 9996),
    ("tosca-iso/horse0.off", 5000, 9996),
    ("tosca-iso/horse5.off", 5000, 9996),
    ("tosca-iso/horse6.off", 5000, 9996),
    ("tosca-iso/horse7.off", 5000, 9996),
    ("tosca-iso/michael0.off", 5000, 9996),
    ("tosca-iso/michael1.off", 5000, 9996),
    ("tosca-iso/michael2.off", 5000, 9996),
    ("tosca-iso/michael3.off", 5000, 9996),
    ("tosca-iso/victoria0.off", 5000, 9996),
    ("tosca-iso/victoria1.off", 5000, 9996),
    ("tosca-iso/victoria2.off", 5000, 9996),
    ("tosca-iso/victoria4.off", 5000, 9996),
    ("tosca-iso/wolf0.off", 4344, 8684),
    ("tosca-iso/wolf1.off", 4344, 8684),
    ("tosca-iso/wolf2.off", 4344, 8684),
    ("tosca-noniso/8_gorilla_01.off", 5000, 9996),
    ("tosca-noniso/8_gorilla_02.off", 5000, 9996),
    ("tosca-noniso/8_gorilla_03.off", 5000, 9996),
    ("tosca-noniso/8_gorilla_04.off", 5000, 9996),
    ("tosca-noniso/8_gorilla_05.off", 5000, 9996),
    ("tosca-noniso/8_man_01.off", 5000, 9996),
    ("tosca-noniso/8_man_02.off", 5000, 9996),
    ("tosca-noniso/8_man_03.off", 5000, 9996),
    ("tosca-noniso/8_man_04.off", 5000, 9996),
    ("tosca-noniso/8_man_05.off", 5000, 9996),
    ("tosca-noniso/8_man_06.off", 5000, 9996),
    ("tosca-noniso/8_man_07.off", 5000, 9996),
];

/// Correspondence files of the shared data, for tests.
pub mod corres {
    /// `cat-lion/landmarks-20.txt`: 20 rows `cat lion`, 0-based.
    pub const CAT_LION_LANDMARKS: &str = "cat-lion/landmarks-20.txt";
    /// `cat-lion/markers-55.txt`: 55 rows `cat lion`, 0-based.
    pub const CAT_LION_MARKERS: &str = "cat-lion/markers-55.txt";
    /// `cat-lion/lion2cat.txt`: line i (lion vertex) holds a cat vertex, 0-based.
    pub const LION_TO_CAT: &str = "cat-lion/lion2cat.txt";
    /// `horse-camel/markers-124.txt`: 124 rows `horse camel`, 0-based.
    pub const HORSE_CAMEL_MARKERS: &str = "horse-camel/markers-124.txt";
}
