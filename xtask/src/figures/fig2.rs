//! Fig. 2: the functional map C of a known correspondence in Laplacian vs
//! coupled bases, near-isometric (two horse poses; the paper: elephants)
//! and non-isometric (cat ↔ lion with the dense lion→cat map; the paper:
//! elephant–horse, which we lack).

use std::path::Path;

use anyhow::Result;
use cqhb_apps::fmap::{fmap_from_p2p, off_diagonal_ratio};
use cqhb_mesh::corr::{IndexBase, read_pairs};
use cqhb_render::layout::Grid;
use serde_json::json;

use super::common::{Runs, couple, lion2cat, matrix_panel, shape};
use super::params::{IMPROVEMENT, K, K_PRIME, NEAR_ISOMETRIC_POINTS};
use super::{Check, Figure, Options};
use cqhb_apps::pipeline::subsample;

pub fn run(data: &Path, o: &Options) -> Result<Figure> {
    let size = if o.quick { (200, 180) } else { (340, 300) };
    let mut panels = Vec::new();
    let mut numbers = serde_json::Map::new();
    let mut runs = Runs::default();
    let mut checks = Vec::new();
    // near-isometric: horse-reference → horse-01, identity map
    let (h0, h1) = (
        shape(data, "horse-camel/horse-reference.obj", K_PRIME)?,
        shape(data, "horse-camel/horse-01.obj", K_PRIME)?,
    );
    let n = h0.mesh.n_vertices() as u32;
    let identity: Vec<[u32; 2]> = (0..n).map(|v| [v, v]).collect();
    let pts = subsample(&identity, &h0.mesh, NEAR_ISOMETRIC_POINTS);
    let gt: Vec<usize> = (0..n as usize).collect();
    // non-isometric: cat ← lion (lion2cat: line i = cat vertex of lion vertex i)
    let (cat, lion) = (
        shape(data, "cat-lion/cat-reference.obj", K_PRIME)?,
        shape(data, "cat-lion/lion-reference.obj", K_PRIME)?,
    );
    let lion2cat = lion2cat(data, &cat.mesh, &lion.mesh)?;
    let markers = read_pairs(
        data.join("cat-lion/markers-55.txt"),
        IndexBase::Zero,
        [Some(cat.mesh.n_vertices()), Some(lion.mesh.n_vertices())],
    )?;
    for (label, a, b, pairs, p2p) in [
        ("horse poses", &h0, &h1, pts, &gt),
        ("cat-lion", &cat, &lion, markers, &lion2cat),
    ] {
        let c = couple(&[a, b], vec![(0, 1, pairs)], K, &mut runs)?;
        let mass = &b.basis.laplacian.mass;
        let eig = fmap_from_p2p(
            a.basis.vectors().subcols(0, K),
            b.basis.vectors().subcols(0, K),
            mass,
            p2p,
        )?;
        let cpl = fmap_from_p2p(c.bases[0].as_ref(), c.bases[1].as_ref(), mass, p2p)?;
        let (re, rc) = (
            off_diagonal_ratio(eig.as_ref()),
            off_diagonal_ratio(cpl.as_ref()),
        );
        panels.push(matrix_panel(
            &eig,
            size,
            format!("{label}: Laplacian bases ({re:.2})"),
        )?);
        panels.push(matrix_panel(
            &cpl,
            size,
            format!("{label}: coupled bases ({rc:.2})"),
        )?);
        checks.push(Check::new(
            rc <= IMPROVEMENT * re,
            format!(
                "{label}: coupled off/diag ≤ {IMPROVEMENT} × Laplacian: {rc:.3} vs {re:.3} (× {:.2})",
                rc / re
            ),
        ));
        numbers.insert(
            label.into(),
            json!({"fmap_off_diag_ratio": {"laplacian": re, "coupled": rc}}),
        );
    }
    let png = o.out.join("fig2.png");
    Grid::new(2, size.0, size.1)
        .compose(&panels)?
        .save_png(&png)?;
    let r = |l: &str, m: &str| {
        numbers[l]["fmap_off_diag_ratio"][m]
            .as_f64()
            .unwrap_or(f64::NAN)
    };
    let claim = format!(
        "the map of the known correspondence is far from diagonal in the Laplacian eigenbases (off/diag {:.2} near-isometric, {:.2} non-isometric) and nearly diagonal in the coupled bases ({:.2}, {:.2}).",
        r("horse poses", "laplacian"),
        r("cat-lion", "laplacian"),
        r("horse poses", "coupled"),
        r("cat-lion", "coupled")
    );
    Ok(Figure {
        number: 2,
        title: "Functional map of a known correspondence in Laplacian vs coupled bases".into(),
        png,
        parameters: json!({"k": K, "k_prime": K_PRIME, "near_isometric": "horse-reference ↔ horse-01, 40 farthest points (paper: two elephant poses)", "non_isometric": "cat ↔ lion, markers-55, lion2cat as truth (paper: elephant–horse)"}),
        numbers: serde_json::Value::Object(numbers),
        paper: "visual: coupled ≈ diagonal".into(),
        criterion: format!(
            "off/diag ratio of the functional map C of the known correspondence, per pair: coupled at most {IMPROVEMENT} of the Laplacian-basis one; holds when both pairs pass, partly when one does"
        ),
        checks,
        claim,
        optimizations: runs,
    })
}
