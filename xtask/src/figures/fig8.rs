//! Fig. 8: simultaneous spectral editing (eq. 21): an edit of the cat (the
//! head raised, the feet held) found in its coupled basis and applied with
//! the same coefficients to the lion (55 markers).

use std::path::Path;

use anyhow::Result;
use cqhb_apps::editing::{EditParams, displaced, spectral_edit};
use cqhb_mesh::TriMesh;
use cqhb_mesh::corr::{IndexBase, read_pairs};
use cqhb_render::layout::{Grid, Panel};
use cqhb_render::{Camera, MeshParams, render_mesh};
use serde_json::json;

use super::common::{Runs, couple, lion2cat, shape};
use super::params::{AGREEMENT, K, K_PRIME};
use super::{Check, Figure, Options};

pub fn run(data: &Path, o: &Options) -> Result<Figure> {
    let (cat, lion) = (
        shape(data, "cat-lion/cat-reference.obj", K_PRIME)?,
        shape(data, "cat-lion/lion-reference.obj", K_PRIME)?,
    );
    let markers = read_pairs(
        data.join("cat-lion/markers-55.txt"),
        IndexBase::Zero,
        [Some(cat.mesh.n_vertices()), Some(lion.mesh.n_vertices())],
    )?;
    let mut runs = Runs::default();
    let c = couple(&[&cat, &lion], vec![(0, 1, markers)], K, &mut runs)?;
    // Anchors: the highest vertex (y up) moves up by 15 % of the height and
    // forward; the four lowest vertices far apart (the feet) stay.
    let p = cat.mesh.positions();
    let by_y = |a: &usize, b: &usize| p[*a][1].total_cmp(&p[*b][1]);
    let top = (0..p.len()).max_by(by_y).unwrap_or(0);
    let mut low: Vec<usize> = (0..p.len()).collect();
    low.sort_by(by_y);
    let mut feet: Vec<usize> = Vec::new();
    let diag = cat.mesh.bounding_box().diagonal();
    for v in low {
        if feet.iter().all(|&f| {
            let d = (0..3)
                .map(|i| (p[v][i] - p[f][i]).powi(2))
                .sum::<f64>()
                .sqrt();
            d > 0.15 * diag
        }) {
            feet.push(v);
        }
        if feet.len() == 4 {
            break;
        }
    }
    let height = cat.mesh.bounding_box().extent()[1];
    let mut anchors = vec![top];
    let mut disp = vec![[0.0, 0.15 * height, 0.05 * height]];
    for f in feet {
        anchors.push(f);
        disp.push([0.0; 3]);
    }
    let alpha = spectral_edit(
        c.bases[0].as_ref(),
        c.coefficients[0].as_ref(),
        cat.basis.values(),
        &anchors,
        &disp,
        &EditParams::default(),
    )?;
    let size = if o.quick { (240, 220) } else { (360, 330) };
    let mp = MeshParams {
        width: size.0,
        height: size.1,
        ..MeshParams::default()
    };
    let side = Camera::new([-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
    let mut panels = Vec::new();
    let mut moved_max = Vec::new();
    let mut fields: Vec<Vec<[f64; 3]>> = Vec::new();
    for (s, phi, name) in [
        (&cat, c.bases[0].as_ref(), "cat"),
        (&lion, c.bases[1].as_ref(), "lion"),
    ] {
        let moved = displaced(s.mesh.positions(), phi, alpha.as_ref());
        fields.push(
            moved
                .iter()
                .zip(s.mesh.positions())
                .map(|(a, b)| [a[0] - b[0], a[1] - b[1], a[2] - b[2]])
                .collect(),
        );
        let shift: Vec<f64> = moved
            .iter()
            .zip(s.mesh.positions())
            .map(|(a, b)| (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt())
            .collect();
        moved_max
            .push(shift.iter().copied().fold(0.0, f64::max) / s.mesh.bounding_box().diagonal());
        let edited = TriMesh::new(moved, s.mesh.triangles().to_vec())?;
        panels.push(Panel::new(
            render_mesh(&s.mesh, None, &side, &mp)?,
            name.to_string(),
        ));
        panels.push(Panel::new(
            render_mesh(&edited, Some(&shift), &side, &mp)?,
            format!("{name} edited"),
        ));
    }
    // Does the lion follow? Its displacement against the cat's carried by
    // the dense lion→cat map (independent of the coupling markers).
    let lion2cat = lion2cat(data, &cat.mesh, &lion.mesh)?;
    let (d_cat, d_lion) = (&fields[0], &fields[1]);
    let dot = |a: &[f64; 3], b: &[f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let (mut num, mut n_cat, mut n_lion) = (0.0, 0.0, 0.0);
    for (l, &c) in lion2cat.iter().enumerate() {
        let (a, b) = (&d_cat[c], &d_lion[l]);
        num += dot(a, b);
        n_cat += dot(a, a);
        n_lion += dot(b, b);
    }
    let direction = num / (n_cat * n_lion).sqrt();
    let norm = |v: &[f64; 3]| dot(v, v).sqrt();
    let lion_peak = (0..d_lion.len())
        .max_by(|&a, &b| norm(&d_lion[a]).total_cmp(&norm(&d_lion[b])))
        .unwrap_or(0);
    let cat_max = d_cat.iter().map(norm).fold(0.0, f64::max);
    let region = norm(&d_cat[lion2cat[lion_peak] as usize]) / cat_max;
    let png = o.out.join("fig8.png");
    Grid::new(4, size.0, size.1)
        .compose(&panels)?
        .save_png(&png)?;
    Ok(Figure {
        number: 8,
        title: "Simultaneous spectral editing cat → lion".into(),
        png,
        parameters: json!({"k": K, "k_prime": K_PRIME, "anchors": anchors.len(), "bending": 1.0, "stretching": 1.0}),
        numbers: json!({
            "max_displacement_over_diagonal": {"cat": moved_max[0], "lion": moved_max[1]},
            "direction_agreement": direction,
            "region_agreement": region,
            "off_diag_ratio": c.info.off_diagonal_ratio,
        }),
        paper: "visual: the lion follows the cat's edit".into(),
        criterion: format!(
            "the lion follows the cat's edit when the two displacement fields, compared through the dense lion2cat map, point the same way (cosine of the stacked 3-vectors ≥ {AGREEMENT}) and the lion's most displaced vertex lies where the cat moves at least half its maximum; holds when both pass, partly when one does"
        ),
        checks: vec![
            Check::new(
                direction >= AGREEMENT,
                format!("direction: cosine {direction:.3}"),
            ),
            Check::new(
                region >= 0.5,
                format!(
                    "region: the cat moves {region:.2} of its maximum at the image of the lion's most displaced vertex"
                ),
            ),
        ],
        claim: format!(
            "the same spectral coefficients move the lion up to {:.3} of its diagonal (cat {:.3}); direction agreement {direction:.3}, region agreement {region:.2}.",
            moved_max[1], moved_max[0]
        ),
        optimizations: runs,
    })
}
