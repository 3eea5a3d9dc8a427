//! plot (to be written).
