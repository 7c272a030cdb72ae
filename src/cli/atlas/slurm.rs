//! `rubscope atlas --slurm N` and `rubscope basins --slurm N`: the Slurm submission script for
//! one grid file (an array of N shard tasks and a merge job that runs when all have succeeded),
//! written by [`script`] from a [`SlurmJob`].

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rubscope::analysis::atlas::Atlas;
use rubscope::preset::Preset;

use super::{
    AtlasArgs, CostEstimate, MAX_SLURM_TASKS, atlas_format, io_error, print, usage,
    write_atomically,
};
use crate::cli::{CliError, CliResult};

/// `'…'` for the shell: the text between single quotes, each `'` written `'\''`, so the shell
/// takes every other character (`$`, `` ` ``, `"`, `\`) literally.
pub(crate) fn shell_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// The absolute form of a path the Slurm script names (its folder resolved), as UTF-8 text
/// without control characters, so it can be quoted for the shell and printed in a comment:
/// anything else is a one-line error naming `flag`.
fn script_path(flag: &str, path: &Path) -> CliResult<String> {
    let text = path.to_str().ok_or_else(|| {
        usage(format!(
            "{flag} {}: the path is not UTF-8, which the Slurm script cannot name",
            path.display()
        ))
    })?;
    if text.chars().any(char::is_control) {
        return Err(usage(format!(
            "{flag} {}: the path holds a control character (a newline, a tab, an escape), which \
             the Slurm script cannot name",
            crate::cli::printable(text)
        )));
    }
    Ok(text.to_string())
}

/// The merged file of `--slurm -o OUT` (`what`: "atlas"): a file name (not `/`, `.`, `..` nor a
/// path ending in `/`), not a folder, made absolute. Refused up front, not by the merge after the
/// whole array.
fn slurm_output(output: &Path, what: &str) -> CliResult<PathBuf> {
    let text = script_path("-o", output)?;
    let last = text.rsplit('/').next().unwrap_or_default();
    if last.is_empty() || last == "." || last == ".." {
        return Err(usage(format!(
            "-o {text}: --slurm needs a file name for the merged {what}, not a folder"
        )));
    }
    let out =
        rubscope::io::resolved(output).map_err(|e| io_error("find the folder of", output, e))?;
    if out.is_dir() {
        return Err(usage(format!(
            "-o {text} is a folder: --slurm needs a file name for the merged {what}"
        )));
    }
    script_path("-o", &out)?;
    Ok(out)
}

/// `--slurm N`: at most one task per row (and [`MAX_SLURM_TASKS`]), and no `--shard`.
fn check_tasks(sharded: bool, rows: usize, n: usize) -> CliResult {
    if n == 0 || n > MAX_SLURM_TASKS.min(rows) {
        return Err(usage(format!(
            "--slurm N must be in 1..={} (at most one task per row: the grid has {rows} rows)",
            MAX_SLURM_TASKS.min(rows)
        )));
    }
    if sharded {
        return Err(usage(
            "--slurm and --shard exclude each other (each task gets its shard)",
        ));
    }
    Ok(())
}

/// Write the tasks' inputs into `shards/`: the preset (every --set applied) and the list of
/// shard files the merge job reads. Returns their paths.
fn write_task_inputs(
    preset: &Preset,
    shards: &str,
    ext: &str,
    n: usize,
) -> CliResult<(String, String)> {
    let preset_file = format!("{shards}/preset.toml");
    let list_file = format!("{shards}/shards.list");
    std::fs::create_dir_all(shards).map_err(|e| io_error("create", Path::new(shards), e))?;
    let mut preset_toml = preset.to_toml();
    if !preset_toml.ends_with('\n') {
        preset_toml.push('\n');
    }
    write_atomically(Path::new(&preset_file), preset_toml.as_bytes())?;
    let list: String = (0..n)
        .map(|i| format!("{shards}/shard-{i}.{ext}\n"))
        .collect();
    write_atomically(Path::new(&list_file), list.as_bytes())?;
    Ok((preset_file, list_file))
}

/// The atlas flags every task repeats (grid, direction, format, λ and K).
fn task_flags(args: &AtlasArgs, atlas: &Atlas, ext: &str) -> String {
    let mut flags = format!(
        "--x {} --y {} --direction {} --format {ext}",
        shell_quote(&atlas.grid.x.spec()),
        shell_quote(&atlas.grid.y.spec()),
        atlas.direction
    );
    if args.lyapunov {
        let _ = write!(
            flags,
            " --lyapunov --lyapunov-intervals {}",
            args.lyapunov_intervals
        );
    }
    if args.zero_one {
        flags.push_str(" --zero-one");
    }
    flags
}

/// What one grid's Slurm script runs.
pub(crate) struct SlurmJob<'a> {
    /// The subcommand: "atlas", "basins".
    pub command: &'a str,
    /// What the merge job writes, in messages: "atlas".
    pub what: &'a str,
    /// The grid's rows (at most one task per row).
    pub rows: usize,
    /// Whether `--shard` was given too (refused).
    pub sharded: bool,
    /// `-o`: the merged file.
    pub output: Option<&'a Path>,
    /// The preset the tasks compute with (every --set applied).
    pub preset: &'a Preset,
    /// The comment lines under the script's first, each `# …\n`: the grid and an estimate.
    pub summary: String,
    /// The flags every task repeats, each value quoted by [`shell_quote`].
    pub task_flags: String,
    /// The flags of the merge job after `merge` (empty, or ` --format json`).
    pub merge_flags: String,
    /// The shard files' extension.
    pub ext: &'a str,
}

/// The atlas's [`SlurmJob`] (see the README's Slurm section).
pub fn slurm_script(args: &AtlasArgs, atlas: &Atlas, preset: &Preset, n: usize) -> CliResult {
    let rows = atlas.grid.y.count;
    let ext = atlas_format(args.format).name();
    // The largest task: ⌈rows / n⌉ rows on its one CPU.
    let per_task = CostEstimate::new(
        rows.div_ceil(n.max(1)),
        atlas.grid.x.count,
        atlas.periods_per_cell(),
        1,
    );
    let summary = format!(
        "# Grid: x {x}, y {y} ({cells} cells), direction {direction}; {n} array tasks.\n\
         # Estimate for the largest task: {estimate}.\n",
        x = atlas.grid.x.spec(),
        y = atlas.grid.y.spec(),
        cells = atlas.grid.cells(),
        direction = atlas.direction,
        estimate = per_task.line(),
    );
    script(
        &SlurmJob {
            command: "atlas",
            what: "atlas",
            rows,
            sharded: args.shard.is_some(),
            output: args.output.as_deref(),
            preset,
            summary,
            task_flags: task_flags(args, atlas, ext),
            merge_flags: String::new(),
            ext,
        },
        n,
    )
}

/// The submission script for `n` array tasks of `job` (see the README's Slurm section). The
/// preset and the list of shard files are written beside the output, into `OUT.shards/`, and the
/// script names them: it carries no user text but paths and grid specs, each quoted by
/// [`shell_quote`].
pub(crate) fn script(job: &SlurmJob, n: usize) -> CliResult {
    check_tasks(job.sharded, job.rows, n)?;
    let output = job.output.ok_or_else(|| {
        usage(format!(
            "--slurm needs -o FILE: where the merge job writes the {}",
            job.what
        ))
    })?;
    let out = slurm_output(output, job.what)?;
    let exe = std::env::current_exe()
        .and_then(|p| p.canonicalize())
        .map_err(|e| CliError {
            message: format!("cannot find the rubscope executable: {e}"),
            code: 1,
        })?;
    let exe = script_path("the rubscope executable", &exe)?;
    let out = out.display().to_string();
    let shards = format!("{out}.shards");
    let ext = job.ext;
    let (preset_file, list_file) = write_task_inputs(job.preset, &shards, ext, n)?;
    let mut s = String::new();
    let _ = write!(
        s,
        r#"#!/usr/bin/env bash
# rubscope {command} on Slurm, generated by `rubscope {command} --slurm {n}` (rubscope {version}).
{summary}#
# Run it where you submit jobs (it calls sbatch itself):   bash THIS_FILE
# Extra sbatch options for both jobs (partition, account, time limit), e.g.
#   SBATCH_OPTS="--partition=long --time=04:00:00" bash THIS_FILE
# Task I computes rows I, I+{n}, … into $shards/shard-I.{ext} with the preset $shards/preset.toml
# (written by `--slurm`, with every --set applied); a pre-empted or requeued task resumes where it
# stopped. The merge job starts when every task has succeeded (afterok), reads the shards listed
# in $shards/shards.list and writes $out (atomically), checking that every row is there once.
set -euo pipefail
rubscope={exe_q}
shards={shards_q}
out={out_q}
mkdir -p "$shards"

array=$(sbatch --parsable --array=0-{last} --job-name=rubscope-{command} --cpus-per-task=1 --requeue \
  --chdir="$shards" --output="$shards/slurm-%A_%a.out" ${{SBATCH_OPTS:-}} <<'RUBSCOPE_TASK'
#!/usr/bin/env bash
exec {exe_q} --preset {preset_q} {command} {flags} \
  --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" --threads "${{SLURM_CPUS_PER_TASK:-1}}" \
  -o {shards_q}/shard-"$SLURM_ARRAY_TASK_ID".{ext}
RUBSCOPE_TASK
)
array=${{array%%;*}}

merge=$(sbatch --parsable --dependency=afterok:"$array" --kill-on-invalid-dep=yes \
  --job-name=rubscope-{command}-merge --chdir="$shards" --output="$shards/slurm-merge-%j.out" \
  ${{SBATCH_OPTS:-}} <<'RUBSCOPE_MERGE'
#!/usr/bin/env bash
exec {exe_q} {command} merge{merge_flags} --list {list_q} -o {out_q}
RUBSCOPE_MERGE
)
merge=${{merge%%;*}}
printf 'submitted array job %s ({n} tasks) and merge job %s (runs after all succeed): %s\n' \
  "$array" "$merge" "$out"
printf '%s %s\n' "$array" "$merge" >"$shards/jobs"
"#,
        command = job.command,
        version = env!("CARGO_PKG_VERSION"),
        summary = job.summary,
        flags = job.task_flags,
        merge_flags = job.merge_flags,
        exe_q = shell_quote(&exe),
        out_q = shell_quote(&out),
        shards_q = shell_quote(&shards),
        last = n - 1,
        preset_q = shell_quote(&preset_file),
        list_q = shell_quote(&list_file),
    );
    print(&s)
}
