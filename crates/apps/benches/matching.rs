//! `cargo bench -p cqhb-apps`: matching two meshes end to end — both
//! eigenbases (k' = 60), coupling (k = 20, 25 points), the diagonal map
//! (eq. 19) and sampled ZoomOut to 60 — the issue's "two 5K-vertex meshes
//! in ≤ 1.5 s on 2 cores". On TOSCA `8_man_01` ↔ `8_gorilla_01` (5,000
//! vertices each) when the shared data is there, else on the demo pair at
//! icosphere level 5 (10,242 vertices each, twice the size). And the
//! default matcher (`MatchMethod::Anchored`, k' = 100) end to end, as
//! `cqhb match` runs it, from the same points.
#![allow(missing_docs, clippy::unwrap_used, clippy::print_stderr)]

use std::time::Duration;

use cqhb_apps::matching::{MatchMethod, MatchParams, Refine, match_meshes, match_shapes};
use cqhb_apps::sample::farthest_points;
use cqhb_apps::{BasisParams, SpectralBasis};
use cqhb_mesh::TriMesh;
use cqhb_mesh::corr::{IndexBase, pairs_from_lists, read_index_list};
use criterion::{Criterion, criterion_group, criterion_main};

fn inputs() -> (String, TriMesh, TriMesh, Vec<[u32; 2]>) {
    if let Some(data) = cqhb_testdata::data_dir() {
        let dir = data.join("tosca-noniso");
        let read = |n: &str| {
            let m = cqhb_mesh::read_path(dir.join(format!("{n}.off")), None).unwrap();
            let v = read_index_list(
                dir.join(format!("corres/{n}.vts")),
                IndexBase::One,
                Some(m.n_vertices()),
            )
            .unwrap();
            (m, v)
        };
        let ((m1, v1), (m2, v2)) = (read("8_man_01"), read("8_gorilla_01"));
        let all = pairs_from_lists(&v1, &v2).unwrap();
        let cand: Vec<usize> = all.iter().map(|p| p[0] as usize).collect();
        let chosen = farthest_points(m1.positions(), &cand, cand[0], 25);
        let pairs = chosen
            .iter()
            .map(|v| *all.iter().find(|p| p[0] as usize == *v).unwrap())
            .collect();
        return ("tosca_man01_gorilla01".into(), m1, m2, pairs);
    }
    eprintln!("shared data absent: benchmarking the demo pair at level 5");
    let pair = cqhb_apps::demo::demo_pair(5).unwrap();
    let pairs = pair.correspondences(25);
    let [a, b] = pair.meshes;
    ("demo_level5".into(), a, b, pairs)
}

fn bench(c: &mut Criterion) {
    let (name, m1, m2, pairs) = inputs();
    let mut g = c.benchmark_group("match");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(8));
    let params = MatchParams {
        method: MatchMethod::Coupled,
        refine: Refine::ZoomOut,
        ..MatchParams::default()
    };
    g.bench_function(format!("{name}/end_to_end_coupled_zoomout"), |b| {
        b.iter(|| {
            let p = BasisParams::new(60);
            let (b1, b2) = std::thread::scope(|s| {
                let h = s.spawn(|| SpectralBasis::compute(&m1, &p, 0).unwrap());
                let b2 = SpectralBasis::compute(&m2, &p, 1).unwrap();
                (h.join().unwrap(), b2)
            });
            match_shapes(&b1, &b2, &pairs, &params).unwrap()
        })
    });
    let p = BasisParams::new(60);
    let (b1, b2) = (
        SpectralBasis::compute(&m1, &p, 0).unwrap(),
        SpectralBasis::compute(&m2, &p, 1).unwrap(),
    );
    g.bench_function(format!("{name}/match_only_coupled_zoomout"), |b| {
        b.iter(|| match_shapes(&b1, &b2, &pairs, &params).unwrap())
    });
    let anchored = MatchParams::default();
    g.bench_function(format!("{name}/end_to_end_anchored"), |b| {
        b.iter(|| {
            let p = BasisParams::new(anchored.anchored.zoomout.k_final);
            let (b1, b2) = std::thread::scope(|s| {
                let h = s.spawn(|| SpectralBasis::compute(&m1, &p, 0).unwrap());
                let b2 = SpectralBasis::compute(&m2, &p, 1).unwrap();
                (h.join().unwrap(), b2)
            });
            match_meshes([&m1, &m2], &b1, &b2, &pairs, &anchored).unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
