//! PNG plots.
pub mod trajectory;
