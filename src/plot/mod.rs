//! PNG plots of a lake (plotters, bitmap backend, DejaVu Sans via `ab_glyph`).
//!
//! - [`map::draw_map`]: a thesis-style stiffness map of one job over the workspace (one
//!   horizontal slice of a spatial job).
//! - [`slices::draw_slices`]: a panel of z slices of one spatial job, one colour scale.
//! - [`curve::draw_curve`]: one column of the jobs table against another, one line per
//!   value of a series column.
//! - [`surface::draw_surface`]: a heat map of one column over two others.
//! - [`draw_spec_plots`]: the `[[plots]]` of a spec, drawn into `<lake>/plots/`.
//! - [`trajectory`]: κ(t), ellipse area(t), anchor angles(t) and configuration snapshots.
//!
//! Every PNG is written to a temporary name in the target folder and renamed when done.
pub mod curve;
pub mod index;
pub mod map;
mod panel;
pub mod slices;
mod spec;
pub mod surface;
pub mod trajectory;
mod util;
pub mod zgrid;

use std::path::Path;

pub use spec::{Drawn, best_job, check_plots, draw_spec_plots};

use crate::query::QueryError;

/// Errors of the plot commands; each says how to fix the problem.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// A map needs the per-pose table.
    #[error(
        "the lake {path} has no poses table, and a map plot needs the value at every pose; \
         rerun the sweep with `[output] poses = true` in its spec"
    )]
    NoPoses { path: String },
    /// The job id is not in the lake.
    #[error(
        "no job with job_id = {job} in {path}; the lake holds {count} jobs with ids {min}..={max}"
    )]
    NoSuchJob {
        job: u64,
        path: String,
        count: u64,
        min: u64,
        max: u64,
    },
    /// A map index that does not exist (or not for this robot kind).
    #[error("{0}")]
    BadIndex(String),
    /// Nothing to draw.
    #[error("{0}")]
    Empty(String),
    /// A bad `[[plots]]` entry; the field path is `plots[i].field` (i from 0).
    #[error(transparent)]
    Spec(#[from] crate::spec::FieldError),
    /// A bad argument.
    #[error("{0}")]
    Invalid(String),
    /// A query error (unknown column, bad filter, …).
    #[error(transparent)]
    Query(#[from] QueryError),
    /// A failure inside polars.
    #[error("reading the lake: {0}")]
    Polars(#[from] polars::prelude::PolarsError),
    /// Drawing or encoding the PNG failed.
    #[error("drawing {path}: {msg}")]
    Draw { path: String, msg: String },
    /// An I/O failure, with the path involved.
    #[error("{path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
}

/// Shorthand for plot results.
pub type Result<T, E = PlotError> = std::result::Result<T, E>;

/// Size of a PNG in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Size {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

impl Size {
    /// Checks the size is drawable (at least 300×200, at most 8000×8000).
    pub fn check(self) -> Result<Self> {
        if !(300..=8000).contains(&self.width) || !(200..=8000).contains(&self.height) {
            return Err(PlotError::Invalid(format!(
                "image size {}x{} is out of range: width 300..=8000, height 200..=8000 pixels",
                self.width, self.height
            )));
        }
        Ok(self)
    }
}

/// How values that share a plotted coordinate are combined.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Agg {
    /// The largest (the best layout for an area).
    #[default]
    Max,
    /// The smallest.
    Min,
    /// The mean.
    Mean,
}

impl std::str::FromStr for Agg {
    type Err = PlotError;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "max" => Ok(Agg::Max),
            "min" => Ok(Agg::Min),
            "mean" => Ok(Agg::Mean),
            o => Err(PlotError::Invalid(format!(
                "unknown aggregation `{o}`; use max, min or mean"
            ))),
        }
    }
}

impl Agg {
    /// The name used in titles.
    pub fn name(self) -> &'static str {
        match self {
            Agg::Max => "max",
            Agg::Min => "min",
            Agg::Mean => "mean",
        }
    }

    fn apply(self, v: &[f64]) -> f64 {
        match self {
            Agg::Max => v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            Agg::Min => v.iter().copied().fold(f64::INFINITY, f64::min),
            Agg::Mean => v.iter().sum::<f64>() / v.len() as f64,
        }
    }
}

/// Where plots of a spec go: `<lake>/plots/`.
pub fn plots_dir(lake_dir: &Path) -> std::path::PathBuf {
    lake_dir.join("plots")
}
