//! glTF 2.0: `.gltf` (JSON) and `.glb` (binary container) reader and writers.
//!
//! # Read
//!
//! [`read`] tells the two apart by the `glTF` magic of a GLB file and returns
//! one [`TriMesh`] holding:
//!
//! - every triangle primitive (mode `TRIANGLES`, `TRIANGLE_STRIP` or
//!   `TRIANGLE_FAN`) of every mesh instanced by a node of the default scene
//!   (`"scene"`), else of the first scene; a file with no scenes at all gives
//!   every mesh once, untransformed. `POINTS` and `LINES*` primitives are
//!   skipped.
//! - one copy of a mesh per node that instances it, with the node's global
//!   transform applied: `matrix`, or `translation · rotation · scale`,
//!   composed from the scene root down, in `f64` (the bottom row of a
//!   `matrix` is taken to be `0 0 0 1`, as glTF requires; a non-unit rotation
//!   quaternion is normalized).
//! - all vertices of each primitive's `POSITION` accessor (referenced or not),
//!   in traversal order (depth-first, children in file order, primitives in
//!   file order); triangles are re-indexed into the merged vertex list.
//!
//! Primitive details: indices may be unsigned byte, short or int; without
//! indices, vertices are taken in order (consecutive triplets for
//! `TRIANGLES`). An index (or, without indices, vertex) count that is not a
//! multiple of three is an error naming the primitive. Strips and fans follow the glTF
//! definitions (`TRIANGLE_STRIP` alternates the winding so all triangles
//! face the same way); their triangles with a repeated vertex (the usual way
//! of stitching strips) are dropped, while such triangles in `TRIANGLES`
//! mode are kept as written. `POSITION` must be a `VEC3` of floats, or of
//! (normalized or not) signed/unsigned bytes or shorts as
//! `KHR_mesh_quantization` allows.
//!
//! Ignored: normals, tangents, colours, texture coordinates, materials,
//! textures, images, samplers, cameras, lights, animations, skins (skinned
//! meshes are read in their bind pose with the node transform), morph
//! targets, `extras` and optional extensions. A *required* extension
//! (`extensionsRequired`) is accepted when it cannot change the geometry
//! (names containing `_materials_` or `_texture_`, `*_lights_punctual`,
//! `KHR_xmp*`, `KHR_animation_pointer`) or is `KHR_mesh_quantization`; any
//! other (Draco or meshopt compression, GPU instancing, …) is reported as
//! [`ParseErrorKind::Unsupported`]. Sparse accessors and accessors without a
//! `bufferView` are unsupported as well.
//!
//! ## Buffers and external URIs
//!
//! - A buffer without `uri` is the GLB `BIN` chunk (only buffer 0 of a GLB).
//! - `data:…;base64,…` URIs are decoded (any media type; padding optional).
//! - Any other `uri` is a file path relative to `base_dir` (the folder of the
//!   `.gltf` file, given by [`read_path`](crate::io::read_path)); percent
//!   escapes are decoded. **Policy**: URIs with a scheme (`http:`, `file:`,
//!   a Windows drive `C:`), absolute paths and paths with a `..` component
//!   are refused ([`ParseErrorKind::Unsupported`]), so a file can only read
//!   buffers in its own folder or below it. Every path component is checked
//!   without following links before the file is opened: a symbolic link,
//!   or a last component that is not a regular file (directory, FIFO,
//!   device), is refused too ([`ParseErrorKind::Unsupported`], naming the
//!   path; a buffer's bytes never appear in a message).
//!   With `base_dir == None` (reading from bytes) an external buffer is
//!   [`ParseErrorKind::Unsupported`], naming the URI. At most `byteLength`
//!   bytes are read from a file.
//! - Buffers are loaded only when a primitive that is read needs them.
//!
//! ## Validation and resource limits
//!
//! The document is checked by `gltf-json`'s validator (every index in
//! range, every enum value known, …) except the `min`/`max` bounds of
//! `POSITION` accessors, which are not needed here; its findings are
//! [`ParseErrorKind::Invalid`] naming the JSON path. Every accessor and
//! buffer view is checked against the length of its buffer before any byte
//! is read, and no array is sized from a count before that check. Nodes must
//! form a forest as glTF requires: a node reached twice (a cycle, or a child
//! shared by two parents) is `Invalid`, which also rules out exponential
//! instancing. Since instancing still multiplies geometry, the total number
//! of vertices and triangles decoded and instanced is capped at
//! `4 Mi + 32 × input bytes` (input including external buffers);
//! beyond that the reader returns [`ParseErrorKind::CountTooLarge`].
//!
//! The `gltf` crate's own entry points (`Gltf::from_slice`, `Glb::from_slice`)
//! are not used to parse untrusted bytes: in version 1.4 the GLB splitter
//! subtracts the header size from the declared length unchecked and the
//! validator indexes the `POSITION` accessor unchecked, both of which can
//! panic on malformed input. This module splits GLB itself, deserializes
//! with `gltf-json`, pre-checks those indices and then runs the same
//! validator.
//!
//! ## Errors
//!
//! Format names are `"glTF"` for JSON and `"GLB"` for binary input. GLB
//! container problems carry [`Position::Byte`]; JSON syntax errors of a
//! `.gltf` carry [`Position::Line`] (those inside a GLB's JSON chunk name
//! the chunk's byte offset and the line and column in their message);
//! everything else is [`Position::Whole`]. Input that is neither a JSON
//! object nor GLB is [`ParseErrorKind::BadMagic`]; a non-finite position
//! (after transformation) is [`ParseErrorKind::NonFinite`] naming the vertex
//! of the merged mesh; a bad index is [`ParseErrorKind::IndexOutOfRange`]
//! with `face` counted over the triangles read so far; no triangle at all is
//! [`MeshError::NoTriangles`].
//!
//! Precision: stored `f32` (or quantized) positions convert to `f64`
//! exactly; node transforms are `f32` in the file and composed in `f64`.
//!
//! # Write
//!
//! [`write_gltf`] (JSON with the buffer embedded as a
//! `data:application/octet-stream;base64,` URI) and [`write_glb`] (JSON
//! chunk padded with spaces, `BIN` chunk padded with zeros) write the same
//! document: one scene with one node (identity transform) instancing one mesh
//! of one `TRIANGLES` primitive, `asset.generator = "cqhb"`, one buffer with
//! one tightly packed buffer view per attribute (every view starts on a
//! 4-byte boundary):
//!
//! - `POSITION`: `f32` `VEC3`, with the `min`/`max` glTF requires (of the
//!   stored `f32` values);
//! - `NORMAL`: `f32` `VEC3`, area-weighted unit vertex normals
//!   ([`TriMesh::vertex_normals`]); `[0, 0, 1]` for a vertex without one
//!   (glTF requires unit normals), so viewers light the mesh smoothly;
//! - `COLOR_0` (only when [`WriteOptions::vertex_colors`] is given): `f32`
//!   `VEC3`. [`WriteOptions::vertex_colors`] are sRGB (as PLY, OFF and OBJ
//!   store them and as [`colormap`](crate::colormap) makes them); glTF
//!   defines `COLOR_0` in **linear** RGB, so they are converted with
//!   [`srgb_to_linear`](crate::colormap::srgb_to_linear) (clamped to
//!   `[0, 1]`, NaN written as 0) and viewers show the published colours;
//! - indices: `u32` `SCALAR`, `ELEMENT_ARRAY_BUFFER` target;
//! - one material: white, `metallicFactor` 0, `roughnessFactor` 1,
//!   double-sided (glTF's default material is fully metallic and renders
//!   dark without an environment map; meshes with boundary need both sides).
//!
//! Positions are stored as `f32`, rounded to nearest: the relative error per
//! coordinate is at most `2⁻²⁴ ≈ 6.0e-8` for magnitudes between
//! `1.2e-38` and `3.4e38`; smaller magnitudes lose relative precision
//! (subnormals), larger ones saturate to `±f32::MAX`.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::io::Read as _;
use std::path::{Path, PathBuf};

use base64::Engine as _;
use gltf_json as json;
use json::accessor::{ComponentType, GenericComponentType, Type};
use json::mesh::{Mode, Semantic};
use json::validation::{Checked, USize64, Validate as _};

use crate::error::{MeshError, ParseError, ParseErrorKind, Position};
use crate::io::{WriteOptions, finish};
use crate::trimesh::TriMesh;

/// Format name of `.gltf` (JSON) input.
const FORMAT_GLTF: &str = "glTF";
/// Format name of `.glb` (binary) input.
const FORMAT_GLB: &str = "GLB";

const GLB_MAGIC: &[u8; 4] = b"glTF";
const GLB_HEADER_LEN: usize = 12;
const CHUNK_HEADER_LEN: usize = 8;
/// `"JSON"` as a little-endian `u32`.
const CHUNK_JSON: u32 = 0x4E4F_534A;
/// `"BIN\0"` as a little-endian `u32`.
const CHUNK_BIN: u32 = 0x004E_4942;

/// Vertices plus triangles the reader may always produce, whatever the input size.
const OUTPUT_BASE: u64 = 1 << 22;
/// Further vertices plus triangles the reader may produce per input byte (instancing).
const OUTPUT_PER_INPUT_BYTE: u64 = 32;

/// Base64 for `data:` URIs: standard alphabet, padding optional.
const BASE64_DECODER: base64::engine::GeneralPurpose = base64::engine::GeneralPurpose::new(
    &base64::alphabet::STANDARD,
    base64::engine::GeneralPurposeConfig::new()
        .with_decode_padding_mode(base64::engine::DecodePaddingMode::Indifferent),
);

/// Parses a glTF 2.0 file from bytes: `.glb` when it starts with the `glTF`
/// magic, `.gltf` JSON otherwise. External buffers are looked up relative to
/// `base_dir` (see the [module documentation](self) for what is read and the
/// URI policy).
///
/// # Errors
/// A [`ParseError`] with format `"glTF"` or `"GLB"`: see the
/// [module documentation](self#errors).
pub fn read(bytes: &[u8], base_dir: Option<&Path>) -> Result<TriMesh, ParseError> {
    if bytes.is_empty() {
        return Err(ParseError::new(
            FORMAT_GLTF,
            Position::Whole,
            ParseErrorKind::Empty,
        ));
    }
    if bytes.starts_with(GLB_MAGIC) {
        let glb = split_glb(bytes)?;
        let root = parse_json(glb.json, FORMAT_GLB, Some(glb.json_offset))?;
        Reader::new(FORMAT_GLB, root, glb.bin, base_dir, bytes.len()).run()
    } else {
        let json = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
        match json.iter().find(|b| !b.is_ascii_whitespace()) {
            None => {
                return Err(ParseError::new(
                    FORMAT_GLTF,
                    Position::Whole,
                    ParseErrorKind::Empty,
                ));
            }
            Some(b'{') => {}
            Some(_) => {
                let start: String = String::from_utf8_lossy(&json[..json.len().min(16)]).into();
                return Err(ParseError::new(
                    FORMAT_GLTF,
                    Position::Byte(0),
                    ParseErrorKind::BadMagic {
                        format: "glTF",
                        detail: format!(
                            "neither a JSON object nor GLB (`glTF` magic); starts with {:?}",
                            crate::error::snippet(&start)
                        ),
                    },
                ));
            }
        }
        let root = parse_json(json, FORMAT_GLTF, None)?;
        Reader::new(FORMAT_GLTF, root, None, base_dir, bytes.len()).run()
    }
}

// ---------------------------------------------------------------------------
// GLB container
// ---------------------------------------------------------------------------

/// The chunks of a GLB file.
struct GlbParts<'a> {
    /// Content of the JSON chunk.
    json: &'a [u8],
    /// Byte offset of the JSON chunk's content in the file.
    json_offset: usize,
    /// Content of the `BIN` chunk, if any.
    bin: Option<&'a [u8]>,
}

fn le_u32_at(bytes: &[u8], at: usize) -> Option<u32> {
    let b = bytes.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

fn glb_error(position: usize, kind: ParseErrorKind) -> ParseError {
    ParseError::new(FORMAT_GLB, Position::Byte(position), kind)
}

/// Splits a GLB file (starting with the magic) into its JSON and BIN chunks.
/// Unknown chunk types after the JSON chunk are skipped, as glTF requires.
fn split_glb(bytes: &[u8]) -> Result<GlbParts<'_>, ParseError> {
    let (Some(version), Some(length)) = (le_u32_at(bytes, 4), le_u32_at(bytes, 8)) else {
        return Err(glb_error(
            bytes.len(),
            ParseErrorKind::Truncated {
                expected: "the 12-byte GLB header".into(),
            },
        ));
    };
    if version != 2 {
        return Err(glb_error(
            4,
            ParseErrorKind::Unsupported(format!("GLB version {version} (only 2 is read)")),
        ));
    }
    let declared = u64::from(length);
    let actual = bytes.len() as u64;
    if declared > actual {
        return Err(glb_error(
            8,
            ParseErrorKind::Truncated {
                expected: format!("{declared} bytes declared by the GLB header, found {actual}"),
            },
        ));
    }
    if declared < actual {
        return Err(glb_error(
            8,
            ParseErrorKind::Invalid(format!(
                "the GLB header declares a length of {declared} bytes but the input has {actual}"
            )),
        ));
    }
    let (ty, json, json_offset, mut next) = glb_chunk(bytes, GLB_HEADER_LEN)?;
    if ty != CHUNK_JSON {
        return Err(glb_error(
            GLB_HEADER_LEN + 4,
            ParseErrorKind::Invalid(format!(
                "the first GLB chunk must be JSON, found type 0x{ty:08X}"
            )),
        ));
    }
    let mut bin = None;
    while next < bytes.len() {
        let (ty, body, body_offset, after) = glb_chunk(bytes, next)?;
        match ty {
            CHUNK_BIN if bin.is_none() => bin = Some(body),
            CHUNK_BIN | CHUNK_JSON => {
                return Err(glb_error(
                    body_offset - CHUNK_HEADER_LEN + 4,
                    ParseErrorKind::Invalid(
                        "a GLB file holds one JSON and at most one BIN chunk".into(),
                    ),
                ));
            }
            _ => {}
        }
        next = after;
    }
    Ok(GlbParts {
        json,
        json_offset,
        bin,
    })
}

/// The chunk whose header starts at `at`: (type, content, content offset, offset after it).
fn glb_chunk(bytes: &[u8], at: usize) -> Result<(u32, &[u8], usize, usize), ParseError> {
    let (Some(length), Some(ty)) = (le_u32_at(bytes, at), le_u32_at(bytes, at + 4)) else {
        return Err(glb_error(
            at,
            ParseErrorKind::Truncated {
                expected: "an 8-byte GLB chunk header".into(),
            },
        ));
    };
    let start = at + CHUNK_HEADER_LEN;
    let available = bytes.len() - start;
    let length = usize::try_from(length).unwrap_or(usize::MAX);
    if length > available {
        return Err(glb_error(
            at,
            ParseErrorKind::Truncated {
                expected: format!("a GLB chunk of {length} bytes, {available} remain"),
            },
        ));
    }
    let end = start + length;
    Ok((ty, &bytes[start..end], start, end))
}

// ---------------------------------------------------------------------------
// JSON document
// ---------------------------------------------------------------------------

/// Deserializes the glTF JSON. `glb_offset`: where the JSON chunk starts in a GLB.
fn parse_json(
    json: &[u8],
    format: &'static str,
    glb_offset: Option<usize>,
) -> Result<json::Root, ParseError> {
    // Some writers pad the JSON chunk with NULs instead of spaces.
    let end = json.iter().rposition(|&b| b != 0).map_or(0, |i| i + 1);
    json::deserialize::from_slice::<json::Root>(&json[..end]).map_err(|e| {
        let position = match glb_offset {
            Some(offset) => Position::Byte(offset),
            None if e.line() > 0 => Position::Line(e.line()),
            None => Position::Whole,
        };
        let kind = match e.classify() {
            serde_json::error::Category::Eof => ParseErrorKind::Truncated {
                expected: format!("the rest of the JSON document ({e})"),
            },
            _ => ParseErrorKind::Invalid(format!("malformed glTF JSON: {e}")),
        };
        ParseError::new(format, position, kind)
    })
}

/// Whether a validator finding is one this reader does not need (or checks itself).
fn tolerated(path: &str, error: json::validation::Error) -> bool {
    use json::validation::Error as E;
    match error {
        // The reader computes nothing from the bounds.
        E::Missing | E::Invalid
            if path.ends_with("[\"POSITION\"].min") || path.ends_with("[\"POSITION\"].max") =>
        {
            true
        }
        // Judged by `check_required_extensions`.
        E::Unsupported if path.starts_with("extensionsRequired") => true,
        // Reported as unsupported when such an accessor is actually read.
        E::Missing if path.starts_with("accessors[") && path.ends_with("].bufferView") => true,
        _ => false,
    }
}

/// Whether a required extension leaves positions and topology alone (or is supported).
fn extension_is_harmless(name: &str) -> bool {
    name == "KHR_mesh_quantization"
        || name == "KHR_animation_pointer"
        || name.starts_with("KHR_xmp")
        || name.contains("_materials_")
        || name.contains("_texture_")
        || name.ends_with("_lights_punctual")
}

// ---------------------------------------------------------------------------
// Transforms
// ---------------------------------------------------------------------------

/// An affine map: the top three rows of a 4 × 4 matrix, row-major.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Affine([[f64; 4]; 3]);

impl Affine {
    /// `self · other`.
    fn then_local(&self, other: &Affine) -> Affine {
        let (a, b) = (&self.0, &other.0);
        let mut r = [[0.0; 4]; 3];
        for (i, row) in r.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                *x = (0..3).map(|k| a[i][k] * b[k][j]).sum::<f64>()
                    + if j == 3 { a[i][3] } else { 0.0 };
            }
        }
        Affine(r)
    }

    fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        self.0
            .map(|row| row[0] * p[0] + row[1] * p[1] + row[2] * p[2] + row[3])
    }

    /// The local transform of a node; `None` for the identity.
    fn of_node(node: &json::Node) -> Option<Affine> {
        if let Some(m) = node.matrix {
            // Column-major in the file.
            let a = Affine([0, 1, 2].map(|r| [0, 1, 2, 3].map(|c| f64::from(m[4 * c + r]))));
            return (a != Affine::IDENTITY).then_some(a);
        }
        if node.translation.is_none() && node.rotation.is_none() && node.scale.is_none() {
            return None;
        }
        let t = node.translation.unwrap_or([0.0; 3]).map(f64::from);
        let s = node.scale.unwrap_or([1.0; 3]).map(f64::from);
        let [x, y, z, w] = node
            .rotation
            .map_or([0.0, 0.0, 0.0, 1.0], |q| q.0)
            .map(f64::from);
        let n = x * x + y * y + z * z + w * w;
        // Rotation of the normalized quaternion; a zero quaternion is taken as the identity.
        let k = if n > 0.0 { 2.0 / n } else { 0.0 };
        let r = [
            [
                1.0 - k * (y * y + z * z),
                k * (x * y - z * w),
                k * (x * z + y * w),
            ],
            [
                k * (x * y + z * w),
                1.0 - k * (x * x + z * z),
                k * (y * z - x * w),
            ],
            [
                k * (x * z - y * w),
                k * (y * z + x * w),
                1.0 - k * (x * x + y * y),
            ],
        ];
        // T · R · S.
        let a = Affine([0, 1, 2].map(|i| [r[i][0] * s[0], r[i][1] * s[1], r[i][2] * s[2], t[i]]));
        (a != Affine::IDENTITY).then_some(a)
    }

    const IDENTITY: Affine = Affine([
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
    ]);
}

/// `parent · local`, with `None` standing for the identity.
fn compose(parent: Option<Affine>, local: Option<Affine>) -> Option<Affine> {
    match (parent, local) {
        (Some(p), Some(l)) => Some(p.then_local(&l)),
        (p, None) => p,
        (None, l) => l,
    }
}

// ---------------------------------------------------------------------------
// Reader
// ---------------------------------------------------------------------------

/// The bytes of one accessor, checked to lie inside its buffer.
struct AccessorData<'b> {
    /// From the first element to the end of the last one.
    data: &'b [u8],
    stride: usize,
    count: usize,
    /// Bytes per element.
    elem: usize,
    component: ComponentType,
    ty: Type,
    normalized: bool,
}

impl AccessorData<'_> {
    /// The `count` elements, each `elem` bytes.
    fn elements(&self) -> impl Iterator<Item = &[u8]> + '_ {
        // `data` is `(count − 1) · stride + elem` bytes long and `stride ≥ elem ≥ 1`, so
        // every chunk holds at least `elem` bytes.
        self.data
            .chunks(self.stride)
            .take(self.count)
            .map(|c| &c[..self.elem.min(c.len())])
    }
}

/// One mesh's triangle primitives, merged, untransformed.
#[derive(Debug, Clone, Default)]
struct Decoded {
    positions: Vec<[f64; 3]>,
    triangles: Vec<[u32; 3]>,
}

struct Reader<'a> {
    format: &'static str,
    root: json::Root,
    bin: Option<&'a [u8]>,
    base_dir: Option<&'a Path>,
    /// Loaded buffers, cut to their `byteLength`.
    buffers: Vec<Option<Cow<'a, [u8]>>>,
    /// Input bytes: the file plus external buffers read.
    input_len: u64,
    /// Vertices plus triangles produced so far.
    produced: u64,
    /// Triangles read so far (for error messages).
    triangles_read: usize,
}

impl<'a> Reader<'a> {
    fn new(
        format: &'static str,
        root: json::Root,
        bin: Option<&'a [u8]>,
        base_dir: Option<&'a Path>,
        len: usize,
    ) -> Self {
        let n_buffers = root.buffers.len();
        Reader {
            format,
            root,
            bin,
            base_dir,
            buffers: (0..n_buffers).map(|_| None).collect(),
            input_len: len as u64,
            produced: 0,
            triangles_read: 0,
        }
    }

    fn error(&self, kind: ParseErrorKind) -> ParseError {
        ParseError::new(self.format, Position::Whole, kind)
    }

    fn invalid(&self, message: String) -> ParseError {
        self.error(ParseErrorKind::Invalid(message))
    }

    fn unsupported(&self, message: String) -> ParseError {
        self.error(ParseErrorKind::Unsupported(message))
    }

    fn run(mut self) -> Result<TriMesh, ParseError> {
        self.validate()?;
        let instances = self.instances()?;
        let mut uses = vec![0usize; self.root.meshes.len()];
        for &(m, _) in &instances {
            if let Some(u) = uses.get_mut(m) {
                *u += 1;
            }
        }
        let mut decoded: Vec<Option<Decoded>> = (0..uses.len()).map(|_| None).collect();
        let mut positions: Vec<[f64; 3]> = Vec::new();
        let mut triangles: Vec<[u32; 3]> = Vec::new();
        for (m, transform) in instances {
            let (Some(slot), Some(remaining)) = (decoded.get_mut(m), uses.get_mut(m)) else {
                return Err(
                    self.invalid(format!("a node instances mesh {m}, which does not exist"))
                );
            };
            if slot.is_none() {
                *slot = Some(self.decode_mesh(m)?);
            }
            *remaining -= 1;
            if *remaining == 0 {
                // The last instance frees the decoded arrays as soon as they are copied.
                let mesh = slot.take().unwrap_or_default();
                self.instance(&mesh, transform.as_ref(), &mut positions, &mut triangles)?;
            } else if let Some(mesh) = slot.as_ref() {
                self.instance(mesh, transform.as_ref(), &mut positions, &mut triangles)?;
            }
        }
        if triangles.is_empty() {
            return Err(self.error(ParseErrorKind::Mesh(MeshError::NoTriangles)));
        }
        finish(self.format, positions, triangles)
    }

    /// Runs `gltf-json`'s validator (after pre-checking what it would index
    /// unchecked) and the required-extension policy.
    fn validate(&self) -> Result<(), ParseError> {
        let root = &self.root;
        for (m, mesh) in root.meshes.iter().enumerate() {
            for (p, prim) in mesh.primitives.iter().enumerate() {
                let position = prim.attributes.get(&Checked::Valid(Semantic::Positions));
                if let Some(a) = position.filter(|a| root.accessors.get(a.value()).is_none()) {
                    return Err(self.invalid(format!(
                        "meshes[{m}].primitives[{p}].attributes[\"POSITION\"]: accessor {} does not exist",
                        a.value()
                    )));
                }
            }
        }
        let mut findings: Vec<(json::Path, json::validation::Error)> = Vec::new();
        root.validate(
            root,
            json::Path::new,
            &mut |path: &dyn Fn() -> json::Path, error| {
                findings.push((path(), error));
            },
        );
        findings.retain(|(path, error)| !tolerated(path.as_str(), *error));
        if !findings.is_empty() {
            const SHOWN: usize = 5;
            let mut message = String::from("invalid glTF document: ");
            let listed: Vec<String> = findings
                .iter()
                .take(SHOWN)
                .map(|(path, error)| format!("{path}: {error}"))
                .collect();
            message.push_str(&listed.join("; "));
            if findings.len() > SHOWN {
                message.push_str(&format!(" (and {} more)", findings.len() - SHOWN));
            }
            return Err(self.invalid(message));
        }
        if let Some(name) = root
            .extensions_required
            .iter()
            .find(|name| !extension_is_harmless(name))
        {
            return Err(self.unsupported(format!(
                "required extension {name:?} (it may change the geometry)"
            )));
        }
        Ok(())
    }

    /// The meshes to read with their global transforms, in traversal order.
    fn instances(&self) -> Result<Vec<(usize, Option<Affine>)>, ParseError> {
        let root = &self.root;
        let scene = match root.scene {
            Some(s) => Some(root.scenes.get(s.value()).ok_or_else(|| {
                self.invalid(format!("the default scene {} does not exist", s.value()))
            })?),
            None => root.scenes.first(),
        };
        let Some(scene) = scene else {
            return Ok((0..root.meshes.len()).map(|m| (m, None)).collect());
        };
        let mut reached = vec![false; root.nodes.len()];
        let mut out = Vec::new();
        let mut stack: Vec<(usize, Option<Affine>)> = scene
            .nodes
            .iter()
            .rev()
            .map(|n| (n.value(), None))
            .collect();
        while let Some((n, parent)) = stack.pop() {
            let (Some(node), Some(seen)) = (root.nodes.get(n), reached.get_mut(n)) else {
                return Err(self.invalid(format!("node {n} does not exist")));
            };
            if *seen {
                return Err(self.invalid(format!(
                    "node {n} is reached twice: glTF nodes must form a forest \
                     (one parent per node, no cycles)"
                )));
            }
            *seen = true;
            let global = compose(parent, Affine::of_node(node));
            if let Some(m) = node.mesh {
                out.push((m.value(), global));
            }
            if let Some(children) = &node.children {
                stack.extend(children.iter().rev().map(|c| (c.value(), global)));
            }
        }
        Ok(out)
    }

    /// Counts `n` more output elements against the budget.
    fn produce(&mut self, n: usize, what: &'static str) -> Result<(), ParseError> {
        let limit =
            OUTPUT_BASE.saturating_add(OUTPUT_PER_INPUT_BYTE.saturating_mul(self.input_len));
        let total = self.produced.saturating_add(n as u64);
        if total > limit {
            return Err(self.error(ParseErrorKind::CountTooLarge {
                what,
                declared: total,
                max: limit,
                len: usize::try_from(self.input_len).unwrap_or(usize::MAX),
            }));
        }
        self.produced = total;
        Ok(())
    }

    /// Appends one instance of a decoded mesh.
    fn instance(
        &mut self,
        mesh: &Decoded,
        transform: Option<&Affine>,
        positions: &mut Vec<[f64; 3]>,
        triangles: &mut Vec<[u32; 3]>,
    ) -> Result<(), ParseError> {
        let base = positions.len();
        let total = base + mesh.positions.len();
        // `base ≤ total`, so the offset fits when the total does.
        let (Ok(offset), Ok(_)) = (u32::try_from(base), u32::try_from(total)) else {
            return Err(self.error(ParseErrorKind::Mesh(MeshError::TooManyVertices {
                n_vertices: total,
            })));
        };
        self.produce(
            mesh.positions.len() + mesh.triangles.len(),
            "vertices and triangles after instancing",
        )?;
        positions.reserve(mesh.positions.len());
        for (k, &p) in mesh.positions.iter().enumerate() {
            let q = transform.map_or(p, |t| t.apply(p));
            if !q.iter().all(|x| x.is_finite()) {
                return Err(self.error(ParseErrorKind::NonFinite { vertex: base + k }));
            }
            positions.push(q);
        }
        triangles.extend(mesh.triangles.iter().map(|t| t.map(|i| i + offset)));
        Ok(())
    }

    /// Reads the triangle primitives of mesh `m`.
    fn decode_mesh(&mut self, m: usize) -> Result<Decoded, ParseError> {
        let n_primitives = self
            .root
            .meshes
            .get(m)
            .map_or(0, |mesh| mesh.primitives.len());
        let mut out = Decoded::default();
        for p in 0..n_primitives {
            let Some(prim) = self
                .root
                .meshes
                .get(m)
                .and_then(|mesh| mesh.primitives.get(p))
            else {
                continue;
            };
            let mode = match prim.mode {
                Checked::Valid(mode) => mode,
                Checked::Invalid => {
                    return Err(self.invalid(format!("meshes[{m}].primitives[{p}]: unknown mode")));
                }
            };
            if !matches!(
                mode,
                Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
            ) {
                continue;
            }
            let Some(position_accessor) = prim
                .attributes
                .get(&Checked::Valid(Semantic::Positions))
                .map(|a| a.value())
            else {
                return Err(self.invalid(format!(
                    "meshes[{m}].primitives[{p}] has no POSITION attribute"
                )));
            };
            let index_accessor = prim.indices.map(|a| a.value());
            self.load_buffer_of(position_accessor)?;
            if let Some(a) = index_accessor {
                self.load_buffer_of(a)?;
            }
            let positions = self.read_positions(position_accessor)?;
            let n = positions.len();
            let Ok(n32) = u32::try_from(n) else {
                return Err(self.error(ParseErrorKind::Mesh(MeshError::TooManyVertices {
                    n_vertices: n,
                })));
            };
            let corners: Vec<u32> = match index_accessor {
                Some(a) => self.read_indices(a)?,
                None => (0..n32).collect(),
            };
            if mode == Mode::Triangles && !corners.len().is_multiple_of(3) {
                return Err(self.invalid(format!(
                    "meshes[{m}].primitives[{p}] has {} {}, not a multiple of 3 as TRIANGLES needs",
                    corners.len(),
                    if index_accessor.is_some() {
                        "indices"
                    } else {
                        "vertices (no indices)"
                    }
                )));
            }
            let n_triangles = match mode {
                Mode::Triangles => corners.len() / 3,
                _ => corners.len().saturating_sub(2),
            };
            self.produce(n + n_triangles, "vertices and triangles")?;
            let first = self.triangles_read;
            let triangles = assemble(mode, &corners, n_triangles);
            if let Some((t, index)) = triangles
                .iter()
                .enumerate()
                .find_map(|(t, tri)| tri.iter().find(|&&i| i >= n32).map(|&i| (t, i)))
            {
                return Err(self.error(ParseErrorKind::IndexOutOfRange {
                    face: first + t,
                    index: i64::from(index),
                    n_vertices: n,
                    one_based: false,
                }));
            }
            self.triangles_read += triangles.len();
            let total = out.positions.len() + n;
            let (Ok(base), Ok(_)) = (u32::try_from(out.positions.len()), u32::try_from(total))
            else {
                return Err(self.error(ParseErrorKind::Mesh(MeshError::TooManyVertices {
                    n_vertices: total,
                })));
            };
            out.positions.extend(positions);
            out.triangles
                .extend(triangles.into_iter().map(|t| t.map(|i| i + base)));
        }
        Ok(out)
    }

    /// Loads the buffer accessor `a` reads from (checking the indices on the way).
    fn load_buffer_of(&mut self, a: usize) -> Result<(), ParseError> {
        let view = self
            .root
            .accessors
            .get(a)
            .ok_or_else(|| self.invalid(format!("accessor {a} does not exist")))?
            .buffer_view;
        let Some(view) = view else {
            // Reported by `accessor`.
            return Ok(());
        };
        let b = self
            .root
            .buffer_views
            .get(view.value())
            .ok_or_else(|| {
                self.invalid(format!(
                    "accessor {a}: bufferView {} does not exist",
                    view.value()
                ))
            })?
            .buffer
            .value();
        self.load_buffer(b)
    }

    fn load_buffer(&mut self, b: usize) -> Result<(), ParseError> {
        if self.buffers.get(b).is_some_and(Option::is_some) {
            return Ok(());
        }
        let Some(buffer) = self.root.buffers.get(b) else {
            return Err(self.invalid(format!("buffer {b} does not exist")));
        };
        let declared = buffer.byte_length.0;
        let data: Cow<'a, [u8]> = match buffer.uri.as_deref() {
            None => match (b, self.bin) {
                (0, Some(bin)) => Cow::Borrowed(bin),
                _ => {
                    return Err(self.invalid(format!(
                        "buffer {b} has no uri, and only buffer 0 of a GLB file may refer to its BIN chunk{}",
                        if self.format == FORMAT_GLB && b == 0 {
                            " (this file has none)"
                        } else {
                            ""
                        }
                    )));
                }
            },
            Some(uri)
                if uri
                    .get(..5)
                    .is_some_and(|p| p.eq_ignore_ascii_case("data:")) =>
            {
                Cow::Owned(self.decode_data_uri(b, uri)?)
            }
            Some(uri) => {
                let uri = uri.to_string();
                let data = self.read_external(b, &uri, declared)?;
                self.input_len = self.input_len.saturating_add(data.len() as u64);
                Cow::Owned(data)
            }
        };
        if (data.len() as u64) < declared {
            return Err(self.invalid(format!(
                "buffer {b} declares byteLength {declared} but holds {} bytes",
                data.len()
            )));
        }
        // `declared ≤ data.len()`, so it fits a usize.
        let keep = declared as usize;
        let data = match data {
            Cow::Borrowed(s) => Cow::Borrowed(&s[..keep]),
            Cow::Owned(mut v) => {
                v.truncate(keep);
                Cow::Owned(v)
            }
        };
        if let Some(slot) = self.buffers.get_mut(b) {
            *slot = Some(data);
        }
        Ok(())
    }

    fn decode_data_uri(&self, b: usize, uri: &str) -> Result<Vec<u8>, ParseError> {
        let rest = &uri[5..];
        let Some((meta, payload)) = rest.split_once(',') else {
            return Err(self.invalid(format!("buffer {b}: data URI without a comma")));
        };
        if !meta.to_ascii_lowercase().ends_with(";base64") {
            return Err(self.unsupported(format!(
                "buffer {b}: data URI that is not base64 (media type {:?})",
                crate::error::snippet(meta)
            )));
        }
        BASE64_DECODER
            .decode(payload)
            .map_err(|e| self.invalid(format!("buffer {b}: bad base64 in data URI: {e}")))
    }

    /// Reads at most `declared` bytes of an external buffer, after the URI policy checks.
    fn read_external(&self, b: usize, uri: &str, declared: u64) -> Result<Vec<u8>, ParseError> {
        let relative = self.relative_path(b, uri)?;
        let Some(dir) = self.base_dir else {
            return Err(self.unsupported(format!(
                "buffer {b} is the external file {:?}; reading it needs the folder of the \
                 .gltf file (read the file from a path, not from bytes)",
                crate::error::snippet(uri)
            )));
        };
        let path = dir.join(&relative);
        let cannot = |e: std::io::Error| {
            self.invalid(format!("buffer {b}: cannot read {}: {e}", path.display()))
        };
        // Every component below the folder must be a real directory and the
        // last a regular file, checked without following links before the
        // file is opened (opening a FIFO would block).
        let mut at = dir.to_path_buf();
        let n_components = relative.components().count();
        for (k, component) in relative.components().enumerate() {
            at.push(component);
            let meta = std::fs::symlink_metadata(&at).map_err(cannot)?;
            let kind = meta.file_type();
            let last = k + 1 == n_components;
            let refused = if kind.is_symlink() {
                Some("a symbolic link")
            } else if last && !kind.is_file() {
                Some(if kind.is_dir() {
                    "a directory"
                } else {
                    "not a regular file (a FIFO, socket or device)"
                })
            } else {
                None
            };
            if let Some(what) = refused {
                return Err(self.unsupported(format!(
                    "buffer {b}: {} is {what}; only regular files beside the .gltf file are read",
                    at.display()
                )));
            }
        }
        let file = std::fs::File::open(&path).map_err(cannot)?;
        let mut data = Vec::new();
        file.take(declared).read_to_end(&mut data).map_err(cannot)?;
        Ok(data)
    }

    /// The relative path an external URI names, or why it is refused.
    fn relative_path(&self, b: usize, uri: &str) -> Result<PathBuf, ParseError> {
        let shown = crate::error::snippet(uri);
        if uri.is_empty() {
            return Err(self.invalid(format!("buffer {b} has an empty uri")));
        }
        let scheme = uri
            .split_once(':')
            .map(|(scheme, _)| scheme)
            .filter(|scheme| {
                scheme.starts_with(|c: char| c.is_ascii_alphabetic())
                    && scheme
                        .chars()
                        .all(|c| c.is_ascii_alphanumeric() || matches!(c, '+' | '-' | '.'))
            });
        if let Some(scheme) = scheme {
            return Err(self.unsupported(format!(
                "buffer {b}: uri {shown:?} has a scheme or drive ({scheme}:); only relative \
                 file paths and data: URIs are read"
            )));
        }
        let Some(decoded) = percent_decode(uri) else {
            return Err(self.invalid(format!("buffer {b}: bad percent-encoding in uri {shown:?}")));
        };
        if decoded.contains('\0') {
            return Err(self.invalid(format!("buffer {b}: uri {shown:?} contains NUL")));
        }
        if decoded.starts_with(['/', '\\']) {
            return Err(self.unsupported(format!(
                "buffer {b}: uri {shown:?} is an absolute path; only paths relative to the \
                 .gltf file are read"
            )));
        }
        if decoded.split(['/', '\\']).any(|c| c == "..") {
            return Err(self.unsupported(format!(
                "buffer {b}: uri {shown:?} leaves the folder of the .gltf file (`..`)"
            )));
        }
        Ok(PathBuf::from(decoded))
    }

    /// The checked byte range of accessor `a` (its buffer must be loaded).
    fn accessor(&self, a: usize) -> Result<AccessorData<'_>, ParseError> {
        let acc = self
            .root
            .accessors
            .get(a)
            .ok_or_else(|| self.invalid(format!("accessor {a} does not exist")))?;
        if acc.sparse.is_some() {
            return Err(self.unsupported(format!("accessor {a} is sparse")));
        }
        let Some(v) = acc.buffer_view.map(|v| v.value()) else {
            return Err(self.unsupported(format!(
                "accessor {a} has no bufferView (an all-zero accessor)"
            )));
        };
        let (Checked::Valid(GenericComponentType(component)), Checked::Valid(ty)) =
            (acc.component_type, acc.type_)
        else {
            return Err(self.invalid(format!("accessor {a}: unknown componentType or type")));
        };
        let view =
            self.root.buffer_views.get(v).ok_or_else(|| {
                self.invalid(format!("accessor {a}: bufferView {v} does not exist"))
            })?;
        let b = view.buffer.value();
        let buffer: &[u8] = self
            .buffers
            .get(b)
            .and_then(|d| d.as_deref())
            .ok_or_else(|| self.invalid(format!("accessor {a}: buffer {b} is not available")))?;
        let elem = (component.size() * ty.multiplicity()) as u64;
        let view_offset = view.byte_offset.map_or(0, |o| o.0);
        let view_len = view.byte_length.0;
        if view_offset
            .checked_add(view_len)
            .is_none_or(|end| end > buffer.len() as u64)
        {
            return Err(self.invalid(format!(
                "accessor {a}: bufferView {v} (offset {view_offset}, length {view_len}) extends \
                 past the end of buffer {b} ({} bytes)",
                buffer.len()
            )));
        }
        let stride = view.byte_stride.map_or(elem, |s| s.0 as u64);
        if stride < elem {
            return Err(self.invalid(format!(
                "accessor {a}: byteStride {stride} of bufferView {v} is smaller than the \
                 element size {elem}"
            )));
        }
        let offset = acc.byte_offset.map_or(0, |o| o.0);
        let count = acc.count.0;
        let end = match count {
            0 => Some(offset),
            _ => (count - 1)
                .checked_mul(stride)
                .and_then(|x| x.checked_add(elem))
                .and_then(|x| x.checked_add(offset)),
        };
        if end.is_none_or(|end| end > view_len) {
            return Err(self.invalid(format!(
                "accessor {a} ({count} elements of {elem} bytes, stride {stride}, offset \
                 {offset}) extends past the end of bufferView {v} ({view_len} bytes)"
            )));
        }
        // Every bound below was checked against `buffer.len()` above.
        let start = (view_offset + offset) as usize;
        let end = (view_offset + end.unwrap_or(offset)) as usize;
        Ok(AccessorData {
            data: &buffer[start..end],
            stride: stride as usize,
            count: count as usize,
            elem: elem as usize,
            component,
            ty,
            normalized: acc.normalized,
        })
    }

    fn read_positions(&self, a: usize) -> Result<Vec<[f64; 3]>, ParseError> {
        let acc = self.accessor(a)?;
        if acc.ty != Type::Vec3 {
            return Err(self.invalid(format!(
                "accessor {a} is used as POSITION but has type {:?}; VEC3 is required",
                acc.ty
            )));
        }
        let Some(component) = component_reader(acc.component, acc.normalized) else {
            return Err(self.unsupported(format!(
                "accessor {a}: POSITION with component type {:?}",
                acc.component
            )));
        };
        let size = acc.component.size();
        Ok(acc
            .elements()
            .map(|e| [0, 1, 2].map(|k| component(&e[k * size..(k + 1) * size])))
            .collect())
    }

    fn read_indices(&self, a: usize) -> Result<Vec<u32>, ParseError> {
        let acc = self.accessor(a)?;
        if acc.ty != Type::Scalar {
            return Err(self.invalid(format!(
                "accessor {a} is used as indices but has type {:?}; SCALAR is required",
                acc.ty
            )));
        }
        let read: fn(&[u8]) -> u32 = match acc.component {
            ComponentType::U8 => |b| u32::from(b[0]),
            ComponentType::U16 => |b| u32::from(u16::from_le_bytes([b[0], b[1]])),
            ComponentType::U32 => |b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]),
            other => {
                return Err(self.invalid(format!(
                    "accessor {a} is used as indices but has component type {other:?}; \
                     unsigned byte, short or int is required"
                )));
            }
        };
        Ok(acc.elements().map(read).collect())
    }
}

/// Decoder of one position component (`None`: not a valid position type).
fn component_reader(component: ComponentType, normalized: bool) -> Option<fn(&[u8]) -> f64> {
    let read: fn(&[u8]) -> f64 = match (component, normalized) {
        (ComponentType::F32, _) => |b| f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        (ComponentType::I8, false) => |b| f64::from(i8::from_le_bytes([b[0]])),
        (ComponentType::U8, false) => |b| f64::from(b[0]),
        (ComponentType::I16, false) => |b| f64::from(i16::from_le_bytes([b[0], b[1]])),
        (ComponentType::U16, false) => |b| f64::from(u16::from_le_bytes([b[0], b[1]])),
        // glTF's normalization: max(c / (2^(n−1) − 1), −1) for signed, c / (2^n − 1) unsigned.
        (ComponentType::I8, true) => |b| (f64::from(i8::from_le_bytes([b[0]])) / 127.0).max(-1.0),
        (ComponentType::U8, true) => |b| f64::from(b[0]) / 255.0,
        (ComponentType::I16, true) => {
            |b| (f64::from(i16::from_le_bytes([b[0], b[1]])) / 32767.0).max(-1.0)
        }
        (ComponentType::U16, true) => |b| f64::from(u16::from_le_bytes([b[0], b[1]])) / 65535.0,
        (ComponentType::U32, _) => return None,
    };
    Some(read)
}

/// The `n_triangles` triangles of a primitive from its corner list.
fn assemble(mode: Mode, corners: &[u32], n_triangles: usize) -> Vec<[u32; 3]> {
    let mut out = Vec::with_capacity(n_triangles);
    match mode {
        Mode::Triangles => {
            out.extend(corners.chunks_exact(3).map(|c| [c[0], c[1], c[2]]));
        }
        Mode::TriangleStrip => {
            // glTF: triangle i is (v_i, v_{i+1+i%2}, v_{i+2-i%2}).
            for (i, w) in corners.windows(3).enumerate() {
                let t = if i % 2 == 0 {
                    [w[0], w[1], w[2]]
                } else {
                    [w[0], w[2], w[1]]
                };
                if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
                    out.push(t);
                }
            }
        }
        Mode::TriangleFan => {
            // glTF: triangle i is (v_{i+1}, v_{i+2}, v_0); written from v_0, same orientation.
            if let Some((&v0, rest)) = corners.split_first() {
                for w in rest.windows(2) {
                    let t = [v0, w[0], w[1]];
                    if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
                        out.push(t);
                    }
                }
            }
        }
        _ => {}
    }
    out
}

/// Decodes `%XX` escapes; `None` for a malformed escape or invalid UTF-8.
fn percent_decode(s: &str) -> Option<String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes
                .get(i + 1..i + 3)
                .filter(|h| h.iter().all(u8::is_ascii_hexdigit))?;
            let hex = std::str::from_utf8(hex).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

// ---------------------------------------------------------------------------
// Writers
// ---------------------------------------------------------------------------

/// Serializes a mesh as a `.gltf`: pretty-printed JSON with one buffer
/// embedded as a base64 `data:` URI (see the [module documentation](self#write)
/// for the layout).
///
/// # Panics
/// If [`WriteOptions::vertex_colors`] is given with a length other than
/// `mesh.n_vertices()` (a programmer error; [`write_bytes`](crate::io::write_bytes)
/// reports it as an error instead).
pub fn write_gltf(mesh: &TriMesh, options: &WriteOptions) -> Vec<u8> {
    let (mut root, bin) = document(mesh, options);
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&bin)
    );
    if let Some(buffer) = root.buffers.first_mut() {
        buffer.uri = Some(uri);
    }
    // Serializing an in-memory `json::Root` into a `Vec` cannot fail: the
    // writer is infallible, every map key is a string and `document` builds
    // no `Checked::Invalid` value (the only value whose serialization errors).
    json::serialize::to_vec_pretty(&root)
        .expect("serializing a glTF document to memory cannot fail")
}

/// Serializes a mesh as a `.glb`: the `.gltf` document of [`write_gltf`]
/// with the buffer in the `BIN` chunk (see the
/// [module documentation](self#write) for the layout).
///
/// # Panics
/// If [`WriteOptions::vertex_colors`] is given with a length other than
/// `mesh.n_vertices()` (see [`write_gltf`]), or if the file would exceed
/// the 4 GiB a GLB header can describe (about 90 million vertices with
/// colours).
pub fn write_glb(mesh: &TriMesh, options: &WriteOptions) -> Vec<u8> {
    let (root, mut bin) = document(mesh, options);
    // See `write_gltf` for why this cannot fail.
    let mut json =
        json::serialize::to_vec(&root).expect("serializing a glTF document to memory cannot fail");
    json.resize(json.len().next_multiple_of(4), b' ');
    bin.resize(bin.len().next_multiple_of(4), 0);
    let total = GLB_HEADER_LEN + 2 * CHUNK_HEADER_LEN + json.len() + bin.len();
    let as_u32 = |n: usize| u32::try_from(n).expect("a GLB file is limited to 4 GiB");
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(GLB_MAGIC);
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&as_u32(total).to_le_bytes());
    out.extend_from_slice(&as_u32(json.len()).to_le_bytes());
    out.extend_from_slice(&CHUNK_JSON.to_le_bytes());
    out.extend_from_slice(&json);
    out.extend_from_slice(&as_u32(bin.len()).to_le_bytes());
    out.extend_from_slice(&CHUNK_BIN.to_le_bytes());
    out.extend_from_slice(&bin);
    out
}

/// `f64` to the nearest `f32`, saturating at `±f32::MAX`.
fn to_f32(x: f64) -> f32 {
    x.clamp(-f64::from(f32::MAX), f64::from(f32::MAX)) as f32
}

/// Builds the document and its binary buffer (the buffer's `uri` is left unset).
fn document(mesh: &TriMesh, options: &WriteOptions) -> (json::Root, Vec<u8>) {
    let n = mesh.n_vertices();
    let colors = options.vertex_colors.as_deref();
    if let Some(c) = colors {
        assert_eq!(
            c.len(),
            n,
            "WriteOptions::vertex_colors has {} entries for {n} vertices",
            c.len()
        );
    }
    let positions: Vec<[f32; 3]> = mesh.positions().iter().map(|p| p.map(to_f32)).collect();
    let normals: Vec<[f32; 3]> = mesh
        .vertex_normals()
        .into_iter()
        .map(|v| {
            if v == [0.0; 3] {
                [0.0, 0.0, 1.0]
            } else {
                v.map(|x| x as f32)
            }
        })
        .collect();
    let colors: Option<Vec<[f32; 3]>> = colors.map(|c| {
        c.iter()
            .map(|&rgb| crate::colormap::srgb_to_linear(rgb))
            .collect()
    });

    let mut b = BufferBuilder::default();
    let mut min = [f32::INFINITY; 3];
    let mut max = [f32::NEG_INFINITY; 3];
    for p in &positions {
        for k in 0..3 {
            min[k] = min[k].min(p[k]);
            max[k] = max[k].max(p[k]);
        }
    }
    let mut attributes = BTreeMap::new();
    let position = b.vec3(&positions, Some((min, max)));
    attributes.insert(Checked::Valid(Semantic::Positions), position);
    let normal = b.vec3(&normals, None);
    attributes.insert(Checked::Valid(Semantic::Normals), normal);
    if let Some(colors) = &colors {
        let color = b.vec3(colors, None);
        attributes.insert(Checked::Valid(Semantic::Colors(0)), color);
    }
    let indices = b.indices(mesh.triangles());

    let BufferBuilder {
        bin,
        views,
        accessors,
    } = b;
    let material = json::Material {
        double_sided: true,
        name: Some("cqhb".into()),
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            metallic_factor: json::material::StrengthFactor(0.0),
            roughness_factor: json::material::StrengthFactor(1.0),
            ..Default::default()
        },
        ..Default::default()
    };
    let primitive = json::mesh::Primitive {
        attributes,
        extensions: Default::default(),
        extras: Default::default(),
        indices: Some(indices),
        material: Some(json::Index::new(0)),
        mode: Checked::Valid(Mode::Triangles),
        targets: None,
    };
    let root = json::Root {
        asset: json::Asset {
            generator: Some("cqhb".into()),
            ..Default::default()
        },
        accessors,
        buffer_views: views,
        buffers: vec![json::Buffer {
            byte_length: USize64::from(bin.len()),
            name: None,
            uri: None,
            extensions: Default::default(),
            extras: Default::default(),
        }],
        materials: vec![material],
        meshes: vec![json::Mesh {
            extensions: Default::default(),
            extras: Default::default(),
            name: None,
            primitives: vec![primitive],
            weights: None,
        }],
        nodes: vec![json::Node {
            mesh: Some(json::Index::new(0)),
            ..Default::default()
        }],
        scenes: vec![json::Scene {
            extensions: Default::default(),
            extras: Default::default(),
            name: None,
            nodes: vec![json::Index::new(0)],
        }],
        scene: Some(json::Index::new(0)),
        ..Default::default()
    };
    (root, bin)
}

/// Accumulates the binary buffer with its views and accessors.
#[derive(Default)]
struct BufferBuilder {
    bin: Vec<u8>,
    views: Vec<json::buffer::View>,
    accessors: Vec<json::Accessor>,
}

impl BufferBuilder {
    /// Appends `bytes` as a new buffer view starting on a 4-byte boundary.
    fn view(
        &mut self,
        bytes: Vec<u8>,
        target: json::buffer::Target,
    ) -> json::Index<json::buffer::View> {
        self.bin.resize(self.bin.len().next_multiple_of(4), 0);
        let offset = self.bin.len();
        let length = bytes.len();
        self.bin.extend_from_slice(&bytes);
        self.views.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64::from(length),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: None,
            name: None,
            target: Some(Checked::Valid(target)),
            extensions: Default::default(),
            extras: Default::default(),
        });
        // At most a handful of views: the index always fits.
        json::Index::new((self.views.len() - 1) as u32)
    }

    fn accessor(
        &mut self,
        view: json::Index<json::buffer::View>,
        count: usize,
        component: ComponentType,
        ty: Type,
        min_max: Option<(json::Value, json::Value)>,
    ) -> json::Index<json::Accessor> {
        let (min, max) = min_max.unzip();
        self.accessors.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(count),
            component_type: Checked::Valid(GenericComponentType(component)),
            extensions: Default::default(),
            extras: Default::default(),
            type_: Checked::Valid(ty),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
        });
        json::Index::new((self.accessors.len() - 1) as u32)
    }

    fn vec3(
        &mut self,
        data: &[[f32; 3]],
        bounds: Option<([f32; 3], [f32; 3])>,
    ) -> json::Index<json::Accessor> {
        let bytes: Vec<u8> = data
            .iter()
            .flatten()
            .flat_map(|x| x.to_le_bytes())
            .collect();
        let view = self.view(bytes, json::buffer::Target::ArrayBuffer);
        let bounds = bounds.map(|(min, max)| {
            (
                json::Value::from(min.to_vec()),
                json::Value::from(max.to_vec()),
            )
        });
        self.accessor(view, data.len(), ComponentType::F32, Type::Vec3, bounds)
    }

    fn indices(&mut self, triangles: &[[u32; 3]]) -> json::Index<json::Accessor> {
        let bytes: Vec<u8> = triangles
            .iter()
            .flatten()
            .flat_map(|i| i.to_le_bytes())
            .collect();
        let view = self.view(bytes, json::buffer::Target::ElementArrayBuffer);
        self.accessor(
            view,
            3 * triangles.len(),
            ComponentType::U32,
            Type::Scalar,
            None,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use base64::engine::general_purpose::STANDARD;
    use proptest::prelude::*;

    fn f32_bytes(values: &[f32]) -> Vec<u8> {
        values.iter().flat_map(|x| x.to_le_bytes()).collect()
    }

    /// A `.gltf` with one embedded buffer holding `buffer`, and `rest` (JSON members).
    fn gltf_doc(buffer: &[u8], rest: &str) -> Vec<u8> {
        format!(
            r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"byteLength":{},"uri":"data:application/octet-stream;base64,{}"}}],{rest}}}"#,
            buffer.len(),
            STANDARD.encode(buffer)
        )
        .into_bytes()
    }

    fn err(bytes: &[u8]) -> ParseError {
        read(bytes, None).unwrap_err()
    }

    /// The unit square `(0,0) (1,0) (1,1) (0,1)` (48 bytes) then `u16` indices
    /// `0 1 2 0 2 3` (12 bytes).
    fn square_buffer() -> Vec<u8> {
        let mut b = f32_bytes(&[0., 0., 0., 1., 0., 0., 1., 1., 0., 0., 1., 0.]);
        for i in [0u16, 1, 2, 0, 2, 3] {
            b.extend_from_slice(&i.to_le_bytes());
        }
        b
    }

    const SQUARE_VIEWS: &str = r#""bufferViews":[{"buffer":0,"byteLength":48},{"buffer":0,"byteOffset":48,"byteLength":12}],
        "accessors":[{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
                     {"bufferView":1,"componentType":5123,"count":6,"type":"SCALAR"}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}]"#;

    fn square_with(nodes_and_scenes: &str) -> Vec<u8> {
        gltf_doc(
            &square_buffer(),
            &format!("{SQUARE_VIEWS},{nodes_and_scenes}"),
        )
    }

    fn assert_close(a: [f64; 3], b: [f64; 3]) {
        for k in 0..3 {
            assert!((a[k] - b[k]).abs() < 1e-6, "{a:?} vs {b:?}");
        }
    }

    /// An open 4 × 3 grid with irregular coordinates.
    fn sample_mesh() -> TriMesh {
        let mut positions = Vec::new();
        for j in 0..3 {
            for i in 0..4 {
                let (x, y) = (f64::from(i), f64::from(j));
                positions.push([
                    0.1 * x + 1e-3 * y * y,
                    y / 3.0 - 12345.678,
                    (x + y).sin() * 1e-5,
                ]);
            }
        }
        let mut triangles = Vec::new();
        for j in 0..2u32 {
            for i in 0..3u32 {
                let v = 4 * j + i;
                triangles.push([v, v + 1, v + 5]);
                triangles.push([v, v + 5, v + 4]);
            }
        }
        TriMesh::new(positions, triangles).unwrap()
    }

    fn colors(n: usize) -> Vec<[f32; 3]> {
        (0..n).map(|i| [i as f32 / n as f32, 1.5, -0.25]).collect()
    }

    fn with_colors(mesh: &TriMesh) -> WriteOptions {
        WriteOptions {
            vertex_colors: Some(colors(mesh.n_vertices())),
            ..Default::default()
        }
    }

    /// The JSON chunk of a GLB.
    fn glb_json(glb: &[u8]) -> serde_json::Value {
        let len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
        serde_json::from_slice(&glb[20..20 + len]).unwrap()
    }

    // -- writers and round trips ------------------------------------------

    fn check_round_trip(bytes: &[u8], mesh: &TriMesh) {
        let back = read(bytes, None).unwrap();
        assert_eq!(back.triangles(), mesh.triangles());
        assert_eq!(back.n_vertices(), mesh.n_vertices());
        for (p, q) in mesh.positions().iter().zip(back.positions()) {
            for k in 0..3 {
                assert!((p[k] - q[k]).abs() <= 1e-7 * p[k].abs(), "{p:?} vs {q:?}");
            }
        }
    }

    #[test]
    fn glb_round_trip_with_and_without_colors() {
        let mesh = sample_mesh();
        for options in [WriteOptions::default(), with_colors(&mesh)] {
            let glb = write_glb(&mesh, &options);
            check_round_trip(&glb, &mesh);
            let json = glb_json(&glb);
            let attributes = &json["meshes"][0]["primitives"][0]["attributes"];
            assert_eq!(
                attributes.get("COLOR_0").is_some(),
                options.vertex_colors.is_some()
            );
            assert!(attributes.get("NORMAL").is_some());
        }
    }

    #[test]
    fn gltf_round_trip_with_and_without_colors() {
        let mesh = sample_mesh();
        for options in [WriteOptions::default(), with_colors(&mesh)] {
            let gltf = write_gltf(&mesh, &options);
            check_round_trip(&gltf, &mesh);
            let json: serde_json::Value = serde_json::from_slice(&gltf).unwrap();
            let attributes = &json["meshes"][0]["primitives"][0]["attributes"];
            assert_eq!(
                attributes.get("COLOR_0").is_some(),
                options.vertex_colors.is_some()
            );
            assert_eq!(json["asset"]["generator"], "cqhb");
            assert_eq!(json["asset"]["version"], "2.0");
            let uri = json["buffers"][0]["uri"].as_str().unwrap();
            assert!(uri.starts_with("data:application/octet-stream;base64,"));
        }
    }

    #[test]
    fn written_files_pass_the_reference_validator_and_structural_rules() {
        let mesh = sample_mesh();
        let n = mesh.n_vertices();
        for options in [WriteOptions::default(), with_colors(&mesh)] {
            for bytes in [write_glb(&mesh, &options), write_gltf(&mesh, &options)] {
                // The `gltf` crate parses and validates (including POSITION min/max).
                let doc = gltf::Gltf::from_slice(&bytes).unwrap();
                let data: Vec<u8> = match &doc.blob {
                    Some(bin) => bin.clone(),
                    None => {
                        let uri = doc.buffers().next().unwrap();
                        let gltf::buffer::Source::Uri(uri) = uri.source() else {
                            panic!()
                        };
                        STANDARD.decode(uri.split_once(',').unwrap().1).unwrap()
                    }
                };
                let buffer = doc.buffers().next().unwrap();
                assert_eq!(buffer.length(), data.len());
                for view in doc.views() {
                    assert_eq!(view.offset() % 4, 0);
                    assert!(view.offset() + view.length() <= buffer.length());
                }
                let prim = doc.meshes().next().unwrap().primitives().next().unwrap();
                assert_eq!(prim.mode(), gltf::mesh::Mode::Triangles);
                let get = |s: gltf::Semantic| prim.get(&s);
                let position = get(gltf::Semantic::Positions).unwrap();
                assert_eq!(position.count(), n);
                assert_eq!(get(gltf::Semantic::Normals).unwrap().count(), n);
                assert_eq!(
                    get(gltf::Semantic::Colors(0)).map(|c| c.count()),
                    options.vertex_colors.as_ref().map(|_| n)
                );
                let indices = prim.indices().unwrap();
                assert_eq!(indices.count(), 3 * mesh.n_triangles());
                assert_eq!(indices.data_type(), gltf::accessor::DataType::U32);
                assert_eq!(
                    indices.view().unwrap().target(),
                    Some(gltf::buffer::Target::ElementArrayBuffer)
                );
                for a in doc.accessors() {
                    let v = a.view().unwrap();
                    assert_eq!(v.length(), a.count() * a.size());
                }
                // Normals are unit vectors; colours are clamped.
                let floats = |a: gltf::Accessor<'_>| -> Vec<f32> {
                    let v = a.view().unwrap();
                    data[v.offset()..v.offset() + v.length()]
                        .chunks_exact(4)
                        .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
                        .collect()
                };
                for nrm in floats(get(gltf::Semantic::Normals).unwrap()).chunks_exact(3) {
                    let len = nrm.iter().map(|x| x * x).sum::<f32>().sqrt();
                    assert!((len - 1.0).abs() < 1e-6);
                }
                if let Some(c) = get(gltf::Semantic::Colors(0)) {
                    let c = floats(c);
                    assert_eq!(c[..3], [0.0, 1.0, 0.0]);
                    assert!(c.iter().all(|x| (0.0..=1.0).contains(x)));
                }
                let bounds = position.min().unwrap();
                assert_eq!(bounds.as_array().unwrap().len(), 3);
            }
        }
    }

    #[test]
    fn glb_container_layout() {
        let mesh = sample_mesh();
        let glb = write_glb(&mesh, &with_colors(&mesh));
        assert_eq!(&glb[..4], b"glTF");
        assert_eq!(u32::from_le_bytes(glb[4..8].try_into().unwrap()), 2);
        assert_eq!(
            u32::from_le_bytes(glb[8..12].try_into().unwrap()) as usize,
            glb.len()
        );
        let json_len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
        assert_eq!(&glb[16..20], b"JSON");
        assert_eq!(json_len % 4, 0);
        let bin_at = 20 + json_len;
        let bin_len = u32::from_le_bytes(glb[bin_at..bin_at + 4].try_into().unwrap()) as usize;
        assert_eq!(&glb[bin_at + 4..bin_at + 8], b"BIN\0");
        assert_eq!(bin_len % 4, 0);
        assert_eq!(bin_at + 8 + bin_len, glb.len());
        assert_eq!(glb_json(&glb)["buffers"][0]["byteLength"], bin_len);
        // JSON padding is spaces.
        let json = &glb[20..20 + json_len];
        assert!(json.ends_with(b"}") || json.ends_with(b" "));
    }

    #[test]
    fn extreme_coordinates_saturate() {
        let mesh = TriMesh::new(
            vec![[1e300, 0.0, 0.0], [0.0, -1e300, 0.0], [0.0, 0.0, 1.0]],
            vec![[0, 1, 2]],
        )
        .unwrap();
        let back = read(&write_glb(&mesh, &WriteOptions::default()), None).unwrap();
        assert_eq!(back.positions()[0][0], f64::from(f32::MAX));
        assert_eq!(back.positions()[1][1], -f64::from(f32::MAX));
    }

    #[test]
    #[should_panic(expected = "vertex_colors")]
    fn wrong_color_count_panics() {
        let mesh = sample_mesh();
        let options = WriteOptions {
            vertex_colors: Some(vec![[0.0; 3]; 2]),
            ..Default::default()
        };
        let _ = write_glb(&mesh, &options);
    }

    // -- reading hand-built files ---------------------------------------------

    #[test]
    fn instancing_and_node_transforms() {
        // Node 0 (translated) has child 2 (scaled); node 1 is translated and
        // rotated 90° about z. All three instance the square.
        let doc = square_with(
            r#""nodes":[{"mesh":0,"translation":[10,0,0],"children":[2]},
                        {"mesh":0,"translation":[0,5,0],"rotation":[0,0,0.70710678,0.70710678]},
                        {"mesh":0,"scale":[2,2,2]}],
               "scenes":[{"nodes":[0,1]}],"scene":0"#,
        );
        let m = read(&doc, None).unwrap();
        assert_eq!(m.n_vertices(), 12);
        assert_eq!(m.n_triangles(), 6);
        let expected = [
            // node 0: + (10, 0, 0)
            [10., 0., 0.],
            [11., 0., 0.],
            [11., 1., 0.],
            [10., 1., 0.],
            // node 2 (child of 0): scale 2, then + (10, 0, 0)
            [10., 0., 0.],
            [12., 0., 0.],
            [12., 2., 0.],
            [10., 2., 0.],
            // node 1: (x, y) → (−y, x), then + (0, 5, 0)
            [0., 5., 0.],
            [0., 6., 0.],
            [-1., 6., 0.],
            [-1., 5., 0.],
        ];
        for (p, e) in m.positions().iter().zip(expected) {
            assert_close(*p, e);
        }
        assert_eq!(&m.triangles()[..2], &[[0, 1, 2], [0, 2, 3]]);
        assert_eq!(&m.triangles()[4..], &[[8, 9, 10], [8, 10, 11]]);
    }

    #[test]
    fn matrix_transform_and_scene_choice() {
        // The default scene (1) is read, not the first one.
        let doc = square_with(
            r#""nodes":[{"mesh":0},{"mesh":0,"matrix":[2,0,0,0, 0,2,0,0, 0,0,2,0, 1,2,3,1]}],
               "scenes":[{"nodes":[0]},{"nodes":[1]}],"scene":1"#,
        );
        let m = read(&doc, None).unwrap();
        assert_eq!(m.n_vertices(), 4);
        assert_close(m.positions()[2], [3., 4., 3.]);
        // Without "scene", the first scene.
        let doc = square_with(
            r#""nodes":[{"mesh":0},{"mesh":0,"matrix":[2,0,0,0, 0,2,0,0, 0,0,2,0, 1,2,3,1]}],
               "scenes":[{"nodes":[1]},{"nodes":[0]}]"#,
        );
        assert_close(read(&doc, None).unwrap().positions()[2], [3., 4., 3.]);
    }

    #[test]
    fn u16_indices_and_no_scene() {
        // No scenes at all: every mesh once, untransformed.
        let m = read(
            &square_with(r#""nodes":[{"mesh":0,"translation":[5,5,5]}]"#),
            None,
        )
        .unwrap();
        assert_eq!(m.triangles(), &[[0, 1, 2], [0, 2, 3]]);
        assert_eq!(m.positions()[2], [1.0, 1.0, 0.0]);
    }

    #[test]
    fn non_indexed_strip_fan_and_points() {
        let mut buffer = f32_bytes(&[
            0., 0., 0., 1., 0., 0., 0., 1., 0., 1., 1., 0., 0., 2., 0., 1., 2., 0.,
        ]);
        buffer.extend_from_slice(&[0u8, 1, 2, 3]);
        let doc = gltf_doc(
            &buffer,
            r#""bufferViews":[{"buffer":0,"byteLength":72},{"buffer":0,"byteOffset":72,"byteLength":4}],
               "accessors":[{"bufferView":0,"componentType":5126,"count":6,"type":"VEC3"},
                            {"bufferView":1,"componentType":5121,"count":4,"type":"SCALAR"}],
               "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]},
                         {"primitives":[{"attributes":{"POSITION":0},"mode":5}]},
                         {"primitives":[{"attributes":{"POSITION":0},"indices":1,"mode":6},
                                        {"attributes":{"POSITION":0},"mode":0},
                                        {"attributes":{"POSITION":0},"indices":1,"mode":1}]}]"#,
        );
        let m = read(&doc, None).unwrap();
        assert_eq!(m.n_vertices(), 18);
        assert_eq!(
            m.triangles(),
            &[
                // non-indexed TRIANGLES: consecutive triplets
                [0, 1, 2],
                [3, 4, 5],
                // TRIANGLE_STRIP, winding alternated
                [6, 7, 8],
                [7, 9, 8],
                [8, 9, 10],
                [9, 11, 10],
                // TRIANGLE_FAN with u8 indices
                [12, 13, 14],
                [12, 14, 15],
            ]
        );
        // Every strip triangle faces +z like the first.
        for t in 2..6 {
            assert!(m.triangle_cross(t)[2] > 0.0);
        }
    }

    #[test]
    fn strip_stitching_triangles_are_dropped() {
        assert_eq!(
            assemble(Mode::TriangleStrip, &[0, 1, 2, 2, 3, 4], 4),
            vec![[0, 1, 2], [2, 4, 3]]
        );
        assert_eq!(
            assemble(Mode::TriangleFan, &[0, 1], 0),
            Vec::<[u32; 3]>::new()
        );
        assert_eq!(assemble(Mode::Triangles, &[0, 1, 2, 3], 1), vec![[0, 1, 2]]);
    }

    #[test]
    fn quantized_positions() {
        // KHR_mesh_quantization: normalized u16 and plain i8 positions.
        let mut buffer = Vec::new();
        for v in [0u16, 0, 0, 65535, 0, 0, 0, 65535, 0] {
            buffer.extend_from_slice(&v.to_le_bytes());
        }
        buffer.extend_from_slice(&[0u8, 0, 0, 0, 0xFE, 0, 0, 0, 3, 0, 0, 0]);
        let doc = gltf_doc(
            &buffer,
            r#""extensionsUsed":["KHR_mesh_quantization"],"extensionsRequired":["KHR_mesh_quantization"],
               "bufferViews":[{"buffer":0,"byteLength":18},{"buffer":0,"byteOffset":18,"byteLength":12,"byteStride":4}],
               "accessors":[{"bufferView":0,"componentType":5123,"normalized":true,"count":3,"type":"VEC3"},
                            {"bufferView":1,"componentType":5120,"count":3,"type":"VEC3"}],
               "meshes":[{"primitives":[{"attributes":{"POSITION":0}},{"attributes":{"POSITION":1}}]}]"#,
        );
        let m = read(&doc, None).unwrap();
        assert_eq!(
            m.positions(),
            &[
                [0., 0., 0.],
                [1., 0., 0.],
                [0., 1., 0.],
                [0., 0., 0.],
                [-2., 0., 0.],
                [3., 0., 0.]
            ]
        );
    }

    #[test]
    fn triangle_index_count_not_a_multiple_of_3_issue_15() {
        // 11 indices used to be truncated silently to 3 triangles.
        let mut buffer = f32_bytes(&[0., 0., 0., 1., 0., 0., 1., 1., 0., 0., 1., 0.]);
        for i in [0u16, 1, 2, 0, 2, 3, 0, 1, 2, 0, 1] {
            buffer.extend_from_slice(&i.to_le_bytes());
        }
        let doc = gltf_doc(
            &buffer,
            r#""bufferViews":[{"buffer":0,"byteLength":48},{"buffer":0,"byteOffset":48,"byteLength":22}],
            "accessors":[{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
                         {"bufferView":1,"componentType":5123,"count":11,"type":"SCALAR"}],
            "meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}]"#,
        );
        let e = read(&doc, None).unwrap_err();
        assert_eq!(
            e.kind,
            ParseErrorKind::Invalid(
                "meshes[0].primitives[0] has 11 indices, not a multiple of 3 as TRIANGLES needs"
                    .into()
            ),
            "{e}"
        );
    }

    #[cfg(unix)]
    #[test]
    fn buffer_uri_symlinks_and_non_files_are_refused_issue_15() {
        let dir = std::env::temp_dir().join(format!("cqhb-gltf-link-{}", std::process::id()));
        let outside = std::env::temp_dir().join(format!("cqhb-gltf-secret-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        std::fs::create_dir_all(&outside).unwrap();
        let mut secret = square_buffer();
        secret.extend_from_slice(b"root:x:0:0:SECRET");
        std::fs::write(outside.join("passwd"), &secret).unwrap();
        std::fs::write(dir.join("square.bin"), square_buffer()).unwrap();
        std::os::unix::fs::symlink(outside.join("passwd"), dir.join("link.bin")).unwrap();
        std::os::unix::fs::symlink(&outside, dir.join("linkdir")).unwrap();
        let doc = |uri: &str, len: usize| {
            format!(
                r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"byteLength":{len},"uri":"{uri}"}}],{SQUARE_VIEWS}}}"#
            )
        };
        assert_eq!(
            read(doc("square.bin", 60).as_bytes(), Some(&dir))
                .unwrap()
                .n_triangles(),
            2
        );
        for (uri, what) in [
            ("link.bin", "a symbolic link"),
            ("linkdir/passwd", "a symbolic link"),
            ("sub", "a directory"),
        ] {
            let e = read(doc(uri, secret.len()).as_bytes(), Some(&dir)).unwrap_err();
            let message = e.to_string();
            assert!(
                matches!(e.kind, ParseErrorKind::Unsupported(_)),
                "{uri}: {e}"
            );
            assert!(message.contains(what), "{uri}: {message}");
            assert!(
                !message.contains("SECRET") && !message.contains("root:"),
                "{message}"
            );
        }
        std::fs::remove_dir_all(&dir).unwrap();
        std::fs::remove_dir_all(&outside).unwrap();
    }

    #[test]
    fn external_buffers_relative_to_base_dir() {
        let dir = std::env::temp_dir().join(format!("cqhb-gltf-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("sub dir")).unwrap();
        std::fs::write(dir.join("sub dir/square.bin"), square_buffer()).unwrap();
        let doc = format!(
            r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"byteLength":60,"uri":"sub%20dir/square.bin"}}],{SQUARE_VIEWS}}}"#
        );
        let m = read(doc.as_bytes(), Some(&dir)).unwrap();
        assert_eq!(m.n_triangles(), 2);
        // Without a folder: unsupported, naming the uri.
        let e = read(doc.as_bytes(), None).unwrap_err();
        let ParseErrorKind::Unsupported(message) = &e.kind else {
            panic!("{e}")
        };
        assert!(message.contains("sub%20dir/square.bin"), "{message}");
        // Refused whatever the folder.
        for uri in [
            "../square.bin",
            "sub%20dir/../../x.bin",
            "/etc/passwd",
            "file:///etc/passwd",
            "C:\\x.bin",
            "http://example.com/x.bin",
        ] {
            let doc = doc.replace("sub%20dir/square.bin", &uri.replace('\\', "\\\\"));
            let e = read(doc.as_bytes(), Some(&dir)).unwrap_err();
            assert!(
                matches!(e.kind, ParseErrorKind::Unsupported(_)),
                "{uri}: {e}"
            );
        }
        // A missing file is invalid, naming it.
        let doc = doc.replace("square.bin", "missing.bin");
        let e = read(doc.as_bytes(), Some(&dir)).unwrap_err();
        assert!(e.to_string().contains("missing.bin"), "{e}");
        // A file shorter than byteLength.
        std::fs::write(dir.join("sub dir/missing.bin"), [0u8; 10]).unwrap();
        let e = read(doc.as_bytes(), Some(&dir)).unwrap_err();
        assert!(e.to_string().contains("byteLength"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn glb_reader_handles_foreign_layouts() {
        // A GLB with an unknown chunk after BIN and a NUL-padded JSON chunk.
        let mesh = sample_mesh();
        let glb = write_glb(&mesh, &WriteOptions::default());
        let json_len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
        let mut json = glb[20..20 + json_len].to_vec();
        while json.last() == Some(&b' ') {
            json.pop();
        }
        json.resize(json.len().next_multiple_of(4) + 4, 0);
        let mut out = b"glTF\x02\0\0\0\0\0\0\0".to_vec();
        out.extend_from_slice(&(json.len() as u32).to_le_bytes());
        out.extend_from_slice(b"JSON");
        out.extend_from_slice(&json);
        out.extend_from_slice(&glb[20 + json_len..]);
        out.extend_from_slice(&4u32.to_le_bytes());
        out.extend_from_slice(b"XTRA1234");
        let len = out.len() as u32;
        out[8..12].copy_from_slice(&len.to_le_bytes());
        assert_eq!(
            read(&out, None).unwrap().positions(),
            read(&glb, None).unwrap().positions()
        );
    }

    // -- malformed input ---------------------------------------------------------

    #[test]
    fn empty_and_not_gltf() {
        assert_eq!(err(b"").kind, ParseErrorKind::Empty);
        assert_eq!(err(b" \n\t").kind, ParseErrorKind::Empty);
        for bad in [
            &b"hello"[..],
            b"[1, 2, 3]",
            b"\x00\x01\x02",
            b"gLTF\x02\0\0\0",
            b"glT",
        ] {
            assert!(
                matches!(err(bad).kind, ParseErrorKind::BadMagic { .. }),
                "{bad:?}"
            );
        }
        // JSON, but not glTF.
        let e = err(br#"{"hello": [1, 2]}"#);
        assert!(matches!(e.kind, ParseErrorKind::Invalid(_)), "{e}");
        assert_eq!(e.position, Position::Line(1));
        let e = err(b"{\n\"asset\": {\"version\": \"2.0\"},\n\"meshes\": [");
        assert!(matches!(e.kind, ParseErrorKind::Truncated { .. }), "{e}");
        let e = err(b"{\"asset\": {\"version\": \"2.0\"},\n\"meshes\": 12 ]");
        assert_eq!(e.position, Position::Line(2));
        // A valid document with nothing to read.
        assert_eq!(
            err(br#"{"asset": {"version": "2.0"}}"#).kind,
            ParseErrorKind::Mesh(MeshError::NoTriangles)
        );
    }

    #[test]
    fn glb_with_bad_length_fields() {
        let glb = write_glb(&sample_mesh(), &WriteOptions::default());
        let with = |at: usize, value: u32| {
            let mut g = glb.clone();
            g[at..at + 4].copy_from_slice(&value.to_le_bytes());
            read(&g, None).unwrap_err()
        };
        let total = glb.len() as u32;
        let e = with(8, total + 1);
        assert_eq!(e.position, Position::Byte(8));
        assert!(matches!(e.kind, ParseErrorKind::Truncated { .. }), "{e}");
        let e = with(8, total - 4);
        assert!(matches!(e.kind, ParseErrorKind::Invalid(_)), "{e}");
        for length in [0, 11, 12] {
            assert!(matches!(with(8, length).kind, ParseErrorKind::Invalid(_)));
        }
        // JSON chunk longer than the file.
        let e = with(12, total);
        assert_eq!(e.position, Position::Byte(12));
        assert!(matches!(e.kind, ParseErrorKind::Truncated { .. }), "{e}");
        let e = with(12, u32::MAX);
        assert!(matches!(e.kind, ParseErrorKind::Truncated { .. }), "{e}");
        // Version and chunk type.
        assert!(matches!(with(4, 1).kind, ParseErrorKind::Unsupported(_)));
        assert!(matches!(
            with(16, CHUNK_BIN).kind,
            ParseErrorKind::Invalid(_)
        ));
        // Header cut short, chunk header cut short.
        let e = err(b"glTF\x02\0\0\0");
        assert!(matches!(e.kind, ParseErrorKind::Truncated { .. }), "{e}");
        let e = err(b"glTF\x02\0\0\0\x10\0\0\0\x04\0\0\0");
        assert_eq!(e.position, Position::Byte(12));
        // The fixture: header length field far beyond the file.
        let fixture = b"glTF\x02\0\0\0\0\0\0\x40\0\0\0\x20JSON{}";
        assert!(matches!(
            err(fixture).kind,
            ParseErrorKind::Truncated { .. }
        ));
    }

    #[test]
    fn accessor_or_view_past_the_buffer_end() {
        // Accessor 0 claims 5 vertices in a 48-byte view.
        let doc = square_with(r#""nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]"#);
        let text = String::from_utf8(doc).unwrap();
        let e = err(text.replacen(r#""count":4"#, r#""count":5"#, 1).as_bytes());
        let ParseErrorKind::Invalid(message) = &e.kind else {
            panic!("{e}")
        };
        assert!(message.contains("accessor 0"), "{message}");
        // A view longer than its buffer.
        let e = err(text
            .replacen(r#""byteLength":48"#, r#""byteLength":4800"#, 1)
            .as_bytes());
        let ParseErrorKind::Invalid(message) = &e.kind else {
            panic!("{e}")
        };
        assert!(
            message.contains("accessor 0") && message.contains("bufferView 0"),
            "{message}"
        );
        // Offsets that overflow.
        let e = err(text
            .replacen(
                r#""count":4"#,
                r#""count":4,"byteOffset":18446744073709551615"#,
                1,
            )
            .as_bytes());
        assert!(matches!(e.kind, ParseErrorKind::Invalid(_)), "{e}");
        let e = err(text
            .replacen(r#""count":6"#, r#""count":18446744073709551615"#, 1)
            .as_bytes());
        assert!(matches!(e.kind, ParseErrorKind::Invalid(_)), "{e}");
        // A stride smaller than the element.
        let e = err(text
            .replacen(r#""byteLength":48"#, r#""byteLength":48,"byteStride":8"#, 1)
            .as_bytes());
        assert!(e.to_string().contains("byteStride"), "{e}");
        // The buffer's data shorter than its byteLength.
        let e = err(text
            .replacen(r#""byteLength":60"#, r#""byteLength":64"#, 1)
            .as_bytes());
        assert!(e.to_string().contains("byteLength 64"), "{e}");
        // The fixture.
        let fixture = br#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":12,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAA"}],"bufferViews":[{"buffer":0,"byteLength":12}],"accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[0,0,0]}],"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}],"scene":0}"#;
        assert!(err(fixture).to_string().contains("accessor 0"));
    }

    #[test]
    fn index_out_of_range() {
        let mut buffer = square_buffer();
        buffer[48 + 10] = 7;
        let doc = gltf_doc(&buffer, SQUARE_VIEWS);
        assert_eq!(
            err(&doc).kind,
            ParseErrorKind::IndexOutOfRange {
                face: 1,
                index: 7,
                n_vertices: 4,
                one_based: false
            }
        );
    }

    #[test]
    fn bad_references_are_errors_not_panics() {
        let text = String::from_utf8(square_with(
            r#""nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]"#,
        ))
        .unwrap();
        for (from, to) in [
            (r#""POSITION":0"#, r#""POSITION":9"#),
            (r#""indices":1"#, r#""indices":9"#),
            (r#""bufferView":1"#, r#""bufferView":9"#),
            (r#""mesh":0"#, r#""mesh":9"#),
            (r#""nodes":[0]"#, r#""nodes":[9]"#),
            (r#""buffer":0"#, r#""buffer":9"#),
            (r#""mode":4"#, r#""mode":4"#),
            (r#""indices":1"#, r#""indices":1,"mode":99"#),
            (r#""componentType":5123"#, r#""componentType":5126"#),
            (r#""componentType":5123"#, r#""componentType":5122"#),
            (r#""type":"VEC3""#, r#""type":"VEC2""#),
            (r#""type":"SCALAR""#, r#""type":"VEC3""#),
        ] {
            let doc = text.replacen(from, to, 1);
            if doc == text {
                continue;
            }
            let e = err(doc.as_bytes());
            assert!(matches!(e.kind, ParseErrorKind::Invalid(_)), "{to}: {e}");
        }
    }

    #[test]
    fn node_cycles_and_shared_children() {
        for nodes in [
            r#""nodes":[{"mesh":0,"children":[1]},{"children":[0]}],"scenes":[{"nodes":[0]}]"#,
            r#""nodes":[{"mesh":0,"children":[0]}],"scenes":[{"nodes":[0]}]"#,
            r#""nodes":[{"children":[1,1]},{"mesh":0}],"scenes":[{"nodes":[0]}]"#,
            r#""nodes":[{"mesh":0}],"scenes":[{"nodes":[0,0]}]"#,
        ] {
            let e = err(&square_with(nodes));
            assert!(e.to_string().contains("reached twice"), "{nodes}: {e}");
        }
    }

    #[test]
    fn unsupported_features() {
        let text = String::from_utf8(square_with(
            r#""nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]"#,
        ))
        .unwrap();
        let unsupported = |doc: String| {
            let e = err(doc.as_bytes());
            assert!(matches!(e.kind, ParseErrorKind::Unsupported(_)), "{e}");
        };
        unsupported(text.replacen(
            r#""count":4,"#,
            r#""count":4,"sparse":{"count":1,"indices":{"bufferView":1,"componentType":5123},"values":{"bufferView":0}},"#,
            1,
        ));
        unsupported(text.replacen(r#""bufferView":0,"#, "", 1));
        unsupported(text.replacen(
            r#""asset""#,
            r#""extensionsRequired":["KHR_draco_mesh_compression"],"asset""#,
            1,
        ));
        unsupported(text.replacen("base64,", ",", 1));
        unsupported(text.replacen(r#""componentType":5126"#, r#""componentType":5125"#, 1));
        // Extensions that do not touch the geometry are fine.
        let ok = text.replacen(
            r#""asset""#,
            r#""extensionsUsed":["KHR_materials_unlit","KHR_texture_basisu"],"extensionsRequired":["KHR_materials_unlit","KHR_texture_basisu"],"asset""#,
            1,
        );
        assert_eq!(read(ok.as_bytes(), None).unwrap().n_triangles(), 2);
    }

    #[test]
    fn non_finite_positions() {
        let mut buffer = square_buffer();
        buffer[12..16].copy_from_slice(&f32::NAN.to_le_bytes());
        assert_eq!(
            err(&gltf_doc(&buffer, SQUARE_VIEWS)).kind,
            ParseErrorKind::NonFinite { vertex: 1 }
        );
        // Finite in the file, infinite after composing nine scales of 3e38.
        let mut nodes: Vec<String> = (1..9)
            .map(|c| format!(r#"{{"scale":[3e38,1,1],"children":[{c}]}}"#))
            .collect();
        nodes.push(r#"{"mesh":0,"scale":[3e38,1,1]}"#.into());
        let doc = square_with(&format!(
            r#""nodes":[{}],"scenes":[{{"nodes":[0]}}]"#,
            nodes.join(",")
        ));
        // The composed matrix holds ∞, so even the origin becomes NaN (∞ · 0).
        assert_eq!(err(&doc).kind, ParseErrorKind::NonFinite { vertex: 0 });
    }

    #[test]
    fn only_points_and_lines() {
        let text = String::from_utf8(square_with(
            r#""nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]"#,
        ))
        .unwrap();
        for mode in [0, 1, 2, 3] {
            let doc = text.replacen(
                r#""indices":1"#,
                &format!(r#""indices":1,"mode":{mode}"#),
                1,
            );
            assert_eq!(
                err(doc.as_bytes()).kind,
                ParseErrorKind::Mesh(MeshError::NoTriangles)
            );
        }
    }

    #[test]
    fn uri_helpers() {
        assert_eq!(percent_decode("a%20b%2Fc").as_deref(), Some("a b/c"));
        assert_eq!(percent_decode("bad%2"), None);
        assert_eq!(percent_decode("bad%zz"), None);
        assert_eq!(percent_decode("%FF"), None);
        assert_eq!(percent_decode("%+1"), None);
        // A multi-byte character where "data:" would end.
        let doc = String::from_utf8(square_with(r#""nodes":[{"mesh":0}]"#))
            .unwrap()
            .replacen("data:application", "data\u{e9}application", 1);
        assert!(matches!(
            err(doc.as_bytes()).kind,
            ParseErrorKind::Unsupported(_)
        ));
    }

    #[test]
    fn output_budget_is_enforced() {
        let doc = square_with(r#""nodes":[{"mesh":0}]"#);
        let root = parse_json(&doc, FORMAT_GLTF, None).unwrap();
        let mut reader = Reader::new(FORMAT_GLTF, root, None, None, doc.len());
        let limit = OUTPUT_BASE + OUTPUT_PER_INPUT_BYTE * doc.len() as u64;
        reader.produce(limit as usize - 10, "x").unwrap();
        let e = reader.produce(11, "vertices").unwrap_err();
        assert!(matches!(
            e.kind,
            ParseErrorKind::CountTooLarge { what: "vertices", max, .. } if max == limit
        ));
    }

    // -- never panic -------------------------------------------------------------

    fn valid_glb() -> Vec<u8> {
        let mesh = TriMesh::new(
            vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, 0.0, 1.0],
            ],
            vec![[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]],
        )
        .unwrap();
        write_glb(&mesh, &with_colors(&mesh))
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        #[test]
        fn random_bytes_never_panic(
            prefix in prop::sample::select(vec![&b""[..], b"glTF", b"glTF\x02\0\0\0", b"{"]),
            tail in prop::collection::vec(any::<u8>(), 0..512),
        ) {
            let mut bytes = prefix.to_vec();
            bytes.extend(tail);
            let _ = read(&bytes, None);
        }

        #[test]
        fn mutated_glb_never_panics(at in any::<prop::sample::Index>(), byte in any::<u8>()) {
            let mut glb = valid_glb();
            let i = at.index(glb.len());
            glb[i] = byte;
            if let Ok(m) = read(&glb, None) {
                prop_assert!(m.n_triangles() > 0);
            }
        }

        #[test]
        fn mutated_numbers_in_the_json_never_panic(at in any::<prop::sample::Index>(), digit in 0u8..10) {
            // Changing one digit of the JSON explores counts, offsets and indices.
            let mut glb = valid_glb();
            let json_len = u32::from_le_bytes([glb[12], glb[13], glb[14], glb[15]]) as usize;
            let digits: Vec<usize> = (20..20 + json_len).filter(|&i| glb[i].is_ascii_digit()).collect();
            let i = digits[at.index(digits.len())];
            glb[i] = b'0' + digit;
            if let Ok(m) = read(&glb, None) {
                prop_assert!(m.n_triangles() > 0);
            }
        }
    }
}
