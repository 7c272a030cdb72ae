//! The settings of a continuation run: the parameter and its range, the arclength steps, the
//! budgets of points, corrector iterations and branches, the location tolerance, and how far the
//! period-doubling cascades are followed.

use serde::Serialize;

use crate::model::Params;
use crate::orbit::{MAX_ORBIT_PERIOD, OrbitError, Param};

/// Settings of a continuation run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ContinuationSettings {
    /// The parameter continued in.
    pub param: Param,
    /// Where the range starts (the first orbit is found here).
    pub from: f64,
    /// Where the range ends.
    pub to: f64,
    /// Initial step in the scaled arclength (the whole range is 1).
    pub ds: f64,
    /// Smallest step before the branch ends with a Newton failure.
    pub ds_min: f64,
    /// Largest step.
    pub ds_max: f64,
    /// Points per branch.
    pub max_points: usize,
    /// Newton iterations per point, after the corrector's Broyden steps (at most 8).
    pub max_corrector_iterations: usize,
    /// Width (in the parameter) to which bifurcations are located.
    pub locate_tolerance: f64,
    /// Longest period followed through the period-doubling cascade (branch switching stops there,
    /// and a branch whose doubling would exceed it ends at that doubling: [`BranchEnd::CascadeEnd`](super::BranchEnd::CascadeEnd)).
    pub max_period: usize,
    /// Switch onto the period-2k branch at every period doubling.
    pub switch_branches: bool,
    /// Seed further branches from a coarse up-and-down sweep of this many points (0: none).
    pub seed_steps: usize,
    /// Branches per family.
    pub max_branches: usize,
}

impl Default for ContinuationSettings {
    fn default() -> Self {
        ContinuationSettings {
            param: Param::Omega,
            from: 2.0,
            to: 6.5,
            ds: 0.005,
            ds_min: 1e-5,
            ds_max: 0.02,
            max_points: 2000,
            max_corrector_iterations: 8,
            locate_tolerance: 1e-7,
            max_period: 16,
            switch_branches: true,
            seed_steps: 0,
            max_branches: 24,
        }
    }
}

impl ContinuationSettings {
    /// Check the settings against `base` (the parameters the range applies to); the error names
    /// the setting.
    pub fn validate(&self, base: &Params) -> Result<(), OrbitError> {
        let err = |m: String| Err(OrbitError::Input(m));
        if !self.from.is_finite() || !self.to.is_finite() {
            return err(format!(
                "the range must be finite (got from = {}, to = {})",
                self.from, self.to
            ));
        }
        if self.from == self.to {
            return err(format!(
                "the range is empty (from = to = {}); give two different values",
                self.from
            ));
        }
        for v in [self.from, self.to] {
            self.param.with(base, v).validate().map_err(|e| {
                OrbitError::Input(format!(
                    "the range end {}: {e}",
                    crate::model::short_number(v)
                ))
            })?;
        }
        if !(self.ds_min > 0.0
            && self.ds_min <= self.ds
            && self.ds <= self.ds_max
            && self.ds_max <= 0.5)
        {
            return err(format!(
                "the arclength steps must satisfy 0 < ds_min ≤ ds ≤ ds_max ≤ 0.5 (got {}, {}, {})",
                self.ds_min, self.ds, self.ds_max
            ));
        }
        if self.max_points == 0 || self.max_points > 1_000_000 {
            return err(format!(
                "max_points must be in 1..=1000000 (got {})",
                self.max_points
            ));
        }
        if !(self.locate_tolerance > 0.0 && self.locate_tolerance.is_finite()) {
            return err("locate_tolerance must be > 0".into());
        }
        if self.max_period == 0 || self.max_period > MAX_ORBIT_PERIOD {
            return err(format!(
                "max_period must be in 1..={MAX_ORBIT_PERIOD} (got {})",
                self.max_period
            ));
        }
        if self.seed_steps == 1 || self.seed_steps > 10_000 {
            return err(format!(
                "seed_steps must be 0 or in 2..=10000 (got {})",
                self.seed_steps
            ));
        }
        Ok(())
    }

    /// The arclength scale s = |to − from| of the parameter (q = p/s).
    pub(in crate::orbit) fn scale(&self) -> f64 {
        (self.to - self.from).abs()
    }

    /// The range as (lower end, upper end).
    pub(in crate::orbit) fn range(&self) -> (f64, f64) {
        (self.from.min(self.to), self.from.max(self.to))
    }
}
