//! The STL reader on arbitrary bytes: `Ok` or `Err`, never a panic or a
//! hang; an `Ok` mesh has in-range indices and finite coordinates.
#![no_main]

use cqhb_fuzz::check_mesh;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(mesh) = cqhb_mesh::io::read_bytes(data, cqhb_mesh::Format::Stl) {
        check_mesh(&mesh);
    }
});
