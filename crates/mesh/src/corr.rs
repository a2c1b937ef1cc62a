//! Correspondence files between shapes.
//!
//! Three kinds, all plain text, `#` comments and blank lines allowed:
//!
//! | kind | content | typical source |
//! |---|---|---|
//! | index list (`.vts`) | one vertex index a line; line *k* of two shapes' files correspond | TOSCA / SHREC ground truth, **1-based** |
//! | pair file | `i j` a line: vertex `i` of the first shape ↔ vertex `j` of the second | landmark and marker files, usually 0-based |
//! | dense map | line *i* holds the vertex of the target matched to vertex *i* of the source | pyFM's `p2p_21`-style maps |
//!
//! The index base is always an explicit [`IndexBase`] argument, never guessed
//! from the content. Every index is checked against the vertex count of its
//! shape when that is given, and an out-of-range index is an error naming the
//! file and line. In memory, indices are 0-based `u32`.
//!
//! Vocabulary (pyFM's): `p2p_21[i]` is the vertex of shape 1 matched to vertex
//! `i` of shape 2. A dense map file whose line *i* refers to source vertex *i*
//! is read into such an array with the source as "2" and the target as "1".

use std::path::Path;

use crate::error::{Error, MeshError, ParseError, ParseErrorKind, Position};
use crate::io::text::Lines;

/// Whether the indices in a file start at 0 or at 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IndexBase {
    /// The first vertex is `0` (C, Python, our API).
    Zero,
    /// The first vertex is `1` (MATLAB, `.vts`, OBJ).
    One,
}

impl IndexBase {
    fn offset(self) -> i64 {
        match self {
            IndexBase::Zero => 0,
            IndexBase::One => 1,
        }
    }
}

fn to_index(
    lines: &Lines<'_>,
    token: Option<&str>,
    base: IndexBase,
    bound: Option<usize>,
    shape: &'static str,
) -> Result<u32, ParseError> {
    let token = token.ok_or_else(|| lines.truncated(format!("a {shape} vertex index")))?;
    let raw: i64 = token
        .parse()
        .map_err(|_| lines.bad_token("a vertex index", token))?;
    let out_of_range = |n_vertices| {
        lines.error(ParseErrorKind::VertexOutOfRange {
            shape,
            index: raw,
            n_vertices,
            one_based: base == IndexBase::One,
        })
    };
    let i = match raw.checked_sub(base.offset()) {
        Some(i) if (0..=i64::from(u32::MAX)).contains(&i) => i,
        _ => return Err(out_of_range(bound.unwrap_or(0))),
    };
    if let Some(n) = bound
        && i as u64 >= n as u64
    {
        return Err(out_of_range(n));
    }
    Ok(i as u32)
}

fn expect_end(
    lines: &Lines<'_>,
    mut rest: std::str::SplitWhitespace<'_>,
) -> Result<(), ParseError> {
    match rest.next() {
        Some(tok) => Err(lines.bad_token("the end of the line", tok)),
        None => Ok(()),
    }
}

/// Parses an index list: one vertex index a line.
///
/// `n_vertices` bounds every index when given. `format` names the kind of
/// file in errors (`"vts"`, `"map"`).
///
/// # Errors
/// A [`ParseError`] naming the line: a token that is not an integer, an index
/// out of range, more than one token on a line, an empty file.
pub fn parse_index_list(
    bytes: &[u8],
    base: IndexBase,
    n_vertices: Option<usize>,
    format: &'static str,
) -> Result<Vec<u32>, ParseError> {
    let mut lines = Lines::new(bytes, format);
    let mut out = Vec::new();
    while let Some(line) = lines.next_content('#') {
        let mut t = line?.split_whitespace();
        out.push(to_index(&lines, t.next(), base, n_vertices, "shape")?);
        expect_end(&lines, t)?;
    }
    if out.is_empty() {
        return Err(ParseError::new(
            format,
            Position::Whole,
            ParseErrorKind::Empty,
        ));
    }
    Ok(out)
}

/// Parses a pair file: `i j` a line, vertex `i` of the first shape ↔ vertex `j` of the second.
///
/// `n_vertices[0]`, `n_vertices[1]` bound the two columns when given.
///
/// # Errors
/// A [`ParseError`] naming the line.
pub fn parse_pairs(
    bytes: &[u8],
    base: IndexBase,
    n_vertices: [Option<usize>; 2],
) -> Result<Vec<[u32; 2]>, ParseError> {
    let mut lines = Lines::new(bytes, "pairs");
    let mut out = Vec::new();
    while let Some(line) = lines.next_content('#') {
        let mut t = line?.split_whitespace();
        let i = to_index(&lines, t.next(), base, n_vertices[0], "first shape's")?;
        let j = to_index(&lines, t.next(), base, n_vertices[1], "second shape's")?;
        expect_end(&lines, t)?;
        out.push([i, j]);
    }
    if out.is_empty() {
        return Err(ParseError::new(
            "pairs",
            Position::Whole,
            ParseErrorKind::Empty,
        ));
    }
    Ok(out)
}

fn read_file(path: &Path) -> Result<Vec<u8>, Error> {
    crate::io::read_regular_file(path)
}

/// Reads a `.vts` file (1-based, one index a line) as 0-based indices.
///
/// # Errors
/// [`Error::Io`] or [`Error::Parse`] naming the file and line.
pub fn read_vts(path: impl AsRef<Path>, n_vertices: Option<usize>) -> Result<Vec<u32>, Error> {
    read_index_list(path, IndexBase::One, n_vertices)
}

/// Reads an index list with the given base as 0-based indices.
///
/// # Errors
/// [`Error::Io`] or [`Error::Parse`] naming the file and line.
pub fn read_index_list(
    path: impl AsRef<Path>,
    base: IndexBase,
    n_vertices: Option<usize>,
) -> Result<Vec<u32>, Error> {
    let path = path.as_ref();
    parse_index_list(&read_file(path)?, base, n_vertices, "vts")
        .map_err(|e| e.with_file(path).into())
}

/// Reads a pair file as 0-based `[first, second]` pairs.
///
/// # Errors
/// [`Error::Io`] or [`Error::Parse`] naming the file and line.
pub fn read_pairs(
    path: impl AsRef<Path>,
    base: IndexBase,
    n_vertices: [Option<usize>; 2],
) -> Result<Vec<[u32; 2]>, Error> {
    let path = path.as_ref();
    parse_pairs(&read_file(path)?, base, n_vertices).map_err(|e| e.with_file(path).into())
}

/// Reads a dense map: line *i* holds the target vertex matched to source
/// vertex *i*. The file must have exactly `n_source` entries, each below
/// `n_target`.
///
/// # Errors
/// [`Error::Io`], or [`Error::Parse`] naming the file and line (an index out
/// of range) or the count mismatch.
pub fn read_dense_map(
    path: impl AsRef<Path>,
    base: IndexBase,
    n_source: usize,
    n_target: usize,
) -> Result<Vec<u32>, Error> {
    let path = path.as_ref();
    let map = parse_index_list(&read_file(path)?, base, Some(n_target), "map")
        .map_err(|e| e.with_file(path))?;
    if map.len() != n_source {
        return Err(ParseError::new(
            "map",
            Position::Whole,
            ParseErrorKind::CountMismatch {
                what: "entries (one per source vertex)",
                declared: n_source as u64,
                found: map.len() as u64,
            },
        )
        .with_file(path)
        .into());
    }
    Ok(map)
}

/// Zips two index lists whose line *k* correspond (two `.vts` files) into pairs.
///
/// # Errors
/// [`MeshError::LengthMismatch`] when the lists differ in length.
pub fn pairs_from_lists(first: &[u32], second: &[u32]) -> Result<Vec<[u32; 2]>, MeshError> {
    if first.len() != second.len() {
        return Err(MeshError::LengthMismatch {
            what: "second index list",
            expected: first.len(),
            found: second.len(),
        });
    }
    Ok(first.iter().zip(second).map(|(&a, &b)| [a, b]).collect())
}

/// Writes pairs as an `i j` file with the given base, atomically.
///
/// # Errors
/// [`Error::Io`] naming the file.
pub fn write_pairs(
    path: impl AsRef<Path>,
    pairs: &[[u32; 2]],
    base: IndexBase,
) -> Result<(), Error> {
    let o = base.offset();
    let mut s = format!(
        "# {} vertex pairs, {}-based: first second\n",
        pairs.len(),
        o
    );
    for [i, j] in pairs {
        s.push_str(&format!("{} {}\n", i64::from(*i) + o, i64::from(*j) + o));
    }
    crate::io::write_atomic(path.as_ref(), s.as_bytes())
}

/// Writes an index list (one index a line) with the given base, atomically.
///
/// # Errors
/// [`Error::Io`] naming the file.
pub fn write_index_list(
    path: impl AsRef<Path>,
    list: &[u32],
    base: IndexBase,
) -> Result<(), Error> {
    let o = base.offset();
    let mut s = String::with_capacity(list.len() * 7);
    for i in list {
        s.push_str(&(i64::from(*i) + o).to_string());
        s.push('\n');
    }
    crate::io::write_atomic(path.as_ref(), s.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairs_with_comments() {
        let p = parse_pairs(
            b"# header\n2653 1316  #paw\n\n1 2\n",
            IndexBase::Zero,
            [None, None],
        )
        .unwrap();
        assert_eq!(p, vec![[2653, 1316], [1, 2]]);
        let p = parse_pairs(b"1 2\n", IndexBase::One, [Some(1), Some(2)]).unwrap();
        assert_eq!(p, vec![[0, 1]]);
    }

    #[test]
    fn out_of_range_names_the_line() {
        let e = parse_pairs(b"0 0\n5 1\n", IndexBase::Zero, [Some(5), Some(9)]).unwrap_err();
        assert_eq!(e.position, Position::Line(2));
        assert!(matches!(
            e.kind,
            ParseErrorKind::VertexOutOfRange {
                index: 5,
                n_vertices: 5,
                one_based: false,
                ..
            }
        ));
        let e = parse_index_list(b"1\n0\n", IndexBase::One, Some(3), "vts").unwrap_err();
        assert_eq!(e.position, Position::Line(2));
        assert!(e.to_string().contains("1-based"), "{e}");
        let e = parse_index_list(b"-3\n", IndexBase::Zero, None, "vts").unwrap_err();
        assert!(matches!(
            e.kind,
            ParseErrorKind::VertexOutOfRange { index: -3, .. }
        ));
    }

    #[test]
    fn malformed() {
        assert_eq!(
            parse_index_list(b"", IndexBase::One, None, "vts")
                .unwrap_err()
                .kind,
            ParseErrorKind::Empty
        );
        assert!(matches!(
            parse_index_list(b"1 2\n", IndexBase::One, None, "vts")
                .unwrap_err()
                .kind,
            ParseErrorKind::BadToken { .. }
        ));
        assert!(matches!(
            parse_pairs(b"1\n", IndexBase::One, [None, None])
                .unwrap_err()
                .kind,
            ParseErrorKind::Truncated { .. }
        ));
        assert!(matches!(
            parse_pairs(b"1 x\n", IndexBase::One, [None, None])
                .unwrap_err()
                .kind,
            ParseErrorKind::BadToken { .. }
        ));
        assert!(pairs_from_lists(&[1, 2], &[3]).is_err());
        assert_eq!(
            pairs_from_lists(&[1, 2], &[3, 4]).unwrap(),
            vec![[1, 3], [2, 4]]
        );
    }

    #[test]
    fn files_round_trip() {
        let dir = std::env::temp_dir().join(format!("cqhb-corr-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("pairs.txt");
        write_pairs(&p, &[[0, 4], [7, 1]], IndexBase::One).unwrap();
        assert_eq!(
            read_pairs(&p, IndexBase::One, [Some(8), Some(5)]).unwrap(),
            vec![[0, 4], [7, 1]]
        );
        let v = dir.join("a.vts");
        write_index_list(&v, &[3, 0, 2], IndexBase::One).unwrap();
        assert_eq!(read_vts(&v, Some(4)).unwrap(), vec![3, 0, 2]);
        assert_eq!(
            read_dense_map(&v, IndexBase::One, 3, 4).unwrap(),
            vec![3, 0, 2]
        );
        let e = read_dense_map(&v, IndexBase::One, 4, 4).unwrap_err();
        assert!(e.to_string().contains("a.vts"), "{e}");
        let e = read_vts(&v, Some(3)).unwrap_err();
        assert!(e.to_string().contains("a.vts:1"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
