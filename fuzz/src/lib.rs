//! What the mesh targets check on an `Ok` mesh, in one place.

/// An `Ok` mesh has a vertex and a face, indices that name vertices and
/// finite coordinates.
pub fn check_mesh(mesh: &cqhb_mesh::TriMesh) {
    let n = mesh.n_vertices();
    assert!(n > 0 && mesh.n_triangles() > 0);
    assert!(mesh.triangles().iter().flatten().all(|&i| (i as usize) < n));
    assert!(mesh.positions().iter().flatten().all(|x| x.is_finite()));
}
