//! The command line: the data path for papers and scripts. Data goes to stdout or `-o FILE`;
//! progress goes to stderr, only when it is a terminal; errors are one line on stderr with a
//! non-zero exit code.
//!
//! This file dispatches: [`args`] holds the clap definitions, [`output`] the data sink,
//! [`progress`] stderr, [`error`] the failures, [`presets`] loading the preset, [`point`] where
//! a single-ω run starts; one file per command family ([`sweep`], [`orbit`], [`analysis`],
//! [`continuation`], [`atlas`], [`bench`], [`figure`], [`render`]). The file formats are the
//! library's ([`rubscope::io`]).

use rubscope::preset::Preset;

mod analysis;
mod args;
pub mod atlas;
mod basins;
mod bench;
mod cascade;
pub mod continuation;
mod error;
pub mod figure;
mod orbit;
mod output;
mod point;
mod presets;
mod progress;
mod render;
mod sweep;

pub use args::*;
pub use error::*;
pub use output::*;
pub use point::*;
pub use presets::load_preset;
pub use progress::*;

/// Open the explorer on the chosen preset.
pub fn explore(cli: &Cli) -> CliResult {
    let (preset, _) = load_preset(&cli.preset)?;
    // The preset as named, before --set: what the explorer compares against ("modified from").
    let (loaded, _) = Preset::load(cli.preset.spec())?;
    crate::tui::run(preset, loaded, cli.plot_marker(), cli.export_dir.clone())
        .map_err(|message| CliError { message, code: 2 })
}
/// The subcommand's name as it is typed (`atlas show` for the atlas's map).
fn command_name(command: &Command) -> &'static str {
    match command {
        Command::Sweep(_) => "sweep",
        Command::Cascade(_) => "cascade",
        Command::Orbit(_) => "orbit",
        Command::Presets(_) => "presets",
        Command::ZeroOne(_) => "zero-one",
        Command::KSweep(_) => "k-sweep",
        Command::Spectrum(_) => "spectrum",
        Command::Lyapunov(_) => "lyapunov",
        Command::Bench(_) => "bench",
        Command::Render(_) => "render",
        Command::Atlas(a) => match a.action {
            None => "atlas",
            Some(atlas::AtlasAction::Show { .. }) => "atlas show",
            Some(atlas::AtlasAction::Merge { .. }) => "atlas merge",
        },
        Command::Figure(_) => "figure",
        Command::Continue(_) => "continue",
        Command::Basins(a) => match a.action {
            None => "basins",
            Some(basins::BasinsAction::Merge { .. }) => "basins merge",
        },
    }
}

/// Refuse the global flags where they would do nothing: `--marker` draws only in the explorer
/// and `render`, `--progress` shows only in the commands that report progress, `--export-dir`
/// is where the explorer's `e` and `E` write (a subcommand writes to its own `-o`).
fn check_global_flags(cli: &Cli) -> CliResult {
    let name = cli.command.as_ref().map_or("the explorer", command_name);
    if cli.export_dir.is_some() && cli.command.is_some() {
        return Err(usage(format!(
            "--export-dir is the folder of the explorer's exports (e) and figures (E): {name} \
             writes to -o FILE or stdout"
        )));
    }
    if cli.marker.is_some() && !matches!(cli.command, None | Some(Command::Render(_))) {
        return Err(usage(format!(
            "--marker sets the plot marker of the explorer and of render: {name} draws no terminal plot"
        )));
    }
    let reports_progress = !matches!(
        name,
        "the explorer" | "presets" | "render" | "figure" | "atlas show" | "atlas merge"
    );
    if cli.progress && !reports_progress {
        return Err(usage(format!(
            "--progress: {name} reports no progress (sweep, orbit, zero-one, k-sweep, spectrum, \
             lyapunov, bench, atlas and continue do)"
        )));
    }
    Ok(())
}

/// Run the command line: a headless subcommand, or the explorer.
pub fn run_cli(cli: &Cli) -> CliResult {
    check_global_flags(cli)?;
    set_progress_lines(cli.progress);
    match &cli.command {
        None => explore(cli),
        Some(Command::Render(a)) => render::render(a, cli),
        Some(command) => run(command, &cli.preset),
    }
}

/// Run a headless subcommand; `top` holds the preset arguments given before it.
pub fn run(command: &Command, top: &PresetArgs) -> CliResult {
    let load = |sub: &PresetArgs| load_preset(&top.then(sub)).map(|(p, _)| p);
    match command {
        Command::Render(_) => fail("render needs the whole command line"),
        Command::Sweep(a) => sweep::sweep(a, &load(&a.preset)?),
        Command::Cascade(a) => cascade::cascade(a, &load(&a.preset)?),
        Command::Orbit(a) => orbit::orbit(a, &load(&a.preset)?),
        Command::Presets(a) => presets::presets(a, top),
        Command::ZeroOne(a) => analysis::zero_one(a, &load(&a.preset)?),
        Command::KSweep(a) => analysis::k_sweep(a, &load(&a.preset)?),
        Command::Spectrum(a) => analysis::spectrum(a, &load(&a.preset)?),
        Command::Lyapunov(a) => analysis::lyapunov(a, &load(&a.preset)?),
        Command::Bench(a) => bench::run(a, &load(&a.preset)?),
        Command::Continue(a) => continuation::run(a, &load(&a.preset)?),
        Command::Basins(a) => match &a.action {
            Some(basins::BasinsAction::Merge { preset, .. }) => {
                let what = "basins merge takes the preset the shards' sidecars record";
                check_unused_preset_args(top, &a.preset.then(preset), what, "")?;
                basins::basins(a, &Preset::default())
            }
            None => basins::basins(a, &load(&a.preset)?),
        },
        Command::Atlas(a) => {
            let (what, preset) = match &a.action {
                None => return atlas::run(a, &top.then(&a.preset)),
                Some(atlas::AtlasAction::Show { preset, .. }) => (
                    "atlas show reads FILE and the preset its sidecar FILE.meta.json records",
                    preset,
                ),
                Some(atlas::AtlasAction::Merge { preset, .. }) => (
                    "atlas merge takes the preset the shards' sidecars record",
                    preset,
                ),
            };
            check_unused_preset_args(top, &a.preset.then(preset), what, "")?;
            atlas::run(a, top)
        }
        Command::Figure(a) => figure::run(a, &top.then(&a.preset)),
    }
}

/// `--preset`/`--set` where no preset is computed with: given after the subcommand's name they
/// are refused (`what` says why, `hint`, empty or led by a space, what to do instead); given
/// before it, as a wrapper or an alias gives them to every command, they are checked (a mistyped
/// key is still an error) and not used.
pub(super) fn check_unused_preset_args(
    top: &PresetArgs,
    after: &PresetArgs,
    what: &str,
    hint: &str,
) -> CliResult {
    if after.preset.is_some() || !after.sets.is_empty() {
        return Err(usage(format!(
            "{what}: --preset and --set do not apply{hint}"
        )));
    }
    if top.preset.is_some() || !top.sets.is_empty() {
        load_preset(top)?;
    }
    Ok(())
}
/// Remove every temporary output file of this run (the targets stay untouched).
pub fn remove_temporary_files() {
    rubscope::io::remove_temporary_files();
}

/// On SIGTERM, SIGHUP or SIGINT during a subcommand: remove the temporary output files (an
/// existing target stays as it was) and exit with 128 + the signal's number, as the default
/// action would.
pub fn remove_temporary_files_on_signals() {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGQUIT, SIGTERM};
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGTERM, SIGHUP, SIGINT, SIGQUIT])
    else {
        return;
    };
    let _ = std::thread::Builder::new()
        .name("rubscope-signals".into())
        .spawn(move || {
            if let Some(signal) = signals.forever().next() {
                remove_temporary_files();
                std::process::exit(128 + signal);
            }
        });
}

/// The first paragraph of a clap error on one line, without the `error: ` prefix: "the following
/// required arguments were not provided: --input <FILE>".
pub fn one_line_clap_error(rendered: &str) -> String {
    let text: Vec<&str> = rendered
        .lines()
        .map(str::trim)
        .take_while(|l| !l.is_empty())
        .collect();
    let line = text.join(" ");
    let line = line.trim_start_matches("error: ").to_string();
    if line.is_empty() {
        "invalid arguments".into()
    } else {
        line
    }
}
