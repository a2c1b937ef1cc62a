//! Times the nearest-neighbour scan: `cargo run --release -p cqhb-apps --example nn_timing -- N D`.
#![allow(clippy::print_stdout, clippy::unwrap_used)]
use cqhb_apps::fmap::nearest_neighbors;
use cqhb_mesh::synthetic::Rng;
use faer::Mat;
fn main() {
    let a: Vec<usize> = std::env::args()
        .skip(1)
        .map(|s| s.parse().unwrap())
        .collect();
    let (n, d) = (a[0], a[1]);
    let mut rng = Rng::new(1);
    let p = Mat::from_fn(n, d, |_, _| rng.normal());
    let q = Mat::from_fn(n, d, |_, _| rng.normal());
    for _ in 0..3 {
        let t = std::time::Instant::now();
        let r = nearest_neighbors(p.as_ref(), q.as_ref());
        println!(
            "{n} x {n} x {d}: {:.3} s ({})",
            t.elapsed().as_secs_f64(),
            r[0]
        );
        let t = std::time::Instant::now();
        let c: Mat<f64> = q.as_ref() * p.as_ref().transpose();
        println!(
            "  gemm only {:.3} s ({})",
            t.elapsed().as_secs_f64(),
            c[(0, 0)]
        );
    }
}
