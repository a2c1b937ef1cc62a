//! The catalogued files of `fixtures/` (see its README).

#![allow(clippy::unwrap_used)] // Tests unwrap: a failure is the assertion.

use cqhb_mesh::corr::{self, IndexBase};
use cqhb_mesh::{ParseErrorKind, Position, read_path};
use cqhb_testdata::fixtures_dir;

#[test]
fn valid_fixtures_read() {
    let v = fixtures_dir().join("valid");
    for f in ["quad-comments.off", "slashes-negative.obj"] {
        let m = read_path(v.join(f), None).unwrap();
        assert_eq!(
            (m.n_vertices(), m.n_triangles(), m.total_area()),
            (4, 2, 1.0),
            "{f}"
        );
    }
}

#[test]
fn every_malformed_fixture_is_an_error_naming_the_file() {
    let dir = fixtures_dir().join("malformed");
    for e in std::fs::read_dir(&dir).unwrap() {
        let path = e.unwrap().path();
        let err = read_path(&path, None).expect_err(&path.display().to_string());
        let name = path.file_name().unwrap().to_str().unwrap();
        assert!(err.to_string().contains(name), "{err}");
    }
}

fn parse_error(e: cqhb_mesh::Error) -> cqhb_mesh::ParseError {
    match e {
        cqhb_mesh::Error::Parse(p) => p,
        other => panic!("expected a parse error, got {other}"),
    }
}

#[test]
fn correspondence_fixtures() {
    let c = fixtures_dir().join("corr");
    assert_eq!(
        corr::read_pairs(c.join("pairs-3.txt"), IndexBase::Zero, [Some(3), Some(3)]).unwrap(),
        vec![[0, 0], [1, 2], [2, 1]]
    );
    let e = parse_error(corr::read_vts(c.join("out-of-range.vts"), Some(3)).unwrap_err());
    assert_eq!(e.position, Position::Line(3));
    assert!(matches!(
        e.kind,
        ParseErrorKind::VertexOutOfRange {
            index: 4,
            n_vertices: 3,
            one_based: true,
            ..
        }
    ));
    let e = parse_error(corr::read_vts(c.join("zero-in-one-based.vts"), Some(3)).unwrap_err());
    assert_eq!(e.position, Position::Line(2));
    let e = parse_error(
        corr::read_pairs(
            c.join("non-numeric-pairs.txt"),
            IndexBase::Zero,
            [None, None],
        )
        .unwrap_err(),
    );
    assert_eq!(e.position, Position::Line(3));
    assert!(e.to_string().contains("non-numeric-pairs.txt:3:"), "{e}");
    let e = parse_error(corr::read_vts(c.join("i64-min.vts"), Some(3)).unwrap_err());
    assert!(matches!(
        e.kind,
        ParseErrorKind::VertexOutOfRange {
            index: i64::MIN,
            ..
        }
    ));
}
