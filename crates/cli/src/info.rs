//! `cqhb info`: what a mesh is made of, and what is wrong with it.

use std::path::Path;

use anyhow::Result;
use cqhb_mesh::validate::{ValidationReport, validate};
use cqhb_mesh::{Format, read_path};
use serde::Serialize;

use crate::args::InfoArgs;

/// The JSON record of one mesh. `vertices` and `faces` sit at the top level
/// (flattened from the report) so that scripts can rely on them.
#[derive(Debug, Serialize)]
struct MeshInfo {
    file: String,
    format: String,
    #[serde(flatten)]
    report: ValidationReport,
    bounding_box_diagonal: f64,
    findings: Vec<String>,
}

pub fn run(args: InfoArgs) -> Result<()> {
    let format = args.format;
    let mut infos = Vec::with_capacity(args.meshes.len());
    for path in &args.meshes {
        infos.push(describe(path, format)?);
    }
    if args.json {
        let text = if infos.len() == 1 {
            serde_json::to_string_pretty(&infos[0])?
        } else {
            serde_json::to_string_pretty(&infos)?
        };
        outln!("{text}");
    } else {
        for (k, info) in infos.iter().enumerate() {
            if k > 0 {
                outln!();
            }
            print_human(info);
        }
    }
    Ok(())
}

fn describe(path: &Path, format: Option<Format>) -> Result<MeshInfo> {
    let format = match format.or_else(|| Format::from_path(path)) {
        Some(f) => f,
        None => {
            return Err(cqhb_mesh::Error::UnknownFormat {
                path: path.to_path_buf(),
            }
            .into());
        }
    };
    let mesh = read_path(path, Some(format))?;
    let report = validate(&mesh);
    Ok(MeshInfo {
        file: path.display().to_string(),
        format: format.to_string(),
        bounding_box_diagonal: report.bounding_box.diagonal(),
        findings: report.findings(),
        report,
    })
}

fn print_human(i: &MeshInfo) {
    let r = &i.report;
    let b = &r.bounding_box;
    outln!("{} ({})", i.file, i.format);
    outln!("  vertices      {}", r.vertices);
    outln!("  faces         {}", r.faces);
    outln!("  edges         {}", r.edges);
    outln!("  area          {:.6e}", r.area);
    outln!(
        "  bounding box  [{:.4e}, {:.4e}, {:.4e}] – [{:.4e}, {:.4e}, {:.4e}] (diagonal {:.4e})",
        b.min[0],
        b.min[1],
        b.min[2],
        b.max[0],
        b.max[1],
        b.max[2],
        i.bounding_box_diagonal
    );
    outln!("  components    {}", r.components);
    outln!(
        "  boundary      {} loops, {} edges",
        r.boundary_loops,
        r.boundary_edges
    );
    match r.genus {
        Some(g) => outln!(
            "  genus         {g} (Euler characteristic {})",
            r.euler_characteristic
        ),
        None => outln!(
            "  genus         undefined (not an oriented manifold; Euler characteristic {})",
            r.euler_characteristic
        ),
    }
    outln!("  min quality   {:.3e}", r.min_quality);
    if i.findings.is_empty() {
        outln!("  findings      none");
    } else {
        for (k, f) in i.findings.iter().enumerate() {
            let label = if k == 0 { "findings" } else { "" };
            outln!("  {label:<13} {f}");
        }
    }
}
