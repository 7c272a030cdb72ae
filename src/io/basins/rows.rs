//! The basin map's rows file: the grid file ([`crate::io::grid_file`]) of `rubscope basins -o`,
//! its shards and their merge.
//!
//! One JSON line per finished row, no header: the core's [`BasinRow`] (`row`, `y`, `attractors`
//! — that row's own numbering —, `cells`, `periods`), which depends only on the problem and the
//! row's index. Its sidecar `FILE.meta.json` records the identity ([`rows_identity`]: the
//! [`BasinProblem`] — ω and the other parameters, the integrator, the mapper's settings, the
//! slice —, the JSON preset the map's file records, the shard and the rubscope version) and the
//! progress. A line read back is checked against the slice ([`check_row`]). The map itself is
//! made from the complete rows by the core's `assemble` (attractor ids in order of first
//! appearance in row-major order), so it depends on neither the threads, the shards nor the
//! interruptions.

use std::path::Path;

use serde_json::{Value, json};

use crate::analysis::basins::{AttractorKind, BasinProblem, BasinRow, Found, SliceAxis};
use crate::io::grid_file::{self, RowFile, RowReader};

/// `OUT.rows`: the rows file of an unsharded `basins -o OUT`.
pub fn rows_path(output: &Path) -> std::path::PathBuf {
    let mut s = output.as_os_str().to_owned();
    s.push(".rows");
    std::path::PathBuf::from(s)
}

/// The most one attractor of a row takes in its line: 128 section points of 4 numbers of at
/// most 24 characters, and its `why`, are under 16 KiB.
pub const MAX_ATTRACTOR_BYTES: u64 = 64 << 10;

/// The rows file of one basin problem.
#[derive(Clone, Debug)]
pub struct BasinRowsFile {
    pub problem: BasinProblem,
    /// The preset as the map's JSON file records it (`"preset"`).
    pub preset: Value,
}

/// What makes two rows files rows of the same map (and, with the shard, the same command).
pub fn rows_identity(
    problem: &BasinProblem,
    preset: &Value,
    shard: Option<(usize, usize)>,
) -> Value {
    grid_file::through_text(json!({
        "rubscope": "basins",
        "version": env!("CARGO_PKG_VERSION"),
        "problem": problem,
        "preset": preset,
        "shard": shard.map(|(i, n)| json!({"index": i, "count": n})),
    }))
}

/// One finished row as the file holds it: its JSON and a newline.
pub fn row_line(row: &BasinRow) -> String {
    let mut s = serde_json::to_string(row).unwrap_or_default();
    s.push('\n');
    s
}

/// Check a row read back against `problem`'s slice: its index and y, a cell per x value, each
/// cell's attractor one of the row's, and each attractor a description the core writes (finite
/// section points, none for the labels diverged and unresolved, a period ≥ 1 where periodic).
pub fn check_row(problem: &BasinProblem, row: &BasinRow) -> Result<(), String> {
    let s = &problem.slice;
    if row.row >= s.y.count {
        return Err("no row index on the grid".into());
    }
    if row.y.to_bits() != s.y.value_at(row.row).to_bits() {
        return Err("y is not the row's value".into());
    }
    if row.cells.len() != s.x.count {
        return Err(format!("{} cells, not {}", row.cells.len(), s.x.count));
    }
    if row.attractors.len() > s.x.count
        || row
            .cells
            .iter()
            .any(|&c| c as usize >= row.attractors.len())
    {
        return Err("a cell's attractor is not one of the row's".into());
    }
    row.attractors.iter().try_for_each(check_found)
}

/// One attractor of a row, checked (see [`check_row`]).
fn check_found(f: &Found) -> Result<(), String> {
    if !f.points.iter().flatten().all(|v| v.is_finite()) {
        return Err("an attractor's point is not finite".into());
    }
    if !f.kind.has_points() && !f.points.is_empty() {
        return Err(format!("a {} label with section points", f.kind.name()));
    }
    if (f.kind == AttractorKind::Periodic) != f.period.is_some_and(|k| k >= 1) {
        return Err("a period where there is none, or none where there is one".into());
    }
    if f.shooting_mu.is_some_and(|m| !m.is_finite()) {
        return Err("an attractor's multiplier is not finite".into());
    }
    Ok(())
}

/// The reader of a rows file: each line one row.
pub struct BasinRowsReader {
    problem: BasinProblem,
}

impl RowReader for BasinRowsReader {
    fn header(&mut self, _text: &str) -> Result<bool, String> {
        Ok(false)
    }

    fn line(&mut self, text: &str) -> Result<Option<usize>, String> {
        let row: BasinRow = serde_json::from_str(text).map_err(|_| "not a basin row")?;
        check_row(&self.problem, &row)?;
        Ok(Some(row.row))
    }
}

impl RowFile for BasinRowsFile {
    type Reader = BasinRowsReader;
    const NOUN: &'static str = "basin map";
    const A_NOUN: &'static str = "a basin map's rows";
    const COMMAND: &'static str = "rubscope basins";
    const IDENTITY: &'static str = "slice, ω, preset, settings";

    fn rows(&self) -> usize {
        self.problem.slice.y.count
    }

    fn row_name(&self, j: usize) -> String {
        let y = &self.problem.slice.y;
        format!("{} = {}", y.coord.name(), y.value_at(j))
    }

    fn header(&self) -> Option<&str> {
        None
    }

    fn max_line(&self) -> u64 {
        let nx = self.problem.slice.x.count as u64;
        nx * (MAX_ATTRACTOR_BYTES + 16) + 4096
    }

    fn reader(&self) -> BasinRowsReader {
        BasinRowsReader {
            problem: self.problem.clone(),
        }
    }

    fn legacy_error(&self, path: &Path, doing: &str) -> String {
        format!("{}: an older rows file cannot be {doing}", path.display())
    }

    fn from_sidecar(path: &Path, sidecar: &Value) -> Result<BasinRowsFile, String> {
        let invalid = |e: String| {
            format!(
                "{}: the sidecar has no valid basin problem: {e}",
                path.display()
            )
        };
        let problem: BasinProblem = serde_json::from_value(sidecar["problem"].clone())
            .map_err(|e| invalid(e.to_string()))?;
        check_problem(&problem).map_err(invalid)?;
        let preset = sidecar["preset"].clone();
        if !preset.is_object() {
            return Err(invalid("no preset".into()));
        }
        Ok(BasinRowsFile { problem, preset })
    }
}

/// The rules a problem read from a sidecar meets, as one from the command line does: each axis
/// as `--x`/`--y` would parse it, the slice valid, the parameters and the integrator valid.
pub fn check_problem(problem: &BasinProblem) -> Result<(), String> {
    let s = &problem.slice;
    for (flag, axis) in [("--x", &s.x), ("--y", &s.y)] {
        if SliceAxis::parse(flag, &axis.spec())? != *axis {
            return Err(format!(
                "{flag} {}: not an axis the command line gives",
                axis.spec()
            ));
        }
    }
    s.validate()?;
    problem.params.validate().map_err(|e| e.to_string())?;
    problem.integrator.validate().map_err(|e| e.to_string())
}

/// Every row of the complete rows file `path` of `kind`, in row order. A missing row is an
/// error (the file is not finished).
pub fn read_basin_rows(path: &Path, kind: &BasinRowsFile) -> Result<Vec<BasinRow>, String> {
    let scan = grid_file::scan(path, kind)?;
    let total = kind.rows();
    let texts = grid_file::read_rows(path, &scan, total)?;
    let mut rows = Vec::with_capacity(total);
    for (j, text) in texts.into_iter().enumerate() {
        let text =
            text.ok_or_else(|| format!("{}: row {} is missing", path.display(), kind.row_name(j)))?;
        let row: BasinRow = serde_json::from_str(text.trim_end())
            .map_err(|e| format!("{}: row {}: {e}", path.display(), kind.row_name(j)))?;
        rows.push(row);
    }
    Ok(rows)
}
