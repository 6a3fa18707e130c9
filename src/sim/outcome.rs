//! How a run ended and who receives what it produces.

use super::StepRecord;
use crate::output::{Frame, OutputError};

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    /// Reached `t_end` or `max_steps`.
    Completed,
    /// Stopped by the stop flag (Ctrl-C).
    Interrupted,
    /// Stopped by a stop rule; the message says which, where and when.
    Failed(String),
}

impl Status {
    /// `completed`, `interrupted` or `failed`.
    pub fn label(&self) -> &'static str {
        match self {
            Status::Completed => "completed",
            Status::Interrupted => "interrupted",
            Status::Failed(_) => "failed",
        }
    }
}

/// Summary of a finished run.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// How it ended.
    pub status: Status,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time reached [s].
    pub t: f64,
    /// Wall time [s].
    pub wall_s: f64,
    /// Frames handed to the observer.
    pub frames: u64,
    /// Lone fluid particles taken out after leaving the domain.
    pub removed: usize,
}

/// Receives what a run produces. Errors stop the run.
pub trait Observer {
    /// A particle frame (the initial state, every output interval, and the last state).
    fn frame(&mut self, frame: &Frame) -> Result<(), OutputError>;
    /// The diagnostics record of one step.
    fn step(&mut self, t: f64, record: &StepRecord) -> Result<(), OutputError>;
    /// Progress after each step.
    fn progress(&mut self, _t: f64, _dt: f64, _t_end: f64, _step: u64) {}
    /// True when the observer stores checkpoints ([`Observer::checkpoint`]), so the run makes them.
    fn keeps_checkpoints(&self) -> bool {
        false
    }
    /// Receives the encoded state after step `step` at time `t` ([`super::Simulation::checkpoint`]).
    fn checkpoint(&mut self, _t: f64, _step: u64, _state: &[u8]) -> Result<(), OutputError> {
        Ok(())
    }
}

/// An observer that keeps nothing (for tests and benchmarks).
pub struct Discard;

impl Observer for Discard {
    fn frame(&mut self, _: &Frame) -> Result<(), OutputError> {
        Ok(())
    }
    fn step(&mut self, _: f64, _: &StepRecord) -> Result<(), OutputError> {
        Ok(())
    }
}
