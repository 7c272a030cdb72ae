//! One-sided amplitude spectrum of a uniformly sampled real signal.
//!
//! With samples x_j, j = 0..N−1, spacing dt, mean x̄ and window w_j:
//!
//! X_k = Σ_{j=0}^{N−1} (x_j − x̄) w_j e^{−2πijk/N},  f_k = k/(N dt),  k = 0..=⌊N/2⌋,
//!
//! amplitude_k = g_k |X_k| / Σ_j w_j, with g_k = 2 except g_0 = 1 and (N even) g_{N/2} = 1.
//!
//! The normalisation makes a sinusoid A sin(2π f_k t + θ) at a bin frequency produce
//! a peak of height A. Frequencies are in cycles per unit of the time variable (not
//! angular); divide by ω/(2π) ([`Spectrum::freq_over`]) for multiples of the forcing.
//!
//! The mean is removed before windowing, so the DC bin is ≈ 0 for the rectangular
//! window (small but non-zero for Hann, where the window itself re-introduces a
//! little DC).

use std::fmt;
use std::str::FromStr;

use rustfft::FftPlanner;
use rustfft::num_complex::Complex;

/// Half-width (in bins) of the neighbourhood of a peak counted as "discrete" power.
pub const PEAK_HALF_WIDTH_BINS: usize = 3;

/// Number of largest peaks whose neighbourhoods count as "discrete" power.
pub const BROADBAND_PEAK_COUNT: usize = 20;

/// Errors of the spectrum computation.
#[derive(Debug, Clone, PartialEq)]
pub enum SpectrumError {
    /// Fewer than 4 samples.
    TooFewSamples { len: usize },
    /// dt must be finite and > 0.
    InvalidDt { dt: f64 },
    /// A sample is NaN or ±∞.
    NonFinite { index: usize, value: f64 },
    /// Reference frequency must be finite and > 0.
    InvalidReference { f_ref: f64 },
    /// Unknown window name.
    UnknownWindow { name: String },
}

impl fmt::Display for SpectrumError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TooFewSamples { len } => {
                write!(f, "spectrum: need at least 4 samples, got {len}")
            }
            Self::InvalidDt { dt } => {
                write!(
                    f,
                    "spectrum: sampling interval dt = {dt} must be finite and > 0"
                )
            }
            Self::NonFinite { index, value } => {
                write!(f, "spectrum: non-finite sample {value} at index {index}")
            }
            Self::InvalidReference { f_ref } => write!(
                f,
                "spectrum: reference frequency {f_ref} must be finite and > 0"
            ),
            Self::UnknownWindow { name } => {
                write!(f, "unknown window '{name}' (expected 'hann' or 'rect')")
            }
        }
    }
}

impl std::error::Error for SpectrumError {}

/// Window applied before the FFT.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Window {
    /// Periodic Hann: w_j = 0.5 − 0.5 cos(2πj/N) = sin²(πj/N), coherent gain exactly 1/2.
    #[default]
    Hann,
    /// Rectangular: w_j = 1.
    Rectangular,
}

impl fmt::Display for Window {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Hann => "hann",
            Self::Rectangular => "rect",
        })
    }
}

impl FromStr for Window {
    type Err = SpectrumError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "hann" | "hanning" => Ok(Self::Hann),
            "rect" | "rectangular" | "boxcar" | "none" => Ok(Self::Rectangular),
            _ => Err(SpectrumError::UnknownWindow {
                name: s.to_string(),
            }),
        }
    }
}

/// Window coefficients: Hann w_j = 0.5 − 0.5 cos(2πj/n) (periodic form), rectangular
/// w_j = 1, for j = 0..n−1.
pub fn window_coefficients(window: Window, n: usize) -> Vec<f64> {
    match window {
        Window::Rectangular => vec![1.0; n],
        Window::Hann => {
            let step = std::f64::consts::PI / n as f64;
            (0..n)
                .map(|j| {
                    let s = (step * j as f64).sin();
                    s * s
                })
                .collect()
        }
    }
}

fn validate(samples: &[f64]) -> Result<(), SpectrumError> {
    if samples.len() < 4 {
        return Err(SpectrumError::TooFewSamples { len: samples.len() });
    }
    if let Some((index, &value)) = samples.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(SpectrumError::NonFinite { index, value });
    }
    Ok(())
}

fn mean(samples: &[f64]) -> f64 {
    let n = samples.len() as f64;
    let m0 = samples.iter().sum::<f64>() / n;
    m0 + samples.iter().map(|x| x - m0).sum::<f64>() / n
}

/// Energy of the mean-removed, windowed signal: E = Σ_{j=0}^{N−1} ((x_j − x̄) w_j)².
///
/// By Parseval this equals (1/N) Σ_{k=0}^{N−1} |X_k|² = [`Spectrum::spectral_energy`].
pub fn windowed_energy(samples: &[f64], window: Window) -> Result<f64, SpectrumError> {
    validate(samples)?;
    let m = mean(samples);
    let w = window_coefficients(window, samples.len());
    Ok(samples
        .iter()
        .zip(&w)
        .map(|(x, w)| {
            let v = (x - m) * w;
            v * v
        })
        .sum())
}

/// Full N-point DFT X_k = Σ_{j=0}^{N−1} (x_j − x̄) w_j e^{−2πijk/N}, k = 0..N−1, via rustfft.
pub fn windowed_dft(samples: &[f64], window: Window) -> Result<Vec<Complex<f64>>, SpectrumError> {
    validate(samples)?;
    let n = samples.len();
    let m = mean(samples);
    let w = window_coefficients(window, n);
    let mut buf: Vec<Complex<f64>> = samples
        .iter()
        .zip(&w)
        .map(|(x, w)| Complex::new((x - m) * w, 0.0))
        .collect();
    let fft = FftPlanner::<f64>::new().plan_fft_forward(n);
    let mut scratch = vec![Complex::new(0.0, 0.0); fft.get_inplace_scratch_len()];
    fft.process_with_scratch(&mut buf, &mut scratch);
    Ok(buf)
}

/// A spectral peak.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    /// Interpolated frequency (cycles per unit time).
    pub freq: f64,
    /// Interpolated amplitude (same normalisation as [`Spectrum::amplitude`]).
    pub amplitude: f64,
    /// Index of the local-maximum bin.
    pub bin: usize,
}

/// One-sided amplitude spectrum, bins k = 0..=⌊N/2⌋.
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    /// f_k = k/(N dt), cycles per unit time.
    pub freq: Vec<f64>,
    /// amplitude_k = g_k |X_k| / Σ w_j (g_k = 2, or 1 for DC and Nyquist).
    pub amplitude: Vec<f64>,
    /// One-sided folded power P_k = g'_k |X_k|²/N, g'_k = 2 except 1 for DC and Nyquist,
    /// so that Σ_k P_k = (1/N) Σ_{k=0}^{N−1} |X_k|².
    pub power: Vec<f64>,
    /// Sampling interval.
    pub dt: f64,
    /// Window used.
    pub window: Window,
    /// Number of samples N.
    pub n_samples: usize,
    /// Mean removed before windowing.
    pub mean: f64,
    /// Coherent gain Σ w_j / N (1 for rectangular, 1/2 for Hann).
    pub coherent_gain: f64,
}

/// Computes the one-sided amplitude spectrum
/// amplitude_k = g_k |Σ_{j=0}^{N−1} (x_j − x̄) w_j e^{−2πijk/N}| / Σ_j w_j,
/// f_k = k/(N dt), k = 0..=⌊N/2⌋, g_k = 2 except 1 at DC and (N even) Nyquist.
///
/// A sinusoid of amplitude A at a bin frequency gives a peak of height A.
/// Errors: fewer than 4 samples, dt not finite or ≤ 0, non-finite samples.
pub fn amplitude_spectrum(
    samples: &[f64],
    dt: f64,
    window: Window,
) -> Result<Spectrum, SpectrumError> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(SpectrumError::InvalidDt { dt });
    }
    let x = windowed_dft(samples, window)?;
    let n = samples.len();
    let nf = n as f64;
    let w_sum: f64 = window_coefficients(window, n).iter().sum();
    let half = n / 2;
    let mut freq = Vec::with_capacity(half + 1);
    let mut amplitude = Vec::with_capacity(half + 1);
    let mut power = Vec::with_capacity(half + 1);
    for (k, xk) in x.iter().take(half + 1).enumerate() {
        let single = k == 0 || (n.is_multiple_of(2) && k == half);
        let g = if single { 1.0 } else { 2.0 };
        freq.push(k as f64 / (nf * dt));
        amplitude.push(g * xk.norm() / w_sum);
        power.push(g * xk.norm_sqr() / nf);
    }
    Ok(Spectrum {
        freq,
        amplitude,
        power,
        dt,
        window,
        n_samples: n,
        mean: mean(samples),
        coherent_gain: w_sum / nf,
    })
}

/// sin(πx)/(πx), with value 1 at x = 0.
fn sinc(x: f64) -> f64 {
    let a = std::f64::consts::PI * x;
    if a.abs() < 1e-8 { 1.0 } else { a.sin() / a }
}

impl Spectrum {
    /// Frequency resolution Δf = 1/(N dt).
    pub fn resolution(&self) -> f64 {
        1.0 / (self.n_samples as f64 * self.dt)
    }

    /// Parseval: Σ_k P_k = (1/N) Σ_{k=0}^{N−1} |X_k|², which equals
    /// Σ_j ((x_j − x̄) w_j)² ([`windowed_energy`]).
    pub fn spectral_energy(&self) -> f64 {
        self.power.iter().sum()
    }

    /// Frequencies in multiples of a reference: f_k / f_ref (e.g. f_ref = ω/(2π) gives
    /// multiples of the forcing frequency). Error if f_ref is not finite and > 0.
    pub fn freq_over(&self, f_ref: f64) -> Result<impl Iterator<Item = f64> + '_, SpectrumError> {
        if !(f_ref.is_finite() && f_ref > 0.0) {
            return Err(SpectrumError::InvalidReference { f_ref });
        }
        Ok(self.freq.iter().map(move |f| f / f_ref))
    }

    /// Local maxima of the amplitude (bins 1..=⌊N/2⌋, DC ignored), largest first, at most
    /// `count`. A bin k is a maximum if a_k > a_{k−1} and a_k ≥ a_{k+1} (the last bin
    /// needs only a_k > a_{k−1}).
    ///
    /// Interior peaks are refined with the exact ratio formulas for an isolated tone at
    /// offset δ ∈ [0, 1/2] bins towards the larger neighbour a_n:
    /// Hann: δ = (2a_n − a_k)/(a_k + a_n), A = a_k (1 − δ²)/sinc δ;
    /// rectangular: δ = a_n/(a_k + a_n), A = a_k / sinc δ; sinc x = sin(πx)/(πx);
    /// f = (k ± δ)/(N dt). δ is clamped to [0, 1/2]. For broadband spectra this is only
    /// a heuristic refinement within half a bin.
    pub fn peaks(&self, count: usize) -> Vec<Peak> {
        let a = &self.amplitude;
        let last = a.len().saturating_sub(1);
        let mut peaks = Vec::new();
        if count == 0 || last < 1 {
            return peaks;
        }
        let df = self.resolution();
        for k in 1..=last {
            let left = a[k - 1];
            let here = a[k];
            if k == last {
                if here > left {
                    peaks.push(Peak {
                        freq: self.freq[k],
                        amplitude: here,
                        bin: k,
                    });
                }
                continue;
            }
            let right = a[k + 1];
            if !(here > left && here >= right) {
                continue;
            }
            let (nb, sign) = if right >= left {
                (right, 1.0)
            } else {
                (left, -1.0)
            };
            let (delta, amp) = if here + nb > 0.0 {
                match self.window {
                    Window::Hann => {
                        let d = ((2.0 * nb - here) / (here + nb)).clamp(0.0, 0.5);
                        (d, here * (1.0 - d * d) / sinc(d))
                    }
                    Window::Rectangular => {
                        let d = (nb / (here + nb)).clamp(0.0, 0.5);
                        (d, here / sinc(d))
                    }
                }
            } else {
                (0.0, here)
            };
            peaks.push(Peak {
                freq: (k as f64 + sign * delta) * df,
                amplitude: amp,
                bin: k,
            });
        }
        peaks.sort_by(|p, q| q.amplitude.total_cmp(&p.amplitude));
        peaks.truncate(count);
        peaks
    }

    /// Broadband fraction: 1 − (Σ_{k ∈ D} P_k)/(Σ_{k≥1} P_k), where D is the set of bins
    /// within ±3 bins of the 20 largest peaks ([`Self::peaks`]) and P_k is the folded power.
    /// The DC bin is excluded (the mean was removed).
    ///
    /// ≈ 0 for a discrete (periodic / quasi-periodic with few lines) spectrum, large
    /// (→ 1 − 140/(N/2)) for broadband (chaotic, noisy) signals. Needs N/2 ≫ 140 bins
    /// (N ≳ 4096) to discriminate; returns 0 for a zero signal.
    pub fn broadband_fraction(&self) -> f64 {
        let len = self.power.len();
        let mut in_peak = vec![false; len];
        for p in self.peaks(BROADBAND_PEAK_COUNT) {
            let lo = p.bin.saturating_sub(PEAK_HALF_WIDTH_BINS).max(1);
            let hi = (p.bin + PEAK_HALF_WIDTH_BINS).min(len - 1);
            in_peak[lo..=hi].fill(true);
        }
        let (mut total, mut outside) = (0.0_f64, 0.0_f64);
        for (p, inside) in self.power.iter().zip(&in_peak).skip(1) {
            total += p;
            if !inside {
                outside += p;
            }
        }
        if total > 0.0 { outside / total } else { 0.0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use std::f64::consts::PI;

    fn tone(n: usize, dt: f64, f: f64, amp: f64, phase: f64) -> Vec<f64> {
        (0..n)
            .map(|j| amp * (2.0 * PI * f * j as f64 * dt + phase).sin())
            .collect()
    }

    fn noise(n: usize, seed: u64) -> Vec<f64> {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        (0..n).map(|_| rng.random_range(-1.0..1.0)).collect()
    }

    #[test]
    fn tone_at_bin_has_right_amplitude() {
        let n = 4096;
        let dt = 0.05;
        let k0 = 137;
        let f0 = k0 as f64 / (n as f64 * dt);
        let x: Vec<f64> = tone(n, dt, f0, 2.5, 0.3).iter().map(|v| v + 7.0).collect();
        for window in [Window::Hann, Window::Rectangular] {
            let s = amplitude_spectrum(&x, dt, window).unwrap();
            assert_eq!(s.freq.len(), n / 2 + 1);
            let p = s.peaks(3);
            assert_eq!(p[0].bin, k0, "{window}");
            assert!((s.amplitude[k0] - 2.5).abs() < 1e-9, "{window}");
            assert!((p[0].amplitude - 2.5).abs() < 1e-9, "{window}");
            assert!((p[0].freq - f0).abs() < 1e-9 * f0, "{window}");
            assert!(s.amplitude[0] < 1e-9, "mean removed, {window}");
            assert!((s.mean - 7.0).abs() < 1e-12);
        }
    }

    #[test]
    fn tone_between_bins_is_interpolated() {
        let n = 4096;
        let dt = 0.1;
        let df = 1.0 / (n as f64 * dt);
        for (offset, window, f_tol, a_tol) in [
            (0.3, Window::Hann, 0.01, 0.005),
            (0.5, Window::Hann, 0.01, 0.005),
            (0.8, Window::Hann, 0.01, 0.005),
            (0.3, Window::Rectangular, 0.03, 0.02),
            (0.7, Window::Rectangular, 0.03, 0.02),
        ] {
            let f0 = (211.0 + offset) * df;
            let x = tone(n, dt, f0, 1.5, 1.1);
            let s = amplitude_spectrum(&x, dt, window).unwrap();
            let p = s.peaks(1)[0];
            let err_bins = (p.freq - f0).abs() / df;
            assert!(err_bins < 0.5, "{window} offset {offset}: {err_bins} bins");
            assert!(
                err_bins < f_tol,
                "{window} offset {offset}: {err_bins} bins"
            );
            let a_err = (p.amplitude - 1.5).abs() / 1.5;
            assert!(a_err < a_tol, "{window} offset {offset}: amp err {a_err}");
        }
    }

    #[test]
    fn parseval_holds() {
        for n in [1000usize, 1023, 4096] {
            let x: Vec<f64> = noise(n, n as u64).iter().map(|v| 3.0 + v).collect();
            for window in [Window::Hann, Window::Rectangular] {
                let s = amplitude_spectrum(&x, 0.5, window).unwrap();
                let e_time = windowed_energy(&x, window).unwrap();
                let e_freq = s.spectral_energy();
                let full: f64 = windowed_dft(&x, window)
                    .unwrap()
                    .iter()
                    .map(|c| c.norm_sqr())
                    .sum::<f64>()
                    / n as f64;
                assert!((e_time - e_freq).abs() <= 1e-9 * e_time, "n {n} {window}");
                assert!((full - e_freq).abs() <= 1e-9 * e_time, "n {n} {window}");
            }
        }
    }

    #[test]
    fn fft_matches_direct_dft() {
        let n = 1001; // odd, non-power-of-two (7·11·13)
        let x = noise(n, 42);
        for window in [Window::Hann, Window::Rectangular] {
            let fast = windowed_dft(&x, window).unwrap();
            let m = x.iter().sum::<f64>() / n as f64;
            let w = window_coefficients(window, n);
            let direct: Vec<Complex<f64>> = (0..n)
                .map(|k| {
                    x.iter()
                        .zip(&w)
                        .enumerate()
                        .map(|(j, (xj, wj))| {
                            let phase = -2.0 * PI * ((j * k) % n) as f64 / n as f64;
                            Complex::from_polar((xj - m) * wj, phase)
                        })
                        .sum()
                })
                .collect();
            let scale = direct.iter().map(|c| c.norm()).fold(0.0, f64::max);
            let err = fast
                .iter()
                .zip(&direct)
                .map(|(a, b)| (a - b).norm())
                .fold(0.0, f64::max);
            assert!(err <= 1e-9 * scale, "{window}: {err} vs {scale}");
            // Amplitudes follow from the same X_k.
            let s = amplitude_spectrum(&x, 1.0, window).unwrap();
            let w_sum: f64 = w.iter().sum();
            for (amp, d) in s.amplitude.iter().zip(&direct).skip(1) {
                let expect = 2.0 * d.norm() / w_sum;
                assert!((amp - expect).abs() <= 1e-9 * scale / w_sum);
            }
        }
    }

    #[test]
    fn broadband_fraction_separates_lines_from_noise() {
        let n = 8192;
        let dt = 0.07;
        let a = tone(n, dt, 0.9, 1.0, 0.0);
        let b = tone(n, dt, 2.37, 0.4, 1.0);
        let two: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x + y).collect();
        let s = amplitude_spectrum(&two, dt, Window::Hann).unwrap();
        let bf = s.broadband_fraction();
        assert!(bf < 0.05, "two tones: {bf}");
        let p = s.peaks(2);
        assert!((p[0].freq - 0.9).abs() < 0.5 * s.resolution());
        assert!((p[1].freq - 2.37).abs() < 0.5 * s.resolution());
        let w = amplitude_spectrum(&noise(n, 7), dt, Window::Hann).unwrap();
        let bw = w.broadband_fraction();
        assert!(bw > 0.5, "white noise: {bw}");
    }

    #[test]
    fn freq_over_and_errors() {
        let x = tone(64, 0.25, 1.0, 1.0, 0.0);
        let s = amplitude_spectrum(&x, 0.25, Window::Rectangular).unwrap();
        let rel: Vec<f64> = s.freq_over(0.5).unwrap().collect();
        assert_eq!(rel.len(), 33);
        assert!((rel[32] - 4.0).abs() < 1e-12); // Nyquist 2.0 / 0.5
        assert!(s.freq_over(0.0).is_err());
        assert!(amplitude_spectrum(&x[..3], 0.1, Window::Hann).is_err());
        assert!(amplitude_spectrum(&x, 0.0, Window::Hann).is_err());
        assert!(amplitude_spectrum(&x, f64::NAN, Window::Hann).is_err());
        let mut bad = x.clone();
        bad[5] = f64::NAN;
        assert!(matches!(
            amplitude_spectrum(&bad, 0.1, Window::Hann),
            Err(SpectrumError::NonFinite { index: 5, .. })
        ));
        for w in [Window::Hann, Window::Rectangular] {
            assert_eq!(w.to_string().parse::<Window>(), Ok(w));
        }
        assert!("kaiser".parse::<Window>().is_err());
    }
}
