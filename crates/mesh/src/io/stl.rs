//! STL (stereolithography) reader and writer, ascii and binary.
//!
//! # What is read
//!
//! - Binary: an 80-byte header (ignored), a little-endian `u32` triangle
//!   count, then 50 bytes per triangle: a normal and three corners as
//!   little-endian `f32`, and a 2-byte attribute.
//! - Ascii: one or more `solid NAME … endsolid NAME` blocks of
//!   `facet normal nx ny nz / outer loop / vertex x y z … / endloop /
//!   endfacet`. Keywords are case-insensitive, white space (spaces, tabs,
//!   line breaks, `\r\n`) is free, the rest of a `solid` or `endsolid` line
//!   (the name, in any encoding) is skipped, and `normal …` may be left out.
//!   A loop of more than three vertices is fan-triangulated. Coordinates are
//!   parsed as `f64`.
//!
//! Detection: the input is binary when `84 + 50·count` equals its length
//! (this rule wins, since many binary files start their header with
//! `solid`); otherwise ascii when it starts with `solid` (after white space,
//! any case) and holds no NUL byte (text never does, binary data nearly
//! always does); otherwise, with at least 84 bytes, a binary file whose size
//! disagrees with its count; shorter inputs are not STL.
//!
//! STL stores every triangle corner separately; the reader welds corners
//! whose coordinates are identical (bit for bit as `f64`, with `-0.0` equal
//! to `0.0`) into one vertex, numbering vertices in order of first
//! appearance. Triangles keep the file order.
//!
//! # What is ignored
//!
//! Facet normals (they are recomputed from the corners when needed; a NaN
//! normal is no error), the binary header and attribute bytes, and solid
//! names.
//!
//! # Error policy
//!
//! Ascii errors name the 1-based line, binary errors the 0-based byte offset.
//! A NaN or infinite coordinate is [`ParseErrorKind::NonFinite`], whose
//! `vertex` is the corner counted in file order (`3·triangle + corner` for
//! triangles). A binary count that the input cannot hold is
//! [`ParseErrorKind::CountTooLarge`], checked before anything is reserved;
//! a binary input longer than its count says is
//! [`ParseErrorKind::TrailingBytes`]; both name byte 80, where the count is.
//! A UTF-8 byte order mark before `solid` is skipped.
//! An ascii file must end with `endsolid` ([`ParseErrorKind::Truncated`]
//! otherwise), and only white space or another `solid` may follow it.
//!
//! # Precision
//!
//! Both writers store coordinates as `f32`: each coordinate comes back with
//! a relative error of at most 2⁻²⁴ ≈ 6e-8 (for magnitudes between
//! `f32::MIN_POSITIVE` ≈ 1.2e-38 and `f32::MAX` ≈ 3.4e38; smaller ones have
//! an absolute error of at most 7e-46, larger ones are clamped to
//! ±`f32::MAX`). Vertices closer than that may be welded into one on
//! reading, and unreferenced vertices are lost, so a written mesh can come
//! back with fewer, renumbered vertices; the triangles and their corner
//! order are kept. Ascii files hold each `f32` value as the shortest decimal
//! that parses back to its exact `f64` value (`0.1` is written
//! `0.10000000149011612`), so a reader that parses `f32` gets the binary
//! value, this reader (which parses `f64`) keeps the bound above, and the
//! ascii and binary files of one mesh read back identically. Vertex colours
//! cannot be stored.

use std::collections::HashMap;
use std::collections::hash_map::Entry;

use crate::error::{ParseError, ParseErrorKind, Position, snippet};
use crate::io::text::{push_f64, strip_bom};
use crate::io::{Encoding, WriteOptions, fan_triangulate, finish};
use crate::trimesh::TriMesh;
use crate::vec3::{cross, normalize, sub};

/// Format name used in errors.
const FORMAT: &str = "STL";

/// Size of the binary header plus the triangle count.
const BINARY_HEADER: usize = 84;

/// Size of one binary triangle record.
const RECORD: usize = 50;

/// Parses an STL file (ascii or binary) from bytes, welding identical corners.
///
/// See the [module documentation](self) for how the encoding is detected,
/// what is ignored and the error policy.
///
/// # Errors
/// A [`ParseError`] naming the line (ascii) or byte offset (binary):
/// [`ParseErrorKind::Empty`], [`ParseErrorKind::BadMagic`] for a short input
/// that is neither, [`ParseErrorKind::CountTooLarge`] or
/// [`ParseErrorKind::TrailingBytes`] for a binary input longer than its
/// count says, [`ParseErrorKind::NonFinite`], [`ParseErrorKind::BadToken`],
/// [`ParseErrorKind::Truncated`], [`ParseErrorKind::TooFewVertices`], …
pub fn read(bytes: &[u8]) -> Result<TriMesh, ParseError> {
    if bytes.iter().all(u8::is_ascii_whitespace) {
        return Err(ParseError::new(
            FORMAT,
            Position::Whole,
            ParseErrorKind::Empty,
        ));
    }
    let declared = bytes
        .get(80..BINARY_HEADER)
        .and_then(|b| b.first_chunk::<4>())
        .map(|b| u32::from_le_bytes(*b));
    let needed = declared.map(|n| BINARY_HEADER as u64 + RECORD as u64 * u64::from(n));
    if needed == Some(bytes.len() as u64) {
        return read_binary(bytes, declared.unwrap_or(0));
    }
    let text = strip_bom(bytes).trim_ascii_start();
    let solid = text.len() >= 5 && text[..5].eq_ignore_ascii_case(b"solid");
    if solid && (declared.is_none() || !bytes.contains(&0)) {
        return read_ascii(bytes);
    }
    match (declared, needed) {
        (Some(n), Some(needed)) => {
            let held = ((bytes.len() - BINARY_HEADER) / RECORD) as u64;
            let kind = if needed > bytes.len() as u64 {
                ParseErrorKind::CountTooLarge {
                    what: "triangles",
                    declared: u64::from(n),
                    max: held,
                    len: bytes.len(),
                }
            } else {
                ParseErrorKind::TrailingBytes {
                    what: "triangles",
                    declared: u64::from(n),
                    extra: bytes.len() as u64 - needed,
                }
            };
            Err(ParseError::new(FORMAT, Position::Byte(80), kind))
        }
        _ => Err(ParseError::new(
            FORMAT,
            Position::Whole,
            ParseErrorKind::BadMagic {
                format: FORMAT,
                detail: format!(
                    "the {}-byte input neither starts with `solid` nor holds an 84-byte binary header",
                    bytes.len()
                ),
            },
        )),
    }
}

/// Welds identical corners into vertices numbered in order of first appearance.
#[derive(Debug, Default)]
struct Welder {
    index: HashMap<[u64; 3], u32>,
    positions: Vec<[f64; 3]>,
}

impl Welder {
    fn with_capacity(n: usize) -> Self {
        Welder {
            index: HashMap::with_capacity(n),
            positions: Vec::with_capacity(n),
        }
    }

    /// The vertex at `p` (finite), or `None` when there are more than `u32::MAX` vertices.
    fn vertex(&mut self, p: [f64; 3]) -> Option<u32> {
        // Adding +0.0 turns -0.0 into +0.0 and leaves every other value alone.
        let key = p.map(|x| (x + 0.0).to_bits());
        match self.index.entry(key) {
            Entry::Occupied(e) => Some(*e.get()),
            Entry::Vacant(e) => {
                let i = u32::try_from(self.positions.len()).ok()?;
                self.positions.push(p);
                e.insert(i);
                Some(i)
            }
        }
    }
}

/// The error for a mesh with more vertices than `u32` indices can address.
fn too_many_vertices(position: Position) -> ParseError {
    ParseError::new(
        FORMAT,
        position,
        ParseErrorKind::Unsupported(format!("more than {} distinct vertices", u32::MAX)),
    )
}

fn read_binary(bytes: &[u8], count: u32) -> Result<TriMesh, ParseError> {
    // The caller checked that `84 + 50·count` is the input length.
    let n = count as usize;
    // A closed mesh has about half as many vertices as triangles; the map
    // grows if there are more.
    let mut welder = Welder::with_capacity(n / 2 + 3);
    let mut triangles = Vec::with_capacity(n);
    let f32_at = |at: usize| -> Result<f32, ParseError> {
        bytes
            .get(at..)
            .and_then(|b| b.first_chunk::<4>())
            .map(|b| f32::from_le_bytes(*b))
            .ok_or_else(|| {
                ParseError::new(
                    FORMAT,
                    Position::Byte(at),
                    ParseErrorKind::Truncated {
                        expected: "a 4-byte coordinate".to_string(),
                    },
                )
            })
    };
    for t in 0..n {
        let record = BINARY_HEADER + RECORD * t;
        let mut tri = [0u32; 3];
        for (k, slot) in tri.iter_mut().enumerate() {
            let corner = record + 12 + 12 * k;
            let mut p = [0.0; 3];
            for (j, x) in p.iter_mut().enumerate() {
                let at = corner + 4 * j;
                let v = f32_at(at)?;
                if !v.is_finite() {
                    return Err(ParseError::new(
                        FORMAT,
                        Position::Byte(at),
                        ParseErrorKind::NonFinite { vertex: 3 * t + k },
                    ));
                }
                *x = f64::from(v);
            }
            *slot = welder
                .vertex(p)
                .ok_or_else(|| too_many_vertices(Position::Byte(corner)))?;
        }
        triangles.push(tri);
    }
    finish(FORMAT, welder.positions, triangles)
}

/// Splits ascii input into white-space separated tokens, tracking line numbers.
#[derive(Debug)]
struct Tokens<'a> {
    bytes: &'a [u8],
    pos: usize,
    /// 1-based line of `pos`.
    line: usize,
    /// 1-based line of the last token returned (1 before the first).
    last: usize,
}

impl<'a> Tokens<'a> {
    fn new(bytes: &'a [u8]) -> Self {
        Tokens {
            bytes,
            pos: bytes.len() - strip_bom(bytes).len(),
            line: 1,
            last: 1,
        }
    }

    /// The next token and its line.
    fn next(&mut self) -> Option<(&'a [u8], usize)> {
        while let Some(&b) = self.bytes.get(self.pos) {
            if !b.is_ascii_whitespace() {
                break;
            }
            // `\n`, `\r\n` and a lone `\r` each end one line.
            if b == b'\n' || (b == b'\r' && self.bytes.get(self.pos + 1) != Some(&b'\n')) {
                self.line += 1;
            }
            self.pos += 1;
        }
        let start = self.pos;
        while self
            .bytes
            .get(self.pos)
            .is_some_and(|b| !b.is_ascii_whitespace())
        {
            self.pos += 1;
        }
        if self.pos == start {
            return None;
        }
        self.last = self.line;
        Some((&self.bytes[start..self.pos], self.line))
    }

    /// Skips the rest of the current line (up to, not including, its line break).
    fn skip_line(&mut self) {
        while self
            .bytes
            .get(self.pos)
            .is_some_and(|&b| b != b'\n' && b != b'\r')
        {
            self.pos += 1;
        }
    }

    fn error(&self, line: usize, kind: ParseErrorKind) -> ParseError {
        ParseError::new(FORMAT, Position::Line(line), kind)
    }

    /// The next token, or a "truncated" error (at the line of the last
    /// token) naming what was expected.
    fn need(&mut self, expected: &str) -> Result<(&'a [u8], usize), ParseError> {
        self.next().ok_or_else(|| {
            self.error(
                self.last,
                ParseErrorKind::Truncated {
                    expected: expected.to_string(),
                },
            )
        })
    }

    /// The next token, which must be the keyword `word` (any case).
    fn keyword(&mut self, word: &str) -> Result<(), ParseError> {
        let (t, line) = self.need(&format!("`{word}`"))?;
        if t.eq_ignore_ascii_case(word.as_bytes()) {
            Ok(())
        } else {
            Err(bad_token(line, &format!("`{word}`"), t))
        }
    }

    /// The next token as a number.
    fn number(&mut self, expected: &str) -> Result<(f64, usize), ParseError> {
        let (t, line) = self.need(expected)?;
        std::str::from_utf8(t)
            .ok()
            .and_then(|s| s.parse::<f64>().ok())
            .map(|x| (x, line))
            .ok_or_else(|| bad_token(line, expected, t))
    }
}

/// A "bad token" error at `line`.
fn bad_token(line: usize, expected: &str, found: &[u8]) -> ParseError {
    ParseError::new(
        FORMAT,
        Position::Line(line),
        ParseErrorKind::BadToken {
            expected: expected.to_string(),
            found: snippet(&String::from_utf8_lossy(found)),
        },
    )
}

fn read_ascii(bytes: &[u8]) -> Result<TriMesh, ParseError> {
    let mut tokens = Tokens::new(bytes);
    let mut welder = Welder::default();
    let mut triangles = Vec::new();
    let mut polygon: Vec<u32> = Vec::new();
    let mut corners = 0usize;
    let mut facets = 0usize;
    while let Some((t, line)) = tokens.next() {
        if !t.eq_ignore_ascii_case(b"solid") {
            let expected = if facets == 0 && triangles.is_empty() {
                "`solid`"
            } else {
                "`solid` or the end of the input"
            };
            return Err(bad_token(line, expected, t));
        }
        tokens.skip_line();
        loop {
            let (t, line) = tokens.need("`facet` or `endsolid`")?;
            if t.eq_ignore_ascii_case(b"endsolid") {
                tokens.skip_line();
                break;
            }
            if !t.eq_ignore_ascii_case(b"facet") {
                return Err(bad_token(line, "`facet` or `endsolid`", t));
            }
            let (mut t, mut line) = tokens.need("`normal` or `outer`")?;
            if t.eq_ignore_ascii_case(b"normal") {
                for _ in 0..3 {
                    tokens.number("a normal component")?;
                }
                (t, line) = tokens.need("`outer`")?;
            }
            if !t.eq_ignore_ascii_case(b"outer") {
                return Err(bad_token(line, "`outer`", t));
            }
            tokens.keyword("loop")?;
            polygon.clear();
            let end_line = loop {
                let (t, line) = tokens.need("`vertex` or `endloop`")?;
                if t.eq_ignore_ascii_case(b"endloop") {
                    break line;
                }
                if !t.eq_ignore_ascii_case(b"vertex") {
                    return Err(bad_token(line, "`vertex` or `endloop`", t));
                }
                let mut p = [0.0; 3];
                for x in &mut p {
                    let (v, line) = tokens.number("a coordinate")?;
                    if !v.is_finite() {
                        return Err(
                            tokens.error(line, ParseErrorKind::NonFinite { vertex: corners })
                        );
                    }
                    *x = v;
                }
                polygon.push(
                    welder
                        .vertex(p)
                        .ok_or_else(|| too_many_vertices(Position::Line(line)))?,
                );
                corners += 1;
            };
            if polygon.len() < 3 {
                return Err(tokens.error(
                    end_line,
                    ParseErrorKind::TooFewVertices {
                        face: facets,
                        count: polygon.len(),
                    },
                ));
            }
            fan_triangulate(&polygon, &mut triangles);
            tokens.keyword("endfacet")?;
            facets += 1;
        }
    }
    finish(FORMAT, welder.positions, triangles)
}

/// Rounds a finite coordinate to `f32`, clamping magnitudes beyond `f32::MAX`.
fn to_f32(x: f64) -> f32 {
    let v = x as f32;
    if v.is_finite() {
        v
    } else {
        f32::MAX.copysign(v)
    }
}

/// Unit normal of triangle `t` from the `f64` cross product; zero when degenerate.
fn facet_normal(mesh: &TriMesh, t: usize) -> [f64; 3] {
    let [p0, p1, p2] = mesh.corners(t);
    let (e1, e2) = (sub(p1, p0), sub(p2, p0));
    let n = normalize(cross(e1, e2));
    if n.iter().all(|x| x.is_finite()) {
        return n;
    }
    // The cross product overflowed (or an edge did): scale the edges first.
    let s = e1.iter().chain(&e2).fold(0.0f64, |m, x| m.max(x.abs()));
    if s.is_finite() && s > 0.0 {
        let n = normalize(cross(e1.map(|x| x / s), e2.map(|x| x / s)));
        if n.iter().all(|x| x.is_finite()) {
            return n;
        }
    }
    [0.0; 3]
}

/// Serializes a mesh as STL: ascii for [`Encoding::Ascii`], binary (always
/// little endian) otherwise.
///
/// Each facet's normal is the normalized `f64` cross product
/// `(p1 − p0) × (p2 − p0)` (zero for a degenerate triangle). Coordinates are
/// stored as `f32` (see the [module documentation](self) for the tolerance);
/// vertex colours are not stored. A binary file holds at most `u32::MAX`
/// triangles; further ones are left out.
pub fn write(mesh: &TriMesh, options: &WriteOptions) -> Vec<u8> {
    match options.encoding {
        Encoding::Ascii => write_ascii(mesh),
        Encoding::BinaryLittleEndian | Encoding::BinaryBigEndian => write_binary(mesh),
    }
}

fn write_ascii(mesh: &TriMesh) -> Vec<u8> {
    let mut out = String::from("solid cqhb\n");
    let triple = |out: &mut String, p: [f64; 3]| {
        for (k, x) in p.into_iter().enumerate() {
            if k > 0 {
                out.push(' ');
            }
            push_f64(out, f64::from(to_f32(x)));
        }
    };
    for t in 0..mesh.n_triangles() {
        out.push_str("  facet normal ");
        triple(&mut out, facet_normal(mesh, t));
        out.push_str("\n    outer loop\n");
        for p in mesh.corners(t) {
            out.push_str("      vertex ");
            triple(&mut out, p);
            out.push('\n');
        }
        out.push_str("    endloop\n  endfacet\n");
    }
    out.push_str("endsolid cqhb\n");
    out.into_bytes()
}

fn write_binary(mesh: &TriMesh) -> Vec<u8> {
    let count = u32::try_from(mesh.n_triangles()).unwrap_or(u32::MAX);
    let n = count as usize;
    let mut out = Vec::with_capacity(BINARY_HEADER + RECORD * n);
    // The header must not start with `solid`, or other readers may take it for ascii.
    let mut header = [b' '; 80];
    let text = b"binary STL generated by cqhb";
    header[..text.len()].copy_from_slice(text);
    out.extend_from_slice(&header);
    out.extend_from_slice(&count.to_le_bytes());
    for t in 0..n {
        for p in std::iter::once(facet_normal(mesh, t)).chain(mesh.corners(t)) {
            for x in p {
                out.extend_from_slice(&to_f32(x).to_le_bytes());
            }
        }
        out.extend_from_slice(&[0, 0]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn kind_at(bytes: &[u8]) -> (ParseErrorKind, Position) {
        let e = read(bytes).unwrap_err();
        assert_eq!(e.format, "STL");
        (e.kind, e.position)
    }

    /// The unit cube as 12 triangles over 8 vertices, outward normals.
    fn cube() -> TriMesh {
        let p = (0..8)
            .map(|i| [f64::from(i & 1), f64::from((i >> 1) & 1), f64::from(i >> 2)])
            .collect();
        let t = vec![
            [0, 2, 1],
            [1, 2, 3],
            [4, 5, 6],
            [5, 7, 6],
            [0, 1, 4],
            [1, 5, 4],
            [2, 6, 3],
            [3, 6, 7],
            [0, 4, 2],
            [2, 4, 6],
            [1, 3, 5],
            [3, 7, 5],
        ];
        TriMesh::new(p, t).unwrap()
    }

    /// A mesh with awkward coordinates and no unreferenced vertices.
    fn awkward() -> TriMesh {
        TriMesh::new(
            vec![
                [0.1 + 0.2, -1e-30, 1.0 / 3.0],
                [1e30, 123.456, -0.0],
                [std::f64::consts::PI, 5e-20, -7.25e12],
                [2.0f64.sqrt(), -1.0, 123_456_789.123_456_79],
            ],
            vec![[0, 1, 2], [2, 3, 0], [3, 2, 1]],
        )
        .unwrap()
    }

    /// Corner positions per triangle agree within 1e-6 relative.
    fn assert_same_triangles(a: &TriMesh, b: &TriMesh) {
        assert_eq!(a.n_triangles(), b.n_triangles());
        for t in 0..a.n_triangles() {
            for (p, q) in a.corners(t).iter().zip(b.corners(t)) {
                for k in 0..3 {
                    let tol = 1e-6 * p[k].abs().max(f64::from(f32::MIN_POSITIVE));
                    assert!((p[k] - q[k]).abs() <= tol, "triangle {t}: {p:?} vs {q:?}");
                }
            }
        }
    }

    /// The cube as hand-formatted ascii, with varied case and white space.
    fn ascii_cube() -> String {
        let m = cube();
        let mut s = String::from("  solid   Cube made by hand\r\n");
        for t in 0..m.n_triangles() {
            let facet = if t % 2 == 0 { "facet" } else { "FACET" };
            s.push_str(&format!("\t{facet} normal 0 0 0\r\n  Outer Loop\n"));
            for p in m.corners(t) {
                s.push_str(&format!("   vertex\t{} {}  {}\n", p[0], p[1], p[2]));
            }
            s.push_str("endloop\nendfacet\n");
        }
        s.push_str("endsolid Cube made by hand\n\n");
        s
    }

    #[test]
    fn ascii_cube_welds_to_eight_vertices() {
        let m = read(ascii_cube().as_bytes()).unwrap();
        assert_eq!(m.n_triangles(), 12);
        assert_eq!(m.n_vertices(), 8);
        assert_same_triangles(&m, &cube());
        // Vertices are numbered in order of first appearance.
        assert_eq!(m.triangles()[0], [0, 1, 2]);
        assert_eq!(m.positions()[1], [0.0, 1.0, 0.0]);
    }

    #[test]
    fn ascii_multiple_solids_quads_and_missing_normal() {
        let text = b"solid a\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n\
            vertex 1 1 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid a\n\
            SOLID b\nfacet outer loop vertex 0 0 0 vertex -0 1 0 vertex 0 0 1e0 endloop endfacet\n\
            ENDSOLID";
        let m = read(text).unwrap();
        assert_eq!(m.triangles(), &[[0, 1, 2], [0, 2, 3], [0, 3, 4]]);
        assert_eq!(m.n_vertices(), 5);
    }

    #[test]
    fn negative_zero_is_welded_with_zero() {
        let text = b"solid\nfacet normal 0 0 0 outer loop vertex 0 0 0 vertex 1 0 0 vertex 0 1 0 endloop endfacet\n\
            facet normal 0 0 0 outer loop vertex -0.0 -0 0 vertex 0 0 1 vertex 1 0 0 endloop endfacet\nendsolid\n";
        let m = read(text).unwrap();
        assert_eq!(m.n_vertices(), 4);
        assert_eq!(m.triangles(), &[[0, 1, 2], [0, 3, 1]]);
    }

    /// A binary file of the given triangles whose header starts with `header`.
    fn binary(header: &[u8], triangles: &[[[f32; 3]; 3]]) -> Vec<u8> {
        let mut b = vec![0u8; 80];
        b[..header.len()].copy_from_slice(header);
        b.extend_from_slice(&(triangles.len() as u32).to_le_bytes());
        for tri in triangles {
            b.extend_from_slice(&[0; 12]);
            for p in tri {
                for x in p {
                    b.extend_from_slice(&x.to_le_bytes());
                }
            }
            b.extend_from_slice(&[0xab, 0xcd]);
        }
        b
    }

    #[test]
    fn binary_whose_header_starts_with_solid() {
        let tris = [
            [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            [[1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
        ];
        let b = binary(b"solid exported by a CAD tool", &tris);
        let m = read(&b).unwrap();
        assert_eq!(m.n_vertices(), 4);
        assert_eq!(m.triangles(), &[[0, 1, 2], [1, 3, 2]]);
        // So does a header made of nothing but `solid` text.
        let b = binary(
            &[b's', b'o', b'l', b'i', b'd', b' '].repeat(13)[..78],
            &[[[1.0; 3]; 3]],
        );
        assert_eq!(read(&b).unwrap().n_vertices(), 1);
        // With a wrong size and NUL bytes it is reported as a binary file.
        let mut b = binary(b"solid x", &tris);
        b.push(0);
        assert_eq!(
            kind_at(&b),
            (
                ParseErrorKind::TrailingBytes {
                    what: "triangles",
                    declared: 2,
                    extra: 1
                },
                Position::Byte(80)
            )
        );
    }

    #[test]
    fn round_trip_ascii_and_binary() {
        for m in [cube(), awkward()] {
            for encoding in [Encoding::Ascii, Encoding::BinaryLittleEndian] {
                let opts = WriteOptions {
                    vertex_colors: None,
                    encoding,
                };
                let back = read(&write(&m, &opts)).unwrap();
                assert_eq!(back.n_vertices(), m.n_vertices(), "{encoding:?}");
                assert_same_triangles(&back, &m);
            }
        }
    }

    #[test]
    fn ascii_and_binary_read_back_identically_within_f32_rounding() {
        let m = awkward();
        let ascii = WriteOptions {
            vertex_colors: None,
            encoding: Encoding::Ascii,
        };
        let a = read(&write(&m, &ascii)).unwrap();
        let b = read(&write(&m, &WriteOptions::default())).unwrap();
        assert_eq!(a, b);
        for (p, q) in m.positions().iter().zip(a.positions()) {
            for k in 0..3 {
                assert!((p[k] - q[k]).abs() <= 6e-8 * p[k].abs(), "{p:?} vs {q:?}");
            }
        }
        let text = String::from_utf8(write(&m, &ascii)).unwrap();
        assert!(
            text.contains(
                "vertex 0.30000001192092896 -1.0000000031710769e-30 0.3333333432674408\n"
            )
        );
    }

    #[test]
    fn written_files_look_right() {
        let m = cube();
        let bin = write(&m, &WriteOptions::default());
        assert_eq!(bin.len(), 84 + 50 * 12);
        assert!(!bin.starts_with(b"solid"));
        assert_eq!(&bin[80..84], &12u32.to_le_bytes());
        // The first normal is -z.
        let nz = f32::from_le_bytes([bin[92], bin[93], bin[94], bin[95]]);
        assert_eq!(nz, -1.0);
        let text = String::from_utf8(write(
            &m,
            &WriteOptions {
                vertex_colors: None,
                encoding: Encoding::Ascii,
            },
        ))
        .unwrap();
        assert!(text.starts_with(
            "solid cqhb\n  facet normal 0.0 0.0 -1.0\n    outer loop\n      vertex 0.0 0.0 0.0\n"
        ));
        assert!(text.ends_with("    endloop\n  endfacet\nendsolid cqhb\n"));
        // Degenerate triangles get a zero normal; huge coordinates are clamped.
        let d = TriMesh::new(
            vec![[1e300, 0.0, 0.0], [-1e300, 1e300, 0.0]],
            vec![[0, 1, 1]],
        )
        .unwrap();
        let bin = write(&d, &WriteOptions::default());
        assert_eq!(&bin[84..96], &[0; 12]);
        let back = read(&bin).unwrap();
        assert_eq!(back.positions()[0], [f64::from(f32::MAX), 0.0, 0.0]);
        let n = facet_normal(
            &TriMesh::new(
                vec![[-1e300, 0.0, 0.0], [1e300, 0.0, 0.0], [0.0, 1e300, 0.0]],
                vec![[0, 1, 2]],
            )
            .unwrap(),
            0,
        );
        assert_eq!(n, [0.0, 0.0, 1.0]);
    }

    #[test]
    fn empty_and_not_stl() {
        assert_eq!(kind_at(b""), (ParseErrorKind::Empty, Position::Whole));
        assert_eq!(
            kind_at(b"\n \r\n"),
            (ParseErrorKind::Empty, Position::Whole)
        );
        let (k, p) = kind_at(b"ply\nformat ascii 1.0\n");
        assert!(matches!(k, ParseErrorKind::BadMagic { format: "STL", .. }));
        assert_eq!(p, Position::Whole);
    }

    #[test]
    fn binary_count_checked_before_allocating() {
        let mut b = binary(b"header", &[[[0.0; 3]; 3]]);
        b[80..84].copy_from_slice(&u32::MAX.to_le_bytes());
        assert_eq!(
            kind_at(&b),
            (
                ParseErrorKind::CountTooLarge {
                    what: "triangles",
                    declared: u64::from(u32::MAX),
                    max: 1,
                    len: 134
                },
                Position::Byte(80)
            )
        );
        // Truncated in the middle of the second triangle.
        let b = binary(b"x", &[[[0.0; 3]; 3], [[1.0; 3]; 3]]);
        let (k, p) = kind_at(&b[..110]);
        assert!(matches!(
            k,
            ParseErrorKind::CountTooLarge {
                declared: 2,
                max: 0,
                ..
            }
        ));
        assert_eq!(p, Position::Byte(80));
        // Too long.
        let mut b = binary(b"x", &[[[0.0; 3]; 3]]);
        b.extend_from_slice(&[0; 60]);
        assert!(matches!(
            kind_at(&b).0,
            ParseErrorKind::TrailingBytes {
                declared: 1,
                extra: 60,
                ..
            }
        ));
    }

    #[test]
    fn trailing_bytes_and_byte_order_mark_issue_15() {
        // A binary file with 17 bytes after its 4 triangles used to say
        // "declares 4 triangles, the file holds 4".
        let mut b = binary(
            b"x",
            &[[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]; 4],
        );
        b.extend_from_slice(&[7; 17]);
        let e = read(&b).unwrap_err();
        assert_eq!(e.position, Position::Byte(80));
        assert_eq!(
            e.kind,
            ParseErrorKind::TrailingBytes {
                what: "triangles",
                declared: 4,
                extra: 17
            }
        );
        assert_eq!(
            e.to_string(),
            "<STL input>: byte 80: the size is inconsistent: 17 trailing bytes after the 4 triangles the header declares"
        );
        // An ascii file with a byte order mark used to be taken as binary
        // ("1702130277 triangles").
        let text = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
        let mut bom = b"\xEF\xBB\xBF".to_vec();
        bom.extend_from_slice(text.as_bytes());
        assert_eq!(read(&bom).unwrap(), read(text.as_bytes()).unwrap());
        // Classic Mac line endings, with the BOM.
        let cr: Vec<u8> = bom
            .iter()
            .map(|&c| if c == b'\n' { b'\r' } else { c })
            .collect();
        assert_eq!(read(&cr).unwrap().n_triangles(), 1);
    }

    #[test]
    fn binary_nan_names_the_byte() {
        let tris = [
            [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            [[1.0, 0.0, 0.0], [1.0, f32::NAN, 0.0], [0.0, 1.0, 0.0]],
        ];
        let b = binary(b"x", &tris);
        assert_eq!(
            kind_at(&b),
            (
                ParseErrorKind::NonFinite { vertex: 4 },
                Position::Byte(84 + 50 + 12 + 12 + 4)
            )
        );
        // A NaN normal is ignored.
        let mut b = binary(b"x", &tris[..1]);
        b[84..88].copy_from_slice(&f32::NAN.to_le_bytes());
        assert!(read(&b).is_ok());
    }

    #[test]
    fn ascii_errors_name_the_line() {
        let facet = |v: &str| format!("facet normal 0 0 1\nouter loop\n{v}endloop\nendfacet\n");
        let ok = "vertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n";
        // Lines: 1 solid, 2-8 first facet, 9 facet, 10 outer loop, 11.. vertices.
        let file =
            |second: &str, end: &str| format!("solid t\n{}{}{end}", facet(ok), facet(second));
        let (k, p) =
            kind_at(file("vertex 0 0 0\nvertex 1 x 0\nvertex 0 1 0\n", "endsolid\n").as_bytes());
        assert!(
            matches!(k, ParseErrorKind::BadToken { ref found, .. } if found == "x"),
            "{k:?}"
        );
        assert_eq!(p, Position::Line(12));
        let (k, p) =
            kind_at(file("vertex 0 0 0\nvertex 1 0 0\nvertex 0 inf 0\n", "endsolid\n").as_bytes());
        assert_eq!(k, ParseErrorKind::NonFinite { vertex: 5 });
        assert_eq!(p, Position::Line(13));
        let (k, p) = kind_at(file("vertex 0 0 0\nvertex 1 0 0\n", "endsolid\n").as_bytes());
        assert_eq!(k, ParseErrorKind::TooFewVertices { face: 1, count: 2 });
        assert_eq!(p, Position::Line(13));
        // Missing `endsolid`: reported at the last line.
        let (k, p) = kind_at(file(ok, "").as_bytes());
        assert!(matches!(k, ParseErrorKind::Truncated { .. }), "{k:?}");
        assert_eq!(p, Position::Line(15));
        // Cut in the middle of a vertex.
        let (k, p) = kind_at(b"solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0");
        assert!(matches!(k, ParseErrorKind::Truncated { .. }));
        assert_eq!(p, Position::Line(4));
        // Garbage after `endsolid`.
        let (k, p) = kind_at(format!("{}junk\n", file(ok, "endsolid\n")).as_bytes());
        assert!(matches!(k, ParseErrorKind::BadToken { .. }));
        assert_eq!(p, Position::Line(17));
        // A wrong keyword.
        let (k, p) = kind_at(b"solid t\nfacet normal 0 0 1\ninner loop\n");
        assert!(matches!(k, ParseErrorKind::BadToken { .. }));
        assert_eq!(p, Position::Line(3));
        // No facets at all.
        assert!(matches!(
            kind_at(b"solid empty\nendsolid empty\n").0,
            ParseErrorKind::Mesh(_)
        ));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        #[test]
        fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
            let _ = read(&bytes);
            let mut with_magic = b"solid ".to_vec();
            with_magic.extend_from_slice(&bytes);
            let _ = read(&with_magic);
        }

        #[test]
        fn mutated_files_never_panic(
            ascii in any::<bool>(),
            pos in any::<prop::sample::Index>(),
            byte in any::<u8>(),
        ) {
            let encoding = if ascii { Encoding::Ascii } else { Encoding::BinaryLittleEndian };
            let mut b = write(&cube(), &WriteOptions { vertex_colors: None, encoding });
            let i = pos.index(b.len());
            b[i] = byte;
            let _ = read(&b);
            b.truncate(i);
            let _ = read(&b);
        }
    }
}
