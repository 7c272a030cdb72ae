//! The `atlas --slurm` script against a real Slurm: submitted for a small grid with 4 array tasks,
//! the merged atlas must equal the unsharded run byte for byte.
//!
//! Runs when RUBSCOPE_SLURM=1 (CI sets it after `.ci/slurm-up` has started a one-node cluster) and
//! then fails if Slurm does not work; without the variable it is skipped with a message.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

mod common;

const QUICK: &[&str] = &[
    "--set",
    "sweep.transient_periods=40",
    "--set",
    "sweep.record_periods=16",
];
const GRID: &[&str] = &["--x", "omega=3.5:5.5:6", "--y", "mu=0:0.35:8"];

fn rubscope(args: &[&str]) -> String {
    let out = common::binary()
        .args(QUICK)
        .args(args)
        .output()
        .expect("the binary runs");
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn job_state(id: &str) -> String {
    let out = Command::new("scontrol")
        .args(["show", "job", "-o", id])
        .output()
        .expect("scontrol runs");
    let text = String::from_utf8_lossy(&out.stdout);
    text.split_whitespace()
        .find_map(|f| f.strip_prefix("JobState="))
        .unwrap_or("UNKNOWN")
        .to_string()
}

fn logs(dir: &Path) -> String {
    let mut s = String::new();
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        if p.extension().is_some_and(|x| x == "out") {
            s += &format!(
                "--- {}\n{}\n",
                p.display(),
                std::fs::read_to_string(&p).unwrap_or_default()
            );
        }
    }
    s
}

#[test]
fn the_slurm_script_gives_the_unsharded_atlas() {
    if std::env::var("RUBSCOPE_SLURM").as_deref() != Ok("1") {
        // Straight to stderr, past the test harness's capture, so the skip is seen.
        use std::io::Write;
        let _ = writeln!(
            std::io::stderr(),
            "tests/slurm.rs: skipped: set RUBSCOPE_SLURM=1 to run the Slurm test (start a cluster with `sudo .ci/slurm-up`)"
        );
        return;
    }
    let dir = std::env::temp_dir().join(format!("rubscope-slurm-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let whole = dir.join("whole.csv");
    let merged = dir.join("merged.csv");
    let mut args = vec!["atlas"];
    args.extend_from_slice(GRID);
    args.extend(["-o", whole.to_str().unwrap()]);
    rubscope(&args);

    let mut args = vec!["atlas"];
    args.extend_from_slice(GRID);
    args.extend(["--slurm", "4", "-o", merged.to_str().unwrap()]);
    let script = dir.join("submit.sh");
    std::fs::write(&script, rubscope(&args)).unwrap();
    let submit = Command::new("bash")
        .arg(&script)
        .current_dir(&dir)
        .output()
        .expect("bash runs");
    assert!(
        submit.status.success(),
        "the submission failed (is Slurm up? see .ci/slurm-up): {}",
        String::from_utf8_lossy(&submit.stderr)
    );
    let shards = dir.join("merged.csv.shards");
    let jobs = std::fs::read_to_string(shards.join("jobs")).unwrap();
    let ids: Vec<&str> = jobs.split_whitespace().collect();
    let [array, merge] = ids[..] else {
        panic!("jobs file: {jobs:?}")
    };
    let deadline = Instant::now() + Duration::from_secs(600);
    while !merged.exists() {
        let state = job_state(merge);
        assert!(
            ![
                "FAILED",
                "CANCELLED",
                "TIMEOUT",
                "NODE_FAIL",
                "OUT_OF_MEMORY"
            ]
            .contains(&state.as_str()),
            "the merge job {merge} ended {state} (array {array} {}):\n{}",
            job_state(array),
            logs(&shards)
        );
        assert!(
            Instant::now() < deadline,
            "no merged atlas after 600 s (array {array}: {}, merge {merge}: {state}):\n{}",
            job_state(array),
            logs(&shards)
        );
        std::thread::sleep(Duration::from_millis(200));
    }
    // Every task ran its own shard.
    for i in 0..4 {
        assert!(shards.join(format!("shard-{i}.csv")).exists(), "shard {i}");
    }
    assert!(
        std::fs::read(&merged).unwrap() == std::fs::read(&whole).unwrap(),
        "the atlas merged from Slurm's shards differs from the unsharded run"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
