//! `rubscope atlas --bench`: cells per second on one thread, then on all cores, of one atlas,
//! measured by [`rubscope::bench::atlas`] and printed.

use rubscope::analysis::atlas::Atlas;
use rubscope::bench::atlas::AtlasBench;
use rubscope::preset::Preset;

use super::{AtlasArgs, build_atlas, file_error, print, thread_count};
use crate::cli::CliResult;

/// `atlas --bench`: cells per second on one thread, then on all cores, of one atlas. CPU time is
/// reported too: on a loaded machine wall-clock speed-ups say little, CPU seconds per cell do.
pub fn bench(args: &AtlasArgs, preset: &Preset) -> CliResult {
    let atlas = build_atlas(args, preset, true)?;
    let threads = thread_count(args.threads);
    crate::cli::say(&format!(
        "rubscope: atlas bench {} × {} on 1 thread, then on {threads}",
        atlas.grid.x.spec(),
        atlas.grid.y.spec()
    ));
    let b = timings(&atlas, threads)?;
    let mut text = crate::cli::bench::atlas_lines(&b).join("\n");
    text.push('\n');
    print(&text)
}

/// Time `atlas` on one thread, then on `threads` ([`rubscope::bench::atlas::timings`]).
pub fn timings(atlas: &Atlas, threads: usize) -> CliResult<AtlasBench> {
    rubscope::bench::atlas::timings(atlas, threads).map_err(file_error)
}
