//! The pair-file parser (`corr::parse_pairs`) on arbitrary bytes, with both
//! index bases and with and without vertex bounds (the first byte chooses):
//! `Ok` or `Err`, never a panic; `Ok` pairs are non-empty and within the bounds.
#![no_main]

use cqhb_mesh::corr::{IndexBase, parse_pairs};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let (mode, text) = data.split_first().map_or((0, data), |(m, t)| (*m, t));
    let base = if mode & 1 == 0 { IndexBase::Zero } else { IndexBase::One };
    let bound = (mode & 2 != 0).then_some(usize::from(mode >> 2));
    for input in [data, text] {
        if let Ok(pairs) = parse_pairs(input, base, [bound, bound]) {
            assert!(!pairs.is_empty());
            if let Some(n) = bound {
                assert!(pairs.iter().flatten().all(|&i| (i as usize) < n));
            }
        }
    }
});
