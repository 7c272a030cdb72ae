//! Time steppers for ẏ = f(t, y) with a switching surface s(y) = 0.
//!
//! * [`Dopri5`]: the adaptive Dormand–Prince 5(4) pair with PI step-size control and Hairer's
//!   fourth-order dense output (Hairer, Nørsett & Wanner, *Solving ODEs I*, II.4–II.6; `dopri5.f`).
//! * [`Rk4`]: classical fixed-step Runge–Kutta 4 with cubic Hermite dense output, for comparison.
//!
//! The rotor's contact force `(r − 1)^γ` has an unbounded derivative at r = 1, so a step that
//! straddles the contact surface sees a right-hand side that is only C⁰ there. [`Dopri5`] therefore
//! locates every sign change of the switching function s(y) (after each accepted step, on the dense
//! output at the step's end and at three interior points, so brief contacts inside one step are seen
//! too), then retakes the step so that it ends exactly on the surface. Every step then lies on one
//! side of the surface. From the free side the step that reaches the surface is aimed at it (the
//! motion is smooth up to it). Inside, the boundary layers next to the surface, where the force
//! behaves like (r − 1)^γ and no step in t is smooth, are stepped on the system's layer clock
//! ρ = (r − 1)^(1/q), in which the motion is analytic ([`System::layer_rhs`]); elsewhere, and for
//! systems without a clock, the error control grades the steps geometrically towards the surface.
//!
//! [`System::layer_rhs`]: crate::model::System::layer_rhs
//!
//! The steppers own their scratch buffers: a step allocates nothing.

// Index loops over the components read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

use crate::fastmath::approx_powf;
use crate::model::System;

/// Counters of work done by a stepper.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Right-hand-side evaluations.
    pub rhs_evals: u64,
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected steps (error too large, or a non-finite stage).
    pub rejected: u64,
    /// Steps ended on the switching surface.
    pub events: u64,
}

impl Stats {
    /// Trial steps taken, accepted or rejected.
    pub fn trials(&self) -> u64 {
        self.accepted + self.rejected
    }
}

impl std::ops::AddAssign for Stats {
    fn add_assign(&mut self, o: Stats) {
        self.rhs_evals += o.rhs_evals;
        self.accepted += o.accepted;
        self.rejected += o.rejected;
        self.events += o.events;
    }
}

/// Why a step could not be taken.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum IntegrationError {
    /// The state became NaN or infinite at time t.
    NonFinite { t: f64 },
    /// The state grew beyond [`DIVERGENCE_BOUND`] at time t.
    Diverged { t: f64 },
    /// The error control asked for a step below the resolution of t.
    StepSizeUnderflow { t: f64, h: f64 },
    /// [`MAX_TRIALS_PER_STEP`] trial steps from time t were all rejected.
    TrialBudget { t: f64 },
}

impl std::fmt::Display for IntegrationError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            IntegrationError::NonFinite { t } => {
                write!(f, "the state became non-finite at t = {t:.6}")
            }
            IntegrationError::Diverged { t } => write!(
                f,
                "the state diverged (|y| > {DIVERGENCE_BOUND:e}) at t = {t:.6}"
            ),
            IntegrationError::StepSizeUnderflow { t, h } => write!(
                f,
                "the step size fell to {h:.3e} at t = {t:.6} (the problem is too stiff or singular)"
            ),
            IntegrationError::TrialBudget { t } => write!(
                f,
                "no step from t = {t:.6} was accepted in {MAX_TRIALS_PER_STEP} trials (the problem is too stiff or singular)"
            ),
        }
    }
}

impl std::error::Error for IntegrationError {}

impl IntegrationError {
    /// The same error with its time shifted by `dt` (local to absolute time).
    pub fn shifted(self, dt: f64) -> Self {
        match self {
            IntegrationError::NonFinite { t } => IntegrationError::NonFinite { t: t + dt },
            IntegrationError::Diverged { t } => IntegrationError::Diverged { t: t + dt },
            IntegrationError::StepSizeUnderflow { t, h } => {
                IntegrationError::StepSizeUnderflow { t: t + dt, h }
            }
            IntegrationError::TrialBudget { t } => IntegrationError::TrialBudget { t: t + dt },
        }
    }
}

/// The error-estimate bound for steps that start or end on the switching surface (1 elsewhere).
const SURFACE_ERR: f64 = 0.001;

/// The work budget of one accepted step: trial steps [`Dopri5::step`] may take before it gives
/// up (in t, with [`IntegrationError::TrialBudget`]; on the layer clock, by going on in t). Each
/// rejection shrinks the step by at least 10 %, so about 300 trials take a step from a period
/// down to the resolution of t; the budget only bounds what a fault in that rule would spin.
pub const MAX_TRIALS_PER_STEP: u32 = 1024;

/// A state component beyond this magnitude counts as divergence.
pub const DIVERGENCE_BOUND: f64 = 1e8;

/// Which stepper to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Adaptive Dormand–Prince 5(4) with contact-event location (the default).
    Dopri5,
    /// Fixed-step classical Runge–Kutta 4 (for comparison; no event handling).
    Rk4,
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Method::Dopri5 => "dopri5",
            Method::Rk4 => "rk4",
        })
    }
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "dopri5" => Ok(Method::Dopri5),
            "rk4" => Ok(Method::Rk4),
            _ => Err(format!("unknown method `{s}` (expected dopri5 or rk4)")),
        }
    }
}

#[inline(always)]
fn finite_and_bounded<const N: usize>(y: &[f64; N]) -> Result<(), bool> {
    // Err(true): non-finite, Err(false): too large.
    let mut m = 0.0f64;
    for v in y {
        if !v.is_finite() {
            return Err(true);
        }
        m = m.max(v.abs());
    }
    if m > DIVERGENCE_BOUND {
        Err(false)
    } else {
        Ok(())
    }
}

// Dormand–Prince 5(4) coefficients.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Hairer's dense-output coefficients of one component over a step of size h from y0 to y1,
/// k(j) its stage derivatives (j = 0 … 6; k(1) is not used):
///
/// ```text
///     c = (y0, Δ, hk₀ − Δ, Δ − hk₆ − (hk₀ − Δ), h Σ dⱼkⱼ),   Δ = y1 − y0
/// ```
#[inline(always)]
fn dense_coefficients(y0: f64, y1: f64, h: f64, k: impl Fn(usize) -> f64) -> [f64; 5] {
    let diff = y1 - y0;
    let bspl = h * k(0) - diff;
    [
        y0,
        diff,
        bspl,
        diff - h * k(6) - bspl,
        h * (D1 * k(0) + D3 * k(2) + D4 * k(3) + D5 * k(4) + D6 * k(5) + D7 * k(6)),
    ]
}

/// The dense output at fraction θ of a step with coefficients c ([`dense_coefficients`]):
/// c₀ + θ(c₁ + (1 − θ)(c₂ + θ(c₃ + (1 − θ)c₄))).
#[inline(always)]
fn dense_value(c: [f64; 5], theta: f64) -> f64 {
    let t1 = 1.0 - theta;
    c[0] + theta * (c[1] + t1 * (c[2] + theta * (c[3] + t1 * c[4])))
}

/// Where an accepted step ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepOutcome {
    /// Before `t_limit`, off the switching surface: the error control chose the step.
    Interior,
    /// On the switching surface (before `t_limit`, or at it when the two coincide).
    OnSurface,
    /// At `t_limit`.
    AtLimit,
}

/// Hairer's PI step-size controller for an error norm `err` of a step of size h
/// (`dopri5.f`, with β = 0.04):
///
/// ```text
/// accepted (err ≤ 1):  h_new = h / clamp(err^(0.2−0.75β) · err_old^(−β) / 0.9, 0.1, 5),
///                      at most h right after a rejection; err_old = max(err, 1e-4)
/// rejected (err > 1):  h_new = h / min(err^(0.2−0.75β) / 0.9, 5)
/// ```
///
/// i.e. `h_new = h · clamp(0.9 · err^(−0.17) · err_old^(0.04), 0.2, 10)` on acceptance.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Controller {
    /// The error norm of the last accepted step (at least 1e-4).
    err_old: f64,
    /// Whether the last trial step was rejected.
    last_rejected: bool,
}

impl Controller {
    const SAFE: f64 = 0.9;
    const BETA: f64 = 0.04;
    const EXPO1: f64 = 0.2 - Self::BETA * 0.75;

    fn new() -> Self {
        Controller {
            err_old: 1e-4,
            last_rejected: false,
        }
    }

    /// The next step size after accepting a step of size h with error norm err ≤ 1.
    #[inline(always)]
    fn accept(&mut self, err: f64, h: f64) -> f64 {
        let mut fac = approx_powf(err, Self::EXPO1) / approx_powf(self.err_old, Self::BETA);
        fac = (1.0 / 10.0f64).max((1.0 / 0.2f64).min(fac / Self::SAFE));
        let mut h_new = h / fac;
        if self.last_rejected {
            h_new = h_new.min(h);
        }
        self.err_old = err.max(1e-4);
        self.last_rejected = false;
        h_new
    }

    /// The retry's step size after rejecting a step of size h with error norm err > 1.
    #[inline(always)]
    fn reject(&mut self, err: f64, h: f64) -> f64 {
        self.last_rejected = true;
        h / (1.0 / 0.2f64).min(approx_powf(err, Self::EXPO1) / Self::SAFE)
    }

    /// Record a rejection whose retry size the caller chose (`h_new`, returned).
    #[inline(always)]
    fn reject_to(&mut self, h_new: f64) -> f64 {
        self.last_rejected = true;
        h_new
    }
}

/// The first crossing of a switching function along a step: the smallest θ ∈ (0, 1] (to within
/// `theta_tol`, from the far side, or exactly where an iterate finds s(θ) = 0) at which `s(θ)`
/// has left the side the step starts on (s > 0 when `positive`, s ≤ 0 otherwise),
/// `s_start` = s(0).
///
/// s is sampled at θ = ¼, ½, ¾, 1; the first sample on the other side brackets the crossing, which
/// is then refined by the Illinois variant of regula falsi (at most 60 evaluations, superlinear on
/// smooth s). An excursion that starts and ends between two samples is not seen. When s(0) is on
/// the surface or beyond it and the first sample is beyond too (a graze from the surface), the
/// crossing is reported at θ = 0. None when no sample is on the other side.
pub fn first_crossing(
    mut s: impl FnMut(f64) -> f64,
    s_start: f64,
    positive: bool,
    theta_tol: f64,
) -> Option<f64> {
    let on_other_side = |v: f64| (v > 0.0) != positive;
    let mut lo = 0.0;
    let mut s_lo = s_start;
    let mut hi = None;
    for theta in [0.25, 0.5, 0.75, 1.0] {
        let v = s(theta);
        if on_other_side(v) {
            hi = Some((theta, v));
            break;
        }
        lo = theta;
        s_lo = v;
    }
    let (mut hi, mut s_hi) = hi?;
    if on_other_side(s_lo) || s_lo == 0.0 {
        // At the start (a graze from the surface or beyond it), or a sample exactly on the
        // surface: the crossing is there.
        return Some(lo);
    }
    let mut last_side = 0i8;
    for _ in 0..60 {
        let mut m = (lo * s_hi - hi * s_lo) / (s_hi - s_lo);
        if !(m > lo && m < hi) {
            m = 0.5 * (lo + hi);
        }
        let v = s(m);
        if v == 0.0 {
            // On the surface exactly: that is the crossing (the far end of the bracket may be
            // anywhere past it).
            return Some(m);
        }
        if on_other_side(v) {
            hi = m;
            s_hi = v;
            if last_side == -1 {
                s_lo *= 0.5;
            }
            last_side = -1;
        } else {
            lo = m;
            s_lo = v;
            if last_side == 1 {
                s_hi *= 0.5;
            }
            last_side = 1;
        }
        if hi - lo <= theta_tol {
            break;
        }
    }
    Some(hi)
}

/// Adaptive Dormand–Prince 5(4) with dense output and switching-surface location.
///
/// Local error control: a step is accepted when
/// `sqrt(mean_i (e_i / (atol + rtol·max(|y_i|, |y_i,new|)))²) ≤ 1`, with e the difference of the
/// embedded 5th- and 4th-order solutions. Step-size update: the PI [`Controller`].
#[derive(Clone, Debug)]
pub struct Dopri5<const N: usize> {
    rtol: f64,
    atol: f64,
    t: f64,
    y: [f64; N],
    t_old: f64,
    h: f64,
    controller: Controller,
    /// k[0] = f(t, y) (first same as last), k[1..7] the stages.
    k: [[f64; N]; 7],
    y_new: [f64; N],
    stage: [f64; N],
    /// Dense-output coefficients of the last accepted step.
    cont: [[f64; N]; 5],
    fsal_valid: bool,
    /// Which side of the switching surface the state is on (true: s > 0), once known.
    side: Option<bool>,
    /// Whether the state lies on the switching surface (the last step ended there).
    at_surface: bool,
    stats: Stats,
    /// The boundary layer being stepped on the system's layer clock, if any.
    layer: Option<Layer>,
    /// Whether the layer clock may not be started before the next crossing of the surface (it
    /// failed in this contact).
    layer_blocked: bool,
    /// dt/dρ at the stages of a step on the layer clock (kt[0] at its start).
    kt: [f64; 7],
    /// The time at the end of a trial step on the layer clock.
    t_new: f64,
    /// Dense-output coefficients of t over the last accepted step on the layer clock.
    cont_t: [f64; 5],
    /// Whether the last accepted step was on the layer clock (its dense output is in ρ).
    dense_on_clock: bool,
    /// Whether boundary layers are stepped on the system's layer clock (see [`Layer`]).
    clock: bool,
}

/// A contact's boundary layer stepped on the system's layer clock ρ = d^(1/q), d the depth
/// beyond the switching surface (see [`System::layer_rhs`]).
///
/// Next to the surface a contact force ∝ d^γ (γ < 1) is not smooth in t: the increment of a
/// step from the surface holds a term ∝ h^(1+γ), error estimates are unreliable, and a stepper in
/// t grades its steps geometrically towards the surface on both sides of every contact. In ρ the
/// motion is analytic (d^γ = ρ^(qγ) with qγ an integer) as long as the depth changes
/// monotonically, so the layer is crossed in a few full-order steps, and the exit lands on the
/// surface exactly (ρ = 0) with no root finding. t becomes a component of the state
/// (dt/dρ = qρ^(q−1)/ḋ). The clock starts where a step has landed on the surface going in, or
/// inside contact when the depth falls fast enough; it is left where the depth's motion turns
/// (ḋ² < [`LAYER_TURN`]·|d̈|·d with d̈ against ḋ), or if it cannot be stepped.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Layer {
    /// The clock's exponent q.
    q: f64,
    /// ρ at the current point.
    rho: f64,
    /// +1 going in (ρ grows from 0), −1 coming out (ρ falls to 0).
    dir: f64,
    /// The next trial step |Δρ|.
    h: f64,
    /// Whether k[0] and kt[0] hold dy/dρ and dt/dρ at the current point.
    fsal: bool,
    /// The step size in t when the clock started (the first step in t after it).
    h_t: f64,
}

/// The clock is kept (or started, coming out) while the depth's turning point is far in ρ:
/// ḋ² ≥ LAYER_TURN·|d̈|·d, i.e. (ḋ²/2|d̈|, the depth left to a turn at constant d̈) ≥ 2d.
const LAYER_TURN: f64 = 4.0;

/// The clock starts at the surface only when the depth could grow to at least twice this before
/// its motion turns (ḋ²/2|d̈| ≥ 2·LAYER_MIN_DEPTH; not for a graze).
const LAYER_MIN_DEPTH: f64 = 1e-9;

/// A step on the clock coming out lands on the surface (ρ = 0) when it would leave less than this
/// fraction of the current depth: for large q the remaining ρ is worth (ρ + h)^q in depth and
/// next to nothing in t.
const LAYER_LAND_DEPTH: f64 = 1e-6;

impl<const N: usize> Dopri5<N> {
    /// A stepper starting at (t0, y0) with relative and absolute tolerances.
    pub fn new(t0: f64, y0: [f64; N], rtol: f64, atol: f64) -> Self {
        Dopri5 {
            rtol,
            atol,
            t: t0,
            y: y0,
            t_old: t0,
            h: 0.0,
            controller: Controller::new(),
            k: [[0.0; N]; 7],
            y_new: [0.0; N],
            stage: [0.0; N],
            cont: [[0.0; N]; 5],
            fsal_valid: false,
            side: None,
            at_surface: false,
            stats: Stats::default(),
            layer: None,
            layer_blocked: false,
            kt: [0.0; 7],
            t_new: t0,
            cont_t: [t0, 0.0, 0.0, 0.0, 0.0],
            dense_on_clock: false,
            clock: true,
        }
    }

    /// The same stepper stepping in t also through boundary layers (the reference the layer
    /// clock is checked against; the free flight is still aimed at the surface, see
    /// `Target::Aimed`).
    pub fn without_layer_clock(mut self) -> Self {
        self.clock = false;
        self
    }

    /// Restart from (t, y), e.g. after the system changed; the step-size estimate is kept.
    pub fn reset(&mut self, t: f64, y: [f64; N]) {
        self.t = t;
        self.t_old = t;
        self.y = y;
        self.fsal_valid = false;
        self.side = None;
        self.at_surface = false;
        self.controller = Controller::new();
        self.cont = [[0.0; N]; 5];
        self.cont[0] = y;
        self.layer = None;
        self.layer_blocked = false;
        self.dense_on_clock = false;
    }

    /// Current time.
    pub fn t(&self) -> f64 {
        self.t
    }

    /// Current state.
    pub fn y(&self) -> &[f64; N] {
        &self.y
    }

    /// Start of the last accepted step (dense output is valid on [t_prev, t]).
    pub fn t_prev(&self) -> f64 {
        self.t_old
    }

    /// Work counters.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// Shift the time origin: t ↦ t − dt (for periodic forcing integrated period by period).
    pub fn rebase(&mut self, dt: f64) {
        self.t -= dt;
        self.t_old -= dt;
        self.t_new -= dt;
        self.cont_t[0] -= dt;
    }

    fn weighted_rms(&self, e: &[f64; N], y0: &[f64; N], y1: &[f64; N]) -> f64 {
        let mut sum = 0.0;
        for i in 0..N {
            let sk = self.atol + self.rtol * y0[i].abs().max(y1[i].abs());
            let q = e[i] / sk;
            sum += q * q;
        }
        (sum / N as f64).sqrt()
    }

    /// Initial step size (Hairer's `hinit`).
    fn initial_step<S: System<N>>(&mut self, sys: &S) -> f64 {
        let zero = [0.0; N];
        let d0 = self.weighted_rms(&self.y, &zero, &self.y);
        let d1 = self.weighted_rms(&self.k[0], &zero, &self.y);
        let h0 = if d0 < 1e-10 || d1 < 1e-10 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        for i in 0..N {
            self.stage[i] = self.y[i] + h0 * self.k[0][i];
        }
        sys.rhs(self.t + h0, &self.stage, &mut self.k[1]);
        self.stats.rhs_evals += 1;
        let mut diff = [0.0; N];
        for i in 0..N {
            diff[i] = (self.k[1][i] - self.k[0][i]) / h0;
        }
        let d2 = self.weighted_rms(&diff, &zero, &self.y);
        let m = d1.max(d2);
        let h1 = if m <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / m).powf(0.2)
        };
        (100.0 * h0).min(h1)
    }

    /// One trial step of size h from (t, y): fills the stages and `y_new`, returns the error norm.
    #[inline(always)]
    fn attempt<S: System<N>>(&mut self, sys: &S, h: f64) -> f64 {
        self.trial::<S, false>(sys, h, 0.0).0
    }

    /// One trial step of the Dormand–Prince pair of size h: in t from (t, y) (`CLOCK` false),
    /// or, on the layer clock (`CLOCK` true), in ρ from (ρ, t, y) with t a component (h signed;
    /// kt holds dt/dρ at the stages, `t_new` the end's t). Fills the stages and `y_new`, and
    /// returns the error norm (of (y, t) on the clock) and whether every stage was valid: on the
    /// clock, dt/dρ of the step's sign (or 0 at ρ = 0); in t, always.
    #[inline(always)]
    fn trial<S: System<N>, const CLOCK: bool>(&mut self, sys: &S, h: f64, rho: f64) -> (f64, bool) {
        let (t, y) = (self.t, &self.y);
        let k = &mut self.k;
        // dt/dρ at the stages, in a local the optimiser drops for steps in t.
        let mut kt = [0.0; 7];
        kt[0] = if CLOCK { self.kt[0] } else { 0.0 };
        let s = &mut self.stage;
        let sign = h.signum();
        let mut valid = true;
        // The stage derivative at fraction c of the step, at (t_s, y_s): f in t, (dy/dρ, dt/dρ)
        // on the clock.
        let mut eval = |c: f64, ts: f64, ys: &[f64; N], out: &mut [f64; N]| -> f64 {
            if !CLOCK {
                sys.rhs(t + c * h, ys, out);
                return 1.0;
            }
            let r = if c == 1.0 { rho + h } else { rho + c * h };
            let r = if r.abs() < 1e-300 || (sign < 0.0 && r < 0.0) {
                0.0
            } else {
                r
            };
            match sys.layer_rhs(ts, ys, r, out) {
                Some(tau) if tau.is_finite() && (tau * sign > 0.0 || (r == 0.0 && tau == 0.0)) => {
                    tau
                }
                _ => {
                    valid = false;
                    0.0
                }
            }
        };
        for i in 0..N {
            s[i] = y[i] + h * A21 * k[0][i];
        }
        let ts = t + h * A21 * kt[0];
        kt[1] = eval(C2, ts, s, &mut k[1]);
        for i in 0..N {
            s[i] = y[i] + h * (A31 * k[0][i] + A32 * k[1][i]);
        }
        let ts = t + h * (A31 * kt[0] + A32 * kt[1]);
        kt[2] = eval(C3, ts, s, &mut k[2]);
        for i in 0..N {
            s[i] = y[i] + h * (A41 * k[0][i] + A42 * k[1][i] + A43 * k[2][i]);
        }
        let ts = t + h * (A41 * kt[0] + A42 * kt[1] + A43 * kt[2]);
        kt[3] = eval(C4, ts, s, &mut k[3]);
        for i in 0..N {
            s[i] = y[i] + h * (A51 * k[0][i] + A52 * k[1][i] + A53 * k[2][i] + A54 * k[3][i]);
        }
        let ts = t + h * (A51 * kt[0] + A52 * kt[1] + A53 * kt[2] + A54 * kt[3]);
        kt[4] = eval(C5, ts, s, &mut k[4]);
        for i in 0..N {
            s[i] = y[i]
                + h * (A61 * k[0][i]
                    + A62 * k[1][i]
                    + A63 * k[2][i]
                    + A64 * k[3][i]
                    + A65 * k[4][i]);
        }
        let ts = t + h * (A61 * kt[0] + A62 * kt[1] + A63 * kt[2] + A64 * kt[3] + A65 * kt[4]);
        kt[5] = eval(1.0, ts, s, &mut k[5]);
        for i in 0..N {
            self.y_new[i] = y[i]
                + h * (A71 * k[0][i]
                    + A73 * k[2][i]
                    + A74 * k[3][i]
                    + A75 * k[4][i]
                    + A76 * k[5][i]);
        }
        self.t_new = if CLOCK {
            t + h * (A71 * kt[0] + A73 * kt[2] + A74 * kt[3] + A75 * kt[4] + A76 * kt[5])
        } else {
            t + h
        };
        kt[6] = eval(1.0, self.t_new, &self.y_new, &mut k[6]);
        self.stats.rhs_evals += 6;
        let mut e = [0.0; N];
        for i in 0..N {
            e[i] = h
                * (E1 * k[0][i]
                    + E3 * k[2][i]
                    + E4 * k[3][i]
                    + E5 * k[4][i]
                    + E6 * k[5][i]
                    + E7 * k[6][i]);
        }
        let et = if CLOCK {
            h * (E1 * kt[0] + E3 * kt[2] + E4 * kt[3] + E5 * kt[4] + E6 * kt[5] + E7 * kt[6])
        } else {
            0.0
        };
        let err_y = self.weighted_rms(&e, &self.y, &self.y_new);
        if !CLOCK {
            return (err_y, true);
        }
        self.kt = kt;
        let qt = et / (self.atol + self.rtol * t.abs().max(self.t_new.abs()));
        let err = ((N as f64 * err_y * err_y + qt * qt) / (N as f64 + 1.0)).sqrt();
        (err, valid)
    }

    /// Dense-output coefficients of the trial step (y → y_new over h).
    #[inline(always)]
    fn build_dense(&mut self, h: f64) {
        let k = &self.k;
        for i in 0..N {
            let c = dense_coefficients(self.y[i], self.y_new[i], h, |j| k[j][i]);
            for (row, v) in self.cont.iter_mut().zip(c) {
                row[i] = v;
            }
        }
    }

    /// The dense interpolant at fraction θ ∈ [0, 1] of the step held in `cont`.
    #[inline(always)]
    fn interpolate(&self, theta: f64, out: &mut [f64; N]) {
        for i in 0..N {
            out[i] = self.interpolate_component(i, theta);
        }
    }

    /// Component i of the dense interpolant at fraction θ of the step held in `cont`.
    #[inline(always)]
    fn interpolate_component(&self, i: usize, theta: f64) -> f64 {
        let c = &self.cont;
        dense_value([c[0][i], c[1][i], c[2][i], c[3][i], c[4][i]], theta)
    }

    /// The first M components of the dense output at t ∈ [t_prev, t] of the last accepted step
    /// (M ≤ N): what a caller tracking a few components pays for those only.
    pub fn dense_prefix<const M: usize>(&self, t: f64) -> [f64; M] {
        const { assert!(M <= N, "dense_prefix: M > N") };
        let theta = self.dense_fraction(t);
        std::array::from_fn(|i| self.interpolate_component(i, theta))
    }

    /// Dense output at t ∈ [t_prev, t] of the last accepted step.
    pub fn dense(&self, t: f64, out: &mut [f64; N]) {
        let theta = self.dense_fraction(t);
        self.interpolate(theta, out);
    }

    /// The fraction θ of the last accepted step at which it passes time t: (t − t_prev)/h for a
    /// step in t, the root of the dense output of t for a step on the layer clock.
    fn dense_fraction(&self, t: f64) -> f64 {
        let h = self.t - self.t_old;
        if h.is_nan() || h <= 0.0 {
            return 1.0;
        }
        let linear = (t - self.t_old) / h;
        if self.dense_on_clock {
            self.clock_fraction_at(t, linear.clamp(0.0, 1.0))
        } else {
            linear
        }
    }

    /// dense output of t over the step held in `cont_t`, at fraction θ.
    #[inline(always)]
    fn interpolate_t(&self, theta: f64) -> f64 {
        dense_value(self.cont_t, theta)
    }

    /// The fraction θ ∈ [0, 1] of the clock step held in `cont_t` at which its dense output of t
    /// equals `target` (Illinois regula falsi from `guess`; t is monotone along the step).
    fn clock_fraction_at(&self, target: f64, guess: f64) -> f64 {
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        let (mut f_lo, mut f_hi) = (
            self.interpolate_t(0.0) - target,
            self.interpolate_t(1.0) - target,
        );
        if f_lo >= 0.0 {
            return 0.0;
        }
        if f_hi <= 0.0 {
            return 1.0;
        }
        let mut m = guess.clamp(0.0, 1.0);
        let mut last = 0i8;
        for _ in 0..100 {
            if !(m > lo && m < hi) {
                m = 0.5 * (lo + hi);
            }
            let f = self.interpolate_t(m) - target;
            if f == 0.0 {
                return m;
            }
            if f > 0.0 {
                hi = m;
                f_hi = f;
                if last == 1 {
                    f_lo *= 0.5;
                }
                last = 1;
            } else {
                lo = m;
                f_lo = f;
                if last == -1 {
                    f_hi *= 0.5;
                }
                last = -1;
            }
            if hi - lo <= 1e-15 {
                break;
            }
            m = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
        }
        0.5 * (lo + hi)
    }

    /// The first crossing of the switching surface inside the trial step held in `cont` and
    /// `y_new`, as a fraction θ ∈ [0, 1] of the step, located to within `theta_tol` by
    /// [`first_crossing`] on the dense output. `contact` is the side at the step's start.
    fn find_crossing<S: System<N>>(&self, sys: &S, contact: bool, theta_tol: f64) -> Option<f64> {
        let mut probe = [0.0; N];
        let mut s_of = |theta: f64| {
            if theta >= 1.0 {
                sys.switching(&self.y_new).unwrap_or(1.0)
            } else {
                self.interpolate(theta, &mut probe);
                sys.switching(&probe).unwrap_or(1.0)
            }
        };
        let on_other_side = |s: f64| (s > 0.0) != contact;
        let s_start = sys.switching(&self.y).unwrap_or(1.0);
        let s_end = s_of(1.0);
        if !on_other_side(s_end) && !on_other_side(s_start) {
            // Both ends on the same side. An excursion across the surface inside the step needs
            // s to move towards the surface at the start and away from it at the end.
            let toward = |rate: f64| if contact { rate < 0.0 } else { rate > 0.0 };
            if let (Some(r0), Some(r1)) = (
                sys.switching_rate(&self.y, &self.k[0]),
                sys.switching_rate(&self.y_new, &self.k[6]),
            ) && (!toward(r0) || toward(r1))
            {
                return None;
            }
        }
        first_crossing(s_of, s_start, contact, theta_tol)
    }

    /// Whether the trial step of size h (starting on the side `contact`) ends closer to the
    /// switching surface, and moving towards it, than the resolution of t:
    /// |s| ≤ |ṡ|·1e-13·max(|t|, 1).
    fn ends_at_surface<S: System<N>>(&self, sys: &S, contact: bool, h: f64) -> bool {
        let (Some(s), Some(rate)) = (
            sys.switching(&self.y_new),
            sys.switching_rate(&self.y_new, &self.k[6]),
        ) else {
            return false;
        };
        let toward = if contact { rate < 0.0 } else { rate > 0.0 };
        toward && s.abs() <= rate.abs() * 1e-13 * (self.t + h).abs().max(1.0)
    }

    /// Take one accepted step, ending no later than `t_limit` and on the switching surface if the
    /// solution reaches it, and say where it ended. Returns the error if the step cannot be taken.
    ///
    /// Each trial step is judged ([`Self::judge`]); a rejected one is retried at the size the
    /// judgement chose. An accepted one that crosses the surface is retaken to end on it
    /// ([`Self::locate`]); otherwise it is kept ([`Self::accept`]).
    pub fn step<S: System<N>>(
        &mut self,
        sys: &S,
        t_limit: f64,
    ) -> Result<StepOutcome, IntegrationError> {
        if self.layer.is_some() {
            return self.clock_step(sys, t_limit);
        }
        if !self.fsal_valid {
            sys.rhs(self.t, &self.y, &mut self.k[0]);
            self.stats.rhs_evals += 1;
            self.fsal_valid = true;
            self.side = sys.switching(&self.y).map(|s| s > 0.0);
            if self.h == 0.0 {
                self.h = self.initial_step(sys);
            }
        }
        let mut target = self.approach(sys, t_limit).unwrap_or(Target::Natural);
        let mut trials = 0u32;
        loop {
            trials += 1;
            if trials > MAX_TRIALS_PER_STEP {
                return Err(IntegrationError::TrialBudget { t: self.t });
            }
            let remaining = t_limit - self.t;
            let (h, clipped) = match target {
                Target::Located(he) | Target::Estimated(he) | Target::Aimed(he) => (he, false),
                Target::Natural if self.t + 1.01 * self.h >= t_limit => (remaining, true),
                Target::Natural => (self.h, false),
            };
            if h <= 1e-14 * self.t.abs().max(1.0) {
                if remaining <= 1e-14 * self.t.abs().max(1.0) && remaining >= 0.0 {
                    // At t_limit to within the resolution of t: land on it.
                    self.t_old = self.t;
                    self.t = t_limit;
                    self.cont = [[0.0; N]; 5];
                    self.cont[0] = self.y;
                    self.dense_on_clock = false;
                    return Ok(StepOutcome::AtLimit);
                }
                return Err(IntegrationError::StepSizeUnderflow { t: self.t, h });
            }
            let err = self.attempt(sys, h);
            if let Some(retry) = self.judge(sys, h, err, &target)? {
                target = retry;
                continue;
            }
            self.build_dense(h);
            match self.locate(sys, h, &target) {
                Err(located) => target = located,
                Ok(on_surface) => {
                    let end = if clipped { t_limit } else { self.t + h };
                    let outcome = self.accept(err, h, end, clipped, on_surface);
                    self.start_clock(sys, outcome);
                    return Ok(outcome);
                }
            }
        }
    }

    /// Judge the trial step of size h towards `target` with error norm `err`: `None` to accept
    /// it, the retry's target to reject it, or the error when the solution is lost.
    fn judge<S: System<N>>(
        &mut self,
        sys: &S,
        h: f64,
        err: f64,
        target: &Target,
    ) -> Result<Option<Target>, IntegrationError> {
        let bounded = finite_and_bounded(&self.y_new);
        if !err.is_finite() || bounded == Err(true) {
            // A stage overflowed: retry much smaller, give up when the step is negligible.
            if h < 1e-10 * self.t.abs().max(1.0) {
                return Err(IntegrationError::NonFinite { t: self.t + h });
            }
            self.stats.rejected += 1;
            self.h = self.controller.reject_to(0.1 * h);
            return Ok(Some(Target::Natural));
        }
        if bounded == Err(false) && err <= 1.0 {
            return Err(IntegrationError::Diverged { t: self.t + h });
        }
        // At the switching surface the solution is not smooth (the contact force behaves like
        // τ^γ there), both embedded solutions err alike and their difference underestimates
        // the error of the step: a step that ends on or starts from the surface must meet a
        // thousand times tighter estimate. Its error then scales like a low power of h, so
        // the retry shrinks by the square root of the excess rather than its fifth root.
        let surface_step = self.at_surface || !matches!(target, Target::Natural | Target::Aimed(_));
        if surface_step && err > SURFACE_ERR {
            self.stats.rejected += 1;
            self.h = self
                .controller
                .reject_to(h * (0.9 * (SURFACE_ERR / err).sqrt()).clamp(0.05, 0.7));
            return Ok(Some(Target::Natural));
        }
        if err <= 1.0 {
            return Ok(None);
        }
        self.stats.rejected += 1;
        let shrunk = self.controller.reject(err, h);
        // A step that straddles the surface is rejected because of the kink it contains;
        // aim the retry at the crossing instead of merely shrinking it.
        let crossing = match self.side {
            Some(contact) if matches!(target, Target::Natural | Target::Aimed(_)) => {
                self.build_dense(h);
                self.find_crossing(sys, contact, 1e-3)
            }
            _ => None,
        };
        Ok(Some(match crossing {
            Some(theta)
                if theta < 0.95
                    && theta * h > shrunk.min(0.5 * h)
                    && theta * h > 1e-13 * self.t.abs().max(1.0) =>
            {
                Target::Estimated(theta * h)
            }
            _ => {
                self.h = shrunk;
                Target::Natural
            }
        }))
    }

    /// The switching surface on the accepted trial step of size h (dense output built): `Ok` with
    /// whether the step ends on the surface, or `Err` with the located crossing to retake the
    /// step to. Records the change of side and counts the event.
    fn locate<S: System<N>>(&mut self, sys: &S, h: f64, target: &Target) -> Result<bool, Target> {
        if let Target::Located(_) = target {
            self.side = self.side.map(|c| !c);
            self.stats.events += 1;
            return Ok(true);
        }
        let Some(contact) = self.side else {
            return Ok(false);
        };
        let Some(theta) = self.find_crossing(sys, contact, 1e-15) else {
            if matches!(target, Target::Estimated(_) | Target::Aimed(_))
                && self.ends_at_surface(sys, contact, h)
            {
                // A retry aimed at an estimated crossing that stops short of it by less than
                // the resolution of t has reached it: the next step starts from the surface
                // (and is judged as such).
                self.side = Some(!contact);
                self.stats.events += 1;
                return Ok(true);
            }
            return Ok(false);
        };
        let he = theta * h;
        // A crossing closer to the start than the resolution of t counts as at the start.
        if he > 1e-12 * h && he > 1e-13 * self.t.abs().max(1.0) && theta < 1.0 {
            return Err(Target::Located(he));
        }
        // The crossing is at the step's start (a graze) or exactly at its end.
        self.side = Some(!contact);
        self.stats.events += 1;
        Ok(theta >= 1.0)
    }

    /// Keep the trial step of size h with error norm `err`, ending at `end` (t_limit when
    /// `clipped`), and choose the next step size.
    fn accept(
        &mut self,
        err: f64,
        h: f64,
        end: f64,
        clipped: bool,
        on_surface: bool,
    ) -> StepOutcome {
        let natural = self.h;
        let mut h_new = self.controller.accept(err, h);
        if clipped {
            h_new = h_new.max(natural);
        }
        self.at_surface = on_surface;
        self.dense_on_clock = false;
        if on_surface {
            self.layer_blocked = false;
        }
        self.h = h_new;
        self.t_old = self.t;
        self.t = end;
        self.y = self.y_new;
        self.k[0] = self.k[6];
        self.stats.accepted += 1;
        match (on_surface, clipped) {
            (true, _) => StepOutcome::OnSurface,
            (false, true) => StepOutcome::AtLimit,
            (false, false) => StepOutcome::Interior,
        }
    }
}

impl<const N: usize> Dopri5<N> {
    /// Start the layer clock after an accepted step in t that ended as `outcome`, when the system
    /// has one and the state is at the start of a boundary layer: on the surface going in, or in
    /// contact with the depth falling and its turning point far behind (see [`Layer`]).
    fn start_clock<S: System<N>>(&mut self, sys: &S, outcome: StepOutcome) {
        if !self.clock || self.layer_blocked || self.side != Some(true) {
            return;
        }
        let Some(q) = sys.layer_exponent() else {
            return;
        };
        let Some([d, rd, rdd]) = sys.layer_coordinates(&self.y, &self.k[0]) else {
            return;
        };
        let h_t = self.h;
        let (rho, dir, h) = if outcome == StepOutcome::OnSurface {
            if !(rd > 0.0 && rd * rd >= LAYER_TURN * rdd.abs() * LAYER_MIN_DEPTH) {
                return;
            }
            // The clock step covering about the next step in t: Δt ≈ Δρ^q/ḋ.
            (0.0, 1.0, (rd * h_t).powf(1.0 / q))
        } else {
            if !(d > 0.0 && rd < 0.0 && rd * rd >= LAYER_TURN * rdd.abs() * d) {
                return;
            }
            let rho = d.powf(1.0 / q);
            let below = (d + rd * h_t).max(0.0).powf(1.0 / q);
            (rho, -1.0, (rho - below).max(1e-3 * rho))
        };
        if !(h.is_finite() && h > 0.0) {
            return;
        }
        self.layer = Some(Layer {
            q,
            rho,
            dir,
            h,
            fsal: false,
            h_t,
        });
    }

    /// The step to aim at the surface from the free side, when the natural step would reach it:
    /// the first root τ of d + ḋτ + d̈τ²/2 (the system's layer coordinates, d < 0, ḋ > 0), if it is
    /// shorter than the natural step and ends before `t_limit`. The motion is smooth up to the
    /// surface, so this lands on it or just short of it, where a trial step that straddles the
    /// kink would be rejected and its crossing estimated from a spoiled dense output.
    fn approach<S: System<N>>(&self, sys: &S, t_limit: f64) -> Option<Target> {
        if self.side != Some(false) || self.at_surface {
            return None;
        }
        let [d, rd, rdd] = sys.layer_coordinates(&self.y, &self.k[0])?;
        if !(d < 0.0 && rd > 0.0) {
            return None;
        }
        let disc = rd * rd - 2.0 * rdd * d;
        if disc.is_nan() || disc < 0.0 {
            return None;
        }
        let tau = -2.0 * d / (rd + disc.sqrt());
        (tau.is_finite()
            && tau < self.h
            && self.t + tau < t_limit
            && tau > 1e-13 * self.t.abs().max(1.0))
        .then_some(Target::Aimed(tau))
    }

    /// Leave the layer clock for steps in t (of size `h_t`), blocking it for the rest of this
    /// contact when it `failed`.
    fn stop_clock(&mut self, h_t: f64, failed: bool) {
        self.layer = None;
        self.layer_blocked |= failed;
        self.fsal_valid = false;
        self.at_surface = false;
        if h_t.is_finite() && h_t > 0.0 {
            self.h = h_t;
        }
    }

    /// One accepted step on the layer clock (see [`Layer`]), ending no later than `t_limit`
    /// (exactly on it if it is reached) and exactly on the surface coming out.
    fn clock_step<S: System<N>>(
        &mut self,
        sys: &S,
        t_limit: f64,
    ) -> Result<StepOutcome, IntegrationError> {
        let Some(mut l) = self.layer else {
            return self.step(sys, t_limit);
        };
        if !l.fsal {
            match sys.layer_rhs(self.t, &self.y, l.rho, &mut self.k[0]) {
                Some(tau) if tau.is_finite() => {
                    self.kt[0] = tau;
                    self.stats.rhs_evals += 1;
                    l.fsal = true;
                }
                _ => {
                    self.stop_clock(l.h_t, true);
                    return self.step(sys, t_limit);
                }
            }
        }
        let t_eps = 1e-14 * t_limit.abs().max(1.0);
        let mut aimed = false;
        // Whether a trial may land (end on ρ = 0): not after a landing was rejected. A landing
        // is the step −ρ whatever l.h is, so its retry must be a step of the shrunk size, or it
        // would repeat the rejected trial exactly.
        let mut may_land = true;
        let mut trials = 0u32;
        loop {
            trials += 1;
            if l.h < 1e-12 * l.rho.max(1e-3) || trials > MAX_TRIALS_PER_STEP {
                // The clock cannot be stepped here: go on in t.
                self.stop_clock(l.h_t, true);
                return self.step(sys, t_limit);
            }
            let mut h = l.dir * l.h;
            let landing = may_land
                && !aimed
                && l.dir < 0.0
                && (l.rho + 1.1 * h <= 0.0
                    || l.rho + h <= l.rho * LAYER_LAND_DEPTH.powf(1.0 / l.q));
            if landing {
                h = -l.rho;
            }
            let (err, valid) = self.trial::<S, true>(sys, h, l.rho);
            let finite = valid && err.is_finite() && finite_and_bounded(&self.y_new).is_ok();
            if !finite || err > 1.0 {
                // Rejected: the retry is smaller than the step just tried (not merely than l.h,
                // which a landing step does not use).
                self.stats.rejected += 1;
                l.h = if finite {
                    self.controller.reject(err, h.abs())
                } else {
                    0.25 * h.abs()
                };
                aimed = false;
                may_land &= !landing;
                continue;
            }
            self.build_dense(h);
            self.build_dense_t(h);
            if self.t_new > t_limit + t_eps {
                // Past the limit: retake the step to end on it (counted as a rejected trial).
                self.stats.rejected += 1;
                let theta = self.clock_fraction_at(t_limit, 0.5);
                l.h = h.abs() * theta;
                aimed = true;
                continue;
            }
            let at_limit = self.t_new >= t_limit - t_eps;
            let h_next = self.controller.accept(err, h.abs());
            self.t_old = self.t;
            self.t = if at_limit { t_limit } else { self.t_new };
            self.cont_t[1] += self.t - self.t_new;
            self.y = self.y_new;
            self.k[0] = self.k[6];
            self.kt[0] = self.kt[6];
            self.stats.accepted += 1;
            self.dense_on_clock = true;
            let dt = self.t - self.t_old;
            l.rho = if landing { 0.0 } else { l.rho + h };
            l.h = if aimed { h_next.max(h.abs()) } else { h_next };
            if landing {
                // On the surface, coming out: free flight from here (the dense output ends where
                // the state is moved to).
                let before = self.y;
                sys.to_free_side(&mut self.y);
                for i in 0..N {
                    self.cont[1][i] += self.y[i] - before[i];
                }
                self.side = Some(false);
                self.stats.events += 1;
                self.stop_clock(l.h_t.max(dt), false);
                return Ok(StepOutcome::OnSurface);
            }
            let outcome = if at_limit {
                StepOutcome::AtLimit
            } else {
                StepOutcome::Interior
            };
            if !self.clock_usable(sys, l.dir) {
                self.stop_clock(dt, false);
                return Ok(outcome);
            }
            self.layer = Some(l);
            return Ok(outcome);
        }
    }

    /// Whether the clock can go on from the current point (kt[0] ≠ 0): the depth still moves in
    /// the clock's direction and its turning point is far ahead (see [`LAYER_TURN`]).
    fn clock_usable<S: System<N>>(&self, sys: &S, dir: f64) -> bool {
        let tau = self.kt[0];
        let along = tau * dir;
        if along.is_nan() || along <= 0.0 {
            return false;
        }
        let dy: [f64; N] = std::array::from_fn(|i| self.k[0][i] / tau);
        let Some([d, rd, rdd]) = sys.layer_coordinates(&self.y, &dy) else {
            return false;
        };
        rd * dir > 0.0 && (rdd * rd >= 0.0 || rd * rd >= LAYER_TURN * rdd.abs() * d.max(0.0))
    }

    /// Dense-output coefficients of t over the trial step of size h on the layer clock.
    #[inline(always)]
    fn build_dense_t(&mut self, h: f64) {
        let kt = &self.kt;
        self.cont_t = dense_coefficients(self.t, self.t_new, h, |j| kt[j]);
    }
}

/// What the next trial step aims at.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Target {
    /// The controller's step size (clipped to t_limit).
    Natural,
    /// A located crossing (from an accepted trial): the retry ends on the surface.
    Located(f64),
    /// An estimated crossing (from a trial rejected because it straddled the surface): the retry
    /// ends near it, and the crossing is then located on that retry or the next step.
    Estimated(f64),
    /// A crossing predicted from the free side ([`Dopri5::approach`]), judged like a natural
    /// step: the step ends near it, and the crossing is then located as for `Estimated`.
    Aimed(f64),
}

/// Classical Runge–Kutta 4 with a fixed step h (the last step before `t_limit` is shortened), with
/// cubic Hermite dense output from (y, f) at both ends of the step. No event handling: this is the
/// method whose erratic convergence on the contact model motivates [`Dopri5`].
#[derive(Clone, Debug)]
pub struct Rk4<const N: usize> {
    h: f64,
    t: f64,
    y: [f64; N],
    f: [f64; N],
    t_old: f64,
    y_old: [f64; N],
    f_old: [f64; N],
    k: [[f64; N]; 3],
    stage: [f64; N],
    fsal_valid: bool,
    stats: Stats,
}

impl<const N: usize> Rk4<N> {
    /// A stepper starting at (t0, y0) with step h.
    pub fn new(t0: f64, y0: [f64; N], h: f64) -> Self {
        Rk4 {
            h,
            t: t0,
            y: y0,
            f: [0.0; N],
            t_old: t0,
            y_old: y0,
            f_old: [0.0; N],
            k: [[0.0; N]; 3],
            stage: [0.0; N],
            fsal_valid: false,
            stats: Stats::default(),
        }
    }

    /// Change the step size.
    pub fn set_step(&mut self, h: f64) {
        self.h = h;
    }

    /// Restart from (t, y).
    pub fn reset(&mut self, t: f64, y: [f64; N]) {
        self.t = t;
        self.t_old = t;
        self.y = y;
        self.y_old = y;
        self.fsal_valid = false;
    }

    /// One step of size min(h, t_limit − t).
    pub fn step<S: System<N>>(
        &mut self,
        sys: &S,
        t_limit: f64,
    ) -> Result<StepOutcome, IntegrationError> {
        if !self.fsal_valid {
            sys.rhs(self.t, &self.y, &mut self.f);
            self.stats.rhs_evals += 1;
            self.fsal_valid = true;
        }
        let clipped = self.t + 1.01 * self.h >= t_limit;
        let h = if clipped { t_limit - self.t } else { self.h };
        if h <= 0.0 {
            self.t_old = self.t;
            self.y_old = self.y;
            self.f_old = self.f;
            return Ok(StepOutcome::AtLimit);
        }
        let (t, y) = (self.t, self.y);
        let [k2, k3, k4] = &mut self.k;
        let s = &mut self.stage;
        for i in 0..N {
            s[i] = y[i] + 0.5 * h * self.f[i];
        }
        sys.rhs(t + 0.5 * h, s, k2);
        for i in 0..N {
            s[i] = y[i] + 0.5 * h * k2[i];
        }
        sys.rhs(t + 0.5 * h, s, k3);
        for i in 0..N {
            s[i] = y[i] + h * k3[i];
        }
        sys.rhs(t + h, s, k4);
        let mut y_new = [0.0; N];
        for i in 0..N {
            y_new[i] = y[i] + h / 6.0 * (self.f[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        if let Err(nonfinite) = finite_and_bounded(&y_new) {
            let t = t + h;
            return Err(if nonfinite {
                IntegrationError::NonFinite { t }
            } else {
                IntegrationError::Diverged { t }
            });
        }
        self.t_old = t;
        self.y_old = y;
        self.f_old = self.f;
        self.t = if clipped { t_limit } else { t + h };
        self.y = y_new;
        sys.rhs(self.t, &self.y, &mut self.f);
        self.stats.rhs_evals += 4;
        self.stats.accepted += 1;
        Ok(if clipped {
            StepOutcome::AtLimit
        } else {
            StepOutcome::Interior
        })
    }

    /// Cubic Hermite interpolation on the last step.
    pub fn dense(&self, t: f64, out: &mut [f64; N]) {
        let h = self.t - self.t_old;
        if h <= 0.0 {
            *out = self.y;
            return;
        }
        let s = (t - self.t_old) / h;
        let (s2, s3) = (s * s, s * s * s);
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = s3 - 2.0 * s2 + s;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h11 = s3 - s2;
        for i in 0..N {
            out[i] = h00 * self.y_old[i]
                + h10 * h * self.f_old[i]
                + h01 * self.y[i]
                + h11 * h * self.f[i];
        }
    }
}

/// Either stepper behind one interface (the method is a run-time choice of the user).
#[derive(Clone, Debug)]
pub enum Integrator<const N: usize> {
    Dopri5(Box<Dopri5<N>>),
    Rk4(Box<Rk4<N>>),
}

impl<const N: usize> Integrator<N> {
    /// Current time.
    pub fn t(&self) -> f64 {
        match self {
            Integrator::Dopri5(s) => s.t,
            Integrator::Rk4(s) => s.t,
        }
    }

    /// Current state.
    pub fn y(&self) -> &[f64; N] {
        match self {
            Integrator::Dopri5(s) => &s.y,
            Integrator::Rk4(s) => &s.y,
        }
    }

    /// Work counters.
    pub fn stats(&self) -> Stats {
        match self {
            Integrator::Dopri5(s) => s.stats,
            Integrator::Rk4(s) => s.stats,
        }
    }

    /// One step not beyond `t_limit`.
    #[inline]
    pub fn step<S: System<N>>(
        &mut self,
        sys: &S,
        t_limit: f64,
    ) -> Result<StepOutcome, IntegrationError> {
        match self {
            Integrator::Dopri5(s) => s.step(sys, t_limit),
            Integrator::Rk4(s) => s.step(sys, t_limit),
        }
    }

    /// Dense output on the last step.
    #[inline]
    pub fn dense(&self, t: f64, out: &mut [f64; N]) {
        match self {
            Integrator::Dopri5(s) => s.dense(t, out),
            Integrator::Rk4(s) => s.dense(t, out),
        }
    }

    /// Shift the time origin by −dt.
    pub fn rebase(&mut self, dt: f64) {
        match self {
            Integrator::Dopri5(s) => s.rebase(dt),
            Integrator::Rk4(s) => {
                s.t -= dt;
                s.t_old -= dt;
            }
        }
    }

    /// Restart from (t, y) (after the system changed).
    pub fn reset(&mut self, t: f64, y: [f64; N]) {
        match self {
            Integrator::Dopri5(s) => s.reset(t, y),
            Integrator::Rk4(s) => s.reset(t, y),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Harmonic oscillator ẍ = −x.
    struct Harmonic;
    impl System<2> for Harmonic {
        fn rhs(&self, _t: f64, y: &[f64; 2], dy: &mut [f64; 2]) {
            dy[0] = y[1];
            dy[1] = -y[0];
        }
    }

    #[test]
    fn dopri5_meets_tolerance_on_harmonic_oscillator() {
        for tol in [1e-6, 1e-9, 1e-12] {
            let mut s = Dopri5::new(0.0, [1.0, 0.0], tol, tol);
            let t_end = 20.0;
            while s.t() < t_end {
                s.step(&Harmonic, t_end).unwrap();
            }
            let err = (s.y()[0] - t_end.cos()).abs() + (s.y()[1] + t_end.sin()).abs();
            println!("tol {tol:e}: error {err:.3e}, {:?}", s.stats());
            assert!(err < 200.0 * tol, "tol {tol}: err {err}");
            assert_eq!(s.t(), t_end);
        }
    }

    #[test]
    fn dopri5_dense_output_is_accurate_inside_steps() {
        let mut s = Dopri5::new(0.0, [1.0, 0.0], 1e-10, 1e-10);
        let mut worst = 0.0f64;
        let mut out = [0.0; 2];
        while s.t() < 10.0 {
            s.step(&Harmonic, 10.0).unwrap();
            for j in 1..10 {
                let t = s.t_prev() + (s.t() - s.t_prev()) * j as f64 / 10.0;
                s.dense(t, &mut out);
                worst = worst.max((out[0] - t.cos()).abs());
            }
        }
        println!("dense-output max error {worst:.3e}");
        assert!(worst < 1e-8);
    }

    #[test]
    fn a_step_to_a_limit_within_the_resolution_of_t_lands_on_it() {
        let mut s = Dopri5::new(1.0, [1.0, 0.0], 1e-8, 1e-8);
        let limit = 1.0 + 4e-16;
        s.step(&Harmonic, limit).unwrap();
        assert_eq!(s.t(), limit, "no endless loop of empty steps");
    }

    #[test]
    fn rk4_has_fourth_order() {
        let err = |n: usize| {
            let mut s = Rk4::new(0.0, [1.0, 0.0], 10.0 / n as f64);
            while s.t < 10.0 {
                s.step(&Harmonic, 10.0).unwrap();
            }
            (s.y[0] - 10f64.cos()).abs()
        };
        let (e1, e2) = (err(200), err(400));
        let order = (e1 / e2).log2();
        println!("RK4 errors {e1:.3e} {e2:.3e}, order {order:.3}");
        assert!((order - 4.0).abs() < 0.1);
    }

    /// A ball dropped on a soft floor: ẍ = −1 + k·(−x)^γ for x < 0, a 1-D caricature of the contact.
    /// Its energy E = ẋ²/2 + x + k (−x)^{γ+1}/(γ+1) is conserved.
    struct SoftFloor {
        k: f64,
        gamma: f64,
        locate_events: bool,
    }
    impl System<2> for SoftFloor {
        fn rhs(&self, _t: f64, y: &[f64; 2], dy: &mut [f64; 2]) {
            dy[0] = y[1];
            dy[1] = -1.0
                + if y[0] < 0.0 {
                    self.k * (-y[0]).powf(self.gamma)
                } else {
                    0.0
                };
        }
        fn switching(&self, y: &[f64; 2]) -> Option<f64> {
            self.locate_events.then_some(-y[0])
        }
    }
    impl SoftFloor {
        fn energy(&self, y: &[f64; 2]) -> f64 {
            let wall = if y[0] < 0.0 {
                self.k * (-y[0]).powf(self.gamma + 1.0) / (self.gamma + 1.0)
            } else {
                0.0
            };
            0.5 * y[1] * y[1] + y[0] + wall
        }
        /// Energy drift after 30 time units (about ten bounces) from rest at height 1.
        fn drift(&self, tol: f64) -> (f64, Stats) {
            let mut s = Dopri5::new(0.0, [1.0, 0.0], tol, 1e-2 * tol);
            while s.t() < 30.0 {
                s.step(self, 30.0).unwrap();
            }
            ((self.energy(s.y()) - 1.0).abs(), s.stats())
        }
    }

    #[test]
    fn dopri5_ends_steps_on_the_switching_surface() {
        // Dropped from height 1, the ball reaches the floor at t = √2 exactly.
        let sys = SoftFloor {
            k: 100.0,
            gamma: 0.75,
            locate_events: true,
        };
        let mut s = Dopri5::new(0.0, [1.0, 0.0], 1e-10, 1e-12);
        let (mut t_before, mut x_before) = (0.0, 1.0);
        while s.stats().events == 0 {
            (t_before, x_before) = (s.t(), s.y()[0]);
            s.step(&sys, 10.0).unwrap();
        }
        // The surface is at the end of the step that reported the event, or (when the previous
        // step stopped within the resolution of t before it) at its start.
        let (t, x) = if s.y()[0].abs() < x_before.abs() {
            (s.t(), s.y()[0])
        } else {
            (t_before, x_before)
        };
        println!("first event at t = {t:.15}, x = {x:e}");
        assert!((t - 2f64.sqrt()).abs() < 1e-10);
        assert!(x.abs() < 1e-10);
    }

    #[test]
    fn step_says_whether_it_ended_on_the_surface_at_the_limit_or_inside() {
        let sys = SoftFloor {
            k: 100.0,
            gamma: 0.75,
            locate_events: true,
        };
        let mut s = Dopri5::new(0.0, [1.0, 0.0], 1e-9, 1e-11);
        let mut on_surface = 0;
        loop {
            match s.step(&sys, 30.0).unwrap() {
                StepOutcome::OnSurface => {
                    on_surface += 1;
                    assert!(s.y()[0].abs() < 1e-9, "x = {:e} at t = {}", s.y()[0], s.t());
                }
                StepOutcome::Interior => assert!(s.t() < 30.0),
                StepOutcome::AtLimit => {
                    assert_eq!(s.t(), 30.0);
                    break;
                }
            }
        }
        // About ten bounces, two crossings each; a graze at a step's start is not an end.
        assert!(on_surface >= 18, "{on_surface} steps ended on the floor");
        assert!(on_surface as u64 <= s.stats().events);
        let mut rk4 = Rk4::new(0.0, [1.0, 0.0], 0.3);
        assert_eq!(rk4.step(&Harmonic, 1.0), Ok(StepOutcome::Interior));
        while rk4.step(&Harmonic, 1.0) != Ok(StepOutcome::AtLimit) {}
        assert_eq!(rk4.t, 1.0);
    }

    #[test]
    fn event_location_beats_plain_error_control_on_a_soft_contact() {
        for tol in [1e-8, 1e-10] {
            let with = SoftFloor {
                k: 100.0,
                gamma: 0.75,
                locate_events: true,
            };
            let without = SoftFloor {
                locate_events: false,
                ..with
            };
            let ((dw, sw), (dn, sn)) = (with.drift(tol), without.drift(tol));
            println!("tol {tol:e}: drift with events {dw:.3e} ({sw:?}), without {dn:.3e} ({sn:?})");
            // Free flight of 2√2 between contacts: about ten bounces, two crossings each.
            assert!(sw.events >= 18, "{} events", sw.events);
            assert!(dw < 50.0 * tol, "drift {dw} at tol {tol}");
            assert!(dw * 20.0 < dn, "events must pay: {dw} vs {dn}");
            assert!(sw.rhs_evals < sn.rhs_evals * 3 / 2, "at a modest price");
        }
    }

    /// [`SoftFloor`] with its layer clock ρ = (−x)^(1/q) (see [`Layer`]): on it the floor's force
    /// is kρ^(qγ), a polynomial in ρ for qγ an integer.
    struct ClockedFloor {
        floor: SoftFloor,
        q: f64,
    }
    impl System<2> for ClockedFloor {
        fn rhs(&self, t: f64, y: &[f64; 2], dy: &mut [f64; 2]) {
            self.floor.rhs(t, y, dy);
        }
        fn switching(&self, y: &[f64; 2]) -> Option<f64> {
            self.floor.switching(y)
        }
        fn switching_rate(&self, _y: &[f64; 2], dy: &[f64; 2]) -> Option<f64> {
            Some(-dy[0])
        }
        fn layer_exponent(&self) -> Option<f64> {
            Some(self.q)
        }
        fn layer_rhs(&self, _t: f64, y: &[f64; 2], rho: f64, dy: &mut [f64; 2]) -> Option<f64> {
            let rate = -y[1];
            if rate == 0.0 || !rate.is_finite() {
                return None;
            }
            let tau = self.q * rho.powf(self.q - 1.0) / rate;
            dy[0] = tau * y[1];
            dy[1] = tau * (-1.0 + self.floor.k * rho.powf(self.q * self.floor.gamma));
            Some(tau)
        }
        fn layer_coordinates(&self, y: &[f64; 2], dy: &[f64; 2]) -> Option<[f64; 3]> {
            Some([-y[0], -y[1], -dy[1]])
        }
        fn to_free_side(&self, y: &mut [f64; 2]) {
            y[0] = 0.0;
        }
    }

    /// Energy drift after 30 time units from rest at height 1, and the work, with the layer
    /// clock or (`clock` false) stepping in t with event location only.
    fn clocked_drift(sys: &ClockedFloor, tol: f64, clock: bool) -> (f64, Stats) {
        let mut s = Dopri5::new(0.0, [1.0, 0.0], tol, 1e-2 * tol);
        if !clock {
            s = s.without_layer_clock();
        }
        while s.t() < 30.0 {
            s.step(sys, 30.0).unwrap();
        }
        ((sys.floor.energy(s.y()) - 1.0).abs(), s.stats())
    }

    /// The layer clock crosses each boundary layer of the soft contact (force ∝ depth^(3/4),
    /// singular stiffness at the floor) in a few full-order steps and lands on the floor exactly
    /// coming out (to rounding: no event is counted twice): the energy is conserved to the
    /// tolerance, with at least a fifth less work than steps in t, which grade their steps
    /// towards the floor on both sides of every contact (this contact is long, and its inside
    /// takes the same steps either way).
    #[test]
    fn the_layer_clock_crosses_the_contact_layers_in_few_steps() {
        let sys = ClockedFloor {
            floor: SoftFloor {
                k: 100.0,
                gamma: 0.75,
                locate_events: true,
            },
            q: 4.0,
        };
        for tol in [1e-8, 1e-10] {
            let ((dc, sc), (dt, st)) = (
                clocked_drift(&sys, tol, true),
                clocked_drift(&sys, tol, false),
            );
            println!("tol {tol:e}: drift on the clock {dc:.3e} ({sc:?}), in t {dt:.3e} ({st:?})");
            assert!(sc.events >= 18 && sc.events == st.events, "{sc:?} {st:?}");
            assert!(dc < 50.0 * tol, "drift {dc} at tol {tol}");
            assert!(
                5 * sc.rhs_evals < 4 * st.rhs_evals,
                "the clock must pay: {sc:?} vs {st:?}"
            );
        }
    }

    /// On the rotor (the paper's ω = 3.6, whose period starts in contact): one period stepped on
    /// the layer clock gives the state, and the dense output in between, that steps in t give at
    /// a tolerance 10⁴ times tighter, as closely as steps in t at the same tolerance do (within
    /// 3×); at the tight tolerance the two agree to its level.
    #[test]
    fn the_layer_clock_gives_the_rotor_s_motion_and_its_dense_output() {
        use crate::model::{Params, Rotor};
        use crate::simulate::{CancelToken, IntegratorSettings, Simulation};
        let p = Params::PAPER.with_omega(3.6);
        let mut sim = Simulation::new(&p, &IntegratorSettings::default(), Rotor::initial_state());
        sim.run_periods(300, &CancelToken::new()).unwrap();
        let x0 = *sim.state();
        assert!(x0[0].hypot(x0[1]) > 1.0, "the period starts in contact");
        let rotor = Rotor::new(&p);
        let period = p.period();
        // The state at 16 times of the period (from the dense output) and at its end.
        let run = |tol: f64, clock: bool| -> (Vec<[f64; 4]>, Stats) {
            let mut s = Dopri5::new(0.0, x0, tol, tol);
            if !clock {
                s = s.without_layer_clock();
            }
            let mut out = Vec::new();
            let mut next = 1;
            while s.t() < period {
                s.step(&rotor, period).unwrap();
                while next < 16 && period * next as f64 / 16.0 <= s.t() {
                    let mut y = [0.0; 4];
                    s.dense(period * next as f64 / 16.0, &mut y);
                    out.push(y);
                    next += 1;
                }
            }
            out.push(*s.y());
            (out, s.stats())
        };
        let worst = |a: &[[f64; 4]], b: &[[f64; 4]]| {
            a.iter()
                .zip(b)
                .flat_map(|(u, v)| u.iter().zip(v).map(|(x, y)| (x - y).abs()))
                .fold(0.0f64, f64::max)
        };
        let (reference, _) = run(1e-12, false);
        let (fine, _) = run(1e-12, true);
        let (coarse, sc) = run(1e-8, true);
        let (coarse_t, st) = run(1e-8, false);
        println!(
            "clock at 1e-12 {:.1e}, at 1e-8 {:.1e} ({sc:?}); t at 1e-8 {:.1e} ({st:?})",
            worst(&fine, &reference),
            worst(&coarse, &reference),
            worst(&coarse_t, &reference)
        );
        assert_eq!(reference.len(), 16);
        assert!(worst(&fine, &reference) < 1e-10);
        assert!(worst(&coarse, &reference) < 3.0 * worst(&coarse_t, &reference).max(1e-8));
        assert!(
            sc.events == 2 && st.events == 2,
            "one contact: {sc:?} {st:?}"
        );
    }

    #[test]
    fn first_crossing_finds_the_roots_of_polynomials() {
        // (s(θ), side at the start, the first root): linear, the first of two roots, a cubic
        // from below the surface, a quadratic with its root between the last two samples.
        type Polynomial<'a> = &'a dyn Fn(f64) -> f64;
        let cases: [(Polynomial, bool, f64); 4] = [
            (&|t| 0.3 - t, true, 0.3),
            (&|t| (t - 0.2) * (t - 0.6), true, 0.2),
            (&|t| t * t * t - 0.1, false, 0.1f64.cbrt()),
            (&|t| 1.0 - 1.6 * t * t, true, 1.0 / 1.6f64.sqrt()),
        ];
        for (s, positive, root) in cases {
            let evals = std::cell::Cell::new(0);
            let counted = |t: f64| {
                evals.set(evals.get() + 1);
                s(t)
            };
            let theta = first_crossing(counted, s(0.0), positive, 1e-15).unwrap();
            println!("root {root}: θ = {theta}, {} evaluations", evals.get());
            assert!((theta - root).abs() < 1e-14, "{theta} vs {root}");
            // Reported from the far side: s(θ) has left the starting side.
            assert!((s(theta) > 0.0) != positive || s(theta) == 0.0);
            // Illinois converges superlinearly: far fewer evaluations than bisection's ~50.
            assert!(evals.get() <= 16, "{} evaluations", evals.get());
        }
    }

    #[test]
    fn first_crossing_reports_grazes_and_misses() {
        // No sample on the other side: no crossing, including a brief excursion between samples.
        assert_eq!(first_crossing(|t| 1.0 + t, 1.0, true, 1e-12), None);
        let brief = |t: f64| (t - 0.3) * (t - 0.4);
        assert_eq!(first_crossing(brief, brief(0.0), true, 1e-12), None);
        // Starting on the surface and leaving it to the other side at once: a graze at θ = 0.
        assert_eq!(first_crossing(|t| -t, 0.0, true, 1e-12), Some(0.0));
        // Landing on the surface exactly is the crossing, from either side (regula falsi lands
        // on the root of a linear s at once; the far end of the bracket is 0.25).
        assert_eq!(
            first_crossing(|t| t - 0.125, -0.125, false, 1e-3),
            Some(0.125)
        );
        assert_eq!(
            first_crossing(|t| 0.125 - t, 0.125, true, 1e-3),
            Some(0.125)
        );
        // A sample exactly on the surface (θ = ¼) is the crossing, not a graze at θ = 0.
        assert_eq!(first_crossing(|t| t - 0.25, -0.25, false, 1e-3), Some(0.25));
        // The tolerance bounds the bracket: the reported θ is at most tol past the root.
        let theta = first_crossing(|t| 0.55 - t, 0.55, true, 1e-3).unwrap();
        assert!((0.55..0.55 + 1e-3).contains(&theta), "{theta}");
    }

    #[test]
    fn controller_grows_after_small_errors_and_shrinks_after_large_ones() {
        let mut c = Controller::new();
        // A tiny error asks for a huge step: the growth is clamped to a factor 10.
        let grown = c.accept(1e-12, 1.0);
        assert_eq!(grown, 10.0, "at most ten times larger");
        let h = c.reject(1e6, 1.0);
        assert_eq!(h, 0.2, "at most five times smaller");
        // Right after a rejection the step may not grow.
        assert!(c.accept(1e-8, 0.5) <= 0.5);
        // The PI formula in between: h_new = h · 0.9 · err^(−0.17) · err_old^(0.04).
        let mut c = Controller::new();
        c.accept(0.5, 1.0);
        let h_new = c.accept(0.3, 1.0);
        let expect = 0.9 * 0.3f64.powf(-0.17) * 0.5f64.powf(0.04);
        assert!((h_new / expect - 1.0).abs() < 1e-3, "{h_new} vs {expect}");
    }

    #[test]
    fn divergence_is_reported_not_drawn() {
        struct Blowup;
        impl System<1> for Blowup {
            fn rhs(&self, _t: f64, y: &[f64; 1], dy: &mut [f64; 1]) {
                dy[0] = y[0] * y[0];
            }
        }
        let mut s = Dopri5::new(0.0, [1.0], 1e-8, 1e-8);
        let r = (0..100_000).try_for_each(|_| s.step(&Blowup, 2.0).map(drop));
        assert!(r.is_err(), "ẏ = y² from 1 blows up at t = 1");
        assert!(s.t() < 1.0 + 1e-6);
    }
}
