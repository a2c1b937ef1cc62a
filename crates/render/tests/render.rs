#![allow(clippy::unwrap_used)]
//! Images with known content.

use cqhb_mesh::TriMesh;
use cqhb_mesh::colormap::Colormap;
use cqhb_render::heatmap::heatmap_layout;
use cqhb_render::plot::plot_frame;
use cqhb_render::raster::{DepthBuffer, fill_triangle};
use cqhb_render::{
    Align, Camera, Font, Grid, HeatmapParams, Image, MeshParams, Panel, PlotParams, Rgba, Series,
    Shading, render_heatmap, render_mesh, render_pair, render_plot,
};

const RED: Rgba = Rgba::rgb(255, 0, 0);
const BLUE: Rgba = Rgba::rgb(0, 0, 255);

fn is_reddish(c: Rgba) -> bool {
    let [r, g, b, _] = c.0;
    i32::from(r) > i32::from(b) + 60 && i32::from(r) > i32::from(g) + 60
}

fn is_bluish(c: Rgba) -> bool {
    let [r, _, b, _] = c.0;
    i32::from(b) > i32::from(r) + 40
}

#[test]
fn triangle_fills_known_pixels_and_zbuffer_hides_farther() {
    let mut img = Image::new(20, 20, Rgba::WHITE).unwrap();
    let mut z = DepthBuffer::new(20, 20);
    // Right triangle with legs along x = 2 and y = 2, corners (2,2),(12,2),(2,12).
    fill_triangle(
        &mut img,
        &mut z,
        [[2.0, 2.0, 1.0], [12.0, 2.0, 1.0], [2.0, 12.0, 1.0]],
        |_| RED,
    );
    assert_eq!(img.get(3, 3), Some(RED)); // centre (3.5, 3.5) inside
    assert_eq!(img.get(6, 5), Some(RED));
    assert_eq!(img.get(1, 5), Some(Rgba::WHITE)); // left of the leg
    assert_eq!(img.get(5, 1), Some(Rgba::WHITE)); // above
    assert_eq!(img.get(9, 9), Some(Rgba::WHITE)); // beyond the hypotenuse
    assert_eq!(img.get(15, 15), Some(Rgba::WHITE));
    let filled = (0..20)
        .flat_map(|y| (0..20).map(move |x| (x, y)))
        .filter(|&(x, y)| img.get(x, y) == Some(RED))
        .count();
    // Area 50; pixel centres strictly inside: 45 (10·9/2) plus the
    // hypotenuse's 0 centres on the edge (x + y + 1 = 14 → 10 centres on it,
    // counted by the top-left rule? the hypotenuse goes down-left: not
    // top-left, so excluded).
    assert_eq!(filled, 45);
    assert_eq!(z.get(3, 3), Some(1.0));
    assert_eq!(z.get(15, 15), Some(f32::INFINITY));

    // A farther blue triangle over the same pixels is hidden; a nearer one shows.
    fill_triangle(
        &mut img,
        &mut z,
        [[0.0, 0.0, 2.0], [20.0, 0.0, 2.0], [0.0, 20.0, 2.0]],
        |_| BLUE,
    );
    assert_eq!(img.get(3, 3), Some(RED));
    assert_eq!(img.get(1, 5), Some(BLUE)); // not covered before
    fill_triangle(
        &mut img,
        &mut z,
        [[0.0, 0.0, 0.5], [8.0, 0.0, 0.5], [0.0, 8.0, 0.5]],
        |_| BLUE,
    );
    assert_eq!(img.get(3, 3), Some(BLUE));
    assert_eq!(img.get(6, 5), Some(RED));
}

#[test]
fn shared_edge_covers_each_pixel_once() {
    // Two triangles of a square: every pixel centre drawn exactly once.
    let mut img = Image::new(16, 16, Rgba::TRANSPARENT).unwrap();
    let mut z = DepthBuffer::new(16, 16);
    let mut count = vec![0u32; 256];
    let q = [
        [1.0, 1.0, 0.0],
        [13.0, 2.0, 0.0],
        [14.0, 14.0, 0.0],
        [2.0, 13.0, 0.0],
    ];
    for t in [[q[0], q[1], q[2]], [q[0], q[2], q[3]]] {
        // Equal depths: the second would fail the strict depth test, so use a fresh buffer.
        z = DepthBuffer::new(16, 16);
        let mut hits = Vec::new();
        fill_triangle(&mut img, &mut z, t, |_| RED);
        for y in 0..16 {
            for x in 0..16 {
                if z.get(x, y) != Some(f32::INFINITY) {
                    hits.push((y * 16 + x) as usize);
                }
            }
        }
        for h in hits {
            count[h] += 1;
        }
    }
    let _ = z;
    assert!(count.iter().all(|&c| c <= 1));
    assert!(count.iter().filter(|&&c| c == 1).count() > 120);
}

/// A strip (two triangles) with field −1 on the left, +1 on the right.
fn strip() -> (TriMesh, Vec<f64>) {
    // In the x-z plane (front camera: x right, z up).
    let p = vec![
        [-1.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 0.0, 0.2],
        [-1.0, 0.0, 0.2],
    ];
    let mesh = TriMesh::new(p, vec![[0, 1, 2], [0, 2, 3]]).unwrap();
    (mesh, vec![-1.0, 1.0, 1.0, -1.0])
}

#[test]
fn colormap_endpoints_appear_in_a_rendered_strip() {
    let (mesh, field) = strip();
    let params = MeshParams {
        width: 201,
        height: 40,
        margin: 0.0,
        shading: Shading::Unlit,
        ..MeshParams::default()
    };
    let img = render_mesh(&mesh, Some(&field), &Camera::front(), &params).unwrap();
    let y = 20;
    let blue = Rgba::from_f32(Colormap::Coolwarm.eval(0.0));
    let red = Rgba::from_f32(Colormap::Coolwarm.eval(1.0));
    let mid = Rgba::from_f32(Colormap::Coolwarm.eval(0.5));
    let close = |a: Rgba, b: Rgba, tol: i32| {
        (0..3).all(|c| (i32::from(a.0[c]) - i32::from(b.0[c])).abs() <= tol)
    };
    assert!(
        close(img.get(0, y).unwrap(), blue, 6),
        "{:?}",
        img.get(0, y)
    );
    assert!(
        close(img.get(200, y).unwrap(), red, 6),
        "{:?}",
        img.get(200, y)
    );
    assert!(
        close(img.get(100, y).unwrap(), mid, 6),
        "{:?}",
        img.get(100, y)
    );
    // Outside the strip: background.
    assert_eq!(img.get(100, 0), Some(Rgba::WHITE));
}

#[test]
fn icosphere_front_view_is_red_on_top_blue_at_bottom() {
    let sphere = cqhb_mesh::synthetic::icosphere(3).unwrap();
    let field: Vec<f64> = sphere.positions().iter().map(|p| p[2]).collect();
    let params = MeshParams {
        width: 160,
        height: 120,
        ..MeshParams::default()
    };
    let img = render_mesh(&sphere, Some(&field), &Camera::front(), &params).unwrap();
    let dir = std::env::temp_dir().join(format!("cqhb-render-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("sphere.png");
    img.save_png(&path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert!(bytes.len() > 100);
    let back = Image::decode_png(&bytes).unwrap();
    assert_eq!((back.width(), back.height()), (160, 120));
    assert_eq!(back, img);
    // Fitted: the sphere spans 120 · 0.9 = 108 pixels vertically about the centre.
    assert!(
        is_reddish(img.get(80, 14).unwrap()),
        "{:?}",
        img.get(80, 14)
    );
    assert!(
        is_bluish(img.get(80, 100).unwrap()),
        "{:?}",
        img.get(80, 100)
    );
    assert_eq!(img.get(2, 2), Some(Rgba::WHITE));
    assert_eq!(img.get(80, 2), Some(Rgba::WHITE));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn flat_grey_pair_with_markers_and_lines() {
    let sphere = cqhb_mesh::synthetic::icosphere(2).unwrap();
    let params = MeshParams {
        width: 200,
        height: 100,
        marker_color: RED,
        ..MeshParams::default()
    };
    let pairs = [[0u32, 0u32], [5, 5]];
    let img = render_pair(
        (&sphere, None),
        (&sphere, None),
        &pairs,
        &Camera::front(),
        &params,
    )
    .unwrap();
    assert_eq!((img.width(), img.height()), (200, 100));
    let reds = img
        .as_raw()
        .chunks_exact(4)
        .filter(|c| c[0] > 200 && c[1] < 60 && c[2] < 60)
        .count();
    assert!(reds >= 4 * 20, "{reds} marker pixels");
    let greys = img
        .as_raw()
        .chunks_exact(4)
        .filter(|c| c[0] == c[1] && c[1] == c[2] && c[0] < 250 && c[0] > 60)
        .count();
    assert!(greys > 2000);
    // Errors rather than panics on bad input.
    assert!(
        render_pair(
            (&sphere, None),
            (&sphere, None),
            &[[0, 9999]],
            &Camera::front(),
            &params
        )
        .is_err()
    );
    assert!(render_mesh(&sphere, Some(&[1.0, 2.0]), &Camera::front(), &params).is_err());
    assert!(
        render_mesh(
            &sphere,
            None,
            &Camera::new([0.0; 3], [0.0, 0.0, 1.0]),
            &params
        )
        .is_err()
    );
    let bad = MeshParams {
        range: Some((f64::NAN, 1.0)),
        ..params.clone()
    };
    assert!(render_mesh(&sphere, None, &Camera::front(), &bad).is_err());
    let zero = MeshParams { width: 0, ..params };
    assert!(render_mesh(&sphere, None, &Camera::front(), &zero).is_err());
}

#[test]
fn heatmap_of_diagonal_matrix_is_hot_on_the_diagonal() {
    let n = 20;
    let mut m = vec![0.0; n * n];
    for i in 0..n {
        m[i * n + i] = 1.0;
    }
    m[3] = -1.0; // (0, 3) cold
    let params = HeatmapParams {
        title: Some("C".into()),
        ..HeatmapParams::default()
    };
    let img = render_heatmap(&m, n, n, &params).unwrap();
    let layout = heatmap_layout(n, n, &params);
    assert!(layout.cell >= 15);
    let red = Rgba::from_f32(Colormap::Coolwarm.eval(1.0));
    let mid = Rgba::from_f32(Colormap::Coolwarm.eval(0.5));
    let blue = Rgba::from_f32(Colormap::Coolwarm.eval(0.0));
    for i in 0..n {
        let (x, y) = layout.cell_center(i, i);
        assert_eq!(img.get(x.into(), y.into()), Some(red), "cell ({i}, {i})");
        let (x, y) = layout.cell_center(i, (i + 1) % n);
        if !(i == 0 && (i + 1) % n == 3) {
            assert_eq!(img.get(x.into(), y.into()), Some(mid));
        }
    }
    let (x, y) = layout.cell_center(0, 3);
    assert_eq!(img.get(x.into(), y.into()), Some(blue));
    assert!(render_heatmap(&m, n, n - 1, &params).is_err());
    assert!(render_heatmap(&[], 0, 0, &params).is_err());
}

#[test]
fn plot_curve_pixels_lie_where_expected() {
    let color = Rgba::rgb(200, 0, 0);
    let pts: Vec<[f64; 2]> = (0..=50)
        .map(|k| {
            let x = 0.25 * k as f64 / 50.0;
            [x, 4.0 * x]
        })
        .collect();
    let series = vec![
        Series {
            label: "y = 4x".into(),
            points: pts,
            color: Some(color),
        },
        Series::new("flat", vec![[0.0, 0.5], [0.25, 0.5]]),
    ];
    let params = PlotParams {
        x_range: Some((0.0, 0.25)),
        y_range: Some((0.0, 1.0)),
        x_label: "geodesic error".into(),
        y_label: "% correspondences".into(),
        title: Some("Cumulative error".into()),
        legend: cqhb_render::plot::Legend::UpperLeft,
        ..PlotParams::default()
    };
    let img = render_plot(&series, &params).unwrap();
    let frame = plot_frame(&series, &params).unwrap();
    for x in [0.05, 0.1, 0.2] {
        let p = frame.to_pixel(x, 4.0 * x);
        let c = img.get(p[0] as i64, p[1] as i64).unwrap();
        assert_eq!(c, color, "curve at x = {x}");
        // Off the curve (12 px below): not the curve colour.
        assert_ne!(img.get(p[0] as i64, p[1] as i64 + 12), Some(color));
    }
    // The frame's corners are where the ranges say.
    let near = |a: [f32; 2], b: [f32; 2]| (a[0] - b[0]).abs() < 1e-3 && (a[1] - b[1]).abs() < 1e-3;
    assert!(near(frame.to_pixel(0.0, 0.0), [frame.left, frame.bottom]));
    assert!(near(frame.to_pixel(0.25, 1.0), [frame.right, frame.top]));
    // Tick labels and legend text: dark pixels left of the plot area and below it.
    let dark = |x0: i64, x1: i64, y0: i64, y1: i64| {
        (y0..y1)
            .flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .filter(|&(x, y)| img.get(x, y).unwrap().0[0] < 120)
            .count()
    };
    assert!(
        dark(
            0,
            frame.left as i64 - 6,
            frame.top as i64,
            frame.bottom as i64
        ) > 50
    );
    assert!(
        dark(
            frame.left as i64,
            frame.right as i64,
            frame.bottom as i64 + 4,
            img.height() as i64
        ) > 50
    );
    assert!(render_plot(&[], &PlotParams::default()).is_err());
}

#[test]
fn text_renders_inside_its_box() {
    let font = Font::embedded().unwrap();
    let mut img = Image::new(200, 40, Rgba::WHITE).unwrap();
    let (w, h) = font.measure("Hello, shapes", 16.0);
    assert!(w > 60.0 && w < 190.0 && h > 12.0 && h < 30.0, "{w} {h}");
    font.draw(
        &mut img,
        "Hello, shapes",
        10.0,
        10.0,
        16.0,
        Rgba::BLACK,
        Align::Left,
    );
    let mut inside = 0;
    let mut outside = 0;
    for y in 0..40 {
        for x in 0..200 {
            if img.get(x, y).unwrap() != Rgba::WHITE {
                let inb = (x as f32) >= 9.0
                    && (x as f32) <= 11.0 + w
                    && (y as f32) >= 9.0
                    && (y as f32) <= 11.0 + h;
                if inb { inside += 1 } else { outside += 1 }
            }
        }
    }
    assert!(inside > 100, "{inside}");
    assert_eq!(outside, 0);
}

#[test]
fn png_round_trip_with_the_png_crate() {
    let mut img = Image::new(7, 5, Rgba([10, 20, 30, 255])).unwrap();
    img.set(3, 2, Rgba([250, 1, 2, 128]));
    img.set(6, 4, Rgba::TRANSPARENT);
    let bytes = img.encode_png().unwrap();
    let decoder = png::Decoder::new(std::io::Cursor::new(&bytes));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (7, 5));
    assert_eq!(info.color_type, png::ColorType::Rgba);
    assert_eq!(&buf[..info.buffer_size()], img.as_raw());
    assert_eq!(Image::decode_png(&bytes).unwrap(), img);
    assert!(Image::decode_png(b"not a png").is_err());
}

#[test]
fn grid_layout_places_panels_and_titles() {
    let a = Image::new(50, 40, RED).unwrap();
    let b = Image::new(50, 40, BLUE).unwrap();
    let grid = Grid::new(2, 50, 40);
    let panels = [
        Panel::new(a, "first"),
        Panel::new(b, "second"),
        Panel::new(Image::new(10, 10, RED).unwrap(), ""),
    ];
    let img = grid.compose(&panels).unwrap();
    let (w, h) = grid.size(3);
    assert_eq!((u64::from(img.width()), u64::from(img.height())), (w, h));
    assert_eq!((w, h), (2 * 50 + 3 * 8, 2 * (28 + 40) + 3 * 8));
    let (x, y) = grid.panel_origin(1);
    assert_eq!(img.get(i64::from(x) + 25, i64::from(y) + 20), Some(BLUE));
    let (x, y) = grid.panel_origin(0);
    assert_eq!(img.get(i64::from(x), i64::from(y)), Some(RED));
    // Title strip has dark text pixels.
    let dark = (0..28)
        .flat_map(|dy| (0..50).map(move |dx| (dx, dy)))
        .filter(|&(dx, dy)| {
            img.get(i64::from(x) + dx, i64::from(y) - 28 + dy)
                .unwrap()
                .0[0]
                < 128
        })
        .count();
    assert!(dark > 20, "{dark}");
    // Panel 2 (10×10) centred in its 50×40 cell.
    let (x, y) = grid.panel_origin(2);
    assert_eq!(img.get(i64::from(x) + 25, i64::from(y) + 20), Some(RED));
    assert_eq!(
        img.get(i64::from(x) + 2, i64::from(y) + 2),
        Some(Rgba::WHITE)
    );
    assert!(grid.compose(&[]).is_err());
}

/// Issue #15, item 10: a mesh at 1e150 scale rendered a blank PNG (its
/// depth overflowed an f32, its normals' cross products the f64 range).
/// The picture of a sphere does not depend on its scale: at 1e150 and at
/// 1e-150 it covers the same pixels with nearly the same shading as at 1.
#[test]
fn the_picture_does_not_depend_on_the_scale() {
    let sphere = cqhb_mesh::synthetic::icosphere(3).unwrap();
    let params = MeshParams {
        width: 80,
        height: 80,
        ..MeshParams::default()
    };
    let base = render_mesh(&sphere, None, &Camera::front(), &params).unwrap();
    let background = base.get(0, 0).unwrap();
    let covered = |img: &cqhb_render::Image| {
        (0..80)
            .flat_map(|y| (0..80).map(move |x| (x, y)))
            .filter(|&(x, y)| img.get(x, y) != Some(background))
            .count()
    };
    let n = covered(&base);
    assert!(n > 1000, "{n} pixels");
    for scale in [1e150, 1e-150] {
        let big = TriMesh::new(
            sphere
                .positions()
                .iter()
                .map(|p| p.map(|x| x * scale))
                .collect(),
            sphere.triangles().to_vec(),
        )
        .unwrap();
        let img = render_mesh(&big, None, &Camera::front(), &params).unwrap();
        let m = covered(&img);
        assert!(
            m.abs_diff(n) <= n / 100,
            "scale {scale}: {m} pixels against {n}"
        );
        let (x, y) = (40, 40);
        let (a, b) = (base.get(x, y).unwrap(), img.get(x, y).unwrap());
        assert!(
            (0..3).all(|c| (i32::from(a.0[c]) - i32::from(b.0[c])).abs() <= 2),
            "scale {scale}: {a:?} against {b:?}"
        );
    }
}
