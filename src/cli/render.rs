//! `rubscope render VIEW`: one panel computed and printed as text, exactly as the explorer draws
//! it; and the plot marker from the global flags (the explorer decides its colours).

use rubscope::analysis::sweep::Direction;

use super::{
    Branch, Cli, CliError, CliResult, Format, MarkerArg, Output, OutputArgs, RenderArgs,
    load_preset, setting_error,
};

impl Cli {
    /// The plot marker of the explorer and `render` (`--marker`, default braille).
    pub fn plot_marker(&self) -> crate::tui::PlotMarker {
        use crate::tui::PlotMarker;
        match self.marker.unwrap_or(MarkerArg::Braille) {
            MarkerArg::Braille => PlotMarker::Braille,
            MarkerArg::Dot => PlotMarker::Dot,
            MarkerArg::Block => PlotMarker::Block,
        }
    }
}

pub(super) fn render(args: &RenderArgs, cli: &Cli) -> CliResult {
    let panel: crate::tui::Panel = args.view.parse().map_err(|_| CliError {
        message: format!(
            "unknown view `{}` (expected bifurcation, phase, spectrum, full-spectrum, time, pq, orbit, floquet, k-omega, params, atlas, cascade or basins)",
            args.view
        ),
        code: 2,
    })?;
    if args.width < 20 || args.height < 8 || args.width > 1000 || args.height > 500 {
        return Err(CliError {
            message: "--width must be in 20..=1000 and --height in 8..=500".into(),
            code: 2,
        });
    }
    let field = match (args.field, panel) {
        (None, _) => rubscope::analysis::atlas::AtlasField::Class,
        (Some(f), crate::tui::Panel::Atlas) => f.field(),
        (Some(_), _) => {
            return Err(CliError {
                message: format!(
                    "--field is the atlas map's: use it with render atlas (not {})",
                    crate::cli::printable(&args.view)
                ),
                code: 2,
            });
        }
    };
    let (mut preset, _) = load_preset(&cli.preset.then(&args.preset))?;
    if let Some(w) = args.omega {
        preset.model.omega = w;
        preset
            .model
            .validate()
            .map_err(|e| setting_error(&e.into(), &[("model.omega", true)]))?;
    }
    if panel == crate::tui::Panel::Cascade {
        super::cascade::check_size(&preset.sweep, 2, false)?;
        if args.branch == Branch::Rest {
            return Err(CliError {
                message:
                    "--branch rest: the cascade follows a continuation branch (use up or down)"
                        .into(),
                code: 2,
            });
        }
    }
    let branch = match args.branch {
        Branch::Up => Some(Direction::Up),
        Branch::Down => Some(Direction::Down),
        Branch::Rest => None,
    };
    let out = Output::open(&OutputArgs {
        format: Format::Csv,
        output: args.output.clone(),
    })?;
    let text = crate::tui::render_with_field(
        panel,
        preset,
        cli.plot_marker(),
        branch,
        (args.width, args.height),
        field,
    )
    .map_err(|message| CliError { message, code: 1 })?;
    let mut out = out;
    out.write_str(&text)?;
    out.write_str("\n")?;
    out.finish()
}
