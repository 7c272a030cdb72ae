//! Progress on stderr (a live line on a terminal, `--progress` lines elsewhere) and the one-line
//! messages every command writes there, made printable.

use std::io::{IsTerminal, Write};
use std::sync::Mutex;
use std::time::Instant;

/// Whether `--progress` asked for progress lines also when stderr is not a terminal.
static PROGRESS_LINES: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Set by `--progress`.
pub fn set_progress_lines(on: bool) {
    PROGRESS_LINES.store(on, std::sync::atomic::Ordering::Relaxed);
}

/// How progress is shown on stderr.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ProgressStyle {
    /// Not at all (stderr is not a terminal and `--progress` was not given).
    Off,
    /// One line rewritten in place, up to 10 times a second (stderr is a terminal).
    Live,
    /// A plain line every [`PROGRESS_LINE_INTERVAL`] (`--progress`, stderr a file or a pipe).
    Lines,
}

/// Interval of the `--progress` lines when stderr is not a terminal.
pub const PROGRESS_LINE_INTERVAL: std::time::Duration = std::time::Duration::from_secs(5);

/// Progress on stderr: a live line on a terminal; with `--progress` elsewhere, the first update
/// and then a line every five seconds; otherwise nothing.
pub struct Progress {
    style: ProgressStyle,
    started: Instant,
    last: Mutex<Instant>,
}

impl Progress {
    pub fn new() -> Self {
        let style = if std::io::stderr().is_terminal() {
            ProgressStyle::Live
        } else if PROGRESS_LINES.load(std::sync::atomic::Ordering::Relaxed) {
            ProgressStyle::Lines
        } else {
            ProgressStyle::Off
        };
        let now = Instant::now();
        Progress {
            style,
            started: now,
            // In the past, so the first update shows at once.
            last: Mutex::new(now.checked_sub(PROGRESS_LINE_INTERVAL).unwrap_or(now)),
        }
    }

    /// Show `message` (rate-limited).
    pub fn update(&self, message: impl FnOnce() -> String) {
        let interval = match self.style {
            ProgressStyle::Off => return,
            ProgressStyle::Live => std::time::Duration::from_millis(100),
            ProgressStyle::Lines => PROGRESS_LINE_INTERVAL,
        };
        let Ok(mut last) = self.last.lock() else {
            return;
        };
        if last.elapsed() < interval {
            return;
        }
        *last = Instant::now();
        let text = printable(&message()).into_owned();
        let t = self.started.elapsed().as_secs_f64();
        let mut err = std::io::stderr().lock();
        let _ = match self.style {
            ProgressStyle::Live => write!(err, "\r\x1b[2K{text} ({t:.1} s)"),
            _ => writeln!(err, "rubscope: progress: {text} ({t:.0} s)"),
        };
        let _ = err.flush();
    }

    pub fn done(&self) {
        if self.style == ProgressStyle::Live {
            let _ = write!(std::io::stderr(), "\r\x1b[2K");
        }
    }
}

pub use rubscope::io::printable;

/// Write one line to stderr, made [`printable`]; a failure to write (stderr closed or full) is
/// ignored, never a panic.
pub fn say(line: &str) {
    let mut err = std::io::stderr().lock();
    let _ = writeln!(err, "{}", printable(line));
}

impl Default for Progress {
    fn default() -> Self {
        Self::new()
    }
}
