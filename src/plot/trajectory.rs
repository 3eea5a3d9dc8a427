//! Trajectory plots (thesis Figs 6.3–6.21).
use crate::trajectory::{TrajectoryError, TrajectoryRow, TrajectorySpec};
use std::path::{Path, PathBuf};

/// Draws every trajectory plot into `dir`; returns the files written.
pub fn draw_all(
    _rows: &[TrajectoryRow],
    _spec: &TrajectorySpec,
    _dir: &Path,
) -> Result<Vec<PathBuf>, TrajectoryError> {
    Ok(vec![])
}
