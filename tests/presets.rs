//! Presets through the built binary: every valid file parses, every invalid one is refused with a
//! one-line error that names the file, the line and the key (each file says what it expects in a
//! `# expect: LINE: TEXT` comment on its first line).

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;

fn files(dir: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/presets")
        .join(dir);
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    v.sort();
    v
}

#[test]
fn valid_presets_parse_and_show_every_key() {
    let valid = files("valid");
    assert!(valid.len() >= 2);
    for path in valid {
        let out = common::binary()
            .args(["presets", "show"])
            .arg(&path)
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "{}: {}",
            path.display(),
            String::from_utf8_lossy(&out.stderr)
        );
        for section in ["[model]", "[sweep]", "[integrator]", "[zero_one]"] {
            assert!(
                stdout.contains(section),
                "{}: {section} missing",
                path.display()
            );
        }
        // What `show` prints is itself a valid preset.
        let again: rubscope::preset::Preset = toml::from_str(&stdout).unwrap();
        assert_eq!(
            again,
            rubscope::preset::Preset::from_file(&path).unwrap(),
            "{}",
            path.display()
        );
    }
}

#[test]
fn invalid_presets_give_one_line_errors_naming_file_line_and_key() {
    let invalid = files("invalid");
    assert!(invalid.len() >= 20);
    for path in invalid {
        let text = std::fs::read_to_string(&path).unwrap();
        let expect = text
            .lines()
            .next()
            .and_then(|l| l.strip_prefix("# expect: "))
            .unwrap_or_else(|| panic!("{} lacks an `# expect:` line", path.display()));
        let (line, what) = expect
            .split_once(": ")
            .unwrap_or((expect.trim_end_matches(':'), ""));
        // Through the option every command shares, on the cheapest command.
        let out = common::binary()
            .arg("--preset")
            .arg(&path)
            .args(["orbit", "--transient", "0", "--periods", "1"])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        println!(
            "{}: {}",
            path.file_name().unwrap().to_string_lossy(),
            stderr.trim()
        );
        assert_eq!(out.status.code(), Some(1), "{}: {stderr}", path.display());
        assert!(out.stdout.is_empty(), "no data on error");
        assert_eq!(stderr.trim().lines().count(), 1, "one line: {stderr}");
        assert!(!stderr.contains("panicked") && !stderr.contains("backtrace"));
        let at = format!("{}:{line}:", path.display());
        assert!(stderr.contains(&at), "{stderr:?} should point at {at}");
        assert!(stderr.contains(what), "{stderr:?} should say {what:?}");
    }
}

#[test]
fn unknown_preset_names_the_choices() {
    let out = common::binary()
        .args(["--preset", "omega-9", "sweep"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr.contains("unknown preset `omega-9`") && stderr.contains("omega-5.5"),
        "{stderr}"
    );
}

#[test]
fn user_presets_are_listed_and_loadable_and_broken_ones_flagged() {
    let home = std::env::temp_dir().join(format!("rubscope-test-config-{}", std::process::id()));
    let dir = home.join("rubscope/presets");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("mine.toml"),
        "description = \"my rotor\"\n[model]\nmu = 0.25\n",
    )
    .unwrap();
    std::fs::write(dir.join("broken.toml"), "[model]\nmu = \"x\"\n").unwrap();
    let run = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_rubscope"))
            .env("XDG_CONFIG_HOME", &home)
            .args(args)
            .output()
            .unwrap();
        (
            out.status.success(),
            String::from_utf8_lossy(&out.stdout).into_owned(),
        )
    };
    let (ok, list) = run(&["presets"]);
    assert!(ok);
    for name in [
        "paper",
        "omega-3.6",
        "omega-4.5",
        "omega-5.5",
        "mine",
        "broken",
    ] {
        assert!(list.contains(name), "{name} missing from\n{list}");
    }
    assert!(
        list.contains("my rotor") && list.contains("INVALID"),
        "{list}"
    );
    let (ok, shown) = run(&["presets", "show", "mine"]);
    assert!(
        ok && shown.contains("mu = 0.25") && shown.contains("name = \"mine\""),
        "{shown}"
    );
    let _ = std::fs::remove_dir_all(&home);
}
