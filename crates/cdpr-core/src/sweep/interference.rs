//! Cable interference in the map loop (MODEL-WORKSPACE §2): with `[interference]`, every
//! pose of a job is also checked ([`crate::model::InterferenceAt`], fixed once per chunk
//! of rows), a pose that passes everything else but interferes gets the status
//! `interference` (it leaves the map), and each pose row carries its result.
//!
//! Without `[interference]` the map loop is unchanged: one `Option` per chunk.
use super::eval::{MapJob, MapRobot};
use super::spec::Spec;
use crate::model::{Interference, InterferenceAt, Oriented};
use crate::spec::interference::InterferenceSpec;

/// The interference checks of a robot at its orientation, in its dimension.
pub trait Interfering {
    type Checks: Send + Sync;
    /// The checks of `spec` for this robot (None for a spec of the other dimension).
    fn checks(&self, spec: &InterferenceSpec) -> Option<Self::Checks>;
    /// Checks the pose at grid position `p` (planar robots read x and y).
    fn check(c: &Self::Checks, p: [f64; 3], out: &mut Interference);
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
}
