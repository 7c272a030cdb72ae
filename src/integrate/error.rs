//! Why a step could not be taken ([`IntegrationError`]), the bounds that decide it
//! ([`DIVERGENCE_BOUND`], [`MAX_TRIALS_PER_STEP`]) and the check of a new state against them.

/// Why a step could not be taken.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum IntegrationError {
    /// The state became NaN or infinite at time t.
    NonFinite { t: f64 },
    /// The state grew beyond [`DIVERGENCE_BOUND`] at time t.
    Diverged { t: f64 },
    /// The error control asked for a step below the resolution of t.
    StepSizeUnderflow { t: f64, h: f64 },
    /// [`MAX_TRIALS_PER_STEP`] trial steps from time t were all rejected.
    TrialBudget { t: f64 },
}

impl std::fmt::Display for IntegrationError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            IntegrationError::NonFinite { t } => {
                write!(f, "the state became non-finite at t = {t:.6}")
            }
            IntegrationError::Diverged { t } => write!(
                f,
                "the state diverged (|y| > {DIVERGENCE_BOUND:e}) at t = {t:.6}"
            ),
            IntegrationError::StepSizeUnderflow { t, h } => write!(
                f,
                "the step size fell to {h:.3e} at t = {t:.6} (the problem is too stiff or singular)"
            ),
            IntegrationError::TrialBudget { t } => write!(
                f,
                "no step from t = {t:.6} was accepted in {MAX_TRIALS_PER_STEP} trials (the problem is too stiff or singular)"
            ),
        }
    }
}

impl std::error::Error for IntegrationError {}

impl IntegrationError {
    /// The same error with its time shifted by `dt` (local to absolute time).
    pub fn shifted(self, dt: f64) -> Self {
        match self {
            IntegrationError::NonFinite { t } => IntegrationError::NonFinite { t: t + dt },
            IntegrationError::Diverged { t } => IntegrationError::Diverged { t: t + dt },
            IntegrationError::StepSizeUnderflow { t, h } => {
                IntegrationError::StepSizeUnderflow { t: t + dt, h }
            }
            IntegrationError::TrialBudget { t } => IntegrationError::TrialBudget { t: t + dt },
        }
    }
}

/// The work budget of one accepted step: trial steps [`Dopri5::step`] may take before it gives
/// up (in t, with [`IntegrationError::TrialBudget`]; on the layer clock, by going on in t). Each
/// rejection shrinks the step by at least 10 %, so about 300 trials take a step from a period
/// down to the resolution of t; the budget only bounds what a fault in that rule would spin.
///
/// [`Dopri5::step`]: super::Dopri5::step
pub const MAX_TRIALS_PER_STEP: u32 = 1024;

/// A state component beyond this magnitude counts as divergence.
pub const DIVERGENCE_BOUND: f64 = 1e8;

/// Whether a new state is usable: `Ok` when every component is finite and within
/// [`DIVERGENCE_BOUND`] in magnitude.
#[inline(always)]
pub(super) fn finite_and_bounded<const N: usize>(y: &[f64; N]) -> Result<(), bool> {
    // Err(true): non-finite, Err(false): too large.
    let mut m = 0.0f64;
    for v in y {
        if !v.is_finite() {
            return Err(true);
        }
        m = m.max(v.abs());
    }
    if m > DIVERGENCE_BOUND {
        Err(false)
    } else {
        Ok(())
    }
}
