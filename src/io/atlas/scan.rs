//! Reading an atlas file back: where each complete row lies ([`Scan`]), every field of every
//! cell checked against the grid, and the class and contact figures of every cell (for `atlas
//! show`, [`read_cells`]).
//!
//! A file written before the contact columns (CSV header [`LEGACY_CSV_HEADER`], JSON cells
//! without the `regime` key) is read too, its contact figures unknown, and marked
//! [`Scan::legacy`]: its class map can be shown, but it is never resumed or merged (its rows
//! would be mixed with rows of the new columns), and no contact field is drawn from it
//! ([`predates_contact`] says so).

use std::collections::HashMap;
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

use serde_json::Value;

use crate::analysis::atlas::{
    AtlasGrid, CONTACT_COLUMNS, CSV_HEADER, CellClass, CellContact, CellSummary, LEGACY_CSV_HEADER,
    regime_from_name, whirl_from_name,
};

use super::{AtlasFile, AtlasFormat, io_error};
use crate::io::grid_file::RowReader;

pub use crate::io::grid_file::Scan;

/// The one-line error for an atlas file written before the contact columns, where `doing`
/// (resumed, merged, shown as a contact field) needs them.
pub fn predates_contact(path: &Path, doing: &str) -> String {
    format!(
        "{} predates the contact columns ({CONTACT_COLUMNS}): it was written by an earlier \
         rubscope and cannot be {doing}; compute the atlas again into a new -o (or remove it \
         and its .meta.json), or show its classes with --field class",
        path.display()
    )
}

/// Read an atlas file back: every complete row, checked against the grid; a half-written last
/// row (no final newline, or fewer lines than the grid has x values) is left out. Anything else
/// that is not a row of this grid is an error naming the line.
///
/// The file is read as any input ([`crate::io::grid_file::scan`]): a regular file, line by line
/// with each line bounded by the longest a row of this grid can have; every field of every cell
/// is checked ([`check_cell`]).
pub fn scan(path: &Path, grid: &AtlasGrid, format: AtlasFormat) -> Result<Scan, String> {
    crate::io::grid_file::scan(
        path,
        &AtlasFile {
            grid: grid.clone(),
            format,
        },
    )
}

/// The lines of one atlas file, read in order ([`AtlasFile`]'s [`RowReader`]).
pub struct AtlasReader {
    grid: AtlasGrid,
    format: AtlasFormat,
    /// The x values as the file writes them.
    xs: Vec<String>,
    /// The row of each y value as the file writes it.
    ys: HashMap<String, usize>,
    /// CSV: the row being read (index, lines so far).
    block: Option<(usize, usize)>,
    /// CSV: the header is the one before the contact columns.
    legacy_header: bool,
    /// JSON: whether the rows read so far carry the contact keys (the first row decides).
    json_contact: Option<bool>,
}

impl AtlasReader {
    /// A reader of the atlas file of `grid` in `format`.
    pub fn new(grid: &AtlasGrid, format: AtlasFormat) -> AtlasReader {
        AtlasReader {
            grid: grid.clone(),
            format,
            xs: (0..grid.x.count)
                .map(|i| grid.x.value_at(i).to_string())
                .collect(),
            ys: (0..grid.y.count)
                .map(|j| (grid.y.value_at(j).to_string(), j))
                .collect(),
            block: None,
            legacy_header: false,
            json_contact: None,
        }
    }
}

impl RowReader for AtlasReader {
    fn header(&mut self, text: &str) -> Result<bool, String> {
        if text == LEGACY_CSV_HEADER {
            self.legacy_header = true;
        } else if text != CSV_HEADER {
            return Err("the header is not the atlas's".into());
        }
        Ok(self.legacy_header)
    }

    fn line(&mut self, text: &str) -> Result<Option<usize>, String> {
        match self.format {
            AtlasFormat::Csv => csv_line(
                text,
                &self.xs,
                &self.ys,
                &mut self.block,
                self.legacy_header,
            ),
            AtlasFormat::Json => {
                let (j, contact) = json_line(text, &self.grid)?;
                if *self.json_contact.get_or_insert(contact) != contact {
                    return Err("rows with and without the contact keys in one file".into());
                }
                Ok(Some(j))
            }
        }
    }

    fn legacy(&self) -> bool {
        self.legacy_header || self.json_contact == Some(false)
    }
}

/// One CSV line of an atlas file, checked: the next cell of the row being read (`block`: its
/// index and lines so far), or the first of a new row. Returns the row's index when this line
/// completes it. `Err`: why the line is not a cell of this grid. `legacy`: the file has the
/// columns before the contact ones.
fn csv_line(
    text: &str,
    xs: &[String],
    ys: &HashMap<String, usize>,
    block: &mut Option<(usize, usize)>,
    legacy: bool,
) -> Result<Option<usize>, String> {
    let fields: Vec<&str> = text.split(',').collect();
    csv_cell(&fields, legacy)?;
    let &j = ys.get(fields[1]).ok_or("y is not on the grid")?;
    let (bj, k) = block.unwrap_or((j, 0));
    if bj != j {
        return Err("a row is interrupted by another".into());
    }
    if fields[0] != xs[k] {
        return Err("x is not the grid's next value".into());
    }
    if k + 1 == xs.len() {
        *block = None;
        Ok(Some(j))
    } else {
        *block = Some((j, k + 1));
        Ok(None)
    }
}

/// A CSV field that is empty or a number (`Err(())`: neither).
fn csv_number(f: &str) -> Result<Option<f64>, ()> {
    match f {
        "" => Ok(None),
        f => f.parse::<f64>().map(Some).map_err(|_| ()),
    }
}

/// The columns of one CSV line (12, or the 8 before the contact columns when `legacy`),
/// checked ([`check_cell`], [`check_contact`]): the cell's class and contact figures.
fn csv_cell(fields: &[&str], legacy: bool) -> Result<CellSummary, String> {
    let columns = if legacy { 8 } else { 12 };
    if fields.len() != columns {
        return Err(format!("not {columns} columns"));
    }
    let period = match fields[3] {
        "" => Ok(None),
        f => f.parse::<u64>().map(Some).map_err(|_| ()),
    };
    let class = check_cell(
        fields[2],
        period,
        [fields[4], fields[5], fields[6], fields[7]].map(csv_number),
    )?;
    let contact = if legacy {
        None
    } else {
        let text = |f: &str| (!f.is_empty()).then(|| f.to_string());
        check_contact(
            [fields[8], fields[9]].map(csv_number),
            [text(fields[10]), text(fields[11])],
            !fields[4].is_empty(),
        )?
    };
    Ok(CellSummary { class, contact })
}

/// One JSON cell of an atlas file, checked ([`check_cell`], [`check_contact`]): its class and
/// contact figures (`None` without the contact keys, `legacy`).
fn json_cell(c: &Value, legacy: bool) -> Result<CellSummary, String> {
    let number = |v: &Value| match v {
        Value::Null => Ok(None),
        v => v.as_f64().map(Some).ok_or(()),
    };
    let period = match &c["period"] {
        Value::Null => Ok(None),
        p => p.as_u64().map(Some).ok_or(()),
    };
    let class = check_cell(
        c["class"].as_str().unwrap_or(""),
        period,
        ["r_min", "r_max", "lambda", "k"].map(|key| number(&c[key])),
    )?;
    let contact = if legacy {
        None
    } else {
        let text = |key: &str| match &c[key] {
            Value::Null => Ok(None),
            Value::String(s) => Ok(Some(s.clone())),
            _ => Err(format!("{key} is not a name")),
        };
        check_contact(
            ["contact_fraction", "max_penetration"].map(|key| number(&c[key])),
            [text("regime")?, text("whirl")?],
            !c["r_min"].is_null(),
        )?
    };
    Ok(CellSummary { class, contact })
}

/// Whether a JSON cell carries the contact keys (files written before them do not).
fn has_contact_keys(c: &Value) -> bool {
    c.get("regime").is_some()
}

/// One JSON line of an atlas file (one whole row), checked against the grid: its row index,
/// and whether its cells carry the contact keys. `Err`: why the line is not a row of this grid.
fn json_line(text: &str, grid: &AtlasGrid) -> Result<(usize, bool), String> {
    let nx = grid.x.count;
    let v: Value = serde_json::from_str(text).map_err(|_| "not JSON")?;
    let j = v["row"]
        .as_u64()
        .map(|j| j as usize)
        .filter(|&j| j < grid.y.count)
        .ok_or("no row index on the grid")?;
    // serde_json's float parser may be off by an ulp: compare within rounding.
    let y = grid.y.value_at(j);
    if v["y"]
        .as_f64()
        .is_none_or(|v| (v - y).abs() > 1e-12 * y.abs().max(1.0))
        || v["cells"].as_array().map(Vec::len) != Some(nx)
    {
        return Err("y or the number of cells differ".into());
    }
    let cells = v["cells"].as_array().map_or(&[][..], Vec::as_slice);
    let contact = cells.first().is_some_and(has_contact_keys);
    for (i, c) in cells.iter().enumerate() {
        let x = grid.x.value_at(i);
        if c["x"]
            .as_f64()
            .is_none_or(|v| (v - x).abs() > 1e-12 * x.abs().max(1.0))
        {
            return Err("x is not the grid's next value".into());
        }
        if has_contact_keys(c) != contact {
            return Err("cells with and without the contact keys in one row".into());
        }
        json_cell(c, !contact)?;
    }
    Ok((j, contact))
}

/// The longest CSV line of an atlas file: x, y, class, period, six numbers in Rust's shortest
/// round-trip form, a regime and a whirl take under 300 bytes.
pub const MAX_CSV_LINE: u64 = 1024;

/// The most one cell adds to a JSON row line, with its `failure` message.
pub const MAX_JSON_CELL: u64 = 4096;

/// Check one cell read back from an atlas file: `class` a known class name with a period k in
/// 1..=16 exactly when periodic ([`CellClass::from_name`]); `numbers` = [r_min, r_max, λ, K],
/// each absent (`None`) or finite, with r_min ≤ r_max. `Err(())` marks a field that is not a
/// number at all. Returns the class, or why the cell is not one the atlas writes.
pub fn check_cell(
    class: &str,
    period: Result<Option<u64>, ()>,
    numbers: [Result<Option<f64>, ()>; 4],
) -> Result<CellClass, String> {
    let period = period.map_err(|()| "the period is not a whole number".to_string())?;
    let period = period
        .map(|k| usize::try_from(k).map_err(|_| "the period is too large".to_string()))
        .transpose()?;
    let Some(class_read) = CellClass::from_name(class, period) else {
        return Err(format!(
            "a cell of no known class and period ({}, {})",
            crate::io::printable(class),
            period.map_or("none".into(), |k| k.to_string())
        ));
    };
    let mut values = [None; 4];
    for (i, (name, v)) in ["r_min", "r_max", "lambda", "k"]
        .iter()
        .zip(numbers)
        .enumerate()
    {
        match v {
            Ok(Some(v)) if !v.is_finite() => return Err(format!("{name} is not finite")),
            Ok(v) => values[i] = v,
            Err(()) => return Err(format!("{name} is not a number")),
        }
    }
    if let [Some(lo), Some(hi), _, _] = values
        && lo > hi
    {
        return Err("r_min is above r_max".into());
    }
    Ok(class_read)
}

/// Check the contact figures of one cell read back: [contact fraction, max penetration] and
/// [regime, whirl], all four present or all absent, present exactly where the r range is
/// (`recorded`: the continuation recorded the cell); the fraction in [0, 1], the penetration
/// finite and ≥ 0, the names known ([`regime_from_name`], [`whirl_from_name`]).
pub fn check_contact(
    numbers: [Result<Option<f64>, ()>; 2],
    names: [Option<String>; 2],
    recorded: bool,
) -> Result<Option<CellContact>, String> {
    let [fraction, penetration] = numbers;
    let fraction = fraction.map_err(|()| "contact_fraction is not a number".to_string())?;
    let penetration = penetration.map_err(|()| "max_penetration is not a number".to_string())?;
    let [regime, whirl] = names;
    let (Some(f), Some(p), Some(regime), Some(whirl)) = (fraction, penetration, &regime, &whirl)
    else {
        if fraction.is_some() || penetration.is_some() || regime.is_some() || whirl.is_some() {
            return Err("the contact columns are partly empty".into());
        }
        if recorded {
            return Err("a recorded cell without its contact figures".into());
        }
        return Ok(None);
    };
    if !recorded {
        return Err("contact figures in a cell that recorded nothing".into());
    }
    if !(0.0..=1.0).contains(&f) {
        return Err("contact_fraction is not in [0, 1]".into());
    }
    if !(p.is_finite() && p >= 0.0) {
        return Err("max_penetration is not a finite number ≥ 0".into());
    }
    let known =
        |what: &str, name: &str| format!("{what} {} is no known name", crate::io::printable(name));
    Ok(Some(CellContact {
        contact_fraction: f,
        max_penetration: p,
        regime: regime_from_name(regime).ok_or_else(|| known("regime", regime))?,
        whirl: whirl_from_name(whirl).ok_or_else(|| known("whirl", whirl))?,
    }))
}

/// The cells of an atlas file: the class and contact figures of every cell (`None` where the
/// row is not there yet), and whether the file predates the contact columns ([`Scan::legacy`]:
/// then every cell's contact figures are `None`).
pub fn read_cells(
    path: &Path,
    grid: &AtlasGrid,
    format: AtlasFormat,
) -> Result<(Vec<Option<CellSummary>>, bool), String> {
    let scan = scan(path, grid, format)?;
    let mut file = std::fs::File::open(path).map_err(|e| io_error("read", path, e))?;
    let nx = grid.x.count;
    let mut cells = vec![None; nx * grid.y.count];
    let mut buf = Vec::new();
    let bad = |j: usize, why: String| {
        format!(
            "{}: row y = {} has a cell the atlas does not write ({why})",
            path.display(),
            grid.y.value_at(j)
        )
    };
    for &(j, off, len) in &scan.rows {
        file.seek(SeekFrom::Start(off))
            .and_then(|_| {
                buf.resize(len as usize, 0);
                file.read_exact(&mut buf)
            })
            .map_err(|e| io_error("read", path, e))?;
        let text = String::from_utf8_lossy(&buf);
        let row = &mut cells[j * nx..(j + 1) * nx];
        match format {
            AtlasFormat::Csv => {
                for (i, line) in text.lines().enumerate().take(nx) {
                    let f: Vec<&str> = line.split(',').collect();
                    row[i] = Some(csv_cell(&f, scan.legacy).map_err(|e| bad(j, e))?);
                }
            }
            AtlasFormat::Json => {
                let v: Value =
                    serde_json::from_str(&text).map_err(|_| bad(j, "not JSON".into()))?;
                for (i, c) in v["cells"]
                    .as_array()
                    .into_iter()
                    .flatten()
                    .enumerate()
                    .take(nx)
                {
                    row[i] = Some(json_cell(c, scan.legacy).map_err(|e| bad(j, e))?);
                }
            }
        }
    }
    Ok((cells, scan.legacy))
}

/// The class of every cell of an atlas file (`None` where the row is not there yet).
pub fn read_classes(
    path: &Path,
    grid: &AtlasGrid,
    format: AtlasFormat,
) -> Result<Vec<Option<CellClass>>, String> {
    let (cells, _) = read_cells(path, grid, format)?;
    Ok(cells.into_iter().map(|c| c.map(|c| c.class)).collect())
}
