//! Periodic orbits: analytic cases, cross-checks of the monodromy, agreement with the Lyapunov
//! exponent, convergence of the located period doubling, and bad input.

use nalgebra::Matrix4;
use rubscope::analysis::lyapunov::{LyapunovSettings, largest_lyapunov};
use rubscope::model::{Params, Rotor};
use rubscope::orbit::continuation::BifurcationKind;
use rubscope::orbit::shoot::{monodromy_by_differences, period_map};
use rubscope::orbit::{
    ContinuationSettings, MAX_ORBIT_PERIOD, OrbitError, OrbitSettings, Param, continue_branch,
    find_orbit, newton_fixed_point, run_family,
};
use rubscope::simulate::{CancelToken, IntegratorSettings, Simulation};

mod common;

fn cancel() -> CancelToken {
    CancelToken::new()
}

/// g′ = 0 and an orbit inside the clearance: the rotor is the linear oscillator
/// z̈ + 2ζż + z = uω² e^{iωt} (z = x + iy), whose periodic orbit is the circle
/// z = A e^{i(ωt − φ)}, A = uω²/√((1 − ω²)² + (2ζω)²), φ = atan2(2ζω, 1 − ω²), and whose
/// multipliers over k periods are exp((−ζ ± i√(1 − ζ²))kT), each twice (x and y decouple).
#[test]
fn linear_rotor_orbit_is_the_analytic_circle_with_the_damped_oscillator_s_multipliers() {
    for (omega, k) in [(3.6, 1), (0.8, 1), (2.0, 2)] {
        let p = Params {
            g: 0.0,
            omega,
            ..Params::PAPER
        };
        let amp = p.u * omega * omega
            / ((1.0 - omega * omega).powi(2) + (2.0 * p.zeta * omega).powi(2)).sqrt();
        assert!(amp < 1.0, "the orbit must stay inside the clearance");
        let phi = (2.0 * p.zeta * omega).atan2(1.0 - omega * omega);
        let want = [
            amp * phi.cos(),
            -amp * phi.sin(),
            amp * omega * phi.sin(),
            amp * omega * phi.cos(),
        ];
        let os = OrbitSettings::with_tolerance(1e-12);
        let fp = newton_fixed_point(&p, &Rotor::initial_state(), k, &os, &cancel()).unwrap();
        for i in 0..4 {
            assert!(
                (fp.state()[i] - want[i]).abs() < 1e-8,
                "ω = {omega}: state {:?} vs {want:?}",
                fp.state()
            );
        }
        assert!((fp.max_r - amp).abs() < 1e-8 && (fp.min_r - amp).abs() < 1e-8);
        assert_eq!(fp.contact_intervals, 0);
        let t = k as f64 * p.period();
        let (re, im) = (
            (-p.zeta * t).exp() * ((1.0 - p.zeta * p.zeta).sqrt() * t).cos(),
            (-p.zeta * t).exp() * ((1.0 - p.zeta * p.zeta).sqrt() * t).sin(),
        );
        let mut expected = [[re, im], [re, im], [re, -im], [re, -im]];
        let mut got = fp.multipliers;
        let key = |a: &[f64; 2], b: &[f64; 2]| b[1].total_cmp(&a[1]).then(a[0].total_cmp(&b[0]));
        expected.sort_by(key);
        got.sort_by(key);
        println!("ω = {omega}, k = {k}: μ = {got:?}, expected {expected:?}");
        for (g, e) in got.iter().zip(&expected) {
            assert!(
                (g[0] - e[0]).abs() < 1e-8 && (g[1] - e[1]).abs() < 1e-8,
                "ω = {omega}: μ {g:?} vs {e:?}"
            );
        }
        assert!(fp.stable());
    }
}

/// The largest second difference |g(s + h) − 2g(s) + g(s − h)| of `g` over `n` points s = ih.
fn second_difference_noise<const M: usize>(n: usize, h: f64, g: impl Fn(f64) -> [f64; M]) -> f64 {
    let v: Vec<[f64; M]> = (0..n).map(|i| g(i as f64 * h)).collect();
    let mut worst = 0.0f64;
    for w in v.windows(3) {
        for ((a, b), c) in w[0].iter().zip(&w[1]).zip(&w[2]) {
            worst = worst.max((c - 2.0 * b + a).abs());
        }
    }
    worst
}

/// P and DP are smooth functions of the state along a line through the period-1 orbit at
/// ω = 3.6 (one contact per period): at steps of 1e-7 a smooth map's second differences are
/// ~1e-14·|P''|, so what they show is the integrator's noise: how its step sequence and located
/// crossings jump as the start moves. Newton and the located bifurcations see that noise. Before
/// the crossing search returned the root when it hit the surface exactly (it returned the far end
/// of its bracket), the noise was 1.3e-8 in P and 6e-5 in DP here.
#[test]
fn the_period_map_and_its_monodromy_are_smooth_in_the_state() {
    let os = OrbitSettings::default();
    let p = Params::PAPER.with_omega(3.6);
    let fp = find_orbit(&p, &Rotor::initial_state(), Some(1), 300, &os, &cancel()).unwrap();
    assert!(fp.max_r > 1.0, "in contact");
    let x = fp.state();
    let v = [0.6, -0.3, 0.5, 0.55];
    let at = |s: f64| -> [f64; 4] { std::array::from_fn(|j| x[j] + s * v[j]) };
    let p_noise = second_difference_noise(100, 1e-7, |s| {
        period_map(&p, &at(s), 1, false, &os, &cancel())
            .unwrap()
            .end()
    });
    let dp_noise = second_difference_noise(30, 1e-7, |s| {
        let m = period_map(&p, &at(s), 1, true, &os, &cancel()).unwrap();
        let m = m.monodromy.unwrap();
        std::array::from_fn::<f64, 16, _>(|i| m[i / 4][i % 4])
    });
    println!("second differences: P {p_noise:.1e}, DP {dp_noise:.1e}");
    assert!(p_noise < 1e-9, "P is noisy: {p_noise:e}");
    assert!(dp_noise < 5e-6, "DP is noisy: {dp_noise:e}");
}

fn max_diff(a: &[[f64; 4]; 4], b: &[[f64; 4]; 4]) -> f64 {
    let mut m = 0.0f64;
    for i in 0..4 {
        for j in 0..4 {
            m = m.max((a[i][j] - b[i][j]).abs());
        }
    }
    m
}

/// On the paper's parameters in contact (crossings of the surface every period), the variational
/// monodromy equals the central-difference one, and det DP^k = exp(−4ζkT) (Liouville: the trace
/// of the Jacobian is −4ζ everywhere, the contact terms only couple positions to velocities).
#[test]
fn variational_monodromy_agrees_with_central_differences_in_contact() {
    let os = OrbitSettings::with_tolerance(1e-11);
    let fine = OrbitSettings::with_tolerance(1e-13);
    for omega in [4.5, 5.0] {
        let p = Params::PAPER.with_omega(omega);
        // At ω = 5 the period-1 orbit is unstable inside a chaotic attractor, so where a
        // transient from rest ends depends on every rounding: Newton starts from the stable
        // period-1 orbit at ω = 4.5 instead (the branch is smooth in between).
        let stable = Params::PAPER.with_omega(4.5);
        let start = find_orbit(
            &stable,
            &Rotor::initial_state(),
            Some(1),
            300,
            &os,
            &cancel(),
        );
        let fp = find_orbit(&p, &start.unwrap().state(), Some(1), 0, &os, &cancel()).unwrap();
        assert!(fp.max_r > 1.0 && fp.contact_intervals == 1, "in contact");
        let map = period_map(&p, &fp.state(), 1, true, &os, &cancel()).unwrap();
        let var = map.monodromy.unwrap();
        let fd = monodromy_by_differences(&p, &fp.state(), 1, 1e-5, &fine, &cancel()).unwrap();
        let d = max_diff(&var, &fd);
        println!("ω = {omega}: |variational − differences| = {d:.2e}");
        assert!(d < 1e-6, "ω = {omega}: {d:e}");
    }
    // Permanent contact (ω = 2.5, r − 1 ≈ 1e-4) and intermittent contact: the determinant.
    for omega in [2.5, 3.6, 4.5] {
        let p = Params::PAPER.with_omega(omega);
        let fp = find_orbit(&p, &Rotor::initial_state(), Some(1), 300, &os, &cancel()).unwrap();
        let det = Matrix4::from_fn(|i, j| fp.monodromy[i][j]).determinant();
        let want = (-4.0 * p.zeta * p.period()).exp();
        println!(
            "ω = {omega}: det M / exp(−4ζT) − 1 = {:.2e}",
            det / want - 1.0
        );
        assert!(
            (det / want - 1.0).abs() < 1e-6,
            "ω = {omega}: {det} vs {want}"
        );
    }
}

/// A stronger singularity, γ = 1/2: the singular increment of a step of length h in t next to the
/// surface is O(h^(1/2)), so steps in t can meet a tolerance on Φ of only about 1e-5 above the
/// resolution of t (period_map loosened it to that, and the monodromy was good to ~1e-4). On the
/// layer clock ρ = (r − 1)^(1/4) the force is ω_s ρ² and (dt/dρ)·J ∝ ρ: the boundary layers are
/// smooth, and the monodromy is good to the tolerance.
#[test]
fn variational_monodromy_is_accurate_for_a_stronger_singularity() {
    let p = Params {
        gamma: 0.5,
        omega: 4.0,
        ..Params::PAPER
    };
    let os = OrbitSettings::with_tolerance(1e-11);
    let fp = find_orbit(&p, &Rotor::initial_state(), Some(1), 300, &os, &cancel()).unwrap();
    assert!(fp.max_r > 1.0);
    let var = fp.monodromy;
    let fd = monodromy_by_differences(
        &p,
        &fp.state(),
        1,
        1e-5,
        &OrbitSettings::with_tolerance(1e-13),
        &cancel(),
    )
    .unwrap();
    let d = max_diff(&var, &fd);
    println!("γ = 0.5: |variational − differences| = {d:.2e}");
    assert!(d < 1e-7, "{d:e}");
}

/// For a stable periodic orbit the largest Lyapunov exponent is ln|μ|max/(kT).
#[test]
fn floquet_multiplier_gives_the_lyapunov_exponent() {
    for omega in [3.6, 4.5] {
        let p = Params::PAPER.with_omega(omega);
        let os = OrbitSettings::default();
        let fp = find_orbit(&p, &Rotor::initial_state(), None, 300, &os, &cancel()).unwrap();
        assert!(fp.stable());
        let from_mu = fp.mu_max().ln() / (fp.period as f64 * p.period());
        let tight = IntegratorSettings {
            rtol: 1e-10,
            atol: 1e-10,
            ..Default::default()
        };
        let mut a = Simulation::new(&p, &tight, fp.state());
        let mut b = a.clone();
        let s = LyapunovSettings {
            transient_intervals: 20,
            intervals: 1000,
            separation: 1e-7,
        };
        let l = largest_lyapunov(&mut a, &mut b, &s, &cancel(), |_, _| {}).unwrap();
        println!(
            "ω = {omega}: ln|μ|/(kT) = {from_mu:.5}, λ = {:.5}",
            l.lambda
        );
        assert!(
            (l.lambda - from_mu).abs() < 0.02 * from_mu.abs(),
            "ω = {omega}: {from_mu} vs {}",
            l.lambda
        );
    }
}

fn first_period_doubling(tol: f64) -> f64 {
    let p = Params::PAPER;
    let os = OrbitSettings::with_tolerance(tol);
    let cs = ContinuationSettings {
        from: 4.4,
        to: 4.7,
        switch_branches: false,
        ..Default::default()
    };
    let start = find_orbit(
        &p.with_omega(4.4),
        &Rotor::initial_state(),
        Some(1),
        300,
        &os,
        &cancel(),
    )
    .unwrap();
    let (branch, bifs) =
        continue_branch(&p, &start, 4.7, &cs, &os, 0, &cancel(), &mut |_| {}).unwrap();
    assert_eq!(branch.end.reason(), "range-end", "{}", branch.end);
    let pd: Vec<_> = bifs
        .iter()
        .filter(|b| b.kind == BifurcationKind::PeriodDoubling)
        .collect();
    assert_eq!(pd.len(), 1, "{bifs:?}");
    // Stable before, unstable after.
    let before = branch.points.iter().filter(|q| q.param < pd[0].param);
    let after = branch.points.iter().filter(|q| q.param > pd[0].param);
    assert!(before.clone().all(|q| q.stable) && after.clone().all(|q| !q.stable));
    println!(
        "tol {tol:e}: first period doubling at ω = {:.10} ± {:.1e}",
        pd[0].param, pd[0].accuracy
    );
    pd[0].param
}

/// The first period doubling (near ω ≈ 4.556) converges as the tolerance tightens.
#[test]
fn first_period_doubling_converges_with_the_tolerance() {
    let (a, b) = (first_period_doubling(1e-8), first_period_doubling(1e-10));
    assert!((a - b).abs() < 1e-6, "{a} vs {b}");
    assert!((4.5..4.6).contains(&b));
}

/// The same at 1e-12 (slower).
#[test]
#[ignore]
fn first_period_doubling_at_tolerance_1e_12() {
    let (b, c) = (first_period_doubling(1e-10), first_period_doubling(1e-12));
    assert!((b - c).abs() < 1e-7, "{b} vs {c}");
}

/// The period doublings (period, parameter), in parameter order, of the family from the
/// period-1 orbit at `from` (no seeds), followed up to `max_period`.
fn cascade_doublings(from: f64, to: f64, max_period: usize) -> Vec<(usize, f64)> {
    let cs = ContinuationSettings {
        from,
        to,
        max_period,
        ..Default::default()
    };
    let fam = run_family(
        &Params::PAPER,
        &Rotor::initial_state(),
        Some(1),
        &cs,
        &OrbitSettings::default(),
        &cancel(),
        &mut |_| {},
    )
    .unwrap();
    let mut pd: Vec<(usize, f64)> = fam
        .bifurcations
        .iter()
        .filter(|b| b.kind == BifurcationKind::PeriodDoubling)
        .map(|b| (b.period, b.param))
        .collect();
    pd.sort_by(|a, b| a.1.total_cmp(&b.1));
    println!("period doublings: {pd:?}");
    pd
}

/// The cascade after ω ≈ 4.5: each doubling found by switching branches, the ratios of the
/// intervals approaching Feigenbaum's δ ≈ 4.669.
#[test]
#[ignore]
fn period_doubling_cascade_is_followed_by_branch_switching() {
    let pd = cascade_doublings(4.5, 4.9, 8);
    assert_eq!(
        pd.iter().map(|x| x.0).collect::<Vec<_>>(),
        [1, 2, 4, 8],
        "one doubling per period"
    );
    let r1 = (pd[1].1 - pd[0].1) / (pd[2].1 - pd[1].1);
    let r2 = (pd[2].1 - pd[1].1) / (pd[3].1 - pd[2].1);
    println!("ratios {r1:.3} {r2:.3}");
    assert!((3.5..7.0).contains(&r1) && (3.5..7.0).contains(&r2));
}

/// The cascade of the period-1 branch near ω = 3.2 is followed to its 16 → 32 doubling. Its
/// doublings crowd together (8 → 16 and 16 → 32 are 2.5e-4 apart): in the paper's 46-seed
/// family the period-16 orbit switched onto had a split of 9e-4 in its first point, a first
/// step of the default 5e-3 went through the vertex of the doubling onto the period-8 orbit, and
/// the branch ended there (this smaller family did not hit that; it guards the cascade).
#[test]
fn the_cascade_near_3_2_is_followed_to_period_16() {
    let pd = cascade_doublings(3.15, 3.3, 16);
    assert_eq!(
        pd.iter().map(|x| x.0).collect::<Vec<_>>(),
        [1, 2, 4, 8, 16],
        "one doubling per period"
    );
    assert!(pd.iter().all(|x| (3.19..3.24).contains(&x.1)), "{pd:?}");
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let p = Params::PAPER;
    let os = OrbitSettings::default();
    let x = Rotor::initial_state();
    for k in [0, MAX_ORBIT_PERIOD + 1] {
        let e = newton_fixed_point(&p, &x, k, &os, &cancel()).unwrap_err();
        assert!(matches!(e, OrbitError::Input(_)) && e.to_string().contains("period"));
    }
    let e = newton_fixed_point(&p, &[f64::NAN, 0.0, 0.0, 0.0], 1, &os, &cancel()).unwrap_err();
    assert!(e.to_string().contains("finite"), "{e}");
    let e = find_orbit(&p, &[f64::INFINITY; 4], None, 10, &os, &cancel()).unwrap_err();
    assert!(e.to_string().contains("finite"), "{e}");
    let cs = ContinuationSettings {
        from: 4.0,
        to: 4.0,
        ..Default::default()
    };
    assert!(cs.validate(&p).unwrap_err().to_string().contains("empty"));
    let cs = ContinuationSettings {
        param: Param::Gamma,
        from: -1.0,
        to: 1.0,
        ..Default::default()
    };
    assert!(cs.validate(&p).unwrap_err().to_string().contains("gamma"));
    assert!("nu".parse::<Param>().is_err());
    let c = CancelToken::new();
    c.cancel();
    assert_eq!(
        newton_fixed_point(&p, &x, 1, &os, &c).unwrap_err(),
        OrbitError::Cancelled
    );
}

/// Continuation in another parameter (μ): the branch passes through and ends at the range end
/// with the orbit at every point a fixed point.
#[test]
fn continuation_in_friction_reaches_the_range_end() {
    let p = Params::PAPER.with_omega(3.6);
    let os = OrbitSettings::default();
    let start = find_orbit(&p, &Rotor::initial_state(), Some(1), 300, &os, &cancel()).unwrap();
    let cs = ContinuationSettings {
        param: Param::Mu,
        from: 0.2,
        to: 0.3,
        ..Default::default()
    };
    let (branch, _) =
        continue_branch(&p, &start, 0.3, &cs, &os, 0, &cancel(), &mut |_| {}).unwrap();
    assert_eq!(branch.end.reason(), "range-end", "{}", branch.end);
    let last = branch.points.last().unwrap();
    assert!((last.param - 0.3).abs() < 1e-6, "{}", last.param);
    let q = Param::Mu.with(&p, last.param);
    let map = period_map(&q, &last.state, 1, false, &os, &cancel()).unwrap();
    let res = (0..4).fold(0.0f64, |m, i| m.max((map.end()[i] - last.state[i]).abs()));
    assert!(res < 1e-7, "{res}");
}

/// The command line, through the built binary.
mod cli {
    use super::common;

    fn rubscope(args: &[&str]) -> (i32, String, String) {
        let out = common::binary().args(args).output().expect("run rubscope");
        (
            out.status.code().unwrap_or(-1),
            String::from_utf8_lossy(&out.stdout).into_owned(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    }

    #[test]
    fn continue_rejects_bad_input_with_one_line() {
        for (args, needle) in [
            (&["continue", "--period", "0"][..], "--period"),
            (&["continue", "--period", "65"][..], "1..=64"),
            (
                &["continue", "--param", "nu", "--from", "1", "--to", "2"][..],
                "--param",
            ),
            (&["continue", "--from", "4", "--to", "4"][..], "empty"),
            (&["continue", "--from", "nan", "--to", "4"][..], "finite"),
            (
                &["continue", "--param", "gamma", "--from", "-1", "--to", "1"][..],
                "gamma",
            ),
            (&["orbit", "--floquet", "--period", "0"][..], "--period"),
            (
                &["orbit", "--floquet=csv", "--format", "json"][..],
                "two formats",
            ),
            // A tiny range end is named in scientific notation, not 300 digits.
            (
                &["continue", "--from", "1e-300", "--to", "4"][..],
                "range end 1e-300:",
            ),
        ] {
            let (code, out, err) = rubscope(args);
            assert_ne!(code, 0, "{args:?}");
            assert!(out.is_empty(), "{args:?}: {out}");
            assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
            assert!(err.contains(needle), "{args:?}: {err}");
        }
    }

    #[test]
    fn continue_writes_branches_and_the_period_doubling_as_json() {
        let dir = std::env::temp_dir().join(format!("rubscope-orbit-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("c.json");
        let (code, _, err) = rubscope(&[
            "continue",
            "--from",
            "4.5",
            "--to",
            "4.6",
            "--format",
            "json",
            "-o",
            file.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
        assert_eq!(v["param"], "omega");
        let branches = v["branches"].as_array().unwrap();
        assert_eq!(branches[0]["period"], 1);
        assert_eq!(branches[0]["end"], "range-end");
        assert_eq!(branches[1]["period"], 2, "switched at the doubling");
        let p0 = &branches[0]["points"][0];
        assert_eq!(p0["multipliers"].as_array().unwrap().len(), 4);
        assert_eq!(p0["state"].as_array().unwrap().len(), 4);
        let pd = &v["bifurcations"][0];
        assert_eq!(pd["type"], "period-doubling");
        let w = pd["param"].as_f64().unwrap();
        assert!((w - 4.5563).abs() < 1e-3, "{w}");
        // Nothing but the output is left beside it.
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn orbit_floquet_prints_period_multipliers_and_stability() {
        let (code, out, err) = rubscope(&["orbit", "--omega", "4.7", "--floquet"]);
        assert_eq!(code, 0, "{err}");
        assert!(out.contains("period 2 (stable"), "{out}");
        assert_eq!(
            out.lines().filter(|l| l.starts_with("multiplier")).count(),
            4
        );
        let (code, out, _) =
            rubscope(&["orbit", "--omega", "5.0", "--floquet=csv", "--period", "1"]);
        assert_eq!(code, 0);
        let row: Vec<&str> = out.lines().nth(1).unwrap().split(',').collect();
        assert_eq!(row[1], "1");
        assert_eq!(row[2], "false", "period 1 is unstable at ω = 5");
        let (code, out, _) =
            rubscope(&["orbit", "--omega", "3.6", "--floquet", "--format", "json"]);
        assert_eq!(code, 0);
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(v["stable"], true);
        assert_eq!(v["multipliers"].as_array().unwrap().len(), 4);
        // The CSV carries the same multipliers as the JSON, largest modulus first, on every row.
        let want: Vec<f64> = v["multipliers"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|m| [m[0].as_f64().unwrap(), m[1].as_f64().unwrap()])
            .collect();
        let (code, out, _) = rubscope(&["orbit", "--omega", "3.6", "--floquet=csv"]);
        assert_eq!(code, 0);
        let mut lines = out.lines();
        let header = lines.next().unwrap();
        assert!(
            header.ends_with(",mu_max,mu1_re,mu1_im,mu2_re,mu2_im,mu3_re,mu3_im,mu4_re,mu4_im"),
            "{header}"
        );
        let rows: Vec<&str> = lines.collect();
        assert_eq!(rows.len(), v["period"].as_u64().unwrap() as usize);
        for row in rows {
            let cells: Vec<f64> = row.split(',').skip(9).map(|c| c.parse().unwrap()).collect();
            assert_eq!(cells.len(), 9, "{row}");
            assert_eq!(cells[1..], want[..], "{row}");
            assert_eq!(cells[0], v["mu_max"].as_f64().unwrap());
            let modulus: Vec<f64> = want.chunks(2).map(|m| m[0].hypot(m[1])).collect();
            assert!(modulus.windows(2).all(|w| w[0] >= w[1]), "{modulus:?}");
            assert_eq!(modulus[0], cells[0], "mu1 is the largest");
        }
    }

    /// `continue -o` and `orbit --floquet -o` go through the command line's one output: an
    /// input of the run (the preset file) is refused and left as it was, a missing folder fails
    /// before the computation, and a target that is not a regular file is written, not replaced.
    #[test]
    fn continue_and_floquet_output_refuses_the_input_and_keeps_special_files() {
        let dir = std::env::temp_dir().join(format!("rubscope-orbit-out-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let preset = dir.join("p.toml");
        let text = "name = \"p\"\n";
        std::fs::write(&preset, text).unwrap();
        let p = preset.to_str().unwrap();
        for args in [
            &[
                "--preset", p, "continue", "--from", "4.4", "--to", "4.45", "-o", p,
            ][..],
            &[
                "--preset",
                p,
                "orbit",
                "--omega",
                "4.5",
                "--floquet",
                "-o",
                p,
            ][..],
        ] {
            let (code, out, err) = rubscope(args);
            assert_eq!(code, 2, "{args:?}: {err}");
            assert!(out.is_empty());
            assert_eq!(err.lines().count(), 1, "{err}");
            assert!(err.contains("also an input"), "{err}");
            assert_eq!(std::fs::read_to_string(&preset).unwrap(), text, "{args:?}");
        }
        let missing = dir.join("no-such-folder").join("x.csv");
        let (code, _, err) = rubscope(&[
            "orbit",
            "--omega",
            "4.5",
            "--transient",
            "100000000",
            "--floquet",
            "-o",
            missing.to_str().unwrap(),
        ]);
        assert_eq!(
            code, 1,
            "fails at once, before a 1e8-period transient: {err}"
        );
        assert!(err.contains("no-such-folder"), "{err}");
        // /dev/null stays the character device it is.
        let (code, _, err) = rubscope(&[
            "continue",
            "--from",
            "4.4",
            "--to",
            "4.41",
            "-o",
            "/dev/null",
        ]);
        assert_eq!(code, 0, "{err}");
        let kind = std::fs::metadata("/dev/null").unwrap().file_type();
        assert!(!kind.is_file(), "/dev/null was replaced by a file");
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            1,
            "nothing left beside it"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// The Floquet JSON records what was computed, as `orbit --format json` does: the branch,
    /// and the preset with model.omega the orbit's ω (not the preset's cursor, 3.6).
    #[test]
    fn floquet_json_records_the_branch_and_the_omega_computed() {
        let (code, out, err) = rubscope(&[
            "orbit",
            "--omega",
            "4.5",
            "--branch",
            "down",
            "--floquet=json",
        ]);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(v["omega"], 4.5);
        assert_eq!(v["branch"], "down");
        assert_eq!(v["preset"]["model"]["omega"], 4.5);
    }

    /// A family cut short by its branch cap says so (it was silent: `continue --seeds 10000`
    /// spent the 24 branches on seeds in the lift-off layer near ω = 3 and returned no orbit
    /// above 3.03, without a word), and --max-branches sets the cap within its range.
    #[test]
    fn continue_warns_when_the_family_reaches_its_branch_cap() {
        let (code, out, err) = rubscope(&[
            "continue",
            "--from",
            "4.5",
            "--to",
            "4.9",
            "--max-branches",
            "2",
            "--format",
            "json",
        ]);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert!(v["branches"].as_array().unwrap().len() <= 2);
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains("cap of 2 branches"), "{err}");
        assert!(err.contains("--max-branches"), "{err}");
        // Period 1 and 2 over [4.5, 4.6]: far from the default cap, no warning.
        let (code, _, err) = rubscope(&["continue", "--from", "4.5", "--to", "4.6"]);
        assert_eq!(code, 0, "{err}");
        assert!(err.is_empty(), "{err}");
        for bad in ["0", "1001"] {
            let (code, out, err) = rubscope(&["continue", "--max-branches", bad]);
            assert_eq!(code, 2, "{bad}: {err}");
            assert!(out.is_empty());
            assert_eq!(err.lines().count(), 1, "{err}");
            assert!(err.contains("--max-branches must be in 1..=1000"), "{err}");
        }
    }
}
