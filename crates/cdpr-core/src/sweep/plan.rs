//! The job plan: the Cartesian product of the swept fields as an odometer.
//!
//! Digits, most significant first: each rail cable's `at` (cables in order), then the
//! swept values of the spec's kind in [`SWEPT`] order (planar `phi_deg`, `fx`, `fy`, `mz`;
//! spatial `roll_deg`, `pitch_deg`, `yaw_deg`, `fx`, `fy`, `fz`, `mx`, `my`, `mz`), then
//! `failure.modes`. The last varies fastest. `job_id` is the odometer reading, so it is
//! stable for a given spec.
use super::spec::{JobParams, Mount, Spec, SpecError};
use super::values::{JobValues, SWEPT, swept_by};

/// Poses per batch aimed at when only the jobs table is written.
pub const BATCH_POSES_JOBS_ONLY: u64 = 1 << 24;
/// Poses per batch aimed at when the poses table is written (bounds the rows in memory).
pub const BATCH_POSES_WITH_POSES: u64 = 1 << 17;
/// Most jobs in one batch.
pub const BATCH_MAX_JOBS: u64 = 1 << 14;

/// One odometer digit.
#[derive(Clone, Debug, PartialEq)]
pub struct Dim {
    /// Field path, e.g. `cables[1].at` or `wrench.mz`.
    pub field: String,
    /// Number of values.
    pub len: u64,
}

/// The jobs of a spec and their split into batches.
#[derive(Clone, Debug)]
pub struct Plan {
    spec: Spec,
    dims: Vec<Dim>,
    /// Per rail cable (in cable order), the anchor at each of its `at` values.
    rail_points: Vec<Vec<[f64; 3]>>,
    n_jobs: u64,
    batch_jobs: u64,
}

impl Plan {
    /// The odometer of `spec`; fails if the job count overflows u64.
    pub fn new(spec: &Spec) -> Result<Plan, SpecError> {
        let mut dims = Vec::new();
        let mut rail_points = Vec::new();
        for (i, c) in spec.cables.iter().enumerate() {
            if let Mount::Rail { at, rail } = &c.mount {
                dims.push(Dim {
                    field: format!("cables[{i}].at"),
                    len: at.len() as u64,
                });
                rail_points.push(at.iter().map(|&v| rail.point(v)).collect());
            }
        }
        let lists = spec.values.each();
        for (i, v) in swept_by(spec.kind) {
            dims.push(Dim {
                field: v.key.into(),
                len: lists[i].len() as u64,
            });
        }
        dims.push(Dim {
            field: "failure.modes".into(),
            len: spec.failures.len() as u64,
        });
        let mut n: u64 = 1;
        for d in &dims {
            n = n.checked_mul(d.len).ok_or_else(|| SpecError::Invalid {
                file: spec.file.display().to_string(),
                field: d.field.clone(),
                line: None,
                message: "the number of jobs overflows 64 bits; sweep fewer values".into(),
            })?;
        }
        let target = if spec.poses {
            BATCH_POSES_WITH_POSES
        } else {
            BATCH_POSES_JOBS_ONLY
        };
        let batch_jobs = spec
            .batch_jobs
            .unwrap_or_else(|| (target / spec.poses_per_job().max(1)).clamp(1, BATCH_MAX_JOBS));
        Ok(Plan {
            spec: spec.clone(),
            dims,
            rail_points,
            n_jobs: n,
            batch_jobs,
        })
    }
    pub fn spec(&self) -> &Spec {
        &self.spec
    }
    /// The odometer digits, most significant first.
    pub fn dims(&self) -> &[Dim] {
        &self.dims
    }
    pub fn n_jobs(&self) -> u64 {
        self.n_jobs
    }
    /// Poses of all jobs.
    pub fn n_poses(&self) -> u128 {
        self.n_jobs as u128 * self.spec.poses_per_job() as u128
    }
    /// Jobs per batch; depends only on the spec.
    pub fn batch_jobs(&self) -> u64 {
        self.batch_jobs
    }
    pub fn n_batches(&self) -> u64 {
        self.n_jobs.div_ceil(self.batch_jobs)
    }
    /// Job ids of batch `b`.
    pub fn batch_range(&self, b: u64) -> std::ops::Range<u64> {
        let s = b * self.batch_jobs;
        s..(s + self.batch_jobs).min(self.n_jobs)
    }
    /// The digits of `job_id`, most significant first.
    pub fn digits(&self, job_id: u64) -> Vec<u64> {
        let mut d = vec![0; self.dims.len()];
        self.digits_into(job_id, &mut d);
        d
    }
    /// [`Plan::digits`] into `d` (one entry per digit).
    fn digits_into(&self, job_id: u64, d: &mut [u64]) {
        let mut id = job_id;
        for (k, dim) in self.dims.iter().enumerate().rev() {
            d[k] = id % dim.len;
            id /= dim.len;
        }
    }
    /// The concrete job `job_id` (< n_jobs), decoded in O(digits).
    pub fn params(&self, job_id: u64) -> JobParams {
        assert!(job_id < self.n_jobs, "job_id {job_id} >= {}", self.n_jobs);
        // The digits on the stack (one per rail cable, then at most every swept value and
        // the failure mode): no allocation per job.
        let mut digits = [0u64; crate::model::MAX_CABLES + SWEPT.len() + 1];
        let d = &mut digits[..self.dims.len()];
        self.digits_into(job_id, d);
        let s = &self.spec;
        let mut k = 0;
        let mut at = [0.0; crate::model::MAX_CABLES];
        for c in &s.cables {
            if let Mount::Rail { at: v, .. } = &c.mount {
                at[k] = v[d[k] as usize];
                k += 1;
            }
        }
        let n_rails = k;
        let mut v = JobValues::default();
        let (lists, slots) = (s.values.each(), v.each_mut());
        for (i, _) in swept_by(s.kind) {
            *slots[i] = lists[i][d[k] as usize];
            k += 1;
        }
        let failure = s.failures[d[k] as usize];
        s.params_with_points(&at[..n_rails], v, failure, |r, _, _| {
            self.rail_points[r][d[r] as usize]
        })
        .expect("values from a validated spec")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Failure;
    use std::path::Path;

    const SPEC: &str = r#"
name = "p"
[robot]
kind = "1r2t"
mass = 2
[cable]
E = 1e9
area = 1e-6
tau_min = 1
tau_max = 100
[[cables]]
anchor = [-1, -1]
attach = [0.1, 0]
[[cables]]
anchor = [1, -1]
attach = [0.1, 0]
[[cables]]
rail = { segment = { from = [1, 1], to = [0, 1] } }
at = [0.0, 0.5]
attach = { radius = 0.1, angle_deg = 90 }
[[cables]]
anchor = [-1, 1]
attach = [-0.1, 0]
[platform]
phi_deg = [0, 5, 10]
[wrench]
mz = [0, 1]
[failure]
modes = ["none", "cable:2"]
[grid]
x = { start = 0, stop = 0.2, step = 0.1 }
y = { start = 0, stop = 0.1, step = 0.1 }
"#;

    /// The plan's anchors (rail points computed once per rail value) equal those of
    /// `params_from_values` (the rail's point per job) for every job of a spec with a
    /// circle and a segment rail.
    #[test]
    fn plan_params_equal_params_from_values() {
        let text = SPEC
            .replace(
                "anchor = [1, -1]\nattach = [0.1, 0]",
                "rail = { circle = { center = [0, 0], radius = 1.5 } }\nat = [200, 250, 300]\nattach = [0.1, 0]",
            )
            .replace("modes = [\"none\", \"cable:2\"]", "modes = [\"none\", \"cable:4\"]");
        let s = Spec::from_str_at(&text, Path::new("p.toml")).unwrap();
        let p = Plan::new(&s).unwrap();
        assert_eq!(s.rail_cables(), vec![1, 2]);
        assert_eq!(p.n_jobs(), 3 * 2 * 3 * 2 * 2);
        for id in 0..p.n_jobs() {
            let j = p.params(id);
            let at: Vec<f64> = j.rail_at.iter().flatten().copied().collect();
            let v = JobValues {
                phi_deg: j.values.phi_deg,
                fx: j.values.fx,
                fy: j.values.fy,
                mz: j.values.mz,
                ..JobValues::default()
            };
            assert_eq!(
                s.params_from_values(&at, v, j.failure).unwrap(),
                j,
                "job {id}"
            );
        }
        // The circle rail's anchor moves with its digit (the slowest).
        assert_ne!(p.params(0).anchors[1], p.params(p.n_jobs() - 1).anchors[1]);
    }

    #[test]
    fn odometer_order() {
        let s = Spec::from_str_at(SPEC, Path::new("p.toml")).unwrap();
        let p = Plan::new(&s).unwrap();
        assert_eq!(p.n_jobs(), 2 * 3 * 2 * 2);
        assert_eq!(p.n_poses(), 24 * 6);
        // Last digit (failure) fastest, then mz, then phi, rail slowest.
        let j1 = p.params(1);
        assert_eq!(j1.failure, Failure::Cable(1));
        assert_eq!(j1.values.mz, 0.0);
        let j2 = p.params(2);
        assert_eq!((j2.values.mz, j2.failure), (1.0, Failure::None));
        let j4 = p.params(4);
        assert_eq!(j4.values.phi_deg, 5.0);
        let j12 = p.params(12);
        assert_eq!(j12.rail_at, vec![None, None, Some(0.5), None]);
        assert_eq!(j12.anchors[2], [0.5, 1.0, 0.0]);
        assert_eq!(
            p.params(23).describe(),
            "at=[-,-,0.5,-] phi=10 fx=0 fy=0 mz=1 failure=cable:2"
        );
        // Batches tile the ids.
        let mut n = 0;
        for b in 0..p.n_batches() {
            n += p.batch_range(b).count() as u64;
        }
        assert_eq!(n, p.n_jobs());
        s.robot(&j12).unwrap();
    }
}
