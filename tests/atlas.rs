//! `rubscope atlas` end to end: the μ = 0.2 row is the sweep's branch, shards merge to the
//! unsharded bytes, a killed run resumes to the uninterrupted file, bad grids are one-line errors.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

mod common;

use common::{GRID, QUICK_SWEEP};

/// The binary with the short sweep transients ([`QUICK_SWEEP`]) and then `args`.
fn rubscope_command(args: &[&str]) -> Command {
    common::command(QUICK_SWEEP, args)
}

/// A run with the short sweep transients.
fn rubscope(args: &[&str]) -> Output {
    common::run(QUICK_SWEEP, args)
}

/// The output of a successful run with the short sweep transients.
fn ok(args: &[&str]) -> String {
    common::ok(QUICK_SWEEP, args)
}

/// A run with the short sweep transients that fails with exit `code` and a one-line `message`.
fn fails(args: &[&str], code: i32, message: &str) {
    common::failed_in_one_line(&rubscope(args), args, code, message);
}

/// A fresh, empty directory for one test.
fn scratch(name: &str) -> PathBuf {
    common::fresh_dir("atlas", name)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn atlas_args<'a>(extra: &[&'a str], out: &'a str) -> Vec<&'a str> {
    let mut a = vec!["atlas"];
    a.extend_from_slice(GRID);
    a.extend_from_slice(extra);
    a.extend_from_slice(&["-o", out]);
    a
}

#[test]
fn the_mu_0_2_row_is_the_sweeps_branch() {
    let dir = scratch("row");
    for direction in ["up", "down"] {
        let out = dir.join(format!("atlas-{direction}.csv"));
        ok(&[
            "atlas",
            "--x",
            "omega=3.4:6:14",
            "--y",
            "mu=0:0.4:3",
            "--direction",
            direction,
            "-o",
            s(&out),
        ]);
        let text = std::fs::read_to_string(&out).unwrap();
        let mut lines = text.lines();
        assert_eq!(
            lines.next(),
            Some(
                "x,y,class,period,r_min,r_max,lambda,k,contact_fraction,max_penetration,regime,whirl"
            )
        );
        let row: Vec<Vec<&str>> = lines
            .map(|l| l.split(',').collect::<Vec<_>>())
            .filter(|f| f[1] == "0.2")
            .collect();
        assert_eq!(row.len(), 14);
        let sweep: serde_json::Value = serde_json::from_str(&ok(&[
            "--set",
            "mu=0.2",
            "--set",
            "recording=every-period",
            "sweep",
            "--direction",
            direction,
            "--from",
            "3.4",
            "--to",
            "6",
            "--steps",
            "14",
            "--format",
            "json",
        ]))
        .unwrap();
        let steps = sweep["steps"].as_array().unwrap();
        assert_eq!(steps.len(), 14);
        let mut periodic = 0;
        let mut regimes = std::collections::BTreeSet::new();
        for step in steps {
            let omega = step["omega"].as_f64().unwrap();
            let cell = row
                .iter()
                .find(|f| f[0].parse::<f64>().unwrap() == omega)
                .unwrap_or_else(|| panic!("no cell at ω = {omega}"));
            let expected = match step["periodicity"].as_str().unwrap() {
                "not periodic" => ("aperiodic".to_string(), String::new()),
                p => (
                    "periodic".to_string(),
                    p.strip_prefix("period-").unwrap().to_string(),
                ),
            };
            assert_eq!(
                (cell[2].to_string(), cell[3].to_string()),
                expected,
                "{direction} ω = {omega}"
            );
            periodic += (cell[2] == "periodic") as usize;
            let r: Vec<f64> = step["r"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            let lo = r.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = r.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let (r_min, r_max): (f64, f64) = (cell[4].parse().unwrap(), cell[5].parse().unwrap());
            assert!(
                (r_min - lo).abs() < 1e-12 && (r_max - hi).abs() < 1e-12,
                "ω = {omega}"
            );
            assert_eq!((cell[6], cell[7]), ("", ""), "λ and K were not asked for");
            // The contact figures are the sweep's at the same ω: the regime and the whirl by
            // name, the fraction and the penetration to JSON's float parsing.
            assert_eq!(
                (cell[10], cell[11]),
                (
                    step["regime"].as_str().unwrap(),
                    step["whirl"].as_str().unwrap()
                ),
                "{direction} ω = {omega}"
            );
            for (col, key) in [(8, "contact_fraction"), (9, "max_penetration")] {
                let (a, b): (f64, f64) = (cell[col].parse().unwrap(), step[key].as_f64().unwrap());
                assert!(
                    (a - b).abs() <= 1e-12 * b.abs().max(1.0),
                    "{key} at ω = {omega}"
                );
            }
            regimes.insert(cell[10].to_string());
        }
        // The row crosses the paper's regimes: both periodic and non-periodic cells.
        assert!(
            periodic > 0 && periodic < 14,
            "{direction}: {periodic} periodic cells"
        );
        println!("{direction}: regimes on the μ = 0.2 row {regimes:?}");
    }
}

#[test]
fn sharded_and_merged_equals_unsharded_byte_for_byte() {
    let dir = scratch("shards");
    for format in ["csv", "json"] {
        let whole = dir.join(format!("whole.{format}"));
        ok(&atlas_args(&["--format", format], s(&whole)));
        let expected = std::fs::read(&whole).unwrap();
        let counts: &[usize] = if format == "csv" { &[1, 3, 7] } else { &[3] };
        for &n in counts {
            let mut shards = Vec::new();
            for i in 0..n {
                let shard = dir.join(format!("shard-{n}-{i}.{format}"));
                let spec = format!("{i}/{n}");
                let threads = if i % 2 == 0 { "1" } else { "2" };
                ok(&atlas_args(
                    &["--format", format, "--shard", &spec, "--threads", threads],
                    s(&shard),
                ));
                shards.push(shard);
            }
            let merged = dir.join(format!("merged-{n}.{format}"));
            let mut args = vec!["atlas", "merge"];
            // Merge order does not matter.
            args.extend(shards.iter().rev().map(|p| s(p)));
            args.extend(["-o", s(&merged)]);
            ok(&args);
            assert!(
                std::fs::read(&merged).unwrap() == expected,
                "{format}, {n} shards: the merged file differs from the unsharded one"
            );
            // The same shards named in a list file, by paths relative to the list's folder.
            let list = dir.join(format!("list-{n}.{format}.txt"));
            let names: String = (0..n)
                .map(|i| format!("shard-{n}-{i}.{format}\n"))
                .collect();
            std::fs::write(&list, names).unwrap();
            let listed = dir.join(format!("listed-{n}.{format}"));
            ok(&["atlas", "merge", "--list", s(&list), "-o", s(&listed)]);
            assert!(
                std::fs::read(&listed).unwrap() == expected,
                "{format}, {n} shards from --list: the merged file differs from the unsharded one"
            );
        }
    }
    // The unsharded file has every row once, in row order.
    let text = std::fs::read_to_string(dir.join("whole.csv")).unwrap();
    let ys: Vec<&str> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap())
        .collect();
    assert_eq!(ys.len(), 6 * 8);
    let mut sorted = ys.clone();
    sorted.sort_by(|a, b| a.parse::<f64>().unwrap().total_cmp(&b.parse().unwrap()));
    assert_eq!(ys, sorted);
}

#[test]
fn a_killed_run_resumed_ends_with_the_uninterrupted_file() {
    let dir = scratch("resume");
    let grid = [
        "--x",
        "omega=3.5:5.5:8",
        "--y",
        "mu=0:0.4:40",
        "--threads",
        "1",
    ];
    let whole = dir.join("whole.csv");
    let mut args = vec!["atlas"];
    args.extend(grid);
    args.extend(["-o", s(&whole)]);
    ok(&args);

    let resumed = dir.join("resumed.csv");
    let mut args = vec!["atlas"];
    args.extend(grid);
    args.extend(["-o", s(&resumed)]);
    let mut child = rubscope_command(&args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    let lines = || std::fs::read(&resumed).map_or(0, |b| b.iter().filter(|&&c| c == b'\n').count());
    // The header and three rows of 8 cells.
    while lines() < 1 + 3 * 8 {
        assert!(Instant::now() < deadline, "no rows within 120 s");
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let killed = std::fs::read(&resumed).unwrap();
    let full = std::fs::read(&whole).unwrap();
    assert!(
        killed.len() < full.len(),
        "the run ended before it was killed"
    );
    // What a kill during a write leaves: the start of a row without its end.
    let mut torn = killed.clone();
    torn.extend_from_slice(b"3.5,0.3,periodic,1,0.98");
    std::fs::write(&resumed, &torn).unwrap();

    let out = rubscope(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("dropped a half-written row"));
    assert!(
        std::fs::read(&resumed).unwrap() == std::fs::read(&whole).unwrap(),
        "the resumed file differs from the uninterrupted one"
    );
    // A rerun of a finished atlas computes nothing and changes nothing.
    ok(&args);
    assert!(std::fs::read(&resumed).unwrap() == std::fs::read(&whole).unwrap());
}

#[test]
fn bad_grids_and_foreign_shards_are_one_line_errors() {
    let dir = scratch("bad");
    let out = dir.join("a.csv");
    let o = s(&out);
    fails(
        &[
            "atlas",
            "--x",
            "omega=2:6.5:0",
            "--y",
            "mu=0:0.4:3",
            "-o",
            o,
        ],
        2,
        "--x: COUNT must be in 1..=",
    );
    fails(
        &[
            "atlas",
            "--x",
            "omega=6.5:2:10",
            "--y",
            "mu=0:0.4:3",
            "-o",
            o,
        ],
        2,
        "FROM must be below TO",
    );
    fails(
        &[
            "atlas",
            "--x",
            "omega=2:6.5:10",
            "--y",
            "mu=0.4:0.4:3",
            "-o",
            o,
        ],
        2,
        "--y: FROM must be below TO",
    );
    // A grid above the cap (each axis within its own limit) is refused before anything starts.
    fails(
        &[
            "atlas",
            "--x",
            "omega=2:6.5:100000",
            "--y",
            "mu=0:0.4:100000",
            "-o",
            o,
        ],
        2,
        "--x/--y: the grid has 100000 × 100000 = 10000000000 cells, above the cap of 100000000",
    );
    assert!(!out.exists(), "nothing written for a refused grid");
    // A thread count far beyond any machine's (a typo) is refused before any thread starts.
    fails(
        &[
            "atlas",
            "--x",
            "omega=2:6.5:3",
            "--y",
            "mu=0:0.4:3",
            "--threads",
            "100000",
            "-o",
            o,
        ],
        2,
        "--threads must be in 0..=1024",
    );
    fails(
        &[
            "atlas",
            "--x",
            "omega=2:6.5:10",
            "--y",
            "friction=0:0.4:3",
            "-o",
            o,
        ],
        2,
        "unknown parameter `friction`",
    );
    fails(
        &[
            "atlas",
            "--x",
            "omega=2:6.5:10",
            "--y",
            "omega=3:4:3",
            "-o",
            o,
        ],
        2,
        "both vary `omega`",
    );
    fails(
        &["atlas", "--x", "omega=2:6.5", "--y", "mu=0:0.4:3", "-o", o],
        2,
        "NAME=FROM:TO:COUNT",
    );
    fails(
        &["atlas", "--y", "mu=0:0.4:3", "-o", o],
        2,
        "atlas needs --x",
    );
    fails(
        &["atlas", "--x", "omega=2:6.5:10", "--y", "mu=0:0.4:3"],
        2,
        "needs -o FILE",
    );
    fails(
        &[
            "atlas",
            "--x",
            "omega=2:6.5:10",
            "--y",
            "mu=0:0.4:3",
            "--shard",
            "3/3",
            "-o",
            o,
        ],
        2,
        "--shard 3/3",
    );
    fails(
        &[
            "atlas",
            "--x",
            "omega=2:6.5:10",
            "--y",
            "mu=0:0.4:3",
            "--shard",
            "1/0",
            "-o",
            o,
        ],
        2,
        "--shard",
    );
    fails(
        &[
            "atlas",
            "--x",
            "omega=2:6.5:10",
            "--y",
            "mu=0:0.4:3",
            "--direction",
            "both",
            "-o",
            o,
        ],
        2,
        "--direction must be up or down",
    );
    fails(
        &[
            "atlas",
            "--x",
            "omega=2:6.5:10",
            "--y",
            "mu=0:0.4:3",
            "--slurm",
            "4",
            "-o",
            o,
        ],
        2,
        "--slurm N must be in 1..=3",
    );
    // --slurm -o must name a file: a folder is refused up front, not by the merge at the end.
    let folder = format!("{}/", s(&dir));
    for o in ["/", "..", ".", folder.as_str(), s(&dir)] {
        fails(
            &atlas_args(&["--slurm", "2"], o),
            2,
            "--slurm needs a file name for the merged atlas",
        );
    }
    assert!(!out.exists(), "a failed command left a file");

    // Shards of different grids do not merge; a missing shard is named as such.
    let a0 = dir.join("a0.csv");
    let a1 = dir.join("a1.csv");
    let b1 = dir.join("b1.csv");
    ok(&atlas_args(&["--shard", "0/2"], s(&a0)));
    ok(&atlas_args(&["--shard", "1/2"], s(&a1)));
    ok(&[
        "atlas",
        "--x",
        "omega=3.5:5.5:7",
        "--y",
        "mu=0:0.35:8",
        "--shard",
        "1/2",
        "-o",
        s(&b1),
    ]);
    let m = dir.join("m.csv");
    fails(
        &["atlas", "merge", s(&a0), s(&b1), "-o", s(&m)],
        1,
        "is a shard of another atlas",
    );
    fails(
        &["atlas", "merge", s(&a0), "-o", s(&m)],
        1,
        "4 of 8 rows are missing",
    );
    fails(
        &["atlas", "merge", s(&a0), s(&a1), s(&a1), "-o", s(&m)],
        1,
        "is in both",
    );
    // Neither a shard nor a shard's sidecar is overwritten by the merged file or its sidecar.
    let a0_side = format!("{}.meta.json", s(&a0));
    for o in [s(&a0), a0_side.as_str()] {
        fails(
            &["atlas", "merge", s(&a0), s(&a1), "-o", o],
            2,
            "a shard being merged or its sidecar",
        );
    }
    fails(
        &[
            "atlas",
            "merge",
            s(&a0),
            s(&dir.join("none.csv")),
            "-o",
            s(&m),
        ],
        1,
        "sidecar",
    );
    assert!(!m.exists());
    // Another preset in the same file is not resumed into it.
    fails(
        &[
            "--set",
            "gamma=1",
            "atlas",
            "--x",
            "omega=3.5:5.5:6",
            "--y",
            "mu=0:0.35:8",
            "--shard",
            "0/2",
            "-o",
            s(&a0),
        ],
        1,
        "holds another atlas",
    );
    // ... and merged correct shards still merge.
    ok(&["atlas", "merge", s(&a0), s(&a1), "-o", s(&m)]);
}

/// The estimate line on stderr (the first line it prints), then the run is killed.
fn first_stderr_line_then_kill(args: &[&str]) -> String {
    use std::io::BufRead;
    let mut child = rubscope_command(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    std::io::BufReader::new(child.stderr.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    child.kill().unwrap();
    child.wait().unwrap();
    line
}

#[test]
fn a_long_atlas_says_what_it_will_cost_before_it_starts() {
    let dir = scratch("estimate");
    // 1000 × 1000 cells of 40 + 16 periods (QUICK_SWEEP) on 2 threads: 5.6e7 periods, some 47 min
    // CPU at the estimate's rate; a tenth of the rows for shard 3/10.
    let whole = dir.join("whole.csv");
    let line = first_stderr_line_then_kill(&[
        "atlas",
        "--x",
        "omega=2:6.5:1000",
        "--y",
        "mu=0:0.4:1000",
        "--threads",
        "2",
        "-o",
        s(&whole),
    ]);
    assert!(
        line.starts_with("rubscope: atlas 1000000 cells on 2 threads, up to 56 periods a cell"),
        "{line}"
    );
    assert!(line.contains("CPU") && line.contains("wall"), "{line}");
    let shard = dir.join("shard.csv");
    let line = first_stderr_line_then_kill(&[
        "atlas",
        "--x",
        "omega=2:6.5:1000",
        "--y",
        "mu=0:0.4:1000",
        "--threads",
        "2",
        "--shard",
        "3/10",
        "-o",
        s(&shard),
    ]);
    assert!(
        line.starts_with("rubscope: atlas shard 3/10: 100000 cells on 2 threads"),
        "{line}"
    );
    // A small atlas says nothing of its cost.
    let small = dir.join("small.csv");
    let out = rubscope(&atlas_args(&[], s(&small)));
    assert!(out.status.success());
    assert!(
        !String::from_utf8_lossy(&out.stderr).contains("at most about"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The Slurm script names the estimate of its largest task (⌈8 / 3⌉ rows of 6 cells).
    let script = ok(&atlas_args(&["--slurm", "3"], s(&dir.join("s.csv"))));
    assert!(
        script.contains("# Estimate for the largest task: 18 cells on 1 thread, up to 56 periods"),
        "{script}"
    );
}

#[test]
fn the_slurm_script_chains_an_array_and_a_merge() {
    let dir = scratch("slurm-script");
    let out = dir.join("atlas.csv");
    let script = ok(&atlas_args(&["--slurm", "4"], s(&out)));
    for needle in [
        "sbatch --parsable --array=0-3",
        "--dependency=afterok:\"$array\"",
        "--shard \"$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT\"",
        "atlas merge --list",
        "shards.list",
        "preset.toml",
        "--x 'omega=3.5:5.5:6' --y 'mu=0:0.35:8' --direction up",
    ] {
        assert!(
            script.contains(needle),
            "the script lacks {needle:?}:\n{script}"
        );
    }
    // The preset (with the --set values) and the list of the 4 shards are files beside the
    // output, which the script names.
    let shards = dir.join("atlas.csv.shards");
    let preset = std::fs::read_to_string(shards.join("preset.toml")).unwrap();
    assert!(preset.contains("transient_periods = 40"), "{preset}");
    assert!(!script.contains("transient_periods"), "{script}");
    let list = std::fs::read_to_string(shards.join("shards.list")).unwrap();
    let expected: String = (0..4)
        .map(|i| format!("{}/shard-{i}.csv\n", shards.display()))
        .collect();
    assert_eq!(list, expected);
    let path = dir.join("submit.sh");
    std::fs::write(&path, &script).unwrap();
    let check = Command::new("bash").arg("-n").arg(&path).output().unwrap();
    assert!(
        check.status.success(),
        "{}",
        String::from_utf8_lossy(&check.stderr)
    );
    assert!(!out.exists(), "--slurm computes nothing");
}

#[test]
fn show_prints_one_letter_per_cell_bottom_row_first_in_y() {
    let dir = scratch("show");
    let out = dir.join("a.csv");
    ok(&atlas_args(&[], s(&out)));
    let text = std::fs::read_to_string(&out).unwrap();
    let letters = |y: &str| -> String {
        text.lines()
            .skip(1)
            .map(|l| l.split(',').collect::<Vec<_>>())
            .filter(|f| f[1] == y)
            .map(|f| match f[2] {
                "periodic" => f[3].chars().next().unwrap(),
                "quasi-periodic" => 'q',
                "chaotic" => 'c',
                "aperiodic" => 'a',
                "diverged" => 'x',
                _ => '!',
            })
            .collect()
    };
    let map = ok(&["atlas", "show", s(&out), "--width", "60", "--height", "12"]);
    let lines: Vec<&str> = map.lines().collect();
    println!("{map}");
    // 8 rows of y (μ = 0.35 at the top, 0 at the bottom), the x axis, the legend (wrapped on two
    // lines at 60 columns, not cut).
    assert_eq!(lines.len(), 11, "{map}");
    assert!(lines[10].ends_with("· not computed"), "{map}");
    assert!(
        lines[0].starts_with("mu 0.35") && lines[0].ends_with(&letters("0.35")),
        "{map}"
    );
    assert!(lines[7].ends_with(&letters("0")), "{map}");
    assert!(lines[9].starts_with("period 1-9"));
    fails(&["atlas", "show", s(&dir.join("none.csv"))], 1, "sidecar");
}

#[test]
fn lyapunov_and_k_classify_the_papers_chaotic_case() {
    // The paper's chaotic case ω = 5.5, μ = 0.2: λ ≈ +0.5 (README), K ≈ 1. Full transients,
    // a shorter 0-1 series.
    let dir = scratch("chaos");
    let out = dir.join("a.csv");
    let args = [
        "--set",
        "sweep.transient_periods=300",
        "--set",
        "sweep.record_periods=200",
        "--set",
        "zero_one.samples=8000",
        "--set",
        "n_cut=800",
        "--set",
        "c_count=20",
        "atlas",
        "--x",
        "omega=5.45:5.5:2",
        "--y",
        "mu=0.15:0.2:2",
        "--lyapunov",
        "--zero-one",
        "-o",
        s(&out),
    ];
    ok(&args);
    let text = std::fs::read_to_string(&out).unwrap();
    let cell = text
        .lines()
        .find(|l| l.starts_with("5.5,0.2,"))
        .expect("the cell ω = 5.5, μ = 0.2");
    let f: Vec<&str> = cell.split(',').collect();
    let (lambda, k): (f64, f64) = (f[6].parse().unwrap(), f[7].parse().unwrap());
    assert_eq!(f[2], "chaotic", "{cell}");
    assert!((0.3..0.7).contains(&lambda), "λ = {lambda}");
    assert!(k > 0.8, "K = {k}");
    // Every cell obeys the stated rule.
    for l in text.lines().skip(1) {
        let f: Vec<&str> = l.split(',').collect();
        let lambda: f64 = f[6].parse().unwrap();
        // |λ| ≤ 0.02 is quasi-periodic only with a torus in the section, which the file does not
        // record: there either class obeys the rule.
        let expected: &[&str] = if f[3].is_empty() {
            if lambda > 0.02 {
                &["chaotic"]
            } else if lambda >= -0.02 {
                &["quasi-periodic", "aperiodic"]
            } else {
                &["aperiodic"]
            }
        } else {
            &["periodic"]
        };
        assert!(expected.contains(&f[2]), "{l}");
    }
    fails(
        &[
            "atlas",
            "--x",
            "omega=5:5.5:2",
            "--y",
            "mu=0:0.2:2",
            "--lyapunov",
            "--lyapunov-intervals",
            "0",
            "-o",
            s(&out),
        ],
        2,
        "--lyapunov-intervals must be in 1..=",
    );
}

#[test]
fn the_explorers_atlas_job_computes_the_command_lines_rows() {
    use rubscope::analysis::atlas::{AtlasGrid, AtlasRow, Axis, CSV_HEADER};
    use rubscope::analysis::sweep::Direction;
    use rubscope::session::atlas::explorer_atlas;
    use rubscope::simulate::CancelToken;
    use rubscope::worker::{Job, Report, Request, run_job};
    let dir = scratch("explorer");
    let out = dir.join("cli.csv");
    ok(&atlas_args(&[], s(&out)));
    // The explorer's parameters: the paper's, with the QUICK_SWEEP transients; its cursor elsewhere
    // (the atlas does not depend on it).
    let mut preset = rubscope::preset::Preset::default();
    preset.sweep.transient_periods = 40;
    preset.sweep.record_periods = 16;
    preset.model.omega = 4.9;
    preset.model.mu = 0.3;
    let grid = AtlasGrid {
        x: Axis::parse("--x", GRID[1]).unwrap(),
        y: Axis::parse("--y", GRID[3]).unwrap(),
    };
    let atlas = explorer_atlas(&preset, grid, Direction::Up, false);
    let rows = std::sync::Mutex::new(Vec::<AtlasRow>::new());
    run_job(
        Request {
            generation: 1,
            job: Job::Atlas {
                atlas: Box::new(atlas),
                rows: vec![0, 4, 2, 6, 1, 3, 5, 7],
                threads: 2,
            },
        },
        &CancelToken::new(),
        &|u| {
            match u.report {
                Report::AtlasRow(row) => rows.lock().unwrap().push(*row),
                Report::Failed { message } => panic!("{message}"),
                _ => {}
            }
            true
        },
    );
    let mut rows = rows.into_inner().unwrap();
    rows.sort_by_key(|r| r.index);
    let mut csv = format!("{CSV_HEADER}\n");
    rows.iter().for_each(|r| csv.push_str(&r.to_csv()));
    assert_eq!(rows.len(), 8);
    assert_eq!(csv, std::fs::read_to_string(&out).unwrap());
}

#[test]
fn render_atlas_draws_the_explorers_atlas_as_letters_with_its_legend() {
    let map = ok(&["render", "atlas", "--width", "60", "--height", "14"]);
    println!("{map}");
    let lines: Vec<&str> = map.lines().collect();
    assert!(lines[0].contains("Chaos atlas ω × μ · up branch"), "{map}");
    assert!(
        lines[1].starts_with("│+ ω ") && lines[1].contains("μ "),
        "{map}"
    );
    assert!(
        map.contains("period 1-9") && map.contains("· not computed"),
        "{map}"
    );
    // Complete: every cell a class (the period-1 orbit of low ω at the left edge).
    let bottom = lines.iter().find(|l| l.contains("│  0 ")).unwrap();
    assert!(bottom.contains("111") && !bottom.contains('·'), "{map}");
    fails(
        &["render", "atlas", "--branch", "rest"],
        1,
        "use --branch up or down",
    );
}

/// The kind of file at `path` (not following a symbolic link).
fn kind(path: &Path) -> std::fs::FileType {
    std::fs::symlink_metadata(path).unwrap().file_type()
}

/// `atlas merge -o` and `figure -o` never replace a device, a FIFO or a symbolic link with a
/// regular file: /dev/null stays a device (figure writes into it, an atlas refuses it), a
/// symbolic link stays a link to the file written, a FIFO is refused as an atlas file (without
/// blocking on it), a folder is refused; and a failed write leaves no temporary file behind.
#[test]
fn atlas_and_figure_outputs_are_written_by_the_one_atomic_writer() {
    use std::os::unix::fs::FileTypeExt;
    let dir = scratch("writers");
    let a0 = dir.join("a0.csv");
    let a1 = dir.join("a1.csv");
    ok(&atlas_args(&["--shard", "0/2"], s(&a0)));
    ok(&atlas_args(&["--shard", "1/2"], s(&a1)));
    let merge = |o: &str| rubscope(&["atlas", "merge", s(&a0), s(&a1), "-o", o]);
    // The atlas must be a regular file: /dev/null is refused, and stays a device.
    let out = merge("/dev/null");
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("/dev/null") && err.trim().lines().count() == 1,
        "{err}"
    );
    assert!(kind(Path::new("/dev/null")).is_char_device());
    // A FIFO as the merged atlas: refused at once, not waited on, and still a FIFO.
    let fifo = dir.join("fifo.csv");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let mut child = rubscope_command(&["atlas", "merge", s(&a0), s(&a1), "-o", s(&fifo)])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(20);
    let status = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break st;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("atlas merge -o FIFO hangs");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    assert_eq!(status.code(), Some(1));
    assert!(kind(&fifo).is_fifo(), "the FIFO was replaced");
    // A symbolic link: the file it points to is written, the link stays.
    let real = dir.join("real.csv");
    let link = dir.join("link.csv");
    std::fs::write(&real, "an older file\n").unwrap();
    std::os::unix::fs::symlink(&real, &link).unwrap();
    assert!(merge(s(&link)).status.success());
    assert!(kind(&link).is_symlink(), "the link was replaced");
    let whole = dir.join("whole.csv");
    ok(&atlas_args(&[], s(&whole)));
    assert_eq!(
        std::fs::read(&real).unwrap(),
        std::fs::read(&whole).unwrap()
    );
    // A folder is refused.
    let out = merge(s(&dir));
    assert_eq!(out.status.code(), Some(1));
    // figure -o a link to /dev/null writes into the device; -o a link to a file writes the
    // file it points to. Both links stay links.
    let fig = |o: &str| rubscope(&["figure", "phase", "-o", o]);
    let null_link = dir.join("null.svg");
    std::os::unix::fs::symlink("/dev/null", &null_link).unwrap();
    let out = fig(s(&null_link));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(kind(&null_link).is_symlink());
    assert!(kind(Path::new("/dev/null")).is_char_device());
    let svg = dir.join("fig.svg");
    let svg_link = dir.join("fig-link.svg");
    std::fs::write(&svg, "an older file\n").unwrap();
    std::os::unix::fs::symlink(&svg, &svg_link).unwrap();
    let out = fig(s(&svg_link));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(kind(&svg_link).is_symlink());
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    // Nothing but what was asked for: no temporary file is left.
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp"))
        .collect();
    assert!(names.is_empty(), "{names:?}");
}

/// Two runs on one -o at once: the second is refused with a one-line error while the first
/// holds the file's lock, and the first ends with the file an uninterrupted run writes, its
/// sidecar complete.
#[test]
fn a_second_writer_of_one_atlas_file_is_refused() {
    let dir = scratch("lock");
    let out = dir.join("a.csv");
    let reference = dir.join("reference.csv");
    // About a second or more on one thread: long enough to start a second run meanwhile.
    let grid = [
        "--x",
        "omega=3.5:5.5:24",
        "--y",
        "mu=0:0.35:16",
        "--threads",
        "1",
    ];
    let args = |o: &Path| {
        let mut a = vec!["atlas"];
        a.extend_from_slice(&grid);
        a.extend(["-o", s(o)]);
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let first_args = args(&out);
    let first_args: Vec<&str> = first_args.iter().map(String::as_str).collect();
    let mut first = rubscope_command(&first_args)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The sidecar is written once the lock is held.
    let side = dir.join("a.csv.meta.json");
    let deadline = Instant::now() + Duration::from_secs(30);
    while !side.exists() {
        assert!(Instant::now() < deadline, "no sidecar after 30 s");
        std::thread::sleep(Duration::from_millis(5));
    }
    let second = rubscope(&first_args);
    let first_status = first.wait().unwrap();
    assert!(first_status.success(), "the first run failed");
    let err = String::from_utf8_lossy(&second.stderr);
    if second.status.success() {
        // The first run ended before the second started: it found the atlas finished.
        eprintln!("the first run ended before the second began; the lock was not exercised");
    } else {
        assert_eq!(second.status.code(), Some(1), "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(
            err.contains("is being written by another rubscope atlas run"),
            "{err}"
        );
    }
    let reference_args = args(&reference);
    ok(&reference_args
        .iter()
        .map(String::as_str)
        .collect::<Vec<_>>());
    assert_eq!(
        std::fs::read(&out).unwrap(),
        std::fs::read(&reference).unwrap()
    );
    let meta = std::fs::read_to_string(&side).unwrap();
    assert!(meta.contains("\"complete\":true"), "{meta}");
}

/// A finished atlas file and sidecar, for the corrupted variants below.
fn finished_atlas(dir: &Path) -> (PathBuf, String, String) {
    let path = dir.join("a.csv");
    ok(&atlas_args(&[], s(&path)));
    let text = std::fs::read_to_string(&path).unwrap();
    let side = std::fs::read_to_string(dir.join("a.csv.meta.json")).unwrap();
    (path, text, side)
}

/// Atlas files and sidecars are read as any input: a sidecar whose grid breaks a new run's rules
/// (x count 0, y count 2⁶³, 10¹², 10⁸), a FIFO or /dev/zero (behind a link) as atlas file or
/// sidecar, and edited cells (class "garbage", period −1, NaN or inf in r) are each refused by
/// `atlas show`, `atlas merge` and a resumed run with a one-line error, at once.
#[test]
fn corrupted_atlas_files_and_sidecars_are_one_line_errors() {
    let dir = scratch("corrupt");
    let (path, text, side) = finished_atlas(&dir);
    let side_path = dir.join("a.csv.meta.json");
    let merged = dir.join("m.csv");
    let check = |what: &str, needle: &str| {
        for args in [
            vec!["atlas", "show", s(&path)],
            vec!["atlas", "merge", s(&path), "-o", s(&merged)],
            atlas_args(&[], s(&path)),
        ] {
            let started = Instant::now();
            let out = rubscope(&args);
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(1), "{what}: {args:?}: {err}");
            assert_eq!(err.trim().lines().count(), 1, "{what}: {args:?}: {err}");
            // A resumed run compares the sidecar with its own command first.
            assert!(
                err.contains(needle)
                    || (args[1] != "show"
                        && args[1] != "merge"
                        && err.contains("holds another atlas")),
                "{what}: {args:?}: {err:?} lacks {needle:?}"
            );
            assert!(
                started.elapsed() < Duration::from_secs(20),
                "{what}: {args:?} took {:?}",
                started.elapsed()
            );
        }
        assert!(!merged.exists(), "{what}: a merged file was written");
    };
    let count = "\"count\":8";
    assert!(side.contains(count), "{side}");
    for bad in ["0", "9223372036854775808", "1000000000000", "100000000"] {
        std::fs::write(
            &side_path,
            side.replacen(count, &format!("\"count\":{bad}"), 1),
        )
        .unwrap();
        check(&format!("y count {bad}"), "the sidecar has no valid grid");
    }
    std::fs::write(&side_path, side.replacen("\"count\":6", "\"count\":0", 1)).unwrap();
    check("x count 0", "the sidecar has no valid grid");
    // A FIFO or /dev/zero behind a link as the sidecar, then as the atlas file.
    std::fs::remove_file(&side_path).unwrap();
    assert!(
        Command::new("mkfifo")
            .arg(&side_path)
            .status()
            .unwrap()
            .success()
    );
    check("a FIFO sidecar", "not a regular file");
    std::fs::remove_file(&side_path).unwrap();
    std::os::unix::fs::symlink("/dev/zero", &side_path).unwrap();
    check("/dev/zero as the sidecar", "not a regular file");
    std::fs::remove_file(&side_path).unwrap();
    std::fs::write(&side_path, &side).unwrap();
    std::fs::remove_file(&path).unwrap();
    std::os::unix::fs::symlink("/dev/zero", &path).unwrap();
    check("/dev/zero as the atlas", "not a regular file");
    std::fs::remove_file(&path).unwrap();
    // Edited cells in a "complete" file.
    let line = text.lines().nth(1).unwrap().to_string();
    let fields: Vec<&str> = line.split(',').collect();
    let edit = |i: usize, v: &str| {
        let mut f = fields.clone();
        f[i] = v;
        text.replacen(&line, &f.join(","), 1)
    };
    for (edited, what) in [
        (edit(2, "garbage"), "class garbage"),
        (edit(3, "-1"), "period -1"),
        (edit(4, "NaN"), "r_min NaN"),
        (edit(5, "inf"), "r_max inf"),
    ] {
        std::fs::write(&path, edited).unwrap();
        check(what, "not a row of this atlas");
    }
}

/// Smaller atlas items: y values that print the same are refused before the run; `--bench` and
/// `--slurm` with a failing stdout end with a one-line error, not a panic; a half-written row's
/// path is printed without raw control characters.
#[test]
fn colliding_values_failing_streams_and_hostile_paths_are_handled() {
    let dir = scratch("small");
    let out = dir.join("a.csv");
    // μ from 0.3 to the next f64 above it: 5 values within one ulp, so two of them print alike.
    let one_ulp = format!("mu=0.3:{}:5", 0.3f64.next_up());
    fails(
        &[
            "atlas",
            "--x",
            "omega=3.5:5.5:6",
            "--y",
            &one_ulp,
            "-o",
            s(&out),
        ],
        2,
        "two of its values are both written",
    );
    assert!(!out.exists());
    let full = || {
        std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap()
    };
    for args in [
        vec![
            "atlas",
            "--bench",
            "--x",
            "omega=3.5:5.5:3",
            "--y",
            "mu=0:0.35:2",
        ],
        atlas_args(&["--slurm", "2"], s(&out)),
    ] {
        let o = rubscope_command(&args).stdout(full()).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains("No space left on device"), "{err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    // A half-written last row in a file whose name holds an escape sequence.
    let hostile = dir.join("a\u{1b}[2J.csv");
    ok(&atlas_args(&["--shard", "0/2"], s(&hostile)));
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(&hostile)
        .unwrap();
    std::io::Write::write_all(&mut f, b"3.5,0.05,peri").unwrap();
    drop(f);
    let o = rubscope(&atlas_args(&["--shard", "0/2"], s(&hostile)));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("dropped a half-written row"), "{err}");
    assert!(!err.contains('\u{1b}'), "{err:?}");
}

/// The letter a contact column's value gets in `atlas show --field` (written from the legend's
/// rules, independently of the map's code): the regime's N P F R, the whirl's f b m, the
/// contact fraction's tenth (`-` none, `#` all the time), the penetration's decade k with
/// 10^−k ≤ r − 1 < 10^−(k−1) (1 for ≥ 0.1, 6 below 1e-5; `-` none).
fn field_letter(column: usize, v: &str) -> char {
    match (column, v) {
        (_, "") => '?',
        (10, "no-contact") => 'N',
        (10, "partial-rub") => 'P',
        (10, "full-annular-rub") => 'F',
        (10, "resting-contact") => 'R',
        (11, "forward") => 'f',
        (11, "backward") => 'b',
        (11, "mixed") => 'm',
        (8, f) => {
            let f: f64 = f.parse().unwrap();
            if f == 0.0 {
                '-'
            } else if f == 1.0 {
                '#'
            } else {
                char::from(b'0' + (10.0 * f) as u8)
            }
        }
        (9, p) => {
            let p: f64 = p.parse().unwrap();
            if p == 0.0 {
                return '-';
            }
            // The decade by comparison, not by a logarithm.
            let k = (1..6u8)
                .find(|&k| p >= 10f64.powi(-i32::from(k)))
                .unwrap_or(6);
            char::from(b'0' + k)
        }
        _ => panic!("column {column}: {v}"),
    }
}

/// `atlas show --field`: each contact field of a file drawn as the letters its columns say,
/// with its legend; a file written before the contact columns is shown by class (the same map)
/// but refused as a contact field, resumed or merged, in one line; an unknown `--field` is a
/// one-line error naming the flag and its values, and `render atlas --field` titles the field.
#[test]
fn show_draws_the_contact_fields_and_old_files_are_refused_in_one_line() {
    let dir = scratch("fields");
    let (path, text, side) = finished_atlas(&dir);
    let rows: Vec<Vec<&str>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert!(rows.iter().all(|f| f.len() == 12), "{text}");
    let shown = |field: &str| ok(&["atlas", "show", s(&path), "--field", field]);
    let mut seen = String::new();
    for (field, column, legend) in [
        ("regime", 10, "F full annular"),
        ("whirl", 11, "b BACKWARD whirl"),
        ("contact-fraction", 8, "0-9 tenths in contact"),
        ("penetration", 9, "1-6 decade of r − 1: 1 ≥ 0.1"),
    ] {
        let map = shown(field);
        println!("{map}");
        let lines: Vec<&str> = map.lines().collect();
        // 8 rows of y, top (μ = 0.35) first; each ends with the row's 6 letters.
        for (t, y) in ["0.35", "0.3", "0.25", "0.2", "0.15", "0.1", "0.05", "0"]
            .iter()
            .enumerate()
        {
            let want: String = rows
                .iter()
                .filter(|f| f[1] == *y)
                .map(|f| field_letter(column, f[column]))
                .collect();
            assert!(
                lines[t].ends_with(&want),
                "{field} μ = {y}: want {want}\n{map}"
            );
            seen.push_str(&want);
        }
        assert!(map.contains(legend), "{field}: {map}");
        assert!(map.contains("· not computed"), "{field}: {map}");
    }
    // The grid (partial rub throughout) crosses whirls and tenths of contact: the letters
    // checked are not all one.
    let distinct = |col: usize| {
        let v: std::collections::BTreeSet<char> =
            rows.iter().map(|f| field_letter(col, f[col])).collect();
        v.len()
    };
    println!("letters {seen}");
    assert!(distinct(11) >= 2 && distinct(8) >= 2, "{seen}");

    // The same atlas as a file written before the contact columns.
    let old = dir.join("old.csv");
    let legacy: String = text
        .lines()
        .map(|l| l.split(',').take(8).collect::<Vec<_>>().join(",") + "\n")
        .collect();
    assert!(legacy.starts_with("x,y,class,period,r_min,r_max,lambda,k\n"));
    std::fs::write(&old, &legacy).unwrap();
    std::fs::write(dir.join("old.csv.meta.json"), &side).unwrap();
    assert_eq!(
        ok(&["atlas", "show", s(&old)]),
        ok(&["atlas", "show", s(&path)]),
        "the class map of an old file is the new file's"
    );
    let merged = dir.join("m.csv");
    for args in [
        vec!["atlas", "show", s(&old), "--field", "regime"],
        vec!["atlas", "merge", s(&old), "-o", s(&merged)],
        atlas_args(&[], s(&old)),
    ] {
        fails(&args, 1, "predates the contact columns");
    }
    assert!(!merged.exists());
    assert_eq!(
        std::fs::read_to_string(&old).unwrap(),
        legacy,
        "left as it was"
    );

    // Bad flags.
    fails(
        &["atlas", "show", s(&path), "--field", "regimes"],
        2,
        "--field",
    );
    let out = rubscope(&["atlas", "show", s(&path), "--field", "regimes"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        [
            "class",
            "regime",
            "whirl",
            "contact-fraction",
            "penetration"
        ]
        .iter()
        .all(|v| err.contains(v)),
        "{err}"
    );
    fails(
        &["render", "params", "--field", "regime"],
        2,
        "--field is the atlas map's",
    );
    let map = ok(&[
        "render", "atlas", "--field", "whirl", "--width", "40", "--height", "10",
    ]);
    println!("{map}");
    let title = map.lines().next().unwrap().to_lowercase();
    assert!(title.contains("whirl atlas"), "{map}");
    assert!(map.contains("b BACKWARD whirl"), "{map}");
}
