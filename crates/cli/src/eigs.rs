//! `cqhb eigs`: the first k Laplace–Beltrami eigenpairs of a mesh.

use std::io::{IsTerminal, Write};

use anyhow::{Context, Result};
use cqhb_lanczos::{MassMatrix, Params, Pencil, Progress, Shift, solve_with_progress};
use cqhb_laplacian::{Mass, assemble};

use crate::args::EigsArgs;
use crate::input_error;
use crate::staging::{Layout, Staging};

pub fn run(args: EigsArgs) -> Result<()> {
    let mesh = cqhb_mesh::read_path(&args.mesh, args.format)?;
    let lap_params = cqhb_laplacian::Params {
        mass: args.mass,
        intrinsic_delaunay: args.intrinsic_delaunay,
        ..cqhb_laplacian::Params::default()
    };
    let name = args.mesh.display().to_string();
    let (lap, lap_info) = assemble(&mesh, &lap_params)
        .with_context(|| format!("{name}: cannot assemble the Laplacian"))?;
    let geometry = crate::geometry::report_and_warn(&name, &mesh, &lap_info);
    let mass = match &lap.mass {
        Mass::Diagonal(d) => MassMatrix::Diagonal(d),
        Mass::Full(m) => MassMatrix::Sparse(m.as_ref()),
    };
    if let Some(v) = cqhb_apps::zero_mass_vertices(&mesh, &lap) {
        return Err(input_error!("{name}: {v}"));
    }
    let pencil =
        Pencil::new(lap.stiffness.as_ref(), mass).with_context(|| format!("{name}: (W, D)"))?;
    let params = Params {
        k: args.k,
        shift: args.sigma.map_or(Shift::Auto, Shift::Value),
        ..Params::default()
    };
    let show = !args.quiet && std::io::stderr().is_terminal();
    let mut bar = |p: &Progress| {
        if show {
            let mut e = std::io::stderr();
            let _ = write!(
                e,
                "\r  eigs: {}/{} converged, {} restarts, {} solves",
                p.converged, p.wanted, p.restarts, p.solves
            );
            let _ = e.flush();
        }
    };
    let result = solve_with_progress(&pencil, &params, &mut bar);
    if show {
        eprintln!();
    }
    let eigen = result.with_context(|| format!("{name}: eigensolve"))?;
    let staging = Staging::new(&args.out, LAYOUT)?;
    cqhb_io::eigs_dir::write_files(staging.path(), &eigen, Some(&geometry))?;
    staging.commit()
}

/// `evals.npy`, `evecs.npy`, then `eigs.json`.
const LAYOUT: Layout = Layout {
    manifests: &[cqhb_io::eigs_dir::EIGS_JSON],
    files: &[cqhb_io::eigs_dir::EVALS_FILE, cqhb_io::eigs_dir::EVECS_FILE],
};
