//! The rows of a grid file computed in parallel while one writer appends each finished row
//! whole to the file ([`rubscope::io::grid_file::append_row`]) and the sidecar follows it: the
//! run loop the atlas (`atlas -o FILE`) and the basin map (`basins -o FILE`) share.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde_json::Value;

use rubscope::simulate::CancelToken;

use super::{file_error, io_error, usage};
use crate::cli::CliResult;

/// The file a run appends to: where, its identity, and how far it is.
pub(crate) struct RowLog<'a> {
    /// The grid file.
    pub output: &'a Path,
    /// Its sidecar.
    pub side: PathBuf,
    /// The identity the sidecar records.
    pub id: Value,
    /// The shard's row count.
    pub total: usize,
    /// The rows in the file (resumed, then appended).
    pub done: Vec<usize>,
}

/// What a run does with each finished row of type `R`.
pub(crate) struct RowSink<'f, R> {
    /// The row's index and its text as the file holds it (whole lines).
    pub text: &'f (dyn Fn(&R) -> (usize, String) + Sync),
    /// Called once each row is in the file, with the rows done so far (progress, reports).
    pub written: &'f mut (dyn FnMut(&R, &[usize]) + Send),
}

/// Compute rows with `run` (which hands each finished row, from any thread, to the function it
/// is given, and stops at the cancellation `cancel`) while one writer appends each row to
/// `file` and records it in the sidecar at most once a second (rewriting it per row would cost
/// O(rows²) on tall grids) and after the last row. A failed write cancels the run.
pub(crate) fn compute_rows<R: Send>(
    log: &mut RowLog,
    file: &mut std::fs::File,
    cancel: &CancelToken,
    sink: RowSink<R>,
    run: impl FnOnce(&(dyn Fn(R) + Sync)) -> CliResult,
) -> CliResult {
    let (tx, rx) = std::sync::mpsc::sync_channel::<R>(4);
    std::thread::scope(|scope| {
        let writer = scope.spawn(|| -> CliResult {
            let mut last_sidecar = Instant::now();
            for row in rx {
                let (j, text) = (sink.text)(&row);
                rubscope::io::grid_file::append_row(file, &text).map_err(|e| {
                    cancel.cancel();
                    io_error("write", log.output, e)
                })?;
                log.done.push(j);
                if last_sidecar.elapsed().as_secs_f64() >= 1.0 || log.done.len() == log.total {
                    rubscope::io::grid_file::write_sidecar(
                        &log.side, &log.id, &log.done, log.total, false,
                    )
                    .map_err(file_error)
                    .inspect_err(|_| cancel.cancel())?;
                    last_sidecar = Instant::now();
                }
                (sink.written)(&row, &log.done);
            }
            Ok(())
        });
        let computed = run(&|row| {
            let _ = tx.send(row);
        });
        drop(tx);
        let written = writer
            .join()
            .unwrap_or_else(|_| Err(usage("the writer thread panicked")));
        written?;
        computed
    })
}
