//! The command line computes what the explorer shows: `render` and the data subcommands start on
//! the explorer's branch (up) unless `--branch` says otherwise, their JSON records the ω and the
//! branch that were computed, `k-sweep` follows the preset's range and both directions, and the
//! built-in presets describe what the program finds. (Issue 10.)

use std::process::Output;

mod common;

use common::QUICK;

/// A run with the preset's sizes.
fn rubscope(args: &[&str]) -> Output {
    common::run(&[], args)
}

/// The output of a successful run with the small sizes ([`QUICK`]).
fn ok(args: &[&str]) -> String {
    common::ok(QUICK, args)
}

fn json(args: &[&str]) -> serde_json::Value {
    serde_json::from_str(&ok(args)).expect("JSON output")
}

/// The periodicity the up sweep reaches at grid point ω (the explorer's diagram there).
fn up_branch_periodicity(omega: &str, steps: &str) -> String {
    // The paper's grid from 2 (Δω = 0.01), stopped at ω.
    let v = json(&[
        "sweep",
        "--direction",
        "up",
        "--to",
        omega,
        "--steps",
        steps,
        "--format",
        "json",
    ]);
    let last = v["steps"].as_array().unwrap().last().unwrap().clone();
    assert!((last["omega"].as_f64().unwrap() - omega.parse::<f64>().unwrap()).abs() < 1e-9);
    last["periodicity"].as_str().unwrap().to_string()
}

#[test]
fn render_shows_the_explorers_up_branch_by_default_and_takes_branch() {
    // At ω = 3.15 the up branch is chaotic while a start from rest settles on period-1.
    let on_branch = up_branch_periodicity("3.15", "116");
    assert_eq!(on_branch, "not periodic");
    let render = |extra: &[&str]| {
        let mut a = vec!["--set", "omega=3.15", "render", "phase", "--height", "8"];
        a.extend_from_slice(extra);
        ok(&a)
    };
    let default = render(&[]);
    // The explorer tells not-periodic motion apart by λ (and K): chaotic or quasi-periodic.
    let title = default.lines().next().unwrap();
    assert!(
        ["chaotic", "quasi-periodic", "not periodic"]
            .iter()
            .any(|c| title.contains(c))
            && !title.contains("period-"),
        "{default}"
    );
    assert_eq!(default, render(&["--branch", "up"]));
    let rest = render(&["--branch", "rest"]);
    assert!(rest.lines().next().unwrap().contains("period-1"), "{rest}");
    let down = render(&["--branch", "down"]);
    assert!(down.contains("Phase portrait"));
}

#[test]
fn data_commands_start_on_the_up_branch_by_default() {
    let section = |extra: &[&str]| {
        let mut a = vec!["orbit", "--omega", "3.15", "--poincare", "--periods", "6"];
        a.extend_from_slice(extra);
        ok(&a)
    };
    let default = section(&[]);
    assert_eq!(default, section(&["--branch", "up"]));
    assert_ne!(default, section(&["--branch", "rest"]));
}

#[test]
fn json_records_the_computed_omega_and_the_branch() {
    // The preset's cursor is 3.6; every command computes at ω = 3.3.
    for (args, branch) in [
        (vec!["zero-one", "--omega", "3.3", "--format", "json"], "up"),
        (
            vec![
                "lyapunov",
                "--omega",
                "3.3",
                "--intervals",
                "20",
                "--format",
                "json",
            ],
            "up",
        ),
        (
            vec![
                "orbit",
                "--omega",
                "3.3",
                "--periods",
                "2",
                "--format",
                "json",
            ],
            "up",
        ),
        (
            vec![
                "spectrum",
                "--omega",
                "3.3",
                "--periods",
                "8",
                "--format",
                "json",
                "--branch",
                "rest",
            ],
            "rest",
        ),
        (
            vec![
                "orbit",
                "--omega",
                "3.3",
                "--periods",
                "2",
                "--format",
                "json",
                "--branch",
                "down",
            ],
            "down",
        ),
    ] {
        let v = json(&args);
        assert_eq!(v["preset"]["model"]["omega"], 3.3, "{args:?}");
        assert_eq!(v["branch"], branch, "{args:?}");
        assert_eq!(v["omega"], 3.3, "{args:?}");
    }
}

#[test]
fn k_sweep_follows_the_presets_range_and_both_branches() {
    let range = [
        "--set",
        "sweep.from=3.5",
        "--set",
        "sweep.to=3.7",
        "--set",
        "sweep.steps=5",
    ];
    let mut a = range.to_vec();
    a.push("k-sweep");
    let out = ok(&a);
    let omegas: Vec<f64> = out
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(
        omegas.len(),
        5,
        "the explorer's K grid: every sweep point here"
    );
    assert!((omegas[0] - 3.5).abs() < 1e-12 && (omegas[4] - 3.7).abs() < 1e-12);
    let mut a = range.to_vec();
    a.extend(["k-sweep", "--direction", "both", "--steps", "3"]);
    let out = ok(&a);
    let mut lines = out.lines();
    assert_eq!(lines.next(), Some("direction,omega,k,from_cycle"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 6);
    assert!(rows[..3].iter().all(|r| r[0] == "up") && rows[3..].iter().all(|r| r[0] == "down"));
    let mut a = range.to_vec();
    a.extend([
        "k-sweep",
        "--direction",
        "both",
        "--steps",
        "2",
        "--format",
        "json",
    ]);
    let v = json(&a);
    assert_eq!(v["direction"], "both");
    let points = v["points"].as_array().unwrap();
    assert_eq!(points.len(), 4);
    assert_eq!(points[3]["direction"], "down");
}

#[test]
fn the_omega_4_5_preset_describes_what_the_program_shows() {
    let shown = ok(&["presets", "show", "omega-4.5"]);
    let description = shown
        .lines()
        .find(|l| l.starts_with("description"))
        .unwrap();
    assert!(
        description.contains("period-1") && description.contains("discrete spectrum"),
        "{description}"
    );
    // … and it is: on the up branch, a period-1 orbit with a discrete spectrum (at the preset's
    // own transient: close to the period doubling, perturbations decay slowly).
    let full = |args: &[&str]| -> serde_json::Value {
        let out = rubscope(args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let v = full(&[
        "--preset",
        "omega-4.5",
        "--set",
        "sweep.steps=46",
        "spectrum",
        "--format",
        "json",
    ]);
    assert!(
        v["broadband_fraction"].as_f64().unwrap() < 0.05,
        "{}",
        v["broadband_fraction"]
    );
    let v = full(&[
        "--preset",
        "omega-4.5",
        "--set",
        "sweep.steps=46",
        "orbit",
        "--periods",
        "8",
        "--format",
        "json",
    ]);
    assert_eq!(v["periodicity"], "period-1");
}

#[test]
fn bench_says_what_each_rate_is() {
    let text = ok(&["bench", "--quick"]);
    let rk4 = text.lines().find(|l| l.contains("RK4")).unwrap();
    assert!(
        rk4.contains("Dormand–Prince") && rk4.contains("one core"),
        "the two rates are named: {rk4}"
    );
    let per_core = text.lines().find(|l| l.contains("per core")).unwrap();
    assert!(
        per_core.contains("sweep"),
        "which run the rate is of: {per_core}"
    );
}

/// `continue --sweep-seeds` over ω ∈ [5.5, 5.8] with the preset's sweeps on that window (the
/// paper's Δω = 0.01), `extra` appended.
fn sweep_seeded(extra: &[&str]) -> Output {
    let mut a = vec![
        "--set",
        "sweep.from=5.5",
        "--set",
        "sweep.to=5.8",
        "--set",
        "sweep.steps=31",
        "continue",
        "--from",
        "5.5",
        "--to",
        "5.8",
        "--max-period",
        "8",
        "--sweep-seeds",
        "--format",
        "json",
    ];
    a.extend_from_slice(extra);
    rubscope(&a)
}

#[test]
fn the_branch_cap_says_which_attractors_of_the_sweeps_it_left_out() {
    // With room for one branch, the period-2 attractors of the sweeps over [5.5, 5.8] (and the
    // slowly converging "period 4" that is period 2) are left out, and said to be.
    let out = sweep_seeded(&["--max-branches", "1"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("left out"), "{stderr}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["branches"].as_array().unwrap().len(), 1);
    let dropped = v["dropped"].as_array().unwrap();
    assert!(!dropped.is_empty());
    for d in dropped {
        let p = d["param"].as_f64().unwrap();
        assert!((5.5..=5.8).contains(&p), "{d}");
        assert!(
            ["attractor", "seed", "switched", "first"].contains(&d["source"].as_str().unwrap())
        );
    }
    // With the default cap nothing is left out.
    let out = sweep_seeded(&[]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        v["dropped"].as_array().unwrap().len(),
        0,
        "{}",
        v["dropped"]
    );
    // The period-1 orbit and two period-2 orbits (the second the slowly converging "period 4"
    // from ω = 5.59), each across the window.
    let periods: Vec<u64> = v["branches"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b["period"].as_u64().unwrap())
        .collect();
    assert!(
        periods.contains(&1) && periods.iter().filter(|&&k| k == 2).count() >= 2,
        "{periods:?}"
    );
}

#[test]
fn sweep_seeds_need_omega() {
    let out = rubscope(&[
        "continue",
        "--param",
        "mu",
        "--from",
        "0.1",
        "--to",
        "0.2",
        "--sweep-seeds",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(stderr.contains("--sweep-seeds"), "{stderr}");
}
