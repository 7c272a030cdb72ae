//! A grid point whose transient ran in full without settling, decided by shooting: the record
//! z_0 … z_R (the states after the transient and after each recorded period) is handed to
//! [`confirm_orbit`] (Newton on P^d from z_R for the divisors d of the record's best-repeating
//! period k ≤ [`MAX_PERIOD`], the first stable orbit near the record), and where it finds one
//! the point is recorded from that orbit instead of from the count.
//!
//! Near |μ| = 1 a finite transient cannot tell a period from a slowly decaying one: at ω = 5.65
//! (the paper's up sweep) the period-2 orbit has μ ≈ −0.988, its perturbation alternates with
//! period 4 and decays by 1.2 % a period, so the 200 recorded points repeat best with period 4
//! (1.1e-5 → 4.3e-6) although the motion converges to period 2. The orbit p_0 … p_{m−1}
//! (p_{i+1} = P(p_i), m its least period) is laid on the record in phase: z_R is nearest to p_j,
//! so z_i ↦ p_{(j + i − R) mod m}, and the recorded section is those points — what the record
//! would show once its slow transient had died out. A chaotic record repeats with no k (its
//! cycle residual is of its own size) and an unstable orbit is never taken, so shooting turns
//! no chaotic, quasi-periodic or unstable motion periodic.

use crate::analysis::poincare::MAX_PERIOD;
use crate::model::{Params, State};
use crate::orbit::{FixedPoint, OrbitSettings, confirm_orbit, newton_fixed_point};
use crate::simulate::{CancelToken, IntegratorSettings, SimError};

/// The orbit a record converges to, laid on the record in phase (see the module documentation).
pub(crate) struct Shot {
    /// The orbit at its least period, its multipliers those of P^period.
    pub(crate) orbit: FixedPoint,
    /// The record's state i lies nearest to `orbit.points[(offset + i) % period]`.
    pub(crate) offset: usize,
}

impl Shot {
    /// The orbit's point in phase with the record's state `i`.
    pub(crate) fn point(&self, i: usize) -> State {
        self.orbit.points[(self.offset + i) % self.orbit.period]
    }
}

/// Newton iterations per fixed point tried. The last state of a record that converges to an
/// orbit lies where Newton converges quadratically: on the paper's two sweeps (902 ω) every
/// orbit found took at most 2 iterations (of the default 25, with the same orbits found), and a
/// record that converges to nothing (chaos whose record happens to repeat within 5 % of its
/// extent) then costs at most this many integrations of P^d per divisor d.
pub(crate) const NEWTON_ITERATIONS: usize = 8;

/// The stable periodic orbit the record `record` (consecutive stroboscopic states) converges
/// to, by [`confirm_orbit`] at the sweep integrator's tolerances (the map the record was
/// integrated with) and [`NEWTON_ITERATIONS`], with its phase on the record; `None` when there
/// is none. Only cancellation is an error.
pub(crate) fn shoot(
    params: &Params,
    integrator: &IntegratorSettings,
    record: &[State],
    cancel: &CancelToken,
) -> Result<Option<Shot>, SimError> {
    let settings = OrbitSettings {
        rtol: integrator.rtol,
        atol: integrator.atol,
        max_newton_iterations: NEWTON_ITERATIONS,
        ..Default::default()
    };
    let found = confirm_orbit(params, record, MAX_PERIOD, &settings, cancel)?;
    let Some(found) = found else {
        return Ok(None);
    };
    let Some(orbit) = least_period(params, found, &settings, cancel)? else {
        return Ok(None);
    };
    // The multipliers at the orbit solver's own tolerances (a monodromy at the sweep's 1e-8 is
    // good to ~1e-3 on a period-16 orbit: 0.6949 against 0.6960): one more Newton run from the
    // converged point, which takes one or two iterations.
    let orbit = match newton_fixed_point(
        params,
        &orbit.points[0],
        orbit.period,
        &OrbitSettings::default(),
        cancel,
    ) {
        Ok(tight) if tight.stable() && distance(&tight.points[0], &orbit.points[0]) < 1e-5 => tight,
        Ok(_) => orbit,
        Err(crate::orbit::OrbitError::Cancelled) => return Err(SimError::Cancelled),
        Err(_) => orbit,
    };
    let Some(z) = record.last() else {
        return Ok(None);
    };
    let m = orbit.period;
    let nearest = (0..m)
        .min_by(|&a, &b| distance(&orbit.points[a], z).total_cmp(&distance(&orbit.points[b], z)))
        .unwrap_or(0);
    let r = record.len() - 1;
    let offset = (nearest + m - r % m) % m;
    Ok(Some(Shot { orbit, offset }))
}

/// `orbit` at its least period m: Newton's P^d fixed point can be a point of an orbit whose
/// points repeat after a divisor m of d (to 1e-7·(1 + |p|∞), well above Newton's residual);
/// it is then solved again as a fixed point of P^m from its own point, so that its multipliers
/// are those of P^m. `None` if that fails or is not stable.
fn least_period(
    params: &Params,
    orbit: FixedPoint,
    settings: &OrbitSettings,
    cancel: &CancelToken,
) -> Result<Option<FixedPoint>, SimError> {
    let k = orbit.period;
    let p = &orbit.points;
    let repeats = |m: usize| {
        (0..k).all(|i| {
            let (a, b) = (&p[i], &p[(i + m) % k]);
            distance(a, b) <= 1e-7 * (1.0 + a.iter().fold(0.0f64, |s, v| s.max(v.abs())))
        })
    };
    let Some(m) = (1..k).find(|&m| k.is_multiple_of(m) && repeats(m)) else {
        return Ok(Some(orbit));
    };
    match newton_fixed_point(params, &p[0], m, settings, cancel) {
        Ok(fp) if fp.stable() => Ok(Some(fp)),
        Ok(_) => Ok(None),
        Err(crate::orbit::OrbitError::Cancelled) => Err(SimError::Cancelled),
        Err(_) => Ok(None),
    }
}

/// max-norm distance of two states.
fn distance(a: &State, b: &State) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}
