//! Pictures: trajectories of episodes on maps (SVG and PNG) and the fitness curve of a run,
//! both captioned with the built-in bitmap font.

pub mod episodes;
pub mod fitness_plot;
mod font;
pub mod quality_plot;

pub use episodes::{
    render_png, render_png_with, render_svg, render_svg_with, write_png, write_png_with, write_svg,
    write_svg_with, Layout, Panel,
};
pub use fitness_plot::{fitness_png, fitness_svg};
pub use quality_plot::{quality_svg, MethodCurve};

use std::path::{Path, PathBuf};

/// A picture that could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{}: {source}", path.display())]
pub struct WriteError {
    pub path: PathBuf,
    pub source: std::io::Error,
}

impl WriteError {
    fn at(path: &Path, r: std::io::Result<()>) -> Result<(), WriteError> {
        r.map_err(|source| WriteError {
            path: path.to_path_buf(),
            source,
        })
    }
}
