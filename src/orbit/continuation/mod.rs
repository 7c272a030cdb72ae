//! Pseudo-arclength continuation of periodic orbits, detection and location of their
//! bifurcations, and branch switching at period doublings.
//!
//! A branch of period-k orbits is the curve G(x, p) = P^k(x; p) − x = 0 in (x, q), q = p/s with
//! s = |to − from| (so the whole parameter range is one unit of arclength, on the scale of the
//! state). From a point u = (x, q) with unit tangent τ, the predictor is u + Δs·τ and the
//! corrector solves
//!
//! ```text
//!     P^k(x; p) − x = 0,    τ·(u − u_pred) = 0
//! ```
//!
//! whose bordered Jacobian is `[[DP^k − I, ∂P^k/∂q], [τᵀ]]`, DP^k and ∂P^k/∂q from one integration
//! of the variational equations with the parameter sensitivity ([`ParamVariational`](crate::orbit::shoot::ParamVariational)). The
//! corrector takes up to 8 Broyden steps from the previous point's Jacobian (each needs only
//! P^k), then up to `max_corrector_iterations` Newton steps with that integration at every
//! iterate (`Ctx::correct`). Because the extended system stays regular at a fold, the branch
//! passes folds and turns back. The step Δs grows by 1.3 after a corrector that converged in ≤ 5
//! iterations (Broyden's and Newton's together), shrinks by 0.7 after one that took more than 7,
//! and halves after one that failed (or turned the tangent by more than ~37°, or moved the state
//! by more than 0.2): near contact changes the map is only piecewise smooth and the corrector
//! struggles, and the step shrinks there. A branch ends with a stated reason: the range end, the
//! point budget, Newton failing at the smallest step (named where the last point and the map
//! just beyond it show why: a grazing, a contact-count change, a fold or a non-smooth boundary,
//! `ending`), or cancellation; a point that did not converge is never recorded.
//!
//! Between consecutive points, sign changes of test functions detect
//!
//! * period doubling: det(DP^k + I) = Π(μᵢ + 1) (a real multiplier through −1);
//! * fold: the parameter component of the tangent (a turning point; a multiplier through +1);
//! * Neimark–Sacker: Π_{i<j}(μᵢμⱼ − 1) (a complex pair through |μ| = 1; a sign change where no
//!   complex pair is on the circle is a neutral saddle and is discarded);
//! * grazing: max r − 1 over the orbit (it starts or stops touching the stator) and min r − 1
//!   (permanent contact starts to lift off);
//! * contact changes: the number of contact intervals per orbit changes with neither of the above.
//!
//! Each is located by the Illinois variant of regula falsi (bisection for the contact count) on the
//! arclength between the two points, every trial point being a corrected branch point (started on
//! the bracket's chord; for grazing and contact changes without its monodromy), until the bracket
//! is at most `locate_tolerance` wide in the parameter or in arclength (where the map jumps) or 40
//! trials were spent. The reported `accuracy` is the final bracket's half-width in the parameter
//! (never better than the integration tolerance allows: near the zero the test function is as
//! noisy as the map; two branches through different points can place the same doubling 1e-7
//! apart at the default tolerance).
//!
//! At a period doubling the period-2k branch is switched onto by pseudo-arclength along the
//! eigenvector of the multiplier −1 with the parameter free ([`switch_at_period_doubling`]).
//!
//! One idea per file: [`settings`] (the run's settings), [`branch`] (branches, bifurcations, the
//! family, and the queries on them), `corrector` (the predictor–corrector, Broyden then
//! Newton), [`arclength`] (the arclength step along one branch), `ending` (why a branch whose
//! corrector gave up ended, in terms of the dynamics), `events` (the test functions
//! and the location of their zeros), `overlap` (whether an orbit lies on a branch), [`switch`]
//! (branch switching at a period doubling), [`family`] (the whole family: its jobs and seeds),
//! `budget` (which branches the budget goes to, wave by wave) and `exec` (the threads that
//! run the waves). Every public item keeps its path `crate::orbit::continuation::X` through the
//! re-exports below.

pub mod arclength;
pub mod branch;
mod budget;
mod corrector;
mod ending;
mod events;
mod exec;
pub mod family;
mod overlap;
pub mod settings;
pub mod switch;

/// The periodic attractors of a full sweep, the seeds of a complete family.
pub use crate::orbit::seeds::sweep_attractors;
pub use arclength::continue_branch;
pub use branch::{Bifurcation, BifurcationKind, Branch, BranchEnd, BranchPoint, Dropped, Family};
pub use family::{FamilyProgress, run_family, run_family_seeded};
pub use settings::ContinuationSettings;
pub use switch::switch_at_period_doubling;

#[cfg(test)]
mod tests;
