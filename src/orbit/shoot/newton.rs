//! Fixed points of P^k, P^k(x) = x: the converged orbit ([`FixedPoint`]), damped Newton
//! (DP^k − I)Δ = x − P^k(x) from a guess ([`newton_fixed_point`]), and an orbit reached from a
//! start after a transient ([`find_orbit`]).

use nalgebra::{Matrix4, Vector4};
use serde::Serialize;

use super::super::{OrbitError, OrbitSettings, check_period};
use super::Matrix;
use super::floquet::{floquet_multipliers, spectral_radius};
use super::period_map::{PeriodMap, period_map};
use crate::model::{DIM, Params, State};
use crate::simulate::{CancelToken, SETTLE_MAX_PERIOD, Simulation};

/// A converged periodic orbit: a fixed point of P^k.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FixedPoint {
    /// The parameters it belongs to.
    #[serde(skip)]
    pub params: Params,
    /// The period k (in forcing periods).
    pub period: usize,
    /// The stroboscopic points x, P(x), …, P^{k−1}(x).
    pub points: Vec<State>,
    /// DP^k(x) at the first point.
    pub monodromy: Matrix,
    /// Floquet multipliers (re, im), largest modulus first.
    pub multipliers: [[f64; 2]; DIM],
    /// Smallest r over the orbit.
    pub min_r: f64,
    /// Largest r over the orbit.
    pub max_r: f64,
    /// Contact intervals per orbit.
    pub contact_intervals: usize,
    /// Newton iterations used.
    pub iterations: usize,
    /// max|P^k(x) − x| at the end.
    pub residual: f64,
}

impl FixedPoint {
    /// The first stroboscopic point.
    pub fn state(&self) -> State {
        self.points[0]
    }

    /// Largest |μ|.
    pub fn mu_max(&self) -> f64 {
        spectral_radius(&self.multipliers)
    }

    /// Stable when every |μ| < 1.
    pub fn stable(&self) -> bool {
        self.mu_max() < 1.0
    }

    /// Assemble from a converged x and its map.
    fn from_map(params: &Params, x: State, k: usize, map: &PeriodMap, iterations: usize) -> Self {
        let monodromy = map.monodromy.unwrap_or([[f64::NAN; DIM]; DIM]);
        let mut points = vec![x];
        points.extend(map.images.iter().take(k.saturating_sub(1)));
        FixedPoint {
            params: *params,
            period: k,
            points,
            multipliers: floquet_multipliers(&monodromy),
            monodromy,
            min_r: map.min_r,
            max_r: map.max_r,
            contact_intervals: map.contact_intervals,
            iterations,
            residual: max_norm_diff(&map.end(), &x),
        }
    }
}

pub(crate) fn max_norm_diff(a: &State, b: &State) -> f64 {
    a.iter()
        .zip(b)
        .map(|(u, v)| (u - v).abs())
        .fold(0.0, f64::max)
}

pub(crate) fn solve4(m: &Matrix4<f64>, b: &State) -> Option<State> {
    let x = m.lu().solve(&Vector4::from_column_slice(b))?;
    x.iter()
        .all(|v| v.is_finite())
        .then(|| std::array::from_fn(|i| x[i]))
}

/// The largest Newton step (max-norm): the state lives on the scale of the clearance.
const MAX_NEWTON_STEP: f64 = 0.5;

/// A fixed point of P^k near `guess` by damped Newton: Δ solves (DP^k(x) − I)Δ = x − P^k(x),
/// and x + λΔ is taken with the largest λ ∈ {1, ½, ¼, …} (at most 12 halvings) that lowers the
/// residual |P^k − x|∞; a step is also capped at max-norm 0.5. Converged when the residual is at
/// most [`OrbitSettings::effective_newton_tolerance`].
pub fn newton_fixed_point(
    params: &Params,
    guess: &State,
    k: usize,
    settings: &OrbitSettings,
    cancel: &CancelToken,
) -> Result<FixedPoint, OrbitError> {
    check_period(k)?;
    params
        .validate()
        .map_err(|e| OrbitError::Input(e.to_string()))?;
    settings.validate()?;
    if !guess.iter().all(|v| v.is_finite()) {
        return Err(OrbitError::Input(format!(
            "the starting state must be finite (got {guess:?})"
        )));
    }
    let ftol = settings.effective_newton_tolerance();
    let mut x = *guess;
    let mut map = period_map(params, &x, k, true, settings, cancel)?;
    let mut res = max_norm_diff(&map.end(), &x);
    for it in 0..settings.max_newton_iterations {
        if res <= ftol {
            return Ok(FixedPoint::from_map(params, x, k, &map, it));
        }
        let m = map.monodromy.unwrap_or([[f64::NAN; DIM]; DIM]);
        let a = Matrix4::from_fn(|i, j| m[i][j] - if i == j { 1.0 } else { 0.0 });
        let g: State = std::array::from_fn(|i| x[i] - map.end()[i]);
        let mut delta = solve4(&a, &g).ok_or(OrbitError::Singular)?;
        let size = delta.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if size > MAX_NEWTON_STEP {
            delta.iter_mut().for_each(|v| *v *= MAX_NEWTON_STEP / size);
        }
        let mut lambda = 1.0;
        let mut accepted = None;
        for _ in 0..13 {
            let trial: State = std::array::from_fn(|i| x[i] + lambda * delta[i]);
            match period_map(params, &trial, k, true, settings, cancel) {
                Ok(tm) => {
                    let tr = max_norm_diff(&tm.end(), &trial);
                    if tr < (1.0 - 1e-4 * lambda) * res || tr <= ftol {
                        accepted = Some((trial, tm, tr));
                        break;
                    }
                }
                Err(OrbitError::Cancelled) => return Err(OrbitError::Cancelled),
                Err(_) => {}
            }
            lambda *= 0.5;
        }
        let Some((nx, nm, nr)) = accepted else {
            return Err(OrbitError::NotConverged {
                iterations: it + 1,
                residual: res,
            });
        };
        x = nx;
        map = nm;
        res = nr;
    }
    if res <= ftol {
        return Ok(FixedPoint::from_map(
            params,
            x,
            k,
            &map,
            settings.max_newton_iterations,
        ));
    }
    Err(OrbitError::NotConverged {
        iterations: settings.max_newton_iterations,
        residual: res,
    })
}

/// A periodic orbit reached from `start`: up to `transient` forcing periods of the plain rotor
/// (ending early once the motion repeats with some period ≤ 16, see [`Simulation::settle`]), then
/// Newton on P^k, with k the settled period (then reduced to the orbit's least period) or `period` if given; where Newton from the settled
/// state fails, from other starts the settled motion offers (`other_starts`).
pub fn find_orbit(
    params: &Params,
    start: &State,
    period: Option<usize>,
    transient: usize,
    settings: &OrbitSettings,
    cancel: &CancelToken,
) -> Result<FixedPoint, OrbitError> {
    if let Some(k) = period {
        check_period(k)?;
    }
    if !start.iter().all(|v| v.is_finite()) {
        return Err(OrbitError::Input(format!(
            "the starting state must be finite (got {start:?})"
        )));
    }
    params
        .validate()
        .map_err(|e| OrbitError::Input(e.to_string()))?;
    let integ = crate::simulate::IntegratorSettings {
        rtol: settings.rtol,
        atol: settings.atol,
        ..Default::default()
    };
    let mut sim = Simulation::new(params, &integ, *start);
    let tol = 1e-6;
    sim.settle(transient, tol, cancel)?;
    // The period the settled motion repeats with (the smallest k with |P^k − x| small).
    let guess = *sim.state();
    let k = match period {
        Some(k) => k,
        None => {
            let mut ring = vec![guess];
            for _ in 0..SETTLE_MAX_PERIOD {
                sim.run_period(0, |_, _| {})?;
                ring.push(*sim.state());
            }
            (1..=SETTLE_MAX_PERIOD)
                .find(|&k| max_norm_diff(&ring[k], &ring[0]) < 1e-4)
                .unwrap_or(1)
        }
    };
    // With a period asked for, a converged orbit of a shorter least period is not the answer:
    // the other starts may still reach a period-k orbit.
    let least = |fp: &FixedPoint| {
        let scale = 1e-6 * (1.0 + fp.state().iter().fold(0.0f64, |m, v| m.max(v.abs())));
        period.and(shorter_period(&fp.points, scale))
    };
    let (first_error, shorter) = match newton_fixed_point(params, &guess, k, settings, cancel) {
        Ok(fp) => match least(&fp) {
            None if period.is_none() => return least_period_of(params, fp, settings, cancel),
            None => return Ok(fp),
            Some(_) => (None, Some(fp)),
        },
        Err(e @ (OrbitError::NotConverged { .. } | OrbitError::Singular)) => (Some(e), None),
        Err(e) => return Err(e),
    };
    let accept = |fp: &FixedPoint| least(fp).is_none();
    let (found, other_shorter) =
        other_starts(params, &integ, &guess, k, settings, cancel, &accept)?;
    if let Some(fp) = found {
        return Ok(fp);
    }
    if let Some(fp) = shorter.or(other_shorter) {
        let d = least(&fp).unwrap_or(k);
        return Err(OrbitError::Input(format!(
            "no period-{k} orbit is reached from this start: Newton converged to a period-{d} orbit gone round {} times (use period {d})",
            k / d
        )));
    }
    // Every start failed: the first attempt's error says how.
    Err(first_error.unwrap_or(OrbitError::Singular))
}

/// `fp` at its least period: a motion converging slowly with a multiplier near −1 repeats best
/// with 2k (|z_n − z_{n−2}| shrinks by 1 − μ², |z_n − z_{n−1}| by (1 − μ)|μ|), so the counted k
/// can be a multiple of the orbit's. Newton on P^d from its first point gives the orbit and its
/// own multipliers (ω = 5.65: period 2, μ = −0.990, not period 4 with μ² = 0.981).
fn least_period_of(
    params: &Params,
    fp: FixedPoint,
    settings: &OrbitSettings,
    cancel: &CancelToken,
) -> Result<FixedPoint, OrbitError> {
    let scale = 1e-6 * (1.0 + fp.state().iter().fold(0.0f64, |m, v| m.max(v.abs())));
    match shorter_period(&fp.points, scale) {
        Some(d) => match newton_fixed_point(params, &fp.state(), d, settings, cancel) {
            Ok(g) => Ok(g),
            Err(OrbitError::Cancelled) => Err(OrbitError::Cancelled),
            Err(_) => Ok(fp),
        },
        None => Ok(fp),
    }
}

/// Newton for a period-k orbit from other starts taken from the settled motion through x, when
/// Newton from x itself failed: the centroids of its visits at multiples of k,
/// x̄_n = (1/n) Σ_{j<n} P^{jk}(x), and those visits themselves, in the order x̄_2, P^k(x), x̄_4,
/// P^{2k}(x), x̄_8, x̄_16. The settled motion may be another attractor around the orbit sought: a
/// period-2k orbit past the doubling straddles the period-k orbit (its multiplier near −1 sends
/// the two points to either side), and chaos after a cascade visits its neighbourhood; Newton's
/// basin is small in the unstable directions, so where one start misses another often lands.
/// Returns the first orbit `accept` takes (a period asked for must be its least period), and the
/// first converged orbit it refused. At most six Newton runs more than the first.
fn other_starts(
    params: &Params,
    integ: &crate::simulate::IntegratorSettings,
    x: &State,
    k: usize,
    settings: &OrbitSettings,
    cancel: &CancelToken,
    accept: &dyn Fn(&FixedPoint) -> bool,
) -> Result<(Option<FixedPoint>, Option<FixedPoint>), OrbitError> {
    let mut sim = Simulation::new(params, integ, *x);
    let mut visits = vec![*x];
    let mut rejected = None;
    let visit = |sim: &mut Simulation, visits: &mut Vec<State>, n: usize| {
        while visits.len() <= n {
            sim.run_periods(k, cancel)?;
            visits.push(*sim.state());
        }
        Ok::<_, OrbitError>(())
    };
    let centroid = |visits: &[State], n: usize| -> State {
        let mut sum = [0.0; DIM];
        for v in &visits[..n] {
            for (s, c) in sum.iter_mut().zip(v) {
                *s += c;
            }
        }
        sum.map(|s| s / n as f64)
    };
    // (n, whether the start is the centroid of the first n visits or visit n itself)
    for (n, mean) in [
        (2, true),
        (1, false),
        (4, true),
        (2, false),
        (8, true),
        (16, true),
    ] {
        visit(&mut sim, &mut visits, n)?;
        let start = if mean {
            centroid(&visits, n)
        } else {
            visits[n]
        };
        match newton_fixed_point(params, &start, k, settings, cancel) {
            Ok(fp) if accept(&fp) => return Ok((Some(fp), rejected)),
            Ok(fp) => {
                rejected.get_or_insert(fp);
            }
            Err(OrbitError::NotConverged { .. } | OrbitError::Singular) => {}
            Err(e) => return Err(e),
        }
    }
    Ok((None, rejected))
}

/// The shortest period j < k (a divisor of k) after which an orbit's k points repeat within
/// `tol`, if any: the orbit is then a period-j orbit traversed k/j times (which solves
/// P^k(x) = x as well).
pub(crate) fn shorter_period(points: &[State], tol: f64) -> Option<usize> {
    let k = points.len();
    (1..k)
        .filter(|&j| k.is_multiple_of(j))
        .find(|&j| (0..k).all(|i| max_norm_diff(&points[i], &points[(i + j) % k]) <= tol))
}
