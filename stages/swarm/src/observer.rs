//! Progress without printing: the swarm tells an [`Observer`] after every iteration, and the
//! observer may ask it to stop ([`crate::SwarmStatus::Stopped`]). The engine never writes to
//! stderr; a caller that wants a progress bar attaches one, throttled by [`Every`].

use crate::fitness::Fitness;

/// What the observer is told after every iteration.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    /// Iterations done.
    pub iteration: usize,
    /// Iterations in all.
    pub iterations: usize,
    /// The swarm's best so far.
    pub best: Fitness,
}

/// What an observer asks of the swarm.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Control {
    /// Go on.
    Continue,
    /// Stop after this iteration; the best so far is the answer.
    Stop,
}

/// Told of every iteration.
pub trait Observer {
    /// One iteration has been taken.
    fn observe(&mut self, progress: &Progress) -> Control;
}

/// No observer: run every iteration.
impl Observer for () {
    fn observe(&mut self, _: &Progress) -> Control {
        Control::Continue
    }
}

/// A closure is an observer.
impl<F: FnMut(&Progress) -> Control> Observer for F {
    fn observe(&mut self, progress: &Progress) -> Control {
        self(progress)
    }
}

/// Passes every `n`-th iteration, and the last, to `inner`.
pub struct Every<O> {
    /// Period, at least 1.
    pub n: usize,
    /// The observer told.
    pub inner: O,
}

impl<O: Observer> Observer for Every<O> {
    fn observe(&mut self, p: &Progress) -> Control {
        if p.iteration.is_multiple_of(self.n.max(1)) || p.iteration == p.iterations {
            self.inner.observe(p)
        } else {
            Control::Continue
        }
    }
}
