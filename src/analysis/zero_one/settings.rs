//! The `[zero_one]` section of a preset: the 0-1 test's sizes and randomness, checked with
//! errors that name the key.

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::analysis::zero_one::{CRange, ZeroOneConfig};
use crate::model::SettingError;

/// The `[zero_one]` section: the 0-1 test's sizes and randomness.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ZeroOneSettings {
    /// Series length L (samples of r every T/4).
    pub samples: usize,
    /// Largest lag n_cut of M_c(n).
    pub n_cut: usize,
    /// Number of random frequencies c.
    pub c_count: usize,
    /// Where c is drawn from: `paper` (0, π) or `gm2009` (π/5, 4π/5).
    #[serde(with = "by_name")]
    pub c_range: CRange,
    /// Seed of the random c values.
    pub seed: u64,
    /// Forcing periods run before sampling.
    pub transient_periods: usize,
    /// The removed key `statistic`: always absent (setting it is an error that says why).
    #[serde(
        default,
        skip_serializing,
        rename = "statistic",
        deserialize_with = "removed_statistic"
    )]
    pub removed_statistic: RemovedKey,
}

/// A key that rubscope no longer reads. A preset that sets it is refused with the reason, rather
/// than silently ignored or reported as unknown.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RemovedKey;

/// `zero_one.statistic` chose between M_c and Gottwald–Melbourne's D_c(n) = M_c(n) −
/// (mean φ)² (1 − cos nc)/(1 − cos c); the test standardises the series, so mean φ = 0 and
/// the two were bit-identical.
fn removed_statistic<'de, D: serde::Deserializer<'de>>(_: D) -> Result<RemovedKey, D::Error> {
    Err(serde::de::Error::custom(
        "this key was removed: the 0-1 test centres the series, so the modified D_c equals M_c \
         and the choice changed nothing; delete the line",
    ))
}

impl Default for ZeroOneSettings {
    fn default() -> Self {
        ZeroOneSettings {
            samples: 50_000,
            n_cut: 4_000,
            c_count: 100,
            c_range: CRange::Paper,
            seed: 1,
            transient_periods: 300,
            removed_statistic: RemovedKey,
        }
    }
}

impl ZeroOneSettings {
    /// The test's configuration, computing on `threads` threads.
    pub fn config(&self, threads: usize) -> ZeroOneConfig {
        ZeroOneConfig {
            n_cut: self.n_cut,
            c_count: self.c_count,
            c_range: self.c_range,
            seed: self.seed,
            threads,
        }
    }

    /// Check the settings; the error names the key.
    pub fn validate(&self) -> Result<(), SettingError> {
        let fail = |key, value: &dyn fmt::Display, rule: String| {
            Err(SettingError::new("zero_one", key, value, rule))
        };
        if self.n_cut < 2 {
            return fail("n_cut", &self.n_cut, "be at least 2".into());
        }
        if self.c_count == 0 || self.c_count > 100_000 {
            return fail("c_count", &self.c_count, "be in 1..=100000".into());
        }
        if self.samples > MAX_SAMPLES {
            return fail(
                "samples",
                &self.samples,
                format!("be at most {MAX_SAMPLES}"),
            );
        }
        if self.samples / 2 <= self.n_cut {
            return fail(
                "samples",
                &format!("samples = {}, n_cut = {}", self.samples, self.n_cut),
                "exceed 2·n_cut".into(),
            );
        }
        if self.seed > MAX_SEED {
            return Err(SettingError::new(
                "zero_one",
                "seed",
                self.seed,
                format!("be in 0..={MAX_SEED}"),
            )
            .because("a TOML integer is a signed 64-bit number"));
        }
        if self.transient_periods > 100_000_000 {
            return fail(
                "transient_periods",
                &self.transient_periods,
                "be at most 100000000".into(),
            );
        }
        Ok(())
    }
}

/// The longest series the 0-1 test takes (`zero_one.samples`, or a file's length).
pub const MAX_SAMPLES: usize = 100_000_000;

/// The largest seed: a preset is TOML, whose integers are signed 64-bit numbers.
pub const MAX_SEED: u64 = i64::MAX as u64;

/// Serde through `Display`/`FromStr`, for the enums named by a word in the TOML.
mod by_name {
    use serde::{Deserialize, Deserializer, Serializer, de::Error};
    use std::{fmt::Display, str::FromStr};

    pub fn serialize<T: Display, S: Serializer>(v: &T, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(v)
    }

    pub fn deserialize<'de, T, D>(d: D) -> Result<T, D::Error>
    where
        T: FromStr,
        T::Err: Display,
        D: Deserializer<'de>,
    {
        let s = String::deserialize(d)?;
        s.parse().map_err(D::Error::custom)
    }
}
