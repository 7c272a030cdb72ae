//! Tests of the shooting method: P^k, its monodromy and sensitivity, Newton and Floquet.

use super::*;
use crate::model::{DIM, Params, Rotor, State};
use crate::orbit::{OrbitError, OrbitSettings, Param};
use crate::simulate::{CancelToken, Simulation};

/// Asked for period 2 at ω = 3.6, where the motion is period 1 (the paper's Fig. 3a), Newton
/// converges to the period-1 orbit gone round twice: that is said, not reported as a
/// period-2 orbit; period 1 there is its least period.
#[test]
fn a_requested_period_that_is_a_multiple_of_the_true_one_is_refused() {
    let p = Params::PAPER.with_omega(3.6);
    let s = OrbitSettings::default();
    let c = CancelToken::new();
    let start = crate::model::Rotor::initial_state();
    match find_orbit(&p, &start, Some(2), 300, &s, &c) {
        Err(OrbitError::Input(m)) => assert!(m.contains("period-1 orbit gone round 2"), "{m}"),
        other => panic!("expected a refusal, got {other:?}"),
    }
    let one = find_orbit(&p, &start, Some(1), 300, &s, &c).unwrap();
    assert_eq!(shorter_period(&one.points, 1e-6), None);
}

/// The unstable period-1 orbit is found from every point of the motion around it: past its
/// doubling (ω = 4.7, a stable period-2 orbit) and in the chaos after the cascade (ω = 5.2).
/// Newton from the settled state alone misses from half of these points (its basin is small
/// in the unstable direction); the centroids of the visits and the later visits reach it.
#[test]
fn an_unstable_orbit_is_found_from_every_point_of_the_motion_around_it() {
    let s = OrbitSettings::default();
    let c = CancelToken::new();
    for omega in [4.7, 5.2] {
        let p = Params::PAPER.with_omega(omega);
        let integ = crate::simulate::IntegratorSettings::default();
        let mut sim = Simulation::new(&p, &integ, Rotor::initial_state());
        sim.run_periods(300, &c).unwrap();
        let mut found: Vec<State> = Vec::new();
        for _ in 0..4 {
            let fp = find_orbit(&p, sim.state(), Some(1), 0, &s, &c)
                .unwrap_or_else(|e| panic!("ω = {omega}: {e}"));
            assert!(!fp.stable(), "ω = {omega}: period 1 is unstable there");
            found.push(fp.state());
            sim.run_periods(1, &c).unwrap();
        }
        assert!(
            found.iter().all(|x| max_norm_diff(x, &found[0]) < 1e-7),
            "ω = {omega}: one orbit from every start: {found:?}"
        );
    }
}

#[test]
fn the_monodromy_of_the_free_rotor_is_the_damped_oscillator_s() {
    // ω_s = 0: ẍ + 2ζẋ + x = forcing, linear with constant coefficients; the monodromy over T
    // is exp(A T) with A = [[0, 1], [−1, −2ζ]] on each of x and y.
    let p = Params {
        omega_s: 0.0,
        ..Params::PAPER
    };
    let s = OrbitSettings::with_tolerance(1e-12);
    let map = period_map(&p, &[0.3, -0.2, 0.1, 0.0], 1, true, &s, &CancelToken::new()).unwrap();
    let m = map.monodromy.unwrap();
    let t = p.period();
    let (z, w) = (p.zeta, (1.0 - p.zeta * p.zeta).sqrt());
    let e = (-z * t).exp();
    let (c, sn) = ((w * t).cos(), (w * t).sin());
    // exp(A t) for the underdamped oscillator.
    let m11 = e * (c + z / w * sn);
    let m12 = e * sn / w;
    let m21 = -e * sn / w;
    let m22 = e * (c - z / w * sn);
    for (i, j, want) in [(0, 0, m11), (0, 2, m12), (2, 0, m21), (2, 2, m22)] {
        assert!(
            (m[i][j] - want).abs() < 1e-9,
            "M[{i}][{j}] {} vs {want}",
            m[i][j]
        );
        assert!((m[i + 1][j + 1] - want).abs() < 1e-9);
    }
    assert!(m[0][1].abs() < 1e-12 && m[1][0].abs() < 1e-12);
}

/// ∂P^k/∂q from the variational equations against central differences, for every parameter,
/// on the paper's period-1 orbit at ω = 3.6 (in contact for part of each period) taken
/// round twice: the elapsed-time term of ∂f/∂ω matters from the second period on.
#[test]
fn parameter_sensitivity_matches_central_differences() {
    let params = Params::PAPER.with_omega(3.6);
    let s = OrbitSettings::default();
    let cancel = CancelToken::new();
    let fp = find_orbit(&params, &Rotor::initial_state(), Some(1), 300, &s, &cancel).unwrap();
    assert!(fp.max_r > 1.0, "the orbit touches the stator");
    let x = fp.state();
    let fine = OrbitSettings::with_tolerance(1e-12);
    for param in Param::ALL {
        for k in [1, 2] {
            let (map, dpdq) =
                period_map_with_sensitivity(&params, &x, k, param, &s, &cancel).unwrap();
            let fd = sensitivity_by_differences(&params, &x, k, param, &fine, &cancel).unwrap();
            let size = fd.iter().fold(1e-3f64, |m, v| m.max(v.abs()));
            let err = max_norm_diff(&dpdq, &fd);
            assert!(
                err < 1e-5 * size,
                "{param}, k = {k}: {dpdq:?} vs differences {fd:?}"
            );
            let plain = period_map(&params, &x, k, true, &s, &cancel).unwrap();
            let (m1, m2) = (map.monodromy.unwrap(), plain.monodromy.unwrap());
            for i in 0..DIM {
                // The two integrations take different steps: they agree to the
                // monodromy's own accuracy next to the contact surface.
                let d = max_norm_diff(&m1[i], &m2[i]);
                let size = m2[i].iter().fold(1.0f64, |m, v| m.max(v.abs()));
                assert!(d < 1e-5 * size, "{param}: DP^{k} row {i} differs by {d:e}");
            }
            assert!(max_norm_diff(&map.end(), &plain.end()) < 1e-9);
        }
    }
}

#[test]
fn real_eigenvector_is_an_eigenvector() {
    let m: Matrix = [
        [2.0, 1.0, 0.0, 0.0],
        [0.0, -1.0, 0.0, 0.0],
        [0.0, 0.0, 0.5, 0.0],
        [1.0, 0.0, 0.0, 0.1],
    ];
    let mu = floquet_multipliers(&m);
    assert!((mu[0][0] - 2.0).abs() < 1e-12 && (mu[1][0] + 1.0).abs() < 1e-12);
    let v = real_eigenvector(&m, -1.0);
    for i in 0..4 {
        let mv: f64 = (0..4).map(|j| m[i][j] * v[j]).sum();
        assert!((mv + v[i]).abs() < 1e-12);
    }
}
