//! Map evaluation of one job over its grid: allocation-free, chunked so that results do not
//! depend on how chunks are spread over threads.
use super::spec::{Analysis, Grid};
use crate::model::{
    Indices, Kind, LANES, LaneKernel, LaneOut, Oriented, PoseResult, Robot, Status,
};

/// Poses per chunk (whole grid rows); the chunking depends only on the grid.
pub const CHUNK_POSES: u32 = 4096;

/// Per-thread scratch of the pose loop.
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    pub pose: PoseResult,
    pub lanes: LaneOut,
}

/// Running min / max / sum of one index over map poses.
#[derive(Clone, Copy, Debug)]
pub struct Stat {
    pub min: f64,
    pub max: f64,
    pub sum: f64,
    pub n: u64,
}

impl Default for Stat {
    fn default() -> Self {
        Stat {
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            sum: 0.0,
            n: 0,
        }
    }
}

impl Stat {
    #[inline]
    pub(crate) fn add(&mut self, v: f64) {
        if v.is_finite() {
            self.min = self.min.min(v);
            self.max = self.max.max(v);
            self.sum += v;
            self.n += 1;
        }
    }
    pub(crate) fn merge(&mut self, o: &Stat) {
        self.min = self.min.min(o.min);
        self.max = self.max.max(o.max);
        self.sum += o.sum;
        self.n += o.n;
    }
    pub(crate) fn min(&self) -> f64 {
        if self.n > 0 { self.min } else { f64::NAN }
    }
    pub(crate) fn max(&self) -> f64 {
        if self.n > 0 { self.max } else { f64::NAN }
    }
    pub(crate) fn mean(&self) -> f64 {
        if self.n > 0 {
            self.sum / self.n as f64
        } else {
            f64::NAN
        }
    }
}

/// Partial statistics of some poses of one job; merged in chunk order.
#[derive(Clone, Copy, Debug, Default)]
pub struct Acc {
    pub feasible: u64,
    pub map: u64,
    pub req: u64,
    pub kx: Stat,
    pub ky: Stat,
    pub krz: Stat,
    pub kappa: Stat,
    pub ellipse: Stat,
}

impl Acc {
    pub fn merge(&mut self, o: &Acc) {
        self.feasible += o.feasible;
        self.map += o.map;
        self.req += o.req;
        self.kx.merge(&o.kx);
        self.ky.merge(&o.ky);
        self.krz.merge(&o.krz);
        self.kappa.merge(&o.kappa);
        self.ellipse.merge(&o.ellipse);
    }
    /// The jobs-table statistics of a whole grid.
    pub fn finish(&self, grid: &Grid, kind: Kind) -> JobStats {
        let cell = grid.cell_area();
        let rz = |v: f64| if kind == Kind::T2 { f64::NAN } else { v };
        JobStats {
            grid_points: grid.points(),
            cell_area: cell,
            feasible_count: self.feasible,
            map_count: self.map,
            req_count: self.req,
            area: self.map as f64 * cell,
            area_req: self.req as f64 * cell,
            max_kx: self.kx.max(),
            mean_kx: self.kx.mean(),
            min_kx: self.kx.min(),
            max_ky: self.ky.max(),
            mean_ky: self.ky.mean(),
            min_ky: self.ky.min(),
            max_krz: rz(self.krz.max()),
            mean_krz: rz(self.krz.mean()),
            min_krz: rz(self.krz.min()),
            max_kappa: self.kappa.max(),
            mean_kappa: self.kappa.mean(),
            min_kappa: self.kappa.min(),
            max_ellipse_area: self.ellipse.max(),
            mean_ellipse_area: self.ellipse.mean(),
        }
    }
}

/// Every statistic of a jobs-table row (NaN where the column is null).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JobStats {
    pub grid_points: u64,
    pub cell_area: f64,
    /// Poses with feasible tensions (positive definite or not).
    pub feasible_count: u64,
    /// Poses in the map: feasible and K positive definite.
    pub map_count: u64,
    /// Map poses that also meet the minimum stiffness.
    pub req_count: u64,
    pub area: f64,
    pub area_req: f64,
    pub max_kx: f64,
    pub mean_kx: f64,
    pub min_kx: f64,
    pub max_ky: f64,
    pub mean_ky: f64,
    pub min_ky: f64,
    pub max_krz: f64,
    pub mean_krz: f64,
    pub min_krz: f64,
    pub max_kappa: f64,
    pub mean_kappa: f64,
    pub min_kappa: f64,
    pub max_ellipse_area: f64,
    pub mean_ellipse_area: f64,
}

/// Number of value columns of [`PoseRows`]: kx … energy_rz (10), K (6), C (6).
pub const POSE_VALUES: usize = 22;

/// Per-pose output rows in column form (poses.v1 order); NaN means null.
#[derive(Clone, Debug, Default)]
pub struct PoseRows {
    /// Job id stamped on rows pushed from now on.
    pub job: u64,
    pub n_cables: usize,
    pub job_id: Vec<u64>,
    pub ix: Vec<u32>,
    pub iy: Vec<u32>,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub status: Vec<Status>,
    /// kx, ky, krz, ke_x, ke_y, kappa, ellipse_area, energy_x, energy_y, energy_rz,
    /// k_xx, k_xy, k_xrz, k_yy, k_yrz, k_rzrz, c_xx, c_xy, c_xrz, c_yy, c_yrz, c_rzrz.
    /// Only the push methods write them (they keep `n_valid` in step).
    pub(crate) vals: [Vec<f64>; POSE_VALUES],
    /// Non-NaN values of each column of `vals`: lets [`poses_batch`] reuse one validity
    /// bitmap (`tau_valid`) for every column whose count equals the feasible rows', and
    /// an all-null one for columns without a value, instead of scanning each column.
    ///
    /// [`poses_batch`]: super::tables::poses_batch
    pub(crate) n_valid: [usize; POSE_VALUES],
    /// `n_cables` tensions per row.
    pub tau: Vec<f64>,
    /// Whether the row's tau list is present (tensions feasible).
    pub tau_valid: Vec<bool>,
}

impl PoseRows {
    /// Empty rows for a robot with `n_cables` cables, with room for `cap` poses.
    pub fn with_capacity(n_cables: usize, cap: usize) -> PoseRows {
        PoseRows {
            job: 0,
            n_cables,
            job_id: Vec::with_capacity(cap),
            ix: Vec::with_capacity(cap),
            iy: Vec::with_capacity(cap),
            x: Vec::with_capacity(cap),
            y: Vec::with_capacity(cap),
            status: Vec::with_capacity(cap),
            vals: std::array::from_fn(|_| Vec::with_capacity(cap)),
            n_valid: [0; POSE_VALUES],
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
    fn push(&mut self, ix: u32, iy: u32, x: f64, y: f64, kind: Kind, r: &PoseResult) {
        self.job_id.push(self.job);
        self.ix.push(ix);
        self.iy.push(iy);
        self.x.push(x);
        self.y.push(y);
        self.status.push(r.status);
        let ok = r.status.has_tensions();
        let t2 = kind == Kind::T2;
        let i = &r.idx;
        let nan = f64::NAN;
        let rz = |v: f64| if t2 || !ok { nan } else { v };
        let tr = |v: f64| if ok { v } else { nan };
        let v = [
            tr(i.kx),
            tr(i.ky),
            rz(i.krz),
            tr(i.ke_x),
            tr(i.ke_y),
            tr(i.kappa),
            tr(i.ellipse_area),
            tr(i.energy_x),
            tr(i.energy_y),
            rz(i.energy_rz),
            tr(r.k[(0, 0)]),
            tr(r.k[(0, 1)]),
            rz(r.k[(0, 2)]),
            tr(r.k[(1, 1)]),
            rz(r.k[(1, 2)]),
            rz(r.k[(2, 2)]),
            tr(r.c[(0, 0)]),
            tr(r.c[(0, 1)]),
            rz(r.c[(0, 2)]),
            tr(r.c[(1, 1)]),
            rz(r.c[(1, 2)]),
            rz(r.c[(2, 2)]),
        ];
        for ((col, n), x) in self.vals.iter_mut().zip(&mut self.n_valid).zip(v) {
            col.push(x);
            *n += !x.is_nan() as usize;
        }
        for k in 0..self.n_cables {
            self.tau.push(if ok { r.tau[k] } else { nan });
        }
        self.tau_valid.push(ok);
    }
    /// The first `used` lanes of `lo` (grid poses `ix0 ..` of row `iy`, at `xs`, `y`) as
    /// rows, column by column: the same values as [`LaneOut::pose`] then `push` per lane.
    #[inline]
    fn push_lanes(
        &mut self,
        (ix0, iy): (u32, u32),
        (xs, y): (&[f64; LANES], f64),
        t2: bool,
        lo: &LaneOut,
        used: usize,
    ) {
        // A full group copies fixed-size arrays (no length-dependent memcpy calls).
        #[inline(always)]
        fn put<T: Copy>(col: &mut Vec<T>, w: &[T; LANES], used: usize) {
            if used == LANES {
                col.extend(*w);
            } else {
                col.extend_from_slice(&w[..used]);
            }
        }
        put(&mut self.job_id, &[self.job; LANES], used);
        put(&mut self.ix, &std::array::from_fn(|l| ix0 + l as u32), used);
        put(&mut self.iy, &[iy; LANES], used);
        put(&mut self.x, xs, used);
        put(&mut self.y, &[y; LANES], used);
        put(&mut self.status, &lo.status, used);
        // Lanes past `used` count as rows without tensions: NaN, not counted.
        let ok: [bool; LANES] = std::array::from_fn(|l| l < used && lo.status[l].has_tensions());
        if ok == [false; LANES] {
            // Most groups of a map lie outside the workspace: NaN everywhere, nothing read.
            let nan = [f64::NAN; LANES];
            for col in &mut self.vals {
                put(col, &nan, used);
            }
            let nc = self.n_cables;
            self.tau.extend(std::iter::repeat_n(f64::NAN, used * nc));
            put(&mut self.tau_valid, &ok, used);
            return;
        }
        let i = &lo.idx;
        // poses.v1 value order; `true` marks the rotational columns (null for 2T).
        let indices: [(&[f64; LANES], bool); 10] = [
            (&i.kx, false),
            (&i.ky, false),
            (&i.krz, true),
            (&i.ke_x, false),
            (&i.ke_y, false),
            (&i.kappa, false),
            (&i.ellipse_area, false),
            (&i.energy_x, false),
            (&i.energy_y, false),
            (&i.energy_rz, true),
        ];
        // K's, then C's upper triangle: xx, xy, xrz, yy, yrz, rzrz.
        const ROT: [bool; 6] = [false, false, true, false, true, true];
        let entries = lo.k.iter().chain(&lo.c).zip(ROT.iter().cycle());
        let src = indices.into_iter().chain(entries.map(|(v, &r)| (v, r)));
        // Bit masks (not branches) so that the lanes stay in vector registers.
        let nan = f64::NAN.to_bits();
        let keep: [u64; LANES] = std::array::from_fn(|l| 0u64.wrapping_sub(ok[l] as u64));
        let keep_rot = if t2 { [0; LANES] } else { keep };
        for ((col, n), (v, rot)) in self.vals.iter_mut().zip(&mut self.n_valid).zip(src) {
            let m = if rot { &keep_rot } else { &keep };
            let w: [f64; LANES] =
                std::array::from_fn(|l| f64::from_bits((v[l].to_bits() & m[l]) | (nan & !m[l])));
            *n += w.iter().filter(|x| !x.is_nan()).count();
            put(col, &w, used);
        }
        let nc = self.n_cables;
        self.tau.reserve(used * nc);
        for (l, &ok) in ok.iter().enumerate().take(used) {
            for t in &lo.tau[..nc] {
                self.tau.push(if ok { t[l] } else { f64::NAN });
            }
        }
        put(&mut self.tau_valid, &ok, used);
    }
    /// Rows for every pose of a job whose robot could not be built (status singular).
    pub fn push_degenerate(&mut self, grid: &Grid, rows: std::ops::Range<u32>) {
        let r = PoseResult {
            status: Status::Singular,
            ..Default::default()
        };
        for iy in rows {
            for ix in 0..grid.nx {
                self.push(ix, iy, grid.x(ix), grid.y(iy), Kind::T2, &r);
            }
        }
    }
}

/// Grid rows per chunk.
pub fn chunk_rows(grid: &Grid) -> u32 {
    (CHUNK_POSES / grid.nx.max(1)).max(1)
}

/// Number of chunks of a grid.
pub fn n_chunks(grid: &Grid) -> u32 {
    grid.ny.div_ceil(chunk_rows(grid))
}

/// Grid rows of chunk `c`.
pub fn chunk_range(grid: &Grid, c: u32) -> std::ops::Range<u32> {
    let r = chunk_rows(grid);
    c * r..((c + 1) * r).min(grid.ny)
}

impl Acc {
    /// Adds one pose of status `st` and indices `i` (read only when feasible).
    #[inline]
    fn add_pose(&mut self, analysis: &Analysis, t2: bool, st: Status, i: &Indices) {
        if st.has_tensions() {
            self.feasible += 1;
        }
        if st == Status::Feasible {
            self.map += 1;
            self.kx.add(i.kx);
            self.ky.add(i.ky);
            if !t2 {
                self.krz.add(i.krz);
            }
            self.kappa.add(i.kappa);
            self.ellipse.add(i.ellipse_area);
            let meets = analysis.min_kx.is_none_or(|m| i.kx >= m)
                && analysis.min_ky.is_none_or(|m| i.ky >= m)
                && analysis.min_krz.is_none_or(|m| i.krz >= m);
            if meets {
                self.req += 1;
            }
        }
    }
}

/// Evaluates rows `rows` of the grid (y outer, x inner); pushes pose rows if asked.
///
/// Robots in the lane case (see [`LaneKernel`]) go [`LANES`] poses at a time through the
/// lane kernel (of a row when pose rows are pushed, across row ends otherwise, see
/// [`lane_stats`]), the rest pose by pose through the scalar kernel; both give the same
/// bits per pose, and poses are accumulated in the same order, so the statistics do not
/// depend on which kernel ran.
pub fn evaluate_rows(
    or: &Oriented,
    grid: &Grid,
    analysis: &Analysis,
    rows: std::ops::Range<u32>,
    scratch: &mut Scratch,
    mut poses: Option<&mut PoseRows>,
) -> Acc {
    let kind = or.robot().kind();
    let mut acc = Acc::default();
    let opts = &analysis.options;
    let t2 = kind == Kind::T2;
    let Some(lk) = LaneKernel::new(or, opts) else {
        for iy in rows {
            let y = grid.y(iy);
            for ix in 0..grid.nx {
                let x = grid.x(ix);
                let r = &mut scratch.pose;
                or.evaluate(x, y, opts, r);
                acc.add_pose(analysis, t2, r.status, &r.idx);
                if let Some(p) = poses.as_deref_mut() {
                    p.push(ix, iy, x, y, kind, r);
                }
            }
        }
        return acc;
    };
    let lo = &mut scratch.lanes;
    let Some(p) = poses else {
        return lane_stats(&lk, grid, analysis, rows, t2, lo);
    };
    for iy in rows {
        let y = grid.y(iy);
        for ix0 in (0..grid.nx).step_by(LANES) {
            // The last group of a row repeats its last pose in the unused lanes.
            let used = (grid.nx - ix0).min(LANES as u32) as usize;
            let xs: [f64; LANES] = std::array::from_fn(|l| grid.x(ix0 + l.min(used - 1) as u32));
            lk.evaluate(xs, y, lo);
            for l in 0..used {
                acc.add_pose(analysis, t2, lo.status[l], &lo.idx.get(l));
            }
            p.push_lanes((ix0, iy), (&xs, y), t2, lo, used);
        }
    }
    acc
}

/// The statistics of rows `rows` through the lane kernel, the chunk's poses taken in
/// row-major order [`LANES`] at a time with lanes spanning row ends: a 5 × 5 grid takes 7
/// lane groups, not 10 (row by row, 5 poses fill 8 lanes). Poses are accumulated in the
/// same order as row by row, so the statistics are the same bits.
fn lane_stats(
    lk: &LaneKernel,
    grid: &Grid,
    analysis: &Analysis,
    rows: std::ops::Range<u32>,
    t2: bool,
    lo: &mut LaneOut,
) -> Acc {
    let mut acc = Acc::default();
    let mut left = rows.len() * grid.nx as usize;
    let (mut ix, mut iy) = (0, rows.start);
    while left > 0 {
        let used = left.min(LANES);
        let (mut xs, mut ys) = ([0.0; LANES], [0.0; LANES]);
        for l in 0..LANES {
            if l < used {
                xs[l] = grid.x(ix);
                ys[l] = grid.y(iy);
                ix += 1;
                if ix == grid.nx {
                    (ix, iy) = (0, iy + 1);
                }
            } else {
                // The last group of the chunk repeats its last pose in the unused lanes.
                (xs[l], ys[l]) = (xs[used - 1], ys[used - 1]);
            }
        }
        lk.evaluate_xy(xs, ys, lo);
        for l in 0..used {
            acc.add_pose(analysis, t2, lo.status[l], &lo.idx.get(l));
        }
        left -= used;
    }
    acc
}

/// The jobs-table statistics of `robot` at orientation `phi_rad` over `grid`. Sequential and
/// allocation-free (apart from pushing into `poses`, whose `job` field stamps the rows);
/// bit-identical to what `cdpr sweep` writes for the same job.
pub fn evaluate_map(
    robot: &Robot,
    phi_rad: f64,
    grid: &Grid,
    analysis: &Analysis,
    scratch: &mut Scratch,
    mut poses: Option<&mut PoseRows>,
) -> JobStats {
    let or = robot.at_phi(phi_rad);
    let mut acc = Acc::default();
    for c in 0..n_chunks(grid) {
        let part = evaluate_rows(
            &or,
            grid,
            analysis,
            chunk_range(grid, c),
            scratch,
            poses.as_deref_mut(),
        );
        acc.merge(&part);
    }
    acc.finish(grid, robot.kind())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_tile_the_grid() {
        let g = Grid {
            x0: 0.0,
            dx: 1.0,
            nx: 1000,
            y0: 0.0,
            dy: 1.0,
            ny: 11,
        };
        assert_eq!(chunk_rows(&g), 4);
        assert_eq!(n_chunks(&g), 3);
        assert_eq!(chunk_range(&g, 2), 8..11);
        let g1 = Grid { nx: 10000, ..g };
        assert_eq!(chunk_rows(&g1), 1);
        assert_eq!(n_chunks(&g1), 11);
    }

    use crate::model::{Cable, CableDef, Failure, RobotDef};

    /// The scalar kernel pose by pose over the same chunks, in the same order.
    fn scalar_map(
        robot: &Robot,
        phi: f64,
        grid: &Grid,
        analysis: &Analysis,
        poses: &mut PoseRows,
    ) -> JobStats {
        let or = robot.at_phi(phi);
        let t2 = robot.kind() == Kind::T2;
        let mut acc = Acc::default();
        let mut r = PoseResult::default();
        for c in 0..n_chunks(grid) {
            let mut part = Acc::default();
            for iy in chunk_range(grid, c) {
                for ix in 0..grid.nx {
                    let (x, y) = (grid.x(ix), grid.y(iy));
                    or.evaluate(x, y, &analysis.options, &mut r);
                    part.add_pose(analysis, t2, r.status, &r.idx);
                    poses.push(ix, iy, x, y, robot.kind(), &r);
                }
            }
            acc.merge(&part);
        }
        acc.finish(grid, robot.kind())
    }

    fn robot(kind: Kind, anchors: &[[f64; 2]], attach: &[[f64; 2]]) -> Robot {
        Robot::new(&RobotDef {
            kind,
            cables: anchors
                .iter()
                .zip(attach)
                .map(|(a, b)| CableDef {
                    anchor: *a,
                    attach: *b,
                    cable: Cable::thesis(),
                })
                .collect(),
            mass: 2.0,
            g: 9.81,
            wrench: [0.0; 3],
        })
        .unwrap()
    }

    fn same_bits(a: &[f64], b: &[f64]) -> bool {
        a.len() == b.len()
            && a.iter()
                .zip(b)
                .all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
    }

    /// Three anchors on the unit circle at 45°, 165° and 285°.
    fn circle3() -> Vec<[f64; 2]> {
        let d = std::f64::consts::PI / 180.0;
        [45.0f64, 165.0, 285.0]
            .iter()
            .map(|a| [(a * d).cos(), (a * d).sin()])
            .collect()
    }

    /// `evaluate_map` (the lane kernel for r = 1 robots) gives the jobs-table statistics and
    /// pose rows of the scalar kernel bit for bit, on grids whose rows are not a multiple
    /// of the lane count, for lane-case robots and for robots the lane kernel leaves alone.
    #[test]
    fn lane_path_equals_scalar_path() {
        let d = std::f64::consts::PI / 180.0;
        let circle = circle3();
        let rect = [[-1.0, -0.75], [1.0, -0.75], [1.0, 0.75], [-1.0, 0.75]];
        let attach: Vec<[f64; 2]> = [180.0f64, 0.0, 0.0, 180.0]
            .iter()
            .map(|a| [0.125 * (a * d).cos(), 0.125 * (a * d).sin()])
            .collect();
        let t2 = robot(Kind::T2, &circle, &[[0.0; 2]; 3]);
        let body = robot(Kind::R1T2, &rect, &attach);
        let t2r4 = robot(Kind::T2, &rect, &[[0.0; 2]; 4]);
        let cases = [
            (t2, 0.0, "2t circle"),
            (body, 5.0 * d, "1r2t (a)"),
            (
                t2r4.with_failure(Failure::Cable(2)).unwrap(),
                0.0,
                "2t cable:3",
            ),
            (t2r4, 0.0, "2t r = 2 (scalar)"),
        ];
        let mut paths = Vec::new();
        // 103 × 97 poses, 3 chunks; x hits anchors' columns only by chance.
        let grid = Grid {
            x0: -1.1,
            dx: 0.0214,
            nx: 103,
            y0: -1.0,
            dy: 0.0205,
            ny: 97,
        };
        for (robot, phi, name) in cases {
            let analysis = Analysis {
                min_kx: Some(1e5),
                min_krz: (robot.kind() == Kind::R1T2).then_some(10.0),
                ..Analysis::default()
            };
            let n = robot.n_cables();
            let mut want_rows = PoseRows::with_capacity(n, 0);
            let want = scalar_map(&robot, phi, &grid, &analysis, &mut want_rows);
            let mut got_rows = PoseRows::with_capacity(n, 0);
            let mut scratch = Scratch::default();
            let got = evaluate_map(
                &robot,
                phi,
                &grid,
                &analysis,
                &mut scratch,
                Some(&mut got_rows),
            );
            let jobs_only = evaluate_map(&robot, phi, &grid, &analysis, &mut scratch, None);
            assert!(
                want.map_count > 1000 && want.req_count > 0 && want.req_count < want.map_count,
                "{name}: {want:?}"
            );
            for s in [&got, &jobs_only] {
                let (a, b) = (format!("{s:?}"), format!("{want:?}"));
                assert_eq!(a, b, "{name}: jobs statistics (bitwise via Debug)");
            }
            assert_eq!(got_rows.status, want_rows.status, "{name}: status");
            assert_eq!((&got_rows.ix, &got_rows.iy), (&want_rows.ix, &want_rows.iy));
            assert!(same_bits(&got_rows.x, &want_rows.x), "{name}: x");
            for (k, (g, w)) in got_rows.vals.iter().zip(&want_rows.vals).enumerate() {
                assert!(same_bits(g, w), "{name}: value column {k}");
            }
            assert!(same_bits(&got_rows.tau, &want_rows.tau), "{name}: tau");
            assert_eq!(got_rows.tau_valid, want_rows.tau_valid, "{name}: tau_valid");
            assert_eq!(got_rows.n_valid, want_rows.n_valid, "{name}: n_valid");
            paths.extend(check_nulls(got_rows, name));
        }
        // Both short cuts of `poses_batch` were taken: all null (2T's rotational
        // columns) and the feasible rows' bitmap (see the next test for the scan).
        for path in ["all null", "feasible"] {
            assert!(
                paths.contains(&path),
                "no column took path {path}: {paths:?}"
            );
        }
    }

    /// A value that is NaN in a row with tensions (e.g. a compliance entry where K is
    /// singular) is null, like the NaNs of rows without tensions: the column is scanned.
    #[test]
    fn a_nan_in_a_feasible_row_is_null() {
        let mut rows = PoseRows::with_capacity(3, 4);
        let mut r = PoseResult {
            status: Status::Feasible,
            ..Default::default()
        };
        r.idx.kx = 1.0;
        r.idx.ky = 2.0;
        r.tau = [10.0; crate::model::MAX_CABLES];
        rows.push(0, 0, 0.0, 0.0, Kind::T2, &r);
        r.idx.kx = f64::NAN;
        rows.push(1, 0, 1.0, 0.0, Kind::T2, &r);
        r.status = Status::Infeasible;
        rows.push(2, 0, 2.0, 0.0, Kind::T2, &r);
        assert_eq!(rows.vals[0].len(), 3);
        let paths = check_nulls(rows, "hand-made rows");
        assert_eq!(paths[0], "scan", "kx: {paths:?}");
        assert_eq!(paths[1], "feasible", "ky: {paths:?}");
        assert_eq!(paths[2], "all null", "krz: {paths:?}");
    }

    /// Rows of every status, written as sweeps write them, read back: the file has the
    /// poses.v1 schema (status Utf8) and each row its status's spelling and values.
    #[test]
    fn rows_of_every_status_read_back_from_parquet() {
        use arrow::array::AsArray;
        use arrow::datatypes::Float64Type;
        let all = [
            Status::NotPd,
            Status::Singular,
            Status::Feasible,
            Status::Infeasible,
            Status::NotPd,
        ];
        let mut rows = PoseRows::with_capacity(3, all.len());
        for (i, &st) in all.iter().enumerate() {
            let mut r = PoseResult {
                status: st,
                ..Default::default()
            };
            r.idx.kx = i as f64;
            rows.push(i as u32, 0, i as f64, 0.0, Kind::T2, &r);
        }
        let batch = super::super::tables::poses_batch(rows).unwrap();
        let table = crate::lake::TableSchema::poses();
        let props = crate::lake::encode::poses_properties(crate::lake::encode::PosesLayout::CHOSEN);
        let bytes =
            crate::lake::encode::encode_parallel(table.arrow(), &[batch], props, &[], 1 << 20)
                .unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("poses.parquet");
        std::fs::write(&path, bytes).unwrap();
        let file = std::fs::File::open(&path).unwrap();
        let rd =
            parquet::arrow::arrow_reader::ParquetRecordBatchReader::try_new(file, 1024).unwrap();
        let got: Vec<_> = rd.map(|b| b.unwrap()).collect();
        assert_eq!(got.len(), 1);
        assert_eq!(got[0].schema(), table.arrow(), "file schema");
        let status = got[0].column_by_name("status").unwrap().as_string::<i32>();
        let kx = got[0]
            .column_by_name("kx")
            .unwrap()
            .as_primitive::<Float64Type>();
        for (i, st) in all.iter().enumerate() {
            assert_eq!(status.value(i), st.as_str(), "row {i}");
            let want = st.has_tensions().then_some(i as f64);
            assert_eq!(kx.iter().nth(i).unwrap(), want, "row {i}: kx");
        }
    }

    /// Checks that every value column of `poses_batch(rows)` is null exactly where its value
    /// is NaN, and returns how each column's nulls were found.
    fn check_nulls(rows: PoseRows, name: &str) -> Vec<&'static str> {
        use arrow::array::{Array, AsArray};
        use arrow::datatypes::Float64Type;
        let n_ok = rows.tau_valid.iter().filter(|&&v| v).count();
        let paths: Vec<&str> = rows
            .n_valid
            .iter()
            .map(|&n| match n {
                0 => "all null",
                n if n == n_ok => "feasible",
                _ => "scan",
            })
            .collect();
        let vals = rows.vals.clone();
        let batch = super::super::tables::poses_batch(rows).unwrap();
        for (k, v) in vals.iter().enumerate() {
            let col = batch.column(6 + k).as_primitive::<Float64Type>();
            let nulls: Vec<bool> = (0..col.len()).map(|i| col.is_null(i)).collect();
            let nan: Vec<bool> = v.iter().map(|x| x.is_nan()).collect();
            assert_eq!(nulls, nan, "{name}: value column {k} ({}): nulls", paths[k]);
            let non_null = col.iter().flatten().map(f64::to_bits);
            assert!(
                non_null.eq(v.iter().filter(|x| !x.is_nan()).map(|x| x.to_bits())),
                "{name}: value column {k}: values"
            );
        }
        paths
    }

    /// Jobs-only statistics with lanes spanning row ends equal the scalar kernel's bit for
    /// bit on grids of short rows (1 to 7 poses wide) and on a 1-wide grid of two chunks.
    #[test]
    fn lanes_across_row_ends_equal_scalar() {
        let t2 = robot(Kind::T2, &circle3(), &[[0.0; 2]; 3]);
        let analysis = Analysis {
            min_kx: Some(1e5),
            ..Analysis::default()
        };
        for (nx, ny) in [(1, 5000), (2, 9), (3, 7), (5, 5), (6, 11), (7, 3)] {
            let grid = Grid {
                x0: -0.45,
                dx: 0.9 / nx as f64,
                nx,
                y0: -0.5,
                dy: 1.0 / ny as f64,
                ny,
            };
            let mut rows = PoseRows::with_capacity(3, 0);
            let want = scalar_map(&t2, 0.0, &grid, &analysis, &mut rows);
            let got = evaluate_map(&t2, 0.0, &grid, &analysis, &mut Scratch::default(), None);
            assert!(want.map_count > 0, "{nx} x {ny}: {want:?}");
            let (a, b) = (format!("{got:?}"), format!("{want:?}"));
            assert_eq!(a, b, "{nx} x {ny}: jobs statistics (bitwise via Debug)");
        }
    }

    #[test]
    fn stat_empty_is_nan() {
        let s = Stat::default();
        assert!(s.mean().is_nan() && s.max().is_nan() && s.min().is_nan());
        let mut a = Stat::default();
        a.add(2.0);
        a.add(f64::NAN);
        a.add(4.0);
        assert_eq!((a.min(), a.max(), a.mean()), (2.0, 4.0, 3.0));
    }
}
