//! Map evaluation of one job over its grid, for every robot kind: allocation-free,
//! chunked (see [`super::grid`]) so that results do not depend on how chunks are spread
//! over threads. [`MapJob`] is written once against [`MapRobot`], which planar robots
//! ([`Oriented`], here) and spatial robots ([`SpatialOriented`], in
//! [`super::eval_spatial`]) implement.
//!
//! [`SpatialOriented`]: crate::model::SpatialOriented
use super::grid::MapGrid;
use super::interference::Interfering;
use super::pose_rows::{PLANAR_VALUES, PoseRows, at};
use super::spec::{Analysis, JobParams, Spec};
use super::stats::{Acc, JobStats, PoseStat};
use crate::model::{
    Frequencies, Indices, Interference, Kind, LANES, LaneKernel, LaneOut, Options, Oriented,
    PoseResult, Status, WrenchSet,
};
use std::ops::Range;

/// A robot at one orientation, as the map loop evaluates it: the per-kind parts of a
/// map (how a pose is evaluated, read and stored, and the lane kernel).
pub trait MapRobot: Sized + Send + Sync + Interfering {
    /// One pose's result.
    type Pose: Default + Send;
    /// The lane kernel's output.
    type Lanes: Default + Send;
    /// Spatial robots write jobs.v2 and poses.v2, planar ones jobs.v1 and poses.v1.
    const SPATIAL: bool;

    /// The robot of a job at its orientation; `None` for a degenerate layout (e.g.
    /// coincident anchors).
    fn of_job(spec: &Spec, params: &JobParams) -> Option<Self>;
    /// The grid of a spec's jobs.
    fn grid(spec: &Spec) -> MapGrid;
    /// The spec's robot kind as the jobs table spells it (`2t`, `3r3t`, ...).
    fn kind_name(spec: &Spec) -> &'static str;
    /// Whether the robot turns (1r2t, 3r3t): its rotational values are not null.
    fn rotational(&self) -> bool;
    /// Which directions of [`PoseStat::k`] a robot has.
    fn dirs(rotational: bool) -> [bool; 6];
    fn evaluate_pose(&self, p: [f64; 3], opts: &Options, out: &mut Self::Pose);
    /// The natural frequencies of an evaluated pose (MODEL-DYNAMICS §2).
    fn pose_frequencies(&self, p: [f64; 3], r: &Self::Pose) -> Frequencies;
    /// The statistics' view of a pose with tensions.
    fn pose_stat(r: &Self::Pose) -> PoseStat;
    fn status(r: &Self::Pose) -> crate::model::Status;
    /// Pushes one pose's row.
    fn push_pose(rows: &mut PoseRows, at: ([u32; 3], [f64; 3]), rot: bool, r: &Self::Pose);
    /// λ* of `set` at `p` (`None` where undefined, MODEL-WORKSPACE §1).
    fn capacity(&self, p: [f64; 3], set: &WrenchSet) -> Option<f64>;
    /// Overwrites a pose's status (a map pose short of the wrench set).
    fn set_status(r: &mut Self::Pose, st: crate::model::Status);
    /// Rows `rows` through the lane kernel; `None` when it does not take this robot.
    fn lane_rows(
        job: &MapJob<Self>,
        rows: Range<u64>,
        scratch: &mut Scratch<Self>,
        poses: Option<&mut PoseRows>,
    ) -> Option<Acc>;
}

/// Per-thread scratch of the pose loop.
pub struct Scratch<R: MapRobot> {
    pub pose: R::Pose,
    pub lanes: R::Lanes,
}

impl<R: MapRobot> Default for Scratch<R> {
    fn default() -> Self {
        Scratch {
            pose: R::Pose::default(),
            lanes: R::Lanes::default(),
        }
    }
}

/// One job's map: an oriented robot over a grid.
pub struct MapJob<'a, R> {
    pub robot: &'a R,
    pub grid: &'a MapGrid,
    pub analysis: &'a Analysis,
}

impl<R: MapRobot> MapJob<'_, R> {
    /// Evaluates grid rows `rows` (see [`MapGrid::row`]); pushes pose rows if asked.
    ///
    /// Robots in the lane case go [`LANES`] poses at a time through the lane kernel, the
    /// rest pose by pose through the scalar kernel; both give the same bits per pose, and
    /// poses are accumulated in the same order, so the statistics and pose rows do not
    /// depend on which kernel ran.
    pub fn rows(
        &self,
        rows: Range<u64>,
        scratch: &mut Scratch<R>,
        mut poses: Option<&mut PoseRows>,
    ) -> Acc {
        let checks = self.interference_checks();
        let set = self.analysis.wrench_set.as_ref();
        let freq = self.analysis.frequencies;
        // The lane kernels know no interference, wrench set or frequencies; the scalar
        // kernel gives the same bits per pose.
        if checks.is_none()
            && set.is_none()
            && !freq
            && let Some(acc) = R::lane_rows(self, rows.clone(), scratch, poses.as_deref_mut())
        {
            return acc;
        }
        let rot = self.robot.rotational();
        let dirs = R::dirs(rot);
        let mut acc = Acc::default();
        let mut found = Interference::default();
        if checks.is_some()
            && let Some(p) = poses.as_deref_mut()
        {
            let cap = p.x.capacity();
            p.interference
                .get_or_insert_with(|| Vec::with_capacity(cap));
        }
        for_each_pose(self.grid, rows, |at| {
            let r = &mut scratch.pose;
            self.robot.evaluate_pose(at.1, &self.analysis.options, r);
            // Interference first, then the wrench set (MODEL-WORKSPACE §2), each only on
            // a pose that passes everything else.
            if let Some(c) = &checks {
                R::check(c, at.1, &mut found);
                if R::status(r) == Status::Feasible && found.interferes() {
                    R::set_status(r, Status::Interference);
                }
            }
            if let Some(set) = set
                && R::status(r) == Status::Feasible
                && !self.robot.capacity(at.1, set).is_some_and(|l| l >= 1.0)
            {
                R::set_status(r, Status::SetInfeasible);
            }
            // After every check: only map poses have frequencies.
            let f = freq.then(|| self.robot.pose_frequencies(at.1, r));
            let st = R::status(r);
            acc.add_pose(self.analysis, &dirs, st, || PoseStat {
                f1: f.as_ref().map_or(f64::NAN, Frequencies::f1),
                ..R::pose_stat(r)
            });
            if checks.is_some() {
                acc.add_interference(st, found.min_cable_distance);
            }
            if let Some(p) = poses.as_deref_mut() {
                R::push_pose(p, at, rot, r);
                if let Some(list) = p.interference.as_mut() {
                    list.push(found);
                }
                if let Some(f) = &f {
                    p.push_frequencies(f);
                }
            }
        });
        acc
    }

    /// The jobs-table statistics of the whole grid, chunk by chunk in order. Sequential
    /// and allocation-free (apart from pushing into `poses`, whose `job` field stamps the
    /// rows); bit-identical to what `cdpr sweep` writes for the same job.
    pub fn evaluate(&self, scratch: &mut Scratch<R>, mut poses: Option<&mut PoseRows>) -> JobStats {
        let mut acc = Acc::default();
        for c in 0..self.grid.n_chunks() {
            let part = self.rows(self.grid.chunk_range(c), scratch, poses.as_deref_mut());
            acc.merge(&part);
        }
        acc.finish(self.grid)
    }
}

/// Every pose of grid rows `rows` in order (x inner): `f(([ix, iy, iz], [x, y, z]))`.
#[inline(always)]
pub(crate) fn for_each_pose(
    grid: &MapGrid,
    rows: Range<u64>,
    mut f: impl FnMut(([u32; 3], [f64; 3])),
) {
    let (xs, ys, zs) = (grid.xy.xs(), grid.xy.ys(), grid.zs());
    for row in rows {
        let (iz, iy) = grid.row(row);
        let (y, z) = (ys.at(iy), zs.at(iz));
        for ix in 0..grid.xy.nx {
            f(([ix, iy, iz], [xs.at(ix), y, z]));
        }
    }
}

/// [`LANES`] poses of one grid row: `xs` from `ix0`, of which the first `used` are grid
/// poses (the last group of a row repeats its last pose in the unused lanes).
pub(crate) struct LaneGroup {
    pub ix0: u32,
    pub iy: u32,
    pub iz: u32,
    pub used: usize,
    pub xs: [f64; LANES],
    pub y: f64,
    pub z: f64,
}

/// The lane groups of grid rows `rows`, row by row.
#[inline(always)]
pub(crate) fn for_each_lane_group(grid: &MapGrid, rows: Range<u64>, mut f: impl FnMut(&LaneGroup)) {
    let nx = grid.xy.nx;
    let (x_at, ys, zs) = (grid.xy.xs(), grid.xy.ys(), grid.zs());
    for row in rows {
        let (iz, iy) = grid.row(row);
        let (y, z) = (ys.at(iy), zs.at(iz));
        for ix0 in (0..nx).step_by(LANES) {
            let used = (nx - ix0).min(LANES as u32) as usize;
            let xs = std::array::from_fn(|l| x_at.at(ix0 + l.min(used - 1) as u32));
            f(&LaneGroup {
                ix0,
                iy,
                iz,
                used,
                xs,
                y,
                z,
            });
        }
    }
}

fn planar_stat(i: &Indices) -> PoseStat {
    let nan = f64::NAN;
    PoseStat {
        k: [i.kx, i.ky, nan, nan, nan, i.krz],
        kappa: i.kappa,
        ellipse_area: i.ellipse_area,
        ellipsoid_volume: nan,
        f1: nan,
    }
}

impl MapRobot for Oriented {
    type Pose = PoseResult;
    type Lanes = LaneOut;
    const SPATIAL: bool = false;

    fn of_job(spec: &Spec, params: &JobParams) -> Option<Oriented> {
        let robot = spec.robot(params).ok()?;
        Some(robot.at_phi(params.values.phi_deg.to_radians()))
    }
    fn grid(spec: &Spec) -> MapGrid {
        MapGrid::planar(spec.grid)
    }
    fn kind_name(spec: &Spec) -> &'static str {
        spec.planar_kind().as_str()
    }
    fn rotational(&self) -> bool {
        self.robot().kind() != Kind::T2
    }
    fn dirs(rot: bool) -> [bool; 6] {
        [true, true, false, false, false, rot]
    }
    #[inline]
    fn evaluate_pose(&self, [x, y, _]: [f64; 3], opts: &Options, out: &mut PoseResult) {
        self.evaluate(x, y, opts, out);
    }
    #[inline]
    fn pose_frequencies(&self, [x, y, _]: [f64; 3], r: &PoseResult) -> Frequencies {
        Oriented::<2>::frequencies(self, x, y, r)
    }
    #[inline]
    fn pose_stat(r: &PoseResult) -> PoseStat {
        planar_stat(&r.idx)
    }
    #[inline]
    fn status(r: &PoseResult) -> crate::model::Status {
        r.status
    }
    #[inline]
    fn push_pose(rows: &mut PoseRows, at: ([u32; 3], [f64; 3]), rot: bool, r: &PoseResult) {
        rows.push(at, r.status, &planar_values(rot, r), &r.tau);
    }
    fn capacity(&self, [x, y, _]: [f64; 3], set: &WrenchSet) -> Option<f64> {
        Oriented::<2>::capacity(self, x, y, set)
    }
    fn set_status(r: &mut PoseResult, st: Status) {
        r.status = st;
    }
    fn lane_rows(
        job: &MapJob<Oriented>,
        rows: Range<u64>,
        scratch: &mut Scratch<Oriented>,
        poses: Option<&mut PoseRows>,
    ) -> Option<Acc> {
        let lk = LaneKernel::new(job.robot, &job.analysis.options)?;
        let lo = &mut scratch.lanes;
        let dirs = Self::dirs(job.robot.rotational());
        let Some(p) = poses else {
            return Some(lane_stats(&lk, job, rows, &dirs, lo));
        };
        let mut acc = Acc::default();
        for_each_lane_group(job.grid, rows, |g| {
            lk.evaluate(g.xs, g.y, lo);
            for l in 0..g.used {
                acc.add_pose(job.analysis, &dirs, lo.status[l], || {
                    planar_stat(&lo.idx.get(l))
                });
            }
            p.push_lanes(g, !dirs[5], lo);
        });
        Some(acc)
    }
}

/// The poses.v1 values of one planar pose (NaN = null): everything null without
/// tensions, the rotational columns null for 2T.
#[inline]
fn planar_values(rot: bool, r: &PoseResult) -> [f64; PLANAR_VALUES] {
    let mut v = [f64::NAN; PLANAR_VALUES];
    if !r.status.has_tensions() {
        return v;
    }
    let (i, k, c) = (&r.idx, &r.k, &r.c);
    let rz = |v: f64| if rot { v } else { f64::NAN };
    v[at!("kx")] = i.kx;
    v[at!("ky")] = i.ky;
    v[at!("krz")] = rz(i.krz);
    v[at!("ke_x")] = i.ke_x;
    v[at!("ke_y")] = i.ke_y;
    v[at!("kappa")] = i.kappa;
    v[at!("ellipse_area")] = i.ellipse_area;
    v[at!("energy_x")] = i.energy_x;
    v[at!("energy_y")] = i.energy_y;
    v[at!("energy_rz")] = rz(i.energy_rz);
    // K's, then C's upper triangle: xx, xy, xrz, yy, yrz, rzrz.
    for (m, from) in [(k, at!("k_xx")), (c, at!("c_xx"))] {
        for (j, (a, b, rot_entry)) in PLANAR_UPPER.into_iter().enumerate() {
            v[from + j] = if rot_entry { rz(m[(a, b)]) } else { m[(a, b)] };
        }
    }
    v
}

/// The planar K and C entries of poses.v1 (from `k_xx`, `c_xx`): `(row, column)` and
/// whether the entry is rotational (null for 2T).
const PLANAR_UPPER: [(usize, usize, bool); 6] = [
    (0, 0, false),
    (0, 1, false),
    (0, 2, true),
    (1, 1, false),
    (1, 2, true),
    (2, 2, true),
];

impl PoseRows {
    /// The first `g.used` lanes of `lo` as rows, column by column: the same values as
    /// [`LaneOut::pose`] then [`MapRobot::push_pose`] per lane.
    #[inline]
    fn push_lanes(&mut self, g: &LaneGroup, t2: bool, lo: &LaneOut) {
        // A full group copies fixed-size arrays (no length-dependent memcpy calls).
        #[inline(always)]
        fn put<T: Copy>(col: &mut Vec<T>, w: &[T; LANES], used: usize) {
            if used == LANES {
                col.extend(*w);
            } else {
                col.extend_from_slice(&w[..used]);
            }
        }
        let used = g.used;
        put(&mut self.job_id, &[self.job; LANES], used);
        put(
            &mut self.ix,
            &std::array::from_fn(|l| g.ix0 + l as u32),
            used,
        );
        put(&mut self.iy, &[g.iy; LANES], used);
        put(&mut self.x, &g.xs, used);
        put(&mut self.y, &[g.y; LANES], used);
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
        // (column, lanes, rotational: null for 2T).
        let indices: [(usize, &[f64; LANES], bool); 10] = [
            (at!("kx"), &i.kx, false),
            (at!("ky"), &i.ky, false),
            (at!("krz"), &i.krz, true),
            (at!("ke_x"), &i.ke_x, false),
            (at!("ke_y"), &i.ke_y, false),
            (at!("kappa"), &i.kappa, false),
            (at!("ellipse_area"), &i.ellipse_area, false),
            (at!("energy_x"), &i.energy_x, false),
            (at!("energy_y"), &i.energy_y, false),
            (at!("energy_rz"), &i.energy_rz, true),
        ];
        // `lo.k` and `lo.c` hold the upper triangles in PLANAR_UPPER's order.
        let k = (0..6).map(|j| (at!("k_xx") + j, &lo.k[j], PLANAR_UPPER[j].2));
        let c = (0..6).map(|j| (at!("c_xx") + j, &lo.c[j], PLANAR_UPPER[j].2));
        let src = indices.into_iter().chain(k).chain(c);
        // Bit masks (not branches) so that the lanes stay in vector registers.
        let nan = f64::NAN.to_bits();
        let keep: [u64; LANES] = std::array::from_fn(|l| 0u64.wrapping_sub(ok[l] as u64));
        let keep_rot = if t2 { [0; LANES] } else { keep };
        for (col, v, rot) in src {
            let m = if rot { &keep_rot } else { &keep };
            let w: [f64; LANES] =
                std::array::from_fn(|l| f64::from_bits((v[l].to_bits() & m[l]) | (nan & !m[l])));
            self.n_valid[col] += w.iter().filter(|x| !x.is_nan()).count();
            put(&mut self.vals[col], &w, used);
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
}

/// The statistics of rows `rows` through the lane kernel, the chunk's poses taken in
/// row-major order [`LANES`] at a time with lanes spanning row ends: a 5 × 5 grid takes 7
/// lane groups, not 10 (row by row, 5 poses fill 8 lanes). Poses are accumulated in the
/// same order as row by row, so the statistics are the same bits.
fn lane_stats(
    lk: &LaneKernel,
    job: &MapJob<Oriented>,
    rows: Range<u64>,
    dirs: &[bool; 6],
    lo: &mut LaneOut,
) -> Acc {
    let grid = &job.grid.xy;
    let mut acc = Acc::default();
    let mut left = (rows.end - rows.start) as usize * grid.nx as usize;
    let (mut ix, mut iy) = (0, rows.start as u32);
    let (x_at, y_at) = (grid.xs(), grid.ys());
    while left > 0 {
        let used = left.min(LANES);
        let (mut xs, mut ys) = ([0.0; LANES], [0.0; LANES]);
        for l in 0..LANES {
            if l < used {
                xs[l] = x_at.at(ix);
                ys[l] = y_at.at(iy);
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
            acc.add_pose(job.analysis, dirs, lo.status[l], || {
                planar_stat(&lo.idx.get(l))
            });
        }
        left -= used;
    }
    acc
}

#[cfg(test)]
mod tests {
    use super::super::spec::Grid;
    use super::*;

    use super::super::pose_rows::VALUE_COLUMNS;
    use crate::model::{Cable, CableDef, Failure, Robot, RobotDef, Status};

    /// The scalar kernel pose by pose over the same chunks, in the same order.
    fn scalar_map(
        robot: &Robot,
        phi: f64,
        grid: &Grid,
        analysis: &Analysis,
        poses: &mut PoseRows,
    ) -> JobStats {
        let or = robot.at_phi(phi);
        let grid = MapGrid::planar(*grid);
        let rot = or.rotational();
        let dirs = <Oriented>::dirs(rot);
        let mut acc = Acc::default();
        let mut r = PoseResult::default();
        for c in 0..grid.n_chunks() {
            let mut part = Acc::default();
            for row in grid.chunk_range(c) {
                let iy = row as u32;
                for ix in 0..grid.xy.nx {
                    let (x, y) = (grid.xy.x(ix), grid.xy.y(iy));
                    or.evaluate(x, y, &analysis.options, &mut r);
                    part.add_pose(analysis, &dirs, r.status, || planar_stat(&r.idx));
                    <Oriented>::push_pose(poses, ([ix, iy, 0], [x, y, 0.0]), rot, &r);
                }
            }
            acc.merge(&part);
        }
        acc.finish(&grid)
    }

    /// `MapJob::evaluate` of `robot` at `phi` over `grid`.
    fn evaluate_map(
        robot: &Robot,
        phi: f64,
        grid: &Grid,
        analysis: &Analysis,
        poses: Option<&mut PoseRows>,
    ) -> JobStats {
        let or = robot.at_phi(phi);
        let grid = MapGrid::planar(*grid);
        let job = MapJob {
            robot: &or,
            grid: &grid,
            analysis,
        };
        job.evaluate(&mut Scratch::default(), poses)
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
            let mut want_rows = PoseRows::with_capacity(false, n, 0);
            let want = scalar_map(&robot, phi, &grid, &analysis, &mut want_rows);
            let mut got_rows = PoseRows::with_capacity(false, n, 0);
            let got = evaluate_map(&robot, phi, &grid, &analysis, Some(&mut got_rows));
            let jobs_only = evaluate_map(&robot, phi, &grid, &analysis, None);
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
        let mut rows = PoseRows::with_capacity(false, 3, 4);
        let mut r = PoseResult {
            status: Status::Feasible,
            ..Default::default()
        };
        r.idx.kx = 1.0;
        r.idx.ky = 2.0;
        r.tau = [10.0; crate::model::MAX_CABLES];
        let at = |i: u32| ([i, 0, 0], [i as f64, 0.0, 0.0]);
        <Oriented>::push_pose(&mut rows, at(0), false, &r);
        r.idx.kx = f64::NAN;
        <Oriented>::push_pose(&mut rows, at(1), false, &r);
        r.status = Status::Infeasible;
        <Oriented>::push_pose(&mut rows, at(2), false, &r);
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
        let mut rows = PoseRows::with_capacity(false, 3, all.len());
        for (i, &st) in all.iter().enumerate() {
            let mut r = PoseResult {
                status: st,
                ..Default::default()
            };
            r.idx.kx = i as f64;
            let at = ([i as u32, 0, 0], [i as f64, 0.0, 0.0]);
            <Oriented>::push_pose(&mut rows, at, false, &r);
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
            let col = batch.column_by_name(VALUE_COLUMNS[k]).unwrap();
            let col = col.as_primitive::<Float64Type>();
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
            let mut rows = PoseRows::with_capacity(false, 3, 0);
            let want = scalar_map(&t2, 0.0, &grid, &analysis, &mut rows);
            let got = evaluate_map(&t2, 0.0, &grid, &analysis, None);
            assert!(want.map_count > 0, "{nx} x {ny}: {want:?}");
            let (a, b) = (format!("{got:?}"), format!("{want:?}"));
            assert_eq!(a, b, "{nx} x {ny}: jobs statistics (bitwise via Debug)");
        }
    }
}
