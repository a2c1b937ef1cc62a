//! `cqhb convert`: one mesh format to another, optionally coloured by a scalar field.

use std::path::Path;

use anyhow::{Context, Result};
use cqhb_mesh::colormap::{Colormap, map_scalars};
use cqhb_mesh::{Encoding, Format, WriteOptions, read_path, write_path};

use crate::args::{ColormapArg, ConvertArgs};
use crate::input_error;

pub fn run(args: ConvertArgs) -> Result<()> {
    let to = match args.to.or_else(|| Format::from_path(&args.output)) {
        Some(f) => f,
        None => return Err(cqhb_mesh::Error::UnknownFormat { path: args.output }.into()),
    };
    let mesh = read_path(&args.input, args.from)?;
    let encoding = if args.ascii {
        Encoding::Ascii
    } else if args.big_endian {
        Encoding::BinaryBigEndian
    } else {
        Encoding::BinaryLittleEndian
    };
    let vertex_colors = match &args.scalar {
        None => None,
        Some(path) => {
            let values = read_scalars(path, mesh.n_vertices())?;
            let map = match args.colormap {
                ColormapArg::Viridis => Colormap::Viridis,
                ColormapArg::Coolwarm => Colormap::Coolwarm,
            };
            Some(map_scalars(&values, map, None))
        }
    };
    let options = WriteOptions {
        vertex_colors,
        encoding,
    };
    write_path(&mesh, &args.output, Some(to), &options)?;
    Ok(())
}

/// One finite number per line (blank lines and `#` comments skipped), exactly `n` of them.
fn read_scalars(path: &Path, n: usize) -> Result<Vec<f64>> {
    let text = crate::read_text(path)
        .with_context(|| format!("{}: cannot read the scalar field", path.display()))
        .map_err(|e| input_error!("{}", crate::chain_text(&e)))?;
    let mut values = Vec::with_capacity(n.min(text.len() / 2 + 1));
    for (k, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or_default().trim();
        if line.is_empty() {
            continue;
        }
        let x: f64 = line.parse().map_err(|_| {
            input_error!(
                "{}:{}: expected a number, found {line:?}",
                path.display(),
                k + 1
            )
        })?;
        if !x.is_finite() {
            return Err(input_error!(
                "{}:{}: value is not finite",
                path.display(),
                k + 1
            ));
        }
        values.push(x);
    }
    if values.len() != n {
        return Err(input_error!(
            "{}: {} values for a mesh with {n} vertices",
            path.display(),
            values.len()
        ));
    }
    Ok(values)
}
