//! The rotor's variational equations: the state y with Ψ = σΦ, Φ̇ = J(y)Φ, Φ(0) = I
//! ([`Variational`], so DP^k = Φ(kT)), and with the sensitivity w = σ ∂y/∂q to one model parameter,
//! ẇ = J(y)w + σ ∂f/∂q ([`ParamVariational`]), stepped on the rotor's layer clock next to the
//! contact surface.

use super::super::Param;
use crate::model::{DIM, Params, Rotor, State, System};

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
