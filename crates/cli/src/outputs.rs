//! Output paths checked before any work: a run that would fail to write its
//! results fails at once, naming the path (exit 2), instead of after the
//! computation.
//!
//! A folder output (`--out DIR`) must be a folder or not exist yet, below an
//! existing folder that it can be created in. A file output (a mesh, a PNG,
//! a JSON report) must not be a folder, its folder must exist, and a mesh
//! file needs an extension naming a format.
//!
//! The folders themselves are written all-or-nothing by
//! [`Staging`](crate::staging::Staging).

use std::path::Path;

use anyhow::Result;

use crate::args::Command;
use crate::input_error;

/// Checks every output path of `command`.
pub fn check(command: &Command) -> Result<()> {
    match command {
        Command::Laplacian(a) => folder("--out", &a.out),
        Command::Eigs(a) => folder("--out", &a.out),
        Command::Couple(a) => folder("--out", &a.out),
        Command::Demo(a) => folder("--out", &a.out),
        Command::Match(a) => folder("--out", &a.out),
        Command::Edit(a) => folder("--out", &a.out),
        Command::Similarity(a) => {
            folder("--out", &a.out)?;
            a.cache.as_deref().map_or(Ok(()), |c| folder("--cache", c))
        }
        Command::PoseTransfer(a) => mesh_file("--out", &a.out),
        Command::Render(a) => png_file("--out", &a.out),
        Command::Eval(a) => a.json.as_deref().map_or(Ok(()), |p| file("--json", p)),
        // --to names the format whatever the extension
        Command::Convert(a) if a.to.is_some() => file("output", &a.output),
        Command::Convert(a) => mesh_file("output", &a.output),
        Command::Generate(a) => mesh_file("output", a.shape.out()),
        Command::Info(_) => Ok(()),
    }
}

/// `path` is a folder, or can be created as one.
fn folder(flag: &str, path: &Path) -> Result<()> {
    if path.exists() {
        return if path.is_dir() {
            Ok(())
        } else {
            Err(input_error!(
                "{flag} {}: exists and is not a folder",
                path.display()
            ))
        };
    }
    // The nearest existing ancestor must be a folder for create_dir_all.
    let mut ancestor = path.parent();
    while let Some(a) = ancestor {
        if a.as_os_str().is_empty() || a.exists() {
            break;
        }
        ancestor = a.parent();
    }
    match ancestor {
        Some(a) if !a.as_os_str().is_empty() && !a.is_dir() => Err(input_error!(
            "{flag} {}: cannot create it, {} is not a folder",
            path.display(),
            a.display()
        )),
        _ => Ok(()),
    }
}

/// `path` can be written as a file: not a folder, in an existing folder.
fn file(flag: &str, path: &Path) -> Result<()> {
    if path.is_dir() {
        return Err(input_error!("{flag} {}: is a folder", path.display()));
    }
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() && !p.is_dir() => Err(input_error!(
            "{flag} {}: the folder {} does not exist",
            path.display(),
            p.display()
        )),
        _ => Ok(()),
    }
}

/// [`file()`], and the extension is `.png` (what `render` writes): a PNG
/// under another name would be read as that format by other tools.
fn png_file(flag: &str, path: &Path) -> Result<()> {
    file(flag, path)?;
    let png = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !png {
        return Err(input_error!(
            "{flag} {}: render writes PNG; name the file .png",
            path.display()
        ));
    }
    Ok(())
}

/// [`file()`], and the extension names a mesh format.
fn mesh_file(flag: &str, path: &Path) -> Result<()> {
    file(flag, path)?;
    if cqhb_mesh::Format::from_path(path).is_none() {
        return Err(input_error!(
            "{flag} {}: unknown mesh format (use .off, .obj, .ply, .stl, .gltf or .glb)",
            path.display()
        ));
    }
    Ok(())
}
