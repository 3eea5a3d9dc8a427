//! Spatial robots (3t, 3r3t) in the map loop (MODEL-SPATIAL §6): their [`MapRobot`]
//! parts. A pose is in the map when its status is `feasible` (tensions within bounds and
//! K_s positive definite); the map volume is `map_count·ΔxΔyΔz`, and a grid with one z
//! value is a horizontal slice whose map area is `map_count·ΔxΔy`.
use super::eval::{MapJob, MapRobot, Scratch, for_each_lane_group};
use super::grid::MapGrid;
use super::pose_rows::{KC_REST, KC_V1, PoseRows, SPATIAL_VALUES, at};
use super::spec::{JobParams, Spec};
use super::stats::{Acc, PoseStat};
use crate::model::{
    Frequencies, Options, SpatialIndices, SpatialKind, SpatialLaneKernel, SpatialLaneOut,
    SpatialOriented, SpatialPoseResult, Status,
};
use std::ops::Range;

fn spatial_stat(i: &SpatialIndices) -> PoseStat {
    PoseStat {
        k: i.k_dir,
        kappa: i.kappa,
        ellipse_area: f64::NAN,
        ellipsoid_volume: i.ellipsoid_volume,
        f1: f64::NAN,
    }
}

impl MapRobot for SpatialOriented {
    type Pose = SpatialPoseResult;
    type Lanes = SpatialLaneOut;
    const SPATIAL: bool = true;

    fn of_job(spec: &Spec, params: &JobParams) -> Option<SpatialOriented> {
        let robot = spec.spatial_robot(params).ok()?;
        Some(robot.at_rpy(
            params.values.roll_deg.to_radians(),
            params.values.pitch_deg.to_radians(),
            params.values.yaw_deg.to_radians(),
        ))
    }
    /// Panics for a planar spec.
    fn grid(spec: &Spec) -> MapGrid {
        MapGrid {
            xy: spec.grid,
            z: spec.grid_z.expect("a spatial spec has grid.z"),
        }
    }
    /// Panics for a planar spec.
    fn kind_name(spec: &Spec) -> &'static str {
        spec.spatial_kind().expect("a spatial spec").as_str()
    }
    fn rotational(&self) -> bool {
        self.robot().kind() != SpatialKind::T3
    }
    fn dirs(rot: bool) -> [bool; 6] {
        [true, true, true, rot, rot, rot]
    }
    #[inline]
    fn evaluate_pose(&self, [x, y, z]: [f64; 3], opts: &Options, out: &mut SpatialPoseResult) {
        self.evaluate(x, y, z, opts, out);
    }
    #[inline]
    fn pose_frequencies(&self, p: [f64; 3], r: &SpatialPoseResult) -> Frequencies {
        SpatialOriented::frequencies(self, p, r)
    }
    #[inline]
    fn pose_stat(r: &SpatialPoseResult) -> PoseStat {
        spatial_stat(&r.idx)
    }
    #[inline]
    fn status(r: &SpatialPoseResult) -> Status {
        r.status
    }
    #[inline]
    fn push_pose(rows: &mut PoseRows, at: ([u32; 3], [f64; 3]), rot: bool, r: &SpatialPoseResult) {
        rows.push(at, r.status, &pose_values(rot, r), &r.tau);
    }
    fn capacity(&self, p: [f64; 3], set: &crate::model::WrenchSet) -> Option<f64> {
        SpatialOriented::capacity(self, p, set)
    }
    fn set_status(r: &mut SpatialPoseResult, st: Status) {
        r.status = st;
    }
    /// 3T on four cables (see [`SpatialLaneKernel`]): [`crate::model::LANES`] poses of a
    /// row at a time.
    fn lane_rows(
        job: &MapJob<SpatialOriented>,
        rows: Range<u64>,
        scratch: &mut Scratch<SpatialOriented>,
        mut poses: Option<&mut PoseRows>,
    ) -> Option<Acc> {
        let lk = SpatialLaneKernel::new(job.robot, &job.analysis.options)?;
        let rot = job.robot.rotational();
        let dirs = Self::dirs(rot);
        // A fresh lane output per call, as the kernel expects nothing of the last one.
        let lo = &mut scratch.lanes;
        *lo = SpatialLaneOut::default();
        let mut acc = Acc::default();
        for_each_lane_group(job.grid, rows, |g| {
            lk.evaluate(g.xs, g.y, g.z, lo);
            for (l, &x) in g.xs.iter().enumerate().take(g.used) {
                acc.add_pose(job.analysis, &dirs, lo.status[l], || {
                    spatial_stat(&lo.indices(l))
                });
                if let Some(p) = poses.as_deref_mut() {
                    let r = &mut scratch.pose;
                    lo.pose(l, r);
                    let at = ([g.ix0 + l as u32, g.iy, g.iz], [x, g.y, g.z]);
                    Self::push_pose(p, at, rot, r);
                }
            }
        });
        Some(acc)
    }
}

/// The poses.v2 values of one pose (NaN = null): everything null without feasible
/// tensions, rotational entries null for 3t.
#[inline]
pub fn pose_values(rotational: bool, r: &SpatialPoseResult) -> [f64; SPATIAL_VALUES] {
    let mut v = [f64::NAN; SPATIAL_VALUES];
    if !r.status.has_tensions() {
        return v;
    }
    let i = &r.idx;
    let rot = |v: f64| if rotational { v } else { f64::NAN };
    let entry = |m: &nalgebra::Matrix6<f64>, (a, b): (usize, usize)| {
        if !rotational && (a >= 3 || b >= 3) {
            f64::NAN
        } else {
            m[(a, b)]
        }
    };
    v[at!("kx")] = i.k_dir[0];
    v[at!("ky")] = i.k_dir[1];
    v[at!("krz")] = rot(i.k_dir[5]);
    v[at!("ke_x")] = i.k_e[0];
    v[at!("ke_y")] = i.k_e[1];
    v[at!("kappa")] = i.kappa;
    v[at!("energy_x")] = i.energy[0];
    v[at!("energy_y")] = i.energy[1];
    v[at!("energy_rz")] = rot(i.energy[5]);
    v[at!("kz")] = i.k_dir[2];
    v[at!("krx")] = rot(i.k_dir[3]);
    v[at!("kry")] = rot(i.k_dir[4]);
    v[at!("ke_z")] = i.k_e[2];
    v[at!("ellipsoid_volume")] = i.ellipsoid_volume;
    v[at!("energy_z")] = i.energy[2];
    v[at!("energy_rx")] = rot(i.energy[3]);
    v[at!("energy_ry")] = rot(i.energy[4]);
    for (m, v1, rest) in [
        (&r.k, at!("k_xx"), at!("k_xz")),
        (&r.c, at!("c_xx"), at!("c_xz")),
    ] {
        for (j, &e) in KC_V1.iter().enumerate() {
            v[v1 + j] = entry(m, e);
        }
        for (j, &e) in KC_REST.iter().enumerate() {
            v[rest + j] = entry(m, e);
        }
    }
    v
}

#[cfg(test)]
mod tests {
    use super::super::spec::{Analysis, Axis, Grid};
    use super::*;

    /// The pose-by-pose scalar loop the lane path must reproduce.
    fn scalar_rows(
        or: &SpatialOriented,
        grid: &MapGrid,
        analysis: &Analysis,
        poses: &mut PoseRows,
    ) -> Acc {
        let rot = or.rotational();
        let dirs = SpatialOriented::dirs(rot);
        let mut acc = Acc::default();
        let mut r = SpatialPoseResult::default();
        for row in 0..grid.rows() {
            let (iz, iy) = grid.row(row);
            let (y, z) = (grid.xy.y(iy), grid.z(iz));
            for ix in 0..grid.xy.nx {
                let x = grid.xy.x(ix);
                or.evaluate(x, y, z, &analysis.options, &mut r);
                acc.add_pose(analysis, &dirs, r.status, || spatial_stat(&r.idx));
                SpatialOriented::push_pose(poses, ([ix, iy, iz], [x, y, z]), rot, &r);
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
        let grid = MapGrid {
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
            wrench_set: None,
            interference: None,
            frequencies: false,
            min_f1: None,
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
            let mut want_rows = PoseRows::with_capacity(true, 4, 0);
            let want = scalar_rows(&or, &grid, &analysis, &mut want_rows);
            let mut got_rows = PoseRows::with_capacity(true, 4, 0);
            let mut scratch = Scratch::default();
            let mut got = Acc::default();
            let job = MapJob {
                robot: &or,
                grid: &grid,
                analysis: &analysis,
            };
            for c in 0..grid.n_chunks() {
                let part = job.rows(grid.chunk_range(c), &mut scratch, Some(&mut got_rows));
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
            let statistics_only = job.rows(0..grid.rows(), &mut scratch, None);
            assert_eq!(
                format!("{statistics_only:?}"),
                format!("{want:?}"),
                "{name}"
            );
        }
    }
}
