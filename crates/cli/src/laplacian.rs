//! `cqhb laplacian`: the cotangent stiffness and mass matrices of a mesh.

use anyhow::{Context, Result};
use cqhb_laplacian::{DegeneratePolicy, Params, assemble};

use crate::args::LaplacianArgs;
use crate::staging::{Layout, Staging};

pub fn run(args: LaplacianArgs) -> Result<()> {
    let mesh = cqhb_mesh::read_path(&args.mesh, args.format)?;
    let params = Params {
        mass: args.mass,
        degenerate: if args.strict {
            DegeneratePolicy::strict()
        } else {
            DegeneratePolicy::default()
        },
        intrinsic_delaunay: args.intrinsic_delaunay,
        ..Params::default()
    };
    let (lap, info) = assemble(&mesh, &params)
        .with_context(|| format!("{}: cannot assemble the Laplacian", args.mesh.display()))?;
    let staging = Staging::new(&args.out, LAYOUT)?;
    cqhb_io::laplacian_dir::write_files(staging.path(), &lap, &info)?;
    staging.commit()
}

/// `W.mtx`, `D.mtx`, then `laplacian.json`.
const LAYOUT: Layout = Layout {
    manifests: &[cqhb_io::laplacian_dir::REPORT_FILE],
    files: &[
        cqhb_io::laplacian_dir::STIFFNESS_FILE,
        cqhb_io::laplacian_dir::MASS_FILE,
    ],
};
