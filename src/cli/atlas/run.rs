//! `rubscope atlas -o FILE`: compute the rows of one atlas (or of one shard) into its file,
//! resuming what an earlier run left ([`rubscope::io::atlas::resume`]), one writer appending
//! each finished row while the rows are computed in parallel ([`super::rows`]), then the file
//! rewritten in row order ([`rubscope::io::atlas::finish`]).

use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use rubscope::analysis::atlas::{Atlas, AtlasRow, shard_rows};
use rubscope::io::atlas::AtlasFormat;
use rubscope::preset::Preset;
use rubscope::simulate::CancelToken;

use super::rows::{RowLog, RowSink, compute_rows};
use super::{
    ANNOUNCE_ABOVE_S, AtlasArgs, CostEstimate, atlas_format, file_error, parse_shard, thread_count,
    usage,
};
use crate::cli::{CliError, CliResult, Progress};

/// One run's file: which atlas and shard, and how far it is.
struct Job<'a> {
    atlas: &'a Atlas,
    format: AtlasFormat,
    /// The file, its sidecar, identity and rows done.
    log: RowLog<'a>,
    /// Every row of this shard.
    rows: Vec<usize>,
    /// How many of the rows done an earlier run left.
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
        &|bytes| dropped_row(output, bytes),
    )
    .map_err(file_error)?;
    let resumed_from = resumed.done.len();
    let mut job = Job {
        atlas,
        format,
        log: RowLog {
            output,
            side,
            id,
            total: rows.len(),
            done: resumed.done,
        },
        rows,
        resumed_from,
    };
    let todo = rows_to_do(atlas.grid.y.count, &job.rows, &job.log.done);
    announce_cost(&job, &todo, shard, args.threads);
    compute_atlas_rows(&mut job, &mut file, &todo, args.threads)?;
    // All rows of the shard are in: rewrite in row order, and bring the sidecar up to date
    // (it may lag the file after a kill).
    rubscope::io::atlas::finish(output, &job.log.id, &atlas.grid, format, job.rows.len())
        .map_err(file_error)?;
    // The lock goes with the file, once the finished file and its sidecar are in place.
    drop(file);
    Ok(())
}

/// What a resumed run says of the half-written row it cut off the end of `output`.
pub(crate) fn dropped_row(output: &std::path::Path, bytes: u64) {
    crate::cli::say(&format!(
        "rubscope: dropped a half-written row at the end of {} ({bytes} bytes)",
        crate::cli::printable(&output.display().to_string()),
    ))
}

/// The rows of `rows` (a grid of `count` rows) not in `done` yet.
pub(crate) fn rows_to_do(count: usize, rows: &[usize], done: &[usize]) -> Vec<usize> {
    let mut is_done = vec![false; count];
    for &j in done {
        is_done[j] = true;
    }
    rows.iter().copied().filter(|&j| !is_done[j]).collect()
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
        let resumed = if job.log.done.is_empty() {
            String::new()
        } else {
            format!(" ({} rows already done)", job.log.done.len())
        };
        crate::cli::say(&format!("rubscope: atlas {share}{}{resumed}", cost.line()));
    }
}

/// Compute the rows `todo` on `threads` threads while one writer appends each finished row
/// whole to `file`, then records it in the sidecar; the first five failed cells are reported.
fn compute_atlas_rows(
    job: &mut Job,
    file: &mut std::fs::File,
    todo: &[usize],
    threads: usize,
) -> CliResult {
    let progress = Progress::new();
    let started = Instant::now();
    let cancel = CancelToken::new();
    let (atlas, format) = (job.atlas, job.format);
    let (total, resumed_from) = (job.rows.len(), job.resumed_from);
    let failures = AtomicUsize::new(0);
    let mut written = |row: &AtlasRow, done: &[usize]| {
        for c in row.cells.iter().filter(|c| c.failure.is_some()) {
            if failures.fetch_add(1, Ordering::Relaxed) < 5 {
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
                (new * atlas.grid.x.count) as f64 / started.elapsed().as_secs_f64()
            )
        });
    };
    let sink = RowSink {
        text: &|row: &AtlasRow| (row.index, rubscope::io::atlas::row_text(row, format)),
        written: &mut written,
    };
    let outcome = compute_rows(&mut job.log, file, &cancel, sink, |send| {
        atlas
            .run_rows(todo, threads, &cancel, &|row| send(row))
            .map_err(CliError::from)
    });
    let failures = failures.into_inner();
    if failures > 5 {
        crate::cli::say(&format!(
            "rubscope: {failures} cells failed in all (class diverged or failed)"
        ));
    }
    progress.done();
    outcome
}
