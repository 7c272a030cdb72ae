//! What a step reports back: where it ended ([`StepOutcome`]) and the work it cost ([`Stats`]),
//! shared by both steppers.

/// Counters of work done by a stepper.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Right-hand-side evaluations.
    pub rhs_evals: u64,
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected steps (error too large, or a non-finite stage).
    pub rejected: u64,
    /// Steps ended on the switching surface.
    pub events: u64,
}

impl Stats {
    /// Trial steps taken, accepted or rejected.
    pub fn trials(&self) -> u64 {
        self.accepted + self.rejected
    }
}

impl std::ops::AddAssign for Stats {
    fn add_assign(&mut self, o: Stats) {
        self.rhs_evals += o.rhs_evals;
        self.accepted += o.accepted;
        self.rejected += o.rejected;
        self.events += o.events;
    }
}

/// Where an accepted step ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepOutcome {
    /// Before `t_limit`, off the switching surface: the error control chose the step.
    Interior,
    /// On the switching surface (before `t_limit`, or at it when the two coincide).
    OnSurface,
    /// At `t_limit`.
    AtLimit,
}
