//! Layout optimisation: a seeded, thread-count-independent GA ([`ga`]) over the swept
//! fields of a sweep spec, a local pattern-search polish ([`polish`]).
pub mod ga;
pub mod polish;
pub mod run;
pub mod spec;
