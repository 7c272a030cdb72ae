//! The preset fuzzer that found issue 7's hangs and silent nonsense, kept so that the next
//! regression is found by the test suite: a seeded mutator turns the paper's preset (every key)
//! into broken, extreme or hostile variants, and the built binary must end each run, under a
//! deadline, with exit 0 and data, or a one-line error and exit 1 or 2 — never a panic, a hang,
//! a multi-line message or a raw control character.
//!
//! The same holds for corrupted atlas files and sidecars, read by `atlas show`, `atlas merge` and
//! a resumed run.
//!
//! The default test runs a few hundred cases in seconds; `cargo test --release --test fuzz --
//! --ignored` runs the long one.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

/// Values that have broken parsers and integrators before.
const NASTY: &[&str] = &[
    "0",
    "-0.0",
    "-1",
    "1",
    "2",
    "1e-320",
    "1e-300",
    "4.9e-324",
    "1e308",
    "-1e308",
    "1e12",
    "nan",
    "inf",
    "-inf",
    "18446744073709551615",
    "9223372036854775807",
    "-9223372036854775808",
    "100000000",
    "4294967296",
    "\"\"",
    "\"rk4\"",
    "\"dopri5\"",
    "\"gm2009\"",
    "\"dc\"",
    "\"\\u001b]0;pwned\\u0007\\u001b[2J\"",
    "true",
    "[]",
    "[1, 2]",
    "{}",
    "1979-05-27",
    "0x10",
];

/// One random value: a nasty one, a log-uniform float of either sign, or an integer.
fn value(rng: &mut StdRng) -> String {
    match rng.random_range(0..4) {
        0 | 1 => NASTY[rng.random_range(0..NASTY.len())].to_string(),
        2 => {
            let v = 10f64.powf(rng.random_range(-20.0..20.0));
            format!("{:e}", if rng.random_bool(0.2) { -v } else { v })
        }
        _ => rng.random_range(0..200_000u64).to_string(),
    }
}

/// Apply one to three mutations to a preset's TOML text.
fn mutate(text: &str, rng: &mut StdRng) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for _ in 0..rng.random_range(1..=3) {
        let i = rng.random_range(0..lines.len().max(1));
        match rng.random_range(0..10) {
            // Most often: a key gets a new value.
            0..=5 => {
                if let Some((key, _)) = lines.get(i).and_then(|l| l.split_once(" = ")) {
                    let key = key.to_string();
                    lines[i] = format!("{key} = {}", value(rng));
                }
            }
            6 => {
                if !lines.is_empty() {
                    lines.remove(i);
                }
            }
            7 => {
                let line = lines.get(i).cloned().unwrap_or_default();
                lines.insert(i, line);
            }
            8 => {
                let junk = [
                    "foo = 1",
                    "[nope]",
                    "[model",
                    "= 3",
                    "x.y.z = 1",
                    "\u{1b}[2J",
                ];
                lines.insert(i, junk[rng.random_range(0..junk.len())].to_string());
            }
            _ => {
                // Cut the file at a random character.
                let all = lines.join("\n");
                let cut = all
                    .char_indices()
                    .map(|(k, _)| k)
                    .nth(rng.random_range(0..all.chars().count().max(1)))
                    .unwrap_or(0);
                lines = all[..cut].lines().map(str::to_string).collect();
            }
        }
    }
    lines.join("\n") + "\n"
}

/// The commands a case runs, each bounded whatever the preset says (the fuzzed keys decide
/// only whether the run is admissible and how costly each period is).
fn command(case: usize, path: &Path, set: &str) -> Vec<String> {
    let p = path.display().to_string();
    // `--branch rest`: the default (the explorer's up branch) first follows the preset's sweep to
    // ω, and a mutated sweep section may legitimately ask for hours of it; from rest every case
    // takes milliseconds and still reads and validates the whole preset.
    let words: Vec<&str> = match case % 6 {
        5.. => vec![
            "--set",
            set,
            "orbit",
            "--branch",
            "rest",
            "--transient",
            "2",
            "--periods",
            "1",
        ],
        0..=2 => vec![
            "--preset",
            &p,
            "orbit",
            "--branch",
            "rest",
            "--transient",
            "2",
            "--periods",
            "1",
        ],
        3 => vec!["presets", "show", &p],
        4 => vec![
            "--preset",
            &p,
            "zero-one",
            "--branch",
            "rest",
            "--set",
            "zero_one.transient_periods=2",
            "--samples",
            "400",
            "--ncut",
            "40",
            "--cs",
            "3",
        ],
    };
    words.into_iter().map(str::to_string).collect()
}

/// Check how a run ended: exit 0, or exit 1 or 2 with one line `rubscope: …` on stderr; never a
/// panic or a raw control character. Whether it succeeded.
fn ends_with_data_or_one_line(out: &std::process::Output, context: &str) -> bool {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{context}");
    assert!(
        !stderr.chars().any(|c| c.is_control() && c != '\n'),
        "raw control character: {context}"
    );
    match out.status.code() {
        Some(0) => true,
        Some(1 | 2) => {
            assert_eq!(stderr.trim().lines().count(), 1, "{context}");
            assert!(stderr.starts_with("rubscope: "), "{context}");
            false
        }
        other => panic!("exit {other:?}: {context}"),
    }
}

/// Run `cases` mutated presets from `seed`; returns how many ended with exit 0.
fn fuzz(seed: u64, cases: usize) -> usize {
    let base = rubscope::preset::Preset::default().to_toml();
    let dir = std::env::temp_dir().join(format!("rubscope-fuzz-{}-{seed}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut rng = StdRng::seed_from_u64(seed);
    let mut successes = 0;
    for case in 0..cases {
        let text = mutate(&base, &mut rng);
        let path = dir.join(format!("case-{case}.toml"));
        std::fs::write(&path, &text).unwrap();
        // One `--set` of a random key of the preset (as `section.key`) to a random value.
        let keys: Vec<String> = {
            let mut section = String::new();
            base.lines()
                .filter_map(|l| {
                    if l.starts_with('[') {
                        section = l.trim_matches(['[', ']']).to_string();
                        None
                    } else {
                        let key = l.split_once(" = ")?.0;
                        Some(if section.is_empty() {
                            key.to_string()
                        } else {
                            format!("{section}.{key}")
                        })
                    }
                })
                .collect()
        };
        let set = format!(
            "{}={}",
            keys[rng.random_range(0..keys.len())],
            value(&mut rng)
        );
        let args = command(case, &path, &set);
        let mut child = Command::new(env!("CARGO_BIN_EXE_rubscope"))
            .env("XDG_CONFIG_HOME", dir.join("no-config"))
            .args(&args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("the binary runs");
        // Generous for a loaded machine: a case takes milliseconds, the slowest admissible
        // period (the work budget at ω = 0.01) about a second.
        let deadline = Instant::now() + Duration::from_secs(120);
        let out = loop {
            if child.try_wait().expect("wait").is_some() {
                break child.wait_with_output().expect("output");
            }
            if Instant::now() > deadline {
                let _ = child.kill();
                let _ = child.wait();
                panic!("case {case} (seed {seed}) hung: {args:?}\n{text}");
            }
            std::thread::sleep(Duration::from_millis(5));
        };
        let stderr = String::from_utf8_lossy(&out.stderr);
        let context = || format!("case {case} (seed {seed}) {args:?}: {stderr:?}\n{text}");
        if ends_with_data_or_one_line(&out, &context()) {
            assert!(!out.stdout.is_empty(), "no data: {}", context());
            successes += 1;
        }
        let _ = std::fs::remove_file(&path);
    }
    let _ = std::fs::remove_dir_all(&dir);
    successes
}

#[test]
fn mutated_presets_end_with_data_or_a_one_line_error() {
    let ok = fuzz(7, 300);
    // The mutations must not all be refused (then the integrator would go untested).
    assert!(ok > 20, "only {ok} of 300 cases were admissible");
}

#[test]
#[ignore = "long fuzzing run (minutes): cargo test --release --test fuzz -- --ignored"]
fn long_fuzzing_run_of_mutated_presets() {
    for seed in 100..110 {
        fuzz(seed, 1000);
    }
}

/// JSON values that have broken the atlas's sidecar readers: counts of 0, 2⁶³, 10¹², 10⁸,
/// non-numbers where numbers belong, and the reverse.
const NASTY_JSON: &[&str] = &[
    "0",
    "-1",
    "1",
    "100000000",
    "1000000000000",
    "9223372036854775808",
    "18446744073709551615",
    "1e308",
    "-1e308",
    "null",
    "true",
    "\"garbage\"",
    "\"\"",
    "[]",
    "{}",
    "\"\\u001b[2J\"",
];

/// Cell fields that have been accepted into a "complete" file.
const NASTY_FIELDS: &[&str] = &[
    "garbage",
    "-1",
    "0",
    "17",
    "NaN",
    "inf",
    "-inf",
    "",
    "1e999",
    "periodic",
    "\u{1b}[2J",
];

/// The JSON pointers of every leaf of `v`.
fn leaves(v: &serde_json::Value, at: String, out: &mut Vec<String>) {
    match v {
        serde_json::Value::Object(m) => m
            .iter()
            .for_each(|(k, v)| leaves(v, format!("{at}/{k}"), out)),
        serde_json::Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, v)| leaves(v, format!("{at}/{i}"), out)),
        _ => out.push(at),
    }
}

/// The sidecar with one to three leaves replaced by nasty values, or cut short.
fn mutate_sidecar(text: &str, rng: &mut StdRng) -> String {
    let mut v: serde_json::Value = serde_json::from_str(text).unwrap();
    if rng.random_range(0..8) == 0 {
        let cut = rng.random_range(0..text.len());
        return text[..cut].to_string();
    }
    let mut paths = Vec::new();
    leaves(&v, String::new(), &mut paths);
    // The grid's leaves are the ones that broke the readers: pick them more often.
    let grid: Vec<&String> = paths.iter().filter(|p| p.starts_with("/grid")).collect();
    for _ in 0..rng.random_range(1..=3) {
        let path = if rng.random_bool(0.5) {
            grid[rng.random_range(0..grid.len())]
        } else {
            &paths[rng.random_range(0..paths.len())]
        };
        let nasty = NASTY_JSON[rng.random_range(0..NASTY_JSON.len())];
        if let Some(leaf) = v.pointer_mut(path) {
            *leaf = serde_json::from_str(nasty).unwrap();
        }
    }
    v.to_string()
}

/// The atlas file with one to three CSV fields replaced by nasty ones, a line duplicated or
/// removed, or the file cut at a random byte.
fn mutate_atlas(text: &str, rng: &mut StdRng) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for _ in 0..rng.random_range(1..=3) {
        let i = rng.random_range(0..lines.len());
        match rng.random_range(0..6) {
            0..=3 => {
                let mut f: Vec<String> = lines[i].split(',').map(str::to_string).collect();
                let k = rng.random_range(0..f.len());
                f[k] = NASTY_FIELDS[rng.random_range(0..NASTY_FIELDS.len())].to_string();
                lines[i] = f.join(",");
            }
            4 => {
                let line = lines[i].clone();
                lines.insert(i, line);
            }
            _ => {
                lines.remove(i);
            }
        }
    }
    let mut out = lines.join("\n") + "\n";
    if rng.random_range(0..6) == 0 {
        out.truncate(rng.random_range(0..out.len()));
    }
    out
}

/// Corrupted atlas files and sidecars (issue 19's hostile run: panics on x count 0 and y count
/// 2⁶³, aborts on 10¹², a 5.9 GB allocation on 10⁸, garbage cells accepted): `atlas show`,
/// `atlas merge` and a resumed run end each case under a deadline with exit 0, or a one-line
/// error and exit 1 or 2 — never a panic, a hang or a raw control character.
#[test]
fn corrupted_atlas_files_and_sidecars_end_with_a_one_line_error() {
    let dir = std::env::temp_dir().join(format!("rubscope-fuzz-atlas-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let quick = [
        "--set",
        "sweep.transient_periods=20",
        "--set",
        "sweep.record_periods=8",
    ];
    let grid = ["--x", "omega=3.5:5.5:4", "--y", "mu=0:0.35:4"];
    let good = dir.join("good.csv");
    let run = |args: &[&str]| {
        let mut child = Command::new(env!("CARGO_BIN_EXE_rubscope"))
            .env("XDG_CONFIG_HOME", dir.join("no-config"))
            .args(quick)
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("the binary runs");
        let deadline = Instant::now() + Duration::from_secs(60);
        loop {
            if child.try_wait().expect("wait").is_some() {
                break child.wait_with_output().expect("output");
            }
            if Instant::now() > deadline {
                let _ = child.kill();
                let _ = child.wait();
                panic!("{args:?} hung");
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    };
    let mut args: Vec<&str> = vec!["atlas"];
    args.extend(grid);
    args.extend(["-o", good.to_str().unwrap()]);
    assert!(run(&args).status.success());
    let text = std::fs::read_to_string(&good).unwrap();
    let side = std::fs::read_to_string(dir.join("good.csv.meta.json")).unwrap();
    let mut rng = StdRng::seed_from_u64(19);
    let case_path = dir.join("case.csv");
    let merged = dir.join("merged.csv");
    for case in 0..90 {
        let (t, s) = if case % 2 == 0 {
            (text.clone(), mutate_sidecar(&side, &mut rng))
        } else {
            (mutate_atlas(&text, &mut rng), side.clone())
        };
        std::fs::write(&case_path, &t).unwrap();
        std::fs::write(dir.join("case.csv.meta.json"), &s).unwrap();
        let c = case_path.to_str().unwrap();
        let m = merged.to_str().unwrap();
        let mut resume: Vec<&str> = vec!["atlas"];
        resume.extend(grid);
        resume.extend(["-o", c]);
        let commands: [&[&str]; 3] = [
            &["atlas", "show", c],
            &["atlas", "merge", c, "-o", m],
            &resume,
        ];
        for args in commands {
            let out = run(args);
            let stderr = String::from_utf8_lossy(&out.stderr);
            let context = || format!("case {case} {args:?}: {stderr:?}\nfile:\n{t}\nsidecar:\n{s}");
            ends_with_data_or_one_line(&out, &context());
            // A resumed run rewrites the case: put it back for the next command.
            std::fs::write(&case_path, &t).unwrap();
            std::fs::write(dir.join("case.csv.meta.json"), &s).unwrap();
        }
        let _ = std::fs::remove_file(&merged);
        let _ = std::fs::remove_file(dir.join("merged.csv.meta.json"));
    }
    let _ = std::fs::remove_dir_all(&dir);
}
