//! Every mesh and correspondence file of the shared data parses, with the
//! counts of the catalogue, validates, and round-trips through every format.
//! Skips (printing why) when the data folder is absent.

#![allow(clippy::unwrap_used)] // Tests unwrap: a failure is the assertion.

use cqhb_mesh::corr::{self, IndexBase};
use cqhb_mesh::validate::validate;
use cqhb_mesh::{Format, TriMesh, WriteOptions, io, read_path};
use cqhb_testdata::{CATALOGUE, corres, data_or_skip};

#[test]
fn every_catalogued_mesh_parses_with_its_counts_and_validates() {
    let dir = data_or_skip!();
    for &(rel, nv, nf) in CATALOGUE {
        let mesh = read_path(dir.join(rel), None).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!((mesh.n_vertices(), mesh.n_triangles()), (nv, nf), "{rel}");
        let r = validate(&mesh);
        assert!(r.area > 0.0, "{rel}");
        assert_eq!(r.vertices, nv);
        assert!(r.components >= 1, "{rel}");
    }
}

#[test]
fn known_topology_of_real_meshes() {
    let dir = data_or_skip!();
    let report = |rel: &str| validate(&read_path(dir.join(rel), None).unwrap());
    // Fertility has genus 4; camel_b is open. The data README says the bunny
    // "has holes", but this copy is watertight (every edge has two triangles,
    // checked independently by counting edges in Python): genus 0.
    let fertility = report("misc/fertility.off");
    assert_eq!(fertility.genus, Some(4), "{:?}", fertility.findings());
    assert_eq!(fertility.boundary_loops, 0);
    let camel_b = report("misc/camel_b.obj");
    assert!(camel_b.boundary_loops > 0);
    let bunny = report("misc/bunny.off");
    assert_eq!((bunny.boundary_loops, bunny.genus), (0, Some(0)));
    let cat = report("tosca-iso/cat0.off");
    assert_eq!(cat.components, 1);
}

fn same_triangles_within(a: &TriMesh, b: &TriMesh, rel_tol: f64) {
    assert_eq!(a.n_triangles(), b.n_triangles());
    let scale = a.bounding_box().diagonal();
    for t in 0..a.n_triangles() {
        for (p, q) in a.corners(t).iter().zip(b.corners(t).iter()) {
            for k in 0..3 {
                assert!(
                    (p[k] - q[k]).abs() <= rel_tol * scale,
                    "triangle {t}: {p:?} vs {q:?}"
                );
            }
        }
    }
}

#[test]
fn real_meshes_round_trip_through_every_format() {
    let dir = data_or_skip!();
    for &(rel, ..) in CATALOGUE {
        let mesh = read_path(dir.join(rel), None).unwrap();
        for format in Format::ALL {
            let bytes = io::write_bytes(&mesh, format, &WriteOptions::default()).unwrap();
            let back =
                io::read_bytes(&bytes, format).unwrap_or_else(|e| panic!("{rel} as {format}: {e}"));
            if format.stores_f64() {
                assert_eq!(back, mesh, "{rel} as {format}");
            } else if format == Format::Stl {
                // STL keeps only triangle soup; welding rebuilds connectivity.
                same_triangles_within(&mesh, &back, 1e-6);
            } else {
                assert_eq!(back.triangles(), mesh.triangles(), "{rel} as {format}");
                same_triangles_within(&mesh, &back, 1e-6);
            }
        }
    }
}

#[test]
fn correspondence_files_parse_within_their_shapes() {
    let dir = data_or_skip!();
    let (cat, lion, horse, camel) = (7207, 5000, 8431, 21887);
    let p = corr::read_pairs(
        dir.join(corres::CAT_LION_LANDMARKS),
        IndexBase::Zero,
        [Some(cat), Some(lion)],
    )
    .unwrap();
    assert_eq!(p.len(), 20);
    let p = corr::read_pairs(
        dir.join(corres::CAT_LION_MARKERS),
        IndexBase::Zero,
        [Some(cat), Some(lion)],
    )
    .unwrap();
    assert_eq!(p.len(), 55);
    let p = corr::read_pairs(
        dir.join(corres::HORSE_CAMEL_MARKERS),
        IndexBase::Zero,
        [Some(horse), Some(camel)],
    )
    .unwrap();
    assert_eq!(p.len(), 124);
    let p2p =
        corr::read_dense_map(dir.join(corres::LION_TO_CAT), IndexBase::Zero, lion, cat).unwrap();
    assert_eq!(p2p.len(), lion);
    // Swapped bounds must fail, naming the file and a line.
    let e = corr::read_pairs(
        dir.join(corres::HORSE_CAMEL_MARKERS),
        IndexBase::Zero,
        [Some(camel), Some(horse)],
    )
    .unwrap_err();
    assert!(e.to_string().contains("markers-124.txt:"), "{e}");

    for (set, rows) in [("tosca-iso", 5000), ("tosca-noniso", 900)] {
        for &(rel, nv, _) in CATALOGUE
            .iter()
            .filter(|(r, ..)| r.starts_with(&format!("{set}/")))
        {
            let stem = rel
                .trim_start_matches(&format!("{set}/"))
                .trim_end_matches(".off");
            for suffix in ["vts", "sym.vts"] {
                let f = dir
                    .join(set)
                    .join("corres")
                    .join(format!("{stem}.{suffix}"));
                let v = corr::read_vts(&f, Some(nv)).unwrap_or_else(|e| panic!("{e}"));
                assert_eq!(v.len(), rows, "{}", f.display());
            }
        }
    }
}
