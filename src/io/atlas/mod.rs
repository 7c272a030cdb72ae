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
//! Errors are one line of text (the command line's exit code 1).

use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::analysis::atlas::{Atlas, AtlasRow, CSV_HEADER};
use crate::preset::Preset;

mod scan;
mod sidecar;
#[cfg(test)]
mod tests;

pub use scan::{
    MAX_CSV_LINE, MAX_JSON_CELL, Scan, check_cell, check_contact, predates_contact, read_cells,
    read_classes, scan,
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

/// "cannot read FILE: why".
fn io_error(what: &str, path: &Path, e: std::io::Error) -> String {
    format!("cannot {what} {}: {e}", path.display())
}

/// Write `bytes` to the regular file `path` atomically ([`crate::io::write_regular`]).
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), String> {
    crate::io::write_regular(path, bytes).map_err(|e| io_error("write", path, e))
}

/// Write the sidecar of an atlas file: [`sidecar_value`] at `side` (atomically).
pub fn write_sidecar(
    side: &Path,
    identity: &Value,
    done: &[usize],
    total: usize,
    verified: bool,
) -> Result<(), String> {
    write_atomically(
        side,
        sidecar_value(identity, done, total, verified)
            .to_string()
            .as_bytes(),
    )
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
    file.write_all(row_text(row, format).as_bytes())
        .and_then(|_| file.flush())
}

/// Rewrite an atlas file with its rows in row order (header first), beside it, then renamed.
pub fn write_in_row_order(
    sources: &[(&Path, &Scan)],
    out: &Path,
    format: AtlasFormat,
    total_rows: usize,
) -> Result<(), String> {
    // Which source holds each row; the caller has checked there is exactly one.
    let mut at: Vec<Option<(usize, u64, u64)>> = vec![None; total_rows];
    for (s, (_, scan)) in sources.iter().enumerate() {
        for &(j, off, len) in &scan.rows {
            at[j] = Some((s, off, len));
        }
    }
    let result = (|| -> std::io::Result<()> {
        let mut files = sources
            .iter()
            .map(|(p, _)| std::fs::File::open(p))
            .collect::<std::io::Result<Vec<_>>>()?;
        let mut w = crate::io::AtomicFile::create(out)?;
        if format == AtlasFormat::Csv {
            writeln!(w, "{CSV_HEADER}")?;
        }
        let mut buf = Vec::new();
        for &(s, off, len) in at.iter().flatten() {
            let f = &mut files[s];
            f.seek(SeekFrom::Start(off))?;
            buf.resize(len as usize, 0);
            f.read_exact(&mut buf)?;
            w.write_all(&buf)?;
        }
        w.commit()
    })();
    result.map_err(|e| io_error("write", out, e))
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

/// Open the atlas file `output` for appending (created empty if missing) and take an exclusive
/// `flock` on it, held as long as the file is open. It must be a regular file (it is appended to,
/// truncated and read back); a second run on the same file, while the first holds the lock, is
/// refused. If the path was replaced (renamed over) between the open and the lock, the new file
/// is opened and locked instead.
pub fn lock_output(output: &Path) -> Result<std::fs::File, String> {
    use std::os::fd::AsRawFd;
    use std::os::unix::fs::{MetadataExt, OpenOptionsExt};
    let not_regular = |e: std::io::Error| {
        format!(
            "-o {}: an atlas file must be a regular file ({e})",
            output.display()
        )
    };
    loop {
        if let crate::io::Target::Stream(_) = crate::io::target(output).map_err(not_regular)? {
            return Err(not_regular(std::io::Error::other(
                "it is not a regular file (a device or a FIFO)",
            )));
        }
        let file = std::fs::OpenOptions::new()
            .append(true)
            .create(true)
            // A FIFO swapped in after the check must not block the open.
            .custom_flags(libc::O_NONBLOCK)
            .open(output)
            .map_err(|e| io_error("open", output, e))?;
        let meta = file.metadata().map_err(|e| io_error("open", output, e))?;
        if !meta.is_file() {
            return Err(not_regular(std::io::Error::other(
                "it is not a regular file",
            )));
        }
        // SAFETY: flock only acts on the open descriptor it is given.
        if unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } != 0 {
            let e = std::io::Error::last_os_error();
            if e.kind() == std::io::ErrorKind::WouldBlock {
                return Err(format!(
                    "{} is being written by another rubscope atlas run (it holds the file's \
                         lock); wait for it to end, or choose another -o",
                    output.display()
                ));
            }
            return Err(io_error("lock", output, e));
        }
        // Still the file at that path (not one renamed away by a run that has just finished)?
        match std::fs::metadata(output) {
            Ok(now) if now.dev() == meta.dev() && now.ino() == meta.ino() => return Ok(file),
            _ => continue,
        }
    }
}

/// `atlas merge FILES -o OUT`: the shards of one atlas (their sidecars equal but for the shard and
/// the progress; every row in exactly one of them) rewritten in row order into `output`, with a
/// complete sidecar (shard null). The caller has checked that `output` and its sidecar are none
/// of the shards nor theirs ([`merge_would_overwrite`]).
pub fn merge(files: &[PathBuf], output: &Path) -> Result<(), String> {
    let first = &files[0];
    let first_side = read_sidecar(first)?;
    let reference = comparable(&first_side, false);
    let (grid, format) = sidecar_grid(first, &first_side)?;
    let mut scans = Vec::with_capacity(files.len());
    let mut owner: Vec<Option<usize>> = vec![None; grid.y.count];
    for (f, path) in files.iter().enumerate() {
        let side = read_sidecar(path)?;
        if comparable(&side, false) != reference {
            return Err(format!(
                "{} is a shard of another atlas than {} (grid, preset, settings or version differ)",
                path.display(),
                first.display()
            ));
        }
        let scan = scan(path, &grid, format)?;
        if scan.legacy {
            return Err(predates_contact(path, "merged"));
        }
        for &(j, _, _) in &scan.rows {
            if let Some(g) = owner[j].replace(f) {
                return Err(format!(
                    "row y = {} is in both {} and {}",
                    grid.y.value_at(j),
                    files[g].display(),
                    path.display()
                ));
            }
        }
        scans.push(scan);
    }
    let missing: Vec<usize> = (0..grid.y.count).filter(|&j| owner[j].is_none()).collect();
    if let Some(&j) = missing.first() {
        return Err(format!(
            "{} of {} rows are missing (the first: y = {}): a shard is missing or unfinished",
            missing.len(),
            grid.y.count,
            grid.y.value_at(j)
        ));
    }
    let sources: Vec<(&Path, &Scan)> = files.iter().map(|p| p.as_path()).zip(&scans).collect();
    write_in_row_order(&sources, output, format, grid.y.count)?;
    let mut side = reference;
    if let Some(m) = side.as_object_mut() {
        m.insert("shard".into(), Value::Null);
    }
    let all: Vec<usize> = (0..grid.y.count).collect();
    write_atomically(
        &sidecar_path(output),
        sidecar_value(&side, &all, all.len(), true)
            .to_string()
            .as_bytes(),
    )
}

/// The file `atlas merge` would write (`output` or its sidecar) that is one of the shards being
/// merged or a shard's sidecar: writing over it would lose the rows it holds if anything failed.
pub fn merge_would_overwrite(files: &[PathBuf], output: &Path) -> Option<PathBuf> {
    let inputs: Vec<PathBuf> = files
        .iter()
        .flat_map(|f| [f.clone(), sidecar_path(f)])
        .filter_map(|f| f.canonicalize().ok())
        .collect();
    for written in [output.to_path_buf(), sidecar_path(output)] {
        if let Ok(target) = crate::io::resolved(&written)
            && inputs.contains(&target)
        {
            return Some(written);
        }
    }
    None
}

/// A resumed atlas file: the rows it holds already.
pub struct Resumed {
    /// The complete rows found, in file order.
    pub done: Vec<usize>,
}

/// Make the open (and locked, [`lock_output`]) atlas file `output` ready for appending the rows
/// of shard `index`/`count` of the atlas `identity` (of grid `grid`, `rows_total` rows in the
/// shard). A new file (empty, no sidecar) gets its sidecar first (a file without one is never
/// taken for this atlas's) and the CSV header. An existing one must be this atlas's (its sidecar
/// [`comparable`]), hold only rows of this shard; a half-written last row is cut off (its
/// length in bytes given to `dropped`) and a missing header written.
#[allow(clippy::too_many_arguments)]
pub fn resume(
    file: &mut std::fs::File,
    output: &Path,
    identity: &Value,
    grid: &crate::analysis::atlas::AtlasGrid,
    format: AtlasFormat,
    (index, count): (usize, usize),
    rows_total: usize,
    dropped: &dyn Fn(u64),
) -> Result<Resumed, String> {
    let side = sidecar_path(output);
    let fresh = file
        .metadata()
        .map_err(|e| io_error("read", output, e))?
        .len()
        == 0
        && !side.exists();
    if fresh {
        write_sidecar(&side, identity, &[], rows_total, false)?;
        if format == AtlasFormat::Csv {
            writeln!(file, "{CSV_HEADER}").map_err(|e| io_error("write", output, e))?;
        }
        return Ok(Resumed { done: Vec::new() });
    }
    let recorded = read_sidecar(output)?;
    if comparable(&recorded, true) != comparable(identity, true) {
        return Err(format!(
            "{} holds another atlas (its grid, preset, settings, shard or version differ, see {}); remove it or choose another -o",
            output.display(),
            side.display()
        ));
    }
    let scan = scan(output, grid, format)?;
    if scan.legacy {
        return Err(predates_contact(output, "resumed"));
    }
    if let Some(&(j, _, _)) = scan.rows.iter().find(|(j, _, _)| j % count != index) {
        return Err(format!(
            "{}: row {j} does not belong to shard {index}/{count}",
            output.display()
        ));
    }
    if scan.valid_len < scan.len || !scan.has_header {
        file.set_len(scan.valid_len)
            .map_err(|e| io_error("truncate", output, e))?;
        if scan.len > scan.valid_len {
            dropped(scan.len - scan.valid_len);
        }
    }
    if !scan.has_header {
        writeln!(file, "{CSV_HEADER}").map_err(|e| io_error("write", output, e))?;
    }
    Ok(Resumed {
        done: scan.rows.iter().map(|r| r.0).collect(),
    })
}

/// All rows of the shard are in `output`: rewrite it in row order, and bring the sidecar up to
/// date (it may lag the file after a kill), now `complete`. `total` is the shard's row count.
pub fn finish(
    output: &Path,
    identity: &Value,
    grid: &crate::analysis::atlas::AtlasGrid,
    format: AtlasFormat,
    total: usize,
) -> Result<(), String> {
    let scan = scan(output, grid, format)?;
    if scan.rows.len() != total {
        return Err(format!(
            "{}: {} of {total} rows after the run (was the file changed meanwhile?)",
            output.display(),
            scan.rows.len()
        ));
    }
    write_in_row_order(&[(output, &scan)], output, format, grid.y.count)?;
    let all: Vec<usize> = scan.rows.iter().map(|r| r.0).collect();
    write_sidecar(&sidecar_path(output), identity, &all, total, true)
}
