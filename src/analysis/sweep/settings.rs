//! The `[sweep]` settings — the ω grid ω_i = from + i (to − from)/(steps − 1), the transient and
//! the record at each grid point — and the [`Direction`] a continuation visits the grid in.

use serde::{Deserialize, Serialize};

use crate::analysis::continuation::record::{DEFAULT_RECORDING, Recording};
use crate::model::{OMEGA_MAX, OMEGA_MIN, SettingError, short_number};

/// Limits that keep a sweep's memory bounded (steps × record_periods points are kept).
pub const MAX_STEPS: usize = 100_000;
/// See [`MAX_STEPS`].
pub const MAX_RECORD_PERIODS: usize = 100_000;
/// A transient longer than this is a typing error, not a transient.
pub const MAX_TRANSIENT_PERIODS: usize = 100_000_000;

/// The `[sweep]` section of a preset.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SweepSettings {
    /// Lowest ω of the grid.
    pub from: f64,
    /// Highest ω of the grid.
    pub to: f64,
    /// Number of grid points (including both ends).
    pub steps: usize,
    /// Forcing periods discarded at each ω before recording.
    pub transient_periods: usize,
    /// Stroboscopic points recorded at each ω.
    pub record_periods: usize,
    /// The transient ends early once the stroboscopic state repeats with a period ≤ 16 to within
    /// this (see [`Simulation::settle`](crate::simulate::Simulation::settle)); 0 runs every
    /// transient period.
    pub settle_tolerance: f64,
    /// How each ω's section is recorded once its transient has settled ([`Recording`]).
    pub recording: Recording,
}

impl Default for SweepSettings {
    fn default() -> Self {
        SweepSettings {
            from: 2.0,
            to: 6.5,
            steps: 451,
            transient_periods: 300,
            record_periods: 200,
            settle_tolerance: 1e-9,
            recording: DEFAULT_RECORDING,
        }
    }
}

/// The direction of a continuation sweep.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    /// ω increasing.
    Up,
    /// ω decreasing.
    Down,
}

impl Direction {
    /// Both directions, up first.
    pub const BOTH: [Direction; 2] = [Direction::Up, Direction::Down];
}

impl std::fmt::Display for Direction {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Direction::Up => "up",
            Direction::Down => "down",
        })
    }
}

impl SweepSettings {
    /// Check the settings; the error names the key.
    pub fn validate(&self) -> Result<(), SettingError> {
        let fail = |key, value: &dyn std::fmt::Display, rule: &str| {
            Err(SettingError::new("sweep", key, value, rule))
        };
        for (key, v) in [("from", self.from), ("to", self.to)] {
            if !v.is_finite() || !(OMEGA_MIN..=OMEGA_MAX).contains(&v) {
                return Err(SettingError::new(
                    "sweep",
                    key,
                    short_number(v),
                    format!("be a finite number in [{OMEGA_MIN}, {OMEGA_MAX}]"),
                )
                .because("the range of model.omega"));
            }
        }
        if self.from >= self.to {
            return Err(SettingError::new(
                "sweep",
                "from",
                format!("from = {}, to = {}", self.from, self.to),
                "be below sweep.to",
            )
            .because("the range is empty or reversed"));
        }
        if self.steps < 2 {
            return fail("steps", &self.steps, "be at least 2");
        }
        if self.steps > MAX_STEPS {
            return fail("steps", &self.steps, &format!("be at most {MAX_STEPS}"));
        }
        if self.record_periods == 0 {
            return fail("record_periods", &self.record_periods, "be at least 1");
        }
        if self.record_periods > MAX_RECORD_PERIODS {
            return fail(
                "record_periods",
                &self.record_periods,
                &format!("be at most {MAX_RECORD_PERIODS}"),
            );
        }
        if self.transient_periods > MAX_TRANSIENT_PERIODS {
            return fail(
                "transient_periods",
                &self.transient_periods,
                &format!("be at most {MAX_TRANSIENT_PERIODS}"),
            );
        }
        if !(self.settle_tolerance.is_finite() && (0.0..1.0).contains(&self.settle_tolerance)) {
            return fail("settle_tolerance", &self.settle_tolerance, "be in [0, 1)");
        }
        Ok(())
    }

    /// The i-th grid point ω_i = from + i (to − from)/(steps − 1).
    pub fn omega_at(&self, i: usize) -> f64 {
        if self.steps < 2 {
            return self.from;
        }
        self.from + (self.to - self.from) * i as f64 / (self.steps - 1) as f64
    }

    /// The grid in the order a sweep in `direction` visits it, as (grid index, ω).
    pub fn grid(&self, direction: Direction) -> impl Iterator<Item = (usize, f64)> + '_ {
        let n = self.steps;
        (0..n).map(move |k| {
            let i = match direction {
                Direction::Up => k,
                Direction::Down => n - 1 - k,
            };
            (i, self.omega_at(i))
        })
    }
}
