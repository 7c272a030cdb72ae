//! The stroboscopic map P^k with its monodromy DP^k, Newton's method for its fixed points, and
//! their Floquet multipliers.
//!
//! One idea per file:
//!
//! * [`variational`]: the rotor with its variational equations Φ̇ = J(y)Φ ([`Variational`]), and
//!   with the sensitivity to one parameter ([`ParamVariational`]);
//! * [`period_map`](mod@period_map): one application of P^k, with DP^k and ∂P^k/∂q when asked
//!   for, and both by central differences;
//! * [`floquet`]: the multipliers (eigenvalues of DP^k) and real eigenvectors;
//! * [`newton`]: fixed points of P^k by damped Newton ([`FixedPoint`], [`newton_fixed_point`],
//!   [`find_orbit`]).
//!
//! Every public item keeps its path `crate::orbit::shoot::X` through the re-exports below.

use crate::model::DIM;

pub mod floquet;
pub mod newton;
pub mod period_map;
pub mod variational;

pub use floquet::{floquet_multipliers, real_eigenvector, spectral_radius};
pub use newton::{FixedPoint, find_orbit, newton_fixed_point};
pub(crate) use newton::{max_norm_diff, shorter_period};
pub use period_map::{
    PeriodMap, monodromy_by_differences, period_map, period_map_with_sensitivity,
    sensitivity_by_differences,
};
pub use variational::{PARAM_VAR_DIM, ParamVariational, VAR_DIM, Variational};

/// A 4×4 matrix, row-major.
pub type Matrix = [[f64; DIM]; DIM];

#[cfg(test)]
mod tests;
