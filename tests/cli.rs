//! Every subcommand of the built binary, end to end: well-formed CSV and JSON out, one-line
//! errors with non-zero exit codes on bad input.

use std::process::{Command, Output};

mod common;

use common::QUICK;

/// A run with the preset's sizes, with `NO_COLOR` unset.
fn rubscope(args: &[&str]) -> Output {
    common::command(&[], args)
        .env_remove("NO_COLOR")
        .output()
        .expect("the binary runs")
}

/// The output of a successful run with the small sizes ([`QUICK`]), with `NO_COLOR` unset.
fn ok(args: &[&str]) -> String {
    common::succeeded(rubscope(&[QUICK, args].concat()), args)
}

/// A run with the preset's sizes, with `NO_COLOR` unset, that fails with exit `code` and a
/// one-line `message`.
fn fails(args: &[&str], code: i32, message: &str) {
    common::failed_in_one_line(&rubscope(args), args, code, message);
}

/// The fields of one CSV line (RFC 4180: a field in double quotes may hold commas, and `""` is
/// a quote within it).
fn csv_fields(line: &str) -> Vec<String> {
    let mut fields = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                chars.next();
                fields.last_mut().unwrap().push('"');
            }
            ('"', _) => quoted = !quoted,
            (',', false) => fields.push(String::new()),
            (c, _) => fields.last_mut().unwrap().push(c),
        }
    }
    fields
}

/// Parse CSV: header and rows of numbers (the first column may be a word).
fn csv(text: &str, header: &str) -> Vec<Vec<String>> {
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(header));
    let rows: Vec<Vec<String>> = lines.map(csv_fields).collect();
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
    let rows = csv(&out, SWEEP_HEADER);
    assert_eq!(rows.len(), 2 * 3 * 8);
    // How each step ended (the JSON's `ended`), the same value on every row of a step (a
    // transient that ran in full without settling may be decided by shooting); with settling
    // switched off every transient runs in full.
    assert!(rows.iter().all(|r| {
        ["settled", "settled-early", "full-transient", "shooting"].contains(&r[4].as_str())
    }));
    let full = ok(&[
        "sweep",
        "--from",
        "3.6",
        "--to",
        "3.8",
        "--steps",
        "3",
        "--set",
        "settle_tolerance=0",
    ]);
    assert!(
        csv(&full, SWEEP_HEADER)
            .iter()
            .all(|r| r[4] == "full-transient")
    );
    assert!(
        rows.chunks(8)
            .all(|step| step.iter().all(|r| r[4] == step[0][4]))
    );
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
        // The step's contact: at 3.6–3.8 the rotor strikes the stator once a period and flies
        // free between (partial rub), whirling forward.
        assert!((0.0..=1.0).contains(&num(&r[5])));
        assert!(num(&r[6]) >= 0.0 && num(&r[7]) >= 0.0);
        assert!(
            [
                "no-contact",
                "partial-rub",
                "full-annular-rub",
                "resting-contact"
            ]
            .contains(&r[8].as_str())
        );
        assert!(["forward", "backward", "mixed"].contains(&r[9].as_str()));
    }
    assert!(
        rows.iter()
            .all(|r| r[8] == "partial-rub" && r[9] == "forward")
    );
}

/// The header of `rubscope sweep --format csv`.
const SWEEP_HEADER: &str = "direction,omega,r,rdot,ending,contact_fraction,impacts_per_period,max_penetration,regime,whirl";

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
    let rows = csv(&out, "c,kc,k,verdict,warnings");
    assert_eq!(rows.len(), 5);
    // K is the median of the five K_c, on every row, with its reading and the warnings (the
    // QUICK series of 4000 samples is below the 5000 Gottwald and Melbourne ask for).
    let mut kc: Vec<f64> = rows.iter().map(|r| num(&r[1])).collect();
    kc.sort_by(f64::total_cmp);
    for r in &rows {
        assert_eq!(num(&r[2]), kc[2], "{r:?}");
        assert_eq!(r[3], "regular", "ω = 3.6 is period-1: {r:?}");
        assert!(r[4].contains("too short"), "{r:?}");
    }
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
    // n_cut defaults to the file's length / 10 (the preset's 4000 needs 8001 numbers), and the
    // JSON reports the file's length.
    let out = ok(&[
        "zero-one", "--input", p, "--column", "2", "--format", "json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v["k"].as_f64().unwrap() > 0.9, "{v}");
    assert_eq!(v["verdict"], "chaotic");
    assert_eq!(
        (v["samples"].as_u64(), v["n_cut"].as_u64()),
        (Some(5000), Some(500))
    );
    assert!(v["omega"].is_null());
    // The CSV carries the same K.
    let out = ok(&["zero-one", "--input", p, "--column", "2"]);
    let rows = csv(&out, "c,kc,k,verdict,warnings");
    assert_eq!(num(&rows[0][2]), v["k"].as_f64().unwrap());
    assert_eq!(rows[0][3], "chaotic");
    // Errors about n_cut name the flag that set it.
    let out = rubscope(&["zero-one", "--input", p, "--column", "2", "--ncut", "3000"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("the series length must exceed 2·--ncut") && !stderr.contains("n_cut"),
        "{stderr}"
    );
    fails(
        &["zero-one", "--ncut", "30000"],
        2,
        "exceed 2·--ncut (got samples = 50000, --ncut = 30000)",
    );
    fails(
        &["zero-one", "--input", p, "--samples", "100"],
        2,
        "with --input the file's length",
    );
    // A constant series: no c, one row with K = 0.
    std::fs::write(&path, "1\n".repeat(100)).unwrap();
    let rows = csv(&ok(&["zero-one", "--input", p]), "c,kc,k,verdict,warnings");
    assert_eq!(rows.len(), 1);
    assert_eq!(
        (rows[0][0].as_str(), num(&rows[0][2]), rows[0][3].as_str()),
        ("", 0.0, "regular")
    );
    std::fs::write(&path, "0.5\n0.25\n".repeat(7)).unwrap();
    fails(
        &["zero-one", "--input", p],
        2,
        "the series has 14 numbers, too few",
    );
    fails(
        &["zero-one", "--input", p, "--column", "3"],
        2,
        "--column 3 is out of range",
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
        // Long enough for ω = 3.5 to settle on its period-1 orbit.
        "--set",
        "zero_one.transient_periods=300",
    ]);
    let rows = csv(&out, "omega,k,from_cycle");
    assert_eq!(rows.len(), 3);
    // ω = 3.5 is period-1 on the branch: its series is the settled cycle repeated; 5.5 is chaotic.
    assert_eq!(
        (rows[0][2].as_str(), rows[2][2].as_str()),
        ("1", ""),
        "{rows:?}"
    );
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
    // The full spectrum of z = x + iy: the frequencies strictly between 0 and Nyquist, with the
    // forward and backward amplitudes; the same run as JSON names the orbit's centre and the
    // 1× directivity, which lies in [−1, 1] and agrees with the two 1× amplitudes.
    let full = [
        "spectrum",
        "--omega",
        "3.6",
        "--periods",
        "16",
        "--samples-per-period",
        "16",
        "--full",
    ];
    let rows = csv(&ok(&full), "freq,freq_over_omega,forward,backward");
    assert_eq!(rows.len(), 16 * 16 / 2 - 1);
    let one = rows
        .iter()
        .find(|r| (num(&r[1]) - 1.0).abs() < 1e-9)
        .expect("a 1× row");
    let (fw, bw) = (num(&one[2]), num(&one[3]));
    let v: serde_json::Value =
        serde_json::from_str(&ok(&[&full[..], &["--format", "json"]].concat())).unwrap();
    let d = v["directivity_1x"].as_f64().unwrap();
    assert!(
        (d - (fw - bw) / (fw + bw)).abs() < 1e-12 && d.abs() <= 1.0,
        "{d}"
    );
    assert_eq!(v["centre"].as_array().map(Vec::len), Some(2));
    assert_eq!(v["forward"].as_array().map(Vec::len), Some(rows.len()));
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
    let out = rubscope(&["presets"]);
    assert!(out.status.success());
    let out = String::from_utf8(out.stdout).unwrap();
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
    fails(
        &["--set", "zeta=-1", "sweep"],
        1,
        "model.zeta must be in [0, 10]",
    );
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
        "--omega must be in [0.01, 100]",
    );
    fails(
        &["--set", "omega=1e15", "orbit"],
        1,
        "model.omega must be in [0.01, 100]",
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
        "zero_one.samples must exceed 2·--ncut",
    );
    fails(&["zero-one", "--cs", "100000000000"], 2, "--cs must be in");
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

/// Run with a deadline: a run that does not end in time is killed and the test fails ("hung").
fn within(args: &[&str], seconds: u64) -> Output {
    let mut child = common::binary()
        .args(args)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the binary runs");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(seconds);
    loop {
        if child.try_wait().expect("wait").is_some() {
            return child.wait_with_output().expect("output");
        }
        if std::time::Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{args:?} hung (killed after {seconds} s)");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

fn one_line_error(out: &Output, code: i32, message: &str, what: &str) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "{what}: {stderr}");
    assert_eq!(stderr.trim().lines().count(), 1, "{what}: {stderr:?}");
    assert!(
        stderr.contains(message),
        "{what}: {stderr:?} lacks {message:?}"
    );
    assert!(!stderr.contains("panicked"), "{what}: {stderr}");
}

/// The issue's runs that took days or exhausted the machine end at once with a clear error.
#[test]
fn inputs_that_ran_for_days_end_at_once_with_a_reason() {
    let cases: &[(&[&str], &str, i32)] = &[
        (
            &["--set", "zeta=1e12", "orbit"],
            "model.zeta must be in [0, 10]",
            1,
        ),
        (
            &["--set", "sweep.from=1e-300", "sweep"],
            "sweep.from must be a finite number in [0.01, 100]",
            1,
        ),
        (
            &["sweep", "--to", "1e300"],
            "--to must be a finite number in [0.01, 100]",
            2,
        ),
        (
            &["orbit", "--omega", "1e-320"],
            "--omega must be in [0.01, 100]",
            2,
        ),
        (
            &["orbit", "--transient", "18446744073709551615"],
            "--transient must be at most 100000000",
            2,
        ),
        (
            &["spectrum", "--transient", "1000000000"],
            "--transient must be at most",
            2,
        ),
        (
            &["lyapunov", "--transient", "1000000000"],
            "--transient must be at most",
            2,
        ),
        // The K grid follows the preset's continuation spacing: 1e-5 over [0.01, 100] would be
        // 10⁷ continuation steps (and once a 39 TB allocation).
        (
            &[
                "--set",
                "sweep.from=2",
                "--set",
                "sweep.to=2.001",
                "--set",
                "sweep.steps=100000",
                "k-sweep",
                "--from",
                "0.01",
                "--to",
                "100",
            ],
            "continuation steps, at most 100000",
            2,
        ),
        (
            &[
                "--set",
                "steps_per_period=10000000",
                "--set",
                "method=rk4",
                "orbit",
            ],
            "integrator.steps_per_period must be in 1..=65536",
            1,
        ),
    ];
    for (args, message, code) in cases {
        let out = within(args, 60);
        one_line_error(&out, *code, message, &format!("{args:?}"));
    }
    // Admissible but stiff settings end on the work budget, naming the likely cause.
    let out = within(
        &[
            "--set",
            "zeta=10",
            "--set",
            "omega_s=1e8",
            "--set",
            "rtol=1e-14",
            "--set",
            "atol=1e-14",
            "--set",
            "omega=0.01",
            "orbit",
            "--transient",
            "3",
        ],
        120,
    );
    one_line_error(&out, 1, "the work budget", "stiff settings");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("most likely because of integrator."),
        "{stderr}"
    );
}

#[test]
fn set_before_and_after_the_subcommand_accumulate_in_order() {
    let model = |args: &[&str]| -> serde_json::Value {
        let mut all = args.to_vec();
        all.extend(["--transient", "0", "--periods", "1", "--format", "json"]);
        let out = rubscope(&all);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        v["preset"]["model"].clone()
    };
    let m = model(&["--set", "mu=0.3", "orbit", "--set", "u=0.2"]);
    assert_eq!((m["mu"].as_f64(), m["u"].as_f64()), (Some(0.3), Some(0.2)));
    let m = model(&["--set", "mu=0.3", "orbit", "--set", "mu=0.4"]);
    assert_eq!(m["mu"].as_f64(), Some(0.4), "in order: the later one wins");
    let m = model(&["--preset", "omega-5.5", "orbit", "--set", "u=0.2"]);
    assert_eq!(
        (m["omega"].as_f64(), m["u"].as_f64()),
        (Some(5.5), Some(0.2))
    );
    let m = model(&["orbit", "--preset", "omega-4.5", "--set", "mu=0.1"]);
    assert_eq!(
        (m["omega"].as_f64(), m["mu"].as_f64()),
        (Some(4.5), Some(0.1))
    );
    // Every key is validated, wherever it stands.
    fails(
        &["--set", "nope=1", "orbit", "--set", "u=0.2"],
        1,
        "unknown key `nope`",
    );
    fails(
        &["--set", "u=0.2", "orbit", "--set", "nope=1"],
        1,
        "unknown key `nope`",
    );
}

/// Every subcommand takes `--preset` and `--set` before and after its name (the README's
/// promise): a mistyped key or preset is refused wherever it stands, which shows that the flag
/// reached the preset; where no preset is used they are refused with the reason.
#[test]
fn preset_and_set_are_taken_before_and_after_every_subcommand() {
    let never = std::env::temp_dir().join("rubscope-test-never-written.svg");
    let never = never.to_str().unwrap();
    let commands: &[&[&str]] = &[
        &["sweep"],
        &["orbit"],
        &["zero-one"],
        &["k-sweep"],
        &["spectrum"],
        &["lyapunov"],
        &["bench"],
        &["render", "params"],
        &[
            "atlas",
            "--x",
            "omega=2:3:3",
            "--y",
            "mu=0:0.1:2",
            "--slurm",
            "2",
        ],
        &["figure", "pq", "-o", never],
        &["continue"],
        &["presets", "show", "paper"],
    ];
    for command in commands {
        for (flag, value, message) in [
            ("--set", "nope=1", "unknown key `nope`"),
            ("--preset", "no-such", "unknown preset `no-such`"),
        ] {
            if flag == "--preset" && command[0] == "presets" {
                continue; // NAME is the preset there (below).
            }
            let before: Vec<&str> = [flag, value].iter().chain(*command).copied().collect();
            let after: Vec<&str> = command.iter().chain(&[flag, value]).copied().collect();
            fails(&before, 1, message);
            fails(&after, 1, message);
        }
    }
    assert!(!std::path::Path::new(never).exists());
    // presets show applies the overrides, and takes the preset as NAME or --preset.
    for args in [
        &["presets", "show", "omega-4.5", "--set", "mu=0.3"][..],
        &["--set", "mu=0.3", "presets", "show", "omega-4.5"],
        &[
            "presets",
            "show",
            "--preset",
            "omega-4.5",
            "--set",
            "mu=0.3",
        ],
    ] {
        let shown = String::from_utf8(rubscope(args).stdout).unwrap();
        assert!(
            shown.contains("omega = 4.5") && shown.contains("mu = 0.3"),
            "{args:?}: {shown}"
        );
    }
    fails(
        &["presets", "show", "paper", "--preset", "omega-4.5"],
        2,
        "give NAME or --preset, not both",
    );
    // Where no preset is computed with, after the name they are refused with the reason; before
    // it (a wrapper's or an alias's settings for every command) they are checked, not used.
    for (command, why, ran) in [
        (&["presets"][..], "presets lists every preset", "omega-5.5"),
        (
            &["atlas", "show", "/no/such.csv"],
            "sidecar FILE.meta.json records",
            "/no/such.csv",
        ),
        (
            &["atlas", "merge", "/no/a.csv", "-o", "/no/b.csv"],
            "sidecars record",
            "/no/a.csv",
        ),
    ] {
        for given in [["--set", "mu=0.3"], ["--preset", "paper"]] {
            let after: Vec<&str> = command.iter().chain(&given).copied().collect();
            fails(&after, 2, why);
            let before: Vec<&str> = given.iter().chain(command).copied().collect();
            let out = rubscope(&before);
            let said = [out.stdout, out.stderr].concat();
            assert!(
                String::from_utf8_lossy(&said).contains(ran),
                "{before:?} ran as without {given:?}"
            );
        }
        let before: Vec<&str> = ["--set", "nope=1"].iter().chain(command).copied().collect();
        fails(&before, 1, "unknown key `nope`");
    }
}

/// The same flag means the same on every command: `render --omega` as `orbit --omega`,
/// `continue --branch` as everywhere (`--start` still works), and `--marker`/`--progress` only
/// where they do something.
#[test]
fn flags_mean_the_same_on_every_command() {
    // The parameter panel shows the ω given (the preset's is 3.6).
    let panel = ok(&[
        "render", "params", "--omega", "4.1", "--width", "60", "--height", "14",
    ]);
    let omega_line = panel.lines().find(|l| l.contains('ω')).unwrap();
    assert!(omega_line.contains("4.100"), "{panel}");
    fails(
        &["render", "params", "--omega", "-3"],
        2,
        "--omega must be in",
    );
    let family = |branch_flag: &str| {
        ok(&[
            "continue",
            "--from",
            "4.5",
            "--to",
            "4.51",
            branch_flag,
            "up",
        ])
    };
    let by_branch = family("--branch");
    assert!(by_branch.starts_with("param,period,stable"), "{by_branch}");
    assert_eq!(
        by_branch,
        family("--start"),
        "--start is an alias of --branch"
    );
    fails(
        &["sweep", "--marker", "dot"],
        2,
        "--marker sets the plot marker",
    );
    fails(
        &["--marker", "dot", "presets"],
        2,
        "presets draws no terminal plot",
    );
    for command in [
        &["presets"][..],
        &["render", "params"],
        &["atlas", "show", "a.csv"],
    ] {
        let args: Vec<&str> = command.iter().chain(&["--progress"]).copied().collect();
        fails(&args, 2, "reports no progress");
    }
    // --export-dir is read only by the explorer: a subcommand given it would silently write
    // elsewhere (to -o or stdout), so it is refused before anything is computed.
    for command in [
        &["render", "params"][..],
        &["orbit"],
        &["figure", "phase", "-o", "p.svg"],
    ] {
        let args: Vec<&str> = ["--export-dir", "."]
            .iter()
            .chain(command)
            .copied()
            .collect();
        fails(
            &args,
            2,
            "--export-dir is the folder of the explorer's exports",
        );
    }
}

/// Failing runs leave an existing output file byte for byte as it was, and no temporary file.
#[test]
fn output_files_are_replaced_only_on_success() {
    let dir = std::env::temp_dir().join(format!("rubscope-test-out-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let target = dir.join("data.csv");
    let original: Vec<u8> = (0..=255u8).cycle().take(5000).collect();
    let t = target.to_str().unwrap();
    let check_untouched = |what: &str| {
        assert_eq!(std::fs::read(&target).unwrap(), original, "{what}");
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{what}: left {names:?}");
    };
    std::fs::write(&target, &original).unwrap();
    // A validation error, then a run that diverges after rows have been written (no damping at
    // resonance: 2000 periods of 100 samples are more than the buffer).
    fails(&["--set", "zeta=-1", "orbit", "-o", t], 1, "model.zeta");
    check_untouched("validation error");
    let out = rubscope(&[
        "--set",
        "zeta=0",
        "--set",
        "omega=1",
        "orbit",
        "--transient",
        "0",
        "--periods",
        "2000",
        "-o",
        t,
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("diverged"));
    check_untouched("divergence mid-run");
    // Input = output is refused, however the path is spelled.
    std::fs::write(&target, &original).unwrap();
    let dotted = format!(
        "{}/../{}/data.csv",
        dir.display(),
        dir.file_name().unwrap().to_string_lossy()
    );
    fails(
        &["zero-one", "--input", t, "-o", &dotted],
        2,
        "is also an input of this run",
    );
    check_untouched("zero-one --input = -o");
    let preset = dir.join("p.toml");
    std::fs::write(&preset, "[model]\nmu = 0.1\n").unwrap();
    let p = preset.to_str().unwrap();
    fails(
        &["--preset", p, "orbit", "-o", p],
        2,
        "is also an input of this run",
    );
    assert_eq!(
        std::fs::read_to_string(&preset).unwrap(),
        "[model]\nmu = 0.1\n"
    );
    std::fs::remove_file(&preset).unwrap();
    // Success replaces the file.
    ok(&["orbit", "--transient", "0", "--periods", "1", "-o", t]);
    assert!(
        std::fs::read_to_string(&target)
            .unwrap()
            .starts_with("t,x,y,r,rdot,theta\n")
    );
    check_untouched_count(&dir, 1);
    let _ = std::fs::remove_dir_all(&dir);
}

fn check_untouched_count(dir: &std::path::Path, n: usize) {
    assert_eq!(std::fs::read_dir(dir).unwrap().count(), n);
}

#[test]
fn only_regular_files_of_bounded_size_are_read() {
    let dir = std::env::temp_dir().join(format!("rubscope-test-fifo-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("rubscope/presets")).unwrap();
    let fifo = dir.join("rubscope/presets/blocking.toml");
    let made = Command::new("mkfifo").arg(&fifo).status();
    if made.is_ok_and(|s| s.success()) {
        let f = fifo.to_str().unwrap();
        one_line_error(
            &within(&["--preset", f, "orbit"], 30),
            1,
            "not a regular file",
            "a FIFO preset",
        );
        // Listing the folder does not block either: the FIFO is listed as invalid.
        let out = Command::new(env!("CARGO_BIN_EXE_rubscope"))
            .env("XDG_CONFIG_HOME", &dir)
            .arg("presets")
            .output()
            .unwrap();
        let list = String::from_utf8_lossy(&out.stdout);
        assert!(
            list.contains("blocking") && list.contains("not a regular file"),
            "{list}"
        );
    }
    one_line_error(
        &within(&["zero-one", "--input", "/dev/zero"], 30),
        1,
        "not a regular file",
        "/dev/zero",
    );
    let huge = dir.join("huge.csv");
    let f = std::fs::File::create(&huge).unwrap();
    f.set_len(5 << 30).unwrap(); // sparse: no disk used
    one_line_error(
        &within(&["zero-one", "--input", huge.to_str().unwrap()], 30),
        1,
        "more than the",
        "a 5 GiB file",
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn seeds_separations_and_stiffness_outside_their_ranges_are_refused() {
    fails(
        &[
            "--set",
            "seed=18446744073709551615",
            "--set",
            "mu=0.3",
            "orbit",
        ],
        1,
        "out of range",
    );
    fails(
        &["zero-one", "--seed", "18446744073709551615"],
        2,
        "not in 0..=9223372036854775807",
    );
    // The largest admissible seed survives later overrides.
    let out = ok(&[
        "--set",
        "seed=9223372036854775807",
        "--set",
        "mu=0.3",
        "orbit",
        "--transient",
        "0",
        "--periods",
        "1",
        "--format",
        "json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["preset"]["zero_one"]["seed"], 9223372036854775807u64);
    assert_eq!(v["preset"]["model"]["mu"], 0.3);
    fails(
        &["lyapunov", "--omega", "3.6", "--separation", "1e-12"],
        2,
        "--separation must be in [1e-8, 1e-4]",
    );
    fails(
        &["--set", "omega_s=0", "orbit"],
        1,
        "model.omega_s must be in",
    );
    fails(
        &["--set", "omega_s=1e308", "orbit"],
        1,
        "model.omega_s must be in",
    );
}

#[test]
fn errors_name_real_flags_and_accept_negative_looking_values() {
    fails(&["orbit", "--omega", "-inf"], 2, "--omega must be finite");
    fails(
        &["sweep", "--from", "-1"],
        2,
        "--from must be a finite number in",
    );
    fails(
        &["lyapunov", "--separation", "-1e-7"],
        2,
        "--separation must be in",
    );
    fails(
        &["zero-one", "--column", "2"],
        2,
        "--column picks the column of the --input FILE",
    );
    fails(&["zero-one", "--ncut", "0"], 2, "--ncut must be at least 2");
    // Set through the preset, not a flag: the key is named, as --set takes it.
    fails(
        &["--set", "n_cut=0", "zero-one"],
        1,
        "zero_one.n_cut must be at least 2",
    );
    fails(
        &["--set", "c_count=0", "zero-one"],
        1,
        "zero_one.c_count must be in",
    );
    for args in [
        &["--set", "zero_one.c_count=0", "zero-one", "--ncut", "1"][..],
        &["zero-one", "--cs", "0"],
        &["zero-one", "--samples", "10"],
    ] {
        let stderr = String::from_utf8_lossy(&rubscope(args).stderr).into_owned();
        for ghost in ["--n_cut", "--c_count", "--transient_periods", "--c_range"] {
            assert!(!stderr.contains(ghost), "{args:?}: {stderr}");
        }
    }
}

#[test]
fn a_full_stderr_ends_quietly_with_a_non_zero_exit() {
    let full = || {
        std::process::Stdio::from(
            std::fs::OpenOptions::new()
                .write(true)
                .open("/dev/full")
                .expect("/dev/full"),
        )
    };
    for (args, code) in [
        (&["frobnicate"][..], 2),
        (&["--set", "zeta=-1", "orbit"], 1),
        (&["zero-one", "--input", "/no/such/file"], 1),
    ] {
        let status = common::binary()
            .args(args)
            .stdout(std::process::Stdio::null())
            .stderr(full())
            .status()
            .unwrap();
        assert_eq!(status.code(), Some(code), "{args:?}");
    }
}

#[test]
fn control_characters_from_files_and_arguments_are_escaped() {
    let home = std::env::temp_dir().join(format!("rubscope-test-esc-{}", std::process::id()));
    let dir = home.join("rubscope/presets");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("evil.toml"),
        "description = \"\\u001b]0;pwned\\u0007\\u001b[2J\\u202e gnirts\"\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("broken\u{1b}[2J.toml"),
        "[model]\nmu = \"\u{1b}[2J\"\n",
    )
    .unwrap();
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_rubscope"))
            .env("XDG_CONFIG_HOME", &home)
            .args(args)
            .output()
            .unwrap()
    };
    let out = run(&["presets"]);
    assert!(out.status.success());
    let list = String::from_utf8_lossy(&out.stdout);
    assert!(list.contains("evil") && list.contains("pwned"), "{list}");
    assert!(
        !list.contains('\u{1b}') && !list.contains('\u{7}') && !list.contains('\u{202e}'),
        "{list:?}"
    );
    let shown = run(&["presets", "show", "evil"]);
    assert!(!String::from_utf8_lossy(&shown.stdout).contains('\u{1b}'));
    for args in [
        &["--set", "x\u{1b}[2J=1", "orbit"][..],
        &["frobnicate\u{1b}]0;pwned\u{7}"],
        &["--preset", "no\u{1b}[2Jsuch", "orbit"],
    ] {
        let stderr = String::from_utf8_lossy(&run(args).stderr).into_owned();
        assert!(
            !stderr.is_empty() && !stderr.contains('\u{1b}'),
            "{args:?}: {stderr:?}"
        );
    }
    let _ = std::fs::remove_dir_all(&home);
}

#[test]
fn progress_lines_on_request_when_stderr_is_not_a_terminal() {
    let args = ["orbit", "--transient", "5", "--periods", "1"];
    let quiet = rubscope(&args);
    assert!(quiet.status.success() && quiet.stderr.is_empty());
    for progress in [&["--progress"][..], &[]] {
        let mut all: Vec<&str> = progress.to_vec();
        all.extend(args);
        if progress.is_empty() {
            all.push("--progress");
        }
        let out = rubscope(&all);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{stderr}");
        assert!(
            stderr.starts_with("rubscope: progress: "),
            "{all:?}: {stderr:?}"
        );
        assert!(!stderr.contains('\u{1b}'), "plain lines: {stderr:?}");
    }
}

/// `rubscope orbit | head -1`: the reader goes away; that ends the run quietly with exit 0.
#[test]
fn a_closed_pipe_ends_the_run_successfully() {
    use std::io::{BufRead, BufReader};
    let mut child = common::binary()
        .args(["orbit", "--transient", "0", "--periods", "5000"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    assert_eq!(first, "t,x,y,r,rdot,theta\n");
    // The reader is dropped here: the pipe is closed.
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{:?}", out.status);
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The ranges a help text states: (flag, low, high, the range as written) for every option whose
/// description says "in [a, b]" or "in a..=b" (clap prints each description on its own lines
/// below the option).
fn stated_ranges(help: &str) -> Vec<(String, String, String, String)> {
    let mut flag = None;
    let mut ranges = Vec::new();
    for line in help.lines() {
        let trimmed = line.trim_start();
        if trimmed.starts_with('-') {
            flag = trimmed
                .split([',', ' ', '='])
                .find(|w| w.starts_with("--"))
                .map(str::to_string);
            continue;
        }
        let Some(flag) = &flag else { continue };
        for (start, _) in line.match_indices("in ") {
            let rest = &line[start + 3..];
            let number = |s: &str| {
                let end = s
                    .find(|c: char| !(c.is_ascii_alphanumeric() || c == '.' || c == '-'))
                    .unwrap_or(s.len());
                s[..end].to_string()
            };
            if let Some(inner) = rest.strip_prefix('[')
                && let Some((lo, tail)) = inner.split_once(", ")
            {
                let hi = number(tail);
                if tail[hi.len()..].starts_with(']') && lo.parse::<f64>().is_ok() {
                    let text = format!("[{lo}, {hi}]");
                    ranges.push((flag.clone(), lo.to_string(), hi, text));
                }
            } else if let Some((lo, tail)) = rest.split_once("..=") {
                let hi = number(tail);
                if lo.parse::<u128>().is_ok() && hi.parse::<u128>().is_ok() {
                    let text = format!("{lo}..={hi}");
                    ranges.push((flag.clone(), lo.to_string(), hi, text));
                }
            }
        }
    }
    ranges
}

/// Every range a help text states is the range the command checks: a value just outside either
/// end is refused (exit 2) by a message that names the flag and quotes the same range.
#[test]
fn every_range_in_a_help_text_is_the_range_checked() {
    let never = std::env::temp_dir().join("rubscope-test-never-written.svg");
    let never = never.to_str().unwrap();
    let commands: &[(&str, &[&str])] = &[
        ("sweep", &[]),
        ("orbit", &[]),
        ("zero-one", &[]),
        ("k-sweep", &[]),
        ("spectrum", &[]),
        ("lyapunov", &[]),
        ("bench", &[]),
        ("render", &["params"]),
        (
            "atlas",
            &["--x", "omega=2:3:3", "--y", "mu=0:0.1:2", "--slurm", "2"],
        ),
        ("figure", &["pq", "-o", never]),
        ("continue", &[]),
    ];
    let mut checked = Vec::new();
    for (command, rest) in commands {
        let help = String::from_utf8(rubscope(&[command, "--help"]).stdout).unwrap();
        for (flag, lo, hi, text) in stated_ranges(&help) {
            let outside: Vec<String> = match (lo.parse::<u128>(), hi.parse::<u128>()) {
                (Ok(a), Ok(b)) => [a.checked_sub(1), Some(b + 1)]
                    .into_iter()
                    .flatten()
                    .map(|v| v.to_string())
                    .collect(),
                _ => {
                    let (a, b): (f64, f64) = (lo.parse().unwrap(), hi.parse().unwrap());
                    vec![format!("{:e}", a / 10.0), format!("{:e}", b * 10.0)]
                }
            };
            for value in outside {
                let mut args = vec![*command];
                args.extend(*rest);
                args.extend([flag.as_str(), value.as_str()]);
                let out = rubscope(&args);
                let stderr = String::from_utf8_lossy(&out.stderr);
                assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
                assert!(
                    stderr.contains(flag.as_str()) && stderr.contains(&text),
                    "{args:?}: the help says {text}, the check: {stderr}"
                );
            }
            checked.push(format!("{command} {flag}"));
        }
    }
    for expected in [
        "zero-one --seed",
        "lyapunov --separation",
        "lyapunov --intervals",
        "render --width",
        "continue --tolerance",
        "continue --max-period",
        "continue --max-branches",
        "continue --max-points",
        "continue --seeds",
        "zero-one --cs",
    ] {
        assert!(
            checked.iter().any(|c| c == expected),
            "{expected}: {checked:?}"
        );
    }
    assert!(!std::path::Path::new(never).exists());
}

/// `atlas --help` offers only the directions an atlas takes (each row is one continuation).
#[test]
fn atlas_offers_only_the_directions_it_takes() {
    let help = String::from_utf8(rubscope(&["atlas", "--help"]).stdout).unwrap();
    let line = help.lines().find(|l| l.contains("--direction")).unwrap();
    assert!(line.contains("up|down") && !help.contains("both"), "{help}");
    fails(
        &["atlas", "--direction", "both"],
        2,
        "--direction must be up or down",
    );
}

/// `continue` with its defaults follows only the branches through the first orbit (from rest at
/// ω = 2 the period-1 branch ends near 2.99): stderr says which part of the range was not
/// reached and which flag searches it, with the explorer's number of seeds (one per 0.1 in ω
/// over [2, 6.5]: 46).
#[test]
fn continue_says_what_it_did_not_search() {
    let out = rubscope(&["continue"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("none reached omega ∈ [") && stderr.contains("6.5000]"),
        "{stderr}"
    );
    assert!(stderr.contains("--seeds 46"), "{stderr}");
}

/// The output asked for must arrive: with stdout full (/dev/full) or closed (`>&-`, which the
/// runtime reopens on /dev/null) a command fails with exit 1 and one line saying so, also when
/// stderr is full too (no panic, exit 101); stdout on /dev/null is a normal success.
#[test]
fn a_failing_stdout_fails_the_run_with_one_line() {
    let device = |path: &str| {
        std::process::Stdio::from(std::fs::OpenOptions::new().write(true).open(path).unwrap())
    };
    let commands: &[&[&str]] = &[
        &[
            "--set",
            "sweep.steps=3",
            "--set",
            "sweep.transient_periods=5",
            "sweep",
        ],
        &[
            "orbit",
            "--branch",
            "rest",
            "--transient",
            "0",
            "--periods",
            "1",
        ],
        &["presets", "show", "paper"],
        &[
            "--set",
            "sweep.steps=3",
            "--set",
            "sweep.transient_periods=5",
            "render",
            "params",
        ],
        &["--help"],
        &["zero-one", "--help"],
        &["--version"],
    ];
    for args in commands {
        let null = common::binary()
            .args(*args)
            .stdout(device("/dev/null"))
            .output()
            .unwrap();
        assert!(null.status.success(), "{args:?} >/dev/null: {null:?}");
        let full = common::binary()
            .args(*args)
            .stdout(device("/dev/full"))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&full.stderr);
        assert_eq!(full.status.code(), Some(1), "{args:?} >/dev/full: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{args:?}: {stderr}");
        assert!(
            stderr.contains("cannot write to stdout"),
            "{args:?}: {stderr}"
        );
        let closed = Command::new("sh")
            .args(["-c", "\"$@\" >&-", "sh", env!("CARGO_BIN_EXE_rubscope")])
            .args(*args)
            .env(
                "XDG_CONFIG_HOME",
                std::env::temp_dir().join("rubscope-test-no-config"),
            )
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&closed.stderr);
        assert_eq!(closed.status.code(), Some(1), "{args:?} >&-: {stderr}");
        assert!(
            stderr.contains("stdout: it is closed"),
            "{args:?}: {stderr}"
        );
        let both = common::binary()
            .args(*args)
            .stdout(device("/dev/full"))
            .stderr(device("/dev/full"))
            .status()
            .unwrap();
        assert_eq!(both.code(), Some(1), "{args:?} >/dev/full 2>/dev/full");
    }
}
