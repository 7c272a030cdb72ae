//! Where a switching function s(θ) along a step first leaves the side the step starts on: the
//! bracketing samples and the Illinois regula falsi that locate a contact event inside a step.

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
#[inline]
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
