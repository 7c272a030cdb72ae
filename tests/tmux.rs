//! The real explorer end to end, in a tmux pane of 120×40: wait for the diagram, load a preset,
//! change a parameter, open and close the help, quit — then check the exit status and that the
//! terminal left the alternate screen. Skipped (with a note) where tmux is not installed.

use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

struct Pane {
    socket: String,
    exit_file: PathBuf,
}

impl Pane {
    fn tmux(&self, args: &[&str]) -> String {
        let out = Command::new("tmux")
            .arg("-L")
            .arg(&self.socket)
            .args(args)
            .output()
            .expect("tmux runs");
        String::from_utf8_lossy(&out.stdout).into_owned()
    }

    fn screen(&self) -> String {
        self.tmux(&["capture-pane", "-p", "-t", "e2e"])
    }

    fn keys(&self, keys: &[&str]) {
        for k in keys {
            self.tmux(&["send-keys", "-t", "e2e", k]);
            std::thread::sleep(Duration::from_millis(60));
        }
    }

    /// Wait until the screen satisfies `ok`, or fail with the last screen.
    fn wait_for(&self, what: &str, ok: impl Fn(&str) -> bool) -> String {
        let t0 = Instant::now();
        loop {
            let s = self.screen();
            if ok(&s) {
                return s;
            }
            if t0.elapsed() > Duration::from_secs(60) {
                panic!("timed out waiting for {what}; screen:\n{s}");
            }
            std::thread::sleep(Duration::from_millis(100));
        }
    }
}

impl Drop for Pane {
    fn drop(&mut self) {
        let _ = Command::new("tmux")
            .args(["-L", &self.socket, "kill-server"])
            .output();
        let _ = std::fs::remove_file(&self.exit_file);
    }
}

fn have_tmux() -> bool {
    Command::new("tmux")
        .arg("-V")
        .output()
        .is_ok_and(|o| o.status.success())
}

#[test]
fn explorer_in_tmux() {
    if !have_tmux() {
        eprintln!("tmux not installed: skipping the end-to-end explorer test");
        return;
    }
    let id = std::process::id();
    let pane = Pane {
        socket: format!("rubscope-e2e-{id}"),
        exit_file: std::env::temp_dir().join(format!("rubscope-e2e-{id}.exit")),
    };
    let config = std::env::temp_dir().join(format!("rubscope-e2e-config-{id}"));
    // A coarser sweep than the paper's so the diagram fills in a second or two.
    let cmd = format!(
        "XDG_CONFIG_HOME={} {} --set sweep.steps=46 --set sweep.transient_periods=100 --set sweep.record_periods=40 --set zero_one.samples=8000 --set n_cut=800 --set c_count=20; echo EXIT:$? > {}; sleep 30",
        config.display(),
        env!("CARGO_BIN_EXE_rubscope"),
        pane.exit_file.display()
    );
    pane.tmux(&[
        "new-session",
        "-d",
        "-s",
        "e2e",
        "-x",
        "120",
        "-y",
        "40",
        &cmd,
    ]);

    let s = pane.wait_for("the finished sweep", |s| s.contains("sweep    ✓"));
    assert!(
        s.contains("Bifurcation diagram") && s.contains("Parameters · paper"),
        "{s}"
    );
    assert!(s.contains("Phase portrait") && s.contains("K–ω"), "{s}");
    assert!(
        s.chars()
            .filter(|c| ('\u{2801}'..='\u{28ff}').contains(c))
            .count()
            > 200,
        "{s}"
    );
    assert!(s.contains("? help") && s.contains("q quit"), "footer: {s}");

    // Load omega-5.5 from the preset list (paper, omega-3.6, omega-4.5, omega-5.5).
    pane.keys(&["p"]);
    pane.wait_for("the preset list", |s| {
        s.contains("omega-5.5") && s.contains("built-in")
    });
    pane.keys(&["Down", "Down", "Down", "Enter"]);
    let s = pane.wait_for("the omega-5.5 preset", |s| {
        s.contains("Parameters · omega-5.5")
    });
    assert!(s.contains("5.500"), "{s}");

    // μ is the fifth parameter: select it and raise it one step.
    pane.keys(&["j", "j", "j", "j", "l"]);
    pane.wait_for("μ = 0.210", |s| {
        s.lines().any(|l| l.contains('μ') && l.contains("0.210"))
    });

    // Too small: a message instead of garbled panels; the panels come back with the size.
    pane.tmux(&["resize-window", "-t", "e2e", "-x", "70", "-y", "20"]);
    let s = pane.wait_for("the too-small message", |s| {
        s.contains("Terminal too small")
    });
    assert!(!s.contains("Bifurcation diagram"), "{s}");
    pane.tmux(&["resize-window", "-t", "e2e", "-x", "120", "-y", "40"]);
    pane.wait_for("the panels again", |s| s.contains("Bifurcation diagram"));

    pane.keys(&["?"]);
    let s = pane.wait_for("the help", |s| s.contains("show or hide this help"));
    assert!(s.contains("zoom") && s.contains("export"), "{s}");
    pane.keys(&["Escape"]);
    pane.wait_for("the help to close", |s| {
        !s.contains("show or hide this help")
    });

    pane.keys(&["q"]);
    let t0 = Instant::now();
    let status = loop {
        if let Ok(s) = std::fs::read_to_string(&pane.exit_file) {
            break s;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(10),
            "the explorer did not quit"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    assert_eq!(status.trim(), "EXIT:0");
    let alternate = pane.tmux(&["display-message", "-p", "-t", "e2e", "#{alternate_on}"]);
    assert_eq!(
        alternate.trim(),
        "0",
        "the terminal left the alternate screen"
    );
    let _ = std::fs::remove_dir_all(&config);
}
