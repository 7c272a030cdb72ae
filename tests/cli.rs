//! Every subcommand of the built binary, end to end: well-formed CSV and JSON out, one-line
//! errors with non-zero exit codes on bad input.

use std::process::{Command, Output};

/// Small sizes so each run takes a fraction of a second.
const QUICK: &[&str] = &[
    "--set",
    "sweep.transient_periods=30",
    "--set",
    "sweep.record_periods=8",
    "--set",
    "zero_one.samples=4000",
    "--set",
    "n_cut=400",
    "--set",
    "c_count=12",
    "--set",
    "zero_one.transient_periods=20",
];

fn rubscope(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rubscope"))
        .env(
            "XDG_CONFIG_HOME",
            std::env::temp_dir().join("rubscope-test-no-config"),
        )
        .env_remove("NO_COLOR")
        .args(args)
        .output()
        .expect("the binary runs")
}

fn ok(args: &[&str]) -> String {
    let mut all = QUICK.to_vec();
    all.extend_from_slice(args);
    let out = rubscope(&all);
    assert!(
        out.status.success(),
        "{args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("UTF-8 output")
}

fn fails(args: &[&str], code: i32, message: &str) {
    let out = rubscope(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "{args:?}: {stderr}");
    assert_eq!(
        stderr.trim().lines().count(),
        1,
        "{args:?}: one line, got {stderr:?}"
    );
    assert!(
        stderr.contains(message),
        "{args:?}: {stderr:?} should contain {message:?}"
    );
    assert!(!stderr.contains("panicked"));
}

/// Parse CSV: header and rows of numbers (the first column may be a word).
fn csv(text: &str, header: &str) -> Vec<Vec<String>> {
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(header));
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    let width = header.split(',').count();
    for r in &rows {
        assert_eq!(r.len(), width, "{r:?}");
    }
    rows
}

fn num(s: &str) -> f64 {
    let v: f64 = s.parse().unwrap_or_else(|_| panic!("not a number: {s}"));
    assert!(v.is_finite(), "{s}");
    v
}

#[test]
fn sweep_csv_has_a_row_per_stroboscopic_point_in_both_directions() {
    let out = ok(&["sweep", "--from", "3.6", "--to", "3.8", "--steps", "3"]);
    let rows = csv(&out, "direction,omega,r,rdot");
    assert_eq!(rows.len(), 2 * 3 * 8);
    assert!(rows[..24].iter().all(|r| r[0] == "up"));
    assert!(rows[24..].iter().all(|r| r[0] == "down"));
    let first_down = num(&rows[24][1]);
    assert!(
        (first_down - 3.8).abs() < 1e-12,
        "the down sweep starts at the top"
    );
    for r in &rows {
        assert!((0.0..2.0).contains(&num(&r[2])));
        num(&r[3]);
    }
}

#[test]
fn sweep_json_carries_the_preset_and_a_classification_per_step() {
    let out = ok(&[
        "sweep",
        "--from",
        "3.6",
        "--to",
        "3.8",
        "--steps",
        "3",
        "--direction",
        "up",
        "--format",
        "json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["preset"]["model"]["omega_s"], 240.0);
    let steps = v["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 3);
    assert_eq!(steps[0]["periodicity"], "period-1");
    assert_eq!(steps[0]["r"].as_array().unwrap().len(), 8);
    assert!(v["hysteresis"].is_null(), "one direction: no comparison");
    let out = ok(&[
        "sweep", "--from", "3.6", "--to", "3.8", "--steps", "3", "--format", "json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["steps"].as_array().unwrap().len(), 6);
    assert!(v["hysteresis"].is_array());
}

#[test]
fn orbit_csv_json_and_poincare() {
    let out = ok(&[
        "orbit",
        "--omega",
        "3.6",
        "--periods",
        "2",
        "--samples-per-period",
        "10",
    ]);
    let rows = csv(&out, "t,x,y,r,rdot,theta");
    assert_eq!(rows.len(), 20);
    for r in &rows {
        let (x, y, rr) = (num(&r[1]), num(&r[2]), num(&r[3]));
        assert!((x.hypot(y) - rr).abs() < 1e-12);
    }
    let out = ok(&["orbit", "--omega", "3.6", "--poincare", "--periods", "5"]);
    let rows = csv(&out, "t,x,y,r,rdot,theta");
    assert_eq!(rows.len(), 5);
    let r0 = num(&rows[0][3]);
    assert!(
        rows.iter().all(|r| (num(&r[3]) - r0).abs() < 1e-6),
        "period-1 at ω = 3.6"
    );
    let out = ok(&[
        "orbit",
        "--omega",
        "5.5",
        "--periods",
        "3",
        "--format",
        "json",
        "--branch",
        "up",
        "--set",
        "sweep.from=5.3",
        "--set",
        "sweep.steps=21",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["omega"], 5.5);
    assert_eq!(v["r"].as_array().unwrap().len(), 300);
}

#[test]
fn zero_one_json_and_csv_and_a_users_series() {
    let out = ok(&[
        "zero-one", "--omega", "5.5", "--format", "json", "--seed", "3",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for key in ["omega", "k", "kc", "c", "k_loglog", "warnings"] {
        assert!(v.get(key).is_some(), "{key} missing");
    }
    assert_eq!(v["kc"].as_array().unwrap().len(), 12);
    assert!(v["k"].as_f64().unwrap() > 0.5, "ω = 5.5 is chaotic");
    let out = ok(&["zero-one", "--omega", "3.6", "--cs", "5"]);
    assert_eq!(csv(&out, "c,kc").len(), 5);
    // A measured signal from a file: the logistic map, with a header line.
    let path = std::env::temp_dir().join(format!("rubscope-series-{}.csv", std::process::id()));
    let mut x = 0.3f64;
    let mut text = String::from("time,value\n");
    for i in 0..5000 {
        x = 3.97 * x * (1.0 - x);
        text.push_str(&format!("{i},{x}\n"));
    }
    std::fs::write(&path, text).unwrap();
    let p = path.to_str().unwrap();
    let out = ok(&[
        "zero-one", "--input", p, "--column", "2", "--ncut", "500", "--format", "json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v["k"].as_f64().unwrap() > 0.9, "{v}");
    assert!(v["omega"].is_null());
    fails(
        &["zero-one", "--input", p, "--column", "3"],
        1,
        "no numbers found",
    );
    let _ = std::fs::remove_file(&path);
}

#[test]
fn k_sweep_spectrum_lyapunov() {
    let out = ok(&[
        "k-sweep",
        "--from",
        "3.5",
        "--to",
        "5.5",
        "--steps",
        "3",
        "--set",
        "sweep.steps=21",
    ]);
    let rows = csv(&out, "omega,k");
    assert_eq!(rows.len(), 3);
    assert!(num(&rows[0][1]) < 0.3 && num(&rows[2][1]) > 0.5, "{rows:?}");
    let out = ok(&[
        "spectrum",
        "--omega",
        "3.6",
        "--periods",
        "16",
        "--samples-per-period",
        "16",
    ]);
    let rows = csv(&out, "freq,freq_over_omega,amplitude");
    assert_eq!(rows.len(), 16 * 16 / 2 + 1);
    let top = rows
        .iter()
        .max_by(|a, b| num(&a[2]).total_cmp(&num(&b[2])))
        .unwrap();
    assert!(
        (num(&top[1]) - 1.0).abs() < 1e-9,
        "the forcing frequency dominates: {top:?}"
    );
    let out = ok(&[
        "lyapunov",
        "--omega",
        "3.6",
        "--intervals",
        "100",
        "--format",
        "json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v["lambda"].as_f64().unwrap() < 0.0);
    assert_eq!(v["history"].as_array().unwrap().len(), 100);
}

#[test]
fn presets_list_and_show() {
    let out = ok(&["presets"]);
    for name in ["paper", "omega-3.6", "omega-4.5", "omega-5.5"] {
        assert!(out.contains(name));
    }
    let shown = ok(&["presets", "show", "omega-5.5"]);
    assert!(shown.contains("omega = 5.5") && shown.contains("[zero_one]"));
}

#[test]
fn render_prints_a_panel_as_text() {
    let out = ok(&[
        "render",
        "phase",
        "--width",
        "60",
        "--height",
        "20",
        "--set",
        "omega=3.6",
    ]);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 20);
    assert!(lines.iter().all(|l| l.chars().count() <= 60));
    assert!(
        out.contains("Phase portrait") && out.contains("period-1"),
        "{out}"
    );
    assert!(
        out.chars().any(|c| ('\u{2801}'..='\u{28ff}').contains(&c)),
        "braille plot"
    );
    let dots = ok(&[
        "render", "phase", "--width", "60", "--height", "20", "--marker", "dot",
    ]);
    assert!(!dots.chars().any(|c| ('\u{2801}'..='\u{28ff}').contains(&c)));
}

#[test]
fn bench_quick_json() {
    let out = rubscope(&["bench", "--quick", "--format", "json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "rhs_evals_per_s",
        "periods_per_s",
        "rhs_evals_per_period",
        "sweep_up_down_s",
        "zero_one_s",
        "mc_fft_speedup",
        "threads",
    ] {
        assert!(
            v[key].as_f64().is_some_and(|x| x > 0.0),
            "{key}: {}",
            v[key]
        );
    }
}

#[test]
fn bad_input_is_one_line_and_a_non_zero_exit() {
    fails(&["--set", "zeta=-1", "sweep"], 1, "model.zeta must be ≥ 0");
    fails(
        &["--set", "omega=nan", "orbit"],
        1,
        "model.omega must be finite",
    );
    fails(&["--set", "nope=1", "sweep"], 1, "unknown key `nope`");
    fails(&["--set", "transient_periods=5", "sweep"], 1, "ambiguous");
    fails(
        &["orbit", "--omega", "-2"],
        2,
        "--omega must be in [0.001, 1000]",
    );
    fails(
        &["--set", "omega=1e15", "orbit"],
        1,
        "model.omega must be in [0.001, 1000]",
    );
    fails(
        &["--set", "omega=1e400", "orbit"],
        1,
        "model.omega must be finite",
    );
    fails(
        &["--set", "sweep.steps=100000000", "sweep"],
        1,
        "sweep.steps must be at most",
    );
    fails(
        &["--set", "record_periods=9223372036854775807", "sweep"],
        1,
        "must be at most",
    );
    fails(
        &["--set", "rtol=1e-300", "orbit"],
        1,
        "integrator.rtol must be a number in",
    );
    fails(
        &["orbit", "--periods", "10000000000000"],
        2,
        "--periods × --samples-per-period",
    );
    fails(
        &["spectrum", "--periods", "100000000000"],
        2,
        "--periods × --samples-per-period",
    );
    fails(
        &["lyapunov", "--intervals", "100000000000"],
        2,
        "--intervals must be in",
    );
    fails(
        &["zero-one", "--ncut", "18446744073709551615"],
        2,
        "--samples must exceed 2·n_cut",
    );
    fails(
        &["zero-one", "--cs", "100000000000"],
        2,
        "--c_count must be in",
    );
    fails(&["orbit", "--omega", "inf"], 2, "--omega must be finite");
    fails(
        &["sweep", "--from", "5", "--to", "3"],
        2,
        "--from must be below --to",
    );
    fails(&["sweep", "--steps", "0"], 2, "--steps must be at least 2");
    fails(&["sweep", "--format", "xml"], 2, "invalid value 'xml'");
    fails(&["frobnicate"], 2, "unrecognized subcommand");
    fails(&["render", "teapot"], 2, "unknown view `teapot`");
    fails(&["zero-one", "--c-range", "wide"], 2, "--c-range");
    fails(
        &["--preset", "/no/such/file.toml", "sweep"],
        1,
        "cannot read preset /no/such/file.toml",
    );
    fails(
        &["orbit", "-o", "/no/such/dir/out.csv"],
        1,
        "cannot create /no/such/dir/out.csv",
    );
}

#[test]
fn a_diverging_simulation_is_reported_with_its_time_and_a_failed_exit() {
    // No damping at resonance: dry friction pumps energy in and the orbit grows without bound.
    let out = rubscope(&["--set", "zeta=0", "--set", "omega=1", "orbit"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("diverged"), "{stderr}");
    let t: f64 = stderr
        .rsplit("t = ")
        .next()
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or_else(|| panic!("no time in {stderr}"));
    assert!(
        t > 2.0 * std::f64::consts::TAU,
        "absolute time, not time within a period: {t}"
    );
    fails(&["--set", "zeta=0", "render", "bifurcation"], 1, "diverged");
}

#[test]
fn the_explorer_without_a_terminal_says_what_to_do() {
    // stdin/stdout are pipes here, not a TTY.
    fails(&[], 2, "the explorer needs a terminal");
}
