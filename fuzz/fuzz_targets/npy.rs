//! The `.npy` decoder (`cqhb_io::npy::decode`) on arbitrary bytes: `Some` or
//! `None`, never a panic; a decoded array holds as many values as its shape.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Some((shape, values)) = cqhb_io::npy::decode(data) {
        let count = shape.iter().try_fold(1usize, |a, &d| a.checked_mul(d));
        assert_eq!(count, Some(values.len()));
    }
});
