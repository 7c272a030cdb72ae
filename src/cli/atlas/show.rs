//! `rubscope atlas show FILE`: an atlas file (finished or still running) as a map of letters,
//! one per cell (the explorer's atlas view without colour).

use std::path::Path;

use super::{file_error, print, usage};
use crate::cli::CliResult;

/// `atlas show FILE`: the map as text (the explorer's atlas view without colour).
pub fn show(path: &Path, width: u16, height: u16) -> CliResult {
    if !(20..=1000).contains(&width) || !(6..=500).contains(&height) {
        return Err(usage(
            "--width must be in 20..=1000 and --height in 6..=500",
        ));
    }
    let side = rubscope::io::atlas::read_sidecar(path).map_err(file_error)?;
    let (grid, format) = rubscope::io::atlas::sidecar_grid(path, &side).map_err(file_error)?;
    let cells = rubscope::io::atlas::read_classes(path, &grid, format).map_err(file_error)?;
    let text = crate::tui::render_atlas_map(&grid, &cells, width, height);
    print(&text)
}
