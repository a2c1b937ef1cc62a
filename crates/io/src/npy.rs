//! A minimal NumPy `.npy` (format version 1.0) writer and reader for
//! little-endian `float64` arrays (and a writer for `int64` index vectors).
//!
//! Layout: the magic `\x93NUMPY`, version bytes `1 0`, a little-endian
//! `u16` header length, then the header dict
//! `{'descr': '<f8', 'fortran_order': False, 'shape': (n, k), }` padded with
//! spaces so that magic + version + length + header is a multiple of 64
//! bytes and ending in `\n`; then the data in C (row-major) order.
//!
//! Our own codec rather than the `npyz` crate: npyz writes the shape as
//! `(n, k, )`, which would change the bytes of every file cqhb writes, and
//! the subset needed here (two dtypes, C order, version 1.0) is a hundred
//! lines.

use faer::MatRef;

const MAGIC: &[u8] = b"\x93NUMPY";

/// The `.npy` bytes of a C-order `float64` array of `shape` holding `data`.
///
/// # Panics
/// If `data.len()` is not the product of `shape`.
pub fn encode(shape: &[usize], data: &[f64]) -> Vec<u8> {
    assert_eq!(
        shape.iter().product::<usize>(),
        data.len(),
        "npy::encode: shape and data length"
    );
    let mut out = header(shape, "<f8", 8 * data.len());
    for v in data {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

/// The `.npy` bytes of a vector of indices as little-endian `int64`
/// (`'<i8'`, shape `(n,)`), e.g. a point-to-point map.
pub fn encode_indices(v: &[usize]) -> Vec<u8> {
    let mut out = header(&[v.len()], "<i8", 8 * v.len());
    for &i in v {
        out.extend_from_slice(&(i as i64).to_le_bytes());
    }
    out
}

/// Magic, version, length and the padded header dict, with room for `data_bytes`.
fn header(shape: &[usize], descr: &str, data_bytes: usize) -> Vec<u8> {
    let shape_str = match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|s| s.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let mut header =
        format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape_str}, }}");
    let unpadded = MAGIC.len() + 2 + 2 + header.len() + 1;
    let pad = (64 - unpadded % 64) % 64;
    header.extend(std::iter::repeat_n(' ', pad));
    header.push('\n');
    let mut out = Vec::with_capacity(MAGIC.len() + 4 + header.len() + data_bytes);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&[1, 0]);
    // The header of an array of up to 2-D shape is far below 65,535 bytes.
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out
}

/// `.npy` bytes of a vector (shape `(k,)`).
pub fn encode_vector(v: &[f64]) -> Vec<u8> {
    encode(&[v.len()], v)
}

/// `.npy` bytes of a matrix (shape `(n, k)`, C order).
pub fn encode_matrix(m: MatRef<'_, f64>) -> Vec<u8> {
    let (n, k) = (m.nrows(), m.ncols());
    let mut data = Vec::with_capacity(n * k);
    for i in 0..n {
        for j in 0..k {
            data.push(m[(i, j)]);
        }
    }
    encode(&[n, k], &data)
}

/// Parses `.npy` v1.0 bytes written by [`encode`] (`<f8`, C order) into
/// the shape and the data; `None` for anything else.
pub fn decode(bytes: &[u8]) -> Option<(Vec<usize>, Vec<f64>)> {
    if bytes.len() < 10 || &bytes[..6] != MAGIC || bytes[6] != 1 || bytes[7] != 0 {
        return None;
    }
    let hlen = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let header = std::str::from_utf8(bytes.get(10..10 + hlen)?).ok()?;
    if !header.contains("'descr': '<f8'")
        || !header.contains("'fortran_order': False")
        || !header.ends_with('\n')
    {
        return None;
    }
    let s = header.split("'shape': (").nth(1)?;
    let s = &s[..s.find(')')?];
    let shape: Vec<usize> = s
        .split(',')
        .map(str::trim)
        .filter(|t| !t.is_empty())
        .map(|t| t.parse().ok())
        .collect::<Option<_>>()?;
    // Checked: a shape such as `(4294967296, 4294967296, 2)` overflows
    // `usize` (a panic with overflow checks, and without them a wrapped
    // count of 0 that an empty body would match).
    let count = shape.iter().try_fold(1usize, |a, &d| a.checked_mul(d))?;
    let body = bytes.get(10 + hlen..)?;
    if Some(body.len()) != count.checked_mul(8) {
        return None;
    }
    let data = body
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
        .collect();
    Some((shape, data))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_is_padded_to_64_and_round_trips() {
        let bytes = encode(&[2, 3], &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let hlen = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        assert_eq!((10 + hlen) % 64, 0);
        assert_eq!(bytes[10 + hlen - 1], b'\n');
        let (shape, data) = decode(&bytes).unwrap();
        assert_eq!(shape, vec![2, 3]);
        assert_eq!(data, vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let v = encode_vector(&[0.5]);
        let (shape, data) = decode(&v).unwrap();
        assert_eq!((shape, data), (vec![1], vec![0.5]));
        assert!(std::str::from_utf8(&v[10..]).unwrap_or("").is_empty() || v.len() == 64 + 8);
    }

    /// A header-only `.npy` with this `shape` (no data).
    fn forged(shape: &str) -> Vec<u8> {
        let header = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': {shape}, }}");
        let text = format!("{header:<117}\n");
        let mut out = b"\x93NUMPY\x01\x00".to_vec();
        out.extend_from_slice(&(text.len() as u16).to_le_bytes());
        out.extend_from_slice(text.as_bytes());
        out
    }

    #[test]
    fn a_shape_overflowing_usize_is_refused() {
        // fuzz/corpus/npy/huge-shape.npy: 2^65 elements (the product overflowed)
        assert_eq!(decode(&forged("(4294967296, 4294967296, 2)")), None);
        // count-times-8-wraps.npy: 2^61 elements, 8 * count wrapped to 0
        assert_eq!(decode(&forged("(2305843009213693952,)")), None);
        assert_eq!(decode(&forged("(0, 4)")), Some((vec![0, 4], vec![])));
    }

    #[test]
    fn index_vectors_are_int64() {
        let bytes = encode_indices(&[3, 0, 7]);
        let hlen = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        assert_eq!((10 + hlen) % 64, 0);
        let header = std::str::from_utf8(&bytes[10..10 + hlen]).unwrap();
        assert!(header.contains("'descr': '<i8'") && header.contains("'shape': (3,)"));
        let data: Vec<i64> = bytes[10 + hlen..]
            .chunks_exact(8)
            .map(|c| i64::from_le_bytes(c.try_into().unwrap()))
            .collect();
        assert_eq!(data, [3, 0, 7]);
    }
}
