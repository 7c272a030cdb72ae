//! A basin map: every cell of a [`Slice`] mapped to its attractor, row by row.
//!
//! Every row is one piece of work with its own [`Mapper`], started from the same table of
//! seeds: the attractors of the *probes*, a fixed coarse sub-grid of the slice
//! ([`PROBES`] × [`PROBES`] cells, mapped first by one mapper). A row's result depends only on
//! the problem and the row's index, never on the threads, a shard or an interruption, so a row
//! is the unit of the basin file, of its resumption, its shards and their merge (as the atlas's
//! row is). The rows' own attractors are made one table by [`super::assemble`].

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::attractor::Found;
use super::mapper::{BasinSettings, Known, Mapper};
use super::slice::Slice;
use crate::model::Params;
use crate::simulate::{CancelToken, IntegratorSettings, SimError};

/// The probes along each axis.
pub const PROBES: usize = 6;

/// What a basin map is of: the rotor, the integrator, the mapper's settings and the slice.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BasinProblem {
    pub params: Params,
    pub integrator: IntegratorSettings,
    pub settings: BasinSettings,
    pub slice: Slice,
}

/// One finished row: the attractors its cells went to (this row's numbering) and each cell's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BasinRow {
    /// The row's index j.
    pub row: usize,
    /// Its value y_j.
    pub y: f64,
    /// The attractors the row's cells went to.
    pub attractors: Vec<Found>,
    /// For each cell i, the index of its attractor in `attractors`.
    pub cells: Vec<u32>,
    /// Periods integrated over the row.
    pub periods: u64,
}

impl BasinProblem {
    /// The cell indices (i, j) of the probes: evenly spread, both ends included.
    pub fn probe_cells(&self) -> Vec<(usize, usize)> {
        let pick = |n: usize| -> Vec<usize> {
            let m = PROBES.min(n);
            let mut v: Vec<usize> = (0..m)
                .map(|a| (a * (n - 1) + (m - 1) / 2) / (m - 1).max(1))
                .collect();
            v.dedup();
            v
        };
        let (xs, ys) = (pick(self.slice.x.count), pick(self.slice.y.count));
        ys.iter()
            .flat_map(|&j| xs.iter().map(move |&i| (i, j)))
            .collect()
    }

    /// The seeds' table: the probes mapped by one mapper, in order.
    pub fn seeds(&self, cancel: &CancelToken) -> Result<Vec<Known>, SimError> {
        let mut mapper = Mapper::new(&self.params, &self.integrator, &self.settings);
        for (i, j) in self.probe_cells() {
            mapper.map(&self.slice.initial_state(i, j), cancel)?;
        }
        Ok(mapper.table().to_vec())
    }

    /// Row `j`, mapped cell by cell by a mapper started from `seeds`.
    pub fn row(
        &self,
        j: usize,
        seeds: &[Known],
        cancel: &CancelToken,
    ) -> Result<BasinRow, SimError> {
        let mut mapper =
            Mapper::new(&self.params, &self.integrator, &self.settings).with_table(seeds.to_vec());
        let mut cells = Vec::with_capacity(self.slice.x.count);
        let mut periods = 0u64;
        for i in 0..self.slice.x.count {
            let outcome = mapper.map(&self.slice.initial_state(i, j), cancel)?;
            periods += outcome.periods as u64;
            cells.push(outcome.attractor);
        }
        // Keep only the attractors the row's cells went to, numbered by first use.
        let mut used: Vec<usize> = Vec::new();
        let cells = cells
            .into_iter()
            .map(|a| {
                let at = used.iter().position(|&u| u == a).unwrap_or_else(|| {
                    used.push(a);
                    used.len() - 1
                });
                at as u32
            })
            .collect();
        let table = mapper.table();
        Ok(BasinRow {
            row: j,
            y: self.slice.y.value_at(j),
            attractors: used.iter().map(|&a| table[a].found.clone()).collect(),
            cells,
            periods,
        })
    }

    /// The rows `rows` on `threads` threads (0: all cores), `on_row` called from the threads as
    /// each finishes (in any order). Stops at cancellation.
    pub fn run_rows(
        &self,
        rows: &[usize],
        seeds: &[Known],
        threads: usize,
        cancel: &CancelToken,
        on_row: &(dyn Fn(BasinRow) + Sync),
    ) -> Result<(), SimError> {
        let threads = if threads == 0 {
            crate::analysis::parallel::default_threads()
        } else {
            threads
        };
        let pool = crate::analysis::parallel::pool(threads)
            .map_err(|e| SimError::Internal(format!("cannot start the basin threads: {e}")))?;
        pool.install(|| {
            rows.par_iter().with_max_len(1).try_for_each(|&j| {
                let row = self.row(j, seeds, cancel)?;
                on_row(row);
                Ok(())
            })
        })
    }
}
