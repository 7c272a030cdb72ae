//! Stroboscopic (Poincaré) sections of the forced rotor.
//!
//! The forcing has period T = 2π/ω, so the stroboscopic map P: y(t₀) ↦ y(t₀ + T) is the natural
//! Poincaré map. After a transient of N₁ periods we record (r, ṙ) at N₂ successive periods and
//! classify the section: period-k when the points repeat with period k (k ≤ [`MAX_PERIOD`]) within a
//! tolerance, "not periodic" otherwise (quasi-periodic or chaotic motion, or a transient that has not
//! died out).

use crate::model::{State, radius_and_rate};
use crate::simulate::{CancelToken, SimError, Simulation};

/// The longest period the classifier looks for.
pub const MAX_PERIOD: usize = 16;

/// Default classification tolerance on (r, ṙ) (non-dimensional, r ~ 1).
pub const DEFAULT_TOLERANCE: f64 = 1e-5;

/// The recorded stroboscopic points (r, ṙ) at t = t₀ + kT, k = 1..N₂.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PoincareSection {
    /// (r, ṙ) at successive periods.
    pub points: Vec<(f64, f64)>,
}

/// The character of a stroboscopic section.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Periodicity {
    /// The points repeat with period k (k distinct points).
    Period(usize),
    /// No period up to [`MAX_PERIOD`]: quasi-periodic, chaotic, or still in a transient.
    NotPeriodic,
    /// Too few points to tell.
    Unknown,
}

impl std::fmt::Display for Periodicity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Periodicity::Period(k) => write!(f, "period-{k}"),
            Periodicity::NotPeriodic => f.write_str("not periodic"),
            Periodicity::Unknown => f.write_str("unknown"),
        }
    }
}

impl PoincareSection {
    /// Run `sim` for `transient` periods, then record `periods` stroboscopic points.
    pub fn record(
        sim: &mut Simulation,
        transient: usize,
        periods: usize,
        cancel: &CancelToken,
    ) -> Result<Self, SimError> {
        sim.run_periods(transient, cancel)?;
        let points = sim.sample(periods, 1, cancel, |_, s: &State| radius_and_rate(s))?;
        Ok(PoincareSection { points })
    }

    /// The smallest k ≤ 16 such that every point equals the one k periods later within `tol`
    /// (max-norm on (r, ṙ), relative to 1 + |value|). At least two repetitions of the pattern
    /// (2k points) are required to call it period-k.
    pub fn classify(&self, tol: f64) -> Periodicity {
        let p = &self.points;
        if p.len() < 2 {
            return Periodicity::Unknown;
        }
        let close = |a: (f64, f64), b: (f64, f64)| {
            (a.0 - b.0).abs() <= tol * (1.0 + a.0.abs())
                && (a.1 - b.1).abs() <= tol * (1.0 + a.1.abs())
        };
        for k in 1..=MAX_PERIOD.min(p.len() / 2) {
            if (0..p.len() - k).all(|i| close(p[i], p[i + k])) {
                return Periodicity::Period(k);
            }
        }
        Periodicity::NotPeriodic
    }

    /// The shape of the section's points ([`section_shape`]).
    pub fn shape(&self) -> SectionShape {
        section_shape(&self.points)
    }
}

/// What the points of a section that is not periodic show (see [`section_shape`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SectionShape {
    /// |P_{n+k} − P_n| decays geometrically along the record: a transient converging slowly to
    /// period-k (next to a period doubling, where a multiplier is close to −1, or any multiplier
    /// close to the unit circle).
    Converging(usize),
    /// The points lie on k smooth closed curves that P^k moves along as a rotation (each curve's
    /// points keep their cyclic order): the section of an invariant torus.
    InvariantCurve(usize),
    /// Neither (chaos, a long or irregular transient, or too few points to tell).
    Scattered,
}

impl std::fmt::Display for SectionShape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SectionShape::Converging(k) => write!(f, "converging slowly to period-{k}"),
            SectionShape::InvariantCurve(1) => f.write_str("an invariant closed curve"),
            SectionShape::InvariantCurve(k) => write!(f, "{k} invariant closed curves"),
            SectionShape::Scattered => f.write_str("scattered"),
        }
    }
}

/// Fewest points per curve [`section_shape`] looks for an invariant curve in.
const MIN_CURVE_POINTS: usize = 48;

/// The points at the end of a section that [`section_shape`] reads: [`MIN_CURVE_POINTS`] for
/// each of [`MAX_PERIOD`] curves (the tests' cost grows like n log n; a record may be 10⁵ long).
pub const SHAPE_POINTS: usize = MIN_CURVE_POINTS * MAX_PERIOD;

/// The shape of the section `points` (r, ṙ), the first test that holds:
///
/// 1. **converging to period-k** (smallest k ≤ [`MAX_PERIOD`], at least 4k points): with
///    dₙ = |P_{n+k} − P_n| (Euclidean) and D_m = max(d_{mk}, …, d_{mk+k−1}) (one value per cycle,
///    so the points of a cycle that converge at different rates do not spoil the line), the
///    least-squares line through ln D_m falls, explains at least 80 % of the variance (R² ≥ 0.8)
///    and loses at least 10 % over the record — geometric decay D_m ∝ |μ|^(mk), however slow;
/// 2. **k invariant curves** (smallest k ≤ [`MAX_PERIOD`] with at least [`MIN_CURVE_POINTS`]
///    points a curve): each subsequence P_{j+mk} (m = 0, 1, …) is a closed curve: sorted by
///    angle about its centroid, its radius ρ(θ) has a total variation around the loop of at
///    most 12·(max ρ − min ρ) + 1e-6·mean ρ (a star-shaped curve with up to six lobes; a cloud's
///    grows with the number of points), no gap between successive angles exceeds π/4 (the points
///    go all the way round; points converging along a line leave a gap of π), and P^k acts on it
///    as a rotation: the rank (in angle
///    order) of a point's image minus the point's rank is, modulo the count, one value m or m+1
///    for at least 95 % of the points (a circle map preserves the cyclic order); for k > 1 the
///    k curves are also distinct: each two centroids lie farther apart than the sum of the two
///    curves' mean radii (the loops around the k points of a period-k orbit; k subsequences of
///    one curve share its centroid, and are one curve, not k);
/// 3. otherwise **scattered**.
///
/// Only the last [`SHAPE_POINTS`] points are read (the settled end of the record), so a call costs
/// the same at any record length.
pub fn section_shape(points: &[(f64, f64)]) -> SectionShape {
    let points = &points[points.len().saturating_sub(SHAPE_POINTS)..];
    let dist = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).hypot(a.1 - b.1);
    for k in 1..=MAX_PERIOD.min(points.len() / 4) {
        let d: Vec<f64> = (0..points.len() - k)
            .map(|i| dist(points[i], points[i + k]))
            .collect();
        let logs: Vec<f64> = d
            .chunks_exact(k)
            .map(|block| {
                block
                    .iter()
                    .fold(0.0f64, |m, &v| m.max(v))
                    .max(f64::MIN_POSITIVE)
                    .ln()
            })
            .collect();
        if decays_geometrically(&logs) {
            return SectionShape::Converging(k);
        }
    }
    for k in 1..=MAX_PERIOD.min(points.len() / MIN_CURVE_POINTS) {
        let loops: Option<Vec<Loop>> = (0..k)
            .map(|j| {
                let curve: Vec<(f64, f64)> = points.iter().skip(j).step_by(k).copied().collect();
                rotated_closed_curve(&curve)
            })
            .collect();
        let Some(loops) = loops else { continue };
        let apart = loops.iter().enumerate().all(|(i, a)| {
            loops[i + 1..]
                .iter()
                .all(|b| dist(a.centroid, b.centroid) > a.mean_radius + b.mean_radius)
        });
        if apart {
            return SectionShape::InvariantCurve(k);
        }
    }
    SectionShape::Scattered
}

/// Whether `logs` (ln D_m) fall along a line: slope < 0, R² ≥ 0.8, a total fall of at least
/// ln(1/0.9) (see [`section_shape`]).
fn decays_geometrically(logs: &[f64]) -> bool {
    let n = logs.len() as f64;
    if logs.len() < 3 {
        return false;
    }
    let mean_i = (n - 1.0) / 2.0;
    let mean_y = logs.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (i, y) in logs.iter().enumerate() {
        let (dx, dy) = (i as f64 - mean_i, y - mean_y);
        sxy += dx * dy;
        sxx += dx * dx;
        syy += dy * dy;
    }
    if syy <= 0.0 {
        return false;
    }
    let slope = sxy / sxx;
    let r2 = sxy * sxy / (sxx * syy);
    slope < 0.0 && r2 >= 0.8 && slope * (n - 1.0) <= 0.9f64.ln()
}

/// A closed curve of a section: its points' centroid and their mean distance from it.
#[derive(Clone, Copy, Debug)]
struct Loop {
    centroid: (f64, f64),
    mean_radius: f64,
}

/// `curve`, in the order the map visits it, as a [`Loop`] when it is a smooth closed curve around
/// its centroid that the map rotates (the rules of [`section_shape`], item 2), else `None`.
fn rotated_closed_curve(curve: &[(f64, f64)]) -> Option<Loop> {
    let n = curve.len();
    if n < MIN_CURVE_POINTS {
        return None;
    }
    let cx = curve.iter().map(|p| p.0).sum::<f64>() / n as f64;
    let cy = curve.iter().map(|p| p.1).sum::<f64>() / n as f64;
    let polar: Vec<(f64, f64)> = curve
        .iter()
        .map(|p| ((p.1 - cy).atan2(p.0 - cx), (p.0 - cx).hypot(p.1 - cy)))
        .collect();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| polar[a].0.total_cmp(&polar[b].0));
    let angle = |m: usize| polar[order[m % n]].0;
    let widest_gap = (0..n - 1)
        .map(|m| angle(m + 1) - angle(m))
        .fold(angle(0) + std::f64::consts::TAU - angle(n - 1), f64::max);
    if widest_gap > std::f64::consts::FRAC_PI_4 {
        return None;
    }
    let radius = |m: usize| polar[order[m % n]].1;
    let variation: f64 = (0..n).map(|m| (radius(m + 1) - radius(m)).abs()).sum();
    let (lo, hi) = polar.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), p| {
        (lo.min(p.1), hi.max(p.1))
    });
    let mean = polar.iter().map(|p| p.1).sum::<f64>() / n as f64;
    if !(mean > 0.0 && variation <= 12.0 * (hi - lo) + 1e-6 * mean) {
        return None;
    }
    let mut rank = vec![0usize; n];
    for (m, &i) in order.iter().enumerate() {
        rank[i] = m;
    }
    let mut counts = vec![0usize; n];
    for i in 0..n - 1 {
        counts[(rank[i + 1] + n - rank[i]) % n] += 1;
    }
    let best = (0..n)
        .map(|m| counts[m] + counts[(m + 1) % n])
        .max()
        .unwrap_or(0);
    (best as f64 >= 0.95 * (n - 1) as f64).then_some(Loop {
        centroid: (cx, cy),
        mean_radius: mean,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn section(f: impl Fn(usize) -> f64, n: usize) -> PoincareSection {
        PoincareSection {
            points: (0..n).map(|i| (f(i), -f(i))).collect(),
        }
    }

    #[test]
    fn classifies_known_patterns() {
        assert_eq!(section(|_| 1.2, 50).classify(1e-6), Periodicity::Period(1));
        assert_eq!(
            section(|i| [1.0, 1.3][i % 2], 50).classify(1e-6),
            Periodicity::Period(2)
        );
        assert_eq!(
            section(|i| 1.0 + 0.01 * (i % 7) as f64, 60).classify(1e-6),
            Periodicity::Period(7)
        );
        assert_eq!(
            section(|i| 1.0 + 0.1 * (i as f64 * 2f64.sqrt()).sin(), 200).classify(1e-6),
            Periodicity::NotPeriodic
        );
        // Noise below the tolerance does not break a period.
        assert_eq!(
            section(|i| [1.0, 1.3][i % 2] + 1e-9 * (i as f64).sin(), 50).classify(1e-6),
            Periodicity::Period(2)
        );
        assert_eq!(section(|_| 1.0, 1).classify(1e-6), Periodicity::Unknown);
        // Period 17 is beyond the classifier's reach.
        assert_eq!(
            section(|i| 1.0 + 0.01 * (i % 17) as f64, 200).classify(1e-6),
            Periodicity::NotPeriodic
        );
    }

    /// A rotation by 2π·α (α irrational) on a closed curve, as P^1 on a torus's section.
    fn torus(n: usize, alpha: f64) -> Vec<(f64, f64)> {
        (0..n)
            .map(|i| {
                let th = std::f64::consts::TAU * alpha * i as f64;
                // A non-circular, two-lobed curve around (1.1, 0.2).
                let rho = 0.05 * (1.0 + 0.3 * (2.0 * th).cos());
                (1.1 + rho * th.cos(), 0.2 + 0.5 * rho * th.sin())
            })
            .collect()
    }

    #[test]
    fn a_rotation_on_a_closed_curve_is_an_invariant_curve() {
        let golden = (5f64.sqrt() - 1.0) / 2.0;
        assert_eq!(
            section_shape(&torus(200, golden)),
            SectionShape::InvariantCurve(1)
        );
        assert_eq!(
            section_shape(&torus(200, 2f64.sqrt() - 1.0)),
            SectionShape::InvariantCurve(1)
        );
        // Two curves visited in turn (the torus of a period-2 orbit): P² rotates each.
        let two: Vec<(f64, f64)> = torus(100, golden)
            .into_iter()
            .flat_map(|(r, v)| [(r, v), (r + 0.4, v - 0.3)])
            .collect();
        assert_eq!(section_shape(&two), SectionShape::InvariantCurve(2));
    }

    /// Uniform noise in [−a/2, a/2] on both coordinates of each point, from a fixed seed.
    fn jitter(points: &mut [(f64, f64)], a: f64) {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand::rngs::StdRng::seed_from_u64(19);
        for p in points {
            p.0 += a * (rng.random::<f64>() - 0.5);
            p.1 += a * (rng.random::<f64>() - 0.5);
        }
    }

    #[test]
    fn subsequences_of_one_curve_are_not_several_curves() {
        // One closed curve (golden rotation) with noise of 2 % of its radius: the rotation test
        // fails on all 200 points, but it passes on each third of them (P³ turns farther, the
        // noise spoils its order less). Those three "curves" are the same curve (one
        // centroid), so the section does not show 3 invariant curves.
        let golden = (5f64.sqrt() - 1.0) / 2.0;
        let mut noisy: Vec<(f64, f64)> = (0..200)
            .map(|i| {
                let th = std::f64::consts::TAU * golden * i as f64;
                (1.1 + 0.05 * th.cos(), 0.2 + 0.05 * th.sin())
            })
            .collect();
        jitter(&mut noisy, 1e-3);
        let shape = section_shape(&noisy);
        assert!(
            !matches!(shape, SectionShape::InvariantCurve(k) if k > 1),
            "{shape:?}"
        );
    }

    #[test]
    fn the_shape_is_read_from_the_settled_end_of_a_long_record() {
        // 4000 scattered transient points, then a torus of 1000: the end of the record shows the
        // curve (and a call's cost does not grow with the record's length).
        let mut record = vec![(1.0, 0.0); 4000];
        jitter(&mut record, 0.5);
        record.extend(torus(1000, (5f64.sqrt() - 1.0) / 2.0));
        assert_eq!(section_shape(&record), SectionShape::InvariantCurve(1));
    }

    #[test]
    fn a_geometrically_converging_alternation_is_converging_not_a_curve() {
        // P_n = P* + (−0.995)ⁿ v: a multiplier next to −1, as at a period doubling.
        let slow: Vec<(f64, f64)> = (0..200)
            .map(|n| {
                let a = (-0.995f64).powi(n);
                (1.05 + 0.02 * a, -0.1 + 0.01 * a)
            })
            .collect();
        assert_eq!(section_shape(&slow), SectionShape::Converging(1));
        // Towards a period-2 orbit, with its multiplier close to −1 too.
        let alternation: Vec<(f64, f64)> = (0..200)
            .map(|n| {
                let a = (-0.99f64).powi(n / 2);
                let side = if n % 2 == 0 { 0.03 } else { -0.03 };
                (1.05 + side + 0.01 * a, 0.2 * side - 0.005 * a)
            })
            .collect();
        assert_eq!(section_shape(&alternation), SectionShape::Converging(2));
    }

    #[test]
    fn chaotic_maps_are_scattered() {
        // The Hénon map (a = 1.4, b = 0.3) and the logistic map at r = 4 (paired with its next
        // iterate), after a transient.
        let mut henon = Vec::new();
        let (mut x, mut y) = (0.1f64, 0.1f64);
        for i in 0..1200 {
            (x, y) = (1.0 - 1.4 * x * x + y, 0.3 * x);
            if i >= 1000 {
                henon.push((x, y));
            }
        }
        assert_eq!(section_shape(&henon), SectionShape::Scattered);
        let mut logistic = Vec::new();
        let mut u = 0.3f64;
        for i in 0..1200 {
            let next = 4.0 * u * (1.0 - u);
            if i >= 1000 {
                logistic.push((u, next));
            }
            u = next;
        }
        assert_eq!(section_shape(&logistic), SectionShape::Scattered);
    }
}
