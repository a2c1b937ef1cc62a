//! OFF (Object File Format, Geomview / Princeton Shape Benchmark / TOSCA).
//!
//! # Read
//!
//! ```text
//! OFF                 header keyword, optionally with prefixes ST, C, N (e.g. COFF, NOFF)
//! nv nf ne            counts (may also follow the keyword on its line); ne is ignored
//! x y z [extra…]      nv vertex lines; normals, colours, texture coordinates after xyz ignored
//! k i1 … ik [extra…]  nf face lines, 0-based indices; polygons fan-triangulated, colours ignored
//! ```
//!
//! `#` starts a comment anywhere; blank lines are skipped. Vertex and face
//! records are one per line, as in every real-world OFF file. Strict about
//! counts: fewer records than declared is [`Truncated`](ParseErrorKind::Truncated),
//! content after the declared faces is [`CountMismatch`](ParseErrorKind::CountMismatch).
//! The space reserved is bounded by the input size; a count the input cannot
//! hold is [`CountTooLarge`](ParseErrorKind::CountTooLarge) when the records
//! run out, while a malformed record met first (a face of fewer than 3
//! vertices, a vertex of fewer than 3 coordinates) is reported as itself.
//! Values after `nv nf ne` on the counts line (a file on one line) are
//! [`Invalid`](ParseErrorKind::Invalid). A UTF-8 byte order mark is skipped;
//! lines may end with `\n`, `\r\n` or a lone `\r`.
//! Not supported (error): `4OFF`/`nOFF` (other dimensions), `OFF BINARY`.
//!
//! # Write
//!
//! `OFF` (or `COFF` with [`WriteOptions::vertex_colors`], RGBA bytes after xyz),
//! coordinates in Rust's shortest round-trip decimal form: reading the file
//! back gives the same `f64` bits.

use crate::error::{ParseError, ParseErrorKind};
use crate::io::text::{Lines, push_f64};
use crate::io::{WriteOptions, bounded_capacity, fan_triangulate, finish};
use crate::trimesh::TriMesh;

const FORMAT: &str = "OFF";

/// Parses an OFF file.
///
/// # Errors
/// A [`ParseError`] naming the line.
pub fn read(bytes: &[u8]) -> Result<TriMesh, ParseError> {
    let mut lines = Lines::new(bytes, FORMAT);
    let first = lines
        .next_content('#')
        .ok_or_else(|| ParseError::new(FORMAT, crate::Position::Whole, ParseErrorKind::Empty))??;
    let mut tokens = first.split_whitespace();
    let keyword = tokens.next().unwrap_or_default();
    check_keyword(keyword, &lines)?;
    if let Some(t) = tokens.clone().next()
        && t.eq_ignore_ascii_case("BINARY")
    {
        return Err(lines.error(ParseErrorKind::Unsupported("binary OFF".into())));
    }
    // Counts either follow the keyword on the same line or stand on the next content line.
    let counts_line;
    let mut counts = if tokens.clone().next().is_some() {
        tokens
    } else {
        counts_line = lines
            .next_content('#')
            .ok_or_else(|| lines.truncated("the counts line `nv nf ne`"))??;
        counts_line.split_whitespace()
    };
    let nv: u64 = lines.int(counts.next(), "the vertex count")?;
    let nf: u64 = lines.int(counts.next(), "the face count")?;
    // The edge count is optional in practice and ignored; anything after it
    // means records that do not stand one per line.
    let extra = counts.skip(1).count();
    if extra > 0 {
        return Err(lines.error(ParseErrorKind::Invalid(format!(
            "{extra} more values after the counts `nv nf ne` on this line; OFF needs each \
             vertex and each face on a line of its own"
        ))));
    }
    // Each vertex line takes at least 6 bytes ("0 0 0\n"), each face at least 8
    // ("3 0 1 2\n"); the last line may lack its newline. Counts beyond that
    // are reported when the records run out (a malformed record met first
    // is reported as itself); the space reserved is bounded either way.
    let rest = lines.remaining().len() + 1;
    let need = nv.saturating_mul(6).saturating_add(nf.saturating_mul(8));
    let too_large = (need > rest as u64).then(|| {
        let (what, declared, max) = if nv.saturating_mul(6) > rest as u64 {
            ("vertices", nv, (rest / 6) as u64)
        } else {
            (
                "faces",
                nf,
                (rest.saturating_sub(nv as usize * 6) / 8) as u64,
            )
        };
        lines.error(ParseErrorKind::CountTooLarge {
            what,
            declared,
            max,
            len: bytes.len(),
        })
    });
    let truncated = |lines: &Lines<'_>, what: String| {
        too_large.clone().unwrap_or_else(|| lines.truncated(what))
    };
    if nv > u64::from(u32::MAX) {
        return Err(too_large.clone().unwrap_or_else(|| {
            lines.error(ParseErrorKind::Mesh(crate::MeshError::TooManyVertices {
                n_vertices: nv as usize,
            }))
        }));
    }
    let nv = nv as usize;
    let nf = nf as usize;

    let mut positions = Vec::with_capacity(bounded_capacity(nv as u64, 6, rest));
    for v in 0..nv {
        let line = lines
            .next_content('#')
            .ok_or_else(|| truncated(&lines, format!("vertex {v} of {nv}")))??;
        let mut t = line.split_whitespace();
        let x = lines.coord(t.next(), v)?;
        let y = lines.coord(t.next(), v)?;
        let z = lines.coord(t.next(), v)?;
        positions.push([x, y, z]);
    }

    let mut triangles = Vec::with_capacity(bounded_capacity(nf as u64, 8, rest));
    let mut polygon: Vec<u32> = Vec::new();
    for f in 0..nf {
        let line = lines
            .next_content('#')
            .ok_or_else(|| truncated(&lines, format!("face {f} of {nf}")))??;
        let mut t = line.split_whitespace();
        let k: usize = lines.int(t.next(), "the face's vertex count")?;
        if k < 3 {
            return Err(lines.error(ParseErrorKind::TooFewVertices { face: f, count: k }));
        }
        polygon.clear();
        for _ in 0..k {
            let tok = t
                .next()
                .ok_or_else(|| lines.truncated(format!("{k} vertex indices of face {f}")))?;
            let i: i64 = tok
                .parse()
                .map_err(|_| lines.bad_token("a vertex index", tok))?;
            if i < 0 || i as u64 >= nv as u64 {
                return Err(lines.error(ParseErrorKind::IndexOutOfRange {
                    face: f,
                    index: i,
                    n_vertices: nv,
                    one_based: false,
                }));
            }
            polygon.push(i as u32);
        }
        fan_triangulate(&polygon, &mut triangles);
    }
    if let Some(extra) = lines.next_content('#') {
        extra?;
        return Err(lines.error(ParseErrorKind::CountMismatch {
            what: "faces",
            declared: nf as u64,
            found: nf as u64 + 1,
        }));
    }
    finish(FORMAT, positions, triangles)
}

fn check_keyword(keyword: &str, lines: &Lines<'_>) -> Result<(), ParseError> {
    let Some(prefix) = keyword.strip_suffix("OFF") else {
        return Err(lines.error(ParseErrorKind::BadMagic {
            format: FORMAT,
            detail: format!(
                "first line starts with {:?}",
                crate::error::snippet(keyword)
            ),
        }));
    };
    if prefix.contains('4') || prefix.contains('n') {
        return Err(lines.error(ParseErrorKind::Unsupported(format!(
            "{keyword}: only 3-dimensional OFF is supported"
        ))));
    }
    if !prefix.chars().all(|c| matches!(c, 'S' | 'T' | 'C' | 'N')) {
        return Err(lines.error(ParseErrorKind::BadMagic {
            format: FORMAT,
            detail: format!(
                "unknown header keyword {:?}",
                crate::error::snippet(keyword)
            ),
        }));
    }
    Ok(())
}

/// Serializes a mesh as OFF (`COFF` when colours are given).
pub fn write(mesh: &TriMesh, options: &WriteOptions) -> Vec<u8> {
    let colors = options.vertex_colors.as_deref();
    let mut s = String::with_capacity(mesh.n_vertices() * 60 + mesh.n_triangles() * 24);
    s.push_str(if colors.is_some() { "COFF\n" } else { "OFF\n" });
    s.push_str(&format!("{} {} 0\n", mesh.n_vertices(), mesh.n_triangles()));
    for (v, p) in mesh.positions().iter().enumerate() {
        for (k, &x) in p.iter().enumerate() {
            if k > 0 {
                s.push(' ');
            }
            push_f64(&mut s, x);
        }
        if let Some(c) = colors.and_then(|c| c.get(v)) {
            let [r, g, b] = c.map(crate::io::color_byte);
            s.push_str(&format!(" {r} {g} {b} 255"));
        }
        s.push('\n');
    }
    for [a, b, c] in mesh.triangles() {
        s.push_str(&format!("3 {a} {b} {c}\n"));
    }
    s.into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Position;

    fn kind(src: &str) -> (Position, ParseErrorKind) {
        let e = read(src.as_bytes()).unwrap_err();
        (e.position, e.kind)
    }

    #[test]
    fn reads_quads_comments_and_extras() {
        let src =
            "# c\nOFF\n4 1 0\n0 0 0\n1 0 0 # x\n1 1 0 0.1 0.2 0.3\n\n0 1 0\n4 0 1 2 3 255 0 0\n";
        let m = read(src.as_bytes()).unwrap();
        assert_eq!(m.n_vertices(), 4);
        assert_eq!(m.triangles(), &[[0, 1, 2], [0, 2, 3]]);
        let m2 = read(b"OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").unwrap();
        assert_eq!(m2.n_triangles(), 1);
        assert!(read(b"COFF\n3 1\n0 0 0 1 1 1 1\n1 0 0 1 1 1 1\n0 1 0 1 1 1 1\n3 0 1 2\n").is_ok());
    }

    #[test]
    fn malformed() {
        assert_eq!(kind("").1, ParseErrorKind::Empty);
        assert_eq!(kind("  \n# only\n").1, ParseErrorKind::Empty);
        assert!(matches!(kind("PLY\n").1, ParseErrorKind::BadMagic { .. }));
        assert!(matches!(kind("4OFF\n").1, ParseErrorKind::Unsupported(_)));
        assert!(matches!(
            kind("OFF BINARY\n").1,
            ParseErrorKind::Unsupported(_)
        ));
        assert!(matches!(kind("OFF\n").1, ParseErrorKind::Truncated { .. }));
        assert!(matches!(
            kind("OFF\nx 1 0\n"),
            (Position::Line(2), ParseErrorKind::BadToken { .. })
        ));
        assert!(matches!(
            kind("OFF\n999999999999 1 0\n0 0 0\n"),
            (
                Position::Line(2),
                ParseErrorKind::CountTooLarge {
                    what: "vertices",
                    ..
                }
            )
        ));
        assert!(matches!(
            kind("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0 # a long enough comment\n"),
            (Position::Line(5), ParseErrorKind::Truncated { .. })
        ));
        assert_eq!(
            kind("OFF\n3 1 0\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n"),
            (Position::Line(4), ParseErrorKind::NonFinite { vertex: 1 })
        );
        assert_eq!(
            kind("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"),
            (
                Position::Line(6),
                ParseErrorKind::IndexOutOfRange {
                    face: 0,
                    index: 3,
                    n_vertices: 3,
                    one_based: false
                }
            )
        );
        assert!(matches!(
            kind("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n").1,
            ParseErrorKind::IndexOutOfRange { index: -1, .. }
        ));
        assert_eq!(
            kind("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1    \n"),
            (
                Position::Line(6),
                ParseErrorKind::TooFewVertices { face: 0, count: 2 }
            )
        );
        assert!(matches!(
            kind("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 2\n").1,
            ParseErrorKind::CountMismatch { what: "faces", .. }
        ));
        assert!(matches!(
            kind("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1  \n").1,
            ParseErrorKind::Truncated { .. }
        ));
        assert!(matches!(
            kind("OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n").1,
            ParseErrorKind::Mesh(crate::MeshError::NoTriangles)
        ));
    }

    #[test]
    fn malformed_records_are_reported_as_themselves_issue_15() {
        // Each of these used to say "header declares 4 faces, but the
        // 64-byte input can hold at most 3".
        let vertices = "0 0 0\n1 0 0\n1 1 0\n0 1 0\n";
        let faces = "3 0 1 2\n3 0 2 3\n3 0 1 3\n";
        for (count, bad) in [(0, "0\n"), (1, "1 0\n"), (2, "2 0 1\n")] {
            let src = format!("OFF\n4 4 0\n{vertices}{faces}{bad}");
            assert_eq!(
                kind(&src),
                (
                    Position::Line(10),
                    ParseErrorKind::TooFewVertices { face: 3, count }
                ),
                "{src:?}"
            );
        }
        let src = format!("OFF\n4 4 0\n0 0 0\n1 0\n1 1 0\n0 1 0\n{faces}3 1 2 3\n");
        let (position, kind_) = kind(&src);
        assert_eq!(position, Position::Line(4));
        assert_eq!(
            kind_,
            ParseErrorKind::Truncated {
                expected: "3 coordinates of vertex 1".into()
            }
        );
        // The whole file on one line.
        let src = format!("OFF 4 4 0 {vertices}{faces}3 1 2 3\n").replace('\n', " ");
        let e = read(src.as_bytes()).unwrap_err();
        assert_eq!(e.position, Position::Line(1));
        assert!(
            e.to_string()
                .contains("OFF needs each vertex and each face on a line of its own"),
            "{e}"
        );
        // Classic Mac line endings are line breaks.
        let src = format!("OFF\n4 4 0\n{vertices}{faces}3 1 2 3\n");
        let m = read(src.as_bytes()).unwrap();
        assert_eq!(m.n_triangles(), 4);
        assert_eq!(read(src.replace('\n', "\r").as_bytes()).unwrap(), m);
        // A count the input cannot hold is still reported as such.
        assert!(matches!(
            kind("OFF\n3 9 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"),
            (
                Position::Line(2),
                ParseErrorKind::CountTooLarge { what: "faces", .. }
            )
        ));
    }

    #[test]
    fn byte_order_mark_issue_15() {
        let text = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
        let mut bom = b"\xEF\xBB\xBF".to_vec();
        bom.extend_from_slice(text.as_bytes());
        assert_eq!(read(&bom).unwrap(), read(text.as_bytes()).unwrap());
    }

    #[test]
    fn round_trip_is_exact() {
        let m = TriMesh::new(
            vec![
                [0.1, 0.2 + 0.1, -3.0e-300],
                [1.0 / 3.0, 1e300, 0.0],
                [-0.0, 2.5, 7.0],
            ],
            vec![[0, 1, 2]],
        )
        .unwrap();
        assert_eq!(read(&write(&m, &WriteOptions::default())).unwrap(), m);
        let colored = WriteOptions {
            vertex_colors: Some(vec![[1.0, 0.0, 0.5]; 3]),
            ..Default::default()
        };
        let bytes = write(&m, &colored);
        assert!(bytes.starts_with(b"COFF\n"));
        assert_eq!(read(&bytes).unwrap(), m);
    }
}
