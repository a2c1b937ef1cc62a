//! `cqhb couple`'s coupling options (`--procrustes`, `--band`, `--weights`,
//! `--functions`) against the library and independent checks, their
//! errors, and the per-file index bases of `match` / `eval` (issue #13).

#![allow(clippy::unwrap_used)] // Tests unwrap: a failure is the assertion.

mod common;

use std::path::{Path, PathBuf};

use common::{cqhb, read_npy, s, tmp_dir};
use cqhb_apps::pipeline::{self, Correspondence, Link, Method, NamedMesh, Params};
use cqhb_mesh::TriMesh;

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

fn write_mesh(mesh: &TriMesh, path: &Path) {
    cqhb_mesh::write_path(mesh, path, None, &cqhb_mesh::WriteOptions::default()).unwrap();
}

/// Largest entry-wise difference of two equally shaped arrays.
fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// `cqhb couple A B --corr CORR EXTRA… --out OUT --quiet`.
fn couple(pa: &Path, pb: &Path, corr: &Path, out: &Path, extra: &[&str]) -> common::Run {
    let mut args = vec!["couple", s(pa), s(pb), "--corr", s(corr)];
    args.extend_from_slice(extra);
    args.extend_from_slice(&["--out", s(out), "--quiet"]);
    cqhb(&args)
}

/// An ellipsoid and a bumpy sphere of one connectivity (162 vertices) and
/// a pair file of 20 identity correspondences spread over the vertices.
fn two_shapes(d: &Path) -> (PathBuf, PathBuf, PathBuf) {
    let a = cqhb_mesh::synthetic::ellipsoid(2, [1.0, 0.8, 0.6]).unwrap();
    let params = cqhb_mesh::synthetic::BumpyParams::random(6, 0.3, 0.5, 3);
    let b = cqhb_mesh::synthetic::bumpy_sphere(2, &params).unwrap();
    let (pa, pb, corr) = (d.join("a.off"), d.join("b.off"), d.join("corr.txt"));
    write_mesh(&a, &pa);
    write_mesh(&b, &pb);
    let lines: String = (0..20).map(|r| format!("{0} {0}\n", r * 8)).collect();
    std::fs::write(&corr, lines).unwrap();
    (pa, pb, corr)
}

/// `A_I` of a run, row-major.
fn coeffs(out: &Path, i: usize) -> (Vec<usize>, Vec<f64>) {
    read_npy(&out.join(format!("coeffs_{i}.npy")))
}

/// The library's coefficients for the same inputs, row-major.
fn library_coeffs(meshes: [&Path; 2], pairs: Vec<[u32; 2]>, params: &Params) -> Vec<Vec<f64>> {
    let m: Vec<TriMesh> = meshes
        .iter()
        .map(|p| cqhb_mesh::read_path(p, None).unwrap())
        .collect();
    let named = [NamedMesh::new("a", &m[0]), NamedMesh::new("b", &m[1])];
    let link = Link::Points(Correspondence {
        source: 0,
        target: 1,
        pairs,
    });
    let out = pipeline::run(&named, &[link], params, &|_, _| {}).unwrap();
    out.coupled
        .coefficients
        .iter()
        .map(|a| {
            (0..a.nrows())
                .flat_map(|i| (0..a.ncols()).map(move |j| a[(i, j)]))
                .collect()
        })
        .collect()
}

fn pairs_of(corr: &Path) -> Vec<[u32; 2]> {
    cqhb_mesh::corr::read_pairs(corr, cqhb_mesh::corr::IndexBase::Zero, [None, None]).unwrap()
}

/// The μ → ∞ limit: an icosphere and a copy with permuted vertices have
/// eigenbases that differ by rotations inside the repeated eigenspaces, so
/// the separate eigenbases do not agree at the points but the Procrustes
/// solution (eqs. 12–13) makes the coupling residual vanish; the CLI's
/// result is the library's.
#[test]
fn procrustes_removes_the_residual_of_a_permuted_copy() {
    let d = tmp_dir("procrustes");
    let ico = cqhb_mesh::synthetic::icosphere(2).unwrap();
    let n = ico.n_vertices();
    // new vertex i is old vertex perm[i]
    let perm: Vec<usize> = (0..n).map(|i| (i * 37 + 11) % n).collect();
    let mut inverse = vec![0; n];
    for (i, &p) in perm.iter().enumerate() {
        inverse[p] = i;
    }
    let positions = perm.iter().map(|&p| ico.positions()[p]).collect();
    let triangles = ico
        .triangles()
        .iter()
        .map(|t| t.map(|v| inverse[v as usize] as u32))
        .collect();
    let copy = TriMesh::new(positions, triangles).unwrap();
    let (pa, pb, corr) = (d.join("ico.off"), d.join("copy.off"), d.join("perm.txt"));
    write_mesh(&ico, &pa);
    write_mesh(&copy, &pb);
    let pairs: Vec<[u32; 2]> = (0..n).map(|v| [v as u32, inverse[v] as u32]).collect();
    let text: String = pairs
        .iter()
        .map(|p| format!("{} {}\n", p[0], p[1]))
        .collect();
    std::fs::write(&corr, text).unwrap();
    let out = d.join("out");
    // k' = 16 = 1 + 3 + 5 + 7 eigenfunctions: whole eigenspaces of the sphere.
    let r = couple(
        &pa,
        &pb,
        &corr,
        &out,
        &[
            "--sample",
            "40",
            "--k",
            "9",
            "--k-prime",
            "16",
            "--procrustes",
        ],
    );
    assert_eq!(r.code, 0, "{}\n{}", r.stdout, r.stderr);
    assert!(r.stdout.contains("Procrustes"), "{}", r.stdout);
    let report = json(&out.join("couple.json"));
    assert_eq!(report["parameters"]["method"], "procrustes");
    assert!(report["optimizer"].is_null());
    let res = &report["couplings"][0]["coupling_residual"];
    let (before, after) = (
        res["before"].as_f64().unwrap(),
        res["after"].as_f64().unwrap(),
    );
    assert!(
        before > 1e-3,
        "the separate eigenbases agree already: {before}"
    );
    assert!(after < 1e-8 * before.max(1.0), "{before} → {after}");
    let mut params = Params::new(9, 16);
    params.sample = Some(40);
    params.coupling.method = Method::Procrustes;
    let lib = library_coeffs([&pa, &pb], pairs, &params);
    for (i, a) in lib.iter().enumerate() {
        let (shape, cli) = coeffs(&out, i);
        assert_eq!(shape, [16, 9]);
        assert_eq!(max_diff(&cli, a), 0.0, "mesh {i}");
    }
    std::fs::remove_dir_all(&d).unwrap();
}

/// `--band 3` with k = 6: two bands of three, the library's result; A is
/// block diagonal within the first k rows.
#[test]
fn band_coupling_is_the_librarys() {
    let d = tmp_dir("band");
    let (pa, pb, corr) = two_shapes(&d);
    let out = d.join("out");
    let r = couple(
        &pa,
        &pb,
        &corr,
        &out,
        &["--k", "6", "--k-prime", "12", "--band", "3"],
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    let report = json(&out.join("couple.json"));
    assert_eq!(report["parameters"]["method"], "bands");
    assert_eq!(report["parameters"]["band"], 3);
    assert_eq!(report["optimizer"].as_array().unwrap().len(), 2);
    let mut params = Params::new(6, 12);
    params.coupling.method = Method::Bands { size: 3 };
    let lib = library_coeffs([&pa, &pb], pairs_of(&corr), &params);
    for (i, a) in lib.iter().enumerate() {
        let (shape, cli) = coeffs(&out, i);
        assert_eq!(shape, [12, 6]);
        assert_eq!(max_diff(&cli, a), 0.0, "mesh {i}");
        // rows 0..3 only in columns 0..3, rows 3..6 only in columns 3..6, rows ≥ 6 zero
        for row in 0..12 {
            for col in 0..6 {
                if row >= 6 || row / 3 != col / 3 {
                    assert_eq!(cli[row * 6 + col], 0.0, "mesh {i} ({row}, {col})");
                }
            }
        }
    }
    std::fs::remove_dir_all(&d).unwrap();
}

/// Per-column coupling residuals ‖(PΦ̂_0 − QΦ̂_1)_{:,j}‖ from the written bases.
fn column_residuals(out: &Path, pairs: &[[u32; 2]]) -> Vec<f64> {
    let (s0, b0) = read_npy(&out.join("coupled_0.npy"));
    let (_, b1) = read_npy(&out.join("coupled_1.npy"));
    let k = s0[1];
    (0..k)
        .map(|j| {
            pairs
                .iter()
                .map(|p| (b0[p[0] as usize * k + j] - b1[p[1] as usize * k + j]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .collect()
}

/// Eq. 10's V: all-ones weights change nothing; weights that drop the upper
/// half of the frequencies leave those columns less coupled, and the
/// reported residual is ‖(PΦ̂_0 − QΦ̂_1)V‖_F of the written bases.
#[test]
fn weights_act_as_eq_10_says() {
    let d = tmp_dir("weights");
    let (pa, pb, corr) = two_shapes(&d);
    let pairs = pairs_of(&corr);
    let run = |name: &str, weights: Option<&str>| {
        let out = d.join(name);
        let mut extra = vec!["--k", "6", "--k-prime", "12"];
        let w = d.join(format!("{name}.txt"));
        if let Some(text) = weights {
            std::fs::write(&w, text).unwrap();
            extra.extend(["--weights", s(&w)]);
        }
        let r = couple(&pa, &pb, &corr, &out, &extra);
        assert_eq!(r.code, 0, "{name}: {}", r.stderr);
        out
    };
    let plain = run("plain", None);
    let ones = run("ones", Some("# V = I\n1\n1\n1\n\n1\n1\n1\n"));
    let low = run("low", Some("1\n1\n1\n0\n0\n0\n"));
    for i in 0..2 {
        assert!(max_diff(&coeffs(&plain, i).1, &coeffs(&ones, i).1) < 1e-9);
    }
    let report = json(&low.join("couple.json"));
    assert_eq!(
        report["parameters"]["weights"],
        serde_json::json!([1.0, 1.0, 1.0, 0.0, 0.0, 0.0])
    );
    let (rp, rl) = (
        column_residuals(&plain, &pairs),
        column_residuals(&low, &pairs),
    );
    let weighted: f64 = rl[..3].iter().map(|r| r * r).sum::<f64>().sqrt();
    let reported = report["couplings"][0]["coupling_residual"]["after"]
        .as_f64()
        .unwrap();
    assert!(
        (weighted - reported).abs() < 1e-9 * (1.0 + reported),
        "{weighted} vs {reported}"
    );
    let high = |r: &[f64]| r[3..].iter().map(|x| x * x).sum::<f64>();
    assert!(
        high(&rl) > high(&rp),
        "uncoupled high frequencies {rl:?} vs {rp:?}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

/// Coupling by the delta functions e_v / d_v (the joint crate's point
/// coupling as a special case of function coupling) equals coupling by the
/// points v.
#[test]
fn delta_functions_couple_like_their_points() {
    let d = tmp_dir("functions");
    let (pa, pb, corr) = two_shapes(&d);
    let pairs = pairs_of(&corr);
    for (side, mesh) in [(0, &pa), (1, &pb)] {
        let m = cqhb_mesh::read_path(mesh, None).unwrap();
        let (lap, _) = cqhb_laplacian::assemble(&m, &cqhb_laplacian::Params::default()).unwrap();
        let mass = lap.mass.diagonal().unwrap();
        let (n, q) = (m.n_vertices(), pairs.len());
        let mut f = vec![0.0; n * q];
        for (r, p) in pairs.iter().enumerate() {
            let v = p[side] as usize;
            f[v * q + r] = 1.0 / mass[v];
        }
        let bytes = cqhb_io::npy::encode(&[n, q], &f);
        std::fs::write(d.join(format!("f{side}.npy")), bytes).unwrap();
    }
    let spec = format!("{},{}", s(&d.join("f0.npy")), s(&d.join("f1.npy")));
    let (by_points, by_functions) = (d.join("points"), d.join("functions"));
    let common = ["--k", "6", "--k-prime", "12", "--quiet"];
    assert_eq!(couple(&pa, &pb, &corr, &by_points, &common[..4]).code, 0);
    let mut b = vec![
        "couple",
        s(&pa),
        s(&pb),
        "--functions",
        &spec,
        "--out",
        s(&by_functions),
    ];
    b.extend(common);
    let r = cqhb(&b);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.stdout.contains("(20 functions)"), "{}", r.stdout);
    let report = json(&by_functions.join("couple.json"));
    assert_eq!(report["couplings"][0]["functions"], 20);
    for i in 0..2 {
        let diff = max_diff(&coeffs(&by_points, i).1, &coeffs(&by_functions, i).1);
        assert!(diff < 1e-6, "mesh {i}: {diff}");
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn bad_coupling_options_exit_2_naming_the_file_or_flag() {
    let d = tmp_dir("couple-flag-errors");
    let (pa, pb, corr) = two_shapes(&d);
    let write = |name: &str, bytes: &[u8]| {
        let p = d.join(name);
        std::fs::write(&p, bytes).unwrap();
        p.to_str().unwrap().to_string()
    };
    let short = write("short.txt", b"1\n0.5\n");
    let negative = write("negative.txt", b"1\n1\n1\n-1\n1\n1\n");
    let ok = write("ok.txt", b"1\n1\n1\n1\n1\n1\n");
    let rows10 = write("rows10.npy", &cqhb_io::npy::encode(&[10, 2], &[0.0; 20]));
    let good2 = write("good2.npy", &cqhb_io::npy::encode(&[162, 2], &[1.0; 324]));
    let good3 = write("good3.npy", &cqhb_io::npy::encode(&[162, 3], &[1.0; 486]));
    let text = write("text.npy", b"not an npy file");
    let out = d.join("out");
    let o = s(&out);
    let base = |extra: &[&str]| {
        let mut v: Vec<String> = [
            "couple",
            s(&pa),
            s(&pb),
            "--k",
            "6",
            "--k-prime",
            "12",
            "--out",
            o,
        ]
        .iter()
        .map(|x| x.to_string())
        .collect();
        v.extend(extra.iter().map(|x| x.to_string()));
        v
    };
    let c = s(&corr);
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            base(&["--corr", c, "--weights", &short]),
            "short.txt: 2 weights, but --k is 6",
        ),
        (
            base(&["--corr", c, "--weights", &negative]),
            "negative.txt:4",
        ),
        (
            base(&["--corr", c, "--weights", &ok, "--procrustes"]),
            "--weights with --procrustes",
        ),
        (
            base(&["--corr", c, "--band", "4"]),
            "--band 4 does not divide --k 6",
        ),
        (
            base(&["--corr", c, "--band", "3", "--procrustes"]),
            "cannot be used with",
        ),
        (
            base(&["--functions", &format!("{rows10},{good2}")]),
            "rows10.npy: 10 rows",
        ),
        (
            base(&["--functions", &format!("{good2},{good3}")]),
            "the columns must correspond",
        ),
        (
            base(&["--functions", &format!("{text},{good2}")]),
            "text.npy: not a float64",
        ),
        (base(&["--functions", &good2]), "expected A.npy,B.npy"),
        (base(&["--corr", c, "--sample", "0"]), "no correspondences"),
        (base(&[]), "--corr"),
    ];
    for (args, needle) in cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let r = cqhb(&args);
        assert_eq!(r.code, 2, "{args:?}: {}", r.stderr);
        assert!(
            r.stderr.contains(needle),
            "{args:?}: wanted {needle:?} in {}",
            r.stderr
        );
        assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
    }
    assert!(!out.exists(), "nothing is written on bad input");
    std::fs::remove_dir_all(&d).unwrap();
}

/// Index bases are per file (issue #13): `match` writes a 0-based
/// `p2p_21.txt`, and `eval` reads it as such whatever base the truth file
/// has — the error it reports is `match`'s own; the old catch-all
/// `--one-based` is gone.
#[test]
fn eval_reads_matchs_p2p_as_0_based_beside_a_1_based_truth() {
    let d = tmp_dir("index-bases");
    let demo = d.join("demo");
    assert_eq!(
        cqhb(&["demo", "--level", "3", "--out", s(&demo), "--quiet"]).code,
        0
    );
    let (m0, m1) = (demo.join("shape_0.off"), demo.join("shape_1.off"));
    // the ground truth and the correspondences, 1-based
    let shift = |from: &str, to: &str| {
        let text = std::fs::read_to_string(demo.join(from)).unwrap();
        let shifted: String = text
            .lines()
            .filter(|l| !l.starts_with('#'))
            .map(|l| {
                let v: Vec<String> = l
                    .split_whitespace()
                    .map(|t| (t.parse::<u64>().unwrap() + 1).to_string())
                    .collect();
                v.join(" ") + "\n"
            })
            .collect();
        let p = d.join(to);
        std::fs::write(&p, shifted).unwrap();
        p
    };
    let (truth1, corr1) = (
        shift("truth.txt", "truth1.txt"),
        shift("corr.txt", "corr1.txt"),
    );
    let out = d.join("match");
    let r = cqhb(&[
        "match",
        s(&m0),
        s(&m1),
        "--corr",
        s(&corr1),
        "--corr-one-based",
        "--truth",
        s(&truth1),
        "--truth-one-based",
        "--out",
        s(&out),
        "--quiet",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let m = json(&out.join("match.json"));
    let from_match = m["evaluation"]["mean_geodesic_error"].as_f64().unwrap();
    assert_eq!(m["parameters"]["corr_one_based"], true);
    let report = d.join("eval.json");
    let p2p = out.join("p2p_21.txt");
    let r = cqhb(&[
        "eval",
        s(&m0),
        s(&m1),
        "--p2p",
        s(&p2p),
        "--truth",
        s(&truth1),
        "--truth-one-based",
        "--json",
        s(&report),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let from_eval = json(&report)["mean_geodesic_error"].as_f64().unwrap();
    assert_eq!(from_eval, from_match);
    // the same truth read as 0-based is a different (wrong) evaluation
    let r = cqhb(&[
        "eval",
        s(&m0),
        s(&m1),
        "--p2p",
        s(&p2p),
        "--truth",
        s(&truth1),
        "--json",
        s(&report),
    ]);
    if r.code == 0 {
        let wrong = json(&report)["mean_geodesic_error"].as_f64().unwrap();
        assert!(wrong != from_match);
    } else {
        assert_eq!(r.code, 2, "{}", r.stderr);
    }
    // a 0-based p2p read as 1-based: its vertex 0 is out of range (when present)
    let text = std::fs::read_to_string(&p2p).unwrap();
    if text.lines().any(|l| l.trim() == "0") {
        let r = cqhb(&[
            "eval",
            s(&m0),
            s(&m1),
            "--p2p",
            s(&p2p),
            "--p2p-one-based",
            "--truth",
            s(&truth1),
            "--truth-one-based",
        ]);
        assert_eq!(r.code, 2, "{}", r.stderr);
        assert!(r.stderr.contains("p2p_21.txt"), "{}", r.stderr);
    }
    let r = cqhb(&[
        "eval",
        s(&m0),
        s(&m1),
        "--p2p",
        s(&p2p),
        "--truth",
        s(&truth1),
        "--one-based",
    ]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    std::fs::remove_dir_all(&d).unwrap();
}

/// Issue #15: `--mu 1e160` returned the uncoupled bases after 0 iterations
/// with `"converged": true`; now the overflowing start is refused (exit 2),
/// the message points to `--procrustes`, and nothing is written.
#[test]
fn overflowing_mu_is_refused() {
    let d = tmp_dir("huge-mu");
    let (pa, pb, corr) = two_shapes(&d);
    for mu in ["1e155", "1e160"] {
        let out = d.join(format!("out-{mu}"));
        let r = couple(&pa, &pb, &corr, &out, &["--mu", mu]);
        assert_eq!(r.code, 2, "--mu {mu}: {}", r.stderr);
        assert!(
            r.stderr.contains("overflows") && r.stderr.contains("--procrustes"),
            "{}",
            r.stderr
        );
        assert!(!out.exists(), "--mu {mu}: nothing is written");
    }
    std::fs::remove_dir_all(&d).unwrap();
}

/// Issue #15: `--max-iterations 1` said "did not converge in 0 iterations"
/// (the trust region's one trial step was rejected); the message now names
/// the budget and counts accepted and rejected steps, and the best point is
/// written with `"converged": false`.
#[test]
fn a_short_budget_names_the_budget_and_the_steps() {
    let d = tmp_dir("budget");
    let (pa, pb, corr) = two_shapes(&d);
    let out = d.join("out");
    let r = couple(&pa, &pb, &corr, &out, &["--max-iterations", "1"]);
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert!(
        r.stderr.contains("within --max-iterations 1 (")
            && r.stderr.contains("accepted and")
            && r.stderr.contains("rejected steps"),
        "{}",
        r.stderr
    );
    let report = json(&out.join("couple.json"));
    assert_eq!(report["converged"], false);
    let o = &report["optimizer"];
    assert_eq!(
        o["iterations"].as_u64().unwrap() + o["rejected_steps"].as_u64().unwrap(),
        1,
        "{o}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

/// Issue #15: `--corr A.vts,` said "error: : No such file"; a list pair
/// with an empty or third member now names the spec and both meshes.
#[test]
fn malformed_list_pairs_name_the_spec() {
    let d = tmp_dir("listpair");
    let (pa, pb, corr) = two_shapes(&d);
    let c = corr.display().to_string();
    for spec in [format!("{c},"), format!(",{c}"), format!("{c},{c},{c}")] {
        let out = d.join("out");
        let r = cqhb(&[
            "couple",
            s(&pa),
            s(&pb),
            "--corr",
            &spec,
            "--out",
            s(&out),
            "--quiet",
        ]);
        assert_eq!(r.code, 2, "{spec}: {}", r.stderr);
        assert!(
            r.stderr.contains(&format!("{spec:?}"))
                && r.stderr.contains("expected two line-aligned index files"),
            "{}",
            r.stderr
        );
        assert!(!out.exists());
    }
    std::fs::remove_dir_all(&d).unwrap();
}

/// Issue #15: a mesh of a multi-mesh `couple` that appears in no pair was
/// accepted and came back uncoupled; it is refused by name before any work.
#[test]
fn a_mesh_in_no_pair_is_refused() {
    let d = tmp_dir("lonely");
    let (pa, pb, corr) = two_shapes(&d);
    let out = d.join("out");
    let spec = format!("0:1:{}", corr.display());
    let r = cqhb(&[
        "couple",
        s(&pa),
        s(&pb),
        s(&pa),
        "--corr",
        &spec,
        "--out",
        s(&out),
        "--quiet",
    ]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr.contains("mesh 2")
            && r.stderr
                .contains("appears in no --corr or --functions pair"),
        "{}",
        r.stderr
    );
    assert!(!out.exists());
    std::fs::remove_dir_all(&d).unwrap();
}

/// Issue #15: output paths are checked before any work (exit 2 naming the
/// path, well under the time of an eigensolve), and `edit`'s anchors are
/// read before the coupling (a duplicated anchor gave "residual NaN").
#[test]
fn outputs_and_anchors_are_checked_before_any_work() {
    let d = tmp_dir("outputs");
    let (pa, pb, corr) = two_shapes(&d);
    let file = d.join("a-file");
    std::fs::write(&file, b"x").unwrap();
    let under_file = file.join("sub");
    let (c, f, u) = (s(&corr), s(&file), s(&under_file));
    let no_folder = d.join("missing/out.off");
    let cases: Vec<(Vec<&str>, String)> = vec![
        (
            vec!["eigs", s(&pa), "--k", "5", "--out", f],
            format!("--out {f}: exists and is not a folder"),
        ),
        (
            vec!["laplacian", s(&pa), "--out", f],
            format!("--out {f}: exists and is not a folder"),
        ),
        (
            vec!["couple", s(&pa), s(&pb), "--corr", c, "--out", u],
            format!("--out {u}: cannot create it"),
        ),
        (
            vec!["match", s(&pa), s(&pb), "--corr", c, "--out", f],
            format!("--out {f}: exists and is not a folder"),
        ),
        (
            vec!["demo", "--out", f],
            format!("--out {f}: exists and is not a folder"),
        ),
        (
            vec![
                "pose-transfer",
                s(&pa),
                s(&pb),
                "--corr",
                c,
                "--out",
                "x.xyz",
            ],
            "--out x.xyz: unknown mesh format".to_string(),
        ),
        (
            vec![
                "pose-transfer",
                s(&pa),
                s(&pb),
                "--corr",
                c,
                "--out",
                s(&no_folder),
            ],
            "does not exist".to_string(),
        ),
        (
            vec!["render", s(&pa), "--out", s(&d)],
            "is a folder".to_string(),
        ),
    ];
    for (args, message) in &cases {
        let r = cqhb(args);
        assert_eq!(r.code, 2, "{args:?}: {}", r.stderr);
        assert!(
            r.stderr.contains(message.as_str()),
            "{args:?}: {}",
            r.stderr
        );
        assert!(
            r.elapsed.as_secs_f64() < 2.0,
            "{args:?}: checked only after {:?}",
            r.elapsed
        );
    }
    let anchors = d.join("anchors.txt");
    std::fs::write(&anchors, "0 0 0 0.1\n5 0 0 0\n0 0 0 0.2\n").unwrap();
    let out = d.join("edit");
    let r = cqhb(&[
        "edit",
        s(&pa),
        s(&pb),
        "--corr",
        c,
        "--anchors",
        s(&anchors),
        "--out",
        s(&out),
    ]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr
            .contains("anchors.txt:3: vertex 0 is anchored twice (first on line 1)"),
        "{}",
        r.stderr
    );
    assert!(!out.exists());
    std::fs::remove_dir_all(&d).unwrap();
}
