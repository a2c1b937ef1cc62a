//! Heat-method geodesics against closed forms: great-circle distances on the
//! unit sphere, Euclidean distances in the plane.

#![allow(clippy::unwrap_used)]

use cqhb_apps::geodesic::{HeatGeodesics, HeatParams, geodesic_diameter};
use cqhb_laplacian::assemble;
use cqhb_mesh::TriMesh;

fn heat(mesh: &TriMesh) -> HeatGeodesics {
    let (lap, _) = assemble(mesh, &cqhb_laplacian::Params::default()).unwrap();
    HeatGeodesics::new(mesh, &lap, &HeatParams::default()).unwrap()
}

/// Mean and max absolute error of the distances from `sources` against `exact`.
fn errors(
    mesh: &TriMesh,
    sources: &[usize],
    exact: impl Fn([f64; 3], [f64; 3]) -> f64,
) -> (f64, f64) {
    let d = heat(mesh).distances(sources).unwrap();
    let p = mesh.positions();
    let (mut sum, mut max, mut count) = (0.0, 0.0f64, 0usize);
    for (j, &s) in sources.iter().enumerate() {
        assert_eq!(d[(s, j)], 0.0);
        for v in 0..mesh.n_vertices() {
            let e = (d[(v, j)] - exact(p[s], p[v])).abs();
            sum += e;
            max = max.max(e);
            count += 1;
        }
    }
    (sum / count as f64, max)
}

fn great_circle(a: [f64; 3], b: [f64; 3]) -> f64 {
    (a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
        .clamp(-1.0, 1.0)
        .acos()
}

#[test]
fn sphere_distances_are_great_circles_and_converge() {
    let mut previous = f64::INFINITY;
    for level in [3, 4, 5] {
        let mesh = cqhb_mesh::synthetic::icosphere(level).unwrap();
        let (mean, max) = errors(&mesh, &[0, 17, 101], great_circle);
        println!("icosphere {level}: mean error {mean:.4}, max {max:.4} (diameter π)");
        assert!(mean < 0.04 * std::f64::consts::PI, "level {level}: {mean}");
        assert!(mean < previous, "refinement reduces the error");
        previous = mean;
    }
}

#[test]
fn plane_distances_are_euclidean() {
    let mesh = cqhb_mesh::synthetic::grid(40, 40, 1.0, 1.0).unwrap();
    // the centre vertex
    let c = (0..mesh.n_vertices())
        .min_by(|&a, &b| {
            let d = |v: usize| {
                let p = mesh.positions()[v];
                (p[0] - 0.5).powi(2) + (p[1] - 0.5).powi(2)
            };
            d(a).total_cmp(&d(b))
        })
        .unwrap();
    let euclid = |a: [f64; 3], b: [f64; 3]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
    let (mean, max) = errors(&mesh, &[c], euclid);
    println!("plane: mean error {mean:.4}, max {max:.4}");
    assert!(mean < 0.02 && max < 0.06, "{mean} {max}");
}

#[test]
fn sphere_diameter_is_pi() {
    let mesh = cqhb_mesh::synthetic::icosphere(4).unwrap();
    let d = geodesic_diameter(&heat(&mesh), 4).unwrap();
    assert!(
        (d - std::f64::consts::PI).abs() < 0.05 * std::f64::consts::PI,
        "{d}"
    );
}

#[test]
fn sources_out_of_range_are_errors() {
    let mesh = cqhb_mesh::synthetic::icosphere(1).unwrap();
    assert!(heat(&mesh).distances(&[0, 42]).is_err());
}

/// Two unit spheres 10 apart: distances within the source's sphere are its
/// great circles as on one sphere, to the other sphere infinite; the
/// diameter is the finite one (π).
#[test]
fn other_components_are_infinitely_far() {
    let one = cqhb_mesh::synthetic::icosphere(3).unwrap();
    let n = one.n_vertices();
    let mut pos = one.positions().to_vec();
    pos.extend(one.positions().iter().map(|p| [p[0] + 10.0, p[1], p[2]]));
    let mut tris = one.triangles().to_vec();
    tris.extend(one.triangles().iter().map(|t| t.map(|v| v + n as u32)));
    let two = TriMesh::new(pos, tris).unwrap();
    let d1 = heat(&one).distances(&[0, 7]).unwrap();
    let d2 = heat(&two).distances(&[0, n + 7]).unwrap();
    for v in 0..n {
        assert!((d2[(v, 0)] - d1[(v, 0)]).abs() < 1e-6);
        assert!((d2[(n + v, 1)] - d1[(v, 1)]).abs() < 1e-6);
        assert_eq!(d2[(n + v, 0)], f64::INFINITY);
        assert_eq!(d2[(v, 1)], f64::INFINITY);
    }
    let diameter = geodesic_diameter(&heat(&two), 4).unwrap();
    assert!((diameter - std::f64::consts::PI).abs() < 0.1, "{diameter}");
}
