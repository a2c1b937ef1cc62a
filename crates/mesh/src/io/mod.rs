//! Reading and writing meshes: OFF, OBJ, PLY, STL, glTF 2.0 and GLB.
//!
//! Every reader parses a complete in-memory byte slice (`read(bytes)` in each
//! format module) and never panics, hangs or allocates more than a small
//! multiple of the input size, whatever the bytes: header counts are checked
//! against what the input could possibly hold before anything is reserved.
//! Errors are [`ParseError`]s naming the line (text formats) or byte offset
//! (binary formats).
//!
//! Every writer produces bytes in memory (`write(mesh, options)`);
//! [`write_path`] then stores them atomically: a temporary file beside the
//! target, flushed and renamed over it, so a failure never leaves a
//! half-written file behind.
//!
//! | format | reads | writes | positions stored as | colours |
//! |---|---|---|---|---|
//! | OFF | `OFF`, `COFF`, `NOFF`…; polygons fan-triangulated | `OFF`/`COFF` | shortest round-trip decimal (exact f64) | `COFF` RGBA bytes |
//! | OBJ | `v`, `f` (with `v/vt/vn`, negative indices); polygons fan-triangulated; other statements ignored | `v`, `f` | exact f64 | `v x y z r g b` |
//! | PLY | ascii, binary little/big endian; any property types; extra properties ignored | ascii or binary | `double` (exact f64) | `uchar red/green/blue` |
//! | STL | ascii and binary; identical corners welded | ascii or binary | `f32` (relative error ≤ 6e-8) | none |
//! | glTF / GLB | every triangle primitive of the default scene, node transforms applied | one mesh, one primitive | `f32` | `COLOR_0` (float RGB) |

pub mod gltf;
pub mod obj;
pub mod off;
pub mod ply;
pub mod stl;
pub(crate) mod text;

use std::path::{Path, PathBuf};

use crate::error::{Error, ParseError};
use crate::trimesh::TriMesh;

/// A mesh file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Format {
    /// Object File Format (Geomview / Princeton): `.off`.
    Off,
    /// Wavefront OBJ: `.obj`.
    Obj,
    /// Stanford polygon file: `.ply`.
    Ply,
    /// Stereolithography: `.stl`.
    Stl,
    /// glTF 2.0, JSON with embedded or external buffers: `.gltf`.
    Gltf,
    /// glTF 2.0 binary container: `.glb`.
    Glb,
}

impl Format {
    /// Every format, in a fixed order.
    pub const ALL: [Format; 6] = [
        Format::Off,
        Format::Obj,
        Format::Ply,
        Format::Stl,
        Format::Gltf,
        Format::Glb,
    ];

    /// The format named by a file's extension (case-insensitive), if any.
    pub fn from_path(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        Format::from_name(&ext)
    }

    /// The format with this name or extension (`"off"`, `"PLY"`, …).
    pub fn from_name(name: &str) -> Option<Format> {
        Format::ALL
            .into_iter()
            .find(|f| f.extension().eq_ignore_ascii_case(name))
    }

    /// The usual file extension, lower case, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Off => "off",
            Format::Obj => "obj",
            Format::Ply => "ply",
            Format::Stl => "stl",
            Format::Gltf => "gltf",
            Format::Glb => "glb",
        }
    }

    /// Whether positions survive a write/read cycle bit for bit.
    pub fn stores_f64(self) -> bool {
        matches!(self, Format::Off | Format::Obj | Format::Ply)
    }

    /// Whether the writer can store per-vertex colours.
    pub fn supports_colors(self) -> bool {
        !matches!(self, Format::Stl)
    }
}

impl std::fmt::Display for Format {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let name = match self {
            Format::Off => "OFF",
            Format::Obj => "OBJ",
            Format::Ply => "PLY",
            Format::Stl => "STL",
            Format::Gltf => "glTF",
            Format::Glb => "GLB",
        };
        f.write_str(name)
    }
}

/// Byte encoding of formats that have both a text and a binary form (PLY, STL).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Encoding {
    /// Human-readable text.
    Ascii,
    /// Binary, little endian (the default; the only binary STL there is).
    #[default]
    BinaryLittleEndian,
    /// Binary, big endian (PLY only; STL writes little endian).
    BinaryBigEndian,
}

/// Options for the writers. `WriteOptions::default()` writes geometry only,
/// binary little endian where the format has a choice.
#[derive(Debug, Clone, Default)]
pub struct WriteOptions {
    /// Per-vertex sRGB colours in `[0, 1]`, one per vertex (see
    /// [`colormap`](crate::colormap) to make them from a scalar field).
    /// Values outside `[0, 1]` are clamped; the glTF writers convert to the
    /// linear RGB of `COLOR_0`. STL cannot store them.
    pub vertex_colors: Option<Vec<[f32; 3]>>,
    /// Text or binary, for PLY and STL. Ignored by the other formats.
    pub encoding: Encoding,
}

/// Parses a mesh from bytes.
///
/// A `.gltf` file with external buffers needs [`read_path`] (which knows the
/// folder the buffers live in); here only embedded (`data:`) buffers work.
///
/// # Errors
/// A [`ParseError`] naming the line or byte offset; its `file` is `None`.
pub fn read_bytes(bytes: &[u8], format: Format) -> Result<TriMesh, ParseError> {
    match format {
        Format::Off => off::read(bytes),
        Format::Obj => obj::read(bytes),
        Format::Ply => ply::read(bytes),
        Format::Stl => stl::read(bytes),
        Format::Gltf | Format::Glb => gltf::read(bytes, None),
    }
}

/// Reads a mesh from a file; the format comes from the extension unless given.
///
/// # Errors
/// [`Error::Io`], [`Error::UnknownFormat`], or [`Error::Parse`] naming the file
/// and the line or byte offset.
pub fn read_path(path: impl AsRef<Path>, format: Option<Format>) -> Result<TriMesh, Error> {
    let path = path.as_ref();
    let format = match format {
        Some(f) => f,
        None => Format::from_path(path).ok_or_else(|| Error::UnknownFormat {
            path: path.to_path_buf(),
        })?,
    };
    let bytes = read_regular_file(path)?;
    let parsed = match format {
        Format::Gltf | Format::Glb => gltf::read(&bytes, path.parent()),
        _ => read_bytes(&bytes, format),
    };
    parsed.map_err(|e| Error::Parse(e.with_file(path)))
}

/// The bytes of the input file `path`, refused unless it is a regular file
/// (after symlinks): reading a FIFO blocks until something writes to it,
/// and a device such as `/dev/zero` never ends, so neither may be an input.
///
/// The file is opened first (on Unix with `O_NONBLOCK`, so that opening a
/// FIFO does not wait for a writer) and the check is made on the open
/// file: checking the path and then opening it would leave a window in
/// which the path could be swapped for a FIFO.
///
/// # Errors
/// [`Error::Io`] naming the path, for a missing or unreadable file or one
/// that is not a regular file (a folder, FIFO, socket or device).
pub fn read_regular_file(path: &Path) -> Result<Vec<u8>, Error> {
    use std::io::Read as _;
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt as _;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let mut file = options.open(path).map_err(|e| Error::io(path, e))?;
    let meta = file.metadata().map_err(|e| Error::io(path, e))?;
    if !meta.is_file() {
        let kind = if meta.is_dir() {
            "a folder"
        } else {
            "not a regular file (a FIFO, socket or device)"
        };
        return Err(Error::io(
            path,
            std::io::Error::new(std::io::ErrorKind::InvalidInput, kind),
        ));
    }
    let mut bytes = Vec::new();
    file.read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    Ok(bytes)
}

/// Serializes a mesh to bytes.
///
/// # Errors
/// [`Error::Write`] (with an empty path) when the options ask for something
/// the format cannot store, or the colour count is not the vertex count.
pub fn write_bytes(
    mesh: &TriMesh,
    format: Format,
    options: &WriteOptions,
) -> Result<Vec<u8>, Error> {
    check_options(mesh, format, options).map_err(|message| Error::Write {
        path: PathBuf::new(),
        message,
    })?;
    Ok(match format {
        Format::Off => off::write(mesh, options),
        Format::Obj => obj::write(mesh, options),
        Format::Ply => ply::write(mesh, options),
        Format::Stl => stl::write(mesh, options),
        Format::Gltf => gltf::write_gltf(mesh, options),
        Format::Glb => gltf::write_glb(mesh, options),
    })
}

/// Writes a mesh to a file atomically; the format comes from the extension unless given.
///
/// # Errors
/// [`Error::UnknownFormat`], [`Error::Write`] for options the format cannot
/// store, [`Error::Io`] naming the file.
pub fn write_path(
    mesh: &TriMesh,
    path: impl AsRef<Path>,
    format: Option<Format>,
    options: &WriteOptions,
) -> Result<(), Error> {
    let path = path.as_ref();
    let format = match format {
        Some(f) => f,
        None => Format::from_path(path).ok_or_else(|| Error::UnknownFormat {
            path: path.to_path_buf(),
        })?,
    };
    let bytes = write_bytes(mesh, format, options).map_err(|e| match e {
        Error::Write { message, .. } => Error::Write {
            path: path.to_path_buf(),
            message,
        },
        other => other,
    })?;
    write_atomic(path, &bytes)
}

/// Splits a polygon `v0 v1 … v(m−1)` into the fan `(v0, vi, vi+1)`, appending to `out`.
/// A polygon with fewer than three vertices adds nothing (callers report it).
pub(crate) fn fan_triangulate(polygon: &[u32], out: &mut Vec<[u32; 3]>) {
    if let [first, rest @ ..] = polygon {
        for w in rest.windows(2) {
            out.push([*first, w[0], w[1]]);
        }
    }
}

/// Builds the mesh from parsed arrays, reporting a broken invariant as a parse error of `format`.
pub(crate) fn finish(
    format: &'static str,
    positions: Vec<[f64; 3]>,
    triangles: Vec<[u32; 3]>,
) -> Result<TriMesh, ParseError> {
    TriMesh::new(positions, triangles).map_err(|e| {
        ParseError::new(
            format,
            crate::error::Position::Whole,
            crate::error::ParseErrorKind::Mesh(e),
        )
    })
}

/// A colour channel in `[0, 1]` as a byte: clamped, then rounded to the nearest of 0..=255.
pub(crate) fn color_byte(c: f32) -> u8 {
    (c.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// Capacity to reserve for `declared` items of at least `min_bytes` bytes each
/// in an input of `len` bytes: never more than the input could hold.
pub(crate) fn bounded_capacity(declared: u64, min_bytes: usize, len: usize) -> usize {
    let max = (len / min_bytes.max(1)) as u64;
    declared.min(max) as usize
}

fn check_options(mesh: &TriMesh, format: Format, options: &WriteOptions) -> Result<(), String> {
    if let Some(colors) = &options.vertex_colors {
        if !format.supports_colors() {
            return Err(format!("{format} cannot store vertex colours"));
        }
        if colors.len() != mesh.n_vertices() {
            return Err(format!(
                "{} vertex colours given for {} vertices",
                colors.len(),
                mesh.n_vertices()
            ));
        }
        if let Some(v) = colors.iter().position(|c| c.iter().any(|x| !x.is_finite())) {
            return Err(format!("vertex colour {v} is not finite"));
        }
    }
    if format == Format::Stl && options.encoding == Encoding::BinaryBigEndian {
        return Err("binary STL is always little endian".to_string());
    }
    Ok(())
}

/// Writes `bytes` to `path` atomically: a temporary file in the same folder,
/// flushed to disk, then renamed over `path`. On failure the temporary file is
/// removed and any existing `path` is left untouched.
///
/// # Errors
/// [`Error::Io`] naming `path`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    use std::io::Write;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| {
            Error::io(
                path,
                std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a file name"),
            )
        })?
        .to_string_lossy()
        .into_owned();
    let tmp = dir.join(format!(".{name}.{}.tmp-cqhb", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(path, e));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fan() {
        let mut out = vec![];
        fan_triangulate(&[4, 5, 6, 7], &mut out);
        assert_eq!(out, vec![[4, 5, 6], [4, 6, 7]]);
        fan_triangulate(&[1, 2], &mut out);
        assert_eq!(out.len(), 2);
        assert_eq!(bounded_capacity(1 << 40, 6, 60), 10);
    }

    #[test]
    fn format_names() {
        assert_eq!(Format::from_path(Path::new("a/b.OFF")), Some(Format::Off));
        assert_eq!(Format::from_path(Path::new("x.glb")), Some(Format::Glb));
        assert_eq!(Format::from_path(Path::new("x.txt")), None);
        assert_eq!(Format::from_path(Path::new("noext")), None);
        for f in Format::ALL {
            assert_eq!(Format::from_name(f.extension()), Some(f));
        }
    }

    #[test]
    fn atomic_write_replaces_and_leaves_no_temp() {
        let dir = std::env::temp_dir().join(format!("cqhb-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("out.bin");
        write_atomic(&p, b"first").unwrap();
        write_atomic(&p, b"second").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"second");
        let names: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert_eq!(names.len(), 1);
        // A target in a missing folder fails cleanly.
        assert!(write_atomic(&dir.join("missing/out.bin"), b"x").is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
