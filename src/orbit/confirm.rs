//! A class confirmed by shooting: where a transient ends without repeating, Newton on P^k from
//! its last state tells a slowly converging periodic orbit from an aperiodic motion.
//!
//! Near |μ| = 1 a finite transient cannot tell a period from a slowly decaying one: a period-2
//! orbit with a multiplier −0.988 leaves an alternation that decays by 1.2 % a period, so the
//! record repeats best with period 4. From the record z_0 … z_n the candidate period is the k ≤
//! `max_period` with the smallest cycle residual ρ_k = max_{n−k<m≤n} |z_m − z_{m−k}|∞, taken
//! only where ρ_k ≤ 0.05·(the record's extent) — a chaotic record has ρ_k of its own size — and
//! where ρ_k is below 0.95 × the same residual over the record's first cycles (a converging
//! record's residual shrinks; a torus's or a wandering transient's keeps its size). Newton
//! on P^d is tried from z_n for the divisors d of k in increasing order; the first orbit that is
//! stable (every |μ| < 1) and within the record's extent of z_n is the answer — if the record is
//! coming closer to it (the mean distance of its last quarter below 0.9 × that of its first, or
//! within 10 ρ_k): the least period the motion converges to, with its multipliers. A slowly
//! decaying free oscillation may repeat best with a k that is not its period (ζ = 0.001 at
//! ω = 2.5 turns by ≈ 2.51 rad a period, so ρ_5 is the smallest); the divisors find period 1.

use super::shoot::newton::max_norm_diff;
use super::{FixedPoint, OrbitError, OrbitSettings, newton_fixed_point};
use crate::model::{Params, State};
use crate::simulate::{CancelToken, SimError};

/// The periodic orbit the record `record` (consecutive stroboscopic points) converges to, by
/// shooting (the rules of the module documentation); `None` when there is none. Only
/// cancellation is an error.
pub fn confirm_orbit(
    params: &Params,
    record: &[State],
    max_period: usize,
    settings: &OrbitSettings,
    cancel: &CancelToken,
) -> Result<Option<FixedPoint>, SimError> {
    let Some(&z) = record.last() else {
        return Ok(None);
    };
    let n = record.len() - 1;
    let extent = (0..4)
        .map(|d| {
            let v = record.iter().map(|p| p[d]);
            v.clone().fold(f64::NEG_INFINITY, f64::max) - v.fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max);
    let residual = |k: usize| {
        (n + 1 - k..=n)
            .map(|m| max_norm_diff(&record[m], &record[m - k]))
            .fold(0.0, f64::max)
    };
    let Some((k, rho)) = (1..=max_period.min(super::MAX_ORBIT_PERIOD))
        .take_while(|&k| n >= 2 * k)
        .map(|k| (k, residual(k)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
    else {
        return Ok(None);
    };
    // A converging record's cycle residual shrinks along it; one that keeps its size (a torus,
    // chaos, a transient wandering near a saddle) is not worth a Newton run.
    let early = (k..2 * k)
        .map(|m| max_norm_diff(&record[m], &record[m - k]))
        .fold(0.0, f64::max);
    if rho > 0.05 * extent || rho >= 0.95 * early {
        return Ok(None);
    }
    let Some(fp) = least_period_orbit(params, &z, k, extent, settings, cancel)? else {
        return Ok(None);
    };
    // The record must be coming closer to the orbit (an invariant circle or a set around a
    // stable orbit keeps its distance): the mean distance of its last quarter below 0.9 × that
    // of its first, or already within the counted repetition.
    let quarter = (record.len() / 4).max(1);
    let mean_distance = |part: &[State]| {
        part.iter()
            .map(|p| {
                fp.points
                    .iter()
                    .map(|q| max_norm_diff(p, q))
                    .fold(f64::INFINITY, f64::min)
            })
            .sum::<f64>()
            / part.len() as f64
    };
    let (early, late) = (
        mean_distance(&record[..quarter]),
        mean_distance(&record[record.len() - quarter..]),
    );
    Ok((late < 0.9 * early || late <= 10.0 * rho).then_some(fp))
}

/// The stable periodic orbit of least period d | k near z: Newton on P^d from z for the divisors
/// d of k in increasing order, the first converged orbit that is stable and has a point within
/// `near` + 1e-9·(1 + |z|∞) of z. A motion converging with a multiplier near −1 repeats with
/// period 2k before it does with k (|z_n − z_{n−2}| shrinks by 1 − μ², |z_n − z_{n−1}| by
/// (1 − μ)|μ|): the counted period is then a multiple of the orbit's. Only cancellation is an
/// error.
pub fn least_period_orbit(
    params: &Params,
    z: &State,
    k: usize,
    near: f64,
    settings: &OrbitSettings,
    cancel: &CancelToken,
) -> Result<Option<FixedPoint>, SimError> {
    let near = near + 1e-9 * (1.0 + z.iter().fold(0.0f64, |m, v| m.max(v.abs())));
    for d in (1..=k.min(super::MAX_ORBIT_PERIOD)).filter(|&d| k.is_multiple_of(d)) {
        match newton_fixed_point(params, z, d, settings, cancel) {
            Ok(fp) => {
                let close = fp.points.iter().any(|p| max_norm_diff(p, z) <= near);
                if fp.stable() && close {
                    return Ok(Some(fp));
                }
            }
            Err(OrbitError::Cancelled) => return Err(SimError::Cancelled),
            Err(_) => {}
        }
    }
    Ok(None)
}
