//! `cqhb pose-transfer`: eq. 7 in coupled (or separate eigen-) bases.

use anyhow::Result;
use cqhb_apps::pose::{PoseParams, transfer_pose};
use cqhb_mesh::{TriMesh, WriteOptions, write_path};

use crate::args::{BasisArg, PoseArgs};
use crate::cmd_couple::coupled_pair;
use crate::input_error;

pub fn run(args: PoseArgs) -> Result<()> {
    let p = coupled_pair(
        [&args.source, &args.target],
        &args.corr,
        args.corr_one_based,
        args.sample,
        &args.options,
    )?;
    let k = p.options.params.k();
    if args.first + args.count > k {
        return Err(input_error!(
            "--first {} --count {} needs k ≥ {}, got --k {k}",
            args.first,
            args.count,
            args.first + args.count
        ));
    }
    let (phi_1, phi_2) = match args.basis {
        BasisArg::Coupled => (p.coupled.bases[0].as_ref(), p.coupled.bases[1].as_ref()),
        BasisArg::Laplacian => (
            p.bases[0].vectors().subcols(0, k),
            p.bases[1].vectors().subcols(0, k),
        ),
    };
    let (src, tgt) = (&p.meshes[0].1, &p.meshes[1].1);
    let z = transfer_pose(
        src.positions(),
        phi_1,
        &p.bases[0].laplacian.mass,
        tgt.positions(),
        phi_2,
        &p.bases[1].laplacian.mass,
        &PoseParams {
            first: args.first,
            count: args.count,
        },
    )?;
    let out = TriMesh::new(z, tgt.triangles().to_vec())?;
    write_path(&out, &args.out, None, &WriteOptions::default())?;
    outln!(
        "pose of {} ({} coefficients from {}) on {}: written to {}",
        p.meshes[0].0,
        args.count,
        args.first,
        p.meshes[1].0,
        args.out.display()
    );
    Ok(())
}
