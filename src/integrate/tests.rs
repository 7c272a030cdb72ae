//! Tests of the steppers on small systems with known solutions and soft contacts.

use super::controller::Controller;
use super::*;
use crate::model::System;

/// Harmonic oscillator ẍ = −x.
struct Harmonic;
impl System<2> for Harmonic {
    fn rhs(&self, _t: f64, y: &[f64; 2], dy: &mut [f64; 2]) {
        dy[0] = y[1];
        dy[1] = -y[0];
    }
}

#[test]
fn dopri5_meets_tolerance_on_harmonic_oscillator() {
    for tol in [1e-6, 1e-9, 1e-12] {
        let mut s = Dopri5::new(0.0, [1.0, 0.0], tol, tol);
        let t_end = 20.0;
        while s.t() < t_end {
            s.step(&Harmonic, t_end).unwrap();
        }
        let err = (s.y()[0] - t_end.cos()).abs() + (s.y()[1] + t_end.sin()).abs();
        println!("tol {tol:e}: error {err:.3e}, {:?}", s.stats());
        assert!(err < 200.0 * tol, "tol {tol}: err {err}");
        assert_eq!(s.t(), t_end);
    }
}

#[test]
fn dopri5_dense_output_is_accurate_inside_steps() {
    let mut s = Dopri5::new(0.0, [1.0, 0.0], 1e-10, 1e-10);
    let mut worst = 0.0f64;
    let mut out = [0.0; 2];
    while s.t() < 10.0 {
        s.step(&Harmonic, 10.0).unwrap();
        for j in 1..10 {
            let t = s.t_prev() + (s.t() - s.t_prev()) * j as f64 / 10.0;
            s.dense(t, &mut out);
            worst = worst.max((out[0] - t.cos()).abs());
        }
    }
    println!("dense-output max error {worst:.3e}");
    assert!(worst < 1e-8);
}

#[test]
fn a_step_to_a_limit_within_the_resolution_of_t_lands_on_it() {
    let mut s = Dopri5::new(1.0, [1.0, 0.0], 1e-8, 1e-8);
    let limit = 1.0 + 4e-16;
    s.step(&Harmonic, limit).unwrap();
    assert_eq!(s.t(), limit, "no endless loop of empty steps");
}

#[test]
fn rk4_has_fourth_order() {
    let err = |n: usize| {
        let mut s = Rk4::new(0.0, [1.0, 0.0], 10.0 / n as f64);
        while s.t < 10.0 {
            s.step(&Harmonic, 10.0).unwrap();
        }
        (s.y[0] - 10f64.cos()).abs()
    };
    let (e1, e2) = (err(200), err(400));
    let order = (e1 / e2).log2();
    println!("RK4 errors {e1:.3e} {e2:.3e}, order {order:.3}");
    assert!((order - 4.0).abs() < 0.1);
}

/// A ball dropped on a soft floor: ẍ = −1 + k·(−x)^γ for x < 0, a 1-D caricature of the contact.
/// Its energy E = ẋ²/2 + x + k (−x)^{γ+1}/(γ+1) is conserved.
struct SoftFloor {
    k: f64,
    gamma: f64,
    locate_events: bool,
}
impl System<2> for SoftFloor {
    fn rhs(&self, _t: f64, y: &[f64; 2], dy: &mut [f64; 2]) {
        dy[0] = y[1];
        dy[1] = -1.0
            + if y[0] < 0.0 {
                self.k * (-y[0]).powf(self.gamma)
            } else {
                0.0
            };
    }
    fn switching(&self, y: &[f64; 2]) -> Option<f64> {
        self.locate_events.then_some(-y[0])
    }
}
impl SoftFloor {
    fn energy(&self, y: &[f64; 2]) -> f64 {
        let wall = if y[0] < 0.0 {
            self.k * (-y[0]).powf(self.gamma + 1.0) / (self.gamma + 1.0)
        } else {
            0.0
        };
        0.5 * y[1] * y[1] + y[0] + wall
    }
    /// Energy drift after 30 time units (about ten bounces) from rest at height 1.
    fn drift(&self, tol: f64) -> (f64, Stats) {
        let mut s = Dopri5::new(0.0, [1.0, 0.0], tol, 1e-2 * tol);
        while s.t() < 30.0 {
            s.step(self, 30.0).unwrap();
        }
        ((self.energy(s.y()) - 1.0).abs(), s.stats())
    }
}

#[test]
fn dopri5_ends_steps_on_the_switching_surface() {
    // Dropped from height 1, the ball reaches the floor at t = √2 exactly.
    let sys = SoftFloor {
        k: 100.0,
        gamma: 0.75,
        locate_events: true,
    };
    let mut s = Dopri5::new(0.0, [1.0, 0.0], 1e-10, 1e-12);
    let (mut t_before, mut x_before) = (0.0, 1.0);
    while s.stats().events == 0 {
        (t_before, x_before) = (s.t(), s.y()[0]);
        s.step(&sys, 10.0).unwrap();
    }
    // The surface is at the end of the step that reported the event, or (when the previous
    // step stopped within the resolution of t before it) at its start.
    let (t, x) = if s.y()[0].abs() < x_before.abs() {
        (s.t(), s.y()[0])
    } else {
        (t_before, x_before)
    };
    println!("first event at t = {t:.15}, x = {x:e}");
    assert!((t - 2f64.sqrt()).abs() < 1e-10);
    assert!(x.abs() < 1e-10);
}

#[test]
fn step_says_whether_it_ended_on_the_surface_at_the_limit_or_inside() {
    let sys = SoftFloor {
        k: 100.0,
        gamma: 0.75,
        locate_events: true,
    };
    let mut s = Dopri5::new(0.0, [1.0, 0.0], 1e-9, 1e-11);
    let mut on_surface = 0;
    loop {
        match s.step(&sys, 30.0).unwrap() {
            StepOutcome::OnSurface => {
                on_surface += 1;
                assert!(s.y()[0].abs() < 1e-9, "x = {:e} at t = {}", s.y()[0], s.t());
            }
            StepOutcome::Interior => assert!(s.t() < 30.0),
            StepOutcome::AtLimit => {
                assert_eq!(s.t(), 30.0);
                break;
            }
        }
    }
    // About ten bounces, two crossings each; a graze at a step's start is not an end.
    assert!(on_surface >= 18, "{on_surface} steps ended on the floor");
    assert!(on_surface as u64 <= s.stats().events);
    let mut rk4 = Rk4::new(0.0, [1.0, 0.0], 0.3);
    assert_eq!(rk4.step(&Harmonic, 1.0), Ok(StepOutcome::Interior));
    while rk4.step(&Harmonic, 1.0) != Ok(StepOutcome::AtLimit) {}
    assert_eq!(rk4.t, 1.0);
}

#[test]
fn event_location_beats_plain_error_control_on_a_soft_contact() {
    for tol in [1e-8, 1e-10] {
        let with = SoftFloor {
            k: 100.0,
            gamma: 0.75,
            locate_events: true,
        };
        let without = SoftFloor {
            locate_events: false,
            ..with
        };
        let ((dw, sw), (dn, sn)) = (with.drift(tol), without.drift(tol));
        println!("tol {tol:e}: drift with events {dw:.3e} ({sw:?}), without {dn:.3e} ({sn:?})");
        // Free flight of 2√2 between contacts: about ten bounces, two crossings each.
        assert!(sw.events >= 18, "{} events", sw.events);
        assert!(dw < 50.0 * tol, "drift {dw} at tol {tol}");
        assert!(dw * 20.0 < dn, "events must pay: {dw} vs {dn}");
        assert!(sw.rhs_evals < sn.rhs_evals * 3 / 2, "at a modest price");
    }
}

/// [`SoftFloor`] with its layer clock ρ = (−x)^(1/q) (see [`Layer`]): on it the floor's force
/// is kρ^(qγ), a polynomial in ρ for qγ an integer.
struct ClockedFloor {
    floor: SoftFloor,
    q: f64,
}
impl System<2> for ClockedFloor {
    fn rhs(&self, t: f64, y: &[f64; 2], dy: &mut [f64; 2]) {
        self.floor.rhs(t, y, dy);
    }
    fn switching(&self, y: &[f64; 2]) -> Option<f64> {
        self.floor.switching(y)
    }
    fn switching_rate(&self, _y: &[f64; 2], dy: &[f64; 2]) -> Option<f64> {
        Some(-dy[0])
    }
    fn layer_exponent(&self) -> Option<f64> {
        Some(self.q)
    }
    fn layer_rhs(&self, _t: f64, y: &[f64; 2], rho: f64, dy: &mut [f64; 2]) -> Option<f64> {
        let rate = -y[1];
        if rate == 0.0 || !rate.is_finite() {
            return None;
        }
        let tau = self.q * rho.powf(self.q - 1.0) / rate;
        dy[0] = tau * y[1];
        dy[1] = tau * (-1.0 + self.floor.k * rho.powf(self.q * self.floor.gamma));
        Some(tau)
    }
    fn layer_coordinates(&self, y: &[f64; 2], dy: &[f64; 2]) -> Option<[f64; 3]> {
        Some([-y[0], -y[1], -dy[1]])
    }
    fn to_free_side(&self, y: &mut [f64; 2]) {
        y[0] = 0.0;
    }
}

/// Energy drift after 30 time units from rest at height 1, and the work, with the layer
/// clock or (`clock` false) stepping in t with event location only.
fn clocked_drift(sys: &ClockedFloor, tol: f64, clock: bool) -> (f64, Stats) {
    let mut s = Dopri5::new(0.0, [1.0, 0.0], tol, 1e-2 * tol);
    if !clock {
        s = s.without_layer_clock();
    }
    while s.t() < 30.0 {
        s.step(sys, 30.0).unwrap();
    }
    ((sys.floor.energy(s.y()) - 1.0).abs(), s.stats())
}

/// The layer clock crosses each boundary layer of the soft contact (force ∝ depth^(3/4),
/// singular stiffness at the floor) in a few full-order steps and lands on the floor exactly
/// coming out (to rounding: no event is counted twice): the energy is conserved to the
/// tolerance, with at least a fifth less work than steps in t, which grade their steps
/// towards the floor on both sides of every contact (this contact is long, and its inside
/// takes the same steps either way).
#[test]
fn the_layer_clock_crosses_the_contact_layers_in_few_steps() {
    let sys = ClockedFloor {
        floor: SoftFloor {
            k: 100.0,
            gamma: 0.75,
            locate_events: true,
        },
        q: 4.0,
    };
    for tol in [1e-8, 1e-10] {
        let ((dc, sc), (dt, st)) = (
            clocked_drift(&sys, tol, true),
            clocked_drift(&sys, tol, false),
        );
        println!("tol {tol:e}: drift on the clock {dc:.3e} ({sc:?}), in t {dt:.3e} ({st:?})");
        assert!(sc.events >= 18 && sc.events == st.events, "{sc:?} {st:?}");
        assert!(dc < 50.0 * tol, "drift {dc} at tol {tol}");
        assert!(
            5 * sc.rhs_evals < 4 * st.rhs_evals,
            "the clock must pay: {sc:?} vs {st:?}"
        );
    }
}

/// On the rotor (the paper's ω = 3.6, whose period starts in contact): one period stepped on
/// the layer clock gives the state, and the dense output in between, that steps in t give at
/// a tolerance 10⁴ times tighter, as closely as steps in t at the same tolerance do (within
/// 3×); at the tight tolerance the two agree to its level.
#[test]
fn the_layer_clock_gives_the_rotor_s_motion_and_its_dense_output() {
    use crate::model::{Params, Rotor};
    use crate::simulate::{CancelToken, IntegratorSettings, Simulation};
    let p = Params::PAPER.with_omega(3.6);
    let mut sim = Simulation::new(&p, &IntegratorSettings::default(), Rotor::initial_state());
    sim.run_periods(300, &CancelToken::new()).unwrap();
    let x0 = *sim.state();
    assert!(x0[0].hypot(x0[1]) > 1.0, "the period starts in contact");
    let rotor = Rotor::new(&p);
    let period = p.period();
    // The state at 16 times of the period (from the dense output) and at its end.
    let run = |tol: f64, clock: bool| -> (Vec<[f64; 4]>, Stats) {
        let mut s = Dopri5::new(0.0, x0, tol, tol);
        if !clock {
            s = s.without_layer_clock();
        }
        let mut out = Vec::new();
        let mut next = 1;
        while s.t() < period {
            s.step(&rotor, period).unwrap();
            while next < 16 && period * next as f64 / 16.0 <= s.t() {
                let mut y = [0.0; 4];
                s.dense(period * next as f64 / 16.0, &mut y);
                out.push(y);
                next += 1;
            }
        }
        out.push(*s.y());
        (out, s.stats())
    };
    let worst = |a: &[[f64; 4]], b: &[[f64; 4]]| {
        a.iter()
            .zip(b)
            .flat_map(|(u, v)| u.iter().zip(v).map(|(x, y)| (x - y).abs()))
            .fold(0.0f64, f64::max)
    };
    let (reference, _) = run(1e-12, false);
    let (fine, _) = run(1e-12, true);
    let (coarse, sc) = run(1e-8, true);
    let (coarse_t, st) = run(1e-8, false);
    println!(
        "clock at 1e-12 {:.1e}, at 1e-8 {:.1e} ({sc:?}); t at 1e-8 {:.1e} ({st:?})",
        worst(&fine, &reference),
        worst(&coarse, &reference),
        worst(&coarse_t, &reference)
    );
    assert_eq!(reference.len(), 16);
    assert!(worst(&fine, &reference) < 1e-10);
    assert!(worst(&coarse, &reference) < 3.0 * worst(&coarse_t, &reference).max(1e-8));
    assert!(
        sc.events == 2 && st.events == 2,
        "one contact: {sc:?} {st:?}"
    );
}

#[test]
fn first_crossing_finds_the_roots_of_polynomials() {
    // (s(θ), side at the start, the first root): linear, the first of two roots, a cubic
    // from below the surface, a quadratic with its root between the last two samples.
    type Polynomial<'a> = &'a dyn Fn(f64) -> f64;
    let cases: [(Polynomial, bool, f64); 4] = [
        (&|t| 0.3 - t, true, 0.3),
        (&|t| (t - 0.2) * (t - 0.6), true, 0.2),
        (&|t| t * t * t - 0.1, false, 0.1f64.cbrt()),
        (&|t| 1.0 - 1.6 * t * t, true, 1.0 / 1.6f64.sqrt()),
    ];
    for (s, positive, root) in cases {
        let evals = std::cell::Cell::new(0);
        let counted = |t: f64| {
            evals.set(evals.get() + 1);
            s(t)
        };
        let theta = first_crossing(counted, s(0.0), positive, 1e-15).unwrap();
        println!("root {root}: θ = {theta}, {} evaluations", evals.get());
        assert!((theta - root).abs() < 1e-14, "{theta} vs {root}");
        // Reported from the far side: s(θ) has left the starting side.
        assert!((s(theta) > 0.0) != positive || s(theta) == 0.0);
        // Illinois converges superlinearly: far fewer evaluations than bisection's ~50.
        assert!(evals.get() <= 16, "{} evaluations", evals.get());
    }
}

#[test]
fn first_crossing_reports_grazes_and_misses() {
    // No sample on the other side: no crossing, including a brief excursion between samples.
    assert_eq!(first_crossing(|t| 1.0 + t, 1.0, true, 1e-12), None);
    let brief = |t: f64| (t - 0.3) * (t - 0.4);
    assert_eq!(first_crossing(brief, brief(0.0), true, 1e-12), None);
    // Starting on the surface and leaving it to the other side at once: a graze at θ = 0.
    assert_eq!(first_crossing(|t| -t, 0.0, true, 1e-12), Some(0.0));
    // Landing on the surface exactly is the crossing, from either side (regula falsi lands
    // on the root of a linear s at once; the far end of the bracket is 0.25).
    assert_eq!(
        first_crossing(|t| t - 0.125, -0.125, false, 1e-3),
        Some(0.125)
    );
    assert_eq!(
        first_crossing(|t| 0.125 - t, 0.125, true, 1e-3),
        Some(0.125)
    );
    // A sample exactly on the surface (θ = ¼) is the crossing, not a graze at θ = 0.
    assert_eq!(first_crossing(|t| t - 0.25, -0.25, false, 1e-3), Some(0.25));
    // The tolerance bounds the bracket: the reported θ is at most tol past the root.
    let theta = first_crossing(|t| 0.55 - t, 0.55, true, 1e-3).unwrap();
    assert!((0.55..0.55 + 1e-3).contains(&theta), "{theta}");
}

#[test]
fn controller_grows_after_small_errors_and_shrinks_after_large_ones() {
    let mut c = Controller::new();
    // A tiny error asks for a huge step: the growth is clamped to a factor 10.
    let grown = c.accept(1e-12, 1.0);
    assert_eq!(grown, 10.0, "at most ten times larger");
    let h = c.reject(1e6, 1.0);
    assert_eq!(h, 0.2, "at most five times smaller");
    // Right after a rejection the step may not grow.
    assert!(c.accept(1e-8, 0.5) <= 0.5);
    // The PI formula in between: h_new = h · 0.9 · err^(−0.17) · err_old^(0.04).
    let mut c = Controller::new();
    c.accept(0.5, 1.0);
    let h_new = c.accept(0.3, 1.0);
    let expect = 0.9 * 0.3f64.powf(-0.17) * 0.5f64.powf(0.04);
    assert!((h_new / expect - 1.0).abs() < 1e-3, "{h_new} vs {expect}");
}

#[test]
fn divergence_is_reported_not_drawn() {
    struct Blowup;
    impl System<1> for Blowup {
        fn rhs(&self, _t: f64, y: &[f64; 1], dy: &mut [f64; 1]) {
            dy[0] = y[0] * y[0];
        }
    }
    let mut s = Dopri5::new(0.0, [1.0], 1e-8, 1e-8);
    let r = (0..100_000).try_for_each(|_| s.step(&Blowup, 2.0).map(drop));
    assert!(r.is_err(), "ẏ = y² from 1 blows up at t = 1");
    assert!(s.t() < 1.0 + 1e-6);
}
