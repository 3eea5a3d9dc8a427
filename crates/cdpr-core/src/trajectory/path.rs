//! Platform paths: a straight line, a circle, or timed waypoints (piecewise linear).
use std::f64::consts::PI;

/// A platform path parameterised by time `t ∈ [0, duration]` (seconds).
#[derive(Clone, Debug, PartialEq)]
pub enum Path {
    /// Uniform motion from `from` to `to`.
    Line {
        from: [f64; 2],
        to: [f64; 2],
        duration: f64,
    },
    /// Uniform motion on a circle, starting at angle `start_deg`, `turns` revolutions.
    Circle {
        center: [f64; 2],
        radius: f64,
        start_deg: f64,
        ccw: bool,
        turns: f64,
        duration: f64,
    },
    /// Linear interpolation between `points[i]` reached at `times[i]` (`times[0] = 0`).
    Waypoints {
        points: Vec<[f64; 2]>,
        times: Vec<f64>,
    },
}

/// Position, velocity and centrifugal acceleration of the path at one time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathPoint {
    pub pos: [f64; 2],
    pub vel: [f64; 2],
    /// `v²/r_c` along the outward normal (m/s²); zero on straight segments.
    pub centrifugal: [f64; 2],
}

impl Path {
    /// Total time of the path in seconds.
    pub fn duration(&self) -> f64 {
        match self {
            Path::Line { duration, .. } | Path::Circle { duration, .. } => *duration,
            Path::Waypoints { times, .. } => *times.last().unwrap_or(&0.0),
        }
    }

    /// The path at time `t` (clamped to `[0, duration]`).
    pub fn at(&self, t: f64) -> PathPoint {
        let t = t.clamp(0.0, self.duration());
        match self {
            Path::Line { from, to, duration } => {
                let s = t / duration;
                let vel = [(to[0] - from[0]) / duration, (to[1] - from[1]) / duration];
                PathPoint {
                    pos: [
                        from[0] + s * (to[0] - from[0]),
                        from[1] + s * (to[1] - from[1]),
                    ],
                    vel,
                    centrifugal: [0.0, 0.0],
                }
            }
            Path::Circle {
                center,
                radius,
                start_deg,
                ccw,
                turns,
                duration,
            } => {
                let omega = if *ccw { 1.0 } else { -1.0 } * 2.0 * PI * turns / duration;
                let a = start_deg.to_radians() + omega * t;
                let (s, c) = a.sin_cos();
                PathPoint {
                    pos: [center[0] + radius * c, center[1] + radius * s],
                    vel: [-radius * omega * s, radius * omega * c],
                    centrifugal: [omega * omega * radius * c, omega * omega * radius * s],
                }
            }
            Path::Waypoints { points, times } => {
                if times.len() < 2 {
                    return PathPoint {
                        pos: points[0],
                        vel: [0.0, 0.0],
                        centrifugal: [0.0, 0.0],
                    };
                }
                let k = times
                    .iter()
                    .position(|&ti| ti >= t)
                    .unwrap_or(times.len() - 1)
                    .max(1);
                let (t0, t1) = (times[k - 1], times[k]);
                let (p0, p1) = (points[k - 1], points[k]);
                let s = (t - t0) / (t1 - t0);
                PathPoint {
                    pos: [p0[0] + s * (p1[0] - p0[0]), p0[1] + s * (p1[1] - p0[1])],
                    vel: [(p1[0] - p0[0]) / (t1 - t0), (p1[1] - p0[1]) / (t1 - t0)],
                    centrifugal: [0.0, 0.0],
                }
            }
        }
    }

    /// The step times `0, dt, 2dt, …` (each `i*dt`), plus the end time when `dt` does not divide it.
    pub fn step_times(&self, dt: f64) -> Vec<f64> {
        let d = self.duration();
        let n = (d / dt * (1.0 + 1e-12)).floor() as usize;
        let mut out: Vec<f64> = (0..=n).map(|i| i as f64 * dt).collect();
        if d - n as f64 * dt > 1e-9 * d.max(1.0) {
            out.push(d);
        }
        out
    }

    /// Points of the path for drawing (a polyline of at most `n` + corner points).
    pub fn polyline(&self, n: usize) -> Vec<[f64; 2]> {
        match self {
            Path::Waypoints { points, .. } => points.clone(),
            _ => {
                let d = self.duration();
                (0..=n)
                    .map(|i| self.at(d * i as f64 / n as f64).pos)
                    .collect()
            }
        }
    }

    /// Largest distance from `c` of any point of the path (exact: lines and polylines are
    /// convex hulls of their vertices; the circle's farthest point is on the line through
    /// its centre).
    pub fn max_distance_from(&self, c: [f64; 2]) -> f64 {
        let dist = |p: [f64; 2]| (p[0] - c[0]).hypot(p[1] - c[1]);
        match self {
            Path::Line { from, to, .. } => dist(*from).max(dist(*to)),
            Path::Circle { center, radius, .. } => dist(*center) + radius,
            Path::Waypoints { points, .. } => points.iter().map(|p| dist(*p)).fold(0.0, f64::max),
        }
    }

    /// The short spelling used in plot titles.
    pub fn describe(&self) -> String {
        match self {
            Path::Line { from, to, duration } => format!(
                "line ({:.2},{:.2})→({:.2},{:.2}) in {duration} s",
                from[0], from[1], to[0], to[1]
            ),
            Path::Circle {
                center,
                radius,
                ccw,
                duration,
                ..
            } => format!(
                "circle r={radius} about ({:.2},{:.2}) {} in {duration} s",
                center[0],
                center[1],
                if *ccw { "ccw" } else { "cw" }
            ),
            Path::Waypoints { points, .. } => format!("{} waypoints", points.len()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_endpoints_and_speed() {
        let p = Path::Line {
            from: [-0.5, -0.5],
            to: [0.5, 0.5],
            duration: 50.0,
        };
        assert_eq!(p.at(0.0).pos, [-0.5, -0.5]);
        let e = p.at(50.0).pos;
        assert!((e[0] - 0.5).abs() < 1e-15 && (e[1] - 0.5).abs() < 1e-15);
        let m = p.at(25.0).pos;
        assert!(m[0].abs() < 1e-15 && m[1].abs() < 1e-15);
        assert_eq!(p.at(3.0).centrifugal, [0.0, 0.0]);
        assert_eq!(p.step_times(1.0).len(), 51);
        assert_eq!(p.step_times(1.0)[37], 37.0);
    }

    #[test]
    fn circle_start_direction_and_centrifugal() {
        let p = Path::Circle {
            center: [0.0, 0.0],
            radius: 0.5,
            start_deg: 270.0,
            ccw: true,
            turns: 1.0,
            duration: 180.0,
        };
        let s = p.at(0.0);
        assert!(s.pos[0].abs() < 1e-12 && (s.pos[1] + 0.5).abs() < 1e-12);
        // Counter-clockwise from the bottom: moving towards +x.
        assert!(s.vel[0] > 0.0 && s.vel[1].abs() < 1e-15);
        // |a| = v²/r, outward (same direction as the position).
        let v = s.vel[0].hypot(s.vel[1]);
        let a = s.centrifugal[0].hypot(s.centrifugal[1]);
        assert!(
            (a - v * v / 0.5).abs() < 1e-15,
            "a = {a}, v²/r = {}",
            v * v / 0.5
        );
        assert!(s.centrifugal[1] < 0.0);
        // A quarter of the way round: at (0.5, 0) to 1e-12.
        let q = p.at(45.0).pos;
        assert!((q[0] - 0.5).abs() < 1e-12 && q[1].abs() < 1e-12);
        assert!((p.max_distance_from([0.0, 0.0]) - 0.5).abs() < 1e-15);
    }

    #[test]
    fn waypoints_interpolate_and_partial_last_step() {
        let p = Path::Waypoints {
            points: vec![[0.0, 0.0], [0.2, 0.0], [0.2, 0.3]],
            times: vec![0.0, 2.0, 5.0],
        };
        let q = p.at(1.0).pos;
        assert!((q[0] - 0.1).abs() < 1e-15 && q[1] == 0.0);
        let r = p.at(3.5).pos;
        assert!((r[0] - 0.2).abs() < 1e-15 && (r[1] - 0.15).abs() < 1e-15);
        assert_eq!(p.step_times(2.0), vec![0.0, 2.0, 4.0, 5.0]);
    }
}
