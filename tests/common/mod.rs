//! What the integration tests share: the binary, the small settings they run it with, and the
//! checks of how a run ended.

// Each test file is its own crate and uses only some of these.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// Small sizes so a sweep, a 0-1 test or a spectrum takes about a second: 30 transient and 8
/// recorded periods per sweep step, a 0-1 test of 4000 samples after 20 transient periods with
/// 400 cut-off lags and 12 values of c.
pub const QUICK: &[&str] = &[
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

/// Short sweep transients only (40 transient and 16 recorded periods per step), so each atlas
/// takes a fraction of a second; the atlas's other settings stay the preset's.
pub const QUICK_SWEEP: &[&str] = &[
    "--set",
    "sweep.transient_periods=40",
    "--set",
    "sweep.record_periods=16",
];

/// The atlas grid of the atlas and Slurm tests: 6 values of ω in [3.5, 5.5] by 8 of μ in
/// [0, 0.35].
pub const GRID: &[&str] = &["--x", "omega=3.5:5.5:6", "--y", "mu=0:0.35:8"];

/// The built binary, with `XDG_CONFIG_HOME` pointing at a folder that holds no presets, so a
/// user's saved presets never change what a test sees.
pub fn binary() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_rubscope"));
    c.env(
        "XDG_CONFIG_HOME",
        std::env::temp_dir().join("rubscope-test-no-config"),
    );
    c
}

/// The binary with `settings` (e.g. [`QUICK`]) and then `args` as its arguments.
pub fn command(settings: &[&str], args: &[&str]) -> Command {
    let mut c = binary();
    c.args(settings).args(args);
    c
}

/// The binary run to its end with `settings` and then `args`.
pub fn run(settings: &[&str], args: &[&str]) -> Output {
    command(settings, args).output().expect("the binary runs")
}

/// The standard output of a run of `args` that must have succeeded (the test fails with its
/// stderr otherwise), as UTF-8.
pub fn succeeded(out: Output, args: &[&str]) -> String {
    assert!(
        out.status.success(),
        "{args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("UTF-8 output")
}

/// The standard output of a successful run with `settings` and then `args`.
pub fn ok(settings: &[&str], args: &[&str]) -> String {
    succeeded(run(settings, args), args)
}

/// Check that a run of `args` failed the way the program promises: exit `code`, one line on
/// stderr that contains `message`, and no panic.
pub fn failed_in_one_line(out: &Output, args: &[&str], code: i32, message: &str) {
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

/// A fresh, empty folder `rubscope-{file}-{name}-{pid}` in the temporary directory, for one
/// test of one test file.
pub fn fresh_dir(file: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rubscope-{file}-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
