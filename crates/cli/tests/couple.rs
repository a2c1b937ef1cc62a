//! End-to-end tests of `cqhb couple` and `cqhb demo`: outputs, their
//! invariants (AᵀA = I, Φ̂ᵀDΦ̂ = I), the paper's diagnostics, errors.

#![allow(clippy::unwrap_used)] // Tests unwrap: a failure is the assertion.

mod common;

use std::path::Path;

use common::{cqhb, read_npy, s, tmp_dir};
use cqhb_testdata::data_or_skip;

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

/// Largest |XᵀMX − I| for a row-major n × k matrix X and a diagonal M (`None`: I).
fn orthonormality_error(shape: &[usize], x: &[f64], mass: Option<&[f64]>) -> f64 {
    let (n, k) = (shape[0], shape[1]);
    let mut worst: f64 = 0.0;
    for a in 0..k {
        for b in 0..k {
            let g: f64 = (0..n)
                .map(|i| x[i * k + a] * x[i * k + b] * mass.map_or(1.0, |m| m[i]))
                .sum();
            worst = worst.max((g - if a == b { 1.0 } else { 0.0 }).abs());
        }
    }
    worst
}

fn mass_of(mesh: &Path) -> Vec<f64> {
    let m = cqhb_mesh::read_path(mesh, None).unwrap();
    let (lap, _) = cqhb_laplacian::assemble(&m, &cqhb_laplacian::Params::default()).unwrap();
    lap.mass.diagonal().unwrap().to_vec()
}

#[test]
fn demo_couples_the_builtin_pair_and_diagonalizes_the_true_functional_map() {
    let d = tmp_dir("demo");
    let out = d.join("out");
    let r = cqhb(&["demo", "--level", "3", "--out", s(&out), "--quiet"]);
    assert_eq!(r.code, 0, "{}\n{}", r.stdout, r.stderr);
    assert!(r.stdout.contains("more diagonal"), "{}", r.stdout);
    let demo = json(&out.join("demo.json"));
    let ratio = &demo["fmap_01_off_diag_ratio"];
    let (eig, coupled) = (
        ratio["eigenbases"].as_f64().unwrap(),
        ratio["coupled"].as_f64().unwrap(),
    );
    // The separate eigenbases disagree (rotated, reordered eigenspaces): the
    // map of the true correspondence is far from diagonal in them.
    assert!(eig > 1.0, "eigenbases {eig}");
    assert!(coupled < 0.3 * eig, "coupled {coupled} vs eigenbases {eig}");
    assert_eq!(demo["converged"], true);
    let report = json(&out.join("couple.json"));
    assert_eq!(report["parameters"]["k"], 20);
    assert_eq!(report["parameters"]["k_prime"], 40);
    for i in 0..2 {
        let mesh = &report["meshes"][i];
        assert_eq!(mesh["vertices"], 642);
        assert!(mesh["off_diag_ratio"]["coupled"].as_f64().unwrap() < 0.1);
        let (shape, phi) = read_npy(&out.join(format!("coupled_{i}.npy")));
        assert_eq!(shape, [642, 20]);
        let mass = mass_of(&out.join(format!("shape_{i}.off")));
        let e = orthonormality_error(&shape, &phi, Some(&mass));
        assert!(e < 1e-9, "Φ̂ᵀDΦ̂ − I = {e}");
        let (shape, a) = read_npy(&out.join(format!("coeffs_{i}.npy")));
        assert_eq!(shape, [40, 20]);
        assert!(orthonormality_error(&shape, &a, None) < 1e-10);
        assert_eq!(read_npy(&out.join(format!("evals_{i}.npy"))).0, [40]);
        assert!(out.join(format!("coupled_{i}_f1.glb")).is_file());
    }
    for png in ["demo.png", "fmap.png"] {
        let bytes = std::fs::read(out.join(png)).unwrap();
        assert_eq!(&bytes[1..4], b"PNG", "{png}");
    }
    // `render` draws one of the coupled functions; bad columns are input errors.
    let picture = d.join("f2.png");
    let (mesh, field) = (out.join("shape_1.off"), out.join("coupled_1.npy"));
    let r = cqhb(&[
        "render",
        s(&mesh),
        "--field",
        s(&field),
        "--column",
        "2",
        "--view",
        "front,top",
        "--width",
        "200",
        "--height",
        "150",
        "--out",
        s(&picture),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let bytes = std::fs::read(&picture).unwrap();
    // IHDR: width and height, big endian, at bytes 16..24
    let width = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    assert!(
        (400..500).contains(&width),
        "two 200-pixel panels side by side: {width}"
    );
    let r = cqhb(&[
        "render",
        s(&mesh),
        "--field",
        s(&field),
        "--column",
        "20",
        "--out",
        s(&picture),
    ]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("--column 20"), "{}", r.stderr);
    let c = &report["couplings"][0];
    assert_eq!(c["points"], 20);
    let res = &c["coupling_residual"];
    assert!(res["after"].as_f64().unwrap() < 0.5 * res["before"].as_f64().unwrap());
    for key in ["eigensolve", "optimize", "total"] {
        assert!(report["timings_s"][key].as_f64().unwrap() > 0.0, "{key}");
    }
    // The correspondences given and the ground truth are there to check.
    let corr = std::fs::read_to_string(out.join("corr.txt")).unwrap();
    assert_eq!(corr.lines().filter(|l| !l.starts_with('#')).count(), 20);
    std::fs::remove_dir_all(&d).unwrap();
}

/// Three shapes of one connectivity (icosphere, ellipsoid, bumpy sphere)
/// coupled along a path 0–1–2 with `identity` correspondences.
#[test]
fn couple_three_meshes_over_a_graph() {
    let d = tmp_dir("couple3");
    let shapes: [(&[&str], &str); 3] = [
        (&["icosphere", "--level", "3"], "ico.off"),
        (&["ellipsoid", "--level", "3"], "ell.obj"),
        (&["bumpy", "--level", "3"], "bumpy.ply"),
    ];
    let mut paths = Vec::new();
    for (args, file) in shapes {
        let p = d.join(file);
        let mut a = vec!["generate"];
        a.extend_from_slice(args);
        a.push(s(&p));
        assert_eq!(cqhb(&a).code, 0);
        paths.push(p);
    }
    let out = d.join("out");
    let r = cqhb(&[
        "couple",
        s(&paths[0]),
        s(&paths[1]),
        s(&paths[2]),
        "--corr",
        "0:1:identity",
        "--corr",
        "1:2:identity",
        "--sample",
        "25",
        "--k",
        "10",
        "--k-prime",
        "25",
        "--out",
        s(&out),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let report = json(&out.join("couple.json"));
    assert_eq!(report["meshes"].as_array().unwrap().len(), 3);
    let couplings = report["couplings"].as_array().unwrap();
    assert_eq!(couplings.len(), 2);
    // The start (eq. 17 with rotations inside the sphere's exactly repeated
    // eigenspaces) already aligns these bases well; coupling still improves it.
    for c in couplings {
        assert_eq!(c["points"], 25);
        let res = &c["coupling_residual"];
        assert!(res["after"].as_f64().unwrap() < res["before"].as_f64().unwrap());
    }
    for i in 0..3 {
        let ratio = report["meshes"][i]["off_diag_ratio"]["coupled"]
            .as_f64()
            .unwrap();
        assert!(ratio < 0.1, "mesh {i}: {ratio}");
        assert_eq!(read_npy(&out.join(format!("coupled_{i}.npy"))).0, [642, 10]);
        assert_eq!(read_npy(&out.join(format!("coeffs_{i}.npy"))).0, [25, 10]);
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn couple_rejects_bad_input_with_exit_2() {
    let d = tmp_dir("couple-errors");
    let (a, b, c) = (d.join("a.off"), d.join("b.off"), d.join("c.off"));
    for (p, level) in [(&a, "2"), (&b, "2"), (&c, "1")] {
        assert_eq!(
            cqhb(&["generate", "icosphere", "--level", level, s(p)]).code,
            0
        );
    }
    let corr = d.join("corr.txt");
    std::fs::write(&corr, "0 0\n5 7\n161 300\n").unwrap();
    let out = d.join("out");
    let o = s(&out);
    let cases: Vec<(Vec<&str>, &str)> = vec![
        // vertex 300 of b (162 vertices), line 3
        (
            vec!["couple", s(&a), s(&b), "--corr", s(&corr), "--out", o],
            "corr.txt:3",
        ),
        (
            vec![
                "couple",
                s(&a),
                s(&b),
                "--corr",
                "identity",
                "--k",
                "30",
                "--k-prime",
                "20",
                "--out",
                o,
            ],
            "--k-prime 20 is below --k 30",
        ),
        (
            vec![
                "couple",
                s(&a),
                s(&b),
                s(&c),
                "--corr",
                "identity",
                "--out",
                o,
            ],
            "I:J:FILE",
        ),
        (
            vec!["couple", s(&a), s(&b), "--corr", "0:0:identity", "--out", o],
            "two different mesh indices",
        ),
        (
            vec!["couple", s(&a), s(&c), "--corr", "identity", "--out", o],
            "identity needs one vertex count",
        ),
        (
            vec![
                "couple",
                s(&a),
                s(&c),
                "--corr",
                "identity",
                "--k-prime",
                "50",
                "--k",
                "5",
                "--out",
                o,
            ],
            "fewer than --k-prime 50",
        ),
        (
            vec![
                "couple",
                s(&a),
                s(&b),
                "--corr",
                "identity",
                "--mu",
                "-1",
                "--out",
                o,
            ],
            "--mu",
        ),
    ];
    for (args, needle) in cases {
        let r = cqhb(&args);
        assert_eq!(r.code, 2, "{args:?}: {}", r.stderr);
        assert!(r.stderr.contains(needle), "{args:?}: {}", r.stderr);
        assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
    }
    assert!(!out.exists(), "nothing is written on bad input");
    std::fs::remove_dir_all(&d).unwrap();
}

/// The paper's Fig. 1 pair: cat and lion coupled by the 55 markers.
#[test]
fn couple_cat_and_lion_with_the_markers() {
    let data = data_or_skip!();
    let dir = data.join("cat-lion");
    let d = tmp_dir("couple-cat-lion");
    let r = cqhb(&[
        "couple",
        s(&dir.join("cat-reference.obj")),
        s(&dir.join("lion-reference.obj")),
        "--corr",
        s(&dir.join("markers-55.txt")),
        "--out",
        s(&d),
        "--quiet",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let report = json(&d.join("couple.json"));
    let res = &report["couplings"][0]["coupling_residual"];
    let (before, after) = (
        res["before"].as_f64().unwrap(),
        res["after"].as_f64().unwrap(),
    );
    println!("cat–lion, 55 markers: coupling residual {before:.3} → {after:.3}");
    assert!(after < 0.5 * before);
    for (i, n) in [(0, 7207), (1, 5000)] {
        let mesh = &report["meshes"][i];
        assert_eq!(mesh["vertices"], n);
        let ratio = mesh["off_diag_ratio"]["coupled"].as_f64().unwrap();
        println!("mesh {i}: off/diag ratio {ratio:.4}");
        assert!(ratio < 0.1, "mesh {i}: {ratio}");
        assert_eq!(read_npy(&d.join(format!("coupled_{i}.npy"))).0, [n, 20]);
    }
    std::fs::remove_dir_all(&d).unwrap();
}

/// `match` and `eval` on the demo pair (ellipsoid ↔ bumpy sphere with exact
/// ground truth): both methods give a map; its evaluation by `eval` agrees
/// with `match --truth`.
#[test]
fn match_and_eval_on_the_demo_pair() {
    let d = tmp_dir("match");
    let demo = d.join("demo");
    assert_eq!(
        cqhb(&["demo", "--level", "3", "--out", s(&demo), "--quiet"]).code,
        0
    );
    let (m0, m1) = (demo.join("shape_0.off"), demo.join("shape_1.off"));
    let (corr, truth) = (demo.join("corr.txt"), demo.join("truth.txt"));
    let mut errors = Vec::new();
    // "default" runs without --method: the anchored matcher
    for method in ["default", "coupled", "laplacian"] {
        let out = d.join(method);
        let mut args = vec!["match", s(&m0), s(&m1), "--corr", s(&corr)];
        if method != "default" {
            args.extend(["--method", method]);
        }
        args.extend(["--truth", s(&truth), "--out", s(&out), "--quiet"]);
        let r = cqhb(&args);
        assert_eq!(r.code, 0, "{method}: {}", r.stderr);
        let report = json(&out.join("match.json"));
        if method == "default" {
            assert_eq!(report["parameters"]["method"], "anchored");
            assert_eq!(report["parameters"]["k_prime"], 100);
            let r = &report["refinement"];
            assert!(r["improved"].is_boolean(), "{r}");
            assert!(r["landmark_distance_distortion_after"].as_f64().is_some());
        } else {
            assert!(report["refinement"].is_null());
        }
        let e = report["evaluation"]["mean_geodesic_error"]
            .as_f64()
            .unwrap();
        let p2p = std::fs::read_to_string(out.join("p2p_21.txt")).unwrap();
        assert_eq!(p2p.lines().filter(|l| !l.starts_with('#')).count(), 642);
        let k = if method == "default" { 100 } else { 20 };
        assert_eq!(read_npy(&out.join("fmap_12.npy")).0, [k, k]);
        let json_out = out.join("eval.json");
        let r = cqhb(&[
            "eval",
            s(&m0),
            s(&m1),
            "--p2p",
            s(&out.join("p2p_21.txt")),
            "--truth",
            s(&truth),
            "--json",
            s(&json_out),
        ]);
        assert_eq!(r.code, 0, "{}", r.stderr);
        let again = json(&json_out)["mean_geodesic_error"].as_f64().unwrap();
        assert!((again - e).abs() < 1e-12, "{again} vs {e}");
        println!("demo pair, {method}: mean geodesic error {e:.4}");
        errors.push(e);
    }
    // Both give usable maps. (With descriptor commutativity, pyFM's default,
    // the standard method in Laplacian bases is the more accurate here:
    // 0.027 vs 0.14 — see the issue notes.)
    assert!(errors.iter().all(|e| *e < 0.2), "{errors:?}");
    // The anchored matcher is its own refinement: another on top is refused
    // before any work.
    let r = cqhb(&[
        "match",
        s(&m0),
        s(&m1),
        "--corr",
        s(&corr),
        "--refine",
        "icp",
        "--out",
        s(&d.join("icp")),
    ]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("anchored"), "{}", r.stderr);
    // A truth file past the end of a mesh is an input error naming the file.
    let bad = d.join("bad.txt");
    std::fs::write(&bad, "0 0\n0 5000\n").unwrap();
    let r = cqhb(&[
        "eval",
        s(&m0),
        s(&m1),
        "--p2p",
        s(&d.join("coupled/p2p_21.txt")),
        "--truth",
        s(&bad),
    ]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("bad.txt:2"), "{}", r.stderr);
    std::fs::remove_dir_all(&d).unwrap();
}

fn positions(path: &Path) -> Vec<[f64; 3]> {
    cqhb_mesh::read_path(path, None)
        .unwrap()
        .positions()
        .to_vec()
}

/// Largest coordinate difference of two position lists.
fn max_abs_diff(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (0..3).map(|c| (p[c] - q[c]).abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max)
}

#[test]
fn pose_transfer_edit_and_similarity_from_the_command_line() {
    let d = tmp_dir("apps");
    let demo = d.join("demo");
    assert_eq!(
        cqhb(&["demo", "--level", "3", "--out", s(&demo), "--quiet"]).code,
        0
    );
    let (m0, m1, corr) = (
        demo.join("shape_0.off"),
        demo.join("shape_1.off"),
        demo.join("corr.txt"),
    );
    // Pose of a shape onto itself: the shape comes back.
    let same = d.join("same.off");
    let r = cqhb(&[
        "pose-transfer",
        s(&m1),
        s(&m1),
        "--corr",
        "identity",
        "--sample",
        "20",
        "--out",
        s(&same),
        "--quiet",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let err = max_abs_diff(&positions(&same), &positions(&m1));
    assert!(err < 1e-9, "{err}");
    // Ellipsoid pose onto the bumpy sphere: a mesh with the target's connectivity.
    let posed = d.join("posed.obj");
    let r = cqhb(&[
        "pose-transfer",
        s(&m0),
        s(&m1),
        "--corr",
        s(&corr),
        "--out",
        s(&posed),
        "--quiet",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(positions(&posed).len(), 642);
    // Editing: anchors are met exactly on the edited shape, the partner moves too.
    let anchors = d.join("anchors.txt");
    std::fs::write(
        &anchors,
        "# vertex dx dy dz\n0 0.1 0 0\n100 0 0.05 0\n300 0 0 -0.05\n",
    )
    .unwrap();
    let out = d.join("edit");
    let edit = || {
        cqhb(&[
            "edit",
            s(&m0),
            s(&m1),
            "--corr",
            s(&corr),
            "--anchors",
            s(&anchors),
            "--out",
            s(&out),
            "--quiet",
        ])
    };
    let r = edit();
    assert_eq!(r.code, 0, "{}", r.stderr);
    let (before, after) = (positions(&m0), positions(&out.join("edited_0.off")));
    for (v, dv) in [
        (0, [0.1, 0.0, 0.0]),
        (100, [0.0, 0.05, 0.0]),
        (300, [0.0, 0.0, -0.05]),
    ] {
        for c in 0..3 {
            assert!(
                (after[v][c] - before[v][c] - dv[c]).abs() < 1e-9,
                "anchor {v}"
            );
        }
    }
    let moved = max_abs_diff(&positions(&out.join("edited_1.off")), &positions(&m1));
    assert!(moved > 0.01, "the coupled shape moves too: {moved}");
    std::fs::write(&anchors, "0 0.1 0\n").unwrap();
    let r = edit();
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("anchors.txt:1"), "{}", r.stderr);
    // Similarity of two classes of two shapes each (one connectivity, identity landmarks).
    let shapes: [(&[&str], &str); 4] = [
        (
            &["ellipsoid", "--level", "3", "--axes", "1,0.8,0.6"],
            "ell1.off",
        ),
        (
            &["ellipsoid", "--level", "3", "--axes", "1,0.78,0.62"],
            "ell2.off",
        ),
        (&["bumpy", "--level", "3"], "bump1.off"),
        (
            &["bumpy", "--level", "3", "--amplitude", "0.33"],
            "bump2.off",
        ),
    ];
    let lm = d.join("lm.txt");
    let list: String = (0..642).step_by(3).map(|v| format!("{v}\n")).collect();
    std::fs::write(&lm, list).unwrap();
    let mut args = vec!["similarity".to_string()];
    for (g, file) in shapes {
        let p = d.join(file);
        let mut a = vec!["generate"];
        a.extend_from_slice(g);
        a.push(s(&p));
        assert_eq!(cqhb(&a).code, 0);
        args.push(s(&p).to_string());
    }
    args.push("--landmarks".into());
    for _ in 0..4 {
        args.push(s(&lm).to_string());
    }
    let sim = d.join("sim");
    args.extend(["--out".into(), s(&sim).to_string(), "--quiet".into()]);
    let argv: Vec<&str> = args.iter().map(String::as_str).collect();
    let r = cqhb(&argv);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let report = json(&sim.join("similarity.json"));
    assert_eq!(
        report["classes"],
        serde_json::json!(["ell", "ell", "bump", "bump"])
    );
    assert_eq!(
        report["nearest_neighbor_accuracy"], 1.0,
        "{}",
        report["dissimilarity"]
    );
    assert_eq!(read_npy(&sim.join("dissimilarity.npy")).0, [4, 4]);
    // without --landmarks: correspondences from the automatic matcher
    let auto = d.join("sim-auto");
    let mut argv: Vec<&str> = argv
        .iter()
        .copied()
        .take_while(|a| *a != "--landmarks")
        .collect();
    argv.extend(["--out", s(&auto), "--quiet"]);
    let r = cqhb(&argv);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let report = json(&auto.join("similarity.json"));
    assert!(
        report["correspondences"]
            .as_str()
            .is_some_and(|c| c.starts_with("automatic")),
        "{report}"
    );
    assert_eq!(read_npy(&auto.join("dissimilarity.npy")).0, [4, 4]);
    std::fs::remove_dir_all(&d).unwrap();
}
