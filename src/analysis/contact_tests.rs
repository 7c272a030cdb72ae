//! The contact statistics against independent truths: the linear rotor's steady state, a dense
//! resampling of the orbit, and the energy balance of the equations of motion.

use super::*;
use crate::analysis::rub::{RubRegime, Whirl};
use crate::simulate::IntegratorSettings;

fn settled(params: &Params, transient: usize) -> Simulation {
    let mut sim = Simulation::new(
        params,
        &IntegratorSettings::default(),
        Rotor::initial_state(),
    );
    sim.run_periods(transient, &CancelToken::new()).unwrap();
    sim
}

/// Without a stator (ω_s = 0) the rotor is linear: its steady unbalance orbit is the forward
/// circle of radius u ω² / |1 − ω² + 2iζω| about the static deflection (0, −g′). No contact,
/// directivity +1, forward.
#[test]
fn the_linear_rotor_has_no_contact_and_a_forward_circle_of_the_analytic_radius() {
    for omega in [0.7, 2.5, 4.5] {
        let params = Params {
            omega_s: 0.0,
            omega,
            ..Params::PAPER
        };
        let mut sim = settled(&params, 60);
        let stats = contact_over(&mut sim, 4, &CancelToken::new()).unwrap();
        let (zeta, u) = (params.zeta, params.u);
        let radius = u * omega * omega / (1.0 - omega * omega).hypot(2.0 * zeta * omega);
        assert_eq!(stats.regime, RubRegime::NoContact, "ω = {omega}");
        assert_eq!(stats.contact_fraction, 0.0);
        assert_eq!((stats.impacts, stats.max_penetration), (0, 0.0));
        assert_eq!(stats.friction_energy, 0.0);
        assert!(
            (stats.forward_1x - radius).abs() < 1e-7 * radius,
            "ω = {omega}: forward 1× {} against {radius}",
            stats.forward_1x
        );
        assert!(stats.backward_1x < 1e-8, "{}", stats.backward_1x);
        assert!((stats.directivity_1x.unwrap() - 1.0).abs() < 1e-7);
        // A circle about its centre: the whole orbit's directivity is 1 too.
        let d = stats.orbit_directivity.unwrap();
        assert!((d - 1.0).abs() < 1e-6, "ω = {omega}: orbit directivity {d}");
        assert_eq!(stats.whirl, Whirl::Forward);
    }
}

/// (absolute time, state) at `m` points a period over `periods` periods, the start included.
fn dense_samples(sim: &mut Simulation, periods: usize, m: usize) -> Vec<State> {
    let mut out = vec![*sim.state()];
    out.extend(
        sim.sample(periods, m, &CancelToken::new(), |_, s| *s)
            .unwrap(),
    );
    out
}

/// The contact fraction, the number of contact intervals and the deepest penetration agree
/// with a dense resampling of the same periods (r − 1's sign on 20 000 points a period), within
/// its resolution.
#[test]
fn contact_statistics_agree_with_a_dense_resampling_of_the_orbit() {
    let m = 20_000;
    for omega in [3.6, 4.5, 5.5, 2.5] {
        let params = Params::PAPER.with_omega(omega);
        let sim = settled(&params, 300);
        let periods = 3;
        let stats = contact_over(&mut sim.clone(), periods, &CancelToken::new()).unwrap();
        let samples = dense_samples(&mut sim.clone(), periods, m);
        let depth: Vec<f64> = samples.iter().map(|s| s[0].hypot(s[1]) - 1.0).collect();
        let inside = depth[1..].iter().filter(|&&d| d > 0.0).count();
        let fraction = inside as f64 / (periods * m) as f64;
        let entries = depth
            .windows(2)
            .filter(|w| w[0] <= 0.0 && w[1] > 0.0)
            .count();
        let deepest = depth.iter().fold(0.0f64, |a, &d| a.max(d));
        let intervals = stats.impacts.max(1) as f64;
        assert!(
            (stats.contact_fraction - fraction).abs() <= 2.0 * intervals / (periods * m) as f64,
            "ω = {omega}: fraction {} against {fraction}",
            stats.contact_fraction
        );
        assert_eq!(stats.impacts as usize, entries, "ω = {omega}");
        // The meter finds the maximum itself; the samples lie at most one sample's motion
        // below it.
        assert!(
            stats.max_penetration >= deepest - 1e-12
                && stats.max_penetration - deepest < 1e-6 * (1.0 + deepest),
            "ω = {omega}: deepest {} against {deepest}",
            stats.max_penetration
        );
        let peak = params.omega_s * stats.max_penetration.powf(params.gamma);
        assert!((stats.peak_force - peak).abs() <= 1e-12 * peak.max(1.0));
        assert!(stats.mean_force <= stats.peak_force && stats.mean_force >= 0.0);
    }
}

/// The paper's low speed: gravity presses the rotor into the stator all period; it rests
/// there, without going round.
#[test]
fn at_the_papers_low_speed_the_rotor_rests_in_contact_all_the_time() {
    let params = Params::PAPER.with_omega(2.5);
    let mut sim = settled(&params, 300);
    let stats = contact_over(&mut sim, 5, &CancelToken::new()).unwrap();
    assert_eq!(stats.contact_fraction, 1.0);
    assert_eq!(stats.impacts, 0);
    assert_eq!(stats.regime, RubRegime::RestingContact);
    assert!(stats.whirl_revolutions_per_period.abs() < 0.1);
}

/// Mechanical energy E = ½|v|² + ½|q|² + g′y + ω_s (r − 1)^{γ+1}/(γ + 1) (r > 1) changes by
/// the unbalance's input less the viscous and friction losses:
/// ΔE = ∫ uω² (cos ωt ẋ + sin ωt ẏ) dt − ∫ 2ζ|v|² dt − ∫ μ f_r r θ̇ dt.
/// The first two integrals by the trapezoidal rule on 40 000 points a period, independent of
/// the meter; the friction term from the meter.
#[test]
fn the_friction_energy_closes_the_energy_balance() {
    let m = 40_000;
    for omega in [3.6, 4.5, 5.5, 2.5] {
        let params = Params::PAPER.with_omega(omega);
        let sim = settled(&params, 300);
        let periods = 2;
        let stats = contact_over(&mut sim.clone(), periods, &CancelToken::new()).unwrap();
        let samples = dense_samples(&mut sim.clone(), periods, m);
        let dt = params.period() / m as f64;
        let forcing = params.u * omega * omega;
        let power = |j: usize, s: &State| {
            let t = j as f64 * dt;
            let input = forcing * ((omega * t).cos() * s[2] + (omega * t).sin() * s[3]);
            input - 2.0 * params.zeta * (s[2] * s[2] + s[3] * s[3])
        };
        let n = samples.len() - 1;
        let mut net = 0.0;
        for j in 0..n {
            net += 0.5 * dt * (power(j, &samples[j]) + power(j + 1, &samples[j + 1]));
        }
        let energy = |s: &State| {
            let r = s[0].hypot(s[1]);
            let contact = if r > 1.0 {
                params.omega_s * (r - 1.0).powf(params.gamma + 1.0) / (params.gamma + 1.0)
            } else {
                0.0
            };
            0.5 * (s[2] * s[2] + s[3] * s[3] + s[0] * s[0] + s[1] * s[1])
                + params.g * s[1]
                + contact
        };
        let change = energy(&samples[n]) - energy(&samples[0]);
        let friction = stats.friction_energy * stats.periods;
        let scale = net.abs().max(friction.abs()).max(1e-3);
        assert!(
            (net - friction - change).abs() < 1e-5 * scale,
            "ω = {omega}: input − viscous {net}, friction {friction}, ΔE {change}"
        );
    }
}

/// The kept contact intervals are the measured contact: their lengths add up to the contact
/// time, they are disjoint and in order, and there is one per entry (plus one where the window
/// starts in contact).
#[test]
fn the_kept_intervals_add_up_to_the_contact_time() {
    for omega in [2.5, 3.6, 4.5, 5.5] {
        let params = Params::PAPER.with_omega(omega);
        let mut sim = settled(&params, 300);
        let mut meter = ContactMeter::new(&params).keeping_intervals();
        for _ in 0..3 {
            sim.run_period_observed(0, &CancelToken::new(), &mut meter, |_, _| {})
                .unwrap();
        }
        let stats = meter.finish();
        let list = meter.intervals();
        let total: f64 = list.iter().map(|w| w.1 - w.0).sum();
        let span = 3.0 * params.period();
        assert!((total / span - stats.contact_fraction).abs() < 1e-12);
        assert!(list.windows(2).all(|w| w[0].1 < w[1].0));
        assert!(
            list.len() as u64 == stats.impacts || list.len() as u64 == stats.impacts + 1,
            "ω = {omega}: {} intervals, {} entries",
            list.len(),
            stats.impacts
        );
    }
}

/// Dry whip: on the default basin slice at ω = 2.5 a corner (r ≈ 1.84 at rest) is thrown into a
/// backward whirl deep inside the stator, driven by the fixed-sign friction: full annular rub,
/// backward, friction doing work on the rotor (negative dissipation), more than one backward
/// turn a period.
#[test]
fn a_deep_start_at_low_speed_ends_in_backward_full_annular_rub() {
    let params = Params::PAPER.with_omega(2.5);
    let mut sim = Simulation::new(
        &params,
        &IntegratorSettings::default(),
        [1.3, 1.3, 0.0, 0.0],
    );
    sim.run_periods(200, &CancelToken::new()).unwrap();
    let stats = contact_over(&mut sim, 3, &CancelToken::new()).unwrap();
    assert_eq!(stats.regime, RubRegime::FullAnnularRub, "{stats:?}");
    assert_eq!(stats.whirl, Whirl::Backward, "{stats:?}");
    assert!(stats.whirl_revolutions_per_period < -1.0, "{stats:?}");
    assert!(stats.friction_energy < 0.0, "{stats:?}");
    assert!(stats.max_penetration > 10.0, "{stats:?}");
}

/// The whole orbit's directivity of a tiny orbit far from the stator's centre equals a dense
/// resampling's ⟨Im(w̄ ż)⟩ / √(⟨|w|²⟩⟨|ż|²⟩) (w = z − z̄): it is measured about the orbit, not
/// rounded away from afar. A rotor that does not move has no direction at all.
#[test]
fn a_tiny_orbit_keeps_its_directivity_and_a_still_rotor_has_none() {
    let m = 4_000;
    for u in [1e-6, 1e-3] {
        let params = Params {
            u,
            ..Params::PAPER.with_omega(3.6)
        };
        let sim = settled(&params, 300);
        let stats = contact_over(&mut sim.clone(), 4, &CancelToken::new()).unwrap();
        let samples = dense_samples(&mut sim.clone(), 4, m);
        let s = &samples[1..];
        let n = s.len() as f64;
        let (cx, cy) = (
            s.iter().map(|p| p[0]).sum::<f64>() / n,
            s.iter().map(|p| p[1]).sum::<f64>() / n,
        );
        let mean = |f: &dyn Fn(&State) -> f64| s.iter().map(f).sum::<f64>() / n;
        let momentum = mean(&|p| (p[0] - cx) * p[3] - (p[1] - cy) * p[2]);
        let spread = mean(&|p| (p[0] - cx).powi(2) + (p[1] - cy).powi(2));
        let speed = mean(&|p| p[2] * p[2] + p[3] * p[3]);
        let dense = momentum / (spread * speed).sqrt();
        let d = stats.orbit_directivity.unwrap();
        assert!((d - dense).abs() < 2e-3, "u = {u}: {d} against {dense}");
    }
    let still = Params {
        u: 0.0,
        ..Params::PAPER.with_omega(3.6)
    };
    let mut sim = settled(&still, 300);
    let stats = contact_over(&mut sim, 3, &CancelToken::new()).unwrap();
    // Its transient's last trace (1e-10 after 300 periods) has no sense: no 1× direction, and
    // no ±1 from rounding either.
    assert_eq!(stats.directivity_1x, None, "{stats:?}");
    assert!(
        stats.orbit_directivity.is_none_or(|d| d.abs() < 1e-3),
        "{stats:?}"
    );
    assert_eq!(stats.whirl, Whirl::Mixed);
}

/// A window of whole periods counts them exactly (not the sum of its steps' rounding).
#[test]
fn the_window_is_a_whole_number_of_periods() {
    let params = Params::PAPER.with_omega(3.6);
    let mut sim = settled(&params, 100);
    let stats = contact_over(&mut sim, 24, &CancelToken::new()).unwrap();
    assert_eq!(stats.periods, 24.0);
    assert_eq!(stats.impacts_per_period, stats.impacts as f64 / 24.0);
}
