//! rubscope: rub-impact dynamics of a Jeffcott rotor with a fractional-power contact force.
//!
//! The library is the pure simulation and analysis core (no terminal code): [`model`] (the
//! equations), [`integrate`] (the steppers), [`simulate`] (period-by-period runs of the rotor),
//! [`analysis`] (Poincaré sections, continuation sweeps, the 0-1 test, spectra, Lyapunov exponents),
//! [`orbit`] (periodic orbits, Floquet multipliers, continuation), [`preset`] (TOML configuration),
//! [`figure`] (publication figures drawn from computed data), [`io`] (the one atomic file writer
//! every output goes through) and [`worker`] (jobs run on their own threads, results streamed
//! over channels).

pub mod analysis;
pub mod bench;
pub mod fastmath;
pub mod figure;
pub mod integrate;
pub mod io;
pub mod model;
pub mod orbit;
pub mod preset;
pub mod session;
pub mod simulate;
pub mod worker;
