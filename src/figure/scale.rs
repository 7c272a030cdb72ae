//! Chart maths shared by the figures ([`crate::figure`]) and the explorer's plots: the padded
//! range of a set of values, and the multiples of a tick step inside a range. Pure functions;
//! both callers get bit-identical numbers from one definition, and where their rules differ
//! (how a flat range is widened) the difference is a parameter.

/// The smallest and the largest finite value of `values`, or None if none is finite.
pub fn finite_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi { None } else { Some((lo, hi)) }
}

/// The log₁₀ range of a spectrum's plot: whole decades from the largest positive amplitude's
/// decade down to the smallest's, at most nine decades (lo = max(⌊log₁₀ min⌋, ⌈log₁₀ max⌉ − 9),
/// hi = ⌈log₁₀ max⌉, at least one decade); (−7, 0) when no amplitude is positive and finite.
pub fn decade_range(amplitudes: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = amplitudes
        .filter(|a| *a > 0.0 && a.is_finite())
        .map(f64::log10)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo <= hi {
        let top = hi.ceil();
        let bottom = lo.floor().max(top - 9.0);
        (bottom, if top > bottom { top } else { bottom + 1.0 })
    } else {
        (-7.0, 0.0)
    }
}

/// The range [lo, hi] of the finite `values` widened on each side by d = (hi − lo)·`pad`, or,
/// when all of them are equal (hi = lo), by d = `flat(lo)`: (lo − d, hi + d). None if no value
/// is finite.
pub fn padded_range(
    values: impl Iterator<Item = f64>,
    pad: f64,
    flat: impl FnOnce(f64) -> f64,
) -> Option<(f64, f64)> {
    let (lo, hi) = finite_range(values)?;
    let d = if hi > lo { (hi - lo) * pad } else { flat(lo) };
    Some((lo - d, hi + d))
}

/// The tolerance, in steps, with which a multiple of a step on the edge of a range is inside.
const EDGE: f64 = 1e-9;

/// The indices (first, last) of the first and the last multiple k·`step` inside [`lo`, `hi`]:
/// first = ⌈lo/step − 10⁻⁹⌉ and last = ⌊hi/step + 10⁻⁹⌋, whole numbers as f64 (a multiple
/// within 10⁻⁹ of a step outside an end counts as inside). There are none when last < first.
pub fn multiples(lo: f64, hi: f64, step: f64) -> (f64, f64) {
    ((lo / step - EDGE).ceil(), (hi / step + EDGE).floor())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finite_range_skips_what_is_not_finite() {
        let v = [f64::NAN, 2.0, -1.0, f64::INFINITY, 0.5];
        assert_eq!(finite_range(v.into_iter()), Some((-1.0, 2.0)));
        assert_eq!(finite_range([f64::NAN].into_iter()), None);
        assert_eq!(finite_range(std::iter::empty()), None);
    }

    #[test]
    fn padded_range_pads_by_the_span_or_the_flat_rule() {
        let got = padded_range([0.0, 10.0].into_iter(), 0.1, |_| unreachable!());
        assert_eq!(got, Some((-1.0, 11.0)));
        let got = padded_range([3.0, 3.0].into_iter(), 0.1, |lo| lo * 2.0);
        assert_eq!(got, Some((-3.0, 9.0)));
        assert_eq!(padded_range(std::iter::empty(), 0.1, |_| 1.0), None);
    }

    #[test]
    fn multiples_include_the_ends_within_the_tolerance() {
        assert_eq!(multiples(2.0, 6.5, 1.0), (2.0, 6.0));
        assert_eq!(multiples(0.1, 0.3, 0.1), (1.0, 3.0));
        assert_eq!(multiples(-0.25, 0.25, 0.5), (-0.0, 0.0));
        let (first, last) = multiples(0.1, 0.2, 0.5);
        assert!(last < first);
    }

    #[test]
    fn spectra_span_whole_decades_at_most_nine() {
        assert_eq!(decade_range([0.3, 2e-3].into_iter()), (-3.0, 0.0));
        assert_eq!(decade_range([5.0, 1e-20].into_iter()), (-8.0, 1.0));
        // One value on a decade: one decade, not none.
        assert_eq!(decade_range([1.0].into_iter()), (0.0, 1.0));
        assert_eq!(decade_range([0.0, -1.0, f64::NAN].into_iter()), (-7.0, 0.0));
    }
}
