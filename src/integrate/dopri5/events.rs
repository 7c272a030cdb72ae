//! Contact events of [`Dopri5`]: the crossings of the switching surface s(y) = 0 (r = 1 for the
//! rotor) inside a step, found on the dense output ([`first_crossing`]), the step aimed at the
//! surface from the free side, and where the retaken step ends ([`Target`]).

use super::Dopri5;
use crate::integrate::first_crossing;
use crate::model::System;

/// What the next trial step aims at.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Target {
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

impl<const N: usize> Dopri5<N> {
    /// The first crossing of the switching surface inside the trial step held in `cont` and
    /// `y_new`, as a fraction θ ∈ [0, 1] of the step, located to within `theta_tol` by
    /// [`first_crossing`] on the dense output. `contact` is the side at the step's start.
    pub(super) fn find_crossing<S: System<N>>(
        &self,
        sys: &S,
        contact: bool,
        theta_tol: f64,
    ) -> Option<f64> {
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

    /// The switching surface on the accepted trial step of size h (dense output built): `Ok` with
    /// whether the step ends on the surface, or `Err` with the located crossing to retake the
    /// step to. Records the change of side and counts the event.
    #[inline]
    pub(super) fn locate<S: System<N>>(
        &mut self,
        sys: &S,
        h: f64,
        target: &Target,
    ) -> Result<bool, Target> {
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

    /// The step to aim at the surface from the free side, when the natural step would reach it:
    /// the first root τ of d + ḋτ + d̈τ²/2 (the system's layer coordinates, d < 0, ḋ > 0), if it is
    /// shorter than the natural step and ends before `t_limit`. The motion is smooth up to the
    /// surface, so this lands on it or just short of it, where a trial step that straddles the
    /// kink would be rejected and its crossing estimated from a spoiled dense output.
    #[inline]
    pub(super) fn approach<S: System<N>>(&self, sys: &S, t_limit: f64) -> Option<Target> {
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
}
