//! `rubscope atlas show FILE [--field F]`: an atlas file (finished or still running) as a map of
//! letters, one per cell, of its classes or of one of its contact fields (the explorer's atlas
//! view without colour). A file written before the contact columns shows its classes only.

use std::path::Path;

use rubscope::analysis::atlas::AtlasField;

use super::{file_error, print, usage};
use crate::cli::CliResult;

/// `atlas show FILE`: the map of `field` as text (the explorer's atlas view without colour).
pub fn show(path: &Path, width: u16, height: u16, field: AtlasField) -> CliResult {
    if !(20..=1000).contains(&width) || !(6..=500).contains(&height) {
        return Err(usage(
            "--width must be in 20..=1000 and --height in 6..=500",
        ));
    }
    let side = rubscope::io::atlas::read_sidecar(path).map_err(file_error)?;
    let (grid, format) = rubscope::io::atlas::sidecar_grid(path, &side).map_err(file_error)?;
    let (cells, legacy) =
        rubscope::io::atlas::read_cells(path, &grid, format).map_err(file_error)?;
    if legacy && field.is_contact() {
        return Err(file_error(format!(
            "--field {}: {}",
            field.name(),
            rubscope::io::atlas::predates_contact(path, "shown as a contact field")
        )));
    }
    let text = crate::tui::render_atlas_map(&grid, &cells, field, width, height);
    print(&text)
}
