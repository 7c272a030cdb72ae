//! `rubscope atlas merge FILES -o OUT`: the shard files of one atlas merged into one file (every
//! row exactly once), by [`rubscope::io::atlas::merge`].

use std::path::{Path, PathBuf};

use super::{MAX_SLURM_TASKS, file_error, io_error, usage};
use crate::cli::CliResult;

/// The list file of `atlas merge --list`: one shard path a line.
const MAX_LIST_BYTES: u64 = (MAX_SLURM_TASKS as u64) * 4097;

/// The shard files named in `atlas merge --list FILE`: one path a line, blank lines skipped,
/// relative paths taken from FILE's folder.
pub fn read_list(list: &Path) -> CliResult<Vec<PathBuf>> {
    let text = rubscope::preset::read_regular_file(list, MAX_LIST_BYTES)
        .map_err(|e| io_error("read the list", list, e))?;
    let dir = list.parent().unwrap_or(Path::new(""));
    let files: Vec<PathBuf> = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| dir.join(l))
        .collect();
    if files.is_empty() {
        return Err(usage(format!(
            "--list {}: the list names no shard file",
            list.display()
        )));
    }
    Ok(files)
}

/// `atlas merge FILES -o OUT`.
pub fn merge(files: &[PathBuf], output: &Path) -> CliResult {
    // Writing over a shard or its sidecar would lose the rows it holds if anything failed; the
    // merged file's own sidecar must not land on one either.
    if let Some(written) = rubscope::io::atlas::merge_would_overwrite(files, output) {
        return Err(usage(format!(
            "-o {}: it would overwrite {}, a shard being merged or its sidecar",
            output.display(),
            written.display()
        )));
    }
    rubscope::io::atlas::merge(files, output).map_err(file_error)
}
