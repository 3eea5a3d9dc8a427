//! lake (to be written).
