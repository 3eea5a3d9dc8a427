//! Small numeric tools shared by the optimiser and the trajectory planner: the bounded
//! pattern search ([`pattern`]) and the angular distance on a circle.
pub mod pattern;

pub use pattern::{Accept, Outcome, PatternSearch, Poll, Probe, pattern_search};

/// The angular distance between two angles in degrees, the shorter way round, in [0, 180].
pub fn angular_distance(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angular_distance_wraps() {
        // Exact: every value below is a small integer in degrees.
        assert_eq!(angular_distance(10.0, 350.0), 20.0);
        assert_eq!(angular_distance(0.0, 180.0), 180.0);
        assert_eq!(angular_distance(-30.0, 30.0), 60.0);
        assert_eq!(angular_distance(725.0, 5.0), 0.0);
    }
}
