//! Loading the preset (`--preset`, `--set`) and `rubscope presets` (the list, or one preset as
//! TOML).

use std::fmt::Write as _;

use rubscope::preset::{Preset, Source, list_presets};

use super::{
    CliResult, Format, Output, OutputArgs, PresetArgs, PresetsAction, PresetsArgs,
    check_unused_preset_args, note_input, printable, usage,
};

/// Load the preset and apply the overrides. A preset file is remembered as an input, which
/// `-o` then refuses to overwrite.
pub fn load_preset(args: &PresetArgs) -> CliResult<(Preset, Source)> {
    let (mut preset, source) = Preset::load(args.spec())?;
    if let Source::File(path) = &source {
        note_input(path);
    }
    preset.apply_overrides(&args.sets)?;
    Ok((preset, source))
}
/// `rubscope presets`: the list, or one preset as TOML with the `--set` overrides applied (`top`:
/// the preset arguments before the subcommand).
pub(super) fn presets(args: &PresetsArgs, top: &PresetArgs) -> CliResult {
    let given = top.then(&args.preset);
    let mut out = Output::open(&OutputArgs {
        format: Format::Csv,
        output: None,
    })?;
    match &args.action {
        Some(PresetsAction::Show { name, preset }) => {
            let given = given.then(preset);
            if name.is_some() && given.preset.is_some() {
                return Err(usage(
                    "presets show NAME names the preset: give NAME or --preset, not both",
                ));
            }
            let Some(spec) = name.clone().or(given.preset) else {
                return Err(usage(
                    "presets show needs NAME (a preset's name or a TOML file) or --preset",
                ));
            };
            let (p, _) = load_preset(&PresetArgs {
                preset: Some(spec),
                sets: given.sets,
            })?;
            out.write_str(&p.to_toml())?;
        }
        None => {
            check_unused_preset_args(
                top,
                &args.preset,
                "presets lists every preset",
                " (to print one with overrides: rubscope presets show NAME --set KEY=VALUE)",
            )?;
            let list = list_presets();
            let width = list
                .iter()
                .map(|e| printable(&e.name).chars().count())
                .max()
                .unwrap_or(0);
            let mut buf = String::new();
            for e in &list {
                let kind = match &e.source {
                    Source::Builtin => "built-in".to_string(),
                    Source::File(p) => p.display().to_string(),
                };
                let text = e
                    .error
                    .as_deref()
                    .map_or(e.description.clone(), |err| format!("INVALID: {err}"));
                let name = printable(&e.name);
                let pad = width.saturating_sub(name.chars().count());
                let _ = writeln!(
                    buf,
                    "{name}{:pad$}  {}  [{}]",
                    "",
                    printable(&text),
                    printable(&kind)
                );
            }
            if let Some(dir) = rubscope::preset::user_preset_dir() {
                let _ = writeln!(
                    buf,
                    "\nuser presets: {}",
                    printable(&dir.display().to_string())
                );
            }
            out.write_str(&buf)?;
        }
    }
    out.finish()
}
