//! Reading an atlas file back: where each complete row lies ([`Scan`]), every field of every
//! cell checked against the grid, and the class of every cell (for `atlas show`).

use std::collections::HashMap;
use std::io::{BufRead, BufReader, Read, Seek, SeekFrom};
use std::path::Path;

use serde_json::Value;

use crate::analysis::atlas::{AtlasGrid, CSV_HEADER, CellClass};

use super::{AtlasFormat, io_error};

/// Where each complete row of an atlas file lies.
pub struct Scan {
    /// (row index, byte offset, byte length) of every complete row, in file order.
    pub rows: Vec<(usize, u64, u64)>,
    /// Bytes up to the end of the last complete row (the rest is a half-written row).
    pub valid_len: u64,
    /// The file's length.
    pub len: u64,
    /// Whether the CSV header is complete.
    pub has_header: bool,
}

/// Read an atlas file back: every complete row, checked against the grid; a half-written last
/// row (no final newline, or fewer lines than the grid has x values) is left out. Anything else
/// that is not a row of this grid is an error naming the line.
///
/// The file is read as any input: a regular file (a FIFO or a device is refused, not waited on),
/// read up to the length it had when opened, line by line with each line bounded by the longest a
/// row of this grid can have; every field of every cell is checked ([`check_cell`]).
pub fn scan(path: &Path, grid: &AtlasGrid, format: AtlasFormat) -> Result<Scan, String> {
    let file =
        crate::preset::open_regular_file(path, u64::MAX).map_err(|e| io_error("read", path, e))?;
    let len = file
        .metadata()
        .map_err(|e| io_error("read", path, e))?
        .len();
    let max_line = match format {
        AtlasFormat::Csv => MAX_CSV_LINE,
        AtlasFormat::Json => MAX_JSON_CELL * grid.x.count as u64 + MAX_CSV_LINE,
    };
    let mut reader = BufReader::new(file.take(len));
    let nx = grid.x.count;
    let xs: Vec<String> = (0..nx).map(|i| grid.x.value_at(i).to_string()).collect();
    let ys: HashMap<String, usize> = (0..grid.y.count)
        .map(|j| (grid.y.value_at(j).to_string(), j))
        .collect();
    let mut scan = Scan {
        rows: Vec::new(),
        valid_len: 0,
        len,
        has_header: format == AtlasFormat::Json,
    };
    let mut seen = vec![false; grid.y.count];
    let mut line = Vec::new();
    let mut offset = 0u64;
    let mut line_no = 0usize;
    // CSV: the row being read (index, start offset, lines so far).
    let mut block: Option<(usize, u64, usize)> = None;
    let foreign = |line_no: usize, why: &str| {
        format!(
            "{}:{line_no}: not a row of this atlas ({why}); is it the output of another grid?",
            path.display()
        )
    };
    loop {
        line.clear();
        let n = (&mut reader)
            .take(max_line + 1)
            .read_until(b'\n', &mut line)
            .map_err(|e| io_error("read", path, e))? as u64;
        if n > max_line {
            return Err(foreign(line_no + 1, "a line longer than any row's"));
        }
        if n == 0 || line.last() != Some(&b'\n') {
            break; // the end, or a half-written last line
        }
        line_no += 1;
        let text = std::str::from_utf8(&line[..line.len() - 1])
            .map_err(|_| foreign(line_no, "not UTF-8"))?;
        let start = offset;
        offset += n;
        if !scan.has_header {
            if text != CSV_HEADER {
                return Err(foreign(line_no, "the header is not the atlas's"));
            }
            scan.has_header = true;
            scan.valid_len = offset;
            continue;
        }
        let mut finish = |j: usize, from: u64, to: u64, scan: &mut Scan| -> Result<(), String> {
            if std::mem::replace(&mut seen[j], true) {
                return Err(format!(
                    "{}:{line_no}: row y = {} appears twice",
                    path.display(),
                    grid.y.value_at(j)
                ));
            }
            scan.rows.push((j, from, to - from));
            scan.valid_len = to;
            Ok(())
        };
        match format {
            AtlasFormat::Csv => {
                let complete = csv_line(text, &xs, &ys, &mut block, start)
                    .map_err(|why| foreign(line_no, &why))?;
                if let Some((j, bstart)) = complete {
                    finish(j, bstart, offset, &mut scan)?;
                }
            }
            AtlasFormat::Json => {
                let j = json_line(text, grid).map_err(|why| foreign(line_no, &why))?;
                finish(j, start, offset, &mut scan)?;
            }
        }
    }
    Ok(scan)
}

/// One CSV line of an atlas file (starting at byte `start`), checked: the next cell of the row
/// being read (`block`: its index, start offset and lines so far), or the first of a new row.
/// Returns the row's index and start when this line completes it. `Err`: why the line is not a
/// cell of this grid.
fn csv_line(
    text: &str,
    xs: &[String],
    ys: &HashMap<String, usize>,
    block: &mut Option<(usize, u64, usize)>,
    start: u64,
) -> Result<Option<(usize, u64)>, String> {
    let fields: Vec<&str> = text.split(',').collect();
    if fields.len() != 8 {
        return Err("not 8 columns".into());
    }
    let &j = ys.get(fields[1]).ok_or("y is not on the grid")?;
    let (bj, bstart, k) = match *block {
        Some((bj, bstart, k)) => (bj, bstart, k),
        None => (j, start, 0),
    };
    if bj != j {
        return Err("a row is interrupted by another".into());
    }
    if fields[0] != xs[k] {
        return Err("x is not the grid's next value".into());
    }
    let number = |f: &str| match f {
        "" => Ok(None),
        f => f.parse::<f64>().map(Some).map_err(|_| ()),
    };
    let period = match fields[3] {
        "" => Ok(None),
        f => f.parse::<u64>().map(Some).map_err(|_| ()),
    };
    check_cell(
        fields[2],
        period,
        [fields[4], fields[5], fields[6], fields[7]].map(number),
    )?;
    if k + 1 == xs.len() {
        *block = None;
        Ok(Some((j, bstart)))
    } else {
        *block = Some((j, bstart, k + 1));
        Ok(None)
    }
}

/// One JSON line of an atlas file (one whole row), checked against the grid: its row index.
/// `Err`: why the line is not a row of this grid.
fn json_line(text: &str, grid: &AtlasGrid) -> Result<usize, String> {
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
    let number = |v: &Value| match v {
        Value::Null => Ok(None),
        v => v.as_f64().map(Some).ok_or(()),
    };
    for (i, c) in v["cells"].as_array().into_iter().flatten().enumerate() {
        let x = grid.x.value_at(i);
        if c["x"]
            .as_f64()
            .is_none_or(|v| (v - x).abs() > 1e-12 * x.abs().max(1.0))
        {
            return Err("x is not the grid's next value".into());
        }
        let period = match &c["period"] {
            Value::Null => Ok(None),
            p => p.as_u64().map(Some).ok_or(()),
        };
        check_cell(
            c["class"].as_str().unwrap_or(""),
            period,
            ["r_min", "r_max", "lambda", "k"].map(|key| number(&c[key])),
        )?;
    }
    Ok(j)
}

/// The longest CSV line of an atlas file: x, y, class, period and four numbers in Rust's
/// shortest round-trip form take under 200 bytes.
pub const MAX_CSV_LINE: u64 = 1024;

/// The most one cell adds to a JSON row line, with its `failure` message.
pub const MAX_JSON_CELL: u64 = 4096;

/// Check one cell read back from an atlas file: `class` a known class name with a period k in
/// 1..=16 exactly when periodic ([`CellClass::from_name`]); `numbers` = [r_min, r_max, λ, K],
/// each absent (`None`) or finite, with r_min ≤ r_max. `Err(())` marks a field that is not a
/// number at all. Returns why the cell is not one the atlas writes.
pub fn check_cell(
    class: &str,
    period: Result<Option<u64>, ()>,
    numbers: [Result<Option<f64>, ()>; 4],
) -> Result<(), String> {
    let period = period.map_err(|()| "the period is not a whole number".to_string())?;
    let period = period
        .map(|k| usize::try_from(k).map_err(|_| "the period is too large".to_string()))
        .transpose()?;
    if CellClass::from_name(class, period).is_none() {
        return Err(format!(
            "a cell of no known class and period ({}, {})",
            crate::io::printable(class),
            period.map_or("none".into(), |k| k.to_string())
        ));
    }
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
    Ok(())
}

/// The class of every cell of an atlas file (`None` where the row is not there yet).
pub fn read_classes(
    path: &Path,
    grid: &AtlasGrid,
    format: AtlasFormat,
) -> Result<Vec<Option<CellClass>>, String> {
    let scan = scan(path, grid, format)?;
    let mut file = std::fs::File::open(path).map_err(|e| io_error("read", path, e))?;
    let nx = grid.x.count;
    let mut cells = vec![None; nx * grid.y.count];
    let mut buf = Vec::new();
    let bad = |j: usize| {
        format!(
            "{}: row y = {} has a cell of no known class",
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
                for (i, line) in text.lines().enumerate() {
                    let f: Vec<&str> = line.split(',').collect();
                    let class =
                        CellClass::from_name(f[2], f[3].parse().ok()).ok_or_else(|| bad(j))?;
                    row[i] = Some(class);
                }
            }
            AtlasFormat::Json => {
                let v: Value = serde_json::from_str(&text).map_err(|_| bad(j))?;
                for (i, c) in v["cells"].as_array().into_iter().flatten().enumerate() {
                    let class = CellClass::from_name(
                        c["class"].as_str().unwrap_or(""),
                        c["period"].as_u64().map(|k| k as usize),
                    )
                    .ok_or_else(|| bad(j))?;
                    row[i] = Some(class);
                }
            }
        }
    }
    Ok(cells)
}
