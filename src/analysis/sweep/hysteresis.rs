//! Hysteresis between the up and down sweeps: where the two reached different attractors at
//! one ω, and the ω ranges where they do.

use crate::analysis::poincare::{Periodicity, PoincareSection};
use crate::analysis::sweep::SweepSettings;

/// Whether two sweeps reached different attractors at one ω, judged from their stroboscopic
/// sections: periodic sections agree when each distinct point of one lies within 1e-3 of a point
/// of the other (in r and ṙ); sections that are both not periodic agree when their r ranges agree
/// within 5% of the larger range (two samples of one chaotic attractor never coincide pointwise);
/// a periodic and a non-periodic section differ. `None` when either is [`Periodicity::Unknown`]
/// (too few points to tell).
pub fn sections_differ(
    a: &PoincareSection,
    pa: Periodicity,
    b: &PoincareSection,
    pb: Periodicity,
) -> Option<bool> {
    if pa == Periodicity::Unknown || pb == Periodicity::Unknown {
        return None;
    }
    let periodic = |p: Periodicity| matches!(p, Periodicity::Period(_));
    Some(match (periodic(pa), periodic(pb)) {
        (true, true) => {
            let near = |x: &(f64, f64), s: &PoincareSection| {
                s.points
                    .iter()
                    .any(|y| (x.0 - y.0).abs() < 1e-3 && (x.1 - y.1).abs() < 1e-3)
            };
            !(a.points.iter().all(|x| near(x, b)) && b.points.iter().all(|x| near(x, a)))
        }
        (false, false) => {
            let range = |s: &PoincareSection| {
                s.points
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                        (lo.min(p.0), hi.max(p.0))
                    })
            };
            let ((a0, a1), (b0, b1)) = (range(a), range(b));
            let scale = 0.05 * (a1 - a0).max(b1 - b0).max(1e-9);
            (a0 - b0).abs() > scale || (a1 - b1).abs() > scale
        }
        _ => true,
    })
}

/// The ω ranges where consecutive grid points differ (`differ[i]` for grid point i, `None` while
/// unknown), as (first ω, last ω) of each run.
pub fn hysteresis_ranges(settings: &SweepSettings, differ: &[Option<bool>]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut start: Option<usize> = None;
    for (i, d) in differ.iter().chain(std::iter::once(&None)).enumerate() {
        match (d, start) {
            (Some(true), None) => start = Some(i),
            (Some(true), Some(_)) => {}
            (_, Some(s)) => {
                out.push((settings.omega_at(s), settings.omega_at(i - 1)));
                start = None;
            }
            (_, None) => {}
        }
    }
    out
}
