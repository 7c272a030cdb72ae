//! The resumable grid file: a file of rows of a grid that is also its own progress log, shared
//! by the chaos atlas ([`crate::io::atlas`]) and the basin map ([`crate::io::basins`]).
//!
//! A grid of `rows` rows is computed row by row, rows j ≡ I (mod N) in shard I/N. Each finished
//! row is appended to the file as one `write` of whole lines, flushed ([`append_row`]), in
//! whatever order the threads finish; a sidecar `FILE.meta.json` ([`sidecar`]) records the
//! file's identity (what makes two files rows of the same grid, and the shard) and the progress
//! (`rows_done`, `rows_total`, `complete`). A rerun takes an exclusive lock ([`lock_output`]),
//! reads the file back ([`scan`]: every line checked against the grid), cuts off a half-written
//! last row and skips the complete ones ([`resume`]). When the shard's last row is in, the file
//! is rewritten in row order ([`finish`], beside it, then renamed), so a finished file depends
//! on neither the threads nor the interruptions, and [`merge`] of the shards of one grid (equal
//! identities but for the shard, every row in exactly one) gives the bytes of one unsharded run.
//!
//! What a row looks like is the user's: a [`RowFile`] says the header line (if any), how long a
//! line can be, how the lines are read back and checked ([`RowReader`]: which line ends which
//! row), how a row is named in messages, and how the file is rebuilt from its sidecar (for
//! `merge`). Errors are one line of text (the command line's exit code 1).

use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use serde_json::Value;

mod scan;
pub mod sidecar;

pub use scan::{Scan, scan};
pub use sidecar::{
    MAX_SIDECAR_BYTES, comparable, read_sidecar, sidecar_path, sidecar_value, through_text,
};

/// What rows of one grid look like in a grid file (see the module documentation).
pub trait RowFile: Sized {
    /// The reader of one file, line by line.
    type Reader: RowReader;
    /// What the file holds, in messages: "atlas" ("holds another atlas").
    const NOUN: &'static str;
    /// The same with its article, before "file" and "sidecar": "an atlas".
    const A_NOUN: &'static str;
    /// The command that writes it, in the lock's message: "rubscope atlas".
    const COMMAND: &'static str;
    /// What the identity records besides the shard and the version, in messages: "grid,
    /// preset, settings".
    const IDENTITY: &'static str;
    /// The grid's number of rows.
    fn rows(&self) -> usize;
    /// Row `j` in messages: "y = 0.35".
    fn row_name(&self, j: usize) -> String;
    /// The line (without its newline) the file starts with, if any.
    fn header(&self) -> Option<&str>;
    /// The longest line a row of this grid can have, in bytes with its newline.
    fn max_line(&self) -> u64;
    /// A reader for one pass over a file.
    fn reader(&self) -> Self::Reader;
    /// Why a file of an older layout ([`Scan::legacy`]) cannot be `doing` (resumed, merged).
    fn legacy_error(&self, path: &Path, doing: &str) -> String;
    /// The grid a sidecar records (for `merge`), checked as a new run's grid is.
    fn from_sidecar(path: &Path, sidecar: &Value) -> Result<Self, String>;
}

/// Reads the lines of one file in order and says which line completes which row.
pub trait RowReader {
    /// The first line of a file that has a [`RowFile::header`]: `Ok(true)` for the header of an
    /// older layout that can be read but not resumed ([`Scan::legacy`]). `Err`: why it is not.
    fn header(&mut self, text: &str) -> Result<bool, String>;
    /// The next line (without its newline): `Some(j)` when it completes row j (begun at the
    /// first line after the previous row). `Err`: why it is not a line of this grid.
    fn line(&mut self, text: &str) -> Result<Option<usize>, String>;
    /// Whether the rows read so far are of an older layout.
    fn legacy(&self) -> bool {
        false
    }
}

/// "cannot read FILE: why".
pub(crate) fn io_error(what: &str, path: &Path, e: std::io::Error) -> String {
    format!("cannot {what} {}: {e}", path.display())
}

/// Write `bytes` to the regular file `path` atomically ([`crate::io::write_regular`]).
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), String> {
    crate::io::write_regular(path, bytes).map_err(|e| io_error("write", path, e))
}

/// Write the sidecar [`sidecar_value`] at `side` (atomically).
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

/// Append one finished row (`text`: its whole lines) to the open file (one `write`, flushed).
pub fn append_row(file: &mut std::fs::File, text: &str) -> std::io::Result<()> {
    file.write_all(text.as_bytes()).and_then(|_| file.flush())
}

/// Rewrite the rows of `sources` in row order (the header first, if any) into `out`, beside it,
/// then renamed. The caller has checked that each row is in exactly one source.
pub fn write_in_row_order(
    sources: &[(&Path, &Scan)],
    out: &Path,
    header: Option<&str>,
    total_rows: usize,
) -> Result<(), String> {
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
        if let Some(h) = header {
            writeln!(w, "{h}")?;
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

/// The text of every complete row of `path` in row order (`None` where a row is missing).
pub fn read_rows(
    path: &Path,
    scan: &Scan,
    total_rows: usize,
) -> Result<Vec<Option<String>>, String> {
    let mut file = std::fs::File::open(path).map_err(|e| io_error("read", path, e))?;
    let mut rows = vec![None; total_rows];
    for &(j, off, len) in &scan.rows {
        let mut buf = vec![0; len as usize];
        file.seek(SeekFrom::Start(off))
            .and_then(|_| file.read_exact(&mut buf))
            .map_err(|e| io_error("read", path, e))?;
        rows[j] = Some(String::from_utf8_lossy(&buf).into_owned());
    }
    Ok(rows)
}

/// Open the grid file `output` for appending (created empty if missing) and take an exclusive
/// `flock` on it, held as long as the file is open. It must be a regular file (it is appended to,
/// truncated and read back); a second run on the same file, while the first holds the lock, is
/// refused. If the path was replaced (renamed over) between the open and the lock, the new file
/// is opened and locked instead.
pub fn lock_output<K: RowFile>(output: &Path) -> Result<std::fs::File, String> {
    use std::os::fd::AsRawFd;
    use std::os::unix::fs::{MetadataExt, OpenOptionsExt};
    let not_regular = |e: std::io::Error| {
        format!(
            "-o {}: {} file must be a regular file ({e})",
            output.display(),
            K::A_NOUN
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
                    "{} is being written by another {} run (it holds the file's lock); wait for \
                     it to end, or choose another -o",
                    output.display(),
                    K::COMMAND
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

/// Merge the shards `files` of one grid (their sidecars equal but for the shard and the
/// progress; every row in exactly one of them) in row order into `output`, with a complete
/// sidecar (shard null). Returns the grid. The caller has checked that `output` and its sidecar
/// are none of the shards nor theirs ([`merge_would_overwrite`]).
pub fn merge<K: RowFile>(files: &[PathBuf], output: &Path) -> Result<K, String> {
    let first = &files[0];
    let first_side = read_sidecar::<K>(first)?;
    let reference = comparable(&first_side, false);
    let kind = K::from_sidecar(first, &first_side)?;
    let total = kind.rows();
    let mut scans = Vec::with_capacity(files.len());
    let mut owner: Vec<Option<usize>> = vec![None; total];
    for (f, path) in files.iter().enumerate() {
        let side = read_sidecar::<K>(path)?;
        if comparable(&side, false) != reference {
            return Err(format!(
                "{} is a shard of another {} than {} ({} or version differ)",
                path.display(),
                K::NOUN,
                first.display(),
                K::IDENTITY
            ));
        }
        let scan = scan(path, &kind)?;
        if scan.legacy {
            return Err(kind.legacy_error(path, "merged"));
        }
        for &(j, _, _) in &scan.rows {
            if let Some(g) = owner[j].replace(f) {
                return Err(format!(
                    "row {} is in both {} and {}",
                    kind.row_name(j),
                    files[g].display(),
                    path.display()
                ));
            }
        }
        scans.push(scan);
    }
    let missing: Vec<usize> = (0..total).filter(|&j| owner[j].is_none()).collect();
    if let Some(&j) = missing.first() {
        return Err(format!(
            "{} of {total} rows are missing (the first: {}): a shard is missing or unfinished",
            missing.len(),
            kind.row_name(j)
        ));
    }
    let sources: Vec<(&Path, &Scan)> = files.iter().map(|p| p.as_path()).zip(&scans).collect();
    write_in_row_order(&sources, output, kind.header(), total)?;
    let mut side = reference;
    if let Some(m) = side.as_object_mut() {
        m.insert("shard".into(), Value::Null);
    }
    let all: Vec<usize> = (0..total).collect();
    write_sidecar(&sidecar_path(output), &side, &all, all.len(), true)?;
    Ok(kind)
}

/// The file `merge` would write (`output` or its sidecar) that is one of the shards being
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

/// A resumed grid file: the rows it holds already.
pub struct Resumed {
    /// The complete rows found, in file order.
    pub done: Vec<usize>,
}

/// Make the open (and locked, [`lock_output`]) grid file `output` ready for appending the rows
/// of shard `index`/`count` of the grid `kind` with identity `identity` (`rows_total` rows in
/// the shard). A new file (empty, no sidecar) gets its sidecar first (a file without one is
/// never taken for this grid's) and its header. An existing one must be this grid's (its sidecar
/// [`comparable`]) and hold only rows of this shard; a half-written last row is cut off (its
/// length in bytes given to `dropped`) and a missing header written.
pub fn resume<K: RowFile>(
    file: &mut std::fs::File,
    output: &Path,
    identity: &Value,
    kind: &K,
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
        if let Some(h) = kind.header() {
            writeln!(file, "{h}").map_err(|e| io_error("write", output, e))?;
        }
        return Ok(Resumed { done: Vec::new() });
    }
    let recorded = read_sidecar::<K>(output)?;
    if comparable(&recorded, true) != comparable(identity, true) {
        return Err(format!(
            "{} holds another {} (its {}, shard or version differ, see {}); remove it or choose \
             another -o",
            output.display(),
            K::NOUN,
            K::IDENTITY,
            side.display()
        ));
    }
    let scan = scan(output, kind)?;
    if scan.legacy {
        return Err(kind.legacy_error(output, "resumed"));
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
    if !scan.has_header
        && let Some(h) = kind.header()
    {
        writeln!(file, "{h}").map_err(|e| io_error("write", output, e))?;
    }
    Ok(Resumed {
        done: scan.rows.iter().map(|r| r.0).collect(),
    })
}

/// All rows of the shard are in `output`: rewrite it in row order, and bring the sidecar up to
/// date (it may lag the file after a kill), now `complete`. `total` is the shard's row count.
pub fn finish<K: RowFile>(
    output: &Path,
    identity: &Value,
    kind: &K,
    total: usize,
) -> Result<(), String> {
    let scan = scan(output, kind)?;
    if scan.rows.len() != total {
        return Err(format!(
            "{}: {} of {total} rows after the run (was the file changed meanwhile?)",
            output.display(),
            scan.rows.len()
        ));
    }
    write_in_row_order(&[(output, &scan)], output, kind.header(), kind.rows())?;
    let all: Vec<usize> = scan.rows.iter().map(|r| r.0).collect();
    write_sidecar(&sidecar_path(output), identity, &all, total, true)
}
