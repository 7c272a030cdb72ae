//! The `atlas --slurm` script: with hostile names, run by a stand-in `sbatch` that runs the tasks
//! locally (always), and against a real Slurm, submitted for a small grid with 4 array tasks; the
//! merged atlas must equal the unsharded run byte for byte.
//!
//! The real-Slurm test runs when RUBSCOPE_SLURM=1 (CI sets it after `.ci/slurm-up` has started a
//! one-node cluster) and then fails if Slurm does not work; without the variable it is skipped
//! with a message.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

mod common;

use common::{GRID, QUICK_SWEEP};

/// The output of a successful run with the short sweep transients ([`QUICK_SWEEP`]).
fn rubscope(args: &[&str]) -> String {
    common::ok(QUICK_SWEEP, args)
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

/// A stand-in `sbatch` for [`the_slurm_script_runs_no_user_text_as_code`]: it reads the job
/// script from stdin and runs it at once, locally, in the `--chdir` folder; with `--array=0-L` it
/// runs tasks 0..=L one after the other with SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT set,
/// as Slurm would. It prints a job id, as `--parsable` asks, and fails if a task fails.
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

/// The script generated for hostile names carries none of them as code: a preset whose name and
/// description hold the old heredoc's terminator line followed by commands, `--set description=…`
/// doing the same, and an output folder named with a quote, a double quote, backticks and
/// `$(…)`. Run with the stand-in `sbatch`, no injected command runs and the merged atlas is the
/// unsharded one byte for byte. A newline in the output path is refused with a one-line error.
#[test]
fn the_slurm_script_runs_no_user_text_as_code() {
    use std::os::unix::fs::PermissionsExt;
    let base = std::env::temp_dir().join(format!("rubscope-slurm-hostile-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    let bin = base.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let sbatch = bin.join("sbatch");
    std::fs::write(&sbatch, STAND_IN_SBATCH).unwrap();
    std::fs::set_permissions(&sbatch, std::fs::Permissions::from_mode(0o755)).unwrap();
    // What an injected command would create.
    let pwned = base.join("pwned");
    let touch = format!("touch {}", pwned.display());
    let inject = format!("x\nRUBSCOPE_PRESET\n{touch}\n$({touch})\n`{touch}`");
    let preset = base.join("hostile.toml");
    std::fs::write(
        &preset,
        format!(
            "name = {}\ndescription = {}\n[sweep]\ntransient_periods = 40\nrecord_periods = 16\n",
            toml_string(&format!("{inject}-name")),
            toml_string(&inject)
        ),
    )
    .unwrap();
    let dir = base.join(format!("a'b\"c`{touch}`$({touch})"));
    std::fs::create_dir_all(&dir).unwrap();
    let whole = dir.join("whole.csv");
    let merged = dir.join("merged.csv");
    let p = preset.to_str().unwrap();
    let set = format!("description={}", toml_string(&inject));
    let mut args = vec!["--preset", p, "--set", &set, "atlas"];
    args.extend_from_slice(GRID);
    let run = |extra: &[&str]| {
        let out = common::binary()
            .args(&args)
            .args(extra)
            .output()
            .expect("the binary runs");
        assert!(
            out.status.success(),
            "{extra:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        out.stdout
    };
    run(&["-o", whole.to_str().unwrap()]);
    let script = run(&["--slurm", "3", "-o", merged.to_str().unwrap()]);
    let script_path = base.join("submit.sh");
    std::fs::write(&script_path, &script).unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let submit = Command::new("bash")
        .arg(&script_path)
        .current_dir(&base)
        .env("PATH", path)
        .output()
        .expect("bash runs");
    assert!(
        submit.status.success(),
        "the submission failed: {}",
        String::from_utf8_lossy(&submit.stderr)
    );
    assert!(!pwned.exists(), "an injected command ran");
    let leftovers: Vec<_> = std::fs::read_dir(&base)
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert_eq!(
        leftovers.len(),
        4,
        "bin, the preset, the script, the folder: {leftovers:?}"
    );
    assert!(
        std::fs::read(&merged).unwrap() == std::fs::read(&whole).unwrap(),
        "the atlas merged from the shards differs from the unsharded run"
    );
    let submitted = String::from_utf8_lossy(&submit.stdout);
    assert!(submitted.contains(merged.to_str().unwrap()), "{submitted}");

    // A newline (or any control character) in the output path: refused, one line, exit 2.
    let bad = base.join("x\ny.csv");
    let out = common::binary()
        .args(&args)
        .args(["--slurm", "3", "-o", bad.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("-o") && err.contains("control character"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&base);
}

/// `text` as a TOML basic string (every control character escaped).
fn toml_string(text: &str) -> String {
    let mut s = String::from("\"");
    for c in text.chars() {
        match c {
            '"' => s.push_str("\\\""),
            '\\' => s.push_str("\\\\"),
            c if c.is_control() => s.push_str(&format!("\\u{:04X}", c as u32)),
            c => s.push(c),
        }
    }
    s.push('"');
    s
}
