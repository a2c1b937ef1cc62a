//! Times an 800×600 render of a 40,962-vertex icosphere (level 6) coloured
//! by its z coordinate, and PNG encoding; writes the picture and a small
//! gallery (grid of views, heat map, plot) to the folder given as the first
//! argument (default: the system temporary folder).
//!
//! `cargo run --release -p cqhb-render --example timing [OUT_DIR]`
#![allow(clippy::print_stdout)]

use std::time::Instant;

use cqhb_render::{
    Camera, Grid, HeatmapParams, MeshParams, Panel, PlotParams, Series, render_heatmap,
    render_mesh, render_plot,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .map(std::path::PathBuf::from)
        .unwrap_or_else(std::env::temp_dir);
    let sphere = cqhb_mesh::synthetic::icosphere(6)?;
    let field: Vec<f64> = sphere.positions().iter().map(|p| p[2]).collect();
    let params = MeshParams::default();
    let mut best = f64::INFINITY;
    let mut image = None;
    for _ in 0..5 {
        let t = Instant::now();
        let img = render_mesh(&sphere, Some(&field), &Camera::front(), &params)?;
        best = best.min(t.elapsed().as_secs_f64());
        image = Some(img);
    }
    let image = image.ok_or("no render")?;
    let t = Instant::now();
    let png = image.encode_png()?;
    let enc = t.elapsed().as_secs_f64();
    println!(
        "{} vertices, {} triangles, 800x600: render {:.1} ms (best of 5), PNG encode {:.1} ms ({} bytes)",
        sphere.n_vertices(),
        sphere.n_triangles(),
        1e3 * best,
        1e3 * enc,
        png.len()
    );
    image.save_png(out.join("cqhb-render-sphere.png"))?;

    let small = MeshParams {
        width: 240,
        height: 200,
        ..MeshParams::default()
    };
    let mut panels = Vec::new();
    for (name, cam) in [
        ("front", Camera::front()),
        ("right", Camera::right()),
        ("top", Camera::top()),
    ] {
        panels.push(Panel::new(
            render_mesh(&sphere, Some(&field), &cam, &small)?,
            name,
        ));
    }
    Grid::new(3, 240, 200)
        .compose(&panels)?
        .save_png(out.join("cqhb-render-grid.png"))?;

    let n = 20;
    let c: Vec<f64> = (0..n * n)
        .map(|k| {
            let (i, j) = (k / n, k % n);
            if i == j {
                1.0 - 0.02 * i as f64
            } else {
                0.1 * ((i * 7 + j * 3) % 5) as f64 - 0.2
            }
        })
        .collect();
    let hp = HeatmapParams {
        title: Some("C".into()),
        ..HeatmapParams::default()
    };
    render_heatmap(&c, n, n, &hp)?.save_png(out.join("cqhb-render-heatmap.png"))?;

    let curve = |p: f64| -> Vec<[f64; 2]> {
        (0..=50)
            .map(|k| {
                let x = 0.25 * k as f64 / 50.0;
                [x, 1.0 - (-x * p).exp()]
            })
            .collect()
    };
    let series = vec![
        Series::new("coupled", curve(40.0)),
        Series::new("uncoupled", curve(12.0)),
    ];
    let pp = PlotParams {
        x_range: Some((0.0, 0.25)),
        y_range: Some((0.0, 1.0)),
        x_label: "geodesic error".into(),
        y_label: "fraction of correspondences".into(),
        title: Some("Cumulative error".into()),
        ..PlotParams::default()
    };
    render_plot(&series, &pp)?.save_png(out.join("cqhb-render-plot.png"))?;
    Ok(())
}
