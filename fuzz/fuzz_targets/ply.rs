//! The PLY reader on arbitrary bytes: `Ok` or `Err`, never a panic or a
//! hang; an `Ok` mesh has in-range indices and finite coordinates.
#![no_main]

use libfuzzer_sys::fuzz_target;

fn check(mesh: &cqhb_mesh::TriMesh) {
    let n = mesh.n_vertices();
    assert!(n > 0 && mesh.n_triangles() > 0);
    assert!(mesh.triangles().iter().flatten().all(|&i| (i as usize) < n));
    assert!(mesh.positions().iter().flatten().all(|x| x.is_finite()));
}

fuzz_target!(|data: &[u8]| {
    if let Ok(mesh) = cqhb_mesh::io::read_bytes(data, cqhb_mesh::Format::Ply) {
        check(&mesh);
    }
});
