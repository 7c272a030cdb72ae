//! One application of the stroboscopic map P^k (k forcing periods T = 2π/ω of the rotor), with
//! the extremes of r and the contact intervals on the way, and when asked for its monodromy DP^k
//! (from [`Variational`]) and its parameter sensitivity ∂P^k/∂q (from [`ParamVariational`]), or
//! both by central differences where the variational equations cannot be integrated.

use super::super::{OrbitError, OrbitSettings, Param};
use super::Matrix;
use super::variational::{ParamVariational, Variational};
use crate::integrate::{Dopri5, IntegrationError, Stats};
use crate::model::{DIM, Params, Rotor, State, System};
use crate::simulate::{CancelToken, WorkMeter};

/// One application of P^k, with what the orbit did on the way.
#[derive(Clone, Debug, PartialEq)]
pub struct PeriodMap {
    /// The stroboscopic states P(x), P²(x), …, P^k(x).
    pub images: Vec<State>,
    /// DP^k(x), when it was asked for.
    pub monodromy: Option<Matrix>,
    /// The absolute tolerance on Φ it was computed with (loosened from the setting where the
    /// stepper could not meet it next to the contact surface; `None` with a monodromy: by central
    /// differences, where the variational equations could not be integrated at all).
    pub monodromy_atol: Option<f64>,
    /// Smallest and largest r over the k periods (interior extrema refined on the dense output).
    pub min_r: f64,
    /// See `min_r`.
    pub max_r: f64,
    /// Maximal time intervals in contact (r > 1) over the k periods, counted cyclically
    /// (1 for permanent contact, 0 for none).
    pub contact_intervals: usize,
    /// Integrator work.
    pub stats: Stats,
}

impl PeriodMap {
    /// P^k(x).
    pub fn end(&self) -> State {
        *self.images.last().unwrap_or(&[f64::NAN; DIM])
    }
}

/// One step of the stepper. The only place that calls `Dopri5::step`: its success value is
/// ignored, so a change of that value's type is a change here only.
#[inline(always)]
fn advance<const N: usize, S: System<N>>(
    stepper: &mut Dopri5<N>,
    sys: &S,
    t_limit: f64,
) -> Result<(), IntegrationError> {
    stepper.step(sys, t_limit).map(|_| ())
}

/// Track min/max of r² over the run; interior extrema of a step are refined by golden-section
/// search on its dense output.
struct Extremes {
    min_r2: f64,
    max_r2: f64,
}

impl Extremes {
    fn observe<const N: usize>(&mut self, s: &Dopri5<N>) {
        let (t0, t1) = (s.t_prev(), s.t());
        if t1 <= t0 {
            return;
        }
        // Only x and y are interpolated (of the 25 components of a variational run).
        let mut buf = [0.0; 2];
        let r2_at = |t: f64, buf: &mut [f64; 2]| {
            *buf = s.dense_prefix::<2>(t);
            buf[0] * buf[0] + buf[1] * buf[1]
        };
        let samples: [f64; 5] = std::array::from_fn(|i| {
            let t = t0 + (t1 - t0) * i as f64 / 4.0;
            if i == 4 {
                s.y()[0] * s.y()[0] + s.y()[1] * s.y()[1]
            } else {
                r2_at(t, &mut buf)
            }
        });
        for (i, &v) in samples.iter().enumerate() {
            let interior = i > 0 && i < 4;
            if v < self.min_r2 {
                self.min_r2 = if interior && samples[i - 1] >= v && samples[i + 1] >= v {
                    self.golden(t0, t1, i, false, &r2_at, &mut buf).min(v)
                } else {
                    v
                };
            }
            if v > self.max_r2 {
                self.max_r2 = if interior && samples[i - 1] <= v && samples[i + 1] <= v {
                    self.golden(t0, t1, i, true, &r2_at, &mut buf).max(v)
                } else {
                    v
                };
            }
        }
    }

    fn golden(
        &self,
        t0: f64,
        t1: f64,
        i: usize,
        maximise: bool,
        f: &impl Fn(f64, &mut [f64; 2]) -> f64,
        buf: &mut [f64; 2],
    ) -> f64 {
        let q = (t1 - t0) / 4.0;
        let (mut a, mut b) = (t0 + q * (i - 1) as f64, t0 + q * (i + 1) as f64);
        let g = |t: f64, buf: &mut [f64; 2]| if maximise { -f(t, buf) } else { f(t, buf) };
        const R: f64 = 0.618_033_988_749_895;
        let mut c = b - R * (b - a);
        let mut d = a + R * (b - a);
        let (mut fc, mut fd) = (g(c, buf), g(d, buf));
        for _ in 0..40 {
            if fc < fd {
                b = d;
                d = c;
                fd = fc;
                c = b - R * (b - a);
                fc = g(c, buf);
            } else {
                a = c;
                c = d;
                fc = fd;
                d = a + R * (b - a);
                fd = g(d, buf);
            }
            if b - a < 1e-13 * (1.0 + t1.abs()) {
                break;
            }
        }
        let v = fc.min(fd);
        if maximise { -v } else { v }
    }
}

/// Stroboscopic states, extremes of r, contact intervals and work of one run.
type Run<const N: usize> = (Vec<[f64; N]>, Extremes, usize, Stats);

/// Integrate `periods` forcing periods of `sys` from z0 (local time 0 at every period start),
/// recording the stroboscopic states and the contact history of the first two components.
fn integrate<const N: usize, S: System<N>>(
    sys: &S,
    z0: [f64; N],
    period: f64,
    periods: usize,
    settings: &OrbitSettings,
    atol: f64,
    cancel: &CancelToken,
) -> Result<Run<N>, OrbitError> {
    let mut stepper = Dopri5::new(0.0, z0, settings.rtol, atol);
    let r2 = |z: &[f64; N]| z[0] * z[0] + z[1] * z[1];
    let mut ext = Extremes {
        min_r2: r2(&z0),
        max_r2: r2(&z0),
    };
    let start_in = r2(&z0) > 1.0;
    let mut inside = start_in;
    let mut entries = 0usize;
    let mut ever_out = !start_in;
    let mut images = Vec::with_capacity(periods);
    for _ in 0..periods {
        if cancel.is_cancelled() {
            return Err(OrbitError::Cancelled);
        }
        let mut meter = WorkMeter::new(stepper.stats());
        while stepper.t() < period {
            advance(&mut stepper, sys, period).map_err(OrbitError::Integration)?;
            let steps = meter.trials(stepper.stats());
            if steps > settings.max_steps_per_period {
                return Err(OrbitError::StepBudget {
                    steps: settings.max_steps_per_period,
                });
            }
            if meter.poll_due(steps) && cancel.is_cancelled() {
                return Err(OrbitError::Cancelled);
            }
            ext.observe(&stepper);
            let now_in = r2(stepper.y()) > 1.0;
            if now_in && !inside {
                entries += 1;
            }
            ever_out |= !now_in;
            inside = now_in;
        }
        images.push(*stepper.y());
        stepper.rebase(period);
    }
    // Cyclic count: an interval that runs across the start of the orbit was entered before it.
    let intervals = if !ever_out {
        1
    } else if start_in && inside {
        entries.max(1)
    } else {
        entries
    };
    Ok((images, ext, intervals, stepper.stats()))
}

/// P^k(x) at `params`, with DP^k(x) when `monodromy` (one integration of the variational
/// equations; see [`Variational`]).
pub fn period_map(
    params: &Params,
    x: &State,
    k: usize,
    monodromy: bool,
    settings: &OrbitSettings,
    cancel: &CancelToken,
) -> Result<PeriodMap, OrbitError> {
    let period = params.period();
    if monodromy {
        // Where the stepper cannot meet the tolerance on Φ next to the contact surface within
        // the resolution of t (a crossing with a small ṙ makes the singular increment large),
        // loosen the tolerance on Φ (never on the state) ×100 at a time, up to 1e-4.
        // Where even 1e-4 is out of reach (γ well below 3/4), fall back to central differences
        // with step tol^(1/3).
        let mut phi_atol = settings.monodromy_atol.max(settings.atol);
        loop {
            match variational_map(params, x, k, phi_atol, settings, cancel) {
                Err(OrbitError::Integration(IntegrationError::StepSizeUnderflow { .. }))
                    if phi_atol < 1e-4 =>
                {
                    phi_atol = (phi_atol * 100.0).min(1e-4);
                }
                Err(OrbitError::Integration(IntegrationError::StepSizeUnderflow { .. })) => {
                    let mut map = period_map(params, x, k, false, settings, cancel)?;
                    let h = settings.rtol.max(settings.atol).cbrt() * 0.1;
                    map.monodromy =
                        Some(monodromy_by_differences(params, x, k, h, settings, cancel)?);
                    return Ok(map);
                }
                other => return other,
            }
        }
    } else {
        let sys = Rotor::new(params);
        let (images, ext, intervals, stats) =
            integrate(&sys, *x, period, k, settings, settings.atol, cancel)?;
        Ok(PeriodMap {
            images,
            monodromy: None,
            monodromy_atol: None,
            min_r: ext.min_r2.sqrt(),
            max_r: ext.max_r2.sqrt(),
            contact_intervals: intervals,
            stats,
        })
    }
}

/// [`period_map`] with the monodromy at absolute tolerance `phi_atol` on Φ.
fn variational_map(
    params: &Params,
    x: &State,
    k: usize,
    phi_atol: f64,
    settings: &OrbitSettings,
    cancel: &CancelToken,
) -> Result<PeriodMap, OrbitError> {
    let sys = Variational::new(params);
    Ok(variational_run(&sys, params, x, k, phi_atol, settings, cancel)?.0)
}

/// Integrate a variational system `sys` (the state in z[0..4], Ψ = σΦ in z[4..20], any further
/// components starting at 0) over k periods from x with σ = atol / `phi_atol`: the map with its
/// monodromy, and the final z (for the further components; they carry the same σ).
fn variational_run<const N: usize, S: System<N>>(
    sys: &S,
    params: &Params,
    x: &State,
    k: usize,
    phi_atol: f64,
    settings: &OrbitSettings,
    cancel: &CancelToken,
) -> Result<(PeriodMap, [f64; N]), OrbitError> {
    let sigma = settings.atol / phi_atol;
    let mut z0 = [0.0; N];
    z0[..DIM].copy_from_slice(x);
    for i in 0..DIM {
        z0[4 + 5 * i] = sigma;
    }
    let (images, ext, intervals, stats) =
        integrate(sys, z0, params.period(), k, settings, settings.atol, cancel)?;
    let z = images.last().copied().unwrap_or(z0);
    let m: Matrix = std::array::from_fn(|i| std::array::from_fn(|j| z[4 + 4 * i + j] / sigma));
    let map = PeriodMap {
        images: images.iter().map(|z| [z[0], z[1], z[2], z[3]]).collect(),
        monodromy: Some(m),
        monodromy_atol: Some(phi_atol),
        min_r: ext.min_r2.sqrt(),
        max_r: ext.max_r2.sqrt(),
        contact_intervals: intervals,
        stats,
    };
    Ok((map, z))
}

/// P^k(x) at `params` with DP^k(x) and ∂P^k/∂q(x) for the parameter `param`, from one
/// integration of [`ParamVariational`]. Where the stepper cannot meet the tolerance on Φ and w
/// next to the contact surface, it is loosened ×100 at a time up to 1e-4 (1e-9 → 1e-7 → 1e-5 →
/// 1e-4 by default); where even that fails, both come from central differences.
pub fn period_map_with_sensitivity(
    params: &Params,
    x: &State,
    k: usize,
    param: Param,
    settings: &OrbitSettings,
    cancel: &CancelToken,
) -> Result<(PeriodMap, State), OrbitError> {
    let mut phi_atol = settings.monodromy_atol.max(settings.atol);
    loop {
        match sensitivity_map(params, x, k, param, phi_atol, settings, cancel) {
            Err(OrbitError::Integration(IntegrationError::StepSizeUnderflow { .. }))
                if phi_atol < 1e-4 =>
            {
                phi_atol = (phi_atol * 100.0).min(1e-4);
            }
            Err(OrbitError::Integration(IntegrationError::StepSizeUnderflow { .. })) => {
                let mut map = period_map(params, x, k, false, settings, cancel)?;
                let h = settings.rtol.max(settings.atol).cbrt() * 0.1;
                map.monodromy = Some(monodromy_by_differences(params, x, k, h, settings, cancel)?);
                let dpdq = sensitivity_by_differences(params, x, k, param, settings, cancel)?;
                return Ok((map, dpdq));
            }
            other => return other,
        }
    }
}

/// [`period_map_with_sensitivity`] at absolute tolerance `phi_atol` on Φ and w.
fn sensitivity_map(
    params: &Params,
    x: &State,
    k: usize,
    param: Param,
    phi_atol: f64,
    settings: &OrbitSettings,
    cancel: &CancelToken,
) -> Result<(PeriodMap, State), OrbitError> {
    let period = params.period();
    let sigma = settings.atol / phi_atol;
    let sys = ParamVariational::new(params, param, sigma);
    let (map, z) = variational_run(&sys, params, x, k, phi_atol, settings, cancel)?;
    let end = [z[0], z[1], z[2], z[3]];
    let mut dpdq: State = std::array::from_fn(|i| z[20 + i] / sigma);
    if param == Param::Omega {
        // The end time kT moves with ω: add f(kT, y(kT)) · k dT/dω, dT/dω = −T/ω.
        let mut f = [0.0; DIM];
        Rotor::new(params).rhs(period, &end, &mut f);
        let dt = -(k as f64) * period / params.omega;
        for i in 0..DIM {
            dpdq[i] += f[i] * dt;
        }
    }
    Ok((map, dpdq))
}

/// ∂P^k/∂q(x) by central differences, (P^k(x; q + h) − P^k(x; q − h))/(2h) with
/// h = 0.1 tol^(1/3) max(|q|, 0.01): the fallback of [`period_map_with_sensitivity`], and its
/// cross-check.
pub fn sensitivity_by_differences(
    params: &Params,
    x: &State,
    k: usize,
    param: Param,
    settings: &OrbitSettings,
    cancel: &CancelToken,
) -> Result<State, OrbitError> {
    let q = param.get(params);
    let h = 0.1 * settings.rtol.max(settings.atol).cbrt() * q.abs().max(0.01);
    let a = period_map(&param.with(params, q + h), x, k, false, settings, cancel)?.end();
    let b = period_map(&param.with(params, q - h), x, k, false, settings, cancel)?.end();
    Ok(std::array::from_fn(|i| (a[i] - b[i]) / (2.0 * h)))
}

/// DP^k(x) by central differences, column j = (P^k(x + h e_j) − P^k(x − h e_j))/(2h), for
/// cross-checking the variational monodromy. The error is O(h²) from the map's curvature plus
/// O(tol/h) from the integration, so h ≈ tol^(1/3) balances them — where the map is smooth: a
/// difference that straddles a change of the contact pattern is not a derivative.
pub fn monodromy_by_differences(
    params: &Params,
    x: &State,
    k: usize,
    h: f64,
    settings: &OrbitSettings,
    cancel: &CancelToken,
) -> Result<Matrix, OrbitError> {
    let mut m = [[0.0; DIM]; DIM];
    for j in 0..DIM {
        let (mut a, mut b) = (*x, *x);
        a[j] += h;
        b[j] -= h;
        let pa = period_map(params, &a, k, false, settings, cancel)?.end();
        let pb = period_map(params, &b, k, false, settings, cancel)?.end();
        for i in 0..DIM {
            m[i][j] = (pa[i] - pb[i]) / (2.0 * h);
        }
    }
    Ok(m)
}
