//! The planner: per-step anchor optimisation inside the rate-limited box, cable failure,
//! emergency stop and recovery (MODEL §7, last item).
//!
//! Row semantics: row k reports the state at clock time `t_k`. Between rows the anchors
//! move by at most `rate_limit_deg_s · (t_k − t_{k−1})` each. A cable failure at `t_f`
//! is active from the first row with `t_k ≥ t_f`; the failed anchor keeps the angle of
//! the previous row for ever after. When no configuration of the box holds the next
//! path pose, the platform holds its last position (`emergency_stop`, κ recorded 0,
//! path time paused) and the free anchors move at the rate limit towards the nearest
//! configuration (smallest largest angle change) whose workspace contains that pose;
//! tracking resumes as soon as it does. When no configuration on the whole rail
//! contains it, the row is `infeasible` and planning ends.
use super::output::TrajectoryRow;
use super::search::{Counted, candidates, maximize};
use super::spec::{Objective, Start, TrajectorySpec};
use super::{TrajectoryError, spec::SearchConfig};
use crate::model::{
    CableDef, Failure, Kind, Options, PoseResult, Robot, RobotDef, Status, TensionPolicy,
};
use crate::numeric::angular_distance;

/// What happened at a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepStatus {
    /// The platform is on the path with feasible tensions.
    Tracking,
    /// The platform holds while the anchors move to recover the workspace; κ recorded 0.
    EmergencyStop,
    /// No anchor configuration on the rail holds the pose: planning ends here.
    Infeasible,
}

impl StepStatus {
    /// The file spelling: `tracking`, `emergency_stop`, `infeasible`.
    pub fn as_str(self) -> &'static str {
        match self {
            StepStatus::Tracking => "tracking",
            StepStatus::EmergencyStop => "emergency_stop",
            StepStatus::Infeasible => "infeasible",
        }
    }
    pub fn parse(s: &str) -> Option<StepStatus> {
        match s {
            "tracking" => Some(StepStatus::Tracking),
            "emergency_stop" => Some(StepStatus::EmergencyStop),
            "infeasible" => Some(StepStatus::Infeasible),
            _ => None,
        }
    }
}

/// A planned trajectory: one row per step, and why it ended early (if it did).
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    pub rows: Vec<TrajectoryRow>,
    /// `None` when the whole path was followed.
    pub stopped: Option<String>,
}

/// Evaluates anchor configurations for one spec, reusing one robot definition.
struct Evaluator<'a> {
    spec: &'a TrajectorySpec,
    def: RobotDef,
    opts: Options,
    /// Cyclic order (indices) of the anchors and the gap offsets, with `keep_order`.
    order: Vec<usize>,
    gap_offset: Vec<f64>,
}

impl<'a> Evaluator<'a> {
    fn new(spec: &'a TrajectorySpec) -> Evaluator<'a> {
        let cables = (0..spec.n)
            .map(|i| CableDef {
                anchor: spec.anchor_at(360.0 * i as f64 / spec.n as f64),
                attach: [0.0, 0.0],
                cable: spec.cable,
            })
            .collect();
        Evaluator {
            spec,
            def: RobotDef {
                kind: Kind::T2,
                cables,
                mass: spec.mass,
                g: spec.g,
                wrench: [0.0; 3],
            },
            opts: Options {
                policy: TensionPolicy::MaxStiffness,
                ..Options::default()
            },
            order: Vec::new(),
            gap_offset: Vec::new(),
        }
    }

    /// Fixes the cyclic order of the anchors from the start angles (for `keep_order`).
    fn set_order(&mut self, theta: &[f64]) {
        let n = theta.len();
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| {
            theta[a]
                .rem_euclid(360.0)
                .total_cmp(&theta[b].rem_euclid(360.0))
                .then(a.cmp(&b))
        });
        // gap_k(θ) = θ[order[k+1]] − θ[order[k]] + offset_k equals the start gap at the start.
        let mut off = Vec::with_capacity(n);
        for k in 0..n {
            let (a, b) = (order[k], order[(k + 1) % n]);
            let start_gap = (theta[b] - theta[a]).rem_euclid(360.0);
            let start_gap = if n == 1 { 360.0 } else { start_gap };
            off.push(start_gap - (theta[b] - theta[a]));
        }
        self.order = order;
        self.gap_offset = off;
    }

    /// Ordering and gap constraints of the spec.
    fn constraints_ok(&self, theta: &[f64]) -> bool {
        let c = &self.spec.constraints;
        let n = theta.len();
        if c.keep_order && !self.order.is_empty() {
            let min = c.min_gap_deg.max(1e-9);
            for k in 0..n {
                let (a, b) = (self.order[k], self.order[(k + 1) % n]);
                if theta[b] - theta[a] + self.gap_offset[k] < min {
                    return false;
                }
            }
        } else if c.min_gap_deg > 0.0 {
            for i in 0..n {
                for j in 0..i {
                    if angular_distance(theta[i], theta[j]) < c.min_gap_deg {
                        return false;
                    }
                }
            }
        }
        true
    }

    /// The robot at anchor angles `theta` (degrees), failed and loaded as asked.
    fn robot(&mut self, theta: &[f64], load: &Load) -> Result<Robot, crate::model::ModelError> {
        let Load { failed, force, .. } = *load;
        for (c, &a) in self.def.cables.iter_mut().zip(theta) {
            c.anchor = self.spec.anchor_at(a);
        }
        let mut r = Robot::new(&self.def)?;
        if let Some(i) = failed {
            r = r.with_failure(Failure::Cable(i))?;
        }
        if force != [0.0, 0.0] {
            r = r.with_extra_load([force[0], force[1], 0.0]);
        }
        Ok(r)
    }

    /// The pose result when `q` is feasible (tensions in bounds, K positive definite).
    fn eval(&mut self, theta: &[f64], load: &Load) -> Option<PoseResult> {
        if !self.constraints_ok(theta) {
            return None;
        }
        let robot = self.robot(theta, load).ok()?;
        let q = load.q;
        let r = robot.evaluate([q[0], q[1], 0.0], &self.opts);
        (r.status == Status::Feasible).then_some(r)
    }

    fn objective(&self, r: &PoseResult) -> f64 {
        match self.spec.objective {
            Objective::Kappa => r.idx.kappa,
            Objective::EllipseArea => r.idx.ellipse_area,
            Objective::Directional(u) => directional(r, u),
        }
    }

    /// Objective at `theta`, or `None` when infeasible.
    fn score(&mut self, theta: &[f64], load: &Load) -> Option<f64> {
        let r = self.eval(theta, load)?;
        let v = self.objective(&r);
        v.is_finite().then_some(v)
    }
}

/// Directional stiffness `1/(uᵀCu)` of a 2T pose along the unit vector `u`.
pub fn directional(r: &PoseResult, u: [f64; 2]) -> f64 {
    let c = &r.c;
    let q = u[0] * u[0] * c[(0, 0)] + 2.0 * u[0] * u[1] * c[(0, 1)] + u[1] * u[1] * c[(1, 1)];
    1.0 / q
}

/// Indices of the anchors that may move (all but the failed one).
fn free_of(n: usize, failed: Option<usize>) -> Vec<usize> {
    (0..n).filter(|&i| Some(i) != failed).collect()
}

/// The pose to hold at a step and what acts on it.
#[derive(Clone, Copy, Debug)]
struct Load {
    q: [f64; 2],
    failed: Option<usize>,
    force: [f64; 2],
}

/// The anchors that may move, from where, and how far (degrees) each.
struct Reach<'t> {
    theta: &'t [f64],
    free: &'t [usize],
    w: f64,
}

impl Reach<'_> {
    /// The box `[θ_i − w, θ_i + w]` of the free anchors.
    fn bounds(&self, w: f64) -> (Vec<f64>, Vec<f64>) {
        let lo = self.free.iter().map(|&i| self.theta[i] - w).collect();
        let hi = self.free.iter().map(|&i| self.theta[i] + w).collect();
        (lo, hi)
    }
}

/// Optimises the free anchors inside `[θ_i − w, θ_i + w]`; returns the full angle vector.
fn best_in_box(
    ev: &mut Evaluator,
    reach: &Reach,
    load: &Load,
    cfg: &SearchConfig,
    evals: &mut u64,
) -> Option<(Vec<f64>, f64)> {
    let (lo, hi) = reach.bounds(reach.w);
    let free = reach.free;
    let mut full = reach.theta.to_vec();
    let mut f = Counted {
        f: |x: &[f64]| {
            for (k, &i) in free.iter().enumerate() {
                full[i] = x[k];
            }
            ev.score(&full, load)
        },
        evals: 0,
    };
    let best = maximize(&mut f, &lo, &hi, cfg);
    *evals += f.evals;
    best.map(|b| {
        let mut out = reach.theta.to_vec();
        for (k, &i) in free.iter().enumerate() {
            out[i] = b.x[k];
        }
        (out, b.f)
    })
}

/// The nearest configuration (smallest largest angle change of the free anchors) whose
/// workspace contains `q`: boxes of half-width w, 2w, 4w, … up to 180° are sampled
/// (3^m grid + Halton points) and the closest feasible sample of the first box with
/// any is returned (ties: the better objective).
fn nearest_containing(
    ev: &mut Evaluator,
    reach: &Reach,
    load: &Load,
    cfg: &SearchConfig,
    evals: &mut u64,
) -> Option<Vec<f64>> {
    let (theta, free) = (reach.theta, reach.free);
    let mut w = reach.w.min(180.0);
    let samples = (cfg.samples * 2).max(32 * free.len());
    loop {
        let (lo, hi) = reach.bounds(w);
        let mut best: Option<(f64, f64, Vec<f64>)> = None;
        let mut full = theta.to_vec();
        for c in candidates(&lo, &hi, samples) {
            for (k, &i) in free.iter().enumerate() {
                full[i] = c[k];
            }
            *evals += 1;
            if let Some(v) = ev.score(&full, load) {
                let d = free
                    .iter()
                    .map(|&i| (full[i] - theta[i]).abs())
                    .fold(0.0, f64::max);
                let better = match &best {
                    None => true,
                    Some((bd, bv, _)) => d < *bd - 1e-12 || ((d - *bd).abs() <= 1e-12 && v > *bv),
                };
                if better {
                    best = Some((d, v, full.clone()));
                }
            }
        }
        if let Some((_, _, x)) = best {
            return Some(x);
        }
        if w >= 180.0 {
            return None;
        }
        w = (2.0 * w).min(180.0);
    }
}

/// Moves the free anchors straight towards `target`, the farthest at `w` degrees.
fn move_toward(theta: &mut [f64], target: &[f64], free: &[usize], w: f64) {
    let far = free
        .iter()
        .map(|&i| (target[i] - theta[i]).abs())
        .fold(0.0, f64::max);
    if far <= w {
        for &i in free {
            theta[i] = target[i];
        }
    } else {
        let s = w / far;
        for &i in free {
            theta[i] += s * (target[i] - theta[i]);
        }
    }
}

/// A row's values besides the anchor angles and the step number.
struct RowState<'r> {
    clock: f64,
    path_t: f64,
    pos: [f64; 2],
    status: StepStatus,
    res: Option<(&'r PoseResult, f64)>,
    failed: Option<usize>,
    force: [f64; 2],
    evals: u64,
}

/// What one planning step did.
enum Flow {
    /// The platform moved on along the path.
    Tracked,
    /// The platform held (emergency stop).
    Held,
    /// Planning ends, for this reason.
    Stop(String),
}

/// The planner's state between rows.
struct Planner<'a> {
    spec: &'a TrajectorySpec,
    ev: Evaluator<'a>,
    cfg: SearchConfig,
    times: Vec<f64>,
    theta: Vec<f64>,
    rows: Vec<TrajectoryRow>,
    clock: f64,
    /// The last path pose reached, and its path time.
    held: [f64; 2],
    held_t: f64,
    failed: Option<usize>,
    /// The recovery target while in an emergency stop.
    estop: Option<Vec<f64>>,
}

impl<'a> Planner<'a> {
    fn force_at(&self, t: f64) -> [f64; 2] {
        if self.spec.centrifugal {
            let a = self.spec.path.at(t).centrifugal;
            [self.spec.mass * a[0], self.spec.mass * a[1]]
        } else {
            [0.0, 0.0]
        }
    }

    /// Appends the row of the current anchors.
    fn push(&mut self, r: RowState) {
        let spec = self.spec;
        let n = spec.n;
        let anchors: Vec<[f64; 2]> = self.theta.iter().map(|&a| spec.anchor_at(a)).collect();
        let failed = r.failed;
        self.rows.push(TrajectoryRow {
            step: self.rows.len() as u32,
            t: r.clock,
            path_t: r.path_t,
            x: r.pos[0],
            y: r.pos[1],
            status: r.status,
            anchor_deg: self.theta.clone(),
            anchor_x: anchors.iter().map(|a| a[0]).collect(),
            anchor_y: anchors.iter().map(|a| a[1]).collect(),
            // The model leaves a removed cable's entry NaN: the file records 0 N for it.
            tau: r.res.map(|(p, _)| {
                (0..n)
                    .map(|i| if Some(i) == failed { 0.0 } else { p.tau[i] })
                    .collect()
            }),
            kappa: r.res.map_or(0.0, |(p, _)| p.idx.kappa),
            ellipse_area: r.res.map(|(p, _)| p.idx.ellipse_area),
            kx: r.res.map(|(p, _)| p.idx.kx),
            ky: r.res.map(|(p, _)| p.idx.ky),
            objective: r.res.map(|(_, o)| o),
            failed_cable: failed.map(|i| i as u32 + 1),
            fx: r.force[0],
            fy: r.force[1],
            evals: r.evals,
        });
    }

    /// The start angles: as given, or the global optimum at the first pose.
    fn start(&mut self, evals: &mut u64) -> Result<Vec<f64>, TrajectoryError> {
        let spec = self.spec;
        let angles = match &spec.start {
            Start::Angles(a) => return Ok(a.clone()),
            Start::Optimal => {
                let n = spec.n;
                let global = SearchConfig {
                    samples: (self.cfg.samples * 16).max(256 * n),
                    polish: self.cfg.polish.max(8),
                    tol_deg: self.cfg.tol_deg,
                };
                let mid = vec![180.0; n];
                let all: Vec<usize> = (0..n).collect();
                let reach = Reach {
                    theta: &mid,
                    free: &all,
                    w: 180.0,
                };
                let load = Load {
                    q: spec.path.at(0.0).pos,
                    failed: None,
                    force: self.force_at(0.0),
                };
                best_in_box(&mut self.ev, &reach, &load, &global, evals)
            }
        };
        match angles {
            Some((x, _)) => Ok(x.iter().map(|a| a.rem_euclid(360.0)).collect()),
            None => {
                let q0 = spec.path.at(0.0).pos;
                Err(spec
                    .error(
                        "anchors.start",
                        format!(
                            "no anchor configuration on the rail holds the first pose ({:.4}, {:.4}) with tensions in bounds; \
                             check the cable's tau_min/tau_max and the load",
                            q0[0], q0[1]
                        ),
                    )
                    .into())
            }
        }
    }

    /// Row 0 at the first pose: tracking, or an emergency stop towards the nearest
    /// configuration that holds it; `Stop` when none does. Returns the next path index.
    fn first_row(&mut self, evals: u64) -> Result<usize, String> {
        let q0 = self.spec.path.at(0.0).pos;
        let f0 = self.force_at(0.0);
        let load = Load {
            q: q0,
            failed: None,
            force: f0,
        };
        let mut evals = evals;
        let mut row = RowState {
            clock: 0.0,
            path_t: 0.0,
            pos: q0,
            status: StepStatus::Tracking,
            res: None,
            failed: None,
            force: [0.0, 0.0],
            evals,
        };
        if let Some(r) = self.ev.eval(&self.theta, &load) {
            let o = self.ev.objective(&r);
            self.push(RowState {
                res: Some((&r, o)),
                force: f0,
                ..row
            });
            return Ok(1);
        }
        let all: Vec<usize> = (0..self.spec.n).collect();
        let theta = self.theta.clone();
        let reach = Reach {
            theta: &theta,
            free: &all,
            w: self.spec.rate_limit_deg_s * self.spec.dt,
        };
        let target = nearest_containing(&mut self.ev, &reach, &load, &self.cfg, &mut evals);
        row.evals = evals;
        match target {
            Some(tg) => {
                self.push(RowState {
                    status: StepStatus::EmergencyStop,
                    ..row
                });
                self.estop = Some(tg);
                Ok(0)
            }
            None => {
                self.push(RowState {
                    status: StepStatus::Infeasible,
                    ..row
                });
                Err(format!(
                    "no anchor configuration on the rail holds the first pose ({:.4}, {:.4})",
                    q0[0], q0[1]
                ))
            }
        }
    }

    /// The conditions of the row towards path index `j`: its clock, rate box, failure
    /// (which may start now) and load.
    fn conditions(&mut self, j: usize) -> Step {
        let spec = self.spec;
        let dt_row = if self.estop.is_some() || j == 0 {
            spec.dt
        } else {
            self.times[j] - self.times[j - 1]
        };
        let clock = self.clock + dt_row;
        let mut newly_failed = false;
        if let Some((i, tf)) = spec.failure
            && self.failed.is_none()
            && clock >= tf - 1e-9 * tf.max(1.0)
        {
            self.failed = Some(i);
            newly_failed = true;
        }
        Step {
            j,
            clock,
            w: spec.rate_limit_deg_s * dt_row,
            newly_failed,
            free: free_of(spec.n, self.failed),
            load: Load {
                q: spec.path.at(self.times[j]).pos,
                failed: self.failed,
                force: self.force_at(self.times[j]),
            },
        }
    }

    /// The row of a step with the platform held (emergency stop) at the last pose.
    fn held_row(&self, st: &Step, evals: u64) -> RowState<'static> {
        RowState {
            clock: st.clock,
            path_t: self.held_t,
            pos: self.held,
            status: StepStatus::EmergencyStop,
            res: None,
            failed: st.load.failed,
            force: [0.0, 0.0],
            evals,
        }
    }

    /// One row towards path index `j`: track the next pose when the rate-limited box
    /// holds it, else hold the platform and move the anchors towards a configuration
    /// that does.
    fn step(&mut self, j: usize) -> Flow {
        let st = self.conditions(j);
        let mut evals = 0u64;
        if self.estop.is_none() && self.track(&st, &mut evals) {
            return Flow::Tracked;
        }
        self.hold(&st, evals)
    }

    /// Moves to the best configuration of the rate box when one holds the pose.
    fn track(&mut self, st: &Step, evals: &mut u64) -> bool {
        let theta = self.theta.clone();
        let reach = Reach {
            theta: &theta,
            free: &st.free,
            w: st.w,
        };
        let Some((x, o)) = best_in_box(&mut self.ev, &reach, &st.load, &self.cfg, evals) else {
            return false;
        };
        self.theta = x;
        let r = self
            .ev
            .eval(&self.theta, &st.load)
            .expect("optimum is feasible");
        let path_t = self.times[st.j];
        self.push(RowState {
            path_t,
            pos: st.load.q,
            status: StepStatus::Tracking,
            res: Some((&r, o)),
            force: st.load.force,
            ..self.held_row(st, *evals)
        });
        self.held = st.load.q;
        self.held_t = path_t;
        self.clock = st.clock;
        true
    }

    /// Emergency stop: the platform holds while the free anchors move at the rate limit
    /// towards the nearest configuration that holds the pose (recomputed when entering
    /// and when a failure changes which anchors may move).
    fn hold(&mut self, st: &Step, mut evals: u64) -> Flow {
        if self.estop.is_none() || st.newly_failed {
            let theta = self.theta.clone();
            let reach = Reach {
                theta: &theta,
                free: &st.free,
                w: st.w,
            };
            match nearest_containing(&mut self.ev, &reach, &st.load, &self.cfg, &mut evals) {
                Some(tg) => self.estop = Some(tg),
                None => {
                    self.push(RowState {
                        status: StepStatus::Infeasible,
                        ..self.held_row(st, evals)
                    });
                    return Flow::Stop(self.unrecoverable(st));
                }
            }
        }
        let target = self.estop.clone().expect("target set above");
        move_toward(&mut self.theta, &target, &st.free, st.w);
        evals += 1;
        let recovered = self.theta == target || self.ev.eval(&self.theta, &st.load).is_some();
        self.push(self.held_row(st, evals));
        if recovered {
            self.estop = None;
        }
        self.clock = st.clock;
        Flow::Held
    }

    fn unrecoverable(&self, st: &Step) -> String {
        let q = st.load.q;
        format!(
            "at t = {} s no anchor configuration on the rail{} holds the pose ({:.4}, {:.4}) \
             with tensions in [{}, {}] N: recovery is impossible",
            st.clock,
            match st.load.failed {
                Some(i) => format!(" (cable {} failed, its anchor fixed)", i + 1),
                None => String::new(),
            },
            q[0],
            q[1],
            self.spec.cable.tau_min,
            self.spec.cable.tau_max
        )
    }
}

/// The conditions of one planning step.
struct Step {
    /// The path index aimed at.
    j: usize,
    /// The clock at the end of the step.
    clock: f64,
    /// How far each anchor may move in the step (degrees).
    w: f64,
    /// The failure starts with this step.
    newly_failed: bool,
    free: Vec<usize>,
    load: Load,
}

/// Plans the whole trajectory of a validated spec.
pub fn plan(spec: &TrajectorySpec) -> Result<Plan, TrajectoryError> {
    let ev = Evaluator::new(spec);
    // Validate the robot once (cable properties, mass, g) before any work.
    Robot::new(&ev.def)?;
    let mut p = Planner {
        spec,
        ev,
        cfg: spec.search,
        times: spec.path.step_times(spec.dt),
        theta: Vec::new(),
        rows: Vec::new(),
        clock: 0.0,
        held: spec.path.at(0.0).pos,
        held_t: 0.0,
        failed: None,
        estop: None,
    };
    let mut evals = 0u64;
    p.theta = p.start(&mut evals)?;
    p.ev.set_order(&p.theta);
    let mut j = match p.first_row(evals) {
        Ok(j) => j,
        Err(why) => {
            return Ok(Plan {
                rows: p.rows,
                stopped: Some(why),
            });
        }
    };
    let max_rows = 20 * p.times.len() + 10_000;
    let mut stopped = None;
    while j < p.times.len() {
        if p.rows.len() >= max_rows {
            stopped = Some(format!(
                "gave up after {} rows: the emergency stops do not let the platform finish the path",
                p.rows.len()
            ));
            break;
        }
        match p.step(j) {
            Flow::Tracked => j += 1,
            Flow::Held => {}
            Flow::Stop(why) => {
                stopped = Some(why);
                break;
            }
        }
    }
    Ok(Plan {
        rows: p.rows,
        stopped,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_robots::ROBOT_2T_FLAT_TOML as TEST_ROBOT_2T;

    #[test]
    fn move_toward_caps_the_largest_change() {
        let mut th = vec![0.0, 10.0, 20.0];
        move_toward(&mut th, &[9.0, 13.0, 20.0], &[0, 1], 3.0);
        // Anchor 0 is the farthest (9°): it moves exactly 3°, anchor 1 a third of its 3°.
        assert!((th[0] - 3.0).abs() < 1e-12 && (th[1] - 11.0).abs() < 1e-12);
        assert_eq!(th[2], 20.0);
        move_toward(&mut th, &[4.0, 11.5, 99.0], &[0, 1], 3.0);
        assert_eq!(th, vec![4.0, 11.5, 20.0]);
    }

    #[test]
    fn keep_order_rejects_passing_anchors() {
        let text = format!(
            r#"
name = "t"
{TEST_ROBOT_2T}[rail]
circle = {{ center = [0.0, 0.0], radius = 1.0 }}
[anchors]
start_deg = [350, 100, 200]
[path]
line = {{ from = [0.0, 0.0], to = [0.1, 0.0], duration = 2 }}
[constraints]
keep_order = true
min_gap_deg = 5
"#
        );
        let spec = TrajectorySpec::from_toml(&text).unwrap();
        let mut ev = Evaluator::new(&spec);
        ev.set_order(&[350.0, 100.0, 200.0]);
        assert!(ev.constraints_ok(&[350.0, 100.0, 200.0]));
        // Anchor 1 wraps forward past 360: still in order.
        assert!(ev.constraints_ok(&[362.0, 100.0, 200.0]));
        // Anchor 1 passes anchor 2 (at 100 + 360): rejected; and a gap of 4° < 5°.
        assert!(!ev.constraints_ok(&[470.0, 100.0, 200.0]));
        assert!(!ev.constraints_ok(&[350.0, 100.0, 104.0]));
        assert!(ev.constraints_ok(&[350.0, 100.0, 106.0]));
    }
}

#[cfg(test)]
mod planning_tests {
    use super::*;
    use crate::test_robots::ROBOT_2T_FLAT_TOML as TEST_ROBOT_2T;

    fn spec(extra: &str, path: &str) -> TrajectorySpec {
        let text = format!(
            r#"
name = "t"
{TEST_ROBOT_2T}[rail]
circle = {{ center = [0.0, 0.0], radius = 1.0 }}
[anchors]
start_deg = [45.0, 165.0, 285.0]
[path]
{path}
{extra}
"#
        );
        TrajectorySpec::from_toml(&text).unwrap()
    }

    const LINE: &str = "line = { from = [0.0, 0.0], to = [0.2, 0.1], duration = 8 }";

    #[test]
    fn directional_matches_the_models_kx_and_ky() {
        let s = spec("", LINE);
        let mut ev = Evaluator::new(&s);
        let r = ev
            .eval(
                &[45.0, 165.0, 285.0],
                &Load {
                    q: [0.05, -0.02],
                    failed: None,
                    force: [0.0, 0.0],
                },
            )
            .unwrap();
        // 1/(uᵀCu) with u = x̂ is 1/C_xx, the model's kx (1e-12 relative).
        assert!((directional(&r, [1.0, 0.0]) - r.idx.kx).abs() < 1e-12 * r.idx.kx);
        assert!((directional(&r, [0.0, 1.0]) - r.idx.ky).abs() < 1e-12 * r.idx.ky);
        // Along a diagonal it lies between the ellipse's extreme values λ_min and λ_max.
        let d = directional(&r, [0.6, 0.8]);
        let k = r.k.fixed_view::<2, 2>(0, 0).into_owned();
        let e = k.symmetric_eigenvalues();
        assert!(d >= e.min() * (1.0 - 1e-12) && d <= e.max() * (1.0 + 1e-12));
    }

    #[test]
    fn ellipse_area_objective_gives_a_larger_area_than_kappa() {
        let mean = |p: &Plan, f: &dyn Fn(&TrajectoryRow) -> f64| {
            p.rows.iter().map(f).sum::<f64>() / p.rows.len() as f64
        };
        let pk = plan(&spec("", LINE)).unwrap();
        let pa = plan(&spec("[objective]\nkind = \"ellipse_area\"", LINE)).unwrap();
        let pd = plan(&spec(
            "[objective]\nkind = \"directional\"\ndir = [1.0, 0.0]",
            LINE,
        ))
        .unwrap();
        let area = |r: &TrajectoryRow| r.ellipse_area.unwrap();
        let kx = |r: &TrajectoryRow| r.kx.unwrap();
        let kap = |r: &TrajectoryRow| r.kappa;
        assert!(mean(&pa, &area) > mean(&pk, &area));
        assert!(mean(&pd, &kx) > mean(&pk, &kx));
        assert!(mean(&pk, &kap) > mean(&pa, &kap));
        // The objective column holds the objective's value: along x̂ it is kx (1e-12 relative).
        for r in &pd.rows {
            let (o, kx) = (r.objective.unwrap(), r.kx.unwrap());
            assert!((o - kx).abs() <= 1e-12 * kx, "{o} vs {kx}");
        }
        for r in &pk.rows {
            assert_eq!(r.objective, Some(r.kappa));
        }
    }

    #[test]
    fn keep_order_holds_along_a_waypoint_path() {
        let s = spec(
            "[constraints]\nkeep_order = true\nmin_gap_deg = 20.0",
            "waypoints = { points = [[0.0, 0.0], [0.3, 0.0], [0.3, 0.3]], times = [0, 5, 10] }",
        );
        let p = plan(&s).unwrap();
        assert_eq!(p.rows.len(), 11);
        assert!(p.stopped.is_none());
        for r in &p.rows {
            assert_eq!(r.status, StepStatus::Tracking);
            // Cyclic order 1 → 2 → 3 with every gap ≥ 20° (1e-9 slack).
            let a = &r.anchor_deg;
            let g = [a[1] - a[0], a[2] - a[1], a[0] + 360.0 - a[2]];
            assert!(g.iter().all(|x| *x >= 20.0 - 1e-9), "{a:?}");
        }
        let last = p.rows.last().unwrap();
        assert!((last.x - 0.3).abs() < 1e-12 && (last.y - 0.3).abs() < 1e-12);
    }

    #[test]
    fn planning_is_deterministic() {
        let s = spec("[failure]\ncable = 2\nat = 3", LINE);
        assert_eq!(plan(&s).unwrap(), plan(&s).unwrap());
    }
}
