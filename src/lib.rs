//! cdpr: complete stiffness of planar and spatial cable-driven parallel robots, at sweep scale.
//!
//! Data flow: [`sweep`] (spec → plan → run) evaluates [`model`] poses in parallel and
//! writes through [`lake`]; [`query`], [`plot`], [`optimize`] and [`trajectory`] build on
//! the lake and the model. [`spec`] is the spec layer every spec kind reads through (one
//! error type naming file:line:field); [`numeric`] holds the search shared by the
//! optimiser and the trajectory planner. [`cli`] holds the argument types and handlers of
//! the binary.
pub mod cli;
pub mod lake;
pub mod model;
pub mod numeric;
pub mod optimize;
pub mod plot;
pub mod query;
pub mod spec;
pub mod sweep;
pub mod trajectory;
