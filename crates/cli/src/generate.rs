//! `cqhb generate`: synthetic shapes, so that everything can be tried without data.

use anyhow::Result;
use cqhb_mesh::synthetic::{self, BumpyParams};
use cqhb_mesh::{WriteOptions, write_path};

use crate::args::{GenerateArgs, ShapeArg};
use crate::input_error;

pub fn run(args: GenerateArgs) -> Result<()> {
    let (mut mesh, out) = match args.shape {
        ShapeArg::Icosphere { level, out } => (synthetic::icosphere(level)?, out),
        ShapeArg::Grid {
            nx,
            ny,
            width,
            height,
            out,
        } => (synthetic::grid(nx, ny, width, height)?, out),
        ShapeArg::Torus {
            major_segments,
            minor_segments,
            major_radius,
            minor_radius,
            out,
        } => (
            synthetic::torus(major_segments, minor_segments, major_radius, minor_radius)?,
            out,
        ),
        ShapeArg::Ellipsoid { level, axes, out } => {
            let [a, b, c] = axes[..] else {
                return Err(input_error!(
                    "--axes takes three numbers, got {}",
                    axes.len()
                ));
            };
            (synthetic::ellipsoid(level, [a, b, c])?, out)
        }
        ShapeArg::Bumpy {
            level,
            bumps,
            amplitude,
            width,
            bump_seed,
            out,
        } => {
            let params = BumpyParams::random(bumps, amplitude, width, bump_seed);
            (synthetic::bumpy_sphere(level, &params)?, out)
        }
    };
    // Each subdivision multiplies the size by four: refuse what cannot fit in memory.
    const MAX_TRIANGLES: u128 = 1 << 28;
    let after = (mesh.n_triangles() as u128) << (2 * u128::from(args.subdivide.min(32)));
    if after > MAX_TRIANGLES {
        return Err(input_error!(
            "--subdivide {} would make {after} triangles; at most {MAX_TRIANGLES} are allowed",
            args.subdivide
        ));
    }
    for _ in 0..args.subdivide {
        mesh = synthetic::subdivide_midpoint(&mesh);
    }
    if args.jitter != 0.0 {
        mesh = synthetic::jitter(&mesh, args.jitter, args.seed)?;
    }
    write_path(&mesh, &out, None, &WriteOptions::default())?;
    Ok(())
}
