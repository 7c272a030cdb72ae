//! Accuracy of the simulation on the paper's model, against tight reference runs, and the paper's
//! three cases classified by every diagnostic.

use rubscope::analysis::lyapunov::LyapunovSettings;
use rubscope::analysis::poincare::{DEFAULT_TOLERANCE, Periodicity, PoincareSection};
use rubscope::analysis::run_analyses::{
    SpectrumSettings, lyapunov_of_rotor, spectrum_of_r, zero_one_of_r,
};
use rubscope::model::{Params, Rotor, State, radius_and_rate};
use rubscope::preset::Preset;
use rubscope::simulate::{CancelToken, IntegratorSettings, Simulation};

fn settings(tol: f64) -> IntegratorSettings {
    IntegratorSettings {
        rtol: tol,
        atol: tol,
        ..Default::default()
    }
}

/// A state on the attractor at ω (300 periods from rest at a tight tolerance).
fn on_attractor(omega: f64) -> State {
    let mut sim = Simulation::new(
        &Params::PAPER.with_omega(omega),
        &settings(1e-11),
        Rotor::initial_state(),
    );
    sim.run_periods(300, &CancelToken::new()).unwrap();
    *sim.state()
}

/// (r, ṙ) after `periods` periods from `start` at tolerance `tol`.
fn section_point(omega: f64, start: State, tol: f64, periods: usize) -> (f64, f64) {
    let mut sim = Simulation::new(&Params::PAPER.with_omega(omega), &settings(tol), start);
    sim.run_periods(periods, &CancelToken::new()).unwrap();
    radius_and_rate(sim.state())
}

#[test]
fn error_falls_steadily_with_the_tolerance_on_trajectories_with_contacts() {
    // At ω = 5.5 the motion is chaotic (λ ≈ 0.5 per unit time, and near-grazing contacts stretch
    // errors in bursts): over 20 periods an error grows by a factor of 1e5–1e7 that depends on the
    // stretch of orbit. So the range of tolerances starts tighter there, and the error is the
    // median over five 20-period stretches starting one period apart.
    // (Below 1e-9 the ω = 3.6 error levels off near 1e-9, the floor set by rounding in the
    // contact phase, where r − 1 is a small difference of O(1) numbers.)
    for (omega, tolerances, reference_tol) in [
        (3.6, &[1e-6, 1e-7, 1e-8, 1e-9][..], 1e-13),
        (5.5, &[1e-7, 1e-8, 1e-9, 1e-10, 1e-11][..], 1e-13),
    ] {
        let mut sim = Simulation::new(
            &Params::PAPER.with_omega(omega),
            &settings(1e-11),
            on_attractor(omega),
        );
        let starts: Vec<State> = (0..5)
            .map(|_| {
                sim.run_periods(1, &CancelToken::new()).unwrap();
                *sim.state()
            })
            .collect();
        let references: Vec<(f64, f64)> = starts
            .iter()
            .map(|&s| section_point(omega, s, reference_tol, 20))
            .collect();
        let errors: Vec<f64> = tolerances
            .iter()
            .map(|&tol| {
                let mut e: Vec<f64> = starts
                    .iter()
                    .zip(&references)
                    .map(|(&s, r)| {
                        let p = section_point(omega, s, tol, 20);
                        (p.0 - r.0).abs().max((p.1 - r.1).abs())
                    })
                    .collect();
                e.sort_by(f64::total_cmp);
                e[e.len() / 2]
            })
            .collect();
        for (tol, e) in tolerances.iter().zip(&errors) {
            println!("ω = {omega}: tol {tol:.0e} → median error {e:.2e} after 20 periods");
        }
        for w in errors.windows(2) {
            assert!(
                w[1] < w[0],
                "ω = {omega}: the error must fall with the tolerance: {errors:?}"
            );
        }
        let gain = errors[0] / errors[errors.len() - 1];
        assert!(
            gain > 300.0,
            "ω = {omega}: the tolerance range bought only ×{gain:.0}"
        );
    }
}

#[test]
fn default_tolerance_poincare_point_matches_a_tight_run() {
    // From the same state on the attractor, 200 periods at the default tolerance and at 1e-12.
    let start = on_attractor(3.6);
    let default = IntegratorSettings::default();
    let mut a = Simulation::new(&Params::PAPER.with_omega(3.6), &default, start);
    let mut b = Simulation::new(&Params::PAPER.with_omega(3.6), &settings(1e-12), start);
    let cancel = CancelToken::new();
    a.run_periods(200, &cancel).unwrap();
    b.run_periods(200, &cancel).unwrap();
    let (pa, pb) = (radius_and_rate(a.state()), radius_and_rate(b.state()));
    let e = (pa.0 - pb.0).abs().max((pa.1 - pb.1).abs());
    println!(
        "ω = 3.6, default rtol {:.0e}: Poincaré point error {e:.2e}",
        default.rtol
    );
    assert!(e < 1e-6, "{e}");
}

#[test]
fn the_papers_cases() {
    let preset = Preset::default();
    let cancel = CancelToken::new();
    let mut report = Vec::new();
    for omega in [3.6, 4.5, 5.5] {
        let p = Params::PAPER.with_omega(omega);
        let mut sim = Simulation::new(&p, &preset.integrator, Rotor::initial_state());
        let section = PoincareSection::record(&mut sim, 300, 200, &cancel).unwrap();
        let periodicity = section.classify(DEFAULT_TOLERANCE);
        let start = *sim.state();
        let mut spec_sim = sim.clone();
        let (zo, _) = zero_one_of_r(&mut sim, &preset.zero_one, 2, &cancel).unwrap();
        let spectrum =
            spectrum_of_r(&mut spec_sim, 0, &SpectrumSettings::default(), &cancel).unwrap();
        let ly = LyapunovSettings {
            transient_intervals: 20,
            intervals: 400,
            separation: 1e-7,
        };
        let lambda = lyapunov_of_rotor(&p, &preset.integrator, start, 0, &ly, &cancel, |_, _| {})
            .unwrap()
            .lambda;
        let broadband = spectrum.broadband_fraction();
        report.push(format!(
            "ω = {omega}: {periodicity}, K = {:.3}, K'_c(c = 0.7) = {:.2}, broadband fraction {broadband:.3}, λ = {lambda:.3}",
            zo.k, zo.k_loglog
        ));
        match omega {
            3.6 => {
                assert_eq!(periodicity, Periodicity::Period(1));
                assert!(zo.k < 0.1, "K = {}", zo.k);
                assert!(broadband < 0.01, "discrete spectrum: {broadband}");
                assert!(lambda < -0.05, "λ = {lambda}");
            }
            4.5 => {
                // Regular, just below the period doubling: λ < 0 but closer to 0 than at 3.6.
                assert_eq!(periodicity, Periodicity::Period(1));
                assert!(zo.k < 0.1, "K = {}", zo.k);
                assert!((-0.3..-0.05).contains(&lambda), "λ = {lambda}");
                // The paper: K'_c(c = 0.7) = 0.14.
                assert!((zo.k_loglog - 0.14).abs() < 0.05, "K'_c = {}", zo.k_loglog);
            }
            5.5 => {
                // The paper: K'_c(c = 0.7) = 1.19.
                assert!((zo.k_loglog - 1.19).abs() < 0.15, "K'_c = {}", zo.k_loglog);
                assert_eq!(periodicity, Periodicity::NotPeriodic);
                assert!(zo.k >= 0.8, "K = {}", zo.k);
                assert!(broadband > 0.05, "broadband spectrum: {broadband}");
                assert!(lambda > 0.05, "λ = {lambda}");
            }
            _ => {}
        }
    }
    for line in report {
        println!("{line}");
    }
}

#[test]
fn the_section_at_the_first_period_doubling_is_not_quasi_periodic() {
    use rubscope::analysis::atlas::{CellClass, classify};
    use rubscope::analysis::poincare::SectionShape;
    // ω = 4.7726237 is where the explorer locates the paper's first period doubling (issue 19:
    // `render params` called it "quasi-periodic, λ = −0.001"). A multiplier there is ≈ −1, so
    // the section converges slowly and λ ≈ 0; the section is no invariant curve, so the class
    // may not be quasi-periodic. The sweep's transient and record (paper preset), from rest.
    let preset = Preset::builtin("paper").unwrap();
    let params = preset.model.with_omega(4.7726237);
    let cancel = CancelToken::new();
    let mut sim = Simulation::new(&params, &preset.integrator, Rotor::initial_state());
    sim.settle(
        preset.sweep.transient_periods,
        preset.sweep.settle_tolerance,
        &cancel,
    )
    .unwrap();
    let start = *sim.state();
    let section =
        PoincareSection::record(&mut sim, 0, preset.sweep.record_periods, &cancel).unwrap();
    let periodicity = section.classify(DEFAULT_TOLERANCE);
    let shape = section.shape();
    let lambda = lyapunov_of_rotor(
        &params,
        &preset.integrator,
        start,
        0,
        &LyapunovSettings::AT_CURSOR,
        &cancel,
        |_, _| {},
    )
    .unwrap()
    .lambda;
    println!("{periodicity}, {shape}, λ = {lambda:.4}");
    assert!(!matches!(shape, SectionShape::InvariantCurve(_)), "{shape}");
    assert_ne!(
        classify(periodicity, Some(shape), Some(lambda), None),
        CellClass::QuasiPeriodic
    );
}
