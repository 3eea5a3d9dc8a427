//! Typed errors of robot construction. Numeric outcomes (infeasible, singular) are not errors.

/// Why a robot definition was rejected; each message says how to fix it.
#[derive(Debug, Clone, PartialEq)]
pub enum ModelError {
    NotFinite {
        field: String,
        value: f64,
    },
    NotPositive {
        field: String,
        value: f64,
    },
    Negative {
        field: String,
        value: f64,
    },
    TensionBounds {
        cable: usize,
        tau_min: f64,
        tau_max: f64,
    },
    TooFewCables {
        kind: &'static str,
        needed: usize,
        got: usize,
    },
    TooManyCables {
        got: usize,
        max: usize,
    },
    CoincidentAnchor {
        cable: usize,
    },
    DuplicateAnchor {
        cable: usize,
        other: usize,
    },
    AttachOn2T {
        cable: usize,
    },
    AttachOn3T {
        cable: usize,
    },
    FailureIndex {
        cable: usize,
        n: usize,
    },
    AlreadyFailed {
        existing: String,
    },
    FailureSyntax {
        text: String,
    },
    /// A wrench-set box interval with lo > hi (component from 1).
    SetInterval {
        component: usize,
        lo: f64,
        hi: f64,
    },
    /// A wrench-set vertex list that is empty or too long.
    SetVertexCount {
        got: usize,
        max: usize,
    },
    /// A wrench-set vertex (from 1) with the wrong number of components.
    SetVertexLength {
        vertex: usize,
        got: usize,
        want: usize,
    },
    /// A wrench set whose offsets do not have 2, 3 or 6 components.
    SetComponents {
        got: usize,
    },
    InertiaLength {
        kind: &'static str,
        want: usize,
        got: usize,
    },
    InertiaNotPd,
    CableCount {
        field: &'static str,
        want: usize,
        got: usize,
    },
}

impl std::fmt::Display for ModelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::NotFinite { field, value } => {
                write!(f, "{field} is {value}: it must be a finite number")
            }
            Self::NotPositive { field, value } => write!(f, "{field} is {value}: it must be > 0"),
            Self::Negative { field, value } => write!(f, "{field} is {value}: it must be >= 0"),
            Self::TensionBounds {
                cable,
                tau_min,
                tau_max,
            } => write!(
                f,
                "cable {cable}: tau_min = {tau_min} > tau_max = {tau_max}; swap them or widen the range"
            ),
            Self::TooFewCables { kind, needed, got } => write!(
                f,
                "a {kind} robot needs at least {needed} cables (n >= M+1 for redundancy), got {got}; add cables"
            ),
            Self::TooManyCables { got, max } => write!(
                f,
                "{got} cables is more than the supported maximum of {max}"
            ),
            Self::CoincidentAnchor { cable } => write!(
                f,
                "cable {cable}: anchor and attachment coincide (cable length 0) at the reference pose; move the anchor"
            ),
            Self::DuplicateAnchor { cable, other } => write!(
                f,
                "cable {cable}: the anchor coincides with the anchor of cable {other}; move one of them"
            ),
            Self::AttachOn2T { cable } => write!(
                f,
                "cable {cable}: attach is given for a 2T (point-mass) robot; remove it or use kind = \"1r2t\""
            ),
            Self::AttachOn3T { cable } => write!(
                f,
                "cable {cable}: attach is given for a 3T (point-mass) robot; remove it or use kind = \"3r3t\""
            ),
            Self::FailureIndex { cable, n } => write!(
                f,
                "failure names cable {cable}, but the robot has cables 1..={n}; use a cable number in that range"
            ),
            Self::AlreadyFailed { existing } => write!(
                f,
                "the robot already has a failure ({existing}); apply one failure to the intact robot"
            ),
            Self::FailureSyntax { text } => write!(
                f,
                "failure mode '{text}' is not understood; write \"none\", \"cable:I\" or \"motor:I@L\" (I from 1, L in metres)"
            ),
            Self::SetInterval { component, lo, hi } => write!(
                f,
                "wrench set component {component}: lo = {lo} > hi = {hi}; write the interval as [lo, hi]"
            ),
            Self::SetVertexCount { got, max } => {
                write!(f, "a wrench set has {got} vertices; give 1 to {max}")
            }
            Self::SetVertexLength { vertex, got, want } => write!(
                f,
                "wrench set vertex {vertex} has {got} components; give the kind's {want}"
            ),
            Self::SetComponents { got } => write!(
                f,
                "a wrench set with {got} components; a kind has 2, 3 or 6"
            ),
            Self::InertiaLength { kind, want: 0, .. } => write!(
                f,
                "platform.inertia is given for a {kind} (point-mass) robot; remove it"
            ),
            Self::InertiaLength { kind, want, got } => write!(
                f,
                "platform.inertia has {got} numbers, a {kind} robot takes {want} ({})",
                if *want == 1 {
                    "I_zz in kg m^2"
                } else {
                    "[Ixx, Iyy, Izz, Ixy, Ixz, Iyz] in kg m^2"
                }
            ),
            Self::InertiaNotPd => write!(
                f,
                "platform.inertia is not positive definite; give the inertia tensor about the centre of mass (diagonal entries > 0, products of inertia small enough)"
            ),
            Self::CableCount { field, want, got } => write!(
                f,
                "{field} has {got} entries for a robot with {want} cables; give one per cable"
            ),
        }
    }
}

impl std::error::Error for ModelError {}
