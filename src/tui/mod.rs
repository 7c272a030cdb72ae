//! The explorer: state and update ([`app`]), the key table ([`keys`]), the panels ([`view`]),
//! data export ([`export`]) and the event loop (here).
//!
//! One channel carries every event into the UI thread: key presses and resizes from an input
//! thread, results from the worker. The loop blocks on it, so an idle explorer uses no CPU; it
//! redraws after handling a batch of events, at most ~30 times a second while results stream in
//! and at once after a key press.

pub mod app;
pub mod export;
pub mod keys;
pub mod view;

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::{Duration, Instant};

use ratatui::crossterm::event::{self as ct, KeyEventKind};

use rubscope::preset::{Preset, user_preset_dir};
use rubscope::session::drive::{Needs, compute, drive};
use rubscope::session::figures::screen_figures;
use rubscope::worker::{Update, Worker};

pub use app::PlotMarker;
use app::{App, Command, Theme};
pub use view::Panel;

/// Everything the UI thread reacts to.
#[derive(Debug)]
pub enum Event {
    Input(ct::Event),
    Sim(Update),
    /// One of the [`ENDING_SIGNALS`] (SIGTERM, SIGHUP: a dropped SSH connection, SIGINT,
    /// SIGUSR1, …): restore the terminal and exit.
    Signal(i32),
}

/// How long the UI has to restore the terminal after a signal before the signal thread
/// restores it and exits itself.
const SIGNAL_GRACE: Duration = Duration::from_millis(150);

/// Whether the terminal has been restored (by the UI or by the signal thread, whichever is
/// first; the other then leaves it alone).
static RESTORED: std::sync::Mutex<bool> = std::sync::Mutex::new(false);

/// Leave bracketed paste, the alternate screen and raw mode, once.
fn restore_terminal() -> std::io::Result<()> {
    let mut done = RESTORED.lock().unwrap_or_else(|e| e.into_inner());
    if *done {
        return Ok(());
    }
    *done = true;
    let paste = ratatui::crossterm::execute!(std::io::stdout(), ct::DisableBracketedPaste);
    ratatui::try_restore().and(paste)
}

/// The signals whose default action ends the process (and that a handler may catch): each one
/// restores the terminal first, so none leaves it raw.
const ENDING_SIGNALS: [i32; 12] = {
    use signal_hook::consts::signal::*;
    [
        SIGTERM, SIGHUP, SIGINT, SIGQUIT, SIGUSR1, SIGUSR2, SIGALRM, SIGVTALRM, SIGPROF, SIGIO,
        SIGXCPU, SIGXFSZ,
    ]
};

/// Forward the [`ENDING_SIGNALS`] (SIGTERM, SIGHUP, SIGINT, SIGQUIT, SIGUSR1, …) into the UI's
/// channel; if the UI has not restored the terminal within [`SIGNAL_GRACE`], restore it here and
/// exit with 128 + the signal.
fn forward_signals(tx: mpsc::Sender<Event>) -> Result<(), String> {
    let mut signals = signal_hook::iterator::Signals::new(ENDING_SIGNALS)
        .map_err(|e| format!("cannot handle signals: {e}"))?;
    std::thread::Builder::new()
        .name("rubscope-signals".into())
        .spawn(move || {
            if let Some(signal) = signals.forever().next() {
                let _ = tx.send(Event::Signal(signal));
                std::thread::sleep(SIGNAL_GRACE);
                let _ = restore_terminal();
                std::process::exit(128 + signal);
            }
        })
        .map(|_| ())
        .map_err(|e| format!("cannot start the signal thread: {e}"))
}

impl From<Update> for Event {
    fn from(u: Update) -> Self {
        Event::Sim(u)
    }
}

/// Set by the panic hook: a thread panicked (the terminal is already restored).
static PANICKED: AtomicBool = AtomicBool::new(false);

/// Run the explorer on `preset` (the `loaded` one with the command line's `--set`) until the
/// user quits, drawing plots with `marker`, in colour unless NO_COLOR is set
/// (https://no-color.org). Errors are one line for stderr.
pub fn run(
    preset: Preset,
    loaded: Preset,
    marker: PlotMarker,
    export_dir: Option<PathBuf>,
) -> Result<(), String> {
    let theme = Theme {
        color: std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty()),
        marker,
    };
    let export_dir = export_dir.unwrap_or_else(|| PathBuf::from("."));
    if !export_dir.is_dir() {
        return Err(format!(
            "--export-dir {}: not a folder (create it first)",
            export::full_path(&export_dir).display()
        ));
    }
    if !std::io::stdin().is_terminal() || !std::io::stdout().is_terminal() {
        return Err(
            "the explorer needs a terminal (stdin and stdout are not a TTY); use a subcommand instead, e.g. `rubscope render bifurcation` or `rubscope sweep` (see rubscope --help)"
                .into(),
        );
    }
    let (tx, rx) = mpsc::channel::<Event>();
    let mut worker = Worker::spawn(tx.clone());
    let mut terminal = set_up_terminal(tx)?;
    let mut app = App::new(preset, theme);
    // Parameters set on the command line (--set) are changes from the named preset.
    app.session.baseline = loaded;
    app.export_dir = export_dir;
    app.screen = terminal.size().ok().map(|s| (s.width, s.height));
    let cmds = app.start();
    execute(&mut app, &worker, cmds);
    let (result, signal) = event_loop(&mut terminal, &mut app, &worker, &rx);
    // Never waits on a job (see Worker::shutdown): the terminal is back within milliseconds.
    worker.shutdown();
    let restored = restore_terminal();
    if let Some(s) = signal {
        std::process::exit(128 + s);
    }
    result?;
    restored.map_err(|e| format!("cannot restore the terminal: {e}"))
}

/// Take over the terminal (raw mode, alternate screen, bracketed paste), make a panic and the
/// ending signals restore it, and start the input thread that sends key presses into `tx`.
fn set_up_terminal(tx: mpsc::Sender<Event>) -> Result<ratatui::DefaultTerminal, String> {
    forward_signals(tx.clone())?;
    let terminal = ratatui::try_init().map_err(|e| {
        let _ = restore_terminal();
        format!("cannot set up the terminal: {e}")
    })?;
    // A paste arrives as one event (not as keys, one per character).
    if let Err(e) = ratatui::crossterm::execute!(std::io::stdout(), ct::EnableBracketedPaste) {
        let _ = restore_terminal();
        return Err(format!("cannot set up the terminal: {e}"));
    }
    // After ratatui's hook (which restores the terminal and prints the message): remember it.
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let _ = ratatui::crossterm::execute!(std::io::stdout(), ct::DisableBracketedPaste);
        previous(info);
        PANICKED.store(true, Ordering::SeqCst);
    }));
    // Input thread: blocking reads; it ends when the UI has gone (the send fails).
    std::thread::Builder::new()
        .name("rubscope-input".into())
        .spawn(move || {
            while let Ok(ev) = ct::read() {
                if tx.send(Event::Input(ev)).is_err() {
                    break;
                }
            }
        })
        .map_err(|e| format!("cannot start the input thread: {e}"))?;

    Ok(terminal)
}

/// Draw, wait for events, handle them, until the user quits, a signal arrives or a panic was
/// caught: the result and the signal, if one ended it. While only results stream in, redraws
/// come at most every frame interval; after a key press at once.
fn event_loop(
    terminal: &mut ratatui::DefaultTerminal,
    app: &mut App,
    worker: &Worker,
    rx: &mpsc::Receiver<Event>,
) -> (Result<(), String>, Option<i32>) {
    let frame_interval = Duration::from_millis(33);
    let mut signal = None;
    let result = loop {
        if let Err(e) = terminal.draw(|f| view::draw(f, app)) {
            break Err(format!("cannot draw: {e}"));
        }
        let last_draw = Instant::now();
        let Ok(first) = rx.recv() else {
            break Ok(());
        };
        if let Event::Signal(s) = first {
            signal = Some(s);
            break Ok(());
        }
        let mut urgent = handle(app, worker, first);
        // Drain what is queued; while only results stream in, keep collecting until the frame
        // interval has passed so a fast sweep does not redraw hundreds of times a second.
        loop {
            let wait = if urgent {
                Duration::ZERO
            } else {
                frame_interval.saturating_sub(last_draw.elapsed())
            };
            match rx.recv_timeout(wait) {
                Ok(Event::Signal(s)) => {
                    signal = Some(s);
                    break;
                }
                Ok(ev) => urgent |= handle(app, worker, ev),
                Err(RecvTimeoutError::Timeout) => break,
                Err(RecvTimeoutError::Disconnected) => break,
            }
            if app.quit {
                break;
            }
        }
        if PANICKED.load(Ordering::SeqCst) {
            break Err("internal error (see the message above); the terminal was restored".into());
        }
        if app.quit || signal.is_some() {
            break Ok(());
        }
    };
    (result, signal)
}

/// Handle one event; true if it came from the user (redraw at once).
fn handle(app: &mut App, worker: &Worker, ev: Event) -> bool {
    match ev {
        Event::Input(ct::Event::Key(key)) if key.kind == KeyEventKind::Press => {
            // Behind the "terminal too small" screen only quitting acts: nothing else can be
            // seen to happen there.
            let too_small = app
                .screen
                .is_some_and(|(w, h)| w < view::MIN_WIDTH || h < view::MIN_HEIGHT);
            if let Some(action) = keys::action_for(app.mode(), key)
                && (!too_small || action == keys::Action::Quit)
            {
                let cmds = app.update(action);
                execute(app, worker, cmds);
            }
            true
        }
        Event::Input(ct::Event::Paste(text)) => {
            app.paste(&text);
            true
        }
        Event::Input(ct::Event::Resize(w, h)) => {
            let cmds = app.resize(w, h);
            execute(app, worker, cmds);
            true
        }
        Event::Input(_) | Event::Signal(_) => false,
        Event::Sim(update) => {
            let cmds = app.apply(update);
            execute(app, worker, cmds);
            false
        }
    }
}

/// Carry out the commands of an update.
fn execute(app: &mut App, worker: &Worker, cmds: Vec<Command>) {
    for cmd in cmds {
        match cmd {
            Command::Worker(request) => {
                if !worker.send(request) {
                    app.session.message = Some(app::Message {
                        text: "the simulation worker has stopped".into(),
                        error: true,
                    });
                }
            }
            Command::SavePreset { name, overwrite } => {
                let Some(dir) = user_preset_dir() else {
                    app.session.message = Some(app::Message {
                        text: "no preset folder: set XDG_CONFIG_HOME or HOME".into(),
                        error: true,
                    });
                    continue;
                };
                let path = dir.join(format!("{name}.toml"));
                if !overwrite && path.exists() {
                    // Ask first: Enter replaces the file, Esc keeps it.
                    app.input = Some(app::Input::prefilled(
                        app::InputTarget::Overwrite(name),
                        String::new(),
                    ));
                    continue;
                }
                let preset = app.session.preset_to_save(&name);
                app.session.message = Some(match preset.save_to(&dir) {
                    Ok(path) => {
                        app.session.saved_as(&name);
                        app::Message {
                            text: format!("saved {}", path.display()),
                            error: false,
                        }
                    }
                    Err(e) => app::Message {
                        text: e.0,
                        error: true,
                    },
                });
            }
            Command::ExportFigures => {
                app.session.message = Some(export_figures(app));
            }
            Command::Export => {
                let completeness = export::Completeness::of(app);
                let dir = export::default_dir(app, &completeness);
                app.session.message = Some(match export::export(app, &dir, &completeness) {
                    Ok(files) => app::Message {
                        text: export::message(files.len(), &dir, &completeness),
                        error: false,
                    },
                    Err(e) => app::Message {
                        text: format!("export failed: {e}"),
                        error: true,
                    },
                });
            }
        }
    }
}

/// What `panel` draws: everything the explorer shows in it (the bifurcation diagram with the
/// continued orbits and their marks, as on screen once both sweeps are done).
pub fn needs_of(panel: view::Panel) -> Needs {
    use view::Panel;
    Needs {
        sweeps: matches!(
            panel,
            Panel::Bifurcation | Panel::KOmega | Panel::Params | Panel::Floquet | Panel::Cascade
        ),
        analysis: matches!(
            panel,
            Panel::Phase
                | Panel::Spectrum
                | Panel::FullSpectrum
                | Panel::Time
                | Panel::ZeroOne
                | Panel::Orbit
                | Panel::Params
        ),
        k_omega: panel == Panel::KOmega,
        orbits: matches!(panel, Panel::Bifurcation | Panel::Floquet),
        atlas: panel == Panel::Atlas,
        cascade: panel == Panel::Cascade,
    }
}

/// `E`: the panels on screen as SVG files in the export folder (`--export-dir`, else the
/// current folder), named after the panel, the
/// cursor's ω and the followed branch (`rubscope-phase-w3.600-up.svg`; `-2`, `-3`, … if taken).
fn export_figures(app: &App) -> app::Message {
    let mut written = Vec::new();
    let mut skipped = Vec::new();
    for (name, figure) in screen_figures(&app.session, app.shown, app.analysis_figures()) {
        let fig = match figure {
            Ok(f) => f,
            Err(why) => {
                skipped.push(format!("{name}: {why}"));
                continue;
            }
        };
        let base = format!(
            "rubscope-{name}-w{:.3}-{}",
            app.session.cursor(),
            app.session.follow
        );
        let mut path = app.export_dir.join(format!("{base}.svg"));
        let mut n = 2;
        while path.exists() {
            path = app.export_dir.join(format!("{base}-{n}.svg"));
            n += 1;
        }
        match fig.write(&path, rubscope::figure::FileFormat::Svg) {
            Ok(_) => written.push(export::full_path(&path).display().to_string()),
            Err(e) => skipped.push(format!("{name}: {}", e.0)),
        }
    }
    let partial = if export::Completeness::of(app).complete() {
        ""
    } else {
        " (from partial data: some jobs are still running)"
    };
    let mut text = format!(
        "wrote {} SVG figures{partial}: {}",
        written.len(),
        written.join(", ")
    );
    if !skipped.is_empty() {
        text.push_str(&format!("; not written: {}", skipped.join("; ")));
    }
    app::Message {
        text,
        error: written.is_empty(),
    }
}

/// Compute what `panel` needs without threads or a terminal (the session's headless
/// [`drive`]) and render it as text: the same view code as the explorer, drawn into a buffer of
/// `width`×`height`, with `marker` for the plots and the atlas's map showing `field`
/// (`render atlas --field`; the class by default).
pub fn render_with_field(
    panel: view::Panel,
    preset: Preset,
    marker: PlotMarker,
    branch: Option<rubscope::analysis::sweep::Direction>,
    (width, height): (u16, u16),
    field: rubscope::analysis::atlas::AtlasField,
) -> Result<String, String> {
    use view::Panel;
    let area = ratatui::layout::Rect::new(0, 0, width, height);
    // Text has no colours: every mark is drawn as under NO_COLOR (the atlas in letters, the
    // sweeps and orbits in their own glyphs), so the printed screen tells them apart.
    let theme = Theme {
        color: false,
        marker,
    };
    let mut app = App::new(preset, theme);
    app.session.atlas.field = field;
    if panel == Panel::Atlas {
        // The atlas alone, fitted to the area, on the branch (its rows are continuations).
        let Some(direction) = branch else {
            return Err(
                "the atlas's rows follow a continuation branch: use --branch up or down".into(),
            );
        };
        app.session.follow = direction;
        let requests = app
            .show_atlas(Some(area))
            .into_iter()
            .filter_map(|c| match c {
                Command::Worker(r) => Some(r),
                _ => None,
            })
            .collect();
        drive(&mut app.session, requests, branch, needs_of(panel))?;
    } else if panel == Panel::Basins {
        // The basins at the preset's ω (coarse, then fine), as the explorer computes them.
        app.session = rubscope::session::basins::compute(app.session.preset.clone())?;
    } else {
        app.session = compute(app.session.preset.clone(), branch, needs_of(panel))?;
    }
    app.view = match panel {
        Panel::Spectrum => app::AnalysisView::Spectrum,
        Panel::FullSpectrum => app::AnalysisView::FullSpectrum,
        Panel::Time => app::AnalysisView::Time,
        Panel::ZeroOne => app::AnalysisView::ZeroOne,
        Panel::Orbit => app::AnalysisView::Orbit,
        Panel::Floquet => app::AnalysisView::Floquet,
        _ => app::AnalysisView::Phase,
    };
    let mut buf = ratatui::buffer::Buffer::empty(area);
    view::render_panel(panel, &app, area, &mut buf);
    Ok(view::buffer_to_text(&buf))
}

/// The atlas map of `grid` showing `field` of `cells` (row-major, `None` not computed) as text
/// of `width`×`height`: the explorer's atlas view without colour or cursor, as `rubscope atlas
/// show` prints a file.
pub fn render_atlas_map(
    grid: &rubscope::analysis::atlas::AtlasGrid,
    cells: &[Option<rubscope::analysis::atlas::CellSummary>],
    field: rubscope::analysis::atlas::AtlasField,
    width: u16,
    height: u16,
) -> String {
    let map = view::atlas::AtlasMap {
        grid,
        cells,
        field,
        cursor: None,
        color: false,
        symbols: false,
    };
    let area = ratatui::layout::Rect::new(0, 0, width, height);
    let mut buf = ratatui::buffer::Buffer::empty(area);
    map.render(area, &mut buf);
    let mut text = view::buffer_to_text(&buf).trim_end().to_string();
    text.push('\n');
    text
}
