//! The architecture as a test: each layer imports only the layers below it (README,
//! "Architecture"). A source file that imports upwards fails here with its path and line.
//!
//! ```text
//!   faces      src/tui, src/cli                  (the binary)
//!   session    src/session
//!   worker     src/worker.rs, src/worker/; src/bench
//!   formats    src/io/* (but io/mod.rs), src/figure   (they record the preset in their files)
//!   preset     src/preset.rs
//!   core       model, integrate, simulate, analysis, orbit, fastmath, io/mod.rs (the writer)
//! ```

use std::path::{Path, PathBuf};

/// Every `.rs` file under `dir` (or `dir` itself when it is a file).
fn sources(dir: &Path) -> Vec<PathBuf> {
    if dir.is_file() {
        return vec![dir.to_path_buf()];
    }
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display())) {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push(path);
            }
        }
    }
    out.sort();
    out
}

/// Whether `code` holds `word` not as part of a longer name (`App` is not in `Apply`; a
/// pattern ending in `::` matches any path below it).
fn contains_word(code: &str, word: &str) -> bool {
    let ident = |c: char| c.is_alphanumeric() || c == '_';
    code.match_indices(word).any(|(i, _)| {
        let before = code[..i].chars().next_back();
        let after = code[i + word.len()..].chars().next();
        !before.is_some_and(ident) && (word.ends_with("::") || !after.is_some_and(ident))
    })
}

/// The lines of the files under `parts` (relative to `src/`) that contain any of `forbidden`,
/// as "path:line: text". Comments are skipped (a doc comment may name a layer above).
fn offending(parts: &[&str], forbidden: &[&str]) -> Vec<String> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut found = Vec::new();
    for part in parts {
        for file in sources(&src.join(part)) {
            let text = std::fs::read_to_string(&file).unwrap();
            for (n, line) in text.lines().enumerate() {
                let code = line.trim_start();
                if code.starts_with("//") {
                    continue;
                }
                if forbidden.iter().any(|f| contains_word(code, f)) {
                    let shown = file.strip_prefix(&src).unwrap_or(&file).display();
                    found.push(format!("src/{shown}:{}: {}", n + 1, code));
                }
            }
        }
    }
    found
}

/// The computational core and the one atomic writer: no presets, no file formats, no jobs.
const CORE: &[&str] = &[
    "model.rs",
    "integrate",
    "simulate.rs",
    "analysis",
    "orbit",
    "fastmath.rs",
    "io/mod.rs",
];

/// Everything above the core.
const ABOVE_CORE: &[&str] = &[
    "crate::tui",
    "crate::cli",
    "crate::worker",
    "crate::session",
    "crate::bench",
    "crate::preset",
    "crate::figure",
    "crate::io::atlas",
    "crate::io::basins",
    "crate::io::grid_file",
    "crate::io::family",
    "crate::io::orbit",
    "crate::io::record",
    "crate::io::spectrum",
    "crate::io::sweep",
    "crate::io::zero_one",
    "crate::io::preset_json",
    "crate::io::computed_preset",
];

#[test]
fn the_core_imports_nothing_above_it() {
    let up = offending(CORE, ABOVE_CORE);
    assert!(
        up.is_empty(),
        "the core imports upwards:\n{}",
        up.join("\n")
    );
}

#[test]
fn presets_sit_on_the_core_and_formats_on_presets() {
    // Everything above the core but the presets themselves: faces, session, worker, bench, and
    // the file formats and figures (which record a preset).
    let above_preset: Vec<&str> = ABOVE_CORE
        .iter()
        .copied()
        .filter(|f| *f != "crate::preset")
        .collect();
    let up = offending(&["preset.rs"], &above_preset);
    assert!(
        up.is_empty(),
        "preset.rs imports upwards:\n{}",
        up.join("\n")
    );
    let up = offending(
        &["io", "figure"],
        &[
            "crate::tui",
            "crate::cli",
            "crate::worker",
            "crate::session",
            "crate::bench",
        ],
    );
    assert!(
        up.is_empty(),
        "a file format imports upwards:\n{}",
        up.join("\n")
    );
}

#[test]
fn the_worker_imports_only_the_core() {
    let up = offending(
        &["worker.rs", "worker", "bench"],
        &[
            "crate::tui",
            "crate::cli",
            "crate::session",
            "crate::figure",
        ],
    );
    assert!(
        up.is_empty(),
        "the worker imports upwards:\n{}",
        up.join("\n")
    );
}

#[test]
fn the_session_has_no_face() {
    let up = offending(
        &["session"],
        &["crate::tui", "crate::cli", "ratatui", "clap"],
    );
    assert!(
        up.is_empty(),
        "the session imports a face:\n{}",
        up.join("\n")
    );
}

#[test]
fn the_explorer_never_imports_the_command_line() {
    let up = offending(&["tui"], &["crate::cli"]);
    assert!(
        up.is_empty(),
        "the explorer imports the command line:\n{}",
        up.join("\n")
    );
}

#[test]
fn the_command_line_uses_the_explorer_only_to_run_or_render_it() {
    // The explorer's state and drawing options are its own: the command line computes through
    // the session and calls tui::run / tui::render (and names the panels and markers they take).
    let used = offending(
        &["cli"],
        &["App", "Theme", "crate::tui::app", "crate::tui::view"],
    );
    assert!(
        used.is_empty(),
        "the command line reaches into the explorer:\n{}",
        used.join("\n")
    );
}

#[test]
fn the_scan_sees_the_imports_it_looks_for() {
    // Without this, a scan that read no file (a wrong folder) would pass every check above.
    assert!(sources(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src")).len() > 50);
    let faces_use_the_session = offending(&["tui", "cli"], &["rubscope::session"]);
    assert!(!faces_use_the_session.is_empty());
}
