//! The CLI's files: `W.mtx`, `D.mtx` and `laplacian.json`.
#![allow(clippy::unwrap_used)] // Tests unwrap: a failure is the assertion.

mod common;

use common::*;
use cqhb_io::laplacian_dir::{MASS_FILE, REPORT_FILE, STIFFNESS_FILE, write};
use cqhb_io::mtx::read_mtx_path;
use cqhb_laplacian::{MassKind, Params, assemble};
use cqhb_mesh::TriMesh;
use cqhb_mesh::synthetic::icosphere;

#[test]
fn writes_matrices_and_report() {
    let base = icosphere(2).unwrap();
    let mut t = base.triangles().to_vec();
    t.push([0, 0, 1]);
    let mesh = TriMesh::new(base.positions().to_vec(), t).unwrap();
    for kind in [MassKind::Barycentric, MassKind::Full] {
        let params = Params {
            mass: kind,
            ..Params::default()
        };
        let (lap, info) = assemble(&mesh, &params).unwrap();
        // A folder that does not exist yet (nested) is created.
        let dir = temp_dir(kind.name()).join("out");
        write(&dir, &lap, &info).unwrap();

        let (w, _) = read_mtx_path(&dir.join(STIFFNESS_FILE)).unwrap();
        assert_eq!(entries(&w), entries(&lap.stiffness));
        let (d, _) = read_mtx_path(&dir.join(MASS_FILE)).unwrap();
        assert_eq!(entries(&d), entries(&lap.mass.to_sparse()));

        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join(REPORT_FILE)).unwrap()).unwrap();
        assert_eq!(json["n"], info.n);
        assert_eq!(json["nnz"], info.nnz);
        // (serde_json's default float parser may be off by an ulp.)
        assert!((json["area"].as_f64().unwrap() - info.area).abs() <= 1e-15 * info.area);
        assert_eq!(json["mass_kind"], kind.name());
        assert_eq!(json["intrinsic_delaunay"], false);
        assert_eq!(json["degenerate_policy"], "mollify");
        assert_eq!(json["flips"], 0);
        assert_eq!(json["degenerate_faces"]["count"], 1);
        assert_eq!(
            json["degenerate_faces"]["repeated_vertex"][0],
            mesh.n_triangles() - 1
        );
        assert!(
            json["degenerate_faces"]["collapsed"]
                .as_array()
                .unwrap()
                .is_empty()
        );
        assert!(json["timings_s"]["assembly"].as_f64().unwrap() >= 0.0);
        assert_eq!(json["files"]["stiffness"], "W.mtx");
        // No temporary files are left behind.
        let names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names.len(), 3, "{names:?}");
        std::fs::remove_dir_all(dir.parent().unwrap()).unwrap();
    }
}

#[test]
fn an_unwritable_folder_is_an_error() {
    let file = temp_dir("file");
    std::fs::write(&file, b"not a folder").unwrap();
    let (lap, info) = assemble(&icosphere(0).unwrap(), &Params::default()).unwrap();
    let e = write(&file, &lap, &info).unwrap_err();
    assert!(e.to_string().contains(&*file.to_string_lossy()), "{e}");
    std::fs::remove_file(&file).unwrap();
}
