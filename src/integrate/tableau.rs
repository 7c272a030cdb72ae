//! The Dormand–Prince 5(4) Butcher tableau (Hairer, Nørsett & Wanner, *Solving ODEs I*, II.5,
//! table 5.2): the nodes cᵢ and weights aᵢⱼ of a step
//!
//! ```text
//!     kᵢ = f(t + cᵢh, y + h Σⱼ aᵢⱼkⱼ),   y_new = y + h Σⱼ a₇ⱼkⱼ,
//!     k₇ = f(t + h, y_new)   (first same as last: the next step's k₁),
//! ```
//!
//! the weights eⱼ of the error estimate e = h Σⱼ eⱼkⱼ (the 5th- minus the embedded 4th-order
//! solution), and the weights dⱼ of Hairer's fourth-order dense output (`dopri5.f`), with the two
//! formulas that build and evaluate it.

// Dormand–Prince 5(4) coefficients.
pub(super) const C2: f64 = 1.0 / 5.0;
pub(super) const C3: f64 = 3.0 / 10.0;
pub(super) const C4: f64 = 4.0 / 5.0;
pub(super) const C5: f64 = 8.0 / 9.0;
pub(super) const A21: f64 = 1.0 / 5.0;
pub(super) const A31: f64 = 3.0 / 40.0;
pub(super) const A32: f64 = 9.0 / 40.0;
pub(super) const A41: f64 = 44.0 / 45.0;
pub(super) const A42: f64 = -56.0 / 15.0;
pub(super) const A43: f64 = 32.0 / 9.0;
pub(super) const A51: f64 = 19372.0 / 6561.0;
pub(super) const A52: f64 = -25360.0 / 2187.0;
pub(super) const A53: f64 = 64448.0 / 6561.0;
pub(super) const A54: f64 = -212.0 / 729.0;
pub(super) const A61: f64 = 9017.0 / 3168.0;
pub(super) const A62: f64 = -355.0 / 33.0;
pub(super) const A63: f64 = 46732.0 / 5247.0;
pub(super) const A64: f64 = 49.0 / 176.0;
pub(super) const A65: f64 = -5103.0 / 18656.0;
pub(super) const A71: f64 = 35.0 / 384.0;
pub(super) const A73: f64 = 500.0 / 1113.0;
pub(super) const A74: f64 = 125.0 / 192.0;
pub(super) const A75: f64 = -2187.0 / 6784.0;
pub(super) const A76: f64 = 11.0 / 84.0;
pub(super) const E1: f64 = 71.0 / 57600.0;
pub(super) const E3: f64 = -71.0 / 16695.0;
pub(super) const E4: f64 = 71.0 / 1920.0;
pub(super) const E5: f64 = -17253.0 / 339200.0;
pub(super) const E6: f64 = 22.0 / 525.0;
pub(super) const E7: f64 = -1.0 / 40.0;
pub(super) const D1: f64 = -12715105075.0 / 11282082432.0;
pub(super) const D3: f64 = 87487479700.0 / 32700410799.0;
pub(super) const D4: f64 = -10690763975.0 / 1880347072.0;
pub(super) const D5: f64 = 701980252875.0 / 199316789632.0;
pub(super) const D6: f64 = -1453857185.0 / 822651844.0;
pub(super) const D7: f64 = 69997945.0 / 29380423.0;

/// Hairer's dense-output coefficients of one component over a step of size h from y0 to y1,
/// k(j) its stage derivatives (j = 0 … 6; k(1) is not used):
///
/// ```text
///     c = (y0, Δ, hk₀ − Δ, Δ − hk₆ − (hk₀ − Δ), h Σ dⱼkⱼ),   Δ = y1 − y0
/// ```
#[inline(always)]
pub(super) fn dense_coefficients(y0: f64, y1: f64, h: f64, k: impl Fn(usize) -> f64) -> [f64; 5] {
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
pub(super) fn dense_value(c: [f64; 5], theta: f64) -> f64 {
    let t1 = 1.0 - theta;
    c[0] + theta * (c[1] + t1 * (c[2] + theta * (c[3] + t1 * c[4])))
}
