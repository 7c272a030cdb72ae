//! The stroboscopic map P^k with its monodromy DP^k, Newton's method for its fixed points, and
//! their Floquet multipliers.

use nalgebra::{Matrix4, Vector4};
use serde::Serialize;

use super::{OrbitError, OrbitSettings, Param, check_period};
use crate::integrate::{Dopri5, IntegrationError, Stats};
use crate::model::{DIM, Params, Rotor, State, System};
use crate::simulate::{CancelToken, SETTLE_MAX_PERIOD, Simulation, WorkMeter};

/// A 4×4 matrix, row-major.
pub type Matrix = [[f64; DIM]; DIM];

/// Dimension of the state with its variational matrix.
pub const VAR_DIM: usize = DIM + DIM * DIM;

/// The rotor with its variational equations, z = (y, Ψ) with Ψ = σΦ stored row-major:
///
/// ```text
///     ẏ = f(t, y),   Ψ̇ = J(y) Ψ,   Ψ(0) = σ I,   DP = Φ(T) = Ψ(T)/σ
/// ```
///
/// The equations for Ψ are linear, so the scale σ changes nothing but how the integrator's error
/// control weighs them: with σ = atol / monodromy_atol the absolute tolerance on Φ is
/// monodromy_atol (the relative tolerance stays rtol). All 20 components are error controlled:
/// next to the contact surface Φ behaves like τ^γ (τ the time since the crossing, because
/// J ∝ (r − 1)^(γ−1) ∝ τ^(γ−1) there) while the state behaves like τ^(2+γ), so error control on
/// the state alone would let the steps next to the surface be far too long for Φ.
///
/// Those boundary layers are stepped on the rotor's layer clock ρ = (r − 1)^(1/q)
/// ([`Variational::layer_rhs`]): dΨ/dρ = (dt/dρ)·JΨ is the same equation along the same solution,
/// and (dt/dρ)·J ∝ ρ^(qγ−1) is smooth where J is not, so Φ is integrated there at full order.
/// Where the clock is not used (a graze, permanent contact, a turn of the depth next to the
/// surface) the stepper grades its steps geometrically towards the surface (the singular part of
/// the increment of a step of length h is O(h^γ)); a looser tolerance on Φ than on the state keeps
/// that grading above the resolution of t: the surface steps must meet a 1000× tighter estimate,
/// which for Φ would ask for h ≈ (1e-3·tol)^(1/γ).
///
/// The singular stiffness is evaluated with r − 1 clamped ≥ [`JACOBIAN_SURFACE_CLAMP`]
/// (crate::model), so a stage on the surface (the first stage of a step that starts there, the
/// last of a step that ends there) has a finite value; the stepper's error control sees and bounds
/// the error this leaves, exactly like the O(h^γ) quadrature error of the singular integrand.
///
/// [`JACOBIAN_SURFACE_CLAMP`]: crate::model::JACOBIAN_SURFACE_CLAMP
#[derive(Clone, Debug)]
pub struct Variational {
    rotor: Rotor,
}

impl Variational {
    /// The variational system of the rotor with parameters `params`.
    pub fn new(params: &Params) -> Self {
        Variational {
            rotor: Rotor::new(params),
        }
    }
}

impl System<VAR_DIM> for Variational {
    /// ẏ = f(t, y) and Ψ̇ = J(y)Ψ, using the structure of J (rows 0, 1: ẋ, ẏ; rows 2, 3 couple
    /// only to x, y and their own velocity).
    #[inline(always)]
    fn rhs(&self, t: f64, z: &[f64; VAR_DIM], dz: &mut [f64; VAR_DIM]) {
        let y = [z[0], z[1], z[2], z[3]];
        let mut dy = [0.0; DIM];
        let j = self.rotor.rhs_and_coupling(t, &y, &mut dy);
        dz[..DIM].copy_from_slice(&dy);
        psi_rhs(&j, 1.0, &z[DIM..VAR_DIM], &mut dz[DIM..VAR_DIM]);
    }

    /// The rotor's switching function r² − 1 on the state components.
    #[inline(always)]
    fn switching(&self, z: &[f64; VAR_DIM]) -> Option<f64> {
        self.rotor.switching(&[z[0], z[1], z[2], z[3]])
    }

    #[inline(always)]
    fn switching_rate(&self, z: &[f64; VAR_DIM], dz: &[f64; VAR_DIM]) -> Option<f64> {
        Some(2.0 * (z[0] * dz[0] + z[1] * dz[1]))
    }

    fn layer_exponent(&self) -> Option<f64> {
        self.rotor.layer_exponent()
    }

    /// dy/dρ = τf and dΨ/dρ = τJΨ on the rotor's layer clock (τ = dt/dρ): the variational
    /// equations along the same solution in another parametrisation, with τJ finite at the
    /// surface where J is not ([`Rotor::layer_rhs_and_coupling`]).
    #[inline(always)]
    fn layer_rhs(
        &self,
        t: f64,
        z: &[f64; VAR_DIM],
        rho: f64,
        dz: &mut [f64; VAR_DIM],
    ) -> Option<f64> {
        state_and_psi_on_clock(&self.rotor, t, z, rho, dz).map(|(_, tau)| tau)
    }

    fn layer_coordinates(&self, z: &[f64; VAR_DIM], dz: &[f64; VAR_DIM]) -> Option<[f64; 3]> {
        Some(Rotor::radial_coordinates(z, dz))
    }

    fn to_free_side(&self, z: &mut [f64; VAR_DIM]) {
        Rotor::onto_free_side(z);
    }
}

/// Dimension of the state with its variational matrix, its sensitivity to a parameter and the
/// elapsed time (see [`ParamVariational`]).
pub const PARAM_VAR_DIM: usize = VAR_DIM + DIM + 1;

/// The rotor's variational equations ([`Variational`]) with the sensitivity w = σ ∂y/∂q to one
/// model parameter q and the time θ since the start:
///
/// ```text
///     ẇ = J(y) w + σ ∂f/∂q(t, y),   w(0) = 0,     θ̇ = 1,   θ(0) = 0
///     ∂P^k/∂q = w(kT)/σ + f(kT, y(kT)) · k dT/dq,   dT/dω = −T/ω (0 for the other parameters)
/// ```
///
/// with ∂f/∂q zero in the velocity rows and, in the acceleration rows (κ = f_r/r,
/// g = (−x + μy, −y − μx), s = r − 1 > 0 in contact, else the contact terms vanish):
///
/// ```text
///     ω:  uω(2cos ωt − ωθ sin ωt),  uω(2sin ωt + ωθ cos ωt)      u:  ω² cos ωt,  ω² sin ωt
///     ζ:  −2ẋ, −2ẏ      g′: 0, −1      μ: κ (y, −x)      ω_s: (κ/ω_s) g      γ: κ ln s · g
/// ```
///
/// θ is needed because the stepper's own time restarts every forcing period (the forcing is
/// periodic, its ω-derivative is not). It is integrated exactly (its error estimate vanishes),
/// and w is error controlled with the same scale σ as Ψ.
#[derive(Clone, Debug)]
pub struct ParamVariational {
    rotor: Rotor,
    param: Param,
    sigma: f64,
}

impl ParamVariational {
    /// The variational system of the rotor with parameters `params` and its sensitivity to
    /// `param`, scaled by `sigma`.
    pub fn new(params: &Params, param: Param, sigma: f64) -> Self {
        ParamVariational {
            rotor: Rotor::new(params),
            param,
            sigma,
        }
    }

    /// ∂(ẍ, ÿ)/∂q at local time t, elapsed time θ and state y, with the contact's depth r − 1
    /// from y, or `depth` on the layer clock.
    #[inline(always)]
    fn dfdq(&self, t: f64, theta: f64, y: &State, depth: Option<f64>) -> [f64; 2] {
        let p = self.rotor.params();
        let [x, yy, vx, vy] = *y;
        // (r, r − 1) in contact, None outside.
        let contact_at = || -> Option<(f64, f64)> {
            let r2 = x * x + yy * yy;
            match depth {
                Some(d) => (d > 0.0).then(|| (r2.sqrt(), d)),
                None => (r2 > 1.0).then(|| {
                    let r = r2.sqrt();
                    (r, r - 1.0)
                }),
            }
        };
        let contact = |scale: &dyn Fn(f64, f64) -> f64| -> [f64; 2] {
            let Some((r, d)) = contact_at() else {
                return [0.0, 0.0];
            };
            let kappa = self.rotor.radial_force_at_depth(d) / r;
            let c = scale(kappa, d);
            [c * (-x + p.mu * yy), c * (-yy - p.mu * x)]
        };
        match self.param {
            Param::Omega => {
                let (sin, cos) = crate::fastmath::sin_cos(p.omega * t);
                let w = p.omega;
                [
                    p.u * w * (2.0 * cos - w * theta * sin),
                    p.u * w * (2.0 * sin + w * theta * cos),
                ]
            }
            Param::U => {
                let (sin, cos) = crate::fastmath::sin_cos(p.omega * t);
                [p.omega * p.omega * cos, p.omega * p.omega * sin]
            }
            Param::Zeta => [-2.0 * vx, -2.0 * vy],
            Param::G => [0.0, -1.0],
            Param::Mu => {
                let Some((r, d)) = contact_at() else {
                    return [0.0, 0.0];
                };
                let kappa = self.rotor.radial_force_at_depth(d) / r;
                [kappa * yy, -kappa * x]
            }
            // f_r/ω_s = (r − 1)^γ, without dividing by ω_s (0 is not admissible, but this is
            // public).
            Param::OmegaS => contact(&|_, s| s.powf(p.gamma) / (1.0 + s)),
            Param::Gamma => contact(&|kappa, s| if s > 0.0 { kappa * s.ln() } else { 0.0 }),
        }
    }
}

impl System<PARAM_VAR_DIM> for ParamVariational {
    /// ẏ = f, Ψ̇ = JΨ as [`Variational`], ẇ = Jw + σ ∂f/∂q, θ̇ = 1.
    #[inline(always)]
    fn rhs(&self, t: f64, z: &[f64; PARAM_VAR_DIM], dz: &mut [f64; PARAM_VAR_DIM]) {
        let y = [z[0], z[1], z[2], z[3]];
        let mut dy = [0.0; DIM];
        let j = self.rotor.rhs_and_coupling(t, &y, &mut dy);
        dz[..DIM].copy_from_slice(&dy);
        psi_rhs(&j, 1.0, &z[DIM..VAR_DIM], &mut dz[DIM..VAR_DIM]);
        let w = [z[20], z[21], z[22], z[23]];
        let d = self.dfdq(t, z[24], &y, None);
        dz[20] = w[2];
        dz[21] = w[3];
        dz[22] = j[0][0] * w[0] + j[0][1] * w[1] + j[0][2] * w[2] + self.sigma * d[0];
        dz[23] = j[1][0] * w[0] + j[1][1] * w[1] + j[1][3] * w[3] + self.sigma * d[1];
        dz[24] = 1.0;
    }

    #[inline(always)]
    fn switching(&self, z: &[f64; PARAM_VAR_DIM]) -> Option<f64> {
        self.rotor.switching(&[z[0], z[1], z[2], z[3]])
    }

    #[inline(always)]
    fn switching_rate(&self, z: &[f64; PARAM_VAR_DIM], dz: &[f64; PARAM_VAR_DIM]) -> Option<f64> {
        Some(2.0 * (z[0] * dz[0] + z[1] * dz[1]))
    }

    fn layer_exponent(&self) -> Option<f64> {
        self.rotor.layer_exponent()
    }

    /// [`Variational::layer_rhs`], with dw/dρ = τ(Jw + σ ∂f/∂q) (∂f/∂q at the clock's depth) and
    /// dθ/dρ = τ.
    #[inline(always)]
    fn layer_rhs(
        &self,
        t: f64,
        z: &[f64; PARAM_VAR_DIM],
        rho: f64,
        dz: &mut [f64; PARAM_VAR_DIM],
    ) -> Option<f64> {
        let (j, tau) = state_and_psi_on_clock(&self.rotor, t, z, rho, dz)?;
        let y = [z[0], z[1], z[2], z[3]];
        let w = [z[20], z[21], z[22], z[23]];
        let d = self.dfdq(t, z[24], &y, Some(self.rotor.layer_depth(rho)));
        let ts = tau * self.sigma;
        dz[20] = tau * w[2];
        dz[21] = tau * w[3];
        dz[22] = j[0][0] * w[0] + j[0][1] * w[1] + j[0][2] * w[2] + ts * d[0];
        dz[23] = j[1][0] * w[0] + j[1][1] * w[1] + j[1][3] * w[3] + ts * d[1];
        dz[24] = tau;
        Some(tau)
    }

    fn layer_coordinates(
        &self,
        z: &[f64; PARAM_VAR_DIM],
        dz: &[f64; PARAM_VAR_DIM],
    ) -> Option<[f64; 3]> {
        Some(Rotor::radial_coordinates(z, dz))
    }

    fn to_free_side(&self, z: &mut [f64; PARAM_VAR_DIM]) {
        Rotor::onto_free_side(z);
    }
}

/// The state and Ψ rows (the first [`VAR_DIM`] components of z) on the rotor's layer clock:
/// dy/dρ = τf, dΨ/dρ = τJΨ (τ = dt/dρ). Returns τ·(rows 2–3 of J) and τ for the rows that follow.
#[inline(always)]
fn state_and_psi_on_clock(
    rotor: &Rotor,
    t: f64,
    z: &[f64],
    rho: f64,
    dz: &mut [f64],
) -> Option<([[f64; DIM]; 2], f64)> {
    let y = [z[0], z[1], z[2], z[3]];
    let (dy, j, tau) = rotor.layer_rhs_and_coupling(t, &y, rho, true)?;
    dz[..DIM].copy_from_slice(&dy);
    psi_rhs(&j, tau, &z[DIM..VAR_DIM], &mut dz[DIM..VAR_DIM]);
    Some((j, tau))
}

/// Ψ̇ = JΨ for Ψ stored row-major in `psi` (16 entries), using the structure of J: rows 0, 1 are
/// `scale` × the velocities (1 in t, dt/dρ on the layer clock), rows 2, 3 (`j`, from
/// [`Rotor::rhs_and_coupling`], or scaled as the rows 0, 1 from
/// [`Rotor::layer_rhs_and_coupling`]) couple to x, y and their own velocity only.
#[inline(always)]
fn psi_rhs(j: &[[f64; DIM]; 2], scale: f64, psi: &[f64], dpsi: &mut [f64]) {
    for c in 0..DIM {
        let (p0, p1, p2, p3) = (psi[c], psi[4 + c], psi[8 + c], psi[12 + c]);
        dpsi[c] = scale * p2;
        dpsi[4 + c] = scale * p3;
        dpsi[8 + c] = j[0][0] * p0 + j[0][1] * p1 + j[0][2] * p2;
        dpsi[12 + c] = j[1][0] * p0 + j[1][1] * p1 + j[1][3] * p3;
    }
}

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

/// The Floquet multipliers of a monodromy matrix (its eigenvalues) as (re, im), largest modulus
/// first; complex pairs are adjacent.
pub fn floquet_multipliers(m: &Matrix) -> [[f64; 2]; DIM] {
    let mat = Matrix4::from_fn(|i, j| m[i][j]);
    let ev = mat.complex_eigenvalues();
    let mut out: [[f64; 2]; DIM] = std::array::from_fn(|i| [ev[i].re, ev[i].im]);
    out.sort_by(|a, b| {
        let (ma, mb) = (a[0].hypot(a[1]), b[0].hypot(b[1]));
        mb.total_cmp(&ma).then(b[1].total_cmp(&a[1]))
    });
    out
}

/// The largest modulus of the multipliers.
pub fn spectral_radius(mu: &[[f64; 2]; DIM]) -> f64 {
    mu.iter().map(|m| m[0].hypot(m[1])).fold(0.0, f64::max)
}

/// A unit real vector v with M v ≈ λ v for a real eigenvalue λ: the right singular vector of
/// M − λI of the smallest singular value.
pub fn real_eigenvector(m: &Matrix, lambda: f64) -> State {
    let a = Matrix4::from_fn(|i, j| m[i][j] - if i == j { lambda } else { 0.0 });
    let svd = a.svd(false, true);
    let Some(vt) = svd.v_t else {
        return [1.0, 0.0, 0.0, 0.0];
    };
    let (imin, _) =
        svd.singular_values
            .iter()
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |(bi, bv), (i, &v)| {
                    if v < bv { (i, v) } else { (bi, bv) }
                },
            );
    std::array::from_fn(|j| vt[(imin, j)])
}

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
/// Newton on P^k, with k the settled period or `period` if given; where Newton from the settled
/// state fails, from other starts the settled motion offers ([`other_starts`]).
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Asked for period 2 at ω = 3.6, where the motion is period 1 (the paper's Fig. 3a), Newton
    /// converges to the period-1 orbit gone round twice: that is said, not reported as a
    /// period-2 orbit; period 1 there is its least period.
    #[test]
    fn a_requested_period_that_is_a_multiple_of_the_true_one_is_refused() {
        let p = Params::PAPER.with_omega(3.6);
        let s = OrbitSettings::default();
        let c = CancelToken::new();
        let start = crate::model::Rotor::initial_state();
        match find_orbit(&p, &start, Some(2), 300, &s, &c) {
            Err(OrbitError::Input(m)) => assert!(m.contains("period-1 orbit gone round 2"), "{m}"),
            other => panic!("expected a refusal, got {other:?}"),
        }
        let one = find_orbit(&p, &start, Some(1), 300, &s, &c).unwrap();
        assert_eq!(shorter_period(&one.points, 1e-6), None);
    }

    /// The unstable period-1 orbit is found from every point of the motion around it: past its
    /// doubling (ω = 4.7, a stable period-2 orbit) and in the chaos after the cascade (ω = 5.2).
    /// Newton from the settled state alone misses from half of these points (its basin is small
    /// in the unstable direction); the centroids of the visits and the later visits reach it.
    #[test]
    fn an_unstable_orbit_is_found_from_every_point_of_the_motion_around_it() {
        let s = OrbitSettings::default();
        let c = CancelToken::new();
        for omega in [4.7, 5.2] {
            let p = Params::PAPER.with_omega(omega);
            let integ = crate::simulate::IntegratorSettings::default();
            let mut sim = Simulation::new(&p, &integ, Rotor::initial_state());
            sim.run_periods(300, &c).unwrap();
            let mut found: Vec<State> = Vec::new();
            for _ in 0..4 {
                let fp = find_orbit(&p, sim.state(), Some(1), 0, &s, &c)
                    .unwrap_or_else(|e| panic!("ω = {omega}: {e}"));
                assert!(!fp.stable(), "ω = {omega}: period 1 is unstable there");
                found.push(fp.state());
                sim.run_periods(1, &c).unwrap();
            }
            assert!(
                found.iter().all(|x| max_norm_diff(x, &found[0]) < 1e-7),
                "ω = {omega}: one orbit from every start: {found:?}"
            );
        }
    }

    #[test]
    fn the_monodromy_of_the_free_rotor_is_the_damped_oscillator_s() {
        // ω_s = 0: ẍ + 2ζẋ + x = forcing, linear with constant coefficients; the monodromy over T
        // is exp(A T) with A = [[0, 1], [−1, −2ζ]] on each of x and y.
        let p = Params {
            omega_s: 0.0,
            ..Params::PAPER
        };
        let s = OrbitSettings::with_tolerance(1e-12);
        let map = period_map(&p, &[0.3, -0.2, 0.1, 0.0], 1, true, &s, &CancelToken::new()).unwrap();
        let m = map.monodromy.unwrap();
        let t = p.period();
        let (z, w) = (p.zeta, (1.0 - p.zeta * p.zeta).sqrt());
        let e = (-z * t).exp();
        let (c, sn) = ((w * t).cos(), (w * t).sin());
        // exp(A t) for the underdamped oscillator.
        let m11 = e * (c + z / w * sn);
        let m12 = e * sn / w;
        let m21 = -e * sn / w;
        let m22 = e * (c - z / w * sn);
        for (i, j, want) in [(0, 0, m11), (0, 2, m12), (2, 0, m21), (2, 2, m22)] {
            assert!(
                (m[i][j] - want).abs() < 1e-9,
                "M[{i}][{j}] {} vs {want}",
                m[i][j]
            );
            assert!((m[i + 1][j + 1] - want).abs() < 1e-9);
        }
        assert!(m[0][1].abs() < 1e-12 && m[1][0].abs() < 1e-12);
    }

    /// ∂P^k/∂q from the variational equations against central differences, for every parameter,
    /// on the paper's period-1 orbit at ω = 3.6 (in contact for part of each period) taken
    /// round twice: the elapsed-time term of ∂f/∂ω matters from the second period on.
    #[test]
    fn parameter_sensitivity_matches_central_differences() {
        let params = Params::PAPER.with_omega(3.6);
        let s = OrbitSettings::default();
        let cancel = CancelToken::new();
        let fp = find_orbit(&params, &Rotor::initial_state(), Some(1), 300, &s, &cancel).unwrap();
        assert!(fp.max_r > 1.0, "the orbit touches the stator");
        let x = fp.state();
        let fine = OrbitSettings::with_tolerance(1e-12);
        for param in Param::ALL {
            for k in [1, 2] {
                let (map, dpdq) =
                    period_map_with_sensitivity(&params, &x, k, param, &s, &cancel).unwrap();
                let fd = sensitivity_by_differences(&params, &x, k, param, &fine, &cancel).unwrap();
                let size = fd.iter().fold(1e-3f64, |m, v| m.max(v.abs()));
                let err = max_norm_diff(&dpdq, &fd);
                assert!(
                    err < 1e-5 * size,
                    "{param}, k = {k}: {dpdq:?} vs differences {fd:?}"
                );
                let plain = period_map(&params, &x, k, true, &s, &cancel).unwrap();
                let (m1, m2) = (map.monodromy.unwrap(), plain.monodromy.unwrap());
                for i in 0..DIM {
                    // The two integrations take different steps: they agree to the
                    // monodromy's own accuracy next to the contact surface.
                    let d = max_norm_diff(&m1[i], &m2[i]);
                    let size = m2[i].iter().fold(1.0f64, |m, v| m.max(v.abs()));
                    assert!(d < 1e-5 * size, "{param}: DP^{k} row {i} differs by {d:e}");
                }
                assert!(max_norm_diff(&map.end(), &plain.end()) < 1e-9);
            }
        }
    }

    #[test]
    fn real_eigenvector_is_an_eigenvector() {
        let m: Matrix = [
            [2.0, 1.0, 0.0, 0.0],
            [0.0, -1.0, 0.0, 0.0],
            [0.0, 0.0, 0.5, 0.0],
            [1.0, 0.0, 0.0, 0.1],
        ];
        let mu = floquet_multipliers(&m);
        assert!((mu[0][0] - 2.0).abs() < 1e-12 && (mu[1][0] + 1.0).abs() < 1e-12);
        let v = real_eigenvector(&m, -1.0);
        for i in 0..4 {
            let mv: f64 = (0..4).map(|j| m[i][j] * v[j]).sum();
            assert!((mv + v[i]).abs() < 1e-12);
        }
    }
}
