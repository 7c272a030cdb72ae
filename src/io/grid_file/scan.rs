//! Reading a grid file back: where each complete row lies ([`Scan`]), every line checked by the
//! file's [`RowReader`], a half-written last row left out.

use std::io::{BufRead, BufReader, Read};
use std::path::Path;

use super::{RowFile, RowReader, io_error};

/// Where each complete row of a grid file lies.
pub struct Scan {
    /// (row index, byte offset, byte length) of every complete row, in file order.
    pub rows: Vec<(usize, u64, u64)>,
    /// Bytes up to the end of the last complete row (the rest is a half-written row).
    pub valid_len: u64,
    /// The file's length.
    pub len: u64,
    /// Whether the header is complete (always, for a file without one).
    pub has_header: bool,
    /// Of an older layout ([`RowReader::header`], [`RowReader::legacy`]): read, never resumed
    /// or merged.
    pub legacy: bool,
}

/// Read a grid file back: every complete row, checked against the grid; a half-written last
/// row (no final newline, or a row whose last line is missing) is left out. Anything else that
/// is not a row of this grid is an error naming the line.
///
/// The file is read as any input: a regular file (a FIFO or a device is refused, not waited on),
/// read up to the length it had when opened, line by line with each line bounded by
/// [`RowFile::max_line`].
pub fn scan<K: RowFile>(path: &Path, kind: &K) -> Result<Scan, String> {
    let file =
        crate::preset::open_regular_file(path, u64::MAX).map_err(|e| io_error("read", path, e))?;
    let len = file
        .metadata()
        .map_err(|e| io_error("read", path, e))?
        .len();
    let max_line = kind.max_line();
    let mut reader = BufReader::new(file.take(len));
    let mut rows = kind.reader();
    let mut scan = Scan {
        rows: Vec::new(),
        valid_len: 0,
        len,
        has_header: kind.header().is_none(),
        legacy: false,
    };
    let mut seen = vec![false; kind.rows()];
    let mut line = Vec::new();
    let mut offset = 0u64;
    let mut line_no = 0usize;
    let foreign = |line_no: usize, why: &str| {
        format!(
            "{}:{line_no}: not a row of this {} ({why}); is it the output of another grid?",
            path.display(),
            K::NOUN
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
        offset += n;
        if !scan.has_header {
            scan.legacy = rows.header(text).map_err(|why| foreign(line_no, &why))?;
            scan.has_header = true;
            scan.valid_len = offset;
            continue;
        }
        let Some(j) = rows.line(text).map_err(|why| foreign(line_no, &why))? else {
            continue;
        };
        if j >= seen.len() {
            return Err(foreign(line_no, "no row index on the grid"));
        }
        if std::mem::replace(&mut seen[j], true) {
            return Err(format!(
                "{}:{line_no}: row {} appears twice",
                path.display(),
                kind.row_name(j)
            ));
        }
        scan.legacy |= rows.legacy();
        // Rows follow one another: this one began where the previous one (or the header) ended.
        scan.rows.push((j, scan.valid_len, offset - scan.valid_len));
        scan.valid_len = offset;
    }
    Ok(scan)
}
