//! Matrix Market: bitwise-exact round trips and errors naming the line of
//! every malformed input (never a panic).
#![allow(clippy::unwrap_used)] // Tests unwrap: a failure is the assertion.

mod common;

use common::*;
use cqhb_io::Error;
use cqhb_io::mtx::{MtxSymmetry, read_mtx, read_mtx_path, write_mtx, write_mtx_path};
use cqhb_laplacian::{MassKind, Params, assemble, convert};
use cqhb_mesh::synthetic::{icosphere, jitter};
use proptest::prelude::*;
use proptest::test_runner::{FileFailurePersistence, RngSeed};

fn same_bits(
    a: &faer::sparse::SparseColMat<usize, f64>,
    b: &faer::sparse::SparseColMat<usize, f64>,
) {
    assert_eq!((a.nrows(), a.ncols()), (b.nrows(), b.ncols()));
    assert_eq!(a.symbolic().col_ptr(), b.symbolic().col_ptr());
    assert_eq!(a.symbolic().row_idx(), b.symbolic().row_idx());
    let (va, vb): (Vec<u64>, Vec<u64>) = (
        a.val().iter().map(|v| v.to_bits()).collect(),
        b.val().iter().map(|v| v.to_bits()).collect(),
    );
    assert_eq!(va, vb);
}

#[test]
fn round_trip_is_bitwise_exact() {
    let mesh = jitter(&icosphere(3).unwrap(), 0.01, 1).unwrap();
    for kind in MassKind::ALL {
        let p = Params {
            mass: kind,
            ..Params::default()
        };
        let (lap, _) = assemble(&mesh, &p).unwrap();
        for m in [lap.stiffness.clone(), lap.mass.to_sparse()] {
            for sym in [MtxSymmetry::Symmetric, MtxSymmetry::General] {
                let text = write_mtx(m.as_ref(), sym).unwrap();
                let (back, s) = read_mtx(text.as_bytes()).unwrap();
                assert_eq!(s, sym);
                same_bits(&m, &back);
            }
        }
    }
}

#[test]
fn format_of_a_small_file() {
    let m = convert::from_sprs(&sprs::CsMat::new_csc(
        (2, 2),
        vec![0, 2, 4],
        vec![0, 1, 0, 1],
        vec![2.0, -0.1, -0.1, 1.0 / 3.0],
    ))
    .unwrap();
    let text = write_mtx(m.as_ref(), MtxSymmetry::Symmetric).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "%%MatrixMarket matrix coordinate real symmetric");
    assert!(lines[1].starts_with('%'));
    assert_eq!(lines[2], "2 2 3");
    assert_eq!(
        &lines[3..],
        ["1 1 2e0", "2 1 -1e-1", "2 2 3.333333333333333e-1"]
    );
    // A non-symmetric matrix cannot be written as symmetric.
    let g = convert::from_sprs(&sprs::CsMat::new_csc(
        (2, 2),
        vec![0, 2, 3],
        vec![0, 1, 1],
        vec![1.0, 5.0, 1.0],
    ))
    .unwrap();
    assert!(matches!(
        write_mtx(g.as_ref(), MtxSymmetry::Symmetric),
        Err(Error::NotSymmetric { row: 1, col: 0 })
    ));
    let (back, _) = read_mtx(
        write_mtx(g.as_ref(), MtxSymmetry::General)
            .unwrap()
            .as_bytes(),
    )
    .unwrap();
    same_bits(&g, &back);
}

#[test]
fn files_round_trip_and_errors_name_the_file() {
    let dir = std::env::temp_dir().join(format!("cqhb-io-mtx-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (lap, _) = assemble(&icosphere(1).unwrap(), &Params::default()).unwrap();
    let path = dir.join("W.mtx");
    write_mtx_path(&path, lap.stiffness.as_ref(), MtxSymmetry::Symmetric).unwrap();
    let (back, _) = read_mtx_path(&path).unwrap();
    same_bits(&lap.stiffness, &back);
    std::fs::write(
        &path,
        "%%MatrixMarket matrix coordinate real general\n1 1 1\n1 1 x\n",
    )
    .unwrap();
    let e = read_mtx_path(&path).unwrap_err();
    assert!(
        e.to_string().contains("W.mtx") && e.to_string().contains("line 3"),
        "{e}"
    );
    assert!(matches!(
        read_mtx_path(&dir.join("missing.mtx")),
        Err(Error::Io { .. })
    ));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn malformed_inputs_name_their_line() {
    let h = "%%MatrixMarket matrix coordinate real symmetric\n";
    let g = "%%MatrixMarket matrix coordinate real general\n";
    let cases: Vec<(String, usize, &str)> = vec![
        ("".into(), 1, "%%MatrixMarket"),
        ("hello\n".into(), 1, "%%MatrixMarket"),
        (
            "%%MatrixMarket matrix coordinate real\n".into(),
            1,
            "banner",
        ),
        (
            "%%MatrixMarket matrix array real general\n".into(),
            1,
            "coordinate",
        ),
        (
            "%%MatrixMarket matrix coordinate complex general\n".into(),
            1,
            "complex",
        ),
        (
            "%%MatrixMarket matrix coordinate pattern general\n".into(),
            1,
            "pattern",
        ),
        (
            "%%MatrixMarket matrix coordinate real hermitian\n".into(),
            1,
            "hermitian",
        ),
        (
            "%%MatrixMarket vector coordinate real general\n".into(),
            1,
            "matrix",
        ),
        (h.into(), 2, "size"),
        (format!("{h}% comment\n\n2 2\n"), 4, "size line"),
        (format!("{h}2 x 1\n"), 2, "column count"),
        (format!("{h}2 -2 1\n"), 2, "column count"),
        (format!("{h}2 3 1\n1 1 1\n"), 2, "square"),
        (format!("{h}2 2 4\n"), 2, "cannot fit"),
        (format!("{g}99999999999 1 0\n"), 2, "largest supported"),
        (
            format!("{h}2 2 2\n1 1 1.0\n"),
            4,
            "expected 2 entries, found 1",
        ),
        (format!("{h}2 2 1\n1 1 1.0\n2 2 1.0\n"), 4, "more entries"),
        (format!("{h}2 2 1\n1 2 1.0\n"), 3, "above the diagonal"),
        (format!("{h}2 2 1\n3 1 1.0\n"), 3, "out of range"),
        (format!("{h}2 2 1\n0 1 1.0\n"), 3, "out of range"),
        (format!("{h}2 2 1\n1 1\n"), 3, "row column value"),
        (format!("{h}2 2 1\n1 1 1 1\n"), 3, "row column value"),
        (format!("{h}2 2 1\n1 1 nan\n"), 3, "not finite"),
        (format!("{h}2 2 1\n1 1 inf\n"), 3, "not finite"),
        (format!("{h}2 2 1\n1 1 1.0D+00\n"), 3, "not a number"),
        (
            format!("{h}2 2 1\n1.5 1 1.0\n"),
            3,
            "not a positive integer",
        ),
        (
            format!("{h}2 2 2\n2 1 1.0\n% dup\n2 1 2.0\n"),
            5,
            "duplicate entry (2, 1), also on line 3",
        ),
        (format!("{g}2 2 2\n1 2 1.0\n1 2 1.0\n"), 4, "duplicate"),
    ];
    for (text, line, needle) in cases {
        match read_mtx(text.as_bytes()) {
            Err(Error::MatrixMarket { line: l, message }) => {
                assert_eq!(l, line, "{text:?}: {message}");
                assert!(message.contains(needle), "{text:?}: {message}");
            }
            other => panic!("{text:?}: {other:?}"),
        }
    }
    // Invalid UTF-8 on line 3.
    let mut bytes = format!("{h}1 1 1\n").into_bytes();
    bytes.extend_from_slice(b"1 1 \xff\n");
    assert!(matches!(
        read_mtx(&bytes),
        Err(Error::MatrixMarket { line: 3, .. })
    ));
}

#[test]
fn tolerated_variations() {
    // Upper-case keywords, CRLF line ends, comments and blank lines between
    // entries, integer field, no final newline, an empty matrix.
    let text = "%%MatrixMarket MATRIX Coordinate INTEGER Symmetric\r\n% c\r\n3 3 2\r\n\r\n1 1 4\r\n% c\r\n3 2 -1";
    let (m, s) = read_mtx(text.as_bytes()).unwrap();
    assert_eq!(s, MtxSymmetry::Symmetric);
    let d = dense(&m);
    assert_eq!(d[(0, 0)], 4.0);
    assert_eq!((d[(2, 1)], d[(1, 2)]), (-1.0, -1.0));
    assert_eq!(m.compute_nnz(), 3);
    let (e, _) = read_mtx(b"%%MatrixMarket matrix coordinate real general\n0 0 0\n").unwrap();
    assert_eq!((e.nrows(), e.ncols()), (0, 0));
}

proptest! {
    #![proptest_config(ProptestConfig {
        rng_seed: RngSeed::Fixed(0x0000_006d_7478_0001),
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct(
            "proptest-regressions/mtx.txt",
        ))),
        ..ProptestConfig::with_cases(256)
    })]

    /// Arbitrary corruption of a valid file never panics.
    #[test]
    fn corrupted_files_never_panic(
        cut in 0usize..400,
        flips in proptest::collection::vec((0usize..400, any::<u8>()), 0..6),
    ) {
        let (lap, _) = assemble(&icosphere(0).unwrap(), &Params::default()).unwrap();
        let mut bytes = write_mtx(lap.stiffness.as_ref(), MtxSymmetry::Symmetric).unwrap().into_bytes();
        for (at, b) in flips {
            if at < bytes.len() {
                bytes[at] = b;
            }
        }
        bytes.truncate(cut.max(1).min(bytes.len()));
        let _ = read_mtx(&bytes);
    }

    /// Values round-trip bit for bit, whatever they are (finite).
    #[test]
    fn any_finite_value_round_trips(v in proptest::num::f64::NORMAL | proptest::num::f64::SUBNORMAL | proptest::num::f64::ZERO) {
        let m = convert::from_sprs(&sprs::CsMat::new_csc((1, 1), vec![0, 1], vec![0], vec![v])).unwrap();
        let (back, _) = read_mtx(write_mtx(m.as_ref(), MtxSymmetry::General).unwrap().as_bytes()).unwrap();
        prop_assert_eq!(back.val()[0].to_bits(), v.to_bits());
    }
}
