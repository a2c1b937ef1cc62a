//! Fig. 3: pose transfer horse → camel (eq. 7): the first coefficients of a
//! horse pose's embedding moved onto the camel, in separate Laplacian
//! eigenbases (where the paper shows it fails) and in coupled bases
//! (124 markers).

use std::path::Path;

use anyhow::Result;
use cqhb_apps::pose::{PoseParams, transfer_pose};
use cqhb_mesh::TriMesh;
use cqhb_mesh::corr::{IndexBase, read_pairs};
use cqhb_render::layout::{Grid, Panel};
use cqhb_render::{Camera, MeshParams, render_mesh};
use serde_json::json;

use super::common::{Runs, couple, shape};
use super::params::{IMPROVEMENT, K, K_PRIME, POSE_COEFFICIENTS};
use super::{Check, Figure, Options};

/// Mean distance of the vertices to `reference` (same connectivity), relative to its bounding-box diagonal.
fn relative_distance(a: &[[f64; 3]], reference: &TriMesh) -> f64 {
    let d: f64 = a
        .iter()
        .zip(reference.positions())
        .map(|(p, q)| {
            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
        })
        .sum::<f64>()
        / a.len() as f64;
    d / reference.bounding_box().diagonal()
}

pub fn run(data: &Path, o: &Options) -> Result<Figure> {
    // The pose comes from horse-05 (one connectivity with horse-reference, so
    // the markers hold for it too); the target is the camel.
    let (horse, camel) = (
        shape(data, "horse-camel/horse-05.obj", K_PRIME)?,
        shape(data, "horse-camel/camel-reference.obj", K_PRIME)?,
    );
    let markers = read_pairs(
        data.join("horse-camel/markers-124.txt"),
        IndexBase::Zero,
        [Some(horse.mesh.n_vertices()), Some(camel.mesh.n_vertices())],
    )?;
    let mut runs = Runs::default();
    let c = couple(&[&horse, &camel], vec![(0, 1, markers)], K, &mut runs)?;
    let params = PoseParams {
        first: 1,
        count: POSE_COEFFICIENTS,
    };
    let transfer = |phi_1, phi_2| {
        transfer_pose(
            horse.mesh.positions(),
            phi_1,
            &horse.basis.laplacian.mass,
            camel.mesh.positions(),
            phi_2,
            &camel.basis.laplacian.mass,
            &params,
        )
    };
    let lap = transfer(
        horse.basis.vectors().subcols(0, K),
        camel.basis.vectors().subcols(0, K),
    )?;
    let cpl = transfer(c.bases[0].as_ref(), c.bases[1].as_ref())?;
    let size = if o.quick { (240, 200) } else { (360, 300) };
    let mp = MeshParams {
        width: size.0,
        height: size.1,
        ..MeshParams::default()
    };
    let cam = Camera::new([-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]); // side view of a y-up mesh
    let tri = camel.mesh.triangles().to_vec();
    let mut panels = vec![
        Panel::new(
            render_mesh(&horse.mesh, None, &cam, &mp)?,
            "source pose (horse-05)",
        ),
        Panel::new(render_mesh(&camel.mesh, None, &cam, &mp)?, "target (camel)"),
    ];
    let (d_lap, d_cpl) = (
        relative_distance(&lap, &camel.mesh),
        relative_distance(&cpl, &camel.mesh),
    );
    for (pos, title) in [(lap, "Laplacian bases"), (cpl, "coupled bases")] {
        let m = TriMesh::new(pos, tri.clone())?;
        panels.push(Panel::new(render_mesh(&m, None, &cam, &mp)?, title));
    }
    let png = o.out.join("fig3.png");
    Grid::new(4, size.0, size.1)
        .compose(&panels)?
        .save_png(&png)?;
    Ok(Figure {
        number: 3,
        title: "Pose transfer horse → camel in Laplacian vs coupled bases".into(),
        png,
        parameters: json!({"k": K, "k_prime": K_PRIME, "coefficients": format!("1..={POSE_COEFFICIENTS}"), "correspondences": "horse-camel/markers-124.txt", "source": "horse-05"}),
        numbers: json!({
            "mean_displacement_over_diagonal": {"laplacian": d_lap, "coupled": d_cpl},
            "off_diag_ratio": c.info.off_diagonal_ratio,
        }),
        paper: "visual: fails with Laplacian bases, works with coupled ones".into(),
        criterion: format!(
            "the transferred low frequencies must change the camel's pose without tearing it: its mean vertex displacement (÷ bounding-box diagonal) in coupled bases at most {IMPROVEMENT} of that in separate Laplacian bases; holds or does not hold"
        ),
        checks: vec![Check::new(
            d_cpl <= IMPROVEMENT * d_lap,
            format!(
                "coupled displacement ≤ {IMPROVEMENT} × Laplacian: {d_cpl:.3} vs {d_lap:.3} (× {:.2})",
                d_cpl / d_lap
            ),
        )],
        claim: format!(
            "in separate Laplacian bases the camel's vertices move {d_lap:.3} of its diagonal on average, in coupled bases {d_cpl:.3}."
        ),
        optimizations: runs,
    })
}
