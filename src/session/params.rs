//! The editable parameters, as every face names, steps, formats and checks them: the rows of
//! the explorer's parameter panel, the value editor, and the list of changes a saved preset
//! and a figure's caption give ("μ 0.200 → 0.300"). A parameter is added in one place.

use crate::model::Param;
use crate::preset::Preset;

/// `v` with `decimals` decimals, never "-0.000" (a value stepped down to zero can land a
/// rounding error below it).
pub fn fixed(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => s,
    }
}

/// How a parameter steps with ←/→.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Step {
    /// Add ± this amount.
    Add(f64),
    /// Add ± this whole number.
    Int(f64),
    /// Multiply or divide by 10^(1/this) (one step per 1/this decade).
    Log(f64),
}

/// How a parameter is read from and written into a [`Preset`].
#[derive(Clone, Copy, Debug)]
pub enum Field {
    /// A real number.
    Real {
        get: fn(&Preset) -> f64,
        set: fn(&mut Preset, f64),
    },
    /// A count: typed values are rounded, negative ones refused.
    Whole {
        get: fn(&Preset) -> usize,
        set: fn(&mut Preset, usize),
    },
}

/// How a parameter's value is written in the panel and the editor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// This many decimals.
    Fixed(usize),
    /// A whole number.
    Whole,
    /// A power of ten, as `1e-8`.
    Exponent,
}

/// One editable parameter: the row of the parameter panel, the value editor and the list of
/// changes all read it, so a parameter is added in one place.
#[derive(Clone, Copy, Debug)]
pub struct ParamSpec {
    /// Shown in the panel.
    pub label: &'static str,
    /// The preset key (`section.key`) that `field` reads and writes; the tests check the two
    /// agree against the saved TOML (nothing else needs it: the panel shows `label`).
    pub key: &'static str,
    pub step: Step,
    pub format: Format,
    pub field: Field,
}

/// The parameter panel, top to bottom.
pub const PARAMS: &[ParamSpec] = &[
    ParamSpec {
        label: Param::Omega.symbol(),
        key: "model.omega",
        step: Step::Add(0.01),
        format: Format::Fixed(3),
        field: Field::Real {
            get: |p| p.model.omega,
            set: |p, v| p.model.omega = v,
        },
    },
    ParamSpec {
        label: Param::U.symbol(),
        key: "model.u",
        step: Step::Add(0.005),
        format: Format::Fixed(3),
        field: Field::Real {
            get: |p| p.model.u,
            set: |p, v| p.model.u = v,
        },
    },
    ParamSpec {
        label: Param::Zeta.symbol(),
        key: "model.zeta",
        step: Step::Add(0.01),
        format: Format::Fixed(3),
        field: Field::Real {
            get: |p| p.model.zeta,
            set: |p, v| p.model.zeta = v,
        },
    },
    ParamSpec {
        label: Param::G.symbol(),
        key: "model.g",
        step: Step::Add(0.02),
        format: Format::Fixed(3),
        field: Field::Real {
            get: |p| p.model.g,
            set: |p, v| p.model.g = v,
        },
    },
    ParamSpec {
        label: Param::Mu.symbol(),
        key: "model.mu",
        step: Step::Add(0.01),
        format: Format::Fixed(3),
        field: Field::Real {
            get: |p| p.model.mu,
            set: |p, v| p.model.mu = v,
        },
    },
    ParamSpec {
        label: Param::OmegaS.symbol(),
        key: "model.omega_s",
        step: Step::Add(5.0),
        format: Format::Fixed(1),
        field: Field::Real {
            get: |p| p.model.omega_s,
            set: |p, v| p.model.omega_s = v,
        },
    },
    ParamSpec {
        label: Param::Gamma.symbol(),
        key: "model.gamma",
        step: Step::Add(0.05),
        format: Format::Fixed(3),
        field: Field::Real {
            get: |p| p.model.gamma,
            set: |p, v| p.model.gamma = v,
        },
    },
    ParamSpec {
        label: "ω from",
        key: "sweep.from",
        step: Step::Add(0.1),
        format: Format::Fixed(3),
        field: Field::Real {
            get: |p| p.sweep.from,
            set: |p, v| p.sweep.from = v,
        },
    },
    ParamSpec {
        label: "ω to",
        key: "sweep.to",
        step: Step::Add(0.1),
        format: Format::Fixed(3),
        field: Field::Real {
            get: |p| p.sweep.to,
            set: |p, v| p.sweep.to = v,
        },
    },
    ParamSpec {
        label: "steps",
        key: "sweep.steps",
        step: Step::Int(10.0),
        format: Format::Whole,
        field: Field::Whole {
            get: |p| p.sweep.steps,
            set: |p, v| p.sweep.steps = v,
        },
    },
    ParamSpec {
        label: "transient periods",
        key: "sweep.transient_periods",
        step: Step::Int(10.0),
        format: Format::Whole,
        field: Field::Whole {
            get: |p| p.sweep.transient_periods,
            set: |p, v| p.sweep.transient_periods = v,
        },
    },
    ParamSpec {
        label: "recorded periods",
        key: "sweep.record_periods",
        step: Step::Int(10.0),
        format: Format::Whole,
        field: Field::Whole {
            get: |p| p.sweep.record_periods,
            set: |p, v| p.sweep.record_periods = v,
        },
    },
    ParamSpec {
        label: "tolerance",
        key: "integrator.rtol",
        step: Step::Log(1.0),
        format: Format::Exponent,
        // One tolerance sets both the relative and the absolute one.
        field: Field::Real {
            get: |p| p.integrator.rtol,
            set: |p, v| {
                p.integrator.rtol = v;
                p.integrator.atol = v;
            },
        },
    },
];

/// Index of ω in [`PARAMS`].
pub const OMEGA: usize = 0;

impl ParamSpec {
    /// The value in `preset`.
    pub fn get(&self, p: &Preset) -> f64 {
        match self.field {
            Field::Real { get, .. } => get(p),
            Field::Whole { get, .. } => get(p) as f64,
        }
    }

    /// A copy of `preset` with the value set (whole numbers are rounded), or why it is not
    /// admissible.
    pub fn set(&self, p: &Preset, v: f64) -> Result<Preset, String> {
        if !v.is_finite() {
            return Err(format!("{} must be a finite number", self.label));
        }
        let mut q = p.clone();
        match self.field {
            Field::Real { set, .. } => set(&mut q, v),
            Field::Whole { .. } if v < 0.0 => {
                return Err(format!("{} must not be negative", self.label));
            }
            Field::Whole { set, .. } => set(&mut q, v.round() as usize),
        }
        q.validate()?;
        Ok(q)
    }

    /// The value after `n` steps (negative: down).
    pub fn stepped(&self, v: f64, n: i32) -> f64 {
        match self.step {
            Step::Add(d) => {
                let x = v + d * n as f64;
                // Keep decimal steps on the decimal grid (0.1 + 0.2 shows as 0.3).
                (x / d).round() * d
            }
            Step::Int(d) => (v + d * n as f64).max(0.0),
            Step::Log(per_decade) => v * 10f64.powf(n as f64 / per_decade),
        }
    }

    /// The value as shown in the panel.
    pub fn format(&self, v: f64) -> String {
        match self.format {
            Format::Whole => format!("{}", v as u64),
            Format::Exponent => format!("{v:.0e}"),
            // Never "-0.000" (a value stepped down to zero can land a rounding error below).
            Format::Fixed(decimals) => fixed(v, decimals),
        }
    }
}
