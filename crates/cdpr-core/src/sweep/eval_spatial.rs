//! Map evaluation of one spatial job (3t, 3r3t) over its x-y-z grid (MODEL-SPATIAL §6):
//! allocation-free pose loop, chunked by grid rows so that results do not depend on how
//! chunks are spread over threads (statistics are merged in chunk order).
//!
//! A grid row is one `(iz, iy)` pair (x inner); rows are numbered `iz·ny + iy`, so z is
//! the slowest index. A pose is in the map when its status is `feasible` (tensions within
//! bounds and K_s positive definite); the map volume is `map_count·ΔxΔyΔz`, and a grid
//! with one z value is a horizontal slice whose map area is `map_count·ΔxΔy`.
use super::eval::{CHUNK_POSES, JobStats, Stat};
use super::spec::{Analysis, Axis, Grid};
use crate::model::{
    LANES, SpatialIndices, SpatialKind, SpatialLaneKernel, SpatialLaneOut, SpatialOriented,
    SpatialPoseResult, Status,
};

/// The x-y-z grid of a spatial job: `z = z.start + iz·z.step` for `iz < z.n`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialGrid {
    pub xy: Grid,
    pub z: Axis,
}

impl SpatialGrid {
    pub fn z(&self, iz: u32) -> f64 {
        self.z.start + iz as f64 * self.z.step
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
}

/// Partial statistics of some poses of one spatial job; merged in chunk order.
#[derive(Clone, Copy, Debug, Default)]
pub struct SpatialAcc {
    pub feasible: u64,
    pub map: u64,
    pub req: u64,
    /// Directional stiffness along X, Y, Z and about X, Y, Z.
    pub k: [Stat; 6],
    pub kappa: Stat,
    pub ellipsoid: Stat,
}

/// Every statistic of a spatial jobs-table row (jobs.v2; NaN where the column is null).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialJobStats {
    /// The jobs.v1 columns: kx, ky, krz, kappa from the spatial indices; `area`,
    /// `area_req` only for a slice; the ellipse columns NaN.
    pub base: JobStats,
    pub grid_z_points: u32,
    pub cell_volume: f64,
    pub volume: f64,
    pub volume_req: f64,
    pub max_kz: f64,
    pub mean_kz: f64,
    pub min_kz: f64,
    pub max_krx: f64,
    pub mean_krx: f64,
    pub min_krx: f64,
    pub max_kry: f64,
    pub mean_kry: f64,
    pub min_kry: f64,
    pub max_ellipsoid_volume: f64,
    pub mean_ellipsoid_volume: f64,
}

impl SpatialAcc {
    pub fn merge(&mut self, o: &SpatialAcc) {
        self.feasible += o.feasible;
        self.map += o.map;
        self.req += o.req;
        for (a, b) in self.k.iter_mut().zip(&o.k) {
            a.merge(b);
        }
        self.kappa.merge(&o.kappa);
        self.ellipsoid.merge(&o.ellipsoid);
    }

    /// Adds one pose of status `st` and indices `i` (read only when in the map).
    #[inline]
    pub fn add_pose(&mut self, analysis: &Analysis, t3: bool, st: Status, i: &SpatialIndices) {
        if st.has_tensions() {
            self.feasible += 1;
        }
        if st != Status::Feasible {
            return;
        }
        self.map += 1;
        let dirs = if t3 { 3 } else { 6 };
        for j in 0..dirs {
            self.k[j].add(i.k_dir[j]);
        }
        self.kappa.add(i.kappa);
        self.ellipsoid.add(i.ellipsoid_volume);
        let a = analysis;
        let mins = [
            a.min_kx, a.min_ky, a.min_kz, a.min_krx, a.min_kry, a.min_krz,
        ];
        if mins
            .iter()
            .zip(&i.k_dir)
            .all(|(m, k)| m.is_none_or(|m| *k >= m))
        {
            self.req += 1;
        }
    }

    /// The jobs-table statistics of a whole grid.
    pub fn finish(&self, grid: &SpatialGrid, kind: SpatialKind) -> SpatialJobStats {
        let t3 = kind == SpatialKind::T3;
        let rot = |v: f64| if t3 { f64::NAN } else { v };
        let cell_area = grid.xy.cell_area();
        let slice = grid.is_slice();
        let area = |n: u64| {
            if slice {
                n as f64 * cell_area
            } else {
                f64::NAN
            }
        };
        let cell_volume = grid.cell_volume();
        let [kx, ky, kz, krx, kry, krz] = self.k;
        SpatialJobStats {
            base: JobStats {
                grid_points: grid.points(),
                cell_area,
                feasible_count: self.feasible,
                map_count: self.map,
                req_count: self.req,
                area: area(self.map),
                area_req: area(self.req),
                max_kx: kx.max(),
                mean_kx: kx.mean(),
                min_kx: kx.min(),
                max_ky: ky.max(),
                mean_ky: ky.mean(),
                min_ky: ky.min(),
                max_krz: rot(krz.max()),
                mean_krz: rot(krz.mean()),
                min_krz: rot(krz.min()),
                max_kappa: self.kappa.max(),
                mean_kappa: self.kappa.mean(),
                min_kappa: self.kappa.min(),
                max_ellipse_area: f64::NAN,
                mean_ellipse_area: f64::NAN,
            },
            grid_z_points: grid.z.n,
            cell_volume,
            volume: self.map as f64 * cell_volume,
            volume_req: self.req as f64 * cell_volume,
            max_kz: kz.max(),
            mean_kz: kz.mean(),
            min_kz: kz.min(),
            max_krx: rot(krx.max()),
            mean_krx: rot(krx.mean()),
            min_krx: rot(krx.min()),
            max_kry: rot(kry.max()),
            mean_kry: rot(kry.mean()),
            min_kry: rot(kry.min()),
            max_ellipsoid_volume: self.ellipsoid.max(),
            mean_ellipsoid_volume: self.ellipsoid.mean(),
        }
    }
}

/// Axis names of the rows and columns of K and C: `[δp, δθ]`.
pub const AXES: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];
/// The K (and C) entries poses.v1 already has, in its order: xx, xy, xrz, yy, yrz, rzrz.
pub const KC_V1: [(usize, usize); 6] = [(0, 0), (0, 1), (0, 5), (1, 1), (1, 5), (5, 5)];

const fn kc_rest() -> [(usize, usize); 30] {
    let mut out = [(0, 0); 30];
    let (mut r, mut k) = (0, 0);
    while r < 6 {
        let mut c = 0;
        while c < 6 {
            let mut in_v1 = false;
            let mut j = 0;
            while j < 6 {
                if KC_V1[j].0 == r && KC_V1[j].1 == c {
                    in_v1 = true;
                }
                j += 1;
            }
            if !in_v1 {
                out[k] = (r, c);
                k += 1;
            }
            c += 1;
        }
        r += 1;
    }
    out
}

/// The other 30 entries of K (and C), row-major, appended by poses.v2.
pub const KC_REST: [(usize, usize); 30] = kc_rest();

/// Value columns of [`SpatialPoseRows`]: poses.v1's 22, then kz, krx, kry, ke_z,
/// ellipsoid_volume, energy_z, energy_rx, energy_ry (8), then [`KC_REST`] of K and of C (60).
pub const SPATIAL_POSE_VALUES: usize = 22 + 8 + 60;
/// Index of the first poses.v2-only value column.
pub const V2_VALUES_FROM: usize = 22;

/// The value columns of one pose (NaN = null): everything null without feasible
/// tensions, rotational entries null for 3t.
#[inline]
pub fn pose_values(t3: bool, r: &SpatialPoseResult) -> [f64; SPATIAL_POSE_VALUES] {
    let mut v = [f64::NAN; SPATIAL_POSE_VALUES];
    if !r.status.has_tensions() {
        return v;
    }
    let i = &r.idx;
    let rot = |v: f64| if t3 { f64::NAN } else { v };
    let entry = |m: &nalgebra::Matrix6<f64>, (a, b): (usize, usize)| {
        if t3 && (a >= 3 || b >= 3) {
            f64::NAN
        } else {
            m[(a, b)]
        }
    };
    let head = [
        i.k_dir[0],
        i.k_dir[1],
        rot(i.k_dir[5]),
        i.k_e[0],
        i.k_e[1],
        i.kappa,
        f64::NAN,
        i.energy[0],
        i.energy[1],
        rot(i.energy[5]),
    ];
    v[..10].copy_from_slice(&head);
    for (j, &e) in KC_V1.iter().enumerate() {
        v[10 + j] = entry(&r.k, e);
        v[16 + j] = entry(&r.c, e);
    }
    let tail = [
        i.k_dir[2],
        rot(i.k_dir[3]),
        rot(i.k_dir[4]),
        i.k_e[2],
        i.ellipsoid_volume,
        i.energy[2],
        rot(i.energy[3]),
        rot(i.energy[4]),
    ];
    v[22..30].copy_from_slice(&tail);
    for (j, &e) in KC_REST.iter().enumerate() {
        v[30 + j] = entry(&r.k, e);
        v[60 + j] = entry(&r.c, e);
    }
    v
}

/// Per-pose output rows of a spatial job in column form (poses.v2); NaN means null.
#[derive(Clone, Debug, Default)]
pub struct SpatialPoseRows {
    /// Job id stamped on rows pushed from now on.
    pub job: u64,
    pub n_cables: usize,
    pub job_id: Vec<u64>,
    pub ix: Vec<u32>,
    pub iy: Vec<u32>,
    pub iz: Vec<u32>,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
    pub status: Vec<Status>,
    /// See [`SPATIAL_POSE_VALUES`]. Only `push` writes them (it keeps `n_valid` in step).
    pub(crate) vals: Vec<Vec<f64>>,
    /// Non-NaN values of each column of `vals` (see [`super::eval::PoseRows`]'s).
    pub(crate) n_valid: Vec<usize>,
    /// `n_cables` tensions per row.
    pub tau: Vec<f64>,
    pub tau_valid: Vec<bool>,
}

impl SpatialPoseRows {
    /// Empty rows for a robot with `n_cables` cables, with room for `cap` poses.
    pub fn with_capacity(n_cables: usize, cap: usize) -> SpatialPoseRows {
        SpatialPoseRows {
            job: 0,
            n_cables,
            job_id: Vec::with_capacity(cap),
            ix: Vec::with_capacity(cap),
            iy: Vec::with_capacity(cap),
            iz: Vec::with_capacity(cap),
            x: Vec::with_capacity(cap),
            y: Vec::with_capacity(cap),
            z: Vec::with_capacity(cap),
            status: Vec::with_capacity(cap),
            vals: (0..SPATIAL_POSE_VALUES)
                .map(|_| Vec::with_capacity(cap))
                .collect(),
            n_valid: vec![0; SPATIAL_POSE_VALUES],
            tau: Vec::with_capacity(cap * n_cables),
            tau_valid: Vec::with_capacity(cap),
        }
    }
    pub fn len(&self) -> usize {
        self.job_id.len()
    }
    pub fn is_empty(&self) -> bool {
        self.job_id.is_empty()
    }
    #[inline]
    pub fn push(&mut self, idx: [u32; 3], p: [f64; 3], t3: bool, r: &SpatialPoseResult) {
        self.job_id.push(self.job);
        self.ix.push(idx[0]);
        self.iy.push(idx[1]);
        self.iz.push(idx[2]);
        self.x.push(p[0]);
        self.y.push(p[1]);
        self.z.push(p[2]);
        self.status.push(r.status);
        let vals = self.vals.iter_mut().zip(&mut self.n_valid);
        for ((col, n), x) in vals.zip(pose_values(t3, r)) {
            col.push(x);
            *n += !x.is_nan() as usize;
        }
        let ok = r.status.has_tensions();
        for k in 0..self.n_cables {
            self.tau.push(if ok { r.tau[k] } else { f64::NAN });
        }
        self.tau_valid.push(ok);
    }
    /// Rows (status singular) for every pose of `rows` of a job whose robot could not be
    /// built.
    pub fn push_degenerate(&mut self, grid: &SpatialGrid, rows: std::ops::Range<u64>) {
        let r = SpatialPoseResult {
            status: Status::Singular,
            ..Default::default()
        };
        for row in rows {
            let (iz, iy) = grid.row(row);
            for ix in 0..grid.xy.nx {
                let p = [grid.xy.x(ix), grid.xy.y(iy), grid.z(iz)];
                self.push([ix, iy, iz], p, true, &r);
            }
        }
    }
}

/// Evaluates grid rows `rows` (see [`SpatialGrid::row`]) of one oriented robot; pushes
/// pose rows if asked. Allocation-free apart from pushing into `poses`.
///
/// Robots in the spatial lane case (see [`SpatialLaneKernel`]: 3T on four cables) go
/// [`LANES`] poses of a row at a time through the lane kernel, the rest pose by pose
/// through the scalar kernel; both give the same bits per pose and poses are accumulated
/// in the same order, so the statistics and pose rows do not depend on which kernel ran.
pub fn evaluate_rows_spatial(
    or: &SpatialOriented,
    grid: &SpatialGrid,
    analysis: &Analysis,
    rows: std::ops::Range<u64>,
    scratch: &mut SpatialPoseResult,
    mut poses: Option<&mut SpatialPoseRows>,
) -> SpatialAcc {
    let t3 = or.robot().kind() == SpatialKind::T3;
    let opts = &analysis.options;
    let mut acc = SpatialAcc::default();
    if let Some(lk) = SpatialLaneKernel::new(or, opts) {
        let mut lo = SpatialLaneOut::default();
        let nx = grid.xy.nx;
        for row in rows {
            let (iz, iy) = grid.row(row);
            let (y, z) = (grid.xy.y(iy), grid.z(iz));
            for ix0 in (0..nx).step_by(LANES) {
                // The last group of a row repeats its last pose in the unused lanes.
                let used = (nx - ix0).min(LANES as u32) as usize;
                let xs: [f64; LANES] =
                    std::array::from_fn(|l| grid.xy.x(ix0 + l.min(used - 1) as u32));
                lk.evaluate(xs, y, z, &mut lo);
                for (l, &x) in xs.iter().enumerate().take(used) {
                    acc.add_pose(analysis, t3, lo.status[l], &lo.indices(l));
                    if let Some(p) = poses.as_deref_mut() {
                        lo.pose(l, scratch);
                        p.push([ix0 + l as u32, iy, iz], [x, y, z], t3, scratch);
                    }
                }
            }
        }
        return acc;
    }
    for row in rows {
        let (iz, iy) = grid.row(row);
        let (y, z) = (grid.xy.y(iy), grid.z(iz));
        for ix in 0..grid.xy.nx {
            let x = grid.xy.x(ix);
            or.evaluate(x, y, z, opts, scratch);
            acc.add_pose(analysis, t3, scratch.status, &scratch.idx);
            if let Some(p) = poses.as_deref_mut() {
                p.push([ix, iy, iz], [x, y, z], t3, scratch);
            }
        }
    }
    acc
}

/// The jobs-table statistics of one oriented spatial robot over `grid`, sequential, in
/// chunk order: bit-identical to what `cdpr sweep` writes for the same job.
pub fn evaluate_map_spatial(
    or: &SpatialOriented,
    grid: &SpatialGrid,
    analysis: &Analysis,
    scratch: &mut SpatialPoseResult,
    mut poses: Option<&mut SpatialPoseRows>,
) -> SpatialJobStats {
    let mut acc = SpatialAcc::default();
    for c in 0..grid.n_chunks() {
        let part = evaluate_rows_spatial(
            or,
            grid,
            analysis,
            grid.chunk_range(c),
            scratch,
            poses.as_deref_mut(),
        );
        acc.merge(&part);
    }
    acc.finish(grid, or.robot().kind())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lake::TableSchema;

    /// The value columns line up with poses.v2's column names.
    #[test]
    fn value_columns_follow_the_schema() {
        let s = TableSchema::poses_v2();
        let names: Vec<&str> = s.columns.iter().map(|c| c.name.as_str()).collect();
        let kx = names.iter().position(|n| *n == "kx").unwrap();
        assert_eq!(names[kx + 21], "c_rzrz");
        assert_eq!(names[kx + 22], "tau");
        assert_eq!(names[kx + 23], "iz");
        assert_eq!(names[kx + 24], "z");
        assert_eq!(names[kx + 25], "kz");
        assert_eq!(names[kx + 32], "energy_ry");
        for (j, (a, b)) in KC_REST.iter().enumerate() {
            assert_eq!(names[kx + 33 + j], format!("k_{}{}", AXES[*a], AXES[*b]));
            assert_eq!(names[kx + 63 + j], format!("c_{}{}", AXES[*a], AXES[*b]));
        }
        assert_eq!(names.len(), kx + 93);
        for (j, (a, b)) in KC_V1.iter().enumerate() {
            assert_eq!(names[kx + 10 + j], format!("k_{}{}", AXES[*a], AXES[*b]));
        }
    }

    /// The pose-by-pose scalar loop the lane path must reproduce.
    fn scalar_rows(
        or: &SpatialOriented,
        grid: &SpatialGrid,
        analysis: &Analysis,
        poses: &mut SpatialPoseRows,
    ) -> SpatialAcc {
        let t3 = or.robot().kind() == SpatialKind::T3;
        let mut acc = SpatialAcc::default();
        let mut r = SpatialPoseResult::default();
        for row in 0..grid.rows() {
            let (iz, iy) = grid.row(row);
            let (y, z) = (grid.xy.y(iy), grid.z(iz));
            for ix in 0..grid.xy.nx {
                let x = grid.xy.x(ix);
                or.evaluate(x, y, z, &analysis.options, &mut r);
                acc.add_pose(analysis, t3, r.status, &r.idx);
                poses.push([ix, iy, iz], [x, y, z], t3, &r);
            }
        }
        acc
    }

    /// Through the lane kernel (13 poses a row: not a multiple of LANES), the statistics
    /// and every pose row equal the scalar pose loop's bit for bit; a jammed robot (no lane
    /// kernel) too.
    #[test]
    fn lane_path_equals_the_scalar_pose_loop() {
        use crate::model::{Cable, Failure, SpatialCableDef, SpatialRobot, SpatialRobotDef};
        let top = [
            [-2.0, -1.5, 3.0],
            [2.0, -1.5, 3.0],
            [2.0, 1.5, 3.0],
            [-2.0, 1.5, 3.0],
        ];
        let crane = SpatialRobot::new(&SpatialRobotDef {
            kind: SpatialKind::T3,
            cables: top
                .iter()
                .map(|a| SpatialCableDef {
                    anchor: *a,
                    attach: [0.0; 3],
                    cable: Cable::thesis(),
                })
                .collect(),
            mass: 10.0,
            g: 9.81,
            wrench: [3.0, -2.0, 0.0, 0.0, 0.0, 0.0],
        })
        .unwrap();
        let jam = Failure::Motor {
            cable: 2,
            length: 3.4,
        };
        // x = -2.4 + 0.4 i reaches outside; z = 3 is the anchors' plane (singular).
        let grid = SpatialGrid {
            xy: Grid {
                x0: -2.4,
                dx: 0.4,
                nx: 13,
                y0: -1.5,
                dy: 0.75,
                ny: 5,
            },
            z: Axis {
                start: 0.0,
                step: 1.0,
                n: 4,
            },
        };
        let analysis = Analysis {
            options: Default::default(),
            min_kx: Some(2.0e4),
            min_ky: None,
            min_krz: None,
            min_kz: Some(1.0e4),
            min_krx: None,
            min_kry: None,
        };
        for (name, r, lanes) in [
            ("crane", crane, true),
            ("jammed", crane.with_failure(jam).unwrap(), false),
        ] {
            let or = r.at_rpy(0.0, 0.0, 0.0);
            assert_eq!(
                SpatialLaneKernel::new(&or, &analysis.options).is_some(),
                lanes,
                "{name}"
            );
            let mut want_rows = SpatialPoseRows::with_capacity(4, 0);
            let want = scalar_rows(&or, &grid, &analysis, &mut want_rows);
            let mut got_rows = SpatialPoseRows::with_capacity(4, 0);
            let mut scratch = SpatialPoseResult::default();
            let mut got = SpatialAcc::default();
            for c in 0..grid.n_chunks() {
                let rows = grid.chunk_range(c);
                let part = evaluate_rows_spatial(
                    &or,
                    &grid,
                    &analysis,
                    rows,
                    &mut scratch,
                    Some(&mut got_rows),
                );
                got.merge(&part);
            }
            // Debug output prints every f64 exactly (round trip), so equal text = equal bits.
            assert_eq!(
                format!("{got:?}"),
                format!("{want:?}"),
                "{name}: statistics"
            );
            assert_eq!(
                format!("{got_rows:?}"),
                format!("{want_rows:?}"),
                "{name}: pose rows"
            );
            let enough = if lanes { 50 } else { 5 };
            assert!(want.map > enough && want.req > 0, "{name}: {want:?}");
            assert!(!lanes || want.req < want.map, "{name}: {want:?}");
            let singular = want_rows.status.iter().filter(|s| **s == Status::Singular);
            assert!(singular.count() > 0, "{name}: no singular pose");
            let statistics_only =
                evaluate_rows_spatial(&or, &grid, &analysis, 0..grid.rows(), &mut scratch, None);
            assert_eq!(
                format!("{statistics_only:?}"),
                format!("{want:?}"),
                "{name}"
            );
        }
    }

    #[test]
    fn rows_and_chunks_tile_the_grid() {
        let g = SpatialGrid {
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
