//! The chaos atlas's files (`rubscope atlas`, and the explorer's `atlas.csv`).
//!
//! The atlas file is also the progress log. Rows are appended as they finish (each row one
//! `write` of whole lines, flushed), in whatever order the threads finish them; a sidecar
//! `FILE.meta.json` ([`sidecar`]) records the preset, the grid, the settings, the rubscope
//! version, the shard and the rows done. A rerun reads the file back ([`scan`]), drops a
//! half-written last row, skips the rows that are complete and computes the rest ([`resume`]).
//! When the shard's last row is in, the file is rewritten in row order ([`finish`], beside it,
//! then renamed), so a finished file does not depend on the thread count or on interruptions,
//! and [`merge`] of the shards of one grid gives the same bytes as one unsharded run.
//!
//! The CSV file: the header [`CSV_HEADER`] (`x,y,class,period,r_min,r_max,lambda,k,
//! contact_fraction,max_penetration,regime,whirl`), then one line per cell, row by row
//! ([`AtlasRow::to_csv`]); the JSON file: one JSON object per row and line
//! ([`AtlasRow::to_json_line`]: `row`, `y`, `cells`, each cell with `x`, `class`, `period`,
//! `r_min`, `r_max`, `lambda`, `k`, `failure`, `contact_fraction`, `max_penetration`, `regime`,
//! `whirl`). The contact figures are empty (null) where the continuation failed.
//!
//! A file written before the contact columns (header `x,y,class,period,r_min,r_max,lambda,k`)
//! is read for its classes (`atlas show`), but resuming or merging it is refused with a one-line
//! error ([`predates_contact`]): its rows would be mixed with rows of the new columns.
//!
//! The file engine (appending, the lock, resuming, rewriting in row order, merging) is the
//! grid file's ([`crate::io::grid_file`]); here is what an atlas row looks like
//! ([`AtlasFile`]). Errors are one line of text (the command line's exit code 1).

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::analysis::atlas::{Atlas, AtlasGrid, AtlasRow, CSV_HEADER};
use crate::io::grid_file::{self, RowFile};
use crate::preset::Preset;

mod scan;
mod sidecar;
#[cfg(test)]
mod tests;

pub use crate::io::grid_file::{Resumed, write_atomically, write_sidecar};
pub use scan::{
    AtlasReader, MAX_CSV_LINE, MAX_JSON_CELL, Scan, check_cell, check_contact, predates_contact,
    read_cells, read_classes, scan,
};
pub use sidecar::{
    MAX_CELLS, MAX_SIDECAR_BYTES, check_grid, comparable, identity, read_sidecar, sidecar_grid,
    sidecar_path, sidecar_value,
};

/// The two formats of an atlas file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AtlasFormat {
    Csv,
    Json,
}

impl AtlasFormat {
    /// `csv` or `json`, as the sidecar records it.
    pub fn name(self) -> &'static str {
        match self {
            AtlasFormat::Csv => "csv",
            AtlasFormat::Json => "json",
        }
    }
}

use crate::io::grid_file::io_error;

/// An atlas file of one grid and format, as the grid-file engine reads and writes it
/// ([`crate::io::grid_file`]): the CSV header, one line per cell or one JSON line per row.
#[derive(Clone, Debug)]
pub struct AtlasFile {
    pub grid: AtlasGrid,
    pub format: AtlasFormat,
}

impl RowFile for AtlasFile {
    type Reader = AtlasReader;
    const NOUN: &'static str = "atlas";
    const A_NOUN: &'static str = "an atlas";
    const COMMAND: &'static str = "rubscope atlas";
    const IDENTITY: &'static str = "grid, preset, settings";

    fn rows(&self) -> usize {
        self.grid.y.count
    }

    fn row_name(&self, j: usize) -> String {
        format!("y = {}", self.grid.y.value_at(j))
    }

    fn header(&self) -> Option<&str> {
        (self.format == AtlasFormat::Csv).then_some(CSV_HEADER)
    }

    fn max_line(&self) -> u64 {
        match self.format {
            AtlasFormat::Csv => MAX_CSV_LINE,
            AtlasFormat::Json => MAX_JSON_CELL * self.grid.x.count as u64 + MAX_CSV_LINE,
        }
    }

    fn reader(&self) -> AtlasReader {
        AtlasReader::new(&self.grid, self.format)
    }

    fn legacy_error(&self, path: &Path, doing: &str) -> String {
        predates_contact(path, doing)
    }

    fn from_sidecar(path: &Path, sidecar: &Value) -> Result<AtlasFile, String> {
        let (grid, format) = sidecar_grid(path, sidecar)?;
        Ok(AtlasFile { grid, format })
    }
}

/// One finished row as the file holds it: [`AtlasRow::to_csv`] or [`AtlasRow::to_json_line`].
pub fn row_text(row: &AtlasRow, format: AtlasFormat) -> String {
    match format {
        AtlasFormat::Csv => row.to_csv(),
        AtlasFormat::Json => row.to_json_line(),
    }
}

/// Append one finished row to the open atlas file (one `write` of whole lines, flushed).
pub fn append_row(
    file: &mut std::fs::File,
    row: &AtlasRow,
    format: AtlasFormat,
) -> std::io::Result<()> {
    grid_file::append_row(file, &row_text(row, format))
}

/// Rewrite an atlas file with its rows in row order (header first), beside it, then renamed.
pub fn write_in_row_order(
    sources: &[(&Path, &Scan)],
    out: &Path,
    format: AtlasFormat,
    total_rows: usize,
) -> Result<(), String> {
    let header = (format == AtlasFormat::Csv).then_some(CSV_HEADER);
    grid_file::write_in_row_order(sources, out, header, total_rows)
}

/// Write the rows of `atlas` held in memory (the explorer's export) as `rubscope atlas` writes
/// its CSV file: the header, the rows in row order, and the sidecar `FILE.meta.json` recording
/// the preset, the grid, the settings and the rows done (`complete` false when rows are
/// missing). Both are written beside and renamed. The rows must be rows of `atlas`'s grid.
pub fn write_csv_with_sidecar(
    path: &Path,
    atlas: &Atlas,
    preset: &Preset,
    rows: &[&AtlasRow],
) -> Result<(), String> {
    let mut rows = rows.to_vec();
    rows.sort_by_key(|r| r.index);
    let mut text = format!("{CSV_HEADER}\n");
    for row in &rows {
        text.push_str(&row.to_csv());
    }
    let done: Vec<usize> = rows.iter().map(|r| r.index).collect();
    let id = identity(atlas, preset, AtlasFormat::Csv, None);
    write_atomically(
        &sidecar_path(path),
        sidecar_value(&id, &done, atlas.grid.y.count, true)
            .to_string()
            .as_bytes(),
    )?;
    write_atomically(path, text.as_bytes())
}

/// Open the atlas file `output` for appending and lock it ([`grid_file::lock_output`]).
pub fn lock_output(output: &Path) -> Result<std::fs::File, String> {
    grid_file::lock_output::<AtlasFile>(output)
}

/// `atlas merge FILES -o OUT`: the shards of one atlas (their sidecars equal but for the shard and
/// the progress; every row in exactly one of them) rewritten in row order into `output`, with a
/// complete sidecar (shard null). The caller has checked that `output` and its sidecar are none
/// of the shards nor theirs ([`merge_would_overwrite`]).
pub fn merge(files: &[PathBuf], output: &Path) -> Result<(), String> {
    grid_file::merge::<AtlasFile>(files, output).map(|_| ())
}

pub use grid_file::merge_would_overwrite;

/// Make the open (and locked, [`lock_output`]) atlas file `output` ready for appending the rows
/// of shard `index`/`count` of the atlas `identity` (of grid `grid`, `rows_total` rows in the
/// shard) ([`grid_file::resume`]).
#[allow(clippy::too_many_arguments)]
pub fn resume(
    file: &mut std::fs::File,
    output: &Path,
    identity: &Value,
    grid: &AtlasGrid,
    format: AtlasFormat,
    shard: (usize, usize),
    rows_total: usize,
    dropped: &dyn Fn(u64),
) -> Result<Resumed, String> {
    let kind = AtlasFile {
        grid: grid.clone(),
        format,
    };
    grid_file::resume(file, output, identity, &kind, shard, rows_total, dropped)
}

/// All rows of the shard are in `output`: rewrite it in row order, and bring the sidecar up to
/// date (it may lag the file after a kill), now `complete`. `total` is the shard's row count.
pub fn finish(
    output: &Path,
    identity: &Value,
    grid: &AtlasGrid,
    format: AtlasFormat,
    total: usize,
) -> Result<(), String> {
    let kind = AtlasFile {
        grid: grid.clone(),
        format,
    };
    grid_file::finish(output, identity, &kind, total)
}
