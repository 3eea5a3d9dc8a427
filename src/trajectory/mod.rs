//! trajectory (to be written).
