//! `cqhb render`: a mesh, optionally coloured by a per-vertex field, to PNG.

use anyhow::{Context, Result};
use cqhb_render::layout::{Grid, Panel};
use cqhb_render::{Camera, MeshParams, render_mesh};

use crate::args::{RenderArgs, ViewArg};
use crate::input_error;

/// The camera of a view name.
pub fn camera(view: ViewArg) -> Camera {
    match view {
        ViewArg::Front => Camera::front(),
        ViewArg::Back => Camera::back(),
        ViewArg::Left => Camera::left(),
        ViewArg::Right => Camera::right(),
        ViewArg::Top => Camera::top(),
        ViewArg::FrontYUp => Camera::front_y_up(),
    }
}

/// Column `column` of a float64 `.npy` vector or C-order matrix with `n` rows.
pub fn read_field(path: &std::path::Path, column: usize, n: usize) -> Result<Vec<f64>> {
    let name = path.display();
    let bytes = cqhb_mesh::io::read_regular_file(path)
        .with_context(|| format!("{name}: cannot read the field"))
        .map_err(|e| input_error!("{}", crate::chain_text(&e)))?;
    let (shape, data) = cqhb_io::npy::decode(&bytes)
        .ok_or_else(|| input_error!("{name}: not a little-endian float64 C-order .npy file"))?;
    let (rows, cols) = match shape.as_slice() {
        [r] => (*r, 1),
        [r, c] => (*r, *c),
        _ => {
            return Err(input_error!(
                "{name}: shape {shape:?}: a vector or a matrix is needed"
            ));
        }
    };
    if rows != n {
        return Err(input_error!(
            "{name}: {rows} rows, but the mesh has {n} vertices"
        ));
    }
    if column >= cols {
        return Err(input_error!(
            "{name}: --column {column}, but the field has {cols} columns"
        ));
    }
    let values: Vec<f64> = (0..rows).map(|i| data[i * cols + column]).collect();
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Err(input_error!("{name}: row {i} is not finite"));
    }
    Ok(values)
}

pub fn run(args: RenderArgs) -> Result<()> {
    let mesh = cqhb_mesh::read_path(&args.mesh, args.format)?;
    let field = match &args.field {
        Some(p) => Some(read_field(p, args.column, mesh.n_vertices())?),
        None => None,
    };
    let params = MeshParams {
        width: args.width,
        height: args.height,
        ..MeshParams::default()
    };
    let mut panels = Vec::new();
    for v in &args.view {
        let image = render_mesh(&mesh, field.as_deref(), &camera(*v), &params)?;
        panels.push(Panel::new(image, format!("{v:?}").to_lowercase()));
    }
    let image = if panels.len() == 1 {
        panels.remove(0).image
    } else {
        Grid::new(panels.len().min(3), args.width, args.height).compose(&panels)?
    };
    image.save_png(&args.out)?;
    outln!("{}", args.out.display());
    Ok(())
}
