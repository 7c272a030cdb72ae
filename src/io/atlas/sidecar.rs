//! The atlas's sidecar `FILE.meta.json`: what makes two atlas files the same atlas (the
//! identity: preset, grid, direction, λ and K settings, format, shard, version) and the progress
//! (`rows_done`, `rows_total`, `complete`); reading it back, with the grid it records checked.

use std::path::Path;

use serde_json::{Value, json};

pub use crate::io::grid_file::{
    MAX_SIDECAR_BYTES, comparable, sidecar_path, sidecar_value, through_text,
};

use crate::analysis::atlas::{Atlas, AtlasGrid};
use crate::preset::Preset;

use super::AtlasFormat;

/// The largest grid `rubscope atlas` accepts, in cells (--x COUNT × --y COUNT): with the
/// paper's 500 periods a cell, 5·10¹⁰ forcing periods, about a CPU month at 20 000
/// periods per core second.
pub const MAX_CELLS: usize = 100_000_000;

/// What makes two atlas files the same atlas (and, with the shard, the same command).
pub fn identity(
    atlas: &Atlas,
    preset: &Preset,
    format: AtlasFormat,
    shard: Option<(usize, usize)>,
) -> Value {
    // The atlas integrates every period whatever `sweep.recording` says: the key is left out, so
    // shards and sidecars that differ only there (or predate it) are the same atlas.
    let mut preset_value = crate::io::preset_json(preset, None);
    if let Some(sweep) = preset_value.get_mut("sweep").and_then(Value::as_object_mut) {
        sweep.remove("recording");
    }
    let v = json!({
        "rubscope": "atlas",
        "version": env!("CARGO_PKG_VERSION"),
        "preset": preset_value,
        "grid": atlas.grid,
        "direction": atlas.direction.to_string(),
        "lyapunov": atlas.lyapunov.map(|l| json!({
            "transient_periods": atlas.analysis_transient,
            "intervals": l.intervals,
            "transient_intervals": l.transient_intervals,
            "separation": l.separation,
        })),
        "zero_one": atlas.zero_one.is_some(),
        "format": format.name(),
        "shard": shard.map(|(i, n)| json!({"index": i, "count": n})),
    });
    // Through text and back, so that it compares equal to a sidecar read from disk whatever the
    // float parser does.
    through_text(v)
}

/// The sidecar of the atlas file `path` ([`crate::io::grid_file::read_sidecar`]).
pub fn read_sidecar(path: &Path) -> Result<Value, String> {
    crate::io::grid_file::read_sidecar::<super::AtlasFile>(path)
}

/// The rules every atlas grid meets, from the command line or from a sidecar: each axis valid
/// ([`AtlasGrid::validate`]: a known parameter, 1..=10⁵ values over an admissible range), at most
/// [`MAX_CELLS`] cells, and every value distinct as the text the file records (two values that
/// print the same would make two rows with one y).
pub fn check_grid(grid: &AtlasGrid) -> Result<(), String> {
    grid.validate()?;
    if grid.cells() > MAX_CELLS {
        return Err(format!(
            "--x/--y: the grid has {} × {} = {} cells, above the cap of {MAX_CELLS} (10⁸); \
             use fewer points on --x or --y",
            grid.x.count,
            grid.y.count,
            grid.cells()
        ));
    }
    for (flag, axis) in [("--x", &grid.x), ("--y", &grid.y)] {
        let mut seen = std::collections::HashSet::with_capacity(axis.count);
        for i in 0..axis.count {
            let v = axis.value_at(i);
            if !seen.insert(v.to_string()) {
                return Err(format!(
                    "{flag} {}: two of its values are both written {v} (the range is too narrow \
                     for {} values at f64 precision); use fewer values or a wider range",
                    axis.spec(),
                    axis.count
                ));
            }
        }
    }
    Ok(())
}

/// The grid and format recorded in a sidecar, checked as a new run's grid is ([`check_grid`]).
pub fn sidecar_grid(path: &Path, sidecar: &Value) -> Result<(AtlasGrid, AtlasFormat), String> {
    let invalid = |e: String| format!("{}: the sidecar has no valid grid: {e}", path.display());
    let grid: AtlasGrid =
        serde_json::from_value(sidecar["grid"].clone()).map_err(|e| invalid(e.to_string()))?;
    check_grid(&grid).map_err(invalid)?;
    let format = match sidecar["format"].as_str() {
        Some("csv") => AtlasFormat::Csv,
        Some("json") => AtlasFormat::Json,
        _ => {
            return Err(format!("{}: the sidecar names no format", path.display()));
        }
    };
    Ok((grid, format))
}
