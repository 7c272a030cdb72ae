//! `rubscope basins --omega W -o FILE`, `--shard I/N`, `basins merge` and `--slurm N`: the basin
//! map's rows as a grid file ([`rubscope::io::grid_file`], the atlas's engine), the map made
//! from them by the core's `assemble`.
//!
//! * Unsharded, `-o FILE`: the rows are appended to `FILE.rows` (one JSON line per row,
//!   [`rubscope::io::basins::rows`]; sidecar `FILE.rows.meta.json`) as they finish; a rerun
//!   resumes it (a half-written last row cut off). With every row in, it is rewritten in row
//!   order, the map assembled from it and `FILE` written (CSV or JSON, beside and renamed). The
//!   rows file stays: a rerun then only assembles the map again.
//! * `--shard I/N -o FILE`: rows j ≡ I (mod N) into the rows file `FILE` itself (sidecar
//!   `FILE.meta.json`), resumable the same way.
//! * `basins merge SHARDS… -o OUT`: the shards checked (one map, every row once) and merged into
//!   `OUT.rows`, which is then the unsharded run's rows file byte for byte, and `OUT` written
//!   from it as an unsharded run writes it.
//! * `--slurm N -o OUT`: the atlas's job-array script, its tasks the shards, its last job the
//!   merge.
//!
//! Every row depends only on the problem and its index (its mapper starts from the probes'
//! table, which every run computes the same), and the ids of the map come from `assemble`
//! (first appearance in row-major order): so the map is the same however it was cut up.

use std::path::{Path, PathBuf};

use rubscope::analysis::atlas::shard_rows;
use rubscope::analysis::basins::{BasinProblem, BasinRow, assemble};
use rubscope::io::basins::rows::{
    BasinRowsFile, read_basin_rows, row_line, rows_identity, rows_path,
};
use rubscope::io::grid_file;
use rubscope::preset::Preset;
use rubscope::simulate::CancelToken;

use super::BasinsArgs;
use crate::cli::atlas::file_error;
use crate::cli::atlas::rows::{RowLog, RowSink, compute_rows};
use crate::cli::atlas::slurm::{SlurmJob, shell_quote};
use crate::cli::{CliError, CliResult, Format, Output, OutputArgs, Progress, usage};

/// Compute the map of `problem` into `-o` (or shard `--shard` of it into its rows file).
pub fn compute(args: &BasinsArgs, problem: &BasinProblem, preset: &Preset) -> CliResult {
    let shard = args
        .shard
        .as_deref()
        .map(crate::cli::atlas::parse_shard)
        .transpose()?;
    let output = args.out.output.as_deref().ok_or_else(|| {
        usage("--shard needs -o FILE: the shard's rows file, which `basins merge` reads")
    })?;
    if shard.is_none() && output.is_dir() {
        return Err(usage(format!(
            "-o {} is a folder: basins writes the map to a file (its rows beside, FILE.rows)",
            output.display()
        )));
    }
    let log_path = match shard {
        Some(_) => output.to_path_buf(),
        None => rows_path(output),
    };
    let preset_json = rubscope::io::preset_json(
        &rubscope::io::computed_preset(preset, &problem.params),
        None,
    );
    let kind = BasinRowsFile {
        problem: problem.clone(),
        preset: preset_json,
    };
    // Held until the run ends (and the map is written): a second run on the same file is
    // refused instead of appending the same rows.
    let mut file = grid_file::lock_output::<BasinRowsFile>(&log_path).map_err(file_error)?;
    let (index, count) = shard.unwrap_or((0, 1));
    let rows = shard_rows(problem.slice.y.count, index, count);
    let id = rows_identity(problem, &kind.preset, shard);
    let resumed = grid_file::resume(
        &mut file,
        &log_path,
        &id,
        &kind,
        (index, count),
        rows.len(),
        &|bytes| crate::cli::atlas::run::dropped_row(&log_path, bytes),
    )
    .map_err(file_error)?;
    let todo = crate::cli::atlas::run::rows_to_do(problem.slice.y.count, &rows, &resumed.done);
    let mut log = RowLog {
        output: &log_path,
        side: grid_file::sidecar_path(&log_path),
        id,
        total: rows.len(),
        done: resumed.done,
    };
    map_rows(problem, &mut log, &mut file, &todo, args.threads)?;
    grid_file::finish(&log_path, &log.id, &kind, rows.len()).map_err(file_error)?;
    if shard.is_none() {
        write_map(&log_path, &kind, args.out.format, output)?;
    }
    drop(file);
    Ok(())
}

/// Map the rows `todo` (after the probes' table) while one writer appends each to the file.
fn map_rows(
    problem: &BasinProblem,
    log: &mut RowLog,
    file: &mut std::fs::File,
    todo: &[usize],
    threads: usize,
) -> CliResult {
    if todo.is_empty() {
        return Ok(());
    }
    let cancel = CancelToken::new();
    let progress = Progress::new();
    progress.update(|| "basins: probing the slice".to_string());
    let seeds = problem.seeds(&cancel)?;
    let (total, resumed_from) = (log.total, log.done.len());
    let mut written = |_: &BasinRow, done: &[usize]| {
        progress.update(|| {
            format!(
                "basins: row {}/{total} ({resumed_from} from an earlier run)",
                done.len()
            )
        });
    };
    let sink = RowSink {
        text: &|row: &BasinRow| (row.row, row_line(row)),
        written: &mut written,
    };
    let outcome = compute_rows(log, file, &cancel, sink, |send| {
        problem
            .run_rows(todo, &seeds, threads, &cancel, &|row| send(row))
            .map_err(CliError::from)
    });
    progress.done();
    outcome
}

/// The map assembled from the complete rows file `rows` and written to `output` in `format`.
fn write_map(rows: &Path, kind: &BasinRowsFile, format: Format, output: &Path) -> CliResult {
    let all = read_basin_rows(rows, kind).map_err(file_error)?;
    let refs: Vec<&BasinRow> = all.iter().collect();
    let cancel = CancelToken::new();
    let progress = Progress::new();
    progress.update(|| "basins: describing the attractors".to_string());
    let map = assemble(&kind.problem, &refs, &cancel)?;
    progress.done();
    let mut out = Output::open(&OutputArgs {
        format,
        output: Some(output.to_path_buf()),
    })?;
    match format {
        Format::Csv => out.write_str(&rubscope::io::basins::basins_csv(&map))?,
        Format::Json => out.write_json(&rubscope::io::basins::basins_json_with_preset(
            &map,
            kind.preset.clone(),
        ))?,
    }
    out.finish()
}

/// `basins merge FILES [--list LIST] -o OUT`: the shards merged into `OUT.rows`, then `OUT`.
pub fn merge(files: &[PathBuf], list: Option<&Path>, format: Format, output: &Path) -> CliResult {
    let mut files = files.to_vec();
    if let Some(list) = list {
        files.extend(crate::cli::atlas::merge::read_list(list)?);
    }
    let rows = rows_path(output);
    // Writing over a shard or its sidecar would lose the rows it holds if anything failed.
    for written in [&rows, &output.to_path_buf()] {
        if let Some(hit) = grid_file::merge_would_overwrite(&files, written) {
            return Err(usage(format!(
                "-o {}: it would overwrite {}, a shard being merged or its sidecar",
                output.display(),
                hit.display()
            )));
        }
    }
    let kind = grid_file::merge::<BasinRowsFile>(&files, &rows).map_err(file_error)?;
    write_map(&rows, &kind, format, output)
}

/// `--at` as the tasks repeat it: all four coordinates, so the slice is the same to the bit.
fn at_spec(at: &[f64; 4]) -> String {
    format!("x={},y={},xdot={},ydot={}", at[0], at[1], at[2], at[3])
}

/// `--slurm N -o OUT`: the Slurm script of this map (N shard tasks into `OUT.shards/`, then the
/// merge into `OUT`).
pub fn slurm(args: &BasinsArgs, problem: &BasinProblem, preset: &Preset, n: usize) -> CliResult {
    let s = &problem.slice;
    let format = match args.out.format {
        Format::Csv => "csv",
        Format::Json => "json",
    };
    let summary = format!(
        "# Slice: x {x}, y {y} at {at} ({cells} cells), omega {w}; {n} array tasks.\n\
         # Each task maps the slice's probes first, then its rows; the merge job describes the\n\
         # attractors and writes the {format} map.\n",
        x = s.x.spec(),
        y = s.y.spec(),
        at = at_spec(&s.at),
        cells = s.cells(),
        w = problem.params.omega,
    );
    let task_flags = format!(
        "--omega {} --x {} --y {} --at {}",
        shell_quote(&problem.params.omega.to_string()),
        shell_quote(&s.x.spec()),
        shell_quote(&s.y.spec()),
        shell_quote(&at_spec(&s.at)),
    );
    crate::cli::atlas::slurm::script(
        &SlurmJob {
            command: "basins",
            what: "basin map",
            rows: s.y.count,
            sharded: args.shard.is_some(),
            output: args.out.output.as_deref(),
            preset,
            summary,
            task_flags,
            merge_flags: format!(" --format {format}"),
            ext: "rows",
        },
        n,
    )
}
