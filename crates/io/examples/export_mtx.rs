//! Writes W.mtx, D.mtx and laplacian.json of a unit icosphere for
//! comparisons with other solvers:
//! `cargo run --release -p cqhb-io --example export_mtx -- LEVEL DIR`.
#![allow(clippy::print_stdout, clippy::unwrap_used)]

use cqhb_laplacian::{Params as LapParams, assemble};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let level: u32 = args.first().map_or(5, |a| a.parse().unwrap());
    let dir = args.get(1).map_or("icosphere", String::as_str);
    let mesh = cqhb_mesh::synthetic::icosphere(level).unwrap();
    let (lap, info) = assemble(&mesh, &LapParams::default()).unwrap();
    cqhb_io::laplacian_dir::write(std::path::Path::new(dir), &lap, &info).unwrap();
    println!("wrote {dir}/W.mtx, {dir}/D.mtx (n = {})", mesh.n_vertices());
}
