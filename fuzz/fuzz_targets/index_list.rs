//! The index-list parser (`.vts` files and dense maps,
//! `corr::parse_index_list`) on arbitrary bytes, with both index bases and
//! with and without a vertex bound (the first byte chooses): `Ok` or `Err`,
//! never a panic; an `Ok` list is non-empty and within the bound.
#![no_main]

use cqhb_mesh::corr::{IndexBase, parse_index_list};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let (mode, text) = data.split_first().map_or((0, data), |(m, t)| (*m, t));
    let base = if mode & 1 == 0 { IndexBase::One } else { IndexBase::Zero };
    let bound = (mode & 2 != 0).then_some(usize::from(mode >> 2));
    for input in [data, text] {
        if let Ok(list) = parse_index_list(input, base, bound, "vts") {
            assert!(!list.is_empty());
            if let Some(n) = bound {
                assert!(list.iter().all(|&i| (i as usize) < n));
            }
        }
    }
});
