//! Progress reporting from long stages, without tying stages to a terminal library.

/// Receives progress of a long stage; implementations must be cheap and thread-safe.
pub trait Progress: Sync {
    /// Work done so far, 0..1.
    fn set(&self, fraction: f32);

    /// Whether the caller asks the stage to stop at its next safe point (e.g. on SIGINT);
    /// stages that can stop part-way read it between their steps.
    fn stop_requested(&self) -> bool {
        false
    }
}

/// Progress that goes nowhere (tests, non-terminal output).
#[derive(Clone, Copy, Debug, Default)]
pub struct NoProgress;

impl Progress for NoProgress {
    fn set(&self, _fraction: f32) {}
}
