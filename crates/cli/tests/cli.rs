//! End-to-end tests of the `cqhb` binary: exit codes, error lines, JSON output.

#![allow(clippy::unwrap_used)] // Tests unwrap: a failure is the assertion.

mod common;

use std::path::{Path, PathBuf};
use std::time::Duration;

use common::{cqhb, read_npy, s, tmp_dir};

use cqhb_testdata::{CATALOGUE, data_or_skip, fixtures_dir};

fn info_json(path: &Path) -> serde_json::Value {
    let r = cqhb(&["info", "--json", s(path)]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    serde_json::from_str(&r.stdout).unwrap()
}

#[test]
fn generate_then_info() {
    let d = tmp_dir("generate");
    let cases: &[(&[&str], &str, u64, u64)] = &[
        (&["icosphere", "--level", "2"], "ico.off", 162, 320),
        (&["grid", "--nx", "4", "--ny", "3"], "grid.ply", 20, 24),
        (
            &["torus", "--major-segments", "8", "--minor-segments", "5"],
            "torus.obj",
            40,
            80,
        ),
        (
            &["ellipsoid", "--level", "1", "--axes", "1,2,3"],
            "ell.stl",
            42,
            80,
        ),
        (&["bumpy", "--level", "1"], "bumpy.glb", 42, 80),
    ];
    for (shape, file, nv, nf) in cases {
        let out = d.join(file);
        let mut args = vec!["generate"];
        args.extend_from_slice(shape);
        args.push(s(&out));
        let r = cqhb(&args);
        assert_eq!(r.code, 0, "{args:?}: {}", r.stderr);
        let j = info_json(&out);
        assert_eq!(j["vertices"], *nv, "{file}");
        assert_eq!(j["faces"], *nf, "{file}");
    }
    let j = info_json(&d.join("torus.obj"));
    assert_eq!(j["genus"], 1);
    assert_eq!(j["boundary_loops"], 0);
    let j = info_json(&d.join("grid.ply"));
    assert_eq!(j["boundary_loops"], 1);
    // Subdivision and jitter.
    let out = d.join("sub.off");
    let r = cqhb(&[
        "generate",
        "icosphere",
        "--level",
        "1",
        "--subdivide",
        "1",
        "--jitter",
        "0.01",
        "--seed",
        "3",
        s(&out),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(info_json(&out)["vertices"], 162);
    // Invalid parameters are the user's error.
    let r = cqhb(&["generate", "icosphere", "--level", "40", s(&out)]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    let r = cqhb(&[
        "generate",
        "icosphere",
        "--level",
        "3",
        "--subdivide",
        "20",
        s(&out),
    ]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    let r = cqhb(&["generate", "torus", "--minor-radius", "2", s(&out)]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn info_of_several_meshes_is_a_json_list() {
    let v = fixtures_dir().join("valid");
    let r = cqhb(&[
        "info",
        "--json",
        s(&v.join("quad-comments.off")),
        s(&v.join("slashes-negative.obj")),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let j: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    let list = j.as_array().unwrap();
    assert_eq!(list.len(), 2);
    for m in list {
        assert_eq!(m["vertices"], 4);
        assert_eq!(m["faces"], 2);
        assert_eq!(m["area"], 1.0);
    }
    let r = cqhb(&["info", s(&v.join("quad-comments.off"))]);
    assert_eq!(r.code, 0);
    assert!(r.stdout.contains("findings      none"), "{}", r.stdout);
}

#[test]
fn every_malformed_fixture_exits_2_with_one_line_naming_the_file() {
    let dir = fixtures_dir().join("malformed");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert!(
        files.len() >= 30,
        "the corpus is catalogued in fixtures/README.md"
    );
    for f in files {
        let r = cqhb(&["info", s(&f)]);
        let name = f.file_name().unwrap().to_str().unwrap();
        assert_eq!(r.code, 2, "{name}: {}", r.stderr);
        assert!(!r.stderr.contains("panicked"), "{name}: {}", r.stderr);
        let first = r.stderr.lines().next().unwrap_or_default();
        assert!(first.starts_with("cqhb: error: "), "{name}: {}", r.stderr);
        assert!(
            first.contains(name),
            "{name}: the error must name the file: {first}"
        );
        assert!(r.stderr.lines().count() <= 3, "{name}: {}", r.stderr);
        assert!(
            r.elapsed < Duration::from_secs(1),
            "{name} took {:?}",
            r.elapsed
        );
        assert!(r.stdout.is_empty(), "{name}");
    }
}

/// Issue #15 item 9: a vertex in no face is named, not reported as
/// "B[4,4] = 0"; by `eigs` and by the commands that build bases.
#[test]
fn a_vertex_in_no_face_is_named() {
    let d = tmp_dir("unreferenced");
    let mesh = d.join("tet-plus-one.off");
    std::fs::write(
        &mesh,
        "OFF\n5 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n5 5 5\n3 0 1 2\n3 0 1 3\n3 0 2 3\n3 1 2 3\n",
    )
    .unwrap();
    let r = cqhb(&["eigs", s(&mesh), "--k", "2", "--out", s(&d.join("e"))]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr.contains("vertex 4 is in no face") && !r.stderr.contains("B[4,4]"),
        "{}",
        r.stderr
    );
    let r = cqhb(&[
        "couple",
        s(&mesh),
        s(&mesh),
        "--corr",
        "identity",
        "--k",
        "2",
        "--k-prime",
        "3",
        "--out",
        s(&d.join("c")),
    ]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("vertex 4 is in no face"), "{}", r.stderr);
}

/// Output paths of the file-writing commands are checked before any work:
/// a missing folder, a mesh extension naming no format, a PNG under
/// another name.
#[test]
fn file_outputs_are_checked_first() {
    let d = tmp_dir("file-outputs");
    let mesh = d.join("ico.off");
    assert_eq!(
        cqhb(&["generate", "icosphere", "--level", "1", s(&mesh)]).code,
        0
    );
    let missing = d.join("no-such-folder/b.off");
    for args in [
        vec!["convert", s(&mesh), s(&missing)],
        vec!["generate", "icosphere", s(&missing)],
    ] {
        let r = cqhb(&args);
        assert_eq!(r.code, 2, "{args:?}: {}", r.stderr);
        assert!(r.stderr.contains("does not exist"), "{}", r.stderr);
    }
    let r = cqhb(&["convert", s(&mesh), s(&d.join("b.xyz"))]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("unknown mesh format"), "{}", r.stderr);
    // --to names the format, whatever the extension
    let r = cqhb(&["convert", s(&mesh), s(&d.join("b.xyz")), "--to", "obj"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let jpg = d.join("view.jpg");
    let r = cqhb(&["render", s(&mesh), "--out", s(&jpg)]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains(".png") && !jpg.exists(), "{}", r.stderr);
}

/// `cqhb info a.off | head -1`: a reader that goes away ends the process
/// quietly with exit 0, not with an "internal error" panic about stdout.
#[test]
fn a_closed_stdout_ends_quietly() {
    use std::process::{Command, Stdio};
    let dir = tmp_dir("closed-stdout");
    let mesh = dir.join("ico.off");
    assert_eq!(
        cqhb(&["generate", "icosphere", "--level", "1", s(&mesh)]).code,
        0
    );
    let mut child = Command::new(env!("CARGO_BIN_EXE_cqhb"))
        .args(["info", s(&mesh)])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // the reader closes before the first line is written
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(stderr.is_empty(), "{stderr}");
}

#[test]
fn usage_and_missing_files_exit_2() {
    assert_eq!(cqhb(&[]).code, 2);
    assert_eq!(cqhb(&["info"]).code, 2);
    assert_eq!(cqhb(&["info", "--bogus", "x.off"]).code, 2);
    let r = cqhb(&["info", "/nonexistent/x.off"]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("/nonexistent/x.off"), "{}", r.stderr);
    // the OS's reason once, not again as a "caused by" line
    assert_eq!(r.stderr.matches("No such file").count(), 1, "{}", r.stderr);
    assert_eq!(r.stderr.lines().count(), 1, "{}", r.stderr);
    let r = cqhb(&["info", "mesh.xyz"]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("extension"), "{}", r.stderr);
    assert_eq!(cqhb(&["--help"]).code, 0);
    assert_eq!(cqhb(&["--version"]).code, 0);
}

#[test]
fn convert_through_every_format_and_colour_a_field() {
    let d = tmp_dir("convert");
    let src = d.join("src.off");
    assert_eq!(
        cqhb(&["generate", "icosphere", "--level", "2", s(&src)]).code,
        0
    );
    for (ext, extra) in [
        ("obj", &[][..]),
        ("ply", &[][..]),
        ("ply", &["--ascii"][..]),
        ("ply", &["--big-endian"][..]),
        ("stl", &[][..]),
        ("stl", &["--ascii"][..]),
        ("gltf", &[][..]),
        ("glb", &[][..]),
    ] {
        let out = d.join(format!("out.{ext}"));
        let mut args = vec!["convert", s(&src), s(&out)];
        args.extend_from_slice(extra);
        let r = cqhb(&args);
        assert_eq!(r.code, 0, "{ext} {extra:?}: {}", r.stderr);
        let j = info_json(&out);
        assert_eq!(
            (j["vertices"].as_u64(), j["faces"].as_u64()),
            (Some(162), Some(320)),
            "{ext}"
        );
    }
    // A scalar field (the z coordinate) as vertex colours.
    let mesh = cqhb_mesh::read_path(&src, None).unwrap();
    let field: String = mesh
        .positions()
        .iter()
        .map(|p| format!("{}\n", p[2]))
        .collect();
    let field_path = d.join("z.txt");
    std::fs::write(&field_path, field).unwrap();
    let glb = d.join("colored.glb");
    let r = cqhb(&[
        "convert",
        s(&src),
        s(&glb),
        "--scalar",
        s(&field_path),
        "--colormap",
        "viridis",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let gltf = d.join("colored.gltf");
    assert_eq!(
        cqhb(&["convert", s(&src), s(&gltf), "--scalar", s(&field_path)]).code,
        0
    );
    assert!(std::fs::read_to_string(&gltf).unwrap().contains("COLOR_0"));
    // Wrong length of the field, STL with colours, unknown output extension: exit 2, nothing written.
    std::fs::write(&field_path, "1\n2\n").unwrap();
    let bad = d.join("bad.glb");
    assert_eq!(
        cqhb(&["convert", s(&src), s(&bad), "--scalar", s(&field_path)]).code,
        2
    );
    assert!(!bad.exists());
    std::fs::write(&field_path, "0\n".repeat(162)).unwrap();
    let r = cqhb(&[
        "convert",
        s(&src),
        s(&d.join("c.stl")),
        "--scalar",
        s(&field_path),
    ]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert_eq!(cqhb(&["convert", s(&src), s(&d.join("out.xyz"))]).code, 2);
    // No temporary files are left behind.
    let leftovers: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains("tmp-cqhb"))
        .collect();
    assert!(leftovers.is_empty());
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn info_json_on_every_shared_mesh() {
    let data = data_or_skip!();
    let paths: Vec<String> = CATALOGUE
        .iter()
        .map(|(rel, ..)| data.join(rel).display().to_string())
        .collect();
    let mut args = vec!["info", "--json"];
    args.extend(paths.iter().map(String::as_str));
    let r = cqhb(&args);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let j: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    let list = j.as_array().unwrap();
    assert_eq!(list.len(), CATALOGUE.len());
    for (m, (rel, nv, nf)) in list.iter().zip(CATALOGUE) {
        assert_eq!(m["vertices"].as_u64(), Some(*nv as u64), "{rel}");
        assert_eq!(m["faces"].as_u64(), Some(*nf as u64), "{rel}");
    }
}

#[test]
fn laplacian_writes_matrices_and_report() {
    let d = tmp_dir("laplacian");
    let mesh = d.join("ico.off");
    assert_eq!(
        cqhb(&["generate", "icosphere", "--level", "2", s(&mesh)]).code,
        0
    );
    for extra in [
        &[][..],
        &["--mass", "voronoi"][..],
        &["--mass", "full", "--intrinsic-delaunay"][..],
    ] {
        let out = d.join("lap");
        let mut args = vec!["laplacian", s(&mesh), "--out", s(&out)];
        args.extend_from_slice(extra);
        let r = cqhb(&args);
        assert_eq!(r.code, 0, "{extra:?}: {}", r.stderr);
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("laplacian.json")).unwrap())
                .unwrap();
        assert_eq!(j["n"], 162);
        // nnz of W = n + 2E on a closed manifold: E = 480.
        assert_eq!(j["nnz"], 162 + 2 * 480);
        assert!(j["timings_s"]["assembly"].as_f64().unwrap() >= 0.0);
        for f in ["W.mtx", "D.mtx"] {
            let text = std::fs::read_to_string(out.join(f)).unwrap();
            assert!(
                text.starts_with("%%MatrixMarket matrix coordinate real symmetric"),
                "{f}"
            );
        }
    }
    // Strict mode refuses a zero-area face, naming the file and the face; exit 2.
    let bad = fixtures_dir().join("valid/degenerate-face.off");
    let r = cqhb(&[
        "laplacian",
        s(&bad),
        "--strict",
        "--out",
        s(&d.join("strict")),
    ]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("degenerate-face.off"), "{}", r.stderr);
    assert!(r.stderr.contains('2'), "{}", r.stderr);
    // The default (mollified) mode accepts it.
    let r = cqhb(&["laplacian", s(&bad), "--out", s(&d.join("mollified"))]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn eigs_of_the_unit_sphere() {
    let d = tmp_dir("eigs");
    let mesh = d.join("ico.off");
    assert_eq!(
        cqhb(&["generate", "icosphere", "--level", "3", s(&mesh)]).code,
        0
    );
    let out = d.join("eigs");
    let r = cqhb(&["eigs", s(&mesh), "--k", "16", "--out", s(&out), "--quiet"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let (shape, evals) = read_npy(&out.join("evals.npy"));
    assert_eq!(shape, vec![16]);
    // l(l+1) with multiplicity 2l+1: 0; 2 ×3; 6 ×5; 12 ×7 (discretization error a few % at 642 vertices).
    let expected: Vec<f64> = [(0.0, 1), (2.0, 3), (6.0, 5), (12.0, 7)]
        .iter()
        .flat_map(|&(v, m)| std::iter::repeat_n(v, m))
        .collect();
    for (got, want) in evals.iter().zip(&expected) {
        assert!((got - want).abs() <= 0.03 * want + 1e-8, "{evals:?}");
    }
    let (shape, evecs) = read_npy(&out.join("evecs.npy"));
    assert_eq!(shape, vec![642, 16]);
    assert_eq!(evecs.len(), 642 * 16);
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("eigs.json")).unwrap()).unwrap();
    assert!(j["timings_s"]["total"].as_f64().is_some(), "{j}");
    // k > n is the user's error.
    let r = cqhb(&["eigs", s(&mesh), "--k", "1000", "--out", s(&out), "--quiet"]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    std::fs::remove_dir_all(&d).unwrap();
}

/// Issue #15, item 3: `eval` on a mesh of two components (two octahedra
/// apart) with every vertex mapped onto the other component reported a
/// finite mean error (0.31). There is no path between components: every
/// point is unreachable, the mean is infinite (null in the JSON), a
/// warning says so, and the curve counts no point below any threshold. A
/// map that stays on the right component is scored as before.
#[test]
fn eval_across_two_components_is_infinite_not_finite() {
    let d = tmp_dir("eval-two-components");
    let mut off = String::from("OFF\n12 16 0\n");
    for shift in [0.0, 10.0] {
        for p in [
            [1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
        ] {
            off += &format!("{} {} {}\n", p[0] + shift, p[1], p[2]);
        }
    }
    for base in [0, 6] {
        for [a, b, c] in [
            [0, 2, 4],
            [2, 1, 4],
            [1, 3, 4],
            [3, 0, 4],
            [2, 0, 5],
            [1, 2, 5],
            [3, 1, 5],
            [0, 3, 5],
        ] {
            off += &format!("3 {} {} {}\n", a + base, b + base, c + base);
        }
    }
    let mesh = d.join("two.off");
    std::fs::write(&mesh, off).unwrap();
    let across = d.join("across.txt");
    std::fs::write(
        &across,
        (0..12)
            .map(|i| format!("{}\n", (i + 6) % 12))
            .collect::<String>(),
    )
    .unwrap();
    let report = d.join("eval.json");
    let r = cqhb(&[
        "eval",
        s(&mesh),
        s(&mesh),
        "--p2p",
        s(&across),
        "--truth",
        "identity",
        "--json",
        s(&report),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(
        r.stderr
            .contains("12 of 12 points are matched onto another connected component"),
        "{}",
        r.stderr
    );
    assert!(r.stdout.contains("mean geodesic error inf"), "{}", r.stdout);
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert!(j["mean_geodesic_error"].is_null(), "{j}");
    assert_eq!(j["unreachable_points"], 12);
    assert!(
        j["curve"]["fraction"]
            .as_array()
            .unwrap()
            .iter()
            .all(|f| f.as_f64() == Some(0.0))
    );
    // each vertex onto its antipode on its own octahedron: finite, all reachable
    let within = d.join("within.txt");
    let antipode = [1, 0, 3, 2, 5, 4];
    std::fs::write(
        &within,
        (0..12)
            .map(|i| format!("{}\n", antipode[i % 6] + 6 * (i / 6)))
            .collect::<String>(),
    )
    .unwrap();
    let r = cqhb(&[
        "eval",
        s(&mesh),
        s(&mesh),
        "--p2p",
        s(&within),
        "--truth",
        "identity",
        "--json",
        s(&report),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(j["unreachable_points"], 0);
    let m = j["mean_geodesic_error"].as_f64().unwrap();
    assert!(m.is_finite() && m > 0.0, "{j}");
    assert_eq!(j["mean_geodesic_error_reachable"].as_f64(), Some(m));
    std::fs::remove_dir_all(&d).unwrap();
}

/// Issue #15, item 4: a mesh whose faces all have zero area got a
/// spectrum (eigenvalues up to 2.5e8), exit 0, no warning. Now it is
/// refused (exit 2, nothing usable); and a mesh with some degenerate faces
/// gets one warning line and the counts in `eigs.json`, `match.json`'s
/// meshes likewise.
#[test]
fn degenerate_geometry_is_refused_or_reported() {
    let d = tmp_dir("degenerate-geometry");
    let flat = d.join("flat.off");
    std::fs::write(
        &flat,
        "OFF\n5 3 0\n0 0 0\n1 0 0\n2 0 0\n3 0 0\n4 0 0\n3 0 1 2\n3 1 2 3\n3 2 3 4\n",
    )
    .unwrap();
    let out = d.join("flat-eigs");
    let r = cqhb(&["eigs", s(&flat), "--k", "2", "--out", s(&out)]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr.contains("none of the 3 faces is usable"),
        "{}",
        r.stderr
    );
    assert!(!out.join("eigs.json").exists());

    // an icosphere plus one collapsed face on three collinear new vertices
    let ico = d.join("ico.off");
    let r = cqhb(&["generate", "icosphere", "--level", "2", s(&ico)]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let text = std::fs::read_to_string(&ico).unwrap();
    let mut lines: Vec<String> = text
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(String::from)
        .collect();
    let counts: Vec<usize> = lines[1]
        .split_whitespace()
        .map(|t| t.parse().unwrap())
        .collect();
    let (nv, nf) = (counts[0], counts[1]);
    lines[1] = format!("{} {} 0", nv + 3, nf + 1);
    let mut body = lines[..2 + nv].to_vec();
    body.extend(["5 5 5".into(), "6 5 5".into(), "7 5 5".into()]);
    body.extend(lines[2 + nv..].iter().cloned());
    body.push(format!("3 {} {} {}", nv, nv + 1, nv + 2));
    let bad = d.join("ico-plus-sliver.off");
    std::fs::write(&bad, body.join("\n") + "\n").unwrap();
    let out = d.join("bad-eigs");
    let r = cqhb(&["eigs", s(&bad), "--k", "6", "--out", s(&out)]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let warnings: Vec<&str> = r
        .stderr
        .lines()
        .filter(|l| l.starts_with("warning:"))
        .collect();
    assert_eq!(warnings.len(), 1, "{}", r.stderr);
    assert!(
        warnings[0].contains("1 of 321 faces degenerate")
            && warnings[0].contains("2 connected components"),
        "{}",
        warnings[0]
    );
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("eigs.json")).unwrap()).unwrap();
    assert_eq!(j["mesh"]["degenerate_faces"]["count"], 1);
    assert_eq!(j["mesh"]["degenerate_faces"]["collapsed"], 1);
    assert_eq!(j["mesh"]["components"], 2);
    assert_eq!(j["mesh"]["unreferenced_vertices"], 0);
    // a clean mesh: no warning, the counts all zero
    let out = d.join("ico-eigs");
    let r = cqhb(&["eigs", s(&ico), "--k", "6", "--out", s(&out)]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(!r.stderr.contains("warning:"), "{}", r.stderr);
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("eigs.json")).unwrap()).unwrap();
    assert_eq!(j["mesh"]["degenerate_faces"]["count"], 0);
    assert_eq!(j["mesh"]["components"], 1);
    std::fs::remove_dir_all(&d).unwrap();
}

/// Issue #15, item 10: duplicate correspondence pairs were counted twice
/// (22 copies of one pair reported as "22 points"). A repeated pair now
/// counts once, with a warning saying how many were dropped.
#[test]
fn repeated_correspondences_count_once() {
    let d = tmp_dir("repeated-corr");
    let demo = d.join("demo");
    assert_eq!(
        cqhb(&["demo", "--level", "2", "--out", s(&demo), "--quiet"]).code,
        0
    );
    let corr = std::fs::read_to_string(demo.join("corr.txt")).unwrap();
    let rows: Vec<&str> = corr
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .collect();
    let mut repeated: Vec<&str> = vec![rows[0]; 22];
    repeated.extend(&rows[1..]);
    let file = d.join("repeated.txt");
    std::fs::write(&file, repeated.join("\n") + "\n").unwrap();
    let out = d.join("match");
    let r = cqhb(&[
        "match",
        s(&demo.join("shape_0.off")),
        s(&demo.join("shape_1.off")),
        "--corr",
        s(&file),
        "--out",
        s(&out),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(
        r.stderr.contains(&format!(
            "21 repeated pairs dropped, {} distinct pairs kept",
            rows.len()
        )),
        "{}",
        r.stderr
    );
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("match.json")).unwrap()).unwrap();
    assert_eq!(j["parameters"]["points"], rows.len());
    std::fs::remove_dir_all(&d).unwrap();
}

/// Issue #15: inputs where reading could block or never end — a FIFO, a
/// device such as /dev/zero — are refused at once (exit 2, naming the
/// path), as meshes and as correspondence files; a regular file behind a
/// symlink is still read.
#[cfg(unix)]
#[test]
fn fifos_and_devices_are_refused_as_inputs() {
    let d = tmp_dir("special-inputs");
    let fifo = d.join("mesh.off");
    assert!(
        std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let ico = d.join("ico.off");
    assert_eq!(
        cqhb(&["generate", "icosphere", "--level", "3", s(&ico)]).code,
        0
    );
    let link = d.join("link.off");
    std::os::unix::fs::symlink(&ico, &link).unwrap();
    let run = |args: &[&str]| {
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_cqhb"))
            .args(args)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let start = std::time::Instant::now();
        loop {
            if let Some(status) = child.try_wait().unwrap() {
                let mut err = String::new();
                std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
                return (status.code().unwrap_or(-1), err);
            }
            if start.elapsed() > Duration::from_secs(20) {
                let _ = child.kill();
                panic!("cqhb {args:?} hangs");
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    };
    let (code, err) = run(&["info", s(&fifo)]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("mesh.off") && err.contains("not a regular file"),
        "{err}"
    );
    let (code, err) = run(&["info", "--format", "off", "/dev/zero"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("/dev/zero") && err.contains("not a regular file"),
        "{err}"
    );
    let (code, err) = run(&[
        "match",
        s(&ico),
        s(&ico),
        "--corr",
        s(&fifo),
        "--out",
        s(&d.join("m")),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("not a regular file"), "{err}");
    let (code, err) = run(&["info", s(&link)]);
    assert_eq!(code, 0, "{err}");
    std::fs::remove_dir_all(&d).unwrap();
}

/// `match --auto`: no correspondences given; `--sample L` writes L of the
/// map's as a `--corr` file; `--auto` with `--corr` or another method is a
/// usage error.
#[test]
fn match_auto_needs_no_points_and_writes_its_own() {
    let d = tmp_dir("match-auto");
    let (a, b) = (d.join("a.off"), d.join("b.off"));
    assert_eq!(
        cqhb(&["generate", "ellipsoid", "--level", "3", s(&a)]).code,
        0
    );
    assert_eq!(
        cqhb(&[
            "generate",
            "ellipsoid",
            "--level",
            "3",
            "--axes",
            "1,0.7,0.5",
            s(&b)
        ])
        .code,
        0
    );
    let out = d.join("m");
    let r = cqhb(&[
        "match",
        s(&a),
        s(&b),
        "--auto",
        "--sample",
        "7",
        "--out",
        s(&out),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let corr = std::fs::read_to_string(out.join("corr.txt")).unwrap();
    let rows: Vec<&str> = corr.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(rows.len(), 7, "{corr}");
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("match.json")).unwrap()).unwrap();
    assert_eq!(j["parameters"]["method"], "auto");
    assert_eq!(j["parameters"]["auto_correspondences_written"], 7);
    // the written pairs couple the two meshes
    let c = d.join("c");
    let corr_path = out.join("corr.txt");
    let r = cqhb(&[
        "couple",
        s(&a),
        s(&b),
        "--corr",
        s(&corr_path),
        "--k",
        "6",
        "--k-prime",
        "12",
        "--out",
        s(&c),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    for bad in [
        vec![
            "match",
            s(&a),
            s(&b),
            "--auto",
            "--corr",
            "identity",
            "--out",
            s(&out),
        ],
        vec![
            "match",
            s(&a),
            s(&b),
            "--auto",
            "--method",
            "coupled",
            "--out",
            s(&out),
        ],
        vec!["match", s(&a), s(&b), "--out", s(&out)],
    ] {
        assert_eq!(cqhb(&bad).code, 2, "{bad:?}");
    }
}
