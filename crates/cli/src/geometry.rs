//! What is unusual about an input mesh's geometry, for the JSON reports of
//! `eigs`, `couple` and `match` and for one warning line on stderr:
//! degenerate faces (a repeated vertex, or collapsed to zero area; the
//! Laplacian mollifies them), vertices no face uses, connected components
//! and non-manifold edges. Each changes what a spectrum means (zero
//! eigenvalues per component, unreferenced vertices outside the surface),
//! so a user should see it without asking.

use cqhb_laplacian::Info;
use cqhb_mesh::TriMesh;
use cqhb_mesh::topology::Topology;
use serde_json::{Value, json};

/// The counts, as the JSON object recorded in the reports.
pub fn report(mesh: &TriMesh, info: &Info) -> Value {
    let topo = Topology::new(mesh);
    json!({
        "faces": mesh.n_triangles(),
        "degenerate_faces": {
            "count": info.degenerate.count(),
            "repeated_vertex": info.degenerate.repeated_vertex.len(),
            "collapsed": info.degenerate.collapsed.len(),
        },
        "unreferenced_vertices": info.unused_vertices.len(),
        "components": topo.n_components(),
        "nonmanifold_edges": topo.nonmanifold_edges().len(),
    })
}

/// One line naming what [`report`] found unusual in `name`'s mesh, or
/// `None` for a clean single-component manifold mesh.
pub fn warning(name: &str, report: &Value) -> Option<String> {
    let n = |v: &Value| v.as_u64().unwrap_or(0);
    let mut parts = Vec::new();
    let degenerate = n(&report["degenerate_faces"]["count"]);
    if degenerate > 0 {
        parts.push(format!(
            "{degenerate} of {} faces degenerate (mollified)",
            n(&report["faces"])
        ));
    }
    let unreferenced = n(&report["unreferenced_vertices"]);
    if unreferenced > 0 {
        parts.push(format!("{unreferenced} vertices in no face"));
    }
    let components = n(&report["components"]);
    if components > 1 {
        parts.push(format!("{components} connected components"));
    }
    let nonmanifold = n(&report["nonmanifold_edges"]);
    if nonmanifold > 0 {
        parts.push(format!("{nonmanifold} non-manifold edges"));
    }
    (!parts.is_empty()).then(|| format!("warning: {name}: {}", parts.join(", ")))
}

/// [`report`], and its [`warning`] printed on stderr.
pub fn report_and_warn(name: &str, mesh: &TriMesh, info: &Info) -> Value {
    let r = report(mesh, info);
    if let Some(w) = warning(name, &r) {
        eprintln!("{w}");
    }
    r
}
