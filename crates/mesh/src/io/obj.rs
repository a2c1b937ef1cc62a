//! Wavefront OBJ.
//!
//! # Read
//!
//! - `v x y z [w] [r g b]`: a vertex; `w` and colours are ignored.
//! - `f i j k …`: a polygon, fan-triangulated. Each corner may be `v`,
//!   `v/vt`, `v//vn` or `v/vt/vn`; only `v` is used. Indices are 1-based;
//!   negative indices count back from the last vertex defined so far
//!   (`-1` is the latest). Forward references to vertices defined later in
//!   the file are accepted.
//! - Every other statement (`vt`, `vn`, `vp`, `o`, `g`, `s`, `usemtl`,
//!   `mtllib`, `l`, `p`, …) is ignored, as are `#` comments. Line
//!   continuations (`\` at the end of a line) are not supported.
//!
//! Errors name the line: a non-numeric token, a non-finite coordinate, a
//! face with fewer than three corners, index `0` or an index past the last
//! vertex. Memory grows with the input only (OBJ has no header counts).
//!
//! # Write
//!
//! `v x y z` (with `r g b` floats after xyz when
//! [`WriteOptions::vertex_colors`] is given, the MeshLab extension) in Rust's
//! shortest round-trip decimal form (exact `f64` round trip), then `f a b c`
//! with 1-based indices.

use crate::error::{ParseError, ParseErrorKind, Position};
use crate::io::text::{Lines, push_f64};
use crate::io::{WriteOptions, fan_triangulate, finish};
use crate::trimesh::TriMesh;

const FORMAT: &str = "OBJ";

/// Parses an OBJ file.
///
/// # Errors
/// A [`ParseError`] naming the line.
pub fn read(bytes: &[u8]) -> Result<TriMesh, ParseError> {
    let mut lines = Lines::new(bytes, FORMAT);
    let mut positions: Vec<[f64; 3]> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut polygon: Vec<i64> = Vec::new();
    let mut resolved: Vec<u32> = Vec::new();
    let mut n_faces = 0usize;
    // The largest positive index and where it was seen, checked once all vertices are known.
    let mut max_index: Option<(i64, usize, usize)> = None;
    let mut any_content = false;
    while let Some(line) = lines.next_content('#') {
        let line = line?;
        any_content = true;
        let mut t = line.split_whitespace();
        match t.next() {
            Some("v") => {
                let v = positions.len();
                let x = lines.coord(t.next(), v)?;
                let y = lines.coord(t.next(), v)?;
                let z = lines.coord(t.next(), v)?;
                positions.push([x, y, z]);
            }
            Some("f") => {
                polygon.clear();
                for corner in t {
                    let tok = corner.split('/').next().unwrap_or_default();
                    let i: i64 = tok
                        .parse()
                        .map_err(|_| lines.bad_token("a vertex index", corner))?;
                    let n_now = positions.len() as i64;
                    let abs = if i > 0 {
                        if max_index.is_none_or(|(m, _, _)| i > m) {
                            max_index = Some((i, lines.line(), n_faces));
                        }
                        i - 1
                    } else if i < 0 && i >= -n_now {
                        n_now + i
                    } else {
                        return Err(lines.error(ParseErrorKind::IndexOutOfRange {
                            face: n_faces,
                            index: i,
                            n_vertices: positions.len(),
                            one_based: true,
                        }));
                    };
                    if abs > i64::from(u32::MAX) {
                        return Err(lines.error(ParseErrorKind::IndexOutOfRange {
                            face: n_faces,
                            index: i,
                            n_vertices: positions.len(),
                            one_based: true,
                        }));
                    }
                    polygon.push(abs);
                }
                if polygon.len() < 3 {
                    return Err(lines.error(ParseErrorKind::TooFewVertices {
                        face: n_faces,
                        count: polygon.len(),
                    }));
                }
                resolved.clear();
                resolved.extend(polygon.iter().map(|&i| i as u32));
                fan_triangulate(&resolved, &mut triangles);
                n_faces += 1;
            }
            Some(keyword) if looks_like_mistyped_v_or_f(keyword) => {
                return Err(lines.bad_token(
                    "an OBJ keyword (case-sensitive `v` or `f`, followed by a space)",
                    keyword,
                ));
            }
            _ => {}
        }
    }
    if !any_content {
        return Err(ParseError::new(
            FORMAT,
            Position::Whole,
            ParseErrorKind::Empty,
        ));
    }
    if let Some((i, line, face)) = max_index
        && i as u64 > positions.len() as u64
    {
        return Err(ParseError::new(
            FORMAT,
            Position::Line(line),
            ParseErrorKind::IndexOutOfRange {
                face,
                index: i,
                n_vertices: positions.len(),
                one_based: true,
            },
        ));
    }
    finish(FORMAT, positions, triangles)
}

/// Whether an unknown keyword is a mistyped vertex or face statement: `V`,
/// `F`, or `v`/`f` (any case) directly followed by the start of a number.
/// Legitimate statements (`vt`, `vn`, `vp`, `fo`, `o`, `g`, …) are not.
fn looks_like_mistyped_v_or_f(keyword: &str) -> bool {
    let mut chars = keyword.chars();
    match (chars.next(), chars.next()) {
        (Some('V' | 'F'), None) => true,
        (Some('v' | 'V' | 'f' | 'F'), Some(c)) => {
            c.is_ascii_digit() || matches!(c, '-' | '+' | '.')
        }
        _ => false,
    }
}

/// Serializes a mesh as OBJ.
pub fn write(mesh: &TriMesh, options: &WriteOptions) -> Vec<u8> {
    let colors = options.vertex_colors.as_deref();
    let mut s = String::with_capacity(mesh.n_vertices() * 64 + mesh.n_triangles() * 24);
    s.push_str("# written by cqhb\n");
    for (v, p) in mesh.positions().iter().enumerate() {
        s.push('v');
        for &x in p {
            s.push(' ');
            push_f64(&mut s, x);
        }
        if let Some(c) = colors.and_then(|c| c.get(v)) {
            for &x in c {
                s.push(' ');
                push_f64(&mut s, f64::from(x.clamp(0.0, 1.0)));
            }
        }
        s.push('\n');
    }
    for [a, b, c] in mesh.triangles() {
        s.push_str(&format!("f {} {} {}\n", a + 1, b + 1, c + 1));
    }
    s.into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kind(src: &str) -> (Position, ParseErrorKind) {
        let e = read(src.as_bytes()).unwrap_err();
        (e.position, e.kind)
    }

    #[test]
    fn reads_slashes_negative_indices_and_ignores_the_rest() {
        let src = "mtllib a.mtl\no thing\nv 0 0 0\nv 1 0 0 1.0\nv 1 1 0 0.5 0.5 0.5\nvt 0 0\nvn 0 0 1\n\
                   v 0 1 0\ng g1\nusemtl m\ns off\nf 1/1/1 2/1/1 3//1 4/1\nf -4 -3 -1\nl 1 2\n";
        let m = read(src.as_bytes()).unwrap();
        assert_eq!(m.n_vertices(), 4);
        assert_eq!(m.triangles(), &[[0, 1, 2], [0, 2, 3], [0, 1, 3]]);
        // A forward reference is fine.
        let m = read(b"f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n").unwrap();
        assert_eq!(m.n_triangles(), 1);
    }

    #[test]
    fn malformed() {
        assert_eq!(kind("").1, ParseErrorKind::Empty);
        assert!(matches!(
            kind("v 0 0 0\n").1,
            ParseErrorKind::Mesh(crate::MeshError::NoTriangles)
        ));
        assert!(matches!(
            kind("g only\n").1,
            ParseErrorKind::Mesh(crate::MeshError::NoVertices)
        ));
        assert_eq!(
            kind("v 0 0 0\nv 1 inf 0\n"),
            (Position::Line(2), ParseErrorKind::NonFinite { vertex: 1 })
        );
        assert!(matches!(
            kind("v 0 0\n"),
            (Position::Line(1), ParseErrorKind::Truncated { .. })
        ));
        assert!(matches!(
            kind("v 0 0 a\n"),
            (Position::Line(1), ParseErrorKind::BadToken { .. })
        ));
        let src = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
        assert_eq!(
            kind(&format!("{src}f 1 2 4\n")),
            (
                Position::Line(4),
                ParseErrorKind::IndexOutOfRange {
                    face: 0,
                    index: 4,
                    n_vertices: 3,
                    one_based: true
                }
            )
        );
        assert!(matches!(
            kind(&format!("{src}f 0 1 2\n")),
            (
                Position::Line(4),
                ParseErrorKind::IndexOutOfRange { index: 0, .. }
            )
        ));
        assert!(matches!(
            kind(&format!("{src}f -4 1 2\n")),
            (
                Position::Line(4),
                ParseErrorKind::IndexOutOfRange { index: -4, .. }
            )
        ));
        assert_eq!(
            kind(&format!("{src}f 1 2 3\nf 1 2\n")),
            (
                Position::Line(5),
                ParseErrorKind::TooFewVertices { face: 1, count: 2 }
            )
        );
        assert!(matches!(
            kind(&format!("{src}f 1 x 2\n")).1,
            ParseErrorKind::BadToken { .. }
        ));
        assert!(matches!(
            kind(&format!("{src}f 1 2 99999999999999\n")).1,
            ParseErrorKind::IndexOutOfRange { .. }
        ));
    }

    #[test]
    fn byte_order_mark_and_cr_line_endings_issue_15() {
        // The BOM used to glue itself to the first `v`, which was then skipped
        // and every later index shifted by one.
        let body = "v 9 9 9\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 3 4\nf 3 5 4\n";
        let mut bytes = b"\xEF\xBB\xBF".to_vec();
        bytes.extend_from_slice(body.as_bytes());
        let m = read(&bytes).unwrap();
        assert_eq!(m.n_vertices(), 5);
        assert_eq!(m.positions()[0], [9.0, 9.0, 9.0]);
        assert_eq!(m.triangles(), &[[0, 1, 2], [1, 2, 3], [2, 4, 3]]);
        assert_eq!(read(body.replace('\n', "\r").as_bytes()).unwrap(), m);
    }

    #[test]
    fn mistyped_vertex_and_face_keywords_are_errors_issue_15() {
        let src = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
        for (text, token) in [
            (format!("{src}V 0 0 0\nf 1 2 3\n"), "V"),
            (format!("{src}v1 0 0\nf 1 2 3\n"), "v1"),
            (format!("{src}F 1 2 3\n"), "F"),
            (format!("{src}f1 2 3\n"), "f1"),
        ] {
            let e = read(text.as_bytes()).unwrap_err();
            assert_eq!(e.position, Position::Line(4), "{text:?}");
            assert!(
                matches!(&e.kind, ParseErrorKind::BadToken { found, .. } if found == token),
                "{e}"
            );
            assert!(e.to_string().contains(&format!("{token:?}")), "{e}");
        }
        // Legitimate statements keep working.
        let ok = format!(
            "mtllib a.mtl\no o\ng g\ns 1\nusemtl m\n{src}vt 0 0\nvn 0 0 1\nvp 0.5\nl 1 2\np 1\nf 1 2 3\n"
        );
        assert_eq!(read(ok.as_bytes()).unwrap().n_triangles(), 1);
    }

    #[test]
    fn round_trip_is_exact() {
        let m = TriMesh::new(
            vec![
                [0.1, 0.2 + 0.1, -3.0e-300],
                [1.0 / 3.0, 1e300, 0.0],
                [-0.0, 2.5, 7.0],
                [5.0, 5.0, 5.0],
            ],
            vec![[0, 1, 2], [2, 1, 3]],
        )
        .unwrap();
        assert_eq!(read(&write(&m, &WriteOptions::default())).unwrap(), m);
        let colored = WriteOptions {
            vertex_colors: Some(vec![[1.0, 0.0, 0.5]; 4]),
            ..Default::default()
        };
        assert_eq!(read(&write(&m, &colored)).unwrap(), m);
    }
}
