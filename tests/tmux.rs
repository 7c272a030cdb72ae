//! The real explorer end to end, in a tmux pane of 120×40: wait for the diagram, load a preset,
//! change a parameter, open and close the help, open the atlas and apply a cell, quit — then
//! check the exit status and that the terminal left the alternate screen. Skipped (with a note) where tmux is not installed.

use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

struct Pane {
    socket: String,
    exit_file: PathBuf,
}

/// A preset small enough that the diagram fills in a second or two.
const QUICK: &str = "--set sweep.steps=46 --set sweep.transient_periods=100 --set sweep.record_periods=40 --set zero_one.samples=8000 --set n_cut=800 --set c_count=20";

impl Pane {
    /// The explorer with `args` in a fresh tmux server and a 120×40 pane. When it ends, the
    /// shell writes `EXIT:<status>` to the exit file and the pane's terminal settings (`stty -a`)
    /// to `<exit file>.stty`.
    fn start(tag: &str, args: &str) -> Pane {
        let id = std::process::id();
        let pane = Pane {
            socket: format!("rubscope-{tag}-{id}"),
            exit_file: std::env::temp_dir().join(format!("rubscope-{tag}-{id}.exit")),
        };
        let config = std::env::temp_dir().join(format!("rubscope-{tag}-config-{id}"));
        let cmd = format!(
            "XDG_CONFIG_HOME={} {} {args}; echo EXIT:$? > {exit}.tmp; stty -a > {exit}.stty; mv {exit}.tmp {exit}; sleep 30",
            config.display(),
            env!("CARGO_BIN_EXE_rubscope"),
            exit = pane.exit_file.display()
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
        pane
    }

    /// The explorer's process id (the child of the pane's shell).
    fn explorer_pid(&self) -> u32 {
        let shell = self.tmux(&["display-message", "-p", "-t", "e2e", "#{pane_pid}"]);
        let shell = shell.trim();
        let children = std::fs::read_to_string(format!("/proc/{shell}/task/{shell}/children"))
            .unwrap_or_default();
        children
            .split_whitespace()
            .next()
            .and_then(|p| p.parse().ok())
            .unwrap_or_else(|| panic!("no explorer process under the pane's shell {shell}"))
    }

    /// Wait at most `limit` for the explorer to end; its exit status line.
    fn exit_status(&self, limit: Duration) -> Option<String> {
        let t0 = Instant::now();
        loop {
            if let Ok(s) = std::fs::read_to_string(&self.exit_file) {
                return Some(s.trim().to_string());
            }
            if t0.elapsed() > limit {
                return None;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Whether the terminal is back: out of the alternate screen, and echo and canonical mode
    /// on in the pane's terminal after the explorer ended.
    fn assert_terminal_restored(&self, what: &str) {
        let alternate = self.tmux(&["display-message", "-p", "-t", "e2e", "#{alternate_on}"]);
        assert_eq!(
            alternate.trim(),
            "0",
            "{what}: still in the alternate screen"
        );
        let stty = std::fs::read_to_string(self.exit_file.with_extension("exit.stty"))
            .unwrap_or_else(|e| panic!("{what}: no stty output: {e}"));
        let flags: Vec<&str> = stty.split_whitespace().collect();
        assert!(
            flags.contains(&"echo") && flags.contains(&"icanon"),
            "{what}: echo and icanon must be on: {stty}"
        );
    }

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
        let _ = std::fs::remove_file(self.exit_file.with_extension("exit.stty"));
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
    let config = std::env::temp_dir().join(format!("rubscope-e2e-config-{id}"));
    let pane = Pane::start("e2e", QUICK);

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

    // The atlas in the diagram's place, with its legend; Enter sets ω and μ to its cursor's
    // cell; a goes back to the diagram.
    pane.keys(&["a"]);
    let s = pane.wait_for("the atlas", |s| {
        s.contains("Chaos atlas ω × μ") && s.contains("not computed")
    });
    assert!(s.contains("period 1") && s.contains("Enter apply"), "{s}");
    assert!(!s.contains("Bifurcation diagram"), "{s}");
    pane.keys(&["Right", "Enter"]);
    pane.wait_for("the cell applied", |s| s.contains("the atlas:"));
    pane.keys(&["a"]);
    pane.wait_for("the diagram again", |s| s.contains("Bifurcation diagram"));

    // Keys as the terminal really sends them (crossterm's decoder, not a constructed event):
    // ⇧Tab goes back from the phase portrait to the last view of the cycle, Tab forward again.
    pane.keys(&["BTab"]);
    pane.wait_for("⇧Tab to the Floquet view", |s| {
        s.contains("Floquet multipliers")
    });
    pane.keys(&["Tab"]);
    pane.wait_for("Tab back to the phase portrait", |s| {
        s.contains("Phase portrait")
    });
    // The value editor: the pre-filled ω is replaced by what is typed, not appended to.
    pane.keys(&["k", "k", "k", "k", "Enter", "4", ".", "5", "Enter"]);
    pane.wait_for("ω typed as 4.5", |s| {
        s.lines().any(|l| l.contains("│ω") && l.contains("4.500"))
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
    pane.assert_terminal_restored("q");
    let _ = std::fs::remove_dir_all(&config);
}

/// SIGTERM, SIGHUP (a dropped SSH connection), SIGINT, and SIGUSR1, SIGUSR2 and SIGALRM (whose
/// default action also ends a process) restore the terminal and end the explorer with 128 + the
/// signal's number (Linux numbering).
#[test]
fn signals_restore_the_terminal() {
    if !have_tmux() {
        eprintln!("tmux not installed: skipping the signal test");
        return;
    }
    for (signal, code) in [
        ("TERM", 143),
        ("HUP", 129),
        ("INT", 130),
        ("USR1", 138),
        ("USR2", 140),
        ("ALRM", 142),
    ] {
        let pane = Pane::start(&format!("sig{signal}"), QUICK);
        pane.wait_for("the explorer", |s| s.contains("Bifurcation diagram"));
        let pid = pane.explorer_pid();
        let killed = Command::new("kill")
            .args(["-s", signal, &pid.to_string()])
            .status()
            .expect("kill runs");
        assert!(killed.success());
        let status = pane
            .exit_status(Duration::from_secs(10))
            .unwrap_or_else(|| panic!("SIG{signal} did not end the explorer"));
        assert_eq!(status, format!("EXIT:{code}"), "SIG{signal}");
        pane.assert_terminal_restored(&format!("SIG{signal}"));
    }
}

/// The repro: ζ = 1e12 typed in the explorer used to freeze every job and make `q` hang.
/// Now the value is refused with its range; and `q` while a long job computes (a transient of
/// 10⁸ periods at the tightest tolerance) exits 0 within a second with the terminal restored.
#[test]
fn quitting_while_a_job_computes_is_immediate() {
    if !have_tmux() {
        eprintln!("tmux not installed: skipping the quit test");
        return;
    }
    let pane = Pane::start(
        "stuck",
        "--set sweep.transient_periods=100000000 --set settle_tolerance=0 --set rtol=1e-14 --set atol=1e-14",
    );
    pane.wait_for("the explorer", |s| s.contains("Parameters · paper"));
    // ζ is the third parameter (ω, u, ζ, …); the editor opens pre-filled with the current
    // 0.600, selected, so the typed text replaces it: the value is 1e12.
    pane.keys(&["j", "j", "Enter"]);
    pane.tmux(&["send-keys", "-t", "e2e", "-l", "1e12"]);
    pane.keys(&["Enter"]);
    pane.wait_for("ζ ≈ 1e12 refused", |s| {
        s.contains("model.zeta must be in")
    });
    pane.tmux(&["send-keys", "-t", "e2e", "q"]);
    // A liveness bound, not a speed claim: before, quitting waited for the job forever (the
    // job alone takes hours), so a generous bound still tells the two apart.
    let status = pane
        .exit_status(Duration::from_secs(20))
        .expect("q did not end the explorer within 20 s");
    assert_eq!(status, "EXIT:0");
    pane.assert_terminal_restored("q");
}

/// A megabyte pasted into the value editor (bracketed paste, as a terminal sends it) is one
/// event, refused whole with a message; the explorer stays responsive and `q` then quits with
/// the terminal restored. Before, each pasted character was a key whose handling grew with the
/// text: such a paste froze the UI for over ten minutes, Ctrl-C included.
#[test]
fn a_huge_paste_is_refused_at_once_and_q_still_quits() {
    if !have_tmux() {
        eprintln!("tmux not installed: skipping the paste test");
        return;
    }
    let pane = Pane::start("paste", QUICK);
    pane.wait_for("the explorer", |s| s.contains("Parameters · paper"));
    let big = std::env::temp_dir().join(format!("rubscope-paste-{}.txt", std::process::id()));
    std::fs::write(&big, "9".repeat(1 << 20)).expect("write the paste");
    pane.keys(&["Enter"]);
    pane.tmux(&["load-buffer", &big.display().to_string()]);
    // -p: bracketed, as the application asked for it.
    pane.tmux(&["paste-buffer", "-p", "-t", "e2e"]);
    let _ = std::fs::remove_file(&big);
    pane.wait_for("the paste refused", |s| s.contains("paste refused"));
    pane.keys(&["Escape"]);
    pane.tmux(&["send-keys", "-t", "e2e", "q"]);
    // A liveness bound, not a speed claim: before, the UI stayed frozen for minutes.
    let status = pane
        .exit_status(Duration::from_secs(10))
        .expect("q did not end the explorer after the paste");
    assert_eq!(status, "EXIT:0");
    pane.assert_terminal_restored("q after a paste");
}
