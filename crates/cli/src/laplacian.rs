//! `cqhb laplacian`: the cotangent stiffness and mass matrices of a mesh.

use anyhow::{Context, Result};
use cqhb_laplacian::{DegeneratePolicy, Params, assemble};

use crate::args::LaplacianArgs;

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
    cqhb_io::laplacian_dir::write(&args.out, &lap, &info)?;
    Ok(())
}
