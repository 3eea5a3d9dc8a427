//! The grid of one job and its chunks, for planar and spatial jobs alike.
//!
//! A grid row is one `(iz, iy)` pair (x inner); rows are numbered `iz·ny + iy`, so z is
//! the slowest index. A planar grid has one z value. Chunks are whole rows, fixed by the
//! grid alone, so results do not depend on how chunks are spread over threads.
use super::spec::{Axis, DecimalSteps, Grid};

/// Poses per chunk (whole grid rows); the chunking depends only on the grid.
pub const CHUNK_POSES: u32 = 4096;

/// The x-y-z grid of a job: `z = z.start + iz·z.step` for `iz < z.n`, as a decimal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapGrid {
    pub xy: Grid,
    pub z: Axis,
}

impl MapGrid {
    /// A planar grid: `xy` at the single height z = 0.
    pub fn planar(xy: Grid) -> MapGrid {
        MapGrid {
            xy,
            z: Axis {
                start: 0.0,
                step: 0.0,
                n: 1,
            },
        }
    }
    /// The z values as the decimals the spec wrote; in a loop, make it once.
    pub fn zs(&self) -> DecimalSteps {
        DecimalSteps::new(self.z.start, self.z.step)
    }
    pub fn z(&self, iz: u32) -> f64 {
        self.zs().at(iz)
    }
    /// Grid rows `(iz, iy)`.
    pub fn rows(&self) -> u64 {
        self.xy.ny as u64 * self.z.n as u64
    }
    /// `(iz, iy)` of row `r`.
    pub fn row(&self, r: u64) -> (u32, u32) {
        let ny = self.xy.ny as u64;
        ((r / ny) as u32, (r % ny) as u32)
    }
    /// Poses in the grid.
    pub fn points(&self) -> u64 {
        self.rows() * self.xy.nx as u64
    }
    /// One z value: a horizontal slice (reports an area, not a volume).
    pub fn is_slice(&self) -> bool {
        self.z.n == 1
    }
    /// `ΔxΔyΔz` (NaN for a slice).
    pub fn cell_volume(&self) -> f64 {
        if self.is_slice() {
            f64::NAN
        } else {
            self.xy.dx * self.xy.dy * self.z.step
        }
    }
    /// Grid rows per chunk (whole x rows, about [`CHUNK_POSES`] poses).
    pub fn chunk_rows(&self) -> u64 {
        (CHUNK_POSES / self.xy.nx.max(1)).max(1) as u64
    }
    pub fn n_chunks(&self) -> u64 {
        self.rows().div_ceil(self.chunk_rows())
    }
    /// Grid rows of chunk `c`.
    pub fn chunk_range(&self, c: u64) -> std::ops::Range<u64> {
        let r = self.chunk_rows();
        c * r..((c + 1) * r).min(self.rows())
    }
    /// Poses of chunk `c`.
    pub fn chunk_poses(&self, c: u64) -> u64 {
        let rows = self.chunk_range(c);
        (rows.end - rows.start) * self.xy.nx as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planar_chunks_tile_the_grid() {
        let g = MapGrid::planar(Grid {
            x0: 0.0,
            dx: 1.0,
            nx: 1000,
            y0: 0.0,
            dy: 1.0,
            ny: 11,
        });
        assert_eq!(g.chunk_rows(), 4);
        assert_eq!(g.n_chunks(), 3);
        assert_eq!(g.chunk_range(2), 8..11);
        assert_eq!(g.chunk_poses(2), 3000);
        assert_eq!(g.row(9), (0, 9));
        assert!(g.is_slice() && g.cell_volume().is_nan());
        let g1 = MapGrid::planar(Grid { nx: 10000, ..g.xy });
        assert_eq!(g1.chunk_rows(), 1);
        assert_eq!(g1.n_chunks(), 11);
    }

    #[test]
    fn rows_and_chunks_tile_the_grid() {
        let g = MapGrid {
            xy: Grid {
                x0: 0.0,
                dx: 0.5,
                nx: 1000,
                y0: 0.0,
                dy: 0.5,
                ny: 3,
            },
            z: Axis {
                start: 1.0,
                step: 0.25,
                n: 5,
            },
        };
        assert_eq!(g.rows(), 15);
        assert_eq!(g.row(7), (2, 1));
        assert_eq!(g.chunk_rows(), 4);
        assert_eq!(g.n_chunks(), 4);
        assert_eq!(g.chunk_range(3), 12..15);
        assert_eq!(g.z(4), 2.0);
        assert_eq!(g.cell_volume(), 0.0625);
    }
}
