//! The Matrix Market reader (`cqhb_io::mtx::read_mtx`) on arbitrary bytes:
//! `Ok` or `Err`, never a panic; an `Ok` matrix is within `MAX_DIMENSION`,
//! its values finite, and a symmetric one square.
#![no_main]

use cqhb_io::mtx::{MAX_DIMENSION, MtxSymmetry, read_mtx};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok((m, symmetry)) = read_mtx(data) {
        assert!(m.nrows() <= MAX_DIMENSION && m.ncols() <= MAX_DIMENSION);
        assert!(m.as_ref().val().iter().all(|v| v.is_finite()));
        if symmetry == MtxSymmetry::Symmetric {
            assert_eq!(m.nrows(), m.ncols());
        }
    }
});
