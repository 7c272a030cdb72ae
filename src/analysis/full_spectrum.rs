//! The full spectrum of the orbit: the spectrum of the complex signal z(t) = x(t) + i y(t), in
//! which a forward whirl (in the sense of rotation, e^{+iΩt}) and a backward whirl (e^{−iΩt})
//! fall on opposite sides of zero — machinery diagnostics' full spectrum (Bently Nevada), where
//! the half spectrum of x or r cannot tell the two apart.
//!
//! With samples z_j, j = 0..N−1, spacing dt, mean z̄ (the orbit's centre) and window w_j:
//!
//! Z_k = Σ_{j=0}^{N−1} (z_j − z̄) w_j e^{−2πijk/N},  f_k = k/(N dt),
//!
//! forward_k = |Z_k| / Σ_j w_j,  backward_k = |Z_{N−k}| / Σ_j w_j,  0 < k < N/2.
//!
//! A circular orbit z = A e^{±2πi f_k t} at a bin frequency gives A at +f_k (forward) or at
//! −f_k (backward); an ellipse x = a cos, y = b sin gives (a + b)/2 forward and |a − b|/2
//! backward; a straight line, half of its amplitude on each side.

use rustfft::FftPlanner;
use rustfft::num_complex::Complex;

use super::spectrum::{SpectrumError, Window, window_coefficients};

/// The full spectrum at the frequencies strictly between 0 and the Nyquist frequency.
#[derive(Debug, Clone, PartialEq)]
pub struct FullSpectrum {
    /// f_k = k/(N dt), k = 1, …, ⌈N/2⌉ − 1, cycles per unit time.
    pub freq: Vec<f64>,
    /// Amplitude of the forward (co-rotating) component at f_k.
    pub forward: Vec<f64>,
    /// Amplitude of the backward (counter-rotating) component at f_k.
    pub backward: Vec<f64>,
    /// The orbit's centre z̄ = (x̄, ȳ), removed before the transform.
    pub centre: (f64, f64),
    /// Sampling interval.
    pub dt: f64,
    /// Window used.
    pub window: Window,
    /// Number of samples N.
    pub n_samples: usize,
}

/// The full spectrum of the samples (x_j, y_j) spaced `dt` apart (see the module's formulas).
/// Errors: fewer than 4 samples, dt not finite or ≤ 0, non-finite samples.
pub fn full_spectrum(
    xy: &[(f64, f64)],
    dt: f64,
    window: Window,
) -> Result<FullSpectrum, SpectrumError> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(SpectrumError::InvalidDt { dt });
    }
    let n = xy.len();
    if n < 4 {
        return Err(SpectrumError::TooFewSamples { len: n });
    }
    if let Some((index, &(x, y))) = xy
        .iter()
        .enumerate()
        .find(|(_, (x, y))| !(x.is_finite() && y.is_finite()))
    {
        let value = if x.is_finite() { y } else { x };
        return Err(SpectrumError::NonFinite { index, value });
    }
    let nf = n as f64;
    let centre = (
        xy.iter().map(|p| p.0).sum::<f64>() / nf,
        xy.iter().map(|p| p.1).sum::<f64>() / nf,
    );
    let w = window_coefficients(window, n);
    let w_sum: f64 = w.iter().sum();
    let mut z: Vec<Complex<f64>> = xy
        .iter()
        .zip(&w)
        .map(|(&(x, y), w)| Complex::new((x - centre.0) * w, (y - centre.1) * w))
        .collect();
    let fft = FftPlanner::<f64>::new().plan_fft_forward(n);
    let mut scratch = vec![Complex::new(0.0, 0.0); fft.get_inplace_scratch_len()];
    fft.process_with_scratch(&mut z, &mut scratch);
    let last = n.div_ceil(2) - 1;
    Ok(FullSpectrum {
        freq: (1..=last).map(|k| k as f64 / (nf * dt)).collect(),
        forward: (1..=last).map(|k| z[k].norm() / w_sum).collect(),
        backward: (1..=last).map(|k| z[n - k].norm() / w_sum).collect(),
        centre,
        dt,
        window,
        n_samples: n,
    })
}

impl FullSpectrum {
    /// The bin nearest the frequency `f` (cycles per unit time), if within the range.
    pub fn bin_at(&self, f: f64) -> Option<usize> {
        let df = 1.0 / (self.n_samples as f64 * self.dt);
        let k = (f / df).round();
        (k >= 1.0 && (k as usize) <= self.freq.len()).then(|| k as usize - 1)
    }

    /// The directivity of the component at frequency `f`: (F − B)/(F + B) from the forward and
    /// backward amplitudes there, +1 a forward circle, −1 a backward circle, 0 a straight line
    /// (COMSOL's shape and directivity index); `None` off the range or where both vanish.
    pub fn directivity_at(&self, f: f64) -> Option<f64> {
        let k = self.bin_at(f)?;
        let (fw, bw) = (self.forward[k], self.backward[k]);
        (fw + bw > 0.0).then(|| (fw - bw) / (fw + bw))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    /// N samples over `periods` periods of 1 (dt = periods/N) of x = a cos + c, y = ±b sin + d.
    fn ellipse(a: f64, b: f64, sense: f64, n: usize, periods: f64) -> Vec<(f64, f64)> {
        let dt = periods / n as f64;
        (0..n)
            .map(|j| {
                let t = j as f64 * dt;
                (a * (TAU * t).cos() + 0.3, sense * b * (TAU * t).sin() - 1.2)
            })
            .collect()
    }

    #[test]
    fn circles_and_ellipses_split_into_their_forward_and_backward_parts() {
        let (n, periods) = (512, 16.0);
        let dt = periods / n as f64;
        for window in [Window::Rectangular, Window::Hann] {
            let at = |s: &FullSpectrum| s.bin_at(1.0).unwrap();
            // A forward circle of radius 0.7: all forward at +1.
            let s = full_spectrum(&ellipse(0.7, 0.7, 1.0, n, periods), dt, window).unwrap();
            assert!((s.forward[at(&s)] - 0.7).abs() < 1e-12, "{window:?}");
            assert!(s.backward[at(&s)] < 1e-12);
            assert!((s.directivity_at(1.0).unwrap() - 1.0).abs() < 1e-12);
            // The same circle run the other way: all backward.
            let s = full_spectrum(&ellipse(0.7, 0.7, -1.0, n, periods), dt, window).unwrap();
            assert!((s.backward[at(&s)] - 0.7).abs() < 1e-12);
            assert!(s.forward[at(&s)] < 1e-12);
            assert!((s.directivity_at(1.0).unwrap() + 1.0).abs() < 1e-12);
            // An ellipse a = 0.9, b = 0.3: (a + b)/2 forward, (a − b)/2 backward.
            let s = full_spectrum(&ellipse(0.9, 0.3, 1.0, n, periods), dt, window).unwrap();
            assert!((s.forward[at(&s)] - 0.6).abs() < 1e-12);
            assert!((s.backward[at(&s)] - 0.3).abs() < 1e-12);
            // A straight line (b = 0): half on each side, directivity 0.
            let s = full_spectrum(&ellipse(0.8, 0.0, 1.0, n, periods), dt, window).unwrap();
            assert!((s.forward[at(&s)] - 0.4).abs() < 1e-12);
            assert!((s.backward[at(&s)] - 0.4).abs() < 1e-12);
            assert!(s.directivity_at(1.0).unwrap().abs() < 1e-12);
            // The centre is the orbit's offset, removed before the transform.
            assert!((s.centre.0 - 0.3).abs() < 1e-12 && (s.centre.1 + 1.2).abs() < 1e-12);
        }
    }

    #[test]
    fn the_energy_is_the_sum_of_both_sides_parseval() {
        // Rectangular window: Σ_j |z_j − z̄|² = (1/N) Σ_k |Z_k|², and with Z_0 = 0 (mean
        // removed) and no Nyquist bin (N odd) that is N Σ_k (forward_k² + backward_k²).
        let n = 301;
        let xy: Vec<(f64, f64)> = (0..n)
            .map(|j| {
                let t = j as f64;
                (
                    (0.37 * t).sin() + 0.2 * (1.3 * t).cos(),
                    (0.11 * t * t).cos(),
                )
            })
            .collect();
        let s = full_spectrum(&xy, 0.1, Window::Rectangular).unwrap();
        let direct: f64 = xy
            .iter()
            .map(|&(x, y)| (x - s.centre.0).powi(2) + (y - s.centre.1).powi(2))
            .sum();
        let nf = n as f64;
        let sides: f64 = s
            .forward
            .iter()
            .chain(&s.backward)
            .map(|a| (a * nf).powi(2) / nf)
            .sum();
        assert!(
            (direct - sides).abs() < 1e-9 * direct,
            "{direct} vs {sides}"
        );
    }

    #[test]
    fn bad_input_is_refused() {
        let ok = vec![(0.0, 1.0); 8];
        assert!(full_spectrum(&ok[..3], 0.1, Window::Hann).is_err());
        assert!(full_spectrum(&ok, 0.0, Window::Hann).is_err());
        let mut bad = ok.clone();
        bad[5].1 = f64::NAN;
        assert!(matches!(
            full_spectrum(&bad, 0.1, Window::Hann),
            Err(SpectrumError::NonFinite { index: 5, .. })
        ));
    }
}
