//! Contact statistics of a motion, measured on the integrator's own steps: the stepper ends a
//! step exactly where the rotor reaches the stator (r = 1, [`StepOutcome::OnSurface`]), so each
//! accepted step lies on one side of the surface and the contact intervals are sums of whole
//! steps, with entry and exit times located to the stepper's tolerance — no sampling.
//!
//! Over a window of accepted steps covering the time span 𝒯 (whole forcing periods T = 2π/ω):
//!
//! ```text
//!     contact fraction   = |{t : r(t) > 1}| / 𝒯
//!     impacts            = number of entries into contact (a window of whole cycles of a
//!                          periodic orbit: the number of contact intervals per cycle)
//!     max penetration    = max_t (r − 1),   peak force = ω_s (max penetration)^γ
//!     mean force         = ∫ f_r dt / |{t : r > 1}|   (the mean over the contact)
//!     friction energy    = (T/𝒯) ∫ μ f_r (x ẏ − y ẋ)/r dt    per forcing period
//!     whirl revolutions  = (T/𝒯) ∫ θ̇ dt / 2π,   θ̇ = (x ẏ − y ẋ)/r²
//!     1× components      F = (1/𝒯) ∫ z e^{−iωt} dt,  B = (1/𝒯) ∫ z e^{+iωt} dt,  z = x + iy
//!     orbit directivity  ⟨Im(w̄ ż)⟩ / √(⟨|w|²⟩ ⟨|ż|²⟩),   w = z − z̄,  z̄ = ⟨z⟩
//! ```
//!
//! The orbit directivity is the whole orbit's precession about its centre: its angular momentum
//! there, normalised by its Cauchy–Schwarz bound — +1 a forward circle, −1 a backward one, 0 a
//! straight line, 2ab/(a² + b²) an ellipse of half-axes a, b run forward (every frequency counts,
//! where the 1× directivity sees one). ⟨Im(w̄ ż)⟩ = ⟨x ẏ − y ẋ⟩ − x̄ Δy/𝒯 + ȳ Δx/𝒯 and
//! ⟨|w|²⟩ = ⟨|z|²⟩ − |z̄|², so both come from running sums.
//!
//! The friction force −μ f_r e_θ does the work −μ f_r r θ̇ on the rotor, so μ f_r r θ̇ is the power
//! it dissipates (negative where the rotor whirls backward: the model's friction keeps its sign,
//! and a backward whirl is driven by it — dry whip). The integrals are 3-point Gauss–Legendre sums
//! on each step's dense output (exact to degree 5 on a smooth step; the steps next to the
//! surface are short, on the layer clock). A maximum of r inside a contact step is located where
//! x ẋ + y ẏ changes sign along the dense output.
//!
//! With [`Method::Rk4`](crate::integrate::Method::Rk4) (no event location) a step may straddle
//! the surface; it counts on the side of its midpoint, so the contact times are resolved to a
//! step.

use serde::Serialize;

use crate::analysis::rub::{RubRegime, Whirl, classify_regime, classify_whirl};
use crate::integrate::first_crossing;
use crate::model::{Params, Rotor, State};
use crate::simulate::{CancelToken, SimError, Simulation, StepObserver, StepView};

/// Gauss–Legendre nodes on [0, 1] and their weights (3 points).
const GAUSS_NODES: [f64; 3] = [
    0.5 - 0.387_298_334_620_741_7,
    0.5,
    0.5 + 0.387_298_334_620_741_7,
];
const GAUSS_WEIGHTS: [f64; 3] = [5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0];

/// How many of a sweep's recorded periods (the last ones) its contact statistics are measured
/// over, where every recorded period is integrated: metering a step costs about half a step, so
/// all 200 would slow a sweep by a quarter. 24 is a whole number of cycles of every period k
/// dividing it (1, 2, 3, 4, 6, 8, 12); for other periods the per-period figures are off by at
/// most one interval in 24 periods. A cycle recorded once is metered over its k periods.
pub const CONTACT_PERIODS: usize = 24;

/// The largest number of contact intervals a meter keeps for drawing ([`ContactMeter::intervals`]).
pub const MAX_KEPT_INTERVALS: usize = 10_000;

/// Accumulates the contact statistics of the steps it is shown ([`StepObserver`]); read them
/// with [`ContactMeter::finish`].
#[derive(Clone, Debug)]
pub struct ContactMeter {
    rotor: Rotor,
    omega: f64,
    mu: f64,
    /// ω_s > 0: there is a stator to touch.
    stiff: bool,
    total_time: f64,
    contact_time: f64,
    entries: u64,
    /// The side of the last step seen (true: in contact).
    last_side: Option<bool>,
    max_penetration: f64,
    force_integral: f64,
    friction_work: f64,
    theta_advance: f64,
    forward_time: f64,
    /// ∫ z e^{−iωt} dt and ∫ z e^{+iωt} dt as (re, im).
    forward_1x: (f64, f64),
    backward_1x: (f64, f64),
    /// ∫ x dt, ∫ y dt, ∫ |z|² dt, ∫ |ż|² dt, ∫ (x ẏ − y ẋ) dt.
    moments: [f64; 5],
    /// The first state seen, and the last step's end.
    first: Option<State>,
    last: State,
    /// Contact intervals (absolute times) when kept.
    intervals: Option<Vec<(f64, f64)>>,
    /// Whether the contact interval under way is in `intervals`.
    keeping: bool,
    /// Contact intervals not kept (beyond [`MAX_KEPT_INTERVALS`]).
    dropped: u64,
}

impl ContactMeter {
    /// A meter for runs of `params`.
    pub fn new(params: &Params) -> Self {
        ContactMeter {
            rotor: Rotor::new(params),
            omega: params.omega,
            mu: params.mu,
            stiff: params.omega_s > 0.0,
            total_time: 0.0,
            contact_time: 0.0,
            entries: 0,
            last_side: None,
            max_penetration: 0.0,
            force_integral: 0.0,
            friction_work: 0.0,
            theta_advance: 0.0,
            forward_time: 0.0,
            forward_1x: (0.0, 0.0),
            backward_1x: (0.0, 0.0),
            moments: [0.0; 5],
            first: None,
            last: [0.0; 4],
            intervals: None,
            keeping: false,
            dropped: 0,
        }
    }

    /// Also keep the contact intervals (absolute start and end times, at most
    /// [`MAX_KEPT_INTERVALS`]), for drawing them.
    pub fn keeping_intervals(mut self) -> Self {
        self.intervals = Some(Vec::new());
        self
    }

    /// The contact intervals seen so far, when kept ([`ContactMeter::keeping_intervals`]).
    pub fn intervals(&self) -> &[(f64, f64)] {
        self.intervals.as_deref().unwrap_or(&[])
    }

    /// How many contact intervals were seen but not kept (beyond [`MAX_KEPT_INTERVALS`]).
    pub fn intervals_dropped(&self) -> u64 {
        self.dropped
    }

    /// The statistics of the steps seen (a window of whole forcing periods: the 1× components
    /// and the per-period figures assume it).
    pub fn finish(&self) -> ContactStats {
        let period = std::f64::consts::TAU / self.omega;
        let span = self.total_time.max(f64::MIN_POSITIVE);
        // A window of whole periods: its count, not the sum of its steps' rounding.
        let periods = {
            let p = self.total_time / period;
            if (p - p.round()).abs() < 1e-6 * p.max(1.0) {
                p.round()
            } else {
                p
            }
        };
        let per_period = |v: f64| v / periods.max(f64::MIN_POSITIVE);
        let revolutions = self.theta_advance / std::f64::consts::TAU;
        let abs = |(re, im): (f64, f64)| re.hypot(im) / span;
        let (f1, b1) = (abs(self.forward_1x), abs(self.backward_1x));
        let contact_fraction = (self.contact_time / span).clamp(0.0, 1.0);
        let whirl_revolutions_per_period = per_period(revolutions);
        let floor = self.first.map_or(f64::INFINITY, |f| self.noise_floor(f));
        let directivity_1x = (f1 + b1 > floor).then(|| (f1 - b1) / (f1 + b1));
        let regime = classify_regime(
            contact_fraction,
            self.entries,
            revolutions,
            self.last_side == Some(true),
        );
        let orbit_directivity = self.orbit_directivity();
        let whirl = classify_whirl(regime, revolutions, directivity_1x, orbit_directivity);
        ContactStats {
            periods,
            contact_fraction,
            impacts: self.entries,
            impacts_per_period: per_period(self.entries as f64),
            impacts_per_whirl: (revolutions.abs() >= 0.5)
                .then(|| self.entries as f64 / revolutions.abs()),
            max_penetration: self.max_penetration,
            peak_force: self.rotor.radial_force_at_depth(self.max_penetration),
            mean_force: if self.contact_time > 0.0 {
                self.force_integral / self.contact_time
            } else {
                0.0
            },
            friction_energy: per_period(self.friction_work),
            whirl_revolutions_per_period,
            forward_share: (self.forward_time / span).clamp(0.0, 1.0),
            forward_1x: f1,
            backward_1x: b1,
            directivity_1x,
            orbit_directivity,
            regime,
            whirl,
        }
    }

    /// ⟨Im(w̄ ż)⟩ / √(⟨|w|²⟩ ⟨|ż|²⟩) (see the module's formulas); `None` for a window without
    /// motion.
    fn orbit_directivity(&self) -> Option<f64> {
        let span = self.total_time;
        let first = self.first?;
        if span.is_nan() || span <= 0.0 {
            return None;
        }
        let [sx, sy, sz2, sv2, cross] = self.moments.map(|m| m / span);
        let (dx, dy) = (self.last[0] - first[0], self.last[1] - first[1]);
        let momentum = cross - sx * dy / span + sy * dx / span;
        let spread = (sz2 - sx * sx - sy * sy).max(0.0);
        let bound = (spread * sv2).sqrt();
        // An orbit smaller than the rounding of its position has no direction.
        (spread.sqrt() > self.noise_floor(first)).then(|| (momentum / bound).clamp(-1.0, 1.0))
    }

    /// The smallest orbit size that has a direction: 1e-9 of the distance from the stator's
    /// centre (the integration's relative accuracy and more), measured at the window's start.
    fn noise_floor(&self, first: State) -> f64 {
        1e-9 * (1.0 + first[0].hypot(first[1]))
    }

    /// Count the penetration at a state in contact.
    fn penetration(&mut self, s: &State) {
        let r = (s[0] * s[0] + s[1] * s[1]).sqrt();
        self.max_penetration = self.max_penetration.max(r - 1.0);
    }

    /// The largest r inside a contact step: where x ẋ + y ẏ falls through zero.
    fn interior_maximum(&mut self, step: &StepView<'_>, start: &State, end: &State) {
        let radial = |s: &State| s[0] * s[2] + s[1] * s[3];
        if !(radial(start) > 0.0 && radial(end) < 0.0) {
            return;
        }
        let (t0, t1) = (step.t_start, step.t_end);
        let at = |theta: f64| radial(&step.state_at(t0 + theta * (t1 - t0)));
        if let Some(theta) = first_crossing(at, radial(start), true, 1e-12) {
            let s = step.state_at(t0 + theta * (t1 - t0));
            self.penetration(&s);
        }
    }
}

impl StepObserver for ContactMeter {
    fn observe(&mut self, step: &StepView<'_>) {
        let (t0, t1) = (step.t_start, step.t_end);
        let h = t1 - t0;
        if h.is_nan() || h <= 0.0 {
            return;
        }
        let nodes = GAUSS_NODES.map(|c| t0 + c * h);
        let states = nodes.map(|t| step.state_at(t));
        let mid = &states[1];
        // Without a stator stiffness there is no contact, wherever the rotor is.
        let in_contact = self.stiff && mid[0] * mid[0] + mid[1] * mid[1] > 1.0;
        self.total_time += h;
        if self.first.is_none() {
            self.first = Some(step.state_at(t0));
        }
        self.last = step.end_state();
        for ((&t, s), w) in nodes.iter().zip(&states).zip(GAUSS_WEIGHTS) {
            self.integrate_node(t, s, w * h, in_contact);
        }
        if in_contact {
            self.contact_time += h;
            self.contact_step(step, &states);
        }
        self.last_side = Some(in_contact);
    }
}

impl ContactMeter {
    /// Add one quadrature node (local time t, state s, weight w) to the integrals.
    #[inline(always)]
    fn integrate_node(&mut self, t: f64, s: &State, w: f64, in_contact: bool) {
        let [x, y, vx, vy] = *s;
        let r2 = x * x + y * y;
        let cross = x * vy - y * vx;
        // The orbit's moments and 1× components about the window's first point, not the
        // stator's centre: a small orbit far from it keeps its digits (a constant offset adds
        // nothing to either over whole periods, but rounds away a small orbit measured from
        // afar).
        let origin = self.first.unwrap_or_default();
        let (px, py) = (x - origin[0], y - origin[1]);
        let m = &mut self.moments;
        m[0] += w * px;
        m[1] += w * py;
        m[2] += w * (px * px + py * py);
        m[3] += w * (vx * vx + vy * vy);
        m[4] += w * (px * vy - py * vx);
        if r2 > 0.0 {
            let thetadot = cross / r2;
            self.theta_advance += w * thetadot;
            if thetadot > 0.0 {
                self.forward_time += w;
            }
        }
        let (sin, cos) = crate::fastmath::sin_cos(self.omega * t);
        let (xc, ys, yc, xs) = (px * cos, py * sin, py * cos, px * sin);
        self.forward_1x.0 += w * (xc + ys);
        self.forward_1x.1 += w * (yc - xs);
        self.backward_1x.0 += w * (xc - ys);
        self.backward_1x.1 += w * (yc + xs);
        if in_contact && r2 > 1.0 {
            let r = r2.sqrt();
            let fr = self.rotor.radial_force(r);
            self.force_integral += w * fr;
            self.friction_work += w * self.mu * fr * cross / r;
        }
    }

    /// The penetration, entries and intervals of a step in contact (`nodes`: its Gauss nodes).
    fn contact_step(&mut self, step: &StepView<'_>, nodes: &[State; 3]) {
        let (start, end) = (step.state_at(step.t_start), step.end_state());
        for s in nodes.iter().chain([&start, &end]) {
            self.penetration(s);
        }
        self.interior_maximum(step, &start, &end);
        let entered = self.last_side == Some(false);
        if entered {
            self.entries += 1;
        }
        if let Some(list) = &mut self.intervals {
            let (a, b) = (
                step.period_start + step.t_start,
                step.period_start + step.t_end,
            );
            // A step that did not enter contact continues the interval before it (in contact
            // across a period boundary too, whose time is recomputed there), if that one is
            // kept; one that entered starts a new one while there is room.
            if !entered && !list.is_empty() {
                if self.keeping
                    && let Some(last) = list.last_mut()
                {
                    last.1 = b;
                }
            } else if list.len() < MAX_KEPT_INTERVALS {
                list.push((a, b));
                self.keeping = true;
            } else {
                self.keeping = false;
                self.dropped += 1;
            }
        }
    }
}

/// The contact statistics of a motion over a window of forcing periods (see the module's
/// formulas), with its rub regime and whirl direction. The default is a window without steps.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct ContactStats {
    /// The window's length in forcing periods.
    pub periods: f64,
    /// Share of the time with r > 1.
    pub contact_fraction: f64,
    /// Entries into contact in the window.
    pub impacts: u64,
    /// Entries into contact per forcing period (= per revolution of the shaft: the unbalance
    /// turns with it).
    pub impacts_per_period: f64,
    /// Entries into contact per revolution of the rotor's centre about the stator's (whirl
    /// revolution), where it goes round at least half a turn in the window.
    pub impacts_per_whirl: Option<f64>,
    /// max (r − 1) over the window (0 without contact).
    pub max_penetration: f64,
    /// The largest normal force, ω_s (max penetration)^γ.
    pub peak_force: f64,
    /// The mean normal force over the time in contact.
    pub mean_force: f64,
    /// Energy dissipated by friction per forcing period, ∫ μ f_r r θ̇ dt (negative: friction
    /// drives the whirl).
    pub friction_energy: f64,
    /// Net revolutions of the centre about the stator's per forcing period (signed; + forward).
    pub whirl_revolutions_per_period: f64,
    /// Share of the time with θ̇ > 0.
    pub forward_share: f64,
    /// Amplitudes of the forward and backward circular components at the rotation speed (1×).
    pub forward_1x: f64,
    pub backward_1x: f64,
    /// (F − B)/(F + B) at 1×: +1 a forward circle, −1 a backward circle, 0 a straight line.
    pub directivity_1x: Option<f64>,
    /// The whole orbit's precession about its centre, in [−1, 1] (see the module's formulas).
    pub orbit_directivity: Option<f64>,
    pub regime: RubRegime,
    pub whirl: Whirl,
}

/// The contact statistics of `periods` forcing periods of `sim` from its current state (the
/// simulation is advanced by them).
pub fn contact_over(
    sim: &mut Simulation,
    periods: usize,
    cancel: &CancelToken,
) -> Result<ContactStats, SimError> {
    let mut meter = ContactMeter::new(sim.params());
    for _ in 0..periods {
        cancel.check()?;
        sim.run_period_observed(0, cancel, &mut meter, |_, _| {})?;
    }
    Ok(meter.finish())
}

#[cfg(test)]
#[path = "contact_tests.rs"]
mod tests;
