//! Typed errors of robot construction. Numeric outcomes (infeasible, singular) are not errors.
use thiserror::Error;

/// Why a robot definition was rejected; each message says how to fix it.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ModelError {
    #[error("{field} is {value}: it must be a finite number")]
    NotFinite { field: String, value: f64 },
    #[error("{field} is {value}: it must be > 0")]
    NotPositive { field: String, value: f64 },
    #[error("{field} is {value}: it must be >= 0")]
    Negative { field: String, value: f64 },
    #[error(
        "cable {cable}: tau_min = {tau_min} > tau_max = {tau_max}; swap them or widen the range"
    )]
    TensionBounds {
        cable: usize,
        tau_min: f64,
        tau_max: f64,
    },
    #[error(
        "a {kind} robot needs at least {needed} cables (n >= M+1 for redundancy), got {got}; add cables"
    )]
    TooFewCables {
        kind: &'static str,
        needed: usize,
        got: usize,
    },
    #[error("{got} cables is more than the supported maximum of {max}")]
    TooManyCables { got: usize, max: usize },
    #[error(
        "cable {cable}: anchor and attachment coincide (cable length 0) at the reference pose; move the anchor"
    )]
    CoincidentAnchor { cable: usize },
    #[error(
        "cable {cable}: the anchor coincides with the anchor of cable {other}; move one of them"
    )]
    DuplicateAnchor { cable: usize, other: usize },
    #[error(
        "cable {cable}: attach is given for a 2T (point-mass) robot; remove it or use kind = \"1r2t\""
    )]
    AttachOn2T { cable: usize },
    #[error(
        "cable {cable}: attach is given for a 3T (point-mass) robot; remove it or use kind = \"3r3t\""
    )]
    AttachOn3T { cable: usize },
    #[error(
        "failure names cable {cable}, but the robot has cables 1..={n}; use a cable number in that range"
    )]
    FailureIndex { cable: usize, n: usize },
    #[error("the robot already has a failure ({existing}); apply one failure to the intact robot")]
    AlreadyFailed { existing: String },
    #[error(
        "failure mode '{text}' is not understood; write \"none\", \"cable:I\" or \"motor:I@L\" (I from 1, L in metres)"
    )]
    FailureSyntax { text: String },
}
