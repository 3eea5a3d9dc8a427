//! Cable interference in the map loop (MODEL-WORKSPACE §2): with `[interference]`, every
//! pose of a job is also checked ([`crate::model::InterferenceAt`], fixed once per chunk
//! of rows), a pose that passes everything else but interferes gets the status
//! `interference` (it leaves the map), and each pose row carries its result.
//!
//! Without `[interference]` the map loop is unchanged: one `Option` per chunk.
use super::eval::{MapJob, MapRobot, Scratch, for_each_pose};
use super::pose_rows::PoseRows;
use super::spec::Spec;
use super::stats::{Acc, PoseStat};
use crate::model::{
    Frequencies, Interference, InterferenceAt, Oriented, PoseResult, SpatialPoseResult, Status,
};
use crate::spec::interference::InterferenceSpec;
use std::ops::Range;

/// The interference checks of a robot at its orientation, in its dimension.
pub trait Interfering {
    type Checks: Send + Sync;
    /// The checks of `spec` for this robot (None for a spec of the other dimension).
    fn checks(&self, spec: &InterferenceSpec) -> Option<Self::Checks>;
    /// Checks the pose at grid position `p` (planar robots read x and y).
    fn check(c: &Self::Checks, p: [f64; 3], out: &mut Interference);
}

/// A pose result whose status the interference check may change.
pub trait PoseStatus {
    fn set_status(&mut self, st: Status);
}

impl PoseStatus for PoseResult {
    #[inline]
    fn set_status(&mut self, st: Status) {
        self.status = st;
    }
}

impl PoseStatus for SpatialPoseResult {
    #[inline]
    fn set_status(&mut self, st: Status) {
        self.status = st;
    }
}

impl Interfering for Oriented<2> {
    type Checks = InterferenceAt<2>;
    fn checks(&self, spec: &InterferenceSpec) -> Option<InterferenceAt<2>> {
        match spec {
            InterferenceSpec::Planar(d) => Some(d.at(self)),
            InterferenceSpec::Spatial(_) => None,
        }
    }
    #[inline]
    fn check(c: &InterferenceAt<2>, [x, y, _]: [f64; 3], out: &mut Interference) {
        c.check([x, y], out);
    }
}

impl Interfering for Oriented<3> {
    type Checks = InterferenceAt<3>;
    fn checks(&self, spec: &InterferenceSpec) -> Option<InterferenceAt<3>> {
        match spec {
            InterferenceSpec::Spatial(d) => Some(d.at(self)),
            InterferenceSpec::Planar(_) => None,
        }
    }
    #[inline]
    fn check(c: &InterferenceAt<3>, p: [f64; 3], out: &mut Interference) {
        c.check(p, out);
    }
}

impl Spec {
    /// Whether the lake has the workspace columns (v3 schemas): `[interference]` given.
    pub fn workspace_columns(&self) -> bool {
        self.analysis.interference.is_some()
    }
    /// Whether the lake is written as v3: `[interference]` or `[analysis] frequencies` on.
    pub fn v3_tables(&self) -> bool {
        self.workspace_columns() || self.analysis.frequencies
    }
}

impl<R: MapRobot> MapJob<'_, R> {
    /// The job's interference checks, if the analysis has any.
    pub(crate) fn interference_checks(&self) -> Option<R::Checks> {
        self.analysis
            .interference
            .as_ref()
            .and_then(|s| self.robot.checks(s))
    }

    /// [`MapJob::rows`] with interference checks: pose by pose through the scalar kernel
    /// (the same bits as the lane kernel), each pose checked, its status set to
    /// `interference` when it would be in the map but its cables interfere; natural
    /// frequencies of the map poses when they are on.
    pub(crate) fn rows_interfering(
        &self,
        checks: &R::Checks,
        rows: Range<u64>,
        scratch: &mut Scratch<R>,
        mut poses: Option<&mut PoseRows>,
    ) -> Acc {
        let rot = self.robot.rotational();
        let dirs = R::dirs(rot);
        let mut acc = Acc::default();
        let mut found = Interference::default();
        let freq = self.analysis.frequencies;
        if let Some(p) = poses.as_deref_mut() {
            let cap = p.x.capacity();
            p.interference
                .get_or_insert_with(|| Vec::with_capacity(cap));
        }
        for_each_pose(self.grid, rows, |at| {
            let r = &mut scratch.pose;
            self.robot.evaluate_pose(at.1, &self.analysis.options, r);
            R::check(checks, at.1, &mut found);
            let mut st = R::status(r);
            if st == Status::Feasible && found.interferes() {
                st = Status::Interference;
                r.set_status(st);
            }
            // The wrench set is checked after interference (MODEL-WORKSPACE §2).
            if let Some(set) = self.analysis.wrench_set.as_ref()
                && st == Status::Feasible
                && !self.robot.capacity(at.1, set).is_some_and(|l| l >= 1.0)
            {
                st = Status::SetInfeasible;
                r.set_status(st);
            }
            // After every check, as in `MapJob::rows_with_frequencies`: only map poses
            // have frequencies.
            let f = freq.then(|| self.robot.pose_frequencies(at.1, r));
            acc.add_pose(self.analysis, &dirs, st, || PoseStat {
                f1: f.as_ref().map_or(f64::NAN, Frequencies::f1),
                ..R::pose_stat(r)
            });
            acc.add_interference(st, found.min_cable_distance);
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
}
