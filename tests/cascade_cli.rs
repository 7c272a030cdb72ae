//! `rubscope cascade` end to end: the CSV's header and grid, `--direction both`'s column, the
//! JSON, `-o`, and the one-line errors (the same as `rubscope sweep`'s) with their exit codes.

mod common;

use common::{QUICK, failed_in_one_line, ok, run};

/// A small grid: 3 ω in [3, 4].
const GRID: &[&str] = &["cascade", "--from", "3", "--to", "4", "--steps", "3"];

fn args(extra: &[&str]) -> Vec<&'static str> {
    GRID.iter()
        .chain(extra)
        .copied()
        .map(|s| &*Box::leak(s.to_string().into_boxed_str()))
        .collect()
}

#[test]
fn csv_has_the_header_a_line_per_omega_and_bin_and_a_strong_1x_line() {
    let out = ok(QUICK, &args(&[]));
    let mut lines = out.lines();
    assert_eq!(lines.next(), Some("omega,freq_over_omega,amplitude"));
    let rows: Vec<(f64, f64, f64)> = lines
        .map(|l| {
            let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            assert_eq!(f.len(), 3, "{l}");
            (f[0], f[1], f[2])
        })
        .collect();
    // 32 periods × 32 samples: 511 bins a side, no 0 bin, for each of ω = 3, 3.5, 4.
    assert_eq!(rows.len(), 3 * 1022);
    for (i, omega) in [3.0, 3.5, 4.0].into_iter().enumerate() {
        let row = &rows[i * 1022..(i + 1) * 1022];
        assert!(row.iter().all(|r| r.0 == omega));
        assert_eq!(row[0].1, -511.0 / 32.0);
        assert_eq!(row[1021].1, 511.0 / 32.0);
        assert!(row.iter().all(|r| r.1 != 0.0 && r.2 >= 0.0));
        // The unbalance drives the orbit at 1×: the strongest forward line of a period-1 motion
        // at these speeds (the sweep's section closes on one point there).
        let best = row
            .iter()
            .filter(|r| r.1 > 0.0)
            .max_by(|a, b| a.2.total_cmp(&b.2))
            .unwrap();
        assert_eq!(best.1, 1.0, "ω = {omega}");
    }
}

#[test]
fn both_directions_lead_with_a_direction_column_and_json_has_the_rows() {
    let out = ok(QUICK, &args(&["--direction", "both"]));
    assert!(out.starts_with("direction,omega,freq_over_omega,amplitude\nup,3,"));
    assert_eq!(out.lines().count(), 1 + 2 * 3 * 1022);
    assert!(out.lines().last().unwrap().starts_with("down,3,"));
    let json: serde_json::Value =
        serde_json::from_str(&ok(QUICK, &args(&["--format", "json"]))).unwrap();
    assert_eq!(json["rows"].as_array().unwrap().len(), 3);
    assert_eq!(json["freq_over_omega"].as_array().unwrap().len(), 1022);
    assert_eq!(json["rows"][2]["omega"], 4.0);
}

#[test]
fn output_goes_to_the_file_given() {
    let dir = common::fresh_dir("cascade_cli", "output");
    let file = dir.join("c.csv");
    let path = file.to_str().unwrap();
    let out = ok(QUICK, &args(&["-o", path]));
    assert!(out.is_empty());
    let text = std::fs::read_to_string(&file).unwrap();
    assert!(text.starts_with("omega,freq_over_omega,amplitude\n3,"));
}

#[test]
fn bad_grids_get_the_sweeps_one_line_errors() {
    // The grid `cascade` shares with `sweep`: the same words and exit codes from both.
    let shared: &[(&[&str], &str)] = &[
        (&["--steps", "0"], "--steps must be at least 2 (got 0)"),
        (
            &["--from", "5", "--to", "3"],
            "--from must be below --to (got --from = 5, --to = 3)",
        ),
        (
            &["--direction", "sideways"],
            "invalid value 'sideways' for '--direction",
        ),
    ];
    for (extra, message) in shared {
        for command in ["cascade", "sweep"] {
            let a: Vec<&str> = [command].iter().chain(*extra).copied().collect();
            failed_in_one_line(&run(QUICK, &a), &a, 2, message);
        }
    }
    // The cascade's own: its memory bound, and the format.
    let own: &[(&[&str], &str)] = &[
        (
            &["--steps", "9000", "--direction", "both"],
            "--steps must be at most 4892 for a cascade per direction (got 9000)",
        ),
        (&["--format", "xml"], "invalid value 'xml' for '--format"),
    ];
    for (extra, message) in own {
        let a: Vec<&str> = ["cascade"].iter().chain(*extra).copied().collect();
        failed_in_one_line(&run(QUICK, &a), &a, 2, message);
    }
}

#[test]
fn preset_and_set_are_taken_before_and_after_the_subcommand() {
    for a in [
        vec!["--set", "nope=1", "cascade"],
        vec!["cascade", "--set", "nope=1"],
    ] {
        failed_in_one_line(&run(&[], &a), &a, 1, "unknown key `nope`");
    }
    let a = ["cascade", "--preset", "no-such"];
    failed_in_one_line(&run(&[], &a), &a, 1, "unknown preset `no-such`");
}

/// `render cascade` and `figure cascade` hold both sweeps' cascades, as the explorer does: an
/// oversized grid is refused before anything is computed (it once failed after both sweeps, in
/// the panel, with exit 0), and so is a cascade at rest.
#[test]
fn render_and_figure_refuse_an_oversized_or_restful_cascade_up_front() {
    let big = ["--set", "sweep.steps=10000"];
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            [&big[..], &["render", "cascade"]].concat(),
            "sweep.steps must be at most 4892 for a cascade per direction (got 10000)",
        ),
        (
            [&big[..], &["figure", "cascade", "-o", "x.svg"]].concat(),
            "sweep.steps must be at most 4892 for a cascade per direction (got 10000)",
        ),
        (
            vec!["render", "cascade", "--branch", "rest"],
            "--branch rest: the cascade follows a continuation branch",
        ),
    ];
    for (a, message) in &cases {
        failed_in_one_line(&run(QUICK, a), a, 2, message);
    }
}
