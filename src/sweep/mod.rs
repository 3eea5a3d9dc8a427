//! sweep (to be written).
