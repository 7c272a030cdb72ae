//! The amplitude spectrum of r(t) (`rubscope spectrum`) and the running Lyapunov estimate
//! (`rubscope lyapunov`): their CSV and JSON files.

use std::fmt::Write as _;

use serde_json::json;

use crate::analysis::full_spectrum::FullSpectrum;
use crate::analysis::lyapunov::LyapunovResult;
use crate::analysis::spectrum::{Spectrum, Window};
use crate::preset::Preset;

/// The CSV header of a spectrum (`rubscope spectrum`, the explorer's `spectrum.csv`).
pub const SPECTRUM_CSV_HEADER: &str = "freq,freq_over_omega,amplitude\n";

/// One row of [`SPECTRUM_CSV_HEADER`]: the frequency f, f/f_ω and the amplitude.
pub fn spectrum_csv_row(out: &mut String, freq: f64, freq_over_omega: f64, amplitude: f64) {
    let _ = writeln!(out, "{freq},{freq_over_omega},{amplitude}");
}

/// `rubscope spectrum --format csv`: columns `freq,freq_over_omega,amplitude`, one row per
/// frequency bin (`freq_over_omega` is f / f_ω).
pub fn spectrum_csv(s: &Spectrum, freq_over_omega: &[f64]) -> String {
    let mut buf = String::from(SPECTRUM_CSV_HEADER);
    for ((f, over), a) in s.freq.iter().zip(freq_over_omega).zip(&s.amplitude) {
        spectrum_csv_row(&mut buf, *f, *over, *a);
    }
    buf
}

/// `rubscope spectrum --format json`: `omega`, `window`, the arrays `freq`, `freq_over_omega`,
/// `amplitude`, the ten largest `peaks` (each `freq`, `freq_over_omega`, `amplitude`),
/// `broadband_fraction`, `preset` (as computed) and `branch`.
pub fn spectrum_json(
    s: &Spectrum,
    freq_over_omega: &[f64],
    omega: f64,
    window: Window,
    computed: &Preset,
    branch: &str,
) -> serde_json::Value {
    let f_omega = omega / std::f64::consts::TAU;
    let peaks: Vec<_> = s
        .peaks(10)
        .iter()
        .map(|p| json!({"freq": p.freq, "freq_over_omega": p.freq / f_omega, "amplitude": p.amplitude}))
        .collect();
    json!({
        "omega": omega,
        "window": window.to_string(),
        "freq": s.freq,
        "freq_over_omega": freq_over_omega,
        "amplitude": s.amplitude,
        "peaks": peaks,
        "broadband_fraction": s.broadband_fraction(),
        "preset": super::preset_json(computed, None),
        "branch": branch,
    })
}

/// `rubscope spectrum --full --format csv`: columns `freq,freq_over_omega,forward,backward`,
/// one row per frequency f between 0 and the Nyquist frequency (`freq_over_omega` is f / f_ω,
/// f_ω = ω/2π): the amplitudes of the forward (co-rotating) and backward whirl components of
/// z = x + iy there.
pub fn full_spectrum_csv(s: &FullSpectrum, omega: f64) -> String {
    let f_omega = omega / std::f64::consts::TAU;
    let mut buf = String::from("freq,freq_over_omega,forward,backward\n");
    for ((f, fw), bw) in s.freq.iter().zip(&s.forward).zip(&s.backward) {
        let _ = writeln!(buf, "{f},{},{fw},{bw}", f / f_omega);
    }
    buf
}

/// A full spectrum at ω given as (f / f_ω, forward, backward) triples, in the columns of
/// `rubscope spectrum --full` ([`full_spectrum_csv`], f = (f / f_ω) · ω/2π): the explorer's
/// `full_spectrum.csv`.
pub fn full_points_csv(omega: f64, points: &[(f64, f64, f64)]) -> String {
    let f_omega = omega / std::f64::consts::TAU;
    let mut buf = String::from("freq,freq_over_omega,forward,backward\n");
    for (over, fw, bw) in points {
        let _ = writeln!(buf, "{},{over},{fw},{bw}", over * f_omega);
    }
    buf
}

/// `rubscope spectrum --full --format json`: `omega`, `window`, the arrays `freq`,
/// `freq_over_omega`, `forward`, `backward`, the orbit's `centre` [x̄, ȳ] (removed before the
/// transform), `directivity_1x` ((F − B)/(F + B) at 1×: +1 forward circular, −1 backward
/// circular, 0 a straight line; null where 1× is out of range or zero), `preset` and `branch`.
pub fn full_spectrum_json(
    s: &FullSpectrum,
    omega: f64,
    window: Window,
    computed: &Preset,
    branch: &str,
) -> serde_json::Value {
    let f_omega = omega / std::f64::consts::TAU;
    let over: Vec<f64> = s.freq.iter().map(|f| f / f_omega).collect();
    json!({
        "omega": omega,
        "window": window.to_string(),
        "freq": s.freq,
        "freq_over_omega": over,
        "forward": s.forward,
        "backward": s.backward,
        "centre": [s.centre.0, s.centre.1],
        "directivity_1x": s.directivity_at(f_omega),
        "preset": super::preset_json(computed, None),
        "branch": branch,
    })
}

/// The columns of `rubscope lyapunov --format csv`: the time t at the end of each
/// renormalisation interval and the running estimate λ(t).
pub const LYAPUNOV_CSV_HEADER: &str = "t,lambda\n";

/// `rubscope lyapunov --format csv` ([`LYAPUNOV_CSV_HEADER`]).
pub fn lyapunov_csv(r: &LyapunovResult) -> String {
    let mut buf = String::from(LYAPUNOV_CSV_HEADER);
    for (t, l) in &r.history {
        let _ = writeln!(buf, "{t},{l}");
    }
    buf
}

/// `rubscope lyapunov --format json`: `omega`, `lambda`, `history` ([t, λ] pairs),
/// `separation`, `intervals`, `preset` (as computed) and `branch`.
pub fn lyapunov_json(
    r: &LyapunovResult,
    omega: f64,
    separation: f64,
    intervals: usize,
    computed: &Preset,
    branch: &str,
) -> serde_json::Value {
    json!({
        "omega": omega,
        "lambda": r.lambda,
        "history": r.history,
        "separation": separation,
        "intervals": intervals,
        "preset": super::preset_json(computed, None),
        "branch": branch,
    })
}

/// A spectrum at ω given as (f / f_ω, amplitude) pairs, in the columns of `rubscope spectrum`
/// ([`SPECTRUM_CSV_HEADER`], f = (f / f_ω) · ω/2π): the explorer's `spectrum.csv`.
pub fn spectrum_points_csv(omega: f64, points: &[(f64, f64)]) -> String {
    let f_omega = omega / std::f64::consts::TAU;
    let mut csv = String::from(SPECTRUM_CSV_HEADER);
    for (over, amp) in points {
        spectrum_csv_row(&mut csv, over * f_omega, *over, *amp);
    }
    csv
}
