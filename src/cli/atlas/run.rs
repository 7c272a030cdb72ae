//! `rubscope atlas -o FILE`: compute the rows of one atlas (or of one shard) into its file,
//! resuming what an earlier run left ([`rubscope::io::atlas::resume`]), one writer appending
//! each finished row while the rows are computed in parallel, then the file rewritten in row
//! order ([`rubscope::io::atlas::finish`]).

use std::path::Path;
use std::time::Instant;

use serde_json::Value;

use rubscope::analysis::atlas::{Atlas, AtlasRow, shard_rows};
use rubscope::io::atlas::AtlasFormat;
use rubscope::preset::Preset;
use rubscope::simulate::CancelToken;

use super::{
    ANNOUNCE_ABOVE_S, AtlasArgs, CostEstimate, atlas_format, file_error, io_error, parse_shard,
    thread_count, usage,
};
use crate::cli::{CliError, CliResult, Progress};

/// One run's file: where, which atlas and shard, and how far it is.
struct Job<'a> {
    atlas: &'a Atlas,
    output: &'a Path,
    format: AtlasFormat,
    /// The atlas's identity (what its sidecar records).
    id: Value,
    /// The sidecar's path.
    side: std::path::PathBuf,
    /// Every row of this shard.
    rows: Vec<usize>,
    /// The rows in the file (resumed, then appended).
    done: Vec<usize>,
    /// How many of `done` an earlier run left.
    resumed_from: usize,
}

/// Compute the atlas `atlas` of `preset` as `args` ask (its file, shard, threads).
pub fn compute(args: &AtlasArgs, atlas: &Atlas, preset: &Preset) -> CliResult {
    let output = args.output.as_deref().ok_or_else(|| {
        usage("atlas needs -o FILE (rows are written there as they finish, so a rerun resumes)")
    })?;
    let shard = args.shard.as_deref().map(parse_shard).transpose()?;
    let (index, count) = shard.unwrap_or((0, 1));
    let format = atlas_format(args.format);
    let rows = shard_rows(atlas.grid.y.count, index, count);
    let id = rubscope::io::atlas::identity(atlas, preset, format, shard);
    let side = rubscope::io::atlas::sidecar_path(output);

    // Held until the run ends: a second run on the same -o (a rerun script, a requeued task) is
    // refused instead of appending the same rows.
    let mut file = rubscope::io::atlas::lock_output(output).map_err(file_error)?;
    // Resume: the rows already in the file (dropping a half-written last one).
    let resumed = rubscope::io::atlas::resume(
        &mut file,
        output,
        &id,
        &atlas.grid,
        format,
        (index, count),
        rows.len(),
        &|bytes| {
            crate::cli::say(&format!(
                "rubscope: dropped a half-written row at the end of {} ({bytes} bytes)",
                crate::cli::printable(&output.display().to_string()),
            ))
        },
    )
    .map_err(file_error)?;
    let resumed_from = resumed.done.len();
    let mut job = Job {
        atlas,
        output,
        format,
        id,
        side,
        rows,
        done: resumed.done,
        resumed_from,
    };
    let todo = rows_to_do(&job);
    announce_cost(&job, &todo, shard, args.threads);
    compute_rows(&mut job, &mut file, &todo, args.threads)?;
    // All rows of the shard are in: rewrite in row order, and bring the sidecar up to date
    // (it may lag the file after a kill).
    rubscope::io::atlas::finish(output, &job.id, &atlas.grid, format, job.rows.len())
        .map_err(file_error)?;
    // The lock goes with the file, once the finished file and its sidecar are in place.
    drop(file);
    Ok(())
}

/// The rows of the shard not in the file yet.
fn rows_to_do(job: &Job) -> Vec<usize> {
    let is_done = {
        let mut v = vec![false; job.atlas.grid.y.count];
        for &j in &job.done {
            v[j] = true;
        }
        v
    };
    job.rows.iter().copied().filter(|&j| !is_done[j]).collect()
}

/// A run of more than a minute says first what it will cost (this shard's missing rows).
fn announce_cost(job: &Job, todo: &[usize], shard: Option<(usize, usize)>, threads: usize) {
    let atlas = job.atlas;
    let cost = CostEstimate::new(
        todo.len(),
        atlas.grid.x.count,
        atlas.periods_per_cell(),
        thread_count(threads),
    );
    if cost.wall_s > ANNOUNCE_ABOVE_S {
        let share = match shard {
            Some((i, n)) => format!("shard {i}/{n}: "),
            None => String::new(),
        };
        let resumed = if job.done.is_empty() {
            String::new()
        } else {
            format!(" ({} rows already done)", job.done.len())
        };
        crate::cli::say(&format!("rubscope: atlas {share}{}{resumed}", cost.line()));
    }
}

/// Compute the rows `todo` on `threads` threads while one writer appends each finished row
/// whole to `file`, then records it in the sidecar.
fn compute_rows(
    job: &mut Job,
    file: &mut std::fs::File,
    todo: &[usize],
    threads: usize,
) -> CliResult {
    let progress = Progress::new();
    let started = Instant::now();
    let cancel = CancelToken::new();
    let (tx, rx) = std::sync::mpsc::sync_channel::<AtlasRow>(4);
    let atlas = job.atlas;
    let outcome = std::thread::scope(|scope| {
        // The one writer: appends each finished row whole, then records it in the sidecar.
        let writer = scope.spawn(|| write_rows(job, file, rx, &cancel, &progress, started));
        let computed = atlas.run_rows(todo, threads, &cancel, &|row| {
            let _ = tx.send(row);
        });
        drop(tx);
        let written = writer
            .join()
            .unwrap_or_else(|_| Err(usage("the atlas writer thread panicked")));
        written?;
        computed.map_err(CliError::from)
    });
    progress.done();
    outcome
}

/// The writer of [`compute_rows`]: each row received is appended to `file` and flushed, the
/// sidecar following at most once a second; the first five failed cells are reported.
fn write_rows(
    job: &mut Job,
    file: &mut std::fs::File,
    rx: std::sync::mpsc::Receiver<AtlasRow>,
    cancel: &CancelToken,
    progress: &Progress,
    started: Instant,
) -> CliResult {
    let total = job.rows.len();
    let resumed_from = job.resumed_from;
    let done = &mut job.done;
    let mut failures = 0usize;
    let mut last_sidecar = Instant::now();
    for row in rx {
        rubscope::io::atlas::append_row(file, &row, job.format).map_err(|e| {
            cancel.cancel();
            io_error("write", job.output, e)
        })?;
        done.push(row.index);
        // The file is the record of what is done; the sidecar follows it at most once
        // a second (rewriting it per row would cost O(rows²) on tall grids).
        if last_sidecar.elapsed().as_secs_f64() >= 1.0 || done.len() == total {
            rubscope::io::atlas::write_sidecar(&job.side, &job.id, done, total, false)
                .map_err(file_error)
                .inspect_err(|_| cancel.cancel())?;
            last_sidecar = Instant::now();
        }
        for c in row.cells.iter().filter(|c| c.failure.is_some()) {
            failures += 1;
            if failures <= 5 {
                progress.done();
                crate::cli::say(&format!(
                    "rubscope: atlas cell x = {}, y = {}: {}: {}",
                    c.x,
                    row.y,
                    c.class.name(),
                    c.failure.as_deref().unwrap_or("")
                ));
            }
        }
        let new = done.len() - resumed_from;
        progress.update(|| {
            format!(
                "atlas: {}/{total} rows ({resumed_from} from an earlier run), {:.1} cells/s",
                done.len(),
                (new * job.atlas.grid.x.count) as f64 / started.elapsed().as_secs_f64()
            )
        });
    }
    if failures > 5 {
        crate::cli::say(&format!(
            "rubscope: {failures} cells failed in all (class diverged or failed)"
        ));
    }
    Ok(())
}
