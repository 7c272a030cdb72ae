//! Multistability: every attractor at a parameter, its basin on a slice of the stroboscopic
//! section, and how likely each is.
//!
//! * [`slice`]: the 2-D slice of the section at forcing phase 0 whose cells are the starts;
//! * [`mapper`]: which attractor a start goes to (recurrences of the stroboscopic map, a table
//!   of attractors found on the fly, shooting for slowly converging orbits);
//! * [`attractor`]: how an attractor is described and told apart from another;
//! * [`map`]: the slice mapped row by row (the row is the unit of work, of the file and of a
//!   shard);
//! * [`assemble`]: the rows made one map: one attractor table, fractions, entropy, integrity;
//! * [`measures`]: basin entropy (Daza et al. 2016) and the integrity factor (Lenci & Rega);
//! * [`fractions`]: basin fractions across ω with the attractors matched from ω to ω.
//!
//! Pure computation: no terminal code, no files.

pub mod assemble;
pub mod attractor;
pub mod fractions;
pub mod map;
pub mod mapper;
pub mod measures;
pub mod slice;
#[cfg(test)]
mod tests;

pub use assemble::{Attractor, BasinMap, assemble, describe};
pub use attractor::{AttractorKind, Found};
pub use map::{BasinProblem, BasinRow};
pub use mapper::{BasinSettings, Mapper};
pub use measures::{ENTROPY_BOX, Entropy};
pub use slice::{Coord, Slice, SliceAxis};
