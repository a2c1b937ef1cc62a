//! Stable mutation fuzzing of the `.npy` and `.mtx` readers, run by
//! `cargo test`: each case takes a seed of `fuzz/corpus/<target>/` (the
//! cargo-fuzz corpus), applies random structure-unaware mutations
//! (`cqhb_testdata::fuzz`) and requires the reader to return without
//! panicking, within a second, and on success a result that is consistent
//! (`.npy`: as many values as the shape holds; `.mtx`: dimensions within
//! `MAX_DIMENSION`, finite values, a symmetric matrix square and equal to
//! its transpose). The real fuzzers (`fuzz/fuzz_targets/`) check the same.
//!
//! Deterministic (fixed proptest seed); `CQHB_FUZZ_CASES` sets the case
//! count of each test.

#![allow(clippy::unwrap_used)] // Tests unwrap: a failure is the assertion.

use cqhb_io::mtx::{MAX_DIMENSION, MtxSymmetry, read_mtx};
use cqhb_io::npy;
use cqhb_testdata::fuzz::{apply, arb_mutations, config, corpus, timed};
use proptest::prelude::*;

/// Cases per test by default: about 1 s on two shared cores.
const CASES: u32 = 100_000;

proptest! {
    #![proptest_config(config(CASES))]

    #[test]
    fn npy(which in any::<prop::sample::Index>(), muts in arb_mutations()) {
        let seeds = corpus("npy");
        let bytes = apply(seeds[which.index(seeds.len())].1.clone(), &muts, &seeds);
        if let Some((shape, data)) = timed("npy", &bytes, npy::decode) {
            let count = shape.iter().try_fold(1usize, |a, &d| a.checked_mul(d));
            prop_assert_eq!(count, Some(data.len()));
        }
    }

    #[test]
    fn mtx(which in any::<prop::sample::Index>(), muts in arb_mutations()) {
        let seeds = corpus("mtx");
        let bytes = apply(seeds[which.index(seeds.len())].1.clone(), &muts, &seeds);
        if let Ok((m, symmetry)) = timed("mtx", &bytes, read_mtx) {
            prop_assert!(m.nrows() <= MAX_DIMENSION && m.ncols() <= MAX_DIMENSION);
            let m = m.as_ref();
            let mut entries = Vec::new();
            for j in 0..m.ncols() {
                let rows = m.symbolic().row_idx_of_col_raw(j);
                let vals = m.val_of_col(j);
                for (&i, &v) in rows.iter().zip(vals) {
                    prop_assert!(i < m.nrows() && v.is_finite());
                    entries.push((i, j, v.to_bits()));
                }
            }
            if symmetry == MtxSymmetry::Symmetric {
                prop_assert_eq!(m.nrows(), m.ncols());
                let mut transposed: Vec<_> = entries.iter().map(|&(i, j, v)| (j, i, v)).collect();
                transposed.sort_unstable();
                entries.sort_unstable();
                prop_assert_eq!(entries, transposed);
            }
        }
    }
}

/// Every seed as it is (no mutation) is read within the time limit.
#[test]
fn seeds_as_they_are() {
    for (name, bytes) in corpus("npy").iter() {
        let _ = timed(name, bytes, npy::decode);
    }
    for (name, bytes) in corpus("mtx").iter() {
        let _ = timed(name, bytes, read_mtx);
    }
}
