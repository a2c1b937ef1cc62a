//! Matrix Market (`.mtx`) coordinate files: writer and validating reader.
//!
//! Format written:
//!
//! ```text
//! %%MatrixMarket matrix coordinate real symmetric
//! % written by cqhb-laplacian VERSION
//! n n k
//! i j value        (k lines, 1-based indices)
//! ```
//!
//! A `symmetric` file holds the lower triangle only ($i \ge j$), as the
//! format prescribes; `general` holds every stored entry. Entries are
//! written column by column with rows increasing, every *stored* entry
//! included (explicit zeros too, so the pattern survives a round trip).
//! Values are printed in the shortest decimal form that parses back to the
//! same `f64` (Rust's `{:e}`), so writing and reading is bitwise exact.
//!
//! The reader accepts `coordinate` files with field `real` or `integer` and
//! symmetry `general` or `symmetric` (keywords case-insensitive); `%`
//! comment lines and blank lines are skipped anywhere after the banner. It
//! never panics and names the 1-based line of every problem: a bad banner,
//! an unsupported kind (`array`, `complex`, `pattern`, `skew-symmetric`,
//! `hermitian`), a bad size line, a symmetric file that is not square,
//! dimensions above [`MAX_DIMENSION`], an index out of range or a zero
//! index, an entry above the diagonal in a symmetric file, a value that is
//! not a finite number, too few or too many entries, and **duplicate
//! entries, which are refused** (naming both lines) rather than summed: a
//! file this crate writes never has them, and summing would hide a
//! corrupted or concatenated file. A symmetric file is returned with both
//! triangles stored.

use std::path::Path;

use faer::sparse::{SparseColMat, SparseColMatRef};

use cqhb_laplacian::convert::checked_csc;

use crate::error::Error;

/// Largest number of rows or columns the reader accepts ($2^{26}$): the
/// column pointers of a larger matrix would take more than 512 MB, which a
/// few bytes of header should not be able to demand.
pub const MAX_DIMENSION: usize = 1 << 26;

/// The symmetry keyword of a Matrix Market file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MtxSymmetry {
    /// Every entry stored.
    General,
    /// Lower triangle stored; the matrix is its own transpose.
    Symmetric,
}

impl MtxSymmetry {
    fn keyword(self) -> &'static str {
        match self {
            MtxSymmetry::General => "general",
            MtxSymmetry::Symmetric => "symmetric",
        }
    }
}

/// The Matrix Market text of `m`.
///
/// # Errors
/// With [`MtxSymmetry::Symmetric`]: [`Error::NotSymmetric`] naming
/// the first entry whose mirror is missing or has other bits (or
/// [`Error::InvalidMatrix`] if `m` is not square).
pub fn write_mtx(
    m: SparseColMatRef<'_, usize, f64>,
    symmetry: MtxSymmetry,
) -> Result<String, Error> {
    use std::fmt::Write;
    let (nrows, ncols) = (m.nrows(), m.ncols());
    if symmetry == MtxSymmetry::Symmetric {
        check_symmetric(m)?;
    }
    let count = match symmetry {
        MtxSymmetry::General => m.compute_nnz(),
        MtxSymmetry::Symmetric => (0..ncols)
            .map(|c| m.row_idx_of_col_raw(c).iter().filter(|&&r| r >= c).count())
            .sum(),
    };
    let mut s = String::with_capacity(64 + 32 * count);
    // Writing into a String cannot fail.
    let _ = writeln!(
        s,
        "%%MatrixMarket matrix coordinate real {}",
        symmetry.keyword()
    );
    // The comment line keeps the name of the crate that first wrote these
    // files, so that the bytes stay what they always were.
    let _ = writeln!(
        s,
        "% written by cqhb-laplacian {}",
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(s, "{nrows} {ncols} {count}");
    for c in 0..ncols {
        for (&r, &v) in m.row_idx_of_col_raw(c).iter().zip(m.val_of_col(c)) {
            if symmetry == MtxSymmetry::General || r >= c {
                let _ = writeln!(s, "{} {} {v:e}", r + 1, c + 1);
            }
        }
    }
    Ok(s)
}

/// Writes `m` to `path` atomically (see [`cqhb_mesh::io::write_atomic`]).
///
/// # Errors
/// As [`write_mtx`], and [`Error::Write`] when the file cannot be written.
pub fn write_mtx_path(
    path: &Path,
    m: SparseColMatRef<'_, usize, f64>,
    symmetry: MtxSymmetry,
) -> Result<(), Error> {
    let text = write_mtx(m, symmetry)?;
    cqhb_mesh::io::write_atomic(path, text.as_bytes())?;
    Ok(())
}

fn check_symmetric(m: SparseColMatRef<'_, usize, f64>) -> Result<(), Error> {
    let n = m.ncols();
    if m.nrows() != n {
        return Err(Error::InvalidMatrix(format!(
            "a {}×{n} matrix cannot be written as symmetric",
            m.nrows()
        )));
    }
    for c in 0..n {
        for (&r, &v) in m.row_idx_of_col_raw(c).iter().zip(m.val_of_col(c)) {
            if r == c {
                continue;
            }
            let rows = m.row_idx_of_col_raw(r);
            let mirror = rows.binary_search(&c).ok().map(|k| m.val_of_col(r)[k]);
            if mirror.map(f64::to_bits) != Some(v.to_bits()) {
                return Err(Error::NotSymmetric { row: r, col: c });
            }
        }
    }
    Ok(())
}

/// Reads a Matrix Market coordinate file (see the module docs for what is
/// accepted); a symmetric file comes back with both triangles stored.
///
/// # Errors
/// [`Error::MatrixMarket`] naming the line of the first problem.
pub fn read_mtx(bytes: &[u8]) -> Result<(SparseColMat<usize, f64>, MtxSymmetry), Error> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let line = 1 + bytes[..e.valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        err(line, "not valid UTF-8 text".into())
    })?;
    let mut lines = text
        .split('\n')
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')));

    // Banner.
    let (_, banner) = lines.next().unwrap_or((1, ""));
    let symmetry = parse_banner(banner)?;

    // Size line: the first line that is neither a comment nor blank.
    let mut content = lines.filter(|(_, l)| {
        let t = l.trim_start();
        !t.is_empty() && !t.starts_with('%')
    });
    let last_line = text.lines().count();
    let Some((size_line, size)) = content.next() else {
        return Err(err(
            last_line + 1,
            "missing size line `rows cols entries`".into(),
        ));
    };
    let tokens: Vec<&str> = size.split_whitespace().collect();
    if tokens.len() != 3 {
        return Err(err(
            size_line,
            format!("size line must be `rows cols entries`, found {size:?}"),
        ));
    }
    let parse_count = |tok: &str, what: &str| {
        tok.parse::<usize>().map_err(|_| {
            err(
                size_line,
                format!("{what} {tok:?} is not a non-negative integer"),
            )
        })
    };
    let nrows = parse_count(tokens[0], "row count")?;
    let ncols = parse_count(tokens[1], "column count")?;
    let nnz = parse_count(tokens[2], "entry count")?;
    if nrows > MAX_DIMENSION || ncols > MAX_DIMENSION {
        return Err(err(
            size_line,
            format!("{nrows}×{ncols} exceeds the largest supported dimension {MAX_DIMENSION}"),
        ));
    }
    if symmetry == MtxSymmetry::Symmetric && nrows != ncols {
        return Err(err(
            size_line,
            format!("a symmetric matrix must be square, not {nrows}×{ncols}"),
        ));
    }
    let max_entries = match symmetry {
        MtxSymmetry::General => (nrows as u128) * (ncols as u128),
        MtxSymmetry::Symmetric => (nrows as u128) * (nrows as u128 + 1) / 2,
    };
    if nnz as u128 > max_entries {
        return Err(err(
            size_line,
            format!(
                "{nnz} entries cannot fit a {nrows}×{ncols} {} matrix",
                symmetry.keyword()
            ),
        ));
    }

    // Entries: (column, row, value, line). Each takes at least 6 bytes of
    // input, which bounds what is reserved whatever the header claims.
    let mut entries: Vec<(usize, usize, f64, usize)> =
        Vec::with_capacity(nnz.min(bytes.len() / 6 + 1) * 2);
    let mut count = 0usize;
    for (line, l) in content {
        if count == nnz {
            return Err(err(line, format!("more entries than the {nnz} announced")));
        }
        let mut tok = l.split_whitespace();
        let (Some(ti), Some(tj), Some(tv), None) = (tok.next(), tok.next(), tok.next(), tok.next())
        else {
            return Err(err(
                line,
                format!("an entry must be `row column value`, found {l:?}"),
            ));
        };
        let index = |t: &str, what: &str, max: usize| -> Result<usize, Error> {
            match t.parse::<usize>() {
                Ok(k) if (1..=max).contains(&k) => Ok(k - 1),
                Ok(k) => Err(err(
                    line,
                    format!("{what} index {k} is out of range 1..={max}"),
                )),
                Err(_) => Err(err(
                    line,
                    format!("{what} index {t:?} is not a positive integer"),
                )),
            }
        };
        let i = index(ti, "row", nrows)?;
        let j = index(tj, "column", ncols)?;
        let v = match tv.parse::<f64>() {
            Ok(v) if v.is_finite() => v,
            Ok(v) => return Err(err(line, format!("value {v} is not finite"))),
            Err(_) => return Err(err(line, format!("value {tv:?} is not a number"))),
        };
        if symmetry == MtxSymmetry::Symmetric && i < j {
            return Err(err(
                line,
                format!(
                    "entry ({}, {}) lies above the diagonal; a symmetric file stores the lower triangle",
                    i + 1,
                    j + 1
                ),
            ));
        }
        entries.push((j, i, v, line));
        if symmetry == MtxSymmetry::Symmetric && i != j {
            entries.push((i, j, v, line));
        }
        count += 1;
    }
    if count < nnz {
        return Err(err(
            last_line + 1,
            format!("expected {nnz} entries, found {count}"),
        ));
    }

    entries.sort_unstable_by_key(|e| (e.0, e.1));
    for w in entries.windows(2) {
        if (w[0].0, w[0].1) == (w[1].0, w[1].1) {
            let (first, second) = (w[0].3.min(w[1].3), w[0].3.max(w[1].3));
            return Err(err(
                second,
                format!(
                    "duplicate entry ({}, {}), also on line {first}",
                    w[0].1 + 1,
                    w[0].0 + 1
                ),
            ));
        }
    }
    let mut col_ptr = vec![0usize; ncols + 1];
    for e in &entries {
        col_ptr[e.0 + 1] += 1;
    }
    for c in 0..ncols {
        col_ptr[c + 1] += col_ptr[c];
    }
    let row_idx = entries.iter().map(|e| e.1).collect();
    let val = entries.iter().map(|e| e.2).collect();
    let m = checked_csc(nrows, ncols, col_ptr, row_idx, val)
        .map_err(|e| err(size_line, e.to_string()))?;
    Ok((m, symmetry))
}

/// Reads the Matrix Market file at `path`.
///
/// # Errors
/// [`Error::Io`] when the file cannot be read or is not a regular file,
/// or [`Error::InFile`] wrapping the [`read_mtx`] error with the file's
/// name.
pub fn read_mtx_path(path: &Path) -> Result<(SparseColMat<usize, f64>, MtxSymmetry), Error> {
    // a regular file only: a FIFO would block, a device never end
    let bytes = cqhb_mesh::io::read_regular_file(path).map_err(|e| match e {
        cqhb_mesh::Error::Io { path, source } => Error::Io { path, source },
        other => Error::Write(other),
    })?;
    read_mtx(&bytes).map_err(|e| e.in_file(path))
}

fn parse_banner(banner: &str) -> Result<MtxSymmetry, Error> {
    let t: Vec<&str> = banner.split_whitespace().collect();
    if t.first()
        .is_none_or(|w| !w.eq_ignore_ascii_case("%%MatrixMarket"))
    {
        return Err(err(
            1,
            "the first line must start with `%%MatrixMarket`".into(),
        ));
    }
    if t.len() != 5 {
        return Err(err(
            1,
            "the banner must be `%%MatrixMarket matrix coordinate real general|symmetric`".into(),
        ));
    }
    let lower: Vec<String> = t[1..].iter().map(|w| w.to_ascii_lowercase()).collect();
    if lower[0] != "matrix" {
        return Err(err(
            1,
            format!("object {:?} is not supported (only `matrix`)", t[1]),
        ));
    }
    if lower[1] != "coordinate" {
        return Err(err(
            1,
            format!("format {:?} is not supported (only `coordinate`)", t[2]),
        ));
    }
    if lower[2] != "real" && lower[2] != "integer" {
        return Err(err(
            1,
            format!(
                "field {:?} is not supported (only `real` and `integer`)",
                t[3]
            ),
        ));
    }
    match lower[3].as_str() {
        "general" => Ok(MtxSymmetry::General),
        "symmetric" => Ok(MtxSymmetry::Symmetric),
        _ => Err(err(
            1,
            format!(
                "symmetry {:?} is not supported (only `general` and `symmetric`)",
                t[4]
            ),
        )),
    }
}

fn err(line: usize, message: String) -> Error {
    Error::MatrixMarket { line, message }
}
