//! Analysis of rotor runs: Poincaré sections, continuation sweeps, the 0-1 test, spectra and
//! Lyapunov exponents. Pure functions and structs; no terminal code.

pub mod atlas;
pub mod basins;
pub mod cascade;
pub mod contact;
pub mod continuation;
pub mod full_spectrum;
pub mod k_sweep;
pub mod lyapunov;
pub mod motion;
pub mod parallel;
pub mod poincare;
pub mod point_analysis;
pub mod rub;
pub mod run_analyses;
pub mod spectrum;
pub mod sweep;
pub mod zero_one;
