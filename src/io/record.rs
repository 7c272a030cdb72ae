//! The record every JSON output carries: the preset the data was computed with.

use crate::model::Params;
use crate::preset::Preset;

/// The preset as JSON (the `"preset"` key of every JSON output): every section and key of
/// [`Preset`], with `sweep` replaced by the run's sweep settings when given.
pub fn preset_json(
    preset: &Preset,
    sweep: Option<&crate::analysis::sweep::SweepSettings>,
) -> serde_json::Value {
    let mut p = preset.clone();
    if let Some(s) = sweep {
        p.sweep = *s;
    }
    serde_json::to_value(&p).unwrap_or(serde_json::Value::Null)
}

/// The preset that was computed: the run's parameters (its ω, not the preset's cursor) in
/// place of the preset's, for the JSON record.
pub fn computed_preset(preset: &Preset, params: &Params) -> Preset {
    let mut p = preset.clone();
    p.model = *params;
    p
}
