//! The basin map on the atlas's file engine: `basins --omega W -o FILE` logs its rows in
//! FILE.rows and resumes it, `--shard I/N` and `basins merge` give the unsharded map byte for
//! byte (CSV and JSON, its rows file and sidecar too), a killed run resumed ends with the
//! uninterrupted file, foreign, duplicate and missing rows are refused in one line, and the
//! `--slurm` script, run by a stand-in `sbatch`, gives the unsharded map.
//!
//! The truth each test checks against is an independent run of the same map: the unsharded,
//! uninterrupted one, written in memory to stdout (the command's path without a file).

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

mod common;

/// A small slice at ω = 2.5, 9 × 8 cells over the default window: two attractors, the period-1
/// orbit and, from the four corners (initial penetration r ≥ 1.6), the dry-whip runaway, so the
/// ids `assemble` gives must not depend on which shard found which attractor first.
const MAP: &[&str] = &[
    "basins",
    "--omega",
    "2.5",
    "--x",
    "x=-1.3:1.3:9",
    "--y",
    "y=-1.3:1.3:8",
];

fn run(args: &[&str]) -> Output {
    common::run(&[], args)
}

fn ok(args: &[&str]) -> Vec<u8> {
    let out = run(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// `args` must fail with exit `code` and one line on stderr containing `message`.
fn fails(args: &[&str], code: i32, message: &str) {
    common::failed_in_one_line(&run(args), args, code, message);
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// MAP with `extra` after it.
fn map_args<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = MAP.to_vec();
    v.extend_from_slice(extra);
    v
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// `path` + `suffix`.
fn with(path: &Path, suffix: &str) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(suffix);
    PathBuf::from(s)
}

/// The shards 0..n of MAP into `dir`, each on its own thread count.
fn shards(dir: &Path, n: usize) -> Vec<PathBuf> {
    (0..n)
        .map(|i| {
            let shard = dir.join(format!("shard-{n}-{i}.rows"));
            let spec = format!("{i}/{n}");
            let threads = if i % 2 == 0 { "1" } else { "2" };
            ok(&map_args(&[
                "--shard",
                &spec,
                "--threads",
                threads,
                "-o",
                s(&shard),
            ]));
            shard
        })
        .collect()
}

#[test]
fn sharded_and_merged_equals_unsharded_byte_for_byte() {
    let dir = common::fresh_dir("basins-engine", "shards");
    // The truth: the map computed in memory, to stdout.
    let csv = ok(&map_args(&[]));
    let json = ok(&map_args(&["--format", "json"]));
    assert!(String::from_utf8_lossy(&csv).starts_with("x,y,attractor\n"));
    let text = String::from_utf8(csv.clone()).unwrap();
    let mut ids: Vec<&str> = text
        .lines()
        .skip(1)
        .map(|l| l.rsplit(',').next().unwrap())
        .collect();
    assert_eq!(ids.len(), 9 * 8);
    ids.sort_unstable();
    ids.dedup();
    assert_eq!(ids, ["0", "1"], "two attractors");
    // Through the file: the same bytes, and its rows file complete, in row order.
    let whole = dir.join("whole.csv");
    ok(&map_args(&["-o", s(&whole)]));
    assert!(read(&whole) == csv, "-o differs from stdout");
    let rows = String::from_utf8(read(&with(&whole, ".rows"))).unwrap();
    let order: Vec<u64> = rows
        .lines()
        .map(|l| {
            serde_json::from_str::<serde_json::Value>(l).unwrap()["row"]
                .as_u64()
                .unwrap()
        })
        .collect();
    assert_eq!(order, (0..8).collect::<Vec<_>>());
    let side: serde_json::Value =
        serde_json::from_slice(&read(&with(&whole, ".rows.meta.json"))).unwrap();
    assert_eq!(side["complete"], true);
    assert_eq!(side["rubscope"], "basins");
    for n in [2, 3] {
        let parts = shards(&dir, n);
        for (format, truth) in [("csv", &csv), ("json", &json)] {
            let merged = dir.join(format!("merged-{n}.{format}"));
            let mut args = vec!["basins", "merge", "--format", format];
            // Merge order does not matter.
            args.extend(parts.iter().rev().map(|p| s(p)));
            args.extend(["-o", s(&merged)]);
            ok(&args);
            assert!(
                read(&merged) == *truth,
                "{format}, {n} shards: the merged map differs from the unsharded one"
            );
            // The merged rows file and its sidecar are the unsharded run's.
            assert!(read(&with(&merged, ".rows")) == read(&with(&whole, ".rows")));
            assert!(
                read(&with(&merged, ".rows.meta.json")) == read(&with(&whole, ".rows.meta.json"))
            );
        }
        // The same shards named in a list file, relative to its folder.
        let list = dir.join(format!("list-{n}.txt"));
        let names: String = (0..n).map(|i| format!("shard-{n}-{i}.rows\n")).collect();
        std::fs::write(&list, names).unwrap();
        let listed = dir.join(format!("listed-{n}.csv"));
        ok(&["basins", "merge", "--list", s(&list), "-o", s(&listed)]);
        assert!(read(&listed) == csv, "{n} shards from --list");
    }
    // A rerun of a finished map only writes it again, in the format asked.
    ok(&map_args(&["--format", "json", "-o", s(&whole)]));
    assert!(read(&whole) == json);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A log as a kill leaves it, built from a finished one: rows `keep` in the order the threads
/// finished them, the start of another row without its end, a sidecar that lags.
fn killed_log(finished: &Path, log: &Path, keep: &[usize]) {
    let text = read(finished);
    let lines: Vec<&[u8]> = text.split_inclusive(|&b| b == b'\n').collect();
    let mut torn: Vec<u8> = keep.iter().flat_map(|&j| lines[j].to_vec()).collect();
    torn.extend_from_slice(&lines[6][..lines[6].len() / 2]);
    std::fs::write(log, torn).unwrap();
    let mut side: serde_json::Value =
        serde_json::from_slice(&read(&with(finished, ".meta.json"))).unwrap();
    side["complete"] = false.into();
    side["rows_done"] = serde_json::json!([keep[0]]);
    std::fs::write(with(log, ".meta.json"), side.to_string()).unwrap();
}

#[test]
fn a_killed_run_resumed_ends_with_the_uninterrupted_file() {
    let dir = common::fresh_dir("basins-engine", "resume");
    let csv = ok(&map_args(&[]));
    let whole = dir.join("whole.csv");
    ok(&map_args(&["-o", s(&whole)]));

    // A log cut in the middle of a row, its complete rows out of order.
    let resumed = dir.join("resumed.csv");
    killed_log(&with(&whole, ".rows"), &with(&resumed, ".rows"), &[3, 0, 5]);
    let out = run(&map_args(&["-o", s(&resumed)]));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("dropped a half-written row"), "{err}");
    assert!(read(&resumed) == csv, "the resumed map differs");
    assert!(read(&with(&resumed, ".rows")) == read(&with(&whole, ".rows")));
    // The same for a shard's rows file (rows 0, 3, 6 of 3 shards; 3 and 0 done).
    let shard = dir.join("shard.rows");
    ok(&map_args(&["--shard", "0/3", "-o", s(&shard)]));
    let full_shard = read(&shard);
    let lines: Vec<&[u8]> = full_shard.split_inclusive(|&b| b == b'\n').collect();
    std::fs::write(&shard, [lines[1], lines[0], &lines[2][..9]].concat()).unwrap();
    ok(&map_args(&["--shard", "0/3", "-o", s(&shard)]));
    assert!(read(&shard) == full_shard, "the resumed shard differs");

    // A real kill: a run on one thread of a taller slice, killed once two rows are in.
    let tall = |out: &Path| -> Vec<String> {
        let args = [
            "basins",
            "--omega",
            "2.5",
            "--x",
            "x=-1:1:9",
            "--y",
            "y=-1:1:24",
        ];
        let mut v: Vec<String> = args.iter().map(|a| a.to_string()).collect();
        v.extend(["--threads", "1", "-o", s(out)].map(String::from));
        v
    };
    let whole_tall = dir.join("whole-tall.csv");
    let args = tall(&whole_tall);
    ok(&args.iter().map(String::as_str).collect::<Vec<_>>());
    let killed = dir.join("killed.csv");
    let args = tall(&killed);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let mut child = common::binary()
        .args(&args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let log = with(&killed, ".rows");
    let deadline = Instant::now() + Duration::from_secs(120);
    let lines = || std::fs::read(&log).map_or(0, |b| b.iter().filter(|&&c| c == b'\n').count());
    while lines() < 2 {
        assert!(Instant::now() < deadline, "no rows within 120 s");
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(
        !killed.exists() && lines() < 24,
        "the run ended before it was killed"
    );
    ok(&args);
    assert!(
        read(&killed) == read(&whole_tall),
        "the resumed map differs"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn wrong_shards_foreign_duplicate_and_missing_rows_are_one_line_errors() {
    let dir = common::fresh_dir("basins-engine", "errors");
    let parts = shards(&dir, 2);
    let merged = dir.join("merged.csv");
    let m = s(&merged);
    let (a, b) = (s(&parts[0]), s(&parts[1]));
    fails(&map_args(&["--shard", "2/2", "-o", a]), 2, "--shard 2/2");
    fails(
        &map_args(&["--shard", "1-2", "-o", a]),
        2,
        "--shard must be I/N",
    );
    fails(&map_args(&["--shard", "0/2"]), 2, "--shard needs -o FILE");
    // A shard's file resumed as another shard, or as another map.
    fails(
        &map_args(&["--shard", "1/2", "-o", a]),
        1,
        "holds another basin map",
    );
    let mut args = map_args(&["--shard", "0/2", "-o", a]);
    args[2] = "2.6";
    fails(&args, 1, "holds another basin map");
    // Merging: a row twice, rows missing, a shard of another map.
    fails(&["basins", "merge", a, a, b, "-o", m], 1, "is in both");
    fails(&["basins", "merge", a, "-o", m], 1, "rows are missing");
    let foreign = dir.join("foreign.rows");
    let mut args = map_args(&["--shard", "1/2", "-o", s(&foreign)]);
    args.extend(["--at", "xdot=0.1"]);
    ok(&args);
    fails(
        &["basins", "merge", a, s(&foreign), "-o", m],
        1,
        "is a shard of another basin map",
    );
    fails(&["basins", "merge", a, b, "-o", a], 2, "would overwrite");
    fails(
        &["basins", "merge", "--preset", "paper", a, b, "-o", m],
        2,
        "--preset",
    );
    assert!(!merged.exists(), "no map from a failed merge");
    // An edited row: not a row of this map, naming the line.
    let text = std::fs::read_to_string(&parts[1]).unwrap();
    let edited = text.replacen("\"cells\":[0", "\"cells\":[7", 1);
    assert_ne!(edited, text);
    let bad = dir.join("edited.rows");
    std::fs::write(&bad, edited).unwrap();
    std::fs::copy(with(&parts[1], ".meta.json"), with(&bad, ".meta.json")).unwrap();
    fails(
        &["basins", "merge", a, s(&bad), "-o", m],
        1,
        "not a row of this basin map",
    );
    // A second writer of one file, while the first holds its lock.
    let held = std::fs::File::open(&parts[0]).unwrap();
    {
        use std::os::fd::AsRawFd;
        // SAFETY: flock on a descriptor this test owns.
        assert_eq!(unsafe { libc::flock(held.as_raw_fd(), libc::LOCK_EX) }, 0);
    }
    fails(
        &map_args(&["--shard", "0/2", "-o", a]),
        1,
        "being written by another rubscope basins run",
    );
    drop(held);
    // Not a regular file; bad slices; a shard of a fractions run.
    fails(
        &map_args(&["--shard", "0/2", "-o", s(&dir)]),
        1,
        "must be a regular file",
    );
    fails(&map_args(&["-o", s(&dir)]), 2, "is a folder");
    fails(
        &[
            "basins", "--omega", "2.5", "--x", "x=1:-1:9", "--shard", "0/2", "-o", m,
        ],
        2,
        "--x",
    );
    fails(
        &[
            "basins", "--omega", "2.5", "--y", "x=-1:1:8", "--slurm", "2", "-o", m,
        ],
        2,
        "--x and --y are both",
    );
    fails(
        &[
            "basins",
            "--omega",
            "2:3:3",
            "--samples",
            "4",
            "--shard",
            "0/2",
            "-o",
            m,
        ],
        2,
        "--shard and --slurm are for a basin map",
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A stand-in `sbatch` (as tests/slurm.rs's): it runs the job script from stdin at once, in the
/// `--chdir` folder, each array task in turn with SLURM_ARRAY_TASK_ID and _COUNT set.
const STAND_IN_SBATCH: &str = r#"#!/usr/bin/env bash
set -euo pipefail
array= chdir=.
for a in "$@"; do
  case $a in
    --array=*) array=${a#--array=} ;;
    --chdir=*) chdir=${a#--chdir=} ;;
  esac
done
job=$(mktemp)
cat >"$job"
cd "$chdir"
if [[ -n $array ]]; then
  last=${array#0-}
  for ((i = 0; i <= last; i++)); do
    SLURM_ARRAY_TASK_ID=$i SLURM_ARRAY_TASK_COUNT=$((last + 1)) bash "$job" >&2
  done
else
  bash "$job" >&2
fi
rm -f "$job"
echo "$$"
"#;

#[test]
fn the_slurm_script_runs_the_shards_then_the_merge_and_gives_the_unsharded_map() {
    use std::os::unix::fs::PermissionsExt;
    let dir = common::fresh_dir("basins-engine", "slurm");
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    std::fs::write(bin.join("sbatch"), STAND_IN_SBATCH).unwrap();
    std::fs::set_permissions(bin.join("sbatch"), std::fs::Permissions::from_mode(0o755)).unwrap();
    let json = ok(&map_args(&["--format", "json", "--at", "xdot=0.01"]));
    let out = dir.join("map.json");
    let script = ok(&map_args(&[
        "--format",
        "json",
        "--at",
        "xdot=0.01",
        "--slurm",
        "3",
        "-o",
        s(&out),
    ]));
    let script = String::from_utf8(script).unwrap();
    for needle in [
        "sbatch --parsable --array=0-2",
        "--dependency=afterok:\"$array\"",
        " basins --omega '2.5' --x 'x=-1.3:1.3:9' --y 'y=-1.3:1.3:8' --at 'x=0,y=0,xdot=0.01,ydot=0'",
        "--shard \"$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT\"",
        "/shard-\"$SLURM_ARRAY_TASK_ID\".rows",
        " basins merge --format json --list ",
    ] {
        assert!(
            script.contains(needle),
            "the script lacks {needle:?}:\n{script}"
        );
    }
    let shards = dir.join("map.json.shards");
    let list = std::fs::read_to_string(shards.join("shards.list")).unwrap();
    let expected: String = (0..3)
        .map(|i| format!("{}/shard-{i}.rows\n", shards.display()))
        .collect();
    assert_eq!(list, expected);
    assert!(!out.exists(), "--slurm computes nothing");
    let path = dir.join("submit.sh");
    std::fs::write(&path, &script).unwrap();
    let submit = Command::new("bash")
        .arg(&path)
        .env(
            "PATH",
            format!(
                "{}:{}",
                bin.display(),
                std::env::var("PATH").unwrap_or_default()
            ),
        )
        .output()
        .unwrap();
    assert!(
        submit.status.success(),
        "{}",
        String::from_utf8_lossy(&submit.stderr)
    );
    assert!(
        read(&out) == json,
        "the map merged from the script's shards differs"
    );
    // More tasks than rows, and no -o: refused in one line.
    fails(
        &map_args(&["--slurm", "9", "-o", s(&out)]),
        2,
        "--slurm N must be in 1..=8",
    );
    fails(&map_args(&["--slurm", "2"]), 2, "--slurm needs -o FILE");
    let _ = std::fs::remove_dir_all(&dir);
}
