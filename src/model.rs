//! The rub-impact Jeffcott rotor with a fractional-power contact force.
//!
//! Non-dimensional rotor centre in polar coordinates (r, θ), time t, rotation speed ω
//! (Litak & Sawicki, Eqs. 1–2):
//!
//! ```text
//!     r̈ + 2ζṙ + (1 − θ̇²) r = uω² cos(ωt − θ) − g′ sin θ − f_r
//!     r θ̈ + 2(ṙ + ζ r) θ̇   = uω² sin(ωt − θ) − g′ cos θ − f_t
//!     f_r = ω_s (r − 1)^γ,  f_t = μ f_r   when r ≥ 1;   f_r = f_t = 0 otherwise.
//! ```
//!
//! The paper's text prints `(1 − θ̇) r` in the radial equation; the centripetal term is θ̇², as the
//! Cartesian derivation below gives (and as the polar form of the Cartesian equations must read).
//!
//! We integrate in Cartesian coordinates (x, y, ẋ, ẏ), which have no singularity at r = 0:
//!
//! ```text
//!     ẍ + 2ζẋ + x = uω² cos ωt + F_x
//!     ÿ + 2ζẏ + y = uω² sin ωt − g′ + F_y
//!     F = −f_r e_r − f_t e_θ,   e_r = (x, y)/r,   e_θ = (−y, x)/r
//! ```
//!
//! Parameters: u — unbalance (mass eccentricity over clearance), ζ — damping ratio, g′ — gravity,
//! μ — dry-friction coefficient, ω_s — stator stiffness, γ — contact exponent (the paper uses 3/4 and
//! notes that the real value depends on the materials), ω — rotation speed over the natural frequency.
//! Because g′ > 1 in the paper, gravity alone presses the rotor into the stator: at low speed contact is
//! the normal state and r − 1 is of order 1e-3.

use serde::{Deserialize, Serialize};

/// Dimension of the Cartesian state (x, y, ẋ, ẏ).
pub const DIM: usize = 4;

/// The Cartesian state (x, y, ẋ, ẏ).
pub type State = [f64; DIM];

/// A first-order system ẏ = f(t, y) with an optional switching surface s(y) = 0 at which f is not
/// smooth. Integrators place a step boundary where s changes sign.
pub trait System<const N: usize> {
    /// Write ẏ = f(t, y) into `dy`.
    fn rhs(&self, t: f64, y: &[f64; N], dy: &mut [f64; N]);

    /// The switching function s(y); the right-hand side is smooth where s keeps its sign.
    /// `None` means the system is smooth everywhere.
    fn switching(&self, _y: &[f64; N]) -> Option<f64> {
        None
    }

    /// The rate ds/dt = ∇s(y)·ẏ, given the state and its derivative, if the system knows it. It
    /// lets the integrator skip the search for a brief excursion across the surface inside a step
    /// when s moves away from the surface at both ends of the step.
    fn switching_rate(&self, _y: &[f64; N], _dy: &[f64; N]) -> Option<f64> {
        None
    }

    /// The exponent q of the system's boundary-layer clock ρ = d^(1/q), d the depth beyond the
    /// switching surface (s > 0), if it has one (see [`System::layer_rhs`]).
    fn layer_exponent(&self) -> Option<f64> {
        None
    }

    /// The right-hand side on the layer clock: dy/dρ = f(t, y)·dt/dρ written into `dy`, with the
    /// depth taken as d = ρ^q rather than from y (the two agree along the solution, and ρ^q keeps
    /// a right-hand side of the form d^γ smooth in ρ where it is not smooth in t). Returns
    /// dt/dρ = qρ^(q−1)/ḋ, or `None` where the clock is not usable (ḋ = 0, or no clock).
    fn layer_rhs(&self, _t: f64, _y: &[f64; N], _rho: f64, _dy: &mut [f64; N]) -> Option<f64> {
        None
    }

    /// The depth d beyond the switching surface, its rate ḋ and acceleration d̈, from the state
    /// and its time derivative, for the systems with a layer clock.
    fn layer_coordinates(&self, _y: &[f64; N], _dy: &[f64; N]) -> Option<[f64; 3]> {
        None
    }

    /// Move a state that a layer clock has brought to depth 0 onto the free side of the surface
    /// (it is there to within the clock's drift of the depth from ρ^q, a fraction of the local
    /// error), so that the free side is where the state is.
    fn to_free_side(&self, _y: &mut [f64; N]) {}
}

/// The model's physical parameters (the `[model]` section of a preset).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// Unbalance u.
    pub u: f64,
    /// Damping ratio ζ.
    pub zeta: f64,
    /// Gravity g′.
    pub g: f64,
    /// Dry-friction coefficient μ.
    pub mu: f64,
    /// Stator stiffness ω_s.
    pub omega_s: f64,
    /// Contact exponent γ in f_r = ω_s (r − 1)^γ.
    pub gamma: f64,
    /// Rotation speed ω.
    pub omega: f64,
}

impl Params {
    /// The paper's parameters: u = 0.125, ζ = 0.6, g′ = 1.962, μ = 0.2, ω_s = 240, γ = 3/4, at ω = 3.6.
    pub const PAPER: Params = Params {
        u: 0.125,
        zeta: 0.6,
        g: 1.962,
        mu: 0.2,
        omega_s: 240.0,
        gamma: 0.75,
        omega: 3.6,
    };

    /// The forcing period T = 2π/ω.
    pub fn period(&self) -> f64 {
        std::f64::consts::TAU / self.omega
    }

    /// The same parameters at another rotation speed.
    pub fn with_omega(&self, omega: f64) -> Params {
        Params { omega, ..*self }
    }

    /// Check the physical admissibility of every parameter; the error names the key, the
    /// admissible range and why (see [`Params::RANGES`]).
    pub fn validate(&self) -> Result<(), ParamError> {
        for (range, value) in Param::ALL.map(|p| (p.range(), p.get(self))) {
            if !value.is_finite() || !(range.min..=range.max).contains(&value) {
                return Err(ParamError {
                    key: range.key,
                    value,
                    range: *range,
                });
            }
        }
        Ok(())
    }

    /// The admissible range of each parameter, in the order u, ζ, g′, μ, ω_s, γ, ω (that of
    /// [`Param::ALL`]; [`Param::range`] picks one; the keys are [`Param::name`]). They bound
    /// the cost of a forcing period (the explicit integrator's steps shrink like 1/ζ and like
    /// the period's length 2π/ω) and keep the values physical for a non-dimensional rotor.
    pub const RANGES: [Range; 7] = [
        Range {
            key: Param::U.name(),
            min: 0.0,
            max: 10.0,
            why: "u is the unbalance over the clearance (the paper's: 0.125)",
        },
        Range {
            key: Param::Zeta.name(),
            min: 0.0,
            max: 10.0,
            why: "ζ is a damping ratio: 1 is critical damping, and past 10 the integrator's steps shrink like 1/ζ for nothing new",
        },
        Range {
            key: Param::G.name(),
            min: -100.0,
            max: 100.0,
            why: "g′ is gravity over shaft stiffness × clearance (the paper's: 1.962)",
        },
        Range {
            key: Param::Mu.name(),
            min: 0.0,
            max: 2.0,
            why: "μ is a dry-friction coefficient: real material pairs stay below about 1.5",
        },
        Range {
            key: Param::OmegaS.name(),
            min: 1e-3,
            max: 1e8,
            why: "ω_s is the stator's stiffness over the shaft's (the paper's: 240): below 1e-3 there is no stator, above 1e8 the contact is rigid to rounding",
        },
        Range {
            key: Param::Gamma.name(),
            min: 0.1,
            max: 10.0,
            why: "γ is the contact law's exponent (Hertz: 1.5, the paper's: 0.75)",
        },
        Range {
            key: Param::Omega.name(),
            min: OMEGA_MIN,
            max: OMEGA_MAX,
            why: "ω is the rotation speed over the natural frequency: outside, the forcing period 2π/ω is longer than 630 or shorter than 0.063",
        },
    ];
}

/// The slowest rotation speed ω of a run or a sweep (see [`Params::RANGES`]).
pub const OMEGA_MIN: f64 = 0.01;
/// The fastest rotation speed ω of a run or a sweep.
pub const OMEGA_MAX: f64 = 100.0;

/// A number for a message: plain between 1e-3 and 1e6, else in scientific notation (1e-300,
/// not three hundred zeros).
pub fn short_number(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-3..1e6).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// The admissible values of one parameter, and why.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// The `[model]` key.
    pub key: &'static str,
    pub min: f64,
    pub max: f64,
    /// Why the range is what it is (one clause, for the error message).
    pub why: &'static str,
}

impl std::fmt::Display for Range {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "in [{}, {}]",
            short_number(self.min),
            short_number(self.max)
        )
    }
}

impl Default for Params {
    fn default() -> Self {
        Params::PAPER
    }
}

/// A parameter outside its admissible range.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamError {
    /// The `[model]` key at fault.
    pub key: &'static str,
    /// The offending value.
    pub value: f64,
    /// What the value must satisfy, and why.
    pub range: Range,
}

impl std::fmt::Display for ParamError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        SettingError::from(self.clone()).fmt(f)
    }
}

impl From<ParamError> for SettingError {
    fn from(e: ParamError) -> Self {
        if e.value.is_finite() {
            SettingError::new(
                "model",
                e.key,
                short_number(e.value),
                format!("be {}", e.range),
            )
            .because(e.range.why)
        } else {
            SettingError::new("model", e.key, e.value, format!("be finite, {}", e.range))
        }
    }
}

/// A preset setting outside its admissible values, as data: the `[section]` and key, the value
/// as given, the rule it breaks and, where it helps, why the rule is what it is. The TOML layer
/// maps (section, key) to the line that set it; the command line maps it to the flag that set it
/// (see [`SettingError::message_for`]).
#[derive(Clone, Debug, PartialEq)]
pub struct SettingError {
    /// The preset section: `model`, `sweep`, `integrator` or `zero_one`.
    pub section: &'static str,
    /// The key within the section.
    pub key: &'static str,
    /// The offending value (or values, e.g. `from = 5, to = 3`), as shown.
    pub value: String,
    /// What the value must do, e.g. `be in [0, 10]` or `exceed 2·n_cut`.
    pub rule: String,
    /// Why, in one clause.
    pub why: Option<&'static str>,
}

impl SettingError {
    pub fn new(
        section: &'static str,
        key: &'static str,
        value: impl std::fmt::Display,
        rule: impl Into<String>,
    ) -> SettingError {
        SettingError {
            section,
            key,
            value: value.to_string(),
            rule: rule.into(),
            why: None,
        }
    }

    /// The same error with a reason.
    pub fn because(mut self, why: &'static str) -> SettingError {
        self.why = Some(why);
        self
    }

    /// `section.key`, as `--set` takes it.
    pub fn name(&self) -> String {
        format!("{}.{}", self.section, self.key)
    }

    /// The message, naming the setting `name` (a flag, or [`SettingError::name`]).
    pub fn message_for(&self, name: &str) -> String {
        let mut m = format!("{name} must {} (got {})", self.rule, self.value);
        if let Some(why) = self.why {
            m.push_str(": ");
            m.push_str(why);
        }
        m
    }
}

impl std::fmt::Display for SettingError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message_for(&self.name()))
    }
}

impl std::error::Error for SettingError {}

/// The message of a setting error, for callers that show text (the explorer's parameter rows).
impl From<SettingError> for String {
    fn from(e: SettingError) -> String {
        e.to_string()
    }
}

impl std::error::Error for ParamError {}

/// The penetration law s ↦ s^γ, with fast paths for the exponents people actually use.
#[derive(Clone, Copy, Debug, PartialEq)]
enum PowerLaw {
    Linear,
    Sqrt,
    ThreeQuarters,
    ThreeHalves,
    General(f64),
}

impl PowerLaw {
    fn new(gamma: f64) -> Self {
        match gamma {
            1.0 => PowerLaw::Linear,
            0.5 => PowerLaw::Sqrt,
            0.75 => PowerLaw::ThreeQuarters,
            1.5 => PowerLaw::ThreeHalves,
            g => PowerLaw::General(g),
        }
    }

    /// s^γ for s ≥ 0.
    #[inline(always)]
    fn eval(self, s: f64) -> f64 {
        match self {
            PowerLaw::Linear => s,
            PowerLaw::Sqrt => s.sqrt(),
            PowerLaw::ThreeQuarters => {
                let h = s.sqrt();
                h * h.sqrt()
            }
            PowerLaw::ThreeHalves => s * s.sqrt(),
            PowerLaw::General(g) => s.powf(g),
        }
    }
}

/// The rotor as a [`System`] in Cartesian coordinates (see the module documentation).
#[derive(Clone, Debug)]
pub struct Rotor {
    params: Params,
    forcing: f64,
    law: PowerLaw,
    /// The exponent of the layer clock ([`Rotor::layer_exponent_for`]).
    layer_q: f64,
}

impl Rotor {
    /// Build the system for one parameter set (the parameters are not validated here).
    pub fn new(params: &Params) -> Self {
        Rotor {
            params: *params,
            forcing: params.u * params.omega * params.omega,
            law: PowerLaw::new(params.gamma),
            layer_q: Rotor::layer_exponent_for(params.gamma),
        }
    }

    /// The parameters this rotor was built from.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Radial contact force at depth d = r − 1: ω_s d^γ for d > 0, else 0.
    #[inline(always)]
    pub fn radial_force_at_depth(&self, d: f64) -> f64 {
        if d > 0.0 {
            self.params.omega_s * self.law.eval(d)
        } else {
            0.0
        }
    }

    /// The depth ρ^q on the layer clock ρ (see [`Rotor::layer_exponent_for`]).
    #[inline(always)]
    pub fn layer_depth(&self, rho: f64) -> f64 {
        if self.layer_q == 4.0 {
            let r2 = rho * rho;
            r2 * r2
        } else {
            rho.powf(self.layer_q)
        }
    }

    /// Radial contact force f_r = ω_s (r − 1)^γ for r ≥ 1, else 0.
    #[inline(always)]
    pub fn radial_force(&self, r: f64) -> f64 {
        if r > 1.0 {
            self.params.omega_s * self.law.eval(r - 1.0)
        } else {
            0.0
        }
    }

    /// The initial state of every run: the rotor centred in the stator, at rest.
    pub fn initial_state() -> State {
        [0.0; DIM]
    }

    /// The Jacobian ∂f/∂y of the Cartesian right-hand side (the forcing does not depend on the
    /// state, so it does not depend on t). With F = κ(r)·(−x + μy, −y − μx), κ = f_r/r:
    ///
    /// ```text
    ///     ∂ẍ/∂x = −1 + κ′ (x/r) g_x − κ,   ∂ẍ/∂y = κ′ (y/r) g_x + μκ,   ∂ẍ/∂ẋ = −2ζ
    ///     ∂ÿ/∂x = κ′ (x/r) g_y − μκ,       ∂ÿ/∂y = −1 + κ′ (y/r) g_y − κ, ∂ÿ/∂ẏ = −2ζ
    ///     g = (−x + μy, −y − μx),   κ′ = (f_r′ − κ)/r,   f_r′ = ω_s γ (r − 1)^(γ−1)
    /// ```
    ///
    /// For γ < 1, f_r′ is unbounded at r = 1. It is integrable along a trajectory that crosses
    /// the surface, and the stepper ends every step on the surface, so it is only ever needed at
    /// (or, by rounding, next to) the step's end point: there r − 1 is clamped to
    /// ≥ [`JACOBIAN_SURFACE_CLAMP`], which bounds the stage value while leaving every stage point
    /// the stepper resolves untouched.
    pub fn jacobian(&self, s: &State) -> [[f64; DIM]; DIM] {
        let [x, y, _, _] = *s;
        let p = &self.params;
        let mut j = [[0.0; DIM]; DIM];
        j[0][2] = 1.0;
        j[1][3] = 1.0;
        j[2][0] = -1.0;
        j[3][1] = -1.0;
        j[2][2] = -2.0 * p.zeta;
        j[3][3] = -2.0 * p.zeta;
        let r2 = x * x + y * y;
        if r2 > 1.0 && p.omega_s != 0.0 {
            let r = r2.sqrt();
            let kappa = self.radial_force(r) / r;
            let pen = (r - 1.0).max(JACOBIAN_SURFACE_CLAMP);
            let dfr = p.omega_s * p.gamma * self.law.eval(pen) / pen;
            let dkappa = (dfr - kappa) / r;
            let (gx, gy) = (-x + p.mu * y, -y - p.mu * x);
            let (ex, ey) = (x / r, y / r);
            j[2][0] += dkappa * ex * gx - kappa;
            j[2][1] += dkappa * ey * gx + p.mu * kappa;
            j[3][0] += dkappa * ex * gy - p.mu * kappa;
            j[3][1] += dkappa * ey * gy - kappa;
        }
        j
    }
    /// The right-hand side ([`System::rhs`]) and the Jacobian's coupling rows
    /// ∂(ẍ, ÿ)/∂(x, y, ẋ, ẏ) ([`Rotor::jacobian`], rows 2 and 3) at once, for the variational
    /// equations: r and the power (r − 1)^γ are evaluated once instead of three times. Each
    /// value is computed by the same operations as in those two functions, so the results are
    /// bit for bit theirs.
    #[inline(always)]
    pub fn rhs_and_coupling(&self, t: f64, s: &State, ds: &mut State) -> [[f64; DIM]; 2] {
        let [x, y, vx, vy] = *s;
        let p = &self.params;
        let (sin, cos) = crate::fastmath::sin_cos(p.omega * t);
        let r2 = x * x + y * y;
        let (mut fx, mut fy) = (0.0, 0.0);
        let mut j = [
            [-1.0, 0.0, -2.0 * p.zeta, 0.0],
            [0.0, -1.0, 0.0, -2.0 * p.zeta],
        ];
        if r2 > 1.0 {
            let r = r2.sqrt();
            let pen = r - 1.0;
            let power = self.law.eval(pen);
            let fr = p.omega_s * power;
            let inv_r = 1.0 / r;
            let k = fr * inv_r;
            fx = k * (-x + p.mu * y);
            fy = k * (-y - p.mu * x);
            if p.omega_s != 0.0 {
                let kappa = fr / r;
                let clamped = pen.max(JACOBIAN_SURFACE_CLAMP);
                let power_c = if clamped == pen {
                    power
                } else {
                    self.law.eval(clamped)
                };
                let dfr = p.omega_s * p.gamma * power_c / clamped;
                let dkappa = (dfr - kappa) / r;
                let (gx, gy) = (-x + p.mu * y, -y - p.mu * x);
                let (ex, ey) = (x / r, y / r);
                j[0][0] += dkappa * ex * gx - kappa;
                j[0][1] += dkappa * ey * gx + p.mu * kappa;
                j[1][0] += dkappa * ex * gy - p.mu * kappa;
                j[1][1] += dkappa * ey * gy - kappa;
            }
        }
        ds[0] = vx;
        ds[1] = vy;
        ds[2] = -2.0 * p.zeta * vx - x + self.forcing * cos + fx;
        ds[3] = -2.0 * p.zeta * vy - y + self.forcing * sin - p.g + fy;
        j
    }
}

impl Rotor {
    /// The exponent q of the layer clock ρ = (r − 1)^(1/q): the smallest q ≤ 20 with qγ an
    /// integer ≥ 2, so that the contact force ω_s ρ^(qγ) is a polynomial in ρ and the motion
    /// through the contact's boundary layers is analytic in ρ (γ = 3/4: q = 4, f_r = ω_s ρ³;
    /// every γ with at most one decimal digit down to the admissible 0.1 has one); for other γ,
    /// q = ⌈6/γ⌉ (capped at 20), which makes the force at least five times differentiable in ρ
    /// for γ ≥ 0.3.
    pub fn layer_exponent_for(gamma: f64) -> f64 {
        (1..=20)
            .map(f64::from)
            .find(|q| {
                let m = q * gamma;
                m >= 2.0 - 1e-12 && (m - m.round()).abs() <= 1e-12
            })
            .unwrap_or_else(|| (6.0 / gamma).ceil().clamp(1.0, 20.0))
    }

    /// The rotor on the layer clock ρ = (r − 1)^(1/q) (see [`System::layer_rhs`]), with the
    /// coupling rows of the Jacobian scaled by dt/dρ when `coupling`:
    ///
    /// ```text
    ///     dt/dρ = τ = qρ^(q−1)/ṙ,   ṙ = (xẋ + yẏ)/r,   f_r = ω_s (ρ^q)^γ,
    ///     τ f_r′ = qγ ω_s ρ^(qγ−1)/ṙ   (finite at ρ = 0 for qγ ≥ 1)
    /// ```
    ///
    /// Returns (τ f(t, y), τ·rows 2–3 of ∂f/∂y, τ), `None` where ṙ is 0 or not finite.
    #[inline(always)]
    pub fn layer_rhs_and_coupling(
        &self,
        t: f64,
        s: &State,
        rho: f64,
        coupling: bool,
    ) -> Option<(State, [[f64; DIM]; 2], f64)> {
        let [x, y, vx, vy] = *s;
        let p = &self.params;
        let q = self.layer_q;
        let r = (x * x + y * y).sqrt();
        let inv_r = 1.0 / r;
        let rdot = (x * vx + y * vy) * inv_r;
        if rdot == 0.0 || !rdot.is_finite() {
            return None;
        }
        let rho_q1 = if q == 4.0 {
            rho * rho * rho
        } else {
            rho.powf(q - 1.0)
        };
        let tau = q * rho_q1 / rdot;
        let pen = rho_q1 * rho;
        let power = self.law.eval(pen);
        let fr = p.omega_s * power;
        let kappa = fr * inv_r;
        let (gx, gy) = (-x + p.mu * y, -y - p.mu * x);
        let (sin, cos) = crate::fastmath::sin_cos(p.omega * t);
        let ds = [
            tau * vx,
            tau * vy,
            tau * (-2.0 * p.zeta * vx - x + self.forcing * cos + kappa * gx),
            tau * (-2.0 * p.zeta * vy - y + self.forcing * sin - p.g + kappa * gy),
        ];
        let mut j = [[0.0; DIM]; 2];
        if coupling {
            // τ f_r′ = τ ω_s γ d^(γ−1) = qγ ω_s (power/ρ)/ṙ, with power/ρ = ρ^(qγ−1) → 0 at ρ = 0.
            let power_over_rho = if rho > 0.0 { power / rho } else { 0.0 };
            let tau_dfr = q * p.gamma * p.omega_s * power_over_rho / rdot;
            let tau_kappa = tau * kappa;
            let tau_dkappa = (tau_dfr - tau_kappa) * inv_r;
            let (ex, ey) = (x * inv_r, y * inv_r);
            let zeta2 = -2.0 * p.zeta * tau;
            j = [
                [
                    -tau + tau_dkappa * ex * gx - tau_kappa,
                    tau_dkappa * ey * gx + p.mu * tau_kappa,
                    zeta2,
                    0.0,
                ],
                [
                    tau_dkappa * ex * gy - p.mu * tau_kappa,
                    -tau + tau_dkappa * ey * gy - tau_kappa,
                    0.0,
                    zeta2,
                ],
            ];
        }
        Some((ds, j, tau))
    }

    /// The contact's depth r − 1, rate ṙ and acceleration r̈ = (|v|² + x·a)/r − ṙ²/r from the
    /// state and its time derivative.
    #[inline(always)]
    pub fn radial_coordinates(s: &[f64], ds: &[f64]) -> [f64; 3] {
        let (x, y, vx, vy) = (s[0], s[1], s[2], s[3]);
        let r = (x * x + y * y).sqrt();
        let rdot = (x * vx + y * vy) / r;
        let rddot = (vx * vx + vy * vy + x * ds[2] + y * ds[3] - rdot * rdot) / r;
        [r - 1.0, rdot, rddot]
    }

    /// (x, y) scaled onto r = 1 − 4ε (ε the machine epsilon): the free side. A layer clock's
    /// landing leaves r − 1 at the drift of r(y) − 1 from ρ^q, below the local error (≤ 0.1·tol
    /// measured), so this moves the state by no more than that.
    #[inline(always)]
    pub fn onto_free_side(s: &mut [f64]) {
        let r = (s[0] * s[0] + s[1] * s[1]).sqrt();
        if r > 0.0 {
            let f = (1.0 - 4.0 * f64::EPSILON) / r;
            s[0] *= f;
            s[1] *= f;
        }
    }
}

/// The smallest penetration r − 1 at which [`Rotor::jacobian`] evaluates the contact stiffness
/// f_r′ (see there). A located contact event leaves the state on the surface only to the local
/// error of the step (≥ 1e-12 at the tolerances rubscope uses), so r − 1 below this is "on the
/// surface" as far as the stepper can tell.
pub const JACOBIAN_SURFACE_CLAMP: f64 = 1e-12;

impl System<DIM> for Rotor {
    /// ẍ = −2ζẋ − x + uω² cos ωt + F_x,  ÿ = −2ζẏ − y + uω² sin ωt − g′ + F_y,
    /// F_x = (−f_r x + f_t y)/r,  F_y = (−f_r y − f_t x)/r.
    #[inline(always)]
    fn rhs(&self, t: f64, s: &State, ds: &mut State) {
        let [x, y, vx, vy] = *s;
        let p = &self.params;
        let (sin, cos) = crate::fastmath::sin_cos(p.omega * t);
        let r2 = x * x + y * y;
        let (mut fx, mut fy) = (0.0, 0.0);
        if r2 > 1.0 {
            let r = r2.sqrt();
            // F = (f_r/r)·(−x + μy, −y − μx). The reciprocal is taken apart from the force so the
            // division runs in parallel with the (r − 1)^γ chain instead of after it.
            let inv_r = 1.0 / r;
            let k = self.radial_force(r) * inv_r;
            fx = k * (-x + p.mu * y);
            fy = k * (-y - p.mu * x);
        }
        ds[0] = vx;
        ds[1] = vy;
        ds[2] = -2.0 * p.zeta * vx - x + self.forcing * cos + fx;
        ds[3] = -2.0 * p.zeta * vy - y + self.forcing * sin - p.g + fy;
    }

    /// s = r² − 1: positive in contact.
    #[inline(always)]
    fn switching(&self, y: &State) -> Option<f64> {
        if self.params.omega_s > 0.0 {
            Some(y[0] * y[0] + y[1] * y[1] - 1.0)
        } else {
            None
        }
    }

    /// ds/dt = 2(x ẋ + y ẏ).
    #[inline(always)]
    fn switching_rate(&self, y: &State, dy: &State) -> Option<f64> {
        Some(2.0 * (y[0] * dy[0] + y[1] * dy[1]))
    }

    /// The layer clock where the contact is singular (γ < 1). For γ ≥ 1 the force is C¹ at the
    /// surface, steps in t are accurate there, and a clock run through a deep contact is less
    /// accurate than steps in t (it is analytic only while the depth moves one way).
    fn layer_exponent(&self) -> Option<f64> {
        (self.params.omega_s > 0.0 && self.params.gamma < 1.0).then_some(self.layer_q)
    }

    #[inline(always)]
    fn layer_rhs(&self, t: f64, y: &State, rho: f64, dy: &mut State) -> Option<f64> {
        let (ds, _, tau) = self.layer_rhs_and_coupling(t, y, rho, false)?;
        *dy = ds;
        Some(tau)
    }

    fn layer_coordinates(&self, y: &State, dy: &State) -> Option<[f64; 3]> {
        Some(Rotor::radial_coordinates(y, dy))
    }

    fn to_free_side(&self, y: &mut State) {
        Rotor::onto_free_side(y);
    }
}

/// The polar description (r, ṙ, θ, θ̇) of a Cartesian state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Polar {
    pub r: f64,
    pub rdot: f64,
    pub theta: f64,
    pub thetadot: f64,
}

impl Polar {
    /// r = |(x, y)|, ṙ = (xẋ + yẏ)/r, θ = atan2(y, x), θ̇ = (xẏ − yẋ)/r² (ṙ = θ̇ = 0 at r = 0).
    pub fn from_state(s: &State) -> Polar {
        let [x, y, vx, vy] = *s;
        let r = x.hypot(y);
        if r == 0.0 {
            return Polar {
                r,
                rdot: 0.0,
                theta: 0.0,
                thetadot: 0.0,
            };
        }
        Polar {
            r,
            rdot: (x * vx + y * vy) / r,
            theta: y.atan2(x),
            thetadot: (x * vy - y * vx) / (r * r),
        }
    }
}

/// r and ṙ only (cheaper than [`Polar::from_state`]).
#[inline]
pub fn radius_and_rate(s: &State) -> (f64, f64) {
    let r = s[0].hypot(s[1]);
    let rdot = if r > 0.0 {
        (s[0] * s[2] + s[1] * s[3]) / r
    } else {
        0.0
    };
    (r, rdot)
}

/// A model parameter: the one vocabulary of the continuation, the atlas, the explorer and the
/// command line (its name is the `[model]` key).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Param {
    /// Rotation speed ω.
    Omega,
    /// Dry-friction coefficient μ.
    Mu,
    /// Contact exponent γ.
    Gamma,
    /// Unbalance u.
    U,
    /// Damping ratio ζ.
    Zeta,
    /// Stator stiffness ω_s.
    OmegaS,
    /// Gravity g′.
    G,
}

impl Param {
    /// Every parameter, in the order of the `[model]` section.
    pub const ALL: [Param; 7] = [
        Param::U,
        Param::Zeta,
        Param::G,
        Param::Mu,
        Param::OmegaS,
        Param::Gamma,
        Param::Omega,
    ];

    /// The `[model]` key.
    pub const fn name(self) -> &'static str {
        match self {
            Param::Omega => "omega",
            Param::Mu => "mu",
            Param::Gamma => "gamma",
            Param::U => "u",
            Param::Zeta => "zeta",
            Param::OmegaS => "omega_s",
            Param::G => "g",
        }
    }

    /// How the explorer and the figures write it (ω, μ, γ, u, ζ, ω_s, g′).
    pub const fn symbol(self) -> &'static str {
        match self {
            Param::Omega => "ω",
            Param::Mu => "μ",
            Param::Gamma => "γ",
            Param::U => "u",
            Param::Zeta => "ζ",
            Param::OmegaS => "ω_s",
            Param::G => "g′",
        }
    }

    /// Its position in [`Param::ALL`] (and [`Params::RANGES`]).
    pub const fn index(self) -> usize {
        match self {
            Param::U => 0,
            Param::Zeta => 1,
            Param::G => 2,
            Param::Mu => 3,
            Param::OmegaS => 4,
            Param::Gamma => 5,
            Param::Omega => 6,
        }
    }

    /// Its admissible range, with why ([`Params::RANGES`]).
    pub fn range(self) -> &'static Range {
        &Params::RANGES[self.index()]
    }

    /// The parameter's value in `p`.
    pub fn get(self, p: &Params) -> f64 {
        match self {
            Param::Omega => p.omega,
            Param::Mu => p.mu,
            Param::Gamma => p.gamma,
            Param::U => p.u,
            Param::Zeta => p.zeta,
            Param::OmegaS => p.omega_s,
            Param::G => p.g,
        }
    }

    /// `p` with this parameter set to `v`.
    pub fn with(self, p: &Params, v: f64) -> Params {
        let mut q = *p;
        match self {
            Param::Omega => q.omega = v,
            Param::Mu => q.mu = v,
            Param::Gamma => q.gamma = v,
            Param::U => q.u = v,
            Param::Zeta => q.zeta = v,
            Param::OmegaS => q.omega_s = v,
            Param::G => q.g = v,
        }
        q
    }
}

impl std::fmt::Display for Param {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Param {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Param::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown parameter `{s}` (expected omega, mu, gamma, u, zeta, omega_s or g)"
                )
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng, rngs::StdRng};

    /// The polar equations of the module doc, solved for (r̈, θ̈).
    fn polar_accelerations(p: &Params, t: f64, q: &Polar) -> (f64, f64) {
        let Polar {
            r,
            rdot,
            theta,
            thetadot,
        } = *q;
        let (fr, ft) = if r >= 1.0 {
            let fr = p.omega_s * (r - 1.0).powf(p.gamma);
            (fr, p.mu * fr)
        } else {
            (0.0, 0.0)
        };
        let f = p.u * p.omega * p.omega;
        let rddot = f * (p.omega * t - theta).cos()
            - p.g * theta.sin()
            - fr
            - 2.0 * p.zeta * rdot
            - (1.0 - thetadot * thetadot) * r;
        let thddot = (f * (p.omega * t - theta).sin()
            - p.g * theta.cos()
            - ft
            - 2.0 * (rdot + p.zeta * r) * thetadot)
            / r;
        (rddot, thddot)
    }

    #[test]
    fn cartesian_rhs_agrees_with_polar_equations() {
        let mut rng = StdRng::seed_from_u64(7);
        for gamma in [0.75, 0.6, 1.0, 1.5] {
            let p = Params {
                gamma,
                ..Params::PAPER
            };
            let rotor = Rotor::new(&p);
            for _ in 0..500 {
                let r = rng.random_range(0.2..1.3);
                let th = rng.random_range(-3.1..3.1);
                let (rd, thd) = (rng.random_range(-2.0..2.0), rng.random_range(-5.0..5.0));
                let t = rng.random_range(0.0..10.0);
                let (c, s) = (f64::cos(th), f64::sin(th));
                let state = [r * c, r * s, rd * c - r * thd * s, rd * s + r * thd * c];
                let mut d = [0.0; 4];
                rotor.rhs(t, &state, &mut d);
                // r̈ = e_r·a + r θ̇²,  θ̈ = (e_θ·a − 2ṙθ̇)/r from a = (ẍ, ÿ).
                let rdd = c * d[2] + s * d[3] + r * thd * thd;
                let thdd = (-s * d[2] + c * d[3] - 2.0 * rd * thd) / r;
                let q = Polar::from_state(&state);
                let (erdd, ethdd) = polar_accelerations(&p, t, &q);
                assert!(
                    (rdd - erdd).abs() < 1e-10 * (1.0 + erdd.abs()),
                    "r̈ {rdd} vs {erdd} at r={r}"
                );
                assert!(
                    (thdd - ethdd).abs() < 1e-10 * (1.0 + ethdd.abs()),
                    "θ̈ {thdd} vs {ethdd} at r={r}"
                );
                assert!((q.r - r).abs() < 1e-12 && (q.rdot - rd).abs() < 1e-12);
                assert!((q.thetadot - thd).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn jacobian_matches_central_differences_of_the_rhs() {
        let mut rng = StdRng::seed_from_u64(11);
        for gamma in [0.75, 0.5, 1.0, 1.5] {
            let p = Params {
                gamma,
                ..Params::PAPER
            };
            let rotor = Rotor::new(&p);
            for _ in 0..300 {
                // Inside and in contact, but not within 1e-4 of the surface (the differences
                // would straddle the kink there).
                let mut r = rng.random_range(0.2..1.2);
                if (r - 1.0f64).abs() < 1e-3 {
                    r += 2e-3;
                }
                let th = rng.random_range(-3.1..3.1);
                let s = [
                    r * f64::cos(th),
                    r * f64::sin(th),
                    rng.random_range(-2.0..2.0),
                    rng.random_range(-2.0..2.0),
                ];
                let t = rng.random_range(0.0..2.0);
                let j = rotor.jacobian(&s);
                for c in 0..DIM {
                    let h = 1e-6;
                    let (mut a, mut b) = (s, s);
                    a[c] += h;
                    b[c] -= h;
                    let (mut fa, mut fb) = ([0.0; DIM], [0.0; DIM]);
                    rotor.rhs(t, &a, &mut fa);
                    rotor.rhs(t, &b, &mut fb);
                    for row in 0..DIM {
                        let fd = (fa[row] - fb[row]) / (2.0 * h);
                        assert!(
                            (fd - j[row][c]).abs() < 1e-5 * (1.0 + fd.abs()),
                            "γ {gamma} r {r}: J[{row}][{c}] = {} vs {fd}",
                            j[row][c]
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn jacobian_is_finite_on_the_contact_surface() {
        let rotor = Rotor::new(&Params {
            gamma: 0.25,
            ..Params::PAPER
        });
        for r in [1.0, 1.0 + 1e-16, 1.0 + 1e-13, 1.0 - 1e-16] {
            let j = rotor.jacobian(&[r, 0.0, 0.1, 0.0]);
            assert!(j.iter().flatten().all(|v| v.is_finite()), "r = {r}: {j:?}");
        }
    }

    #[test]
    fn fused_rhs_and_coupling_are_bit_for_bit_the_separate_ones() {
        let mut rng = StdRng::seed_from_u64(12);
        for (gamma, omega_s) in [
            (0.75, 250.0),
            (0.5, 250.0),
            (1.0, 1.0),
            (0.6, 3.0),
            (0.75, 0.0),
        ] {
            let p = Params {
                gamma,
                omega_s,
                mu: 0.3,
                ..Params::PAPER
            };
            let rotor = Rotor::new(&p);
            // Inside, in contact, and within the Jacobian's clamp of the surface.
            let radii = (0..200).map(|_| rng.random_range(0.3..1.3)).chain([
                1.0,
                1.0 + 1e-16,
                1.0 + 1e-13,
                1.0 + 2e-12,
                1.0 - 1e-16,
            ]);
            for r in radii.collect::<Vec<f64>>() {
                let th: f64 = rng.random_range(-3.1..3.1);
                let s = [
                    r * th.cos(),
                    r * th.sin(),
                    rng.random_range(-2.0..2.0),
                    rng.random_range(-2.0..2.0),
                ];
                let t = rng.random_range(0.0..2.0);
                let (mut want, mut got) = ([0.0; DIM], [0.0; DIM]);
                rotor.rhs(t, &s, &mut want);
                let j = rotor.jacobian(&s);
                let rows = rotor.rhs_and_coupling(t, &s, &mut got);
                assert_eq!(
                    got.map(f64::to_bits),
                    want.map(f64::to_bits),
                    "rhs at {s:?}"
                );
                for (row, fused) in rows.iter().enumerate() {
                    assert_eq!(
                        fused.map(f64::to_bits),
                        j[2 + row].map(f64::to_bits),
                        "γ {gamma}, ω_s {omega_s}: row {} at {s:?}",
                        2 + row
                    );
                }
            }
        }
    }

    #[test]
    fn power_law_fast_paths_match_powf() {
        for g in [0.5, 0.75, 1.0, 1.5, 0.6] {
            let law = PowerLaw::new(g);
            for s in [0.0, 1e-12, 1e-4, 0.3, 2.0] {
                let want = f64::powf(s, g);
                assert!(
                    (law.eval(s) - want).abs() <= 1e-14 * (1.0 + want),
                    "{g} {s}"
                );
            }
        }
    }

    #[test]
    fn validation_names_the_key() {
        let bad = [
            Params {
                zeta: -0.1,
                ..Params::PAPER
            },
            Params {
                omega: 1e15,
                ..Params::PAPER
            },
            Params {
                gamma: 0.0,
                ..Params::PAPER
            },
            Params {
                omega_s: -1.0,
                ..Params::PAPER
            },
            Params {
                mu: -0.2,
                ..Params::PAPER
            },
            Params {
                g: f64::NAN,
                ..Params::PAPER
            },
        ];
        let keys = ["zeta", "omega", "gamma", "omega_s", "mu", "g"];
        for (p, key) in bad.iter().zip(keys) {
            let e = p.validate().unwrap_err();
            assert_eq!(e.key, key);
            assert!(e.to_string().contains(&format!("model.{key}")));
        }
        assert!(Params::PAPER.validate().is_ok());
    }

    /// The issue's inputs that ran for days or gave nonsense: each is refused with its range
    /// and the reason.
    #[test]
    fn runaway_and_meaningless_values_are_refused_with_a_reason() {
        let cases = [
            ("zeta", 1e12, "in [0, 10]", "damping ratio"),
            ("omega", 1e-320, "in [0.01, 100]", "forcing period"),
            ("omega", 1e300, "in [0.01, 100]", "forcing period"),
            ("omega_s", 0.0, "in [0.001, 1e8]", "no stator"),
            ("omega_s", 1e308, "in [0.001, 1e8]", "rigid"),
            ("gamma", 1e-9, "in [0.1, 10]", "exponent"),
            ("mu", 50.0, "in [0, 2]", "friction"),
            ("u", 1e6, "in [0, 10]", "unbalance"),
            ("g", -1e5, "in [-100, 100]", "gravity"),
        ];
        for (key, value, range, why) in cases {
            let mut p = Params::PAPER;
            let slot = match key {
                "zeta" => &mut p.zeta,
                "omega" => &mut p.omega,
                "omega_s" => &mut p.omega_s,
                "gamma" => &mut p.gamma,
                "mu" => &mut p.mu,
                "u" => &mut p.u,
                _ => &mut p.g,
            };
            *slot = value;
            let e = p.validate().unwrap_err().to_string();
            assert!(
                e.starts_with(&format!("model.{key} must be {range}")),
                "{e}"
            );
            assert!(e.contains(why), "{e}");
        }
        // One vocabulary: the ranges are the parameters', in the order of `Param::ALL`.
        for (i, param) in Param::ALL.into_iter().enumerate() {
            assert_eq!(param.index(), i);
            assert_eq!(param.range().key, param.name());
            assert_eq!(param.name().parse::<Param>(), Ok(param));
        }
        // The ends of every range are admissible.
        for (i, r) in Params::RANGES.iter().enumerate() {
            for v in [r.min, r.max] {
                let mut values = [0.125, 0.6, 1.962, 0.2, 240.0, 0.75, 3.6];
                values[i] = v;
                let [u, zeta, g, mu, omega_s, gamma, omega] = values;
                let p = Params {
                    u,
                    zeta,
                    g,
                    mu,
                    omega_s,
                    gamma,
                    omega,
                };
                assert!(p.validate().is_ok(), "{} = {v}", r.key);
            }
        }
    }
}
