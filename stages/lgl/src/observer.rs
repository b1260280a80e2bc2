//! Progress without printing: the SQP tells an [`Observer`] after every iteration, and the
//! observer may ask it to stop ([`crate::SqpStatus::Stopped`]). The engine itself never writes
//! to stderr; a caller that wants a log attaches one, throttled by [`Every`].

use serde::{Deserialize, Serialize};

/// One line of the iteration log, as the observer is told it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct IterationLog {
    /// Iteration number (from 1).
    pub iteration: usize,
    /// Final time after the step.
    pub tf: f64,
    /// Largest constraint violation before the step.
    pub violation: f64,
    /// KKT stationarity residual before the step.
    pub kkt: f64,
    /// Step length taken.
    pub step: f64,
    /// Infinity norm of the QP step.
    pub step_norm: f64,
    /// The proximal weight for the next QP.
    pub proximal: f64,
    /// The QP needed elastic slacks.
    pub elastic: bool,
}

/// What an observer asks of the solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Control {
    /// Go on.
    Continue,
    /// Stop now; the solve ends with status `Stopped` and the current iterate.
    Stop,
}

/// Told of every SQP iteration.
pub trait Observer {
    /// One iteration has been taken.
    fn observe(&mut self, entry: &IterationLog) -> Control;
}

/// No observer: go on to the end.
impl Observer for () {
    fn observe(&mut self, _: &IterationLog) -> Control {
        Control::Continue
    }
}

/// A closure is an observer.
impl<F: FnMut(&IterationLog) -> Control> Observer for F {
    fn observe(&mut self, entry: &IterationLog) -> Control {
        self(entry)
    }
}

/// Passes every `n`-th iteration (and the first) to `inner`: a log line per iteration is too
/// many once the solve is fast.
pub struct Every<O> {
    /// Period, at least 1.
    pub n: usize,
    /// The observer told.
    pub inner: O,
}

impl<O: Observer> Observer for Every<O> {
    fn observe(&mut self, entry: &IterationLog) -> Control {
        if entry.iteration == 1 || entry.iteration.is_multiple_of(self.n.max(1)) {
            self.inner.observe(entry)
        } else {
            Control::Continue
        }
    }
}
