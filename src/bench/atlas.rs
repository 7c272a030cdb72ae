//! The atlas benchmark: one chaos atlas computed on one thread, then on all, with wall and CPU
//! seconds (on a loaded machine wall-clock speed-ups say little, CPU seconds per cell do).

use std::time::Instant;

use crate::analysis::atlas::{Atlas, AtlasGrid, Axis};
use crate::analysis::sweep::Direction;
use crate::preset::Preset;
use crate::simulate::CancelToken;

/// The atlas benchmark: one atlas computed on one thread, then on `threads`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct AtlasBench {
    /// The grid, as `NAME=FROM:TO:COUNT` × `NAME=FROM:TO:COUNT`.
    pub grid: String,
    pub cells: usize,
    pub one_thread_s: f64,
    pub one_thread_cpu_s: f64,
    /// Cells per second on one thread: the rate per core.
    pub cells_per_s_per_core: f64,
    pub threads: usize,
    pub threads_s: f64,
    pub threads_cpu_s: f64,
    /// one_thread_s / threads_s.
    pub speedup: f64,
    /// Cores the machine reports.
    pub cores: usize,
}

/// CPU seconds used by this process so far (all threads).
pub fn cpu_seconds() -> f64 {
    // SAFETY: getrusage only writes the struct it is given.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) } != 0 {
        return f64::NAN;
    }
    let t = |v: libc::timeval| v.tv_sec as f64 + v.tv_usec as f64 * 1e-6;
    t(u.ru_utime) + t(u.ru_stime)
}

/// Time `atlas` on one thread, then on `threads` (every row, nothing written).
pub fn timings(atlas: &Atlas, threads: usize) -> Result<AtlasBench, String> {
    let rows: Vec<usize> = (0..atlas.grid.y.count).collect();
    let time = |threads: usize| -> Result<(f64, f64), String> {
        let (t, cpu) = (Instant::now(), cpu_seconds());
        atlas
            .run_rows(&rows, threads, &CancelToken::new(), &|_| {})
            .map_err(|e| e.to_string())?;
        Ok((t.elapsed().as_secs_f64(), cpu_seconds() - cpu))
    };
    let (one, one_cpu) = time(1)?;
    let (many, many_cpu) = time(threads)?;
    let cells = atlas.grid.cells();
    Ok(AtlasBench {
        grid: format!(
            "{} × {}, direction {}",
            atlas.grid.x.spec(),
            atlas.grid.y.spec(),
            atlas.direction
        ),
        cells,
        one_thread_s: one,
        one_thread_cpu_s: one_cpu,
        cells_per_s_per_core: cells as f64 / one,
        threads,
        threads_s: many,
        threads_cpu_s: many_cpu,
        speedup: one / many,
        cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
    })
}

/// The atlas of `rubscope bench --atlas`: the paper's ω 2:6.5:91 × μ 0:0.4:21 upward, with
/// `preset`'s other parameters and transient settings. An error says why it is not a valid
/// atlas (a usage error on the command line).
pub fn bench_atlas(preset: &Preset) -> Result<Atlas, String> {
    let grid = AtlasGrid {
        x: Axis::parse("--x", "omega=2:6.5:91")?,
        y: Axis::parse("--y", "mu=0:0.4:21")?,
    };
    let atlas = Atlas::of_preset(preset, grid, Direction::Up, None, false);
    atlas.validate()?;
    Ok(atlas)
}
