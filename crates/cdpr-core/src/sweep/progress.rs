//! Progress reports of a sweep run.

/// Progress reports of a run; `poses` is called from worker threads.
pub trait Progress: Sync {
    /// The run starts: jobs and poses this run will compute.
    fn start(&self, _jobs: u64, _poses: u64) {}
    /// `n` more poses evaluated.
    fn poses(&self, _n: u64) {}
    /// `n` more jobs finished (their batch handed to the writer).
    fn jobs(&self, _n: u64) {}
}

/// No progress output.
pub struct NoProgress;
impl Progress for NoProgress {}
