//! Time steppers for ẏ = f(t, y) with a switching surface s(y) = 0.
//!
//! * [`Dopri5`]: the adaptive Dormand–Prince 5(4) pair with PI step-size control and Hairer's
//!   fourth-order dense output (Hairer, Nørsett & Wanner, *Solving ODEs I*, II.4–II.6; `dopri5.f`).
//! * [`Rk4`]: classical fixed-step Runge–Kutta 4 with cubic Hermite dense output, for comparison.
//!
//! The rotor's contact force `(r − 1)^γ` has an unbounded derivative at r = 1, so a step that
//! straddles the contact surface sees a right-hand side that is only C⁰ there. [`Dopri5`] therefore
//! locates every sign change of the switching function s(y) (after each accepted step, on the dense
//! output at the step's end and at three interior points, so brief contacts inside one step are seen
//! too), then retakes the step so that it ends exactly on the surface. Every step then lies on one
//! side of the surface. From the free side the step that reaches the surface is aimed at it (the
//! motion is smooth up to it). Inside, the boundary layers next to the surface, where the force
//! behaves like (r − 1)^γ and no step in t is smooth, are stepped on the system's layer clock
//! ρ = (r − 1)^(1/q), in which the motion is analytic ([`System::layer_rhs`]); elsewhere, and for
//! systems without a clock, the error control grades the steps geometrically towards the surface.
//!
//! [`System::layer_rhs`]: crate::model::System::layer_rhs
//!
//! The steppers own their scratch buffers: a step allocates nothing.
//!
//! Who owns what:
//!
//! * `outcome`: [`StepOutcome`] (where a step ended) and [`Stats`] (the work it cost);
//! * `error`: [`IntegrationError`], [`DIVERGENCE_BOUND`], [`MAX_TRIALS_PER_STEP`];
//! * `tableau`: the Dormand–Prince coefficients and the dense-output formulas;
//! * `controller`: the PI step-size controller;
//! * `crossing`: [`first_crossing`], the root bracketing that locates an event inside a step;
//! * `dopri5`: the [`Dopri5`] stepper — its driver (`mod.rs`), trial step (`trial`), error norm
//!   and judgement (`control`), contact events (`events`), dense output (`dense`) and layer
//!   clock (`clock`);
//! * `rk4`: the [`Rk4`] stepper;
//! * `integrator`: [`Method`] and [`Integrator`], the stepper chosen at run time.

// Index loops over the components read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

mod controller;
mod crossing;
mod dopri5;
mod error;
mod integrator;
mod outcome;
mod rk4;
mod tableau;

pub use self::crossing::first_crossing;
pub use self::dopri5::Dopri5;
pub use self::error::{DIVERGENCE_BOUND, IntegrationError, MAX_TRIALS_PER_STEP};
pub use self::integrator::{Integrator, Method};
pub use self::outcome::{Stats, StepOutcome};
pub use self::rk4::Rk4;

#[cfg(test)]
mod tests;
