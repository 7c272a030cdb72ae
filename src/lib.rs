//! rubscope: rub-impact dynamics of a Jeffcott rotor with a fractional-power contact force.
//!
//! The library is everything but the two faces (the explorer and the command line, in the
//! binary); it has no terminal code. Its modules, in layers from the bottom: the computational
//! core (fastmath to analysis), then presets, then the file formats and figures, then the
//! worker and the benchmarks, then the session; no layer imports one above it
//! (`tests/layers.rs` checks it).
//!
//! - [`fastmath`]: the small numeric kernels on the integrator's hot path (sin/cos of the
//!   forcing phase).
//! - [`model`]: the equations of motion, [`model::Params`] with their admissible ranges, and
//!   [`model::Param`], the one vocabulary of parameter names.
//! - [`integrate`]: Dormand–Prince 5(4) with contact events on r = 1, dense output and the layer
//!   clock; fixed-step RK4 for comparison.
//! - [`simulate`]: period-by-period runs of the rotor, work budgets, cancellation.
//! - [`orbit`]: periodic orbits by shooting (variational equations, period map, Floquet
//!   multipliers, Newton) and their continuation in any parameter (branches, bifurcations,
//!   branch switching, the family).
//! - [`analysis`]: the quasistatic continuation engine (the sweep and the atlas rows), Poincaré
//!   sections, the 0-1 test, spectra, Lyapunov exponents, K–ω, the chaos atlas, the words for a
//!   motion.
//! - [`preset`]: TOML presets (model, sweep, integrator, 0-1 settings) on top of the core.
//! - [`io`]: the one atomic file writer ([`io::AtomicFile`]) and every file format the program
//!   writes (sweep, orbit, spectrum, 0-1, K–ω, family, Floquet, the atlas file and sidecar).
//! - [`figure`]: publication figures (SVG, PNG) drawn from plain slices of computed data.
//! - [`worker`]: fully specified jobs run on their own threads, results streamed over channels.
//! - [`bench`]: the measurements `rubscope bench` prints.
//! - [`session`]: the one engine behind every face: parameters → jobs → results, the headless
//!   driver of `render` and `figure`, and the figures of what the explorer shows.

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
