//! PNG plots of an hvi-cosim run: plain data in, one PNG file out.
//!
//! - [`line_chart`] / [`stacked_line_charts`]: series with a legend (energy and gauge
//!   histories, error against wall time on log axes with point markers);
//! - [`histogram`]: bars of a weight (debris mass) over a value (axial velocity) with an
//!   optional vertical marker line;
//! - [`scatter_side_view`]: 2D points coloured by category (part, with a legend) or by a
//!   scalar (with a colour bar), equal aspect ratio;
//! - [`fringe`]: a scalar field on 2D polygons or points with a colour bar;
//! - [`vtk`] and [`csv`]: readers of the run's own output files;
//! - [`plots_for_run`]: every plot a finished run folder allows, into `DIR/plots/`.
//!
//! Text is drawn by plotters' pure-Rust `ab_glyph` path with DejaVu Sans embedded in the
//! crate (`fonts/`, licence `fonts/LICENSE-DejaVu.txt`), so no system font is needed;
//! images go through plotters' bitmap backend and the `png` encoder. Odd data (empty
//! series, NaN, a single point, a zero range) gives an empty or degenerate plot, never a
//! panic; malformed input gives a [`PlotError`] naming the file.

use std::path::{Path, PathBuf};

mod canvas;
mod chart;
pub mod csv;
mod field;
mod run;
pub mod vtk;

pub use canvas::Size;
pub use chart::{
    Bin, Histogram, LineChart, Marker, Series, bin_samples, histogram, line_chart,
    stacked_line_charts,
};
pub use field::{Colouring, Fringe, Shapes, SideView, fringe, scatter_side_view};
pub use run::{Axis, RunPlotOptions, plots_for_run};

/// What went wrong, naming the file concerned.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// An input file is not in the expected layout.
    #[error("{}: {message}", path.display())]
    Parse {
        /// The input file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// The plot's data do not fit together (lengths differ, a size out of range).
    #[error("{}: {message}", path.display())]
    Invalid {
        /// The plot file that was to be written, or the run folder given.
        path: PathBuf,
        /// What does not fit.
        message: String,
    },
    /// Drawing or encoding the image failed.
    #[error("{}: cannot draw the plot: {message}", path.display())]
    Draw {
        /// The plot file that was to be written.
        path: PathBuf,
        /// The drawing backend's error.
        message: String,
    },
}

impl PlotError {
    pub(crate) fn io(path: &Path, source: std::io::Error) -> Self {
        Self::Io {
            path: path.to_owned(),
            source,
        }
    }

    pub(crate) fn parse(path: &Path, message: impl Into<String>) -> Self {
        Self::Parse {
            path: path.to_owned(),
            message: message.into(),
        }
    }

    pub(crate) fn invalid(path: &Path, message: impl Into<String>) -> Self {
        Self::Invalid {
            path: path.to_owned(),
            message: message.into(),
        }
    }

    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            Self::Io { path, .. }
            | Self::Parse { path, .. }
            | Self::Invalid { path, .. }
            | Self::Draw { path, .. } => path,
        }
    }
}
