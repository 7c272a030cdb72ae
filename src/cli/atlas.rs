//! `rubscope atlas`: the chaos atlas over two parameters, resumable, shardable, on Slurm.
//!
//! The output file is also the progress log. Rows are appended as they finish (each row one
//! `write` of whole lines, flushed), in whatever order the threads finish them; a sidecar
//! `FILE.meta.json` records the preset, the grid, the settings, the rubscope version, the shard and
//! the rows done. A rerun of the same command reads the file back, drops a half-written last row
//! (a killed run can leave one), skips the rows that are complete and computes the rest. When the
//! shard's last row is in, the file is rewritten in row order (beside it, then renamed), so a
//! finished file does not depend on the thread count or on interruptions, and `atlas merge` of
//! the shards of one grid gives the same bytes as one unsharded run.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::io::{BufRead, BufReader, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Args, Subcommand};
use serde_json::{Value, json};

use rubscope::analysis::atlas::{
    Atlas, AtlasGrid, AtlasRow, Axis, CSV_HEADER, CellClass, shard_rows,
};
use rubscope::analysis::lyapunov::LyapunovSettings;
use rubscope::analysis::sweep::Direction;
use rubscope::preset::Preset;
use rubscope::simulate::CancelToken;

use super::{
    CliError, CliResult, DirectionArg, Format, Output, OutputArgs, PresetArgs, Progress,
    load_preset, preset_json,
};

/// At most this many Slurm array tasks.
pub const MAX_SLURM_TASKS: usize = 10_000;

/// The largest grid `rubscope atlas` accepts, in cells (--x COUNT × --y COUNT): with the
/// paper's 500 periods a cell, 5·10¹⁰ forcing periods, about a CPU month at
/// [`PERIODS_PER_CORE_SECOND`].
pub const MAX_CELLS: usize = 100_000_000;

/// Forcing periods one core integrates per second, for the cost estimate: `rubscope bench`
/// measured 20 053 periods/s per core at rtol 1e-8 over the paper's sweep on the two-core
/// development machine (while it was loaded by other builds, so on the low side). Cells whose
/// transient settles early cost less than [`Atlas::periods_per_cell`] says (the paper's ω × μ
/// atlas ran at 95 cells per CPU second, 2.4 times the estimate's 40), cells with λ about the
/// same per period (at λ's tighter tolerance, 16 000 periods/s were measured): the estimate is
/// an upper bound, within a factor of about 2.5.
pub const PERIODS_PER_CORE_SECOND: f64 = 20_000.0;

/// Above this estimated wall time (seconds) the atlas says what it is about to cost.
pub const ANNOUNCE_ABOVE_S: f64 = 60.0;

/// What an atlas run is estimated to cost, at most.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CostEstimate {
    pub cells: usize,
    /// Threads that work at once: the threads asked for, at most one per row.
    pub threads: usize,
    pub periods_per_cell: usize,
    /// cells · periods_per_cell / [`PERIODS_PER_CORE_SECOND`].
    pub cpu_s: f64,
    /// cpu_s / threads (rows are independent and shared out one at a time).
    pub wall_s: f64,
}

impl CostEstimate {
    /// `rows` rows of `columns` cells, `periods_per_cell` periods each, on `threads` threads.
    pub fn new(rows: usize, columns: usize, periods_per_cell: usize, threads: usize) -> Self {
        let cells = rows * columns;
        let threads = threads.min(rows).max(1);
        let cpu_s = cells as f64 * periods_per_cell as f64 / PERIODS_PER_CORE_SECOND;
        CostEstimate {
            cells,
            threads,
            periods_per_cell,
            cpu_s,
            wall_s: cpu_s / threads as f64,
        }
    }

    /// One line: "1000000 cells on 2 threads, up to 500 periods a cell: at most about 6.9 h CPU,
    /// 3.5 h wall (at 20000 periods/s per core)".
    pub fn line(&self) -> String {
        format!(
            "{} cells on {} thread{}, up to {} periods a cell: at most about {} CPU, {} wall \
             (at {} periods/s per core)",
            self.cells,
            self.threads,
            if self.threads == 1 { "" } else { "s" },
            self.periods_per_cell,
            duration(self.cpu_s),
            duration(self.wall_s),
            PERIODS_PER_CORE_SECOND
        )
    }
}

/// A duration in the unit that reads best: "45 s", "12 min", "3.5 h", "41 days".
pub fn duration(seconds: f64) -> String {
    if seconds < 90.0 {
        format!("{seconds:.0} s")
    } else if seconds < 90.0 * 60.0 {
        format!("{:.0} min", seconds / 60.0)
    } else if seconds < 48.0 * 3600.0 {
        format!("{:.1} h", seconds / 3600.0)
    } else {
        format!("{:.0} days", seconds / 86_400.0)
    }
}

/// The threads `--threads N` means (0: all cores).
fn thread_count(threads: usize) -> usize {
    if threads == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        threads
    }
}

#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true, allow_negative_numbers = true)]
pub struct AtlasArgs {
    #[command(flatten)]
    pub preset: PresetArgs,
    #[command(subcommand)]
    pub action: Option<AtlasAction>,
    /// The x axis: a model parameter and its grid, continued along each row (usually omega).
    #[arg(long, value_name = "NAME=FROM:TO:COUNT")]
    pub x: Option<String>,
    /// The y axis: one row per value.
    #[arg(long, value_name = "NAME=FROM:TO:COUNT")]
    pub y: Option<String>,
    /// The direction of each row's continuation in x: up or down.
    #[arg(long, value_name = "up|down", default_value = "up", value_parser = super::one_direction)]
    pub direction: DirectionArg,
    /// Also estimate the largest Lyapunov exponent in every cell (column lambda; costly).
    #[arg(long)]
    pub lyapunov: bool,
    /// Forcing periods averaged for λ (with --lyapunov; fewer are faster and noisier).
    #[arg(long, default_value_t = 1000, value_name = "N")]
    pub lyapunov_intervals: usize,
    /// Also compute K of the 0-1 test in every cell (column k; costly).
    #[arg(long)]
    pub zero_one: bool,
    /// csv (columns x,y,class,period,r_min,r_max,lambda,k) or json (one JSON object per row).
    #[arg(long, value_enum, default_value_t = Format::Csv)]
    pub format: Format,
    /// The atlas file (also the progress log: a rerun resumes it). Sidecar: FILE.meta.json.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Compute only shard I of N (rows I, I+N, I+2N, …; 0 ≤ I < N); merge with `atlas merge`.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Print a Slurm submission script for this exact atlas: an array of N shard tasks and a
    /// merge job that runs when all have succeeded. -o names the merged result.
    #[arg(long, value_name = "N")]
    pub slurm: Option<usize>,
    /// Measure cells per second on one thread and the speed-up on all cores (default grid: the
    /// paper's ω 2:6.5:91 × μ 0:0.4:21); writes no file.
    #[arg(long)]
    pub bench: bool,
}

#[derive(Debug, Subcommand)]
pub enum AtlasAction {
    /// Merge the shard files of one atlas into one file (every row exactly once).
    #[command(mut_arg("preset", |a| a.hide(true)), mut_arg("sets", |a| a.hide(true)))]
    Merge {
        /// The shard files (each with its FILE.meta.json).
        #[arg(required_unless_present = "list")]
        files: Vec<PathBuf>,
        /// Also merge the shard files listed in FILE, one path a line (relative paths from
        /// FILE's folder): what the Slurm script's merge job reads, as thousands of long paths
        /// would not fit on one command line.
        #[arg(long, value_name = "FILE")]
        list: Option<PathBuf>,
        /// The merged atlas (written beside and renamed; sidecar FILE.meta.json).
        #[arg(short, long, value_name = "FILE")]
        output: PathBuf,
        // Refused (hidden): the shards' sidecars record the preset.
        #[command(flatten)]
        preset: PresetArgs,
    },
    /// Print an atlas file (finished or still running) as a map of letters, one per cell.
    #[command(mut_arg("preset", |a| a.hide(true)), mut_arg("sets", |a| a.hide(true)))]
    Show {
        /// The atlas file (with its FILE.meta.json).
        file: PathBuf,
        /// Width in terminal columns.
        #[arg(long, default_value_t = 100)]
        width: u16,
        /// Height in terminal rows.
        #[arg(long, default_value_t = 30)]
        height: u16,
        // Refused (hidden): the sidecar records the preset.
        #[command(flatten)]
        preset: PresetArgs,
    },
}

fn usage(message: impl Into<String>) -> CliError {
    CliError {
        message: message.into(),
        code: 2,
    }
}

fn io_error(what: &str, path: &Path, e: std::io::Error) -> CliError {
    CliError {
        message: format!("cannot {what} {}: {e}", path.display()),
        code: 1,
    }
}

/// `FILE.meta.json`.
pub fn sidecar_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".meta.json");
    PathBuf::from(s)
}

/// Write `bytes` to the regular file `path` atomically ([`rubscope::io::write_regular`]).
fn write_atomically(path: &Path, bytes: &[u8]) -> CliResult {
    rubscope::io::write_regular(path, bytes).map_err(|e| io_error("write", path, e))
}

/// `I/N` with 0 ≤ I < N.
fn parse_shard(spec: &str) -> CliResult<(usize, usize)> {
    let bad = || usage(format!("--shard must be I/N with 0 ≤ I < N (got `{spec}`)"));
    let (i, n) = spec.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || i >= n {
        return Err(usage(format!(
            "--shard {spec}: the index must be in 0..{n} (0 ≤ I < N)"
        )));
    }
    Ok((i, n))
}

/// The atlas the arguments describe.
fn build_atlas(args: &AtlasArgs, preset: &Preset, default_grid: bool) -> CliResult<Atlas> {
    let axis = |flag: &str, spec: &Option<String>, default: &str| match (spec, default_grid) {
        (Some(s), _) => Axis::parse(flag, s).map_err(usage),
        (None, true) => Axis::parse(flag, default).map_err(usage),
        (None, false) => Err(usage(format!(
            "atlas needs {flag} NAME=FROM:TO:COUNT (e.g. --x omega=2:6.5:181 --y mu=0:0.4:41)"
        ))),
    };
    let grid = AtlasGrid {
        x: axis("--x", &args.x, "omega=2:6.5:91")?,
        y: axis("--y", &args.y, "mu=0:0.4:21")?,
    };
    check_grid(&grid).map_err(usage)?;
    let direction = match args.direction {
        DirectionArg::Up => Direction::Up,
        DirectionArg::Down => Direction::Down,
        DirectionArg::Both => {
            return Err(usage(
                "--direction must be up or down for an atlas (each row is one continuation)",
            ));
        }
    };
    if !(1..=10_000_000).contains(&args.lyapunov_intervals) {
        return Err(usage(format!(
            "--lyapunov-intervals must be in 1..=10000000 (got {})",
            args.lyapunov_intervals
        )));
    }
    let lyapunov = args.lyapunov.then_some(LyapunovSettings {
        intervals: args.lyapunov_intervals,
        ..LyapunovSettings::default()
    });
    let atlas = Atlas::of_preset(preset, grid, direction, lyapunov, args.zero_one);
    atlas.validate().map_err(usage)?;
    Ok(atlas)
}

fn format_name(format: Format) -> &'static str {
    match format {
        Format::Csv => "csv",
        Format::Json => "json",
    }
}

/// What makes two atlas files the same atlas (and, with the shard, the same command).
fn identity(
    atlas: &Atlas,
    preset: &Preset,
    format: Format,
    shard: Option<(usize, usize)>,
) -> Value {
    // The atlas integrates every period whatever `sweep.recording` says: the key is left out, so
    // shards and sidecars that differ only there (or predate it) are the same atlas.
    let mut preset_value = preset_json(preset, None);
    if let Some(sweep) = preset_value.get_mut("sweep").and_then(Value::as_object_mut) {
        sweep.remove("recording");
    }
    let v = json!({
        "rubscope": "atlas",
        "version": env!("CARGO_PKG_VERSION"),
        "preset": preset_value,
        "grid": atlas.grid,
        "direction": atlas.direction.to_string(),
        "lyapunov": atlas.lyapunov.map(|l| json!({
            "transient_periods": atlas.analysis_transient,
            "intervals": l.intervals,
            "transient_intervals": l.transient_intervals,
            "separation": l.separation,
        })),
        "zero_one": atlas.zero_one.is_some(),
        "format": format_name(format),
        "shard": shard.map(|(i, n)| json!({"index": i, "count": n})),
    });
    // Through text and back, so that it compares equal to a sidecar read from disk whatever the
    // float parser does.
    serde_json::from_str(&v.to_string()).unwrap_or(v)
}

/// The sidecar's fields without the progress (rows done) and, for merging, without the shard.
fn comparable(sidecar: &Value, with_shard: bool) -> Value {
    let mut v = sidecar.clone();
    if let Some(m) = v.as_object_mut() {
        m.remove("rows_done");
        m.remove("rows_total");
        m.remove("complete");
        if !with_shard {
            m.remove("shard");
        }
    }
    v
}

/// The sidecar: the identity, the rows done, and `complete` = `verified` and every row done.
/// Only a file read back and checked (every row once) is `verified`: a sidecar written while
/// rows are still being appended never says complete.
fn sidecar_value(identity: &Value, done: &[usize], total: usize, verified: bool) -> Value {
    let mut v = identity.clone();
    if let Some(m) = v.as_object_mut() {
        let mut done = done.to_vec();
        done.sort_unstable();
        m.insert("rows_total".into(), json!(total));
        m.insert("complete".into(), json!(verified && done.len() == total));
        m.insert("rows_done".into(), json!(done));
    }
    v
}

/// The largest sidecar read: the preset, the grid and up to 10⁵ row indices (`rows_done`) take
/// well under a megabyte.
const MAX_SIDECAR_BYTES: u64 = 4 << 20;

/// The sidecar of the atlas file `path`, read as any input: a regular file of at most
/// [`MAX_SIDECAR_BYTES`] (a FIFO or a device is refused, never waited on), holding a JSON object.
fn read_sidecar(path: &Path) -> CliResult<Value> {
    let side = sidecar_path(path);
    let text = rubscope::preset::read_regular_file(&side, MAX_SIDECAR_BYTES).map_err(|e| {
        CliError {
            message: format!(
                "{}: cannot read its sidecar {}: {e} (not an atlas file, or the sidecar was removed)",
                path.display(),
                side.display()
            ),
            code: 1,
        }
    })?;
    serde_json::from_str::<Value>(&text)
        .map_err(|e| e.to_string())
        .and_then(|v| {
            if v.is_object() {
                Ok(v)
            } else {
                Err("not a JSON object".into())
            }
        })
        .map_err(|e| CliError {
            message: format!("{}: not an atlas sidecar: {e}", side.display()),
            code: 1,
        })
}

/// The rules every atlas grid meets, from the command line or from a sidecar: each axis valid
/// ([`AtlasGrid::validate`]: a known parameter, 1..=10⁵ values over an admissible range), at most
/// [`MAX_CELLS`] cells, and every value distinct as the text the file records (two values that
/// print the same would make two rows with one y).
fn check_grid(grid: &AtlasGrid) -> Result<(), String> {
    grid.validate()?;
    if grid.cells() > MAX_CELLS {
        return Err(format!(
            "--x/--y: the grid has {} × {} = {} cells, above the cap of {MAX_CELLS} (10⁸); \
             use fewer points on --x or --y",
            grid.x.count,
            grid.y.count,
            grid.cells()
        ));
    }
    for (flag, axis) in [("--x", &grid.x), ("--y", &grid.y)] {
        let mut seen = std::collections::HashSet::with_capacity(axis.count);
        for i in 0..axis.count {
            let v = axis.value_at(i);
            if !seen.insert(v.to_string()) {
                return Err(format!(
                    "{flag} {}: two of its values are both written {v} (the range is too narrow \
                     for {} values at f64 precision); use fewer values or a wider range",
                    axis.spec(),
                    axis.count
                ));
            }
        }
    }
    Ok(())
}

/// The grid and format recorded in a sidecar, checked as a new run's grid is ([`check_grid`]).
fn sidecar_grid(path: &Path, sidecar: &Value) -> CliResult<(AtlasGrid, Format)> {
    let invalid = |e: String| CliError {
        message: format!("{}: the sidecar has no valid grid: {e}", path.display()),
        code: 1,
    };
    let grid: AtlasGrid =
        serde_json::from_value(sidecar["grid"].clone()).map_err(|e| invalid(e.to_string()))?;
    check_grid(&grid).map_err(invalid)?;
    let format = match sidecar["format"].as_str() {
        Some("csv") => Format::Csv,
        Some("json") => Format::Json,
        _ => {
            return Err(CliError {
                message: format!("{}: the sidecar names no format", path.display()),
                code: 1,
            });
        }
    };
    Ok((grid, format))
}

/// Where each complete row of an atlas file lies.
struct Scan {
    /// (row index, byte offset, byte length) of every complete row, in file order.
    rows: Vec<(usize, u64, u64)>,
    /// Bytes up to the end of the last complete row (the rest is a half-written row).
    valid_len: u64,
    /// The file's length.
    len: u64,
    /// Whether the CSV header is complete.
    has_header: bool,
}

/// Read an atlas file back: every complete row, checked against the grid; a half-written last
/// row (no final newline, or fewer lines than the grid has x values) is left out. Anything else
/// that is not a row of this grid is an error naming the line.
///
/// The file is read as any input: a regular file (a FIFO or a device is refused, not waited on),
/// read up to the length it had when opened, line by line with each line bounded by the longest a
/// row of this grid can have; every field of every cell is checked ([`check_cell`]).
fn scan(path: &Path, grid: &AtlasGrid, format: Format) -> CliResult<Scan> {
    let file = rubscope::preset::open_regular_file(path, u64::MAX)
        .map_err(|e| io_error("read", path, e))?;
    let len = file
        .metadata()
        .map_err(|e| io_error("read", path, e))?
        .len();
    let max_line = match format {
        Format::Csv => MAX_CSV_LINE,
        Format::Json => MAX_JSON_CELL * grid.x.count as u64 + MAX_CSV_LINE,
    };
    let mut reader = BufReader::new(file.take(len));
    let nx = grid.x.count;
    let xs: Vec<String> = (0..nx).map(|i| grid.x.value_at(i).to_string()).collect();
    let ys: HashMap<String, usize> = (0..grid.y.count)
        .map(|j| (grid.y.value_at(j).to_string(), j))
        .collect();
    let mut scan = Scan {
        rows: Vec::new(),
        valid_len: 0,
        len,
        has_header: format == Format::Json,
    };
    let mut seen = vec![false; grid.y.count];
    let mut line = Vec::new();
    let mut offset = 0u64;
    let mut line_no = 0usize;
    // CSV: the row being read (index, start offset, lines so far).
    let mut block: Option<(usize, u64, usize)> = None;
    let foreign = |line_no: usize, why: &str| CliError {
        message: format!(
            "{}:{line_no}: not a row of this atlas ({why}); is it the output of another grid?",
            path.display()
        ),
        code: 1,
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
        let start = offset;
        offset += n;
        if !scan.has_header {
            if text != CSV_HEADER {
                return Err(foreign(line_no, "the header is not the atlas's"));
            }
            scan.has_header = true;
            scan.valid_len = offset;
            continue;
        }
        let mut finish = |j: usize, from: u64, to: u64, scan: &mut Scan| -> CliResult {
            if std::mem::replace(&mut seen[j], true) {
                return Err(CliError {
                    message: format!(
                        "{}:{line_no}: row y = {} appears twice",
                        path.display(),
                        grid.y.value_at(j)
                    ),
                    code: 1,
                });
            }
            scan.rows.push((j, from, to - from));
            scan.valid_len = to;
            Ok(())
        };
        match format {
            Format::Csv => {
                let fields: Vec<&str> = text.split(',').collect();
                if fields.len() != 8 {
                    return Err(foreign(line_no, "not 8 columns"));
                }
                let &j = ys
                    .get(fields[1])
                    .ok_or_else(|| foreign(line_no, "y is not on the grid"))?;
                let (bj, bstart, k) = match block {
                    Some((bj, bstart, k)) => (bj, bstart, k),
                    None => (j, start, 0),
                };
                if bj != j {
                    return Err(foreign(line_no, "a row is interrupted by another"));
                }
                if fields[0] != xs[k] {
                    return Err(foreign(line_no, "x is not the grid's next value"));
                }
                let number = |f: &str| match f {
                    "" => Ok(None),
                    f => f.parse::<f64>().map(Some).map_err(|_| ()),
                };
                let period = match fields[3] {
                    "" => Ok(None),
                    f => f.parse::<u64>().map(Some).map_err(|_| ()),
                };
                check_cell(
                    fields[2],
                    period,
                    [fields[4], fields[5], fields[6], fields[7]].map(number),
                )
                .map_err(|why| foreign(line_no, &why))?;
                if k + 1 == nx {
                    block = None;
                    finish(j, bstart, offset, &mut scan)?;
                } else {
                    block = Some((j, bstart, k + 1));
                }
            }
            Format::Json => {
                let v: Value =
                    serde_json::from_str(text).map_err(|_| foreign(line_no, "not JSON"))?;
                let j = v["row"]
                    .as_u64()
                    .map(|j| j as usize)
                    .filter(|&j| j < grid.y.count)
                    .ok_or_else(|| foreign(line_no, "no row index on the grid"))?;
                // serde_json's float parser may be off by an ulp: compare within rounding.
                let y = grid.y.value_at(j);
                if v["y"]
                    .as_f64()
                    .is_none_or(|v| (v - y).abs() > 1e-12 * y.abs().max(1.0))
                    || v["cells"].as_array().map(Vec::len) != Some(nx)
                {
                    return Err(foreign(line_no, "y or the number of cells differ"));
                }
                let number = |v: &Value| match v {
                    Value::Null => Ok(None),
                    v => v.as_f64().map(Some).ok_or(()),
                };
                for (i, c) in v["cells"].as_array().into_iter().flatten().enumerate() {
                    let x = grid.x.value_at(i);
                    if c["x"]
                        .as_f64()
                        .is_none_or(|v| (v - x).abs() > 1e-12 * x.abs().max(1.0))
                    {
                        return Err(foreign(line_no, "x is not the grid's next value"));
                    }
                    let period = match &c["period"] {
                        Value::Null => Ok(None),
                        p => p.as_u64().map(Some).ok_or(()),
                    };
                    check_cell(
                        c["class"].as_str().unwrap_or(""),
                        period,
                        ["r_min", "r_max", "lambda", "k"].map(|key| number(&c[key])),
                    )
                    .map_err(|why| foreign(line_no, &why))?;
                }
                finish(j, start, offset, &mut scan)?;
            }
        }
    }
    Ok(scan)
}

/// The longest CSV line of an atlas file: x, y, class, period and four numbers in Rust's
/// shortest round-trip form take under 200 bytes.
const MAX_CSV_LINE: u64 = 1024;

/// The most one cell adds to a JSON row line, with its `failure` message.
const MAX_JSON_CELL: u64 = 4096;

/// Check one cell read back from an atlas file: `class` a known class name with a period k in
/// 1..=16 exactly when periodic ([`CellClass::from_name`]); `numbers` = [r_min, r_max, λ, K],
/// each absent (`None`) or finite, with r_min ≤ r_max. `Err(())` marks a field that is not a
/// number at all. Returns why the cell is not one the atlas writes.
fn check_cell(
    class: &str,
    period: Result<Option<u64>, ()>,
    numbers: [Result<Option<f64>, ()>; 4],
) -> Result<(), String> {
    let period = period.map_err(|()| "the period is not a whole number".to_string())?;
    let period = period
        .map(|k| usize::try_from(k).map_err(|_| "the period is too large".to_string()))
        .transpose()?;
    if CellClass::from_name(class, period).is_none() {
        return Err(format!(
            "a cell of no known class and period ({}, {})",
            super::printable(class),
            period.map_or("none".into(), |k| k.to_string())
        ));
    }
    let mut values = [None; 4];
    for (i, (name, v)) in ["r_min", "r_max", "lambda", "k"]
        .iter()
        .zip(numbers)
        .enumerate()
    {
        match v {
            Ok(Some(v)) if !v.is_finite() => return Err(format!("{name} is not finite")),
            Ok(v) => values[i] = v,
            Err(()) => return Err(format!("{name} is not a number")),
        }
    }
    if let [Some(lo), Some(hi), _, _] = values
        && lo > hi
    {
        return Err("r_min is above r_max".into());
    }
    Ok(())
}

/// Rewrite an atlas file with its rows in row order (header first), beside it, then renamed.
fn write_in_row_order(
    sources: &[(&Path, &Scan)],
    out: &Path,
    format: Format,
    total_rows: usize,
) -> CliResult {
    // Which source holds each row; the caller has checked there is exactly one.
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
        let mut w = rubscope::io::AtomicFile::create(out)?;
        if format == Format::Csv {
            writeln!(w, "{CSV_HEADER}")?;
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

/// Write the rows of `atlas` held in memory (the explorer's export) as `rubscope atlas` writes
/// its CSV file: the header, the rows in row order, and the sidecar `FILE.meta.json` recording
/// the preset, the grid, the settings and the rows done (`complete` false when rows are
/// missing). Both are written beside and renamed. The rows must be rows of `atlas`'s grid.
pub fn write_csv_with_sidecar(
    path: &Path,
    atlas: &Atlas,
    preset: &Preset,
    rows: &[&AtlasRow],
) -> CliResult {
    let mut rows = rows.to_vec();
    rows.sort_by_key(|r| r.index);
    let mut text = format!("{CSV_HEADER}\n");
    for row in &rows {
        text.push_str(&row.to_csv());
    }
    let done: Vec<usize> = rows.iter().map(|r| r.index).collect();
    let id = identity(atlas, preset, Format::Csv, None);
    write_atomically(
        &sidecar_path(path),
        sidecar_value(&id, &done, atlas.grid.y.count, true)
            .to_string()
            .as_bytes(),
    )?;
    write_atomically(path, text.as_bytes())
}

/// Run the `atlas` command.
/// Most threads `--threads` may ask for: more than any node's cores, and few enough that a typo
/// (100000) cannot exhaust the machine's threads before the first row.
pub const MAX_THREADS: usize = 1024;

pub fn run(args: &AtlasArgs, preset_args: &PresetArgs) -> CliResult {
    match &args.action {
        Some(AtlasAction::Merge {
            files,
            list,
            output,
            ..
        }) => {
            let mut files = files.clone();
            if let Some(list) = list {
                files.extend(read_list(list)?);
            }
            return merge(&files, output);
        }
        Some(AtlasAction::Show {
            file,
            width,
            height,
            ..
        }) => return show(file, *width, *height),
        None => {}
    }
    if args.threads > MAX_THREADS {
        return Err(usage(format!(
            "--threads must be in 0..={MAX_THREADS} (0: all cores; got {})",
            args.threads
        )));
    }
    let (preset, _) = load_preset(preset_args)?;
    if args.bench {
        return bench(args, &preset);
    }
    let atlas = build_atlas(args, &preset, false)?;
    if let Some(n) = args.slurm {
        return slurm_script(args, &atlas, &preset, n);
    }
    let output = args.output.as_deref().ok_or_else(|| {
        usage("atlas needs -o FILE (rows are written there as they finish, so a rerun resumes)")
    })?;
    let shard = args.shard.as_deref().map(parse_shard).transpose()?;
    let (index, count) = shard.unwrap_or((0, 1));
    let rows = shard_rows(atlas.grid.y.count, index, count);
    let id = identity(&atlas, &preset, args.format, shard);
    let side = sidecar_path(output);

    // Held until the run ends: a second run on the same -o (a rerun script, a requeued task) is
    // refused instead of appending the same rows.
    let mut file = lock_output(output)?;
    // Resume: the rows already in the file (dropping a half-written last one).
    let mut done: Vec<usize> = Vec::new();
    let mut resumed_from = 0;
    let fresh = file
        .metadata()
        .map_err(|e| io_error("read", output, e))?
        .len()
        == 0
        && !side.exists();
    if !fresh {
        let recorded = read_sidecar(output)?;
        if comparable(&recorded, true) != comparable(&id, true) {
            return Err(CliError {
                message: format!(
                    "{} holds another atlas (its grid, preset, settings, shard or version differ, see {}); remove it or choose another -o",
                    output.display(),
                    side.display()
                ),
                code: 1,
            });
        }
        let scan = scan(output, &atlas.grid, args.format)?;
        if let Some(&(j, _, _)) = scan.rows.iter().find(|(j, _, _)| j % count != index) {
            return Err(CliError {
                message: format!(
                    "{}: row {j} does not belong to shard {index}/{count}",
                    output.display()
                ),
                code: 1,
            });
        }
        if scan.valid_len < scan.len || !scan.has_header {
            file.set_len(scan.valid_len)
                .map_err(|e| io_error("truncate", output, e))?;
            if scan.len > scan.valid_len {
                super::say(&format!(
                    "rubscope: dropped a half-written row at the end of {} ({} bytes)",
                    super::printable(&output.display().to_string()),
                    scan.len - scan.valid_len
                ));
            }
        }
        if !scan.has_header {
            writeln!(file, "{CSV_HEADER}").map_err(|e| io_error("write", output, e))?;
        }
        done = scan.rows.iter().map(|r| r.0).collect();
        resumed_from = done.len();
    } else {
        // The sidecar first: a file without one is never taken for this atlas's.
        write_atomically(
            &side,
            sidecar_value(&id, &[], rows.len(), false)
                .to_string()
                .as_bytes(),
        )?;
        if args.format == Format::Csv {
            writeln!(file, "{CSV_HEADER}").map_err(|e| io_error("write", output, e))?;
        }
    }
    let is_done = {
        let mut v = vec![false; atlas.grid.y.count];
        for &j in &done {
            v[j] = true;
        }
        v
    };
    let todo: Vec<usize> = rows.iter().copied().filter(|&j| !is_done[j]).collect();
    // A run of more than a minute says first what it will cost (this shard's missing rows).
    let cost = CostEstimate::new(
        todo.len(),
        atlas.grid.x.count,
        atlas.periods_per_cell(),
        thread_count(args.threads),
    );
    if cost.wall_s > ANNOUNCE_ABOVE_S {
        let share = match shard {
            Some((i, n)) => format!("shard {i}/{n}: "),
            None => String::new(),
        };
        let resumed = if done.is_empty() {
            String::new()
        } else {
            format!(" ({} rows already done)", done.len())
        };
        super::say(&format!("rubscope: atlas {share}{}{resumed}", cost.line()));
    }

    let progress = Progress::new();
    let started = Instant::now();
    let cancel = CancelToken::new();
    let (tx, rx) = std::sync::mpsc::sync_channel::<AtlasRow>(4);
    let total = rows.len();
    let outcome = std::thread::scope(|scope| {
        // The one writer: appends each finished row whole, then records it in the sidecar.
        let writer = scope.spawn(|| -> CliResult {
            let mut failures = 0usize;
            let mut last_sidecar = Instant::now();
            for row in rx {
                let text = match args.format {
                    Format::Csv => row.to_csv(),
                    Format::Json => row.to_json_line(),
                };
                file.write_all(text.as_bytes())
                    .and_then(|_| file.flush())
                    .map_err(|e| {
                        cancel.cancel();
                        io_error("write", output, e)
                    })?;
                done.push(row.index);
                // The file is the record of what is done; the sidecar follows it at most once
                // a second (rewriting it per row would cost O(rows²) on tall grids).
                if last_sidecar.elapsed().as_secs_f64() >= 1.0 || done.len() == total {
                    write_atomically(&side, sidecar_value(&id, &done, total, false).to_string().as_bytes())
                        .inspect_err(|_| cancel.cancel())?;
                    last_sidecar = Instant::now();
                }
                for c in row.cells.iter().filter(|c| c.failure.is_some()) {
                    failures += 1;
                    if failures <= 5 {
                        progress.done();
                        super::say(&format!(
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
            }
            if failures > 5 {
                super::say(&format!(
                    "rubscope: {failures} cells failed in all (class diverged or failed)"
                ));
            }
            Ok(())
        });
        let computed = atlas.run_rows(&todo, args.threads, &cancel, &|row| {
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
    outcome?;

    // All rows of the shard are in: rewrite in row order, and bring the sidecar up to date
    // (it may lag the file after a kill).
    let scan = scan(output, &atlas.grid, args.format)?;
    if scan.rows.len() != total {
        return Err(CliError {
            message: format!(
                "{}: {} of {total} rows after the run (was the file changed meanwhile?)",
                output.display(),
                scan.rows.len()
            ),
            code: 1,
        });
    }
    write_in_row_order(&[(output, &scan)], output, args.format, atlas.grid.y.count)?;
    let all: Vec<usize> = scan.rows.iter().map(|r| r.0).collect();
    write_atomically(
        &side,
        sidecar_value(&id, &all, total, true).to_string().as_bytes(),
    )?;
    // The lock goes with the file, once the finished file and its sidecar are in place.
    drop(file);
    Ok(())
}

/// Open the atlas file `output` for appending (created empty if missing) and take an exclusive
/// `flock` on it, held as long as the file is open. It must be a regular file (it is appended to,
/// truncated and read back); a second run on the same file, while the first holds the lock, is
/// refused. If the path was replaced (renamed over) between the open and the lock, the new file
/// is opened and locked instead.
fn lock_output(output: &Path) -> CliResult<std::fs::File> {
    use std::os::fd::AsRawFd;
    use std::os::unix::fs::{MetadataExt, OpenOptionsExt};
    let not_regular = |e: std::io::Error| CliError {
        message: format!(
            "-o {}: an atlas file must be a regular file ({e})",
            output.display()
        ),
        code: 1,
    };
    loop {
        if let rubscope::io::Target::Stream(_) =
            rubscope::io::target(output).map_err(not_regular)?
        {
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
                return Err(CliError {
                    message: format!(
                        "{} is being written by another rubscope atlas run (it holds the file's \
                         lock); wait for it to end, or choose another -o",
                        output.display()
                    ),
                    code: 1,
                });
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

/// The shard files named in `atlas merge --list FILE`: one path a line, blank lines skipped,
/// relative paths taken from FILE's folder.
fn read_list(list: &Path) -> CliResult<Vec<PathBuf>> {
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
fn merge(files: &[PathBuf], output: &Path) -> CliResult {
    // Writing over a shard or its sidecar would lose the rows it holds if anything failed; the
    // merged file's own sidecar must not land on one either.
    let inputs: Vec<PathBuf> = files
        .iter()
        .flat_map(|f| [f.clone(), sidecar_path(f)])
        .filter_map(|f| f.canonicalize().ok())
        .collect();
    for written in [output.to_path_buf(), sidecar_path(output)] {
        if let Ok(target) = rubscope::io::resolved(&written)
            && inputs.contains(&target)
        {
            return Err(usage(format!(
                "-o {}: it would overwrite {}, a shard being merged or its sidecar",
                output.display(),
                written.display()
            )));
        }
    }
    let first = &files[0];
    let first_side = read_sidecar(first)?;
    let reference = comparable(&first_side, false);
    let (grid, format) = sidecar_grid(first, &first_side)?;
    let mut scans = Vec::with_capacity(files.len());
    let mut owner: Vec<Option<usize>> = vec![None; grid.y.count];
    for (f, path) in files.iter().enumerate() {
        let side = read_sidecar(path)?;
        if comparable(&side, false) != reference {
            return Err(CliError {
                message: format!(
                    "{} is a shard of another atlas than {} (grid, preset, settings or version differ)",
                    path.display(),
                    first.display()
                ),
                code: 1,
            });
        }
        let scan = scan(path, &grid, format)?;
        for &(j, _, _) in &scan.rows {
            if let Some(g) = owner[j].replace(f) {
                return Err(CliError {
                    message: format!(
                        "row y = {} is in both {} and {}",
                        grid.y.value_at(j),
                        files[g].display(),
                        path.display()
                    ),
                    code: 1,
                });
            }
        }
        scans.push(scan);
    }
    let missing: Vec<usize> = (0..grid.y.count).filter(|&j| owner[j].is_none()).collect();
    if let Some(&j) = missing.first() {
        return Err(CliError {
            message: format!(
                "{} of {} rows are missing (the first: y = {}): a shard is missing or unfinished",
                missing.len(),
                grid.y.count,
                grid.y.value_at(j)
            ),
            code: 1,
        });
    }
    let sources: Vec<(&Path, &Scan)> = files.iter().map(|p| p.as_path()).zip(&scans).collect();
    write_in_row_order(&sources, output, format, grid.y.count)?;
    let mut side = reference;
    if let Some(m) = side.as_object_mut() {
        m.insert("shard".into(), Value::Null);
    }
    let all: Vec<usize> = (0..grid.y.count).collect();
    write_atomically(
        &sidecar_path(output),
        sidecar_value(&side, &all, all.len(), true)
            .to_string()
            .as_bytes(),
    )
}

/// `'…'` for the shell: the text between single quotes, each `'` written `'\''`, so the shell
/// takes every other character (`$`, `` ` ``, `"`, `\`) literally.
fn shell_quote(s: &str) -> String {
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
            super::printable(text)
        )));
    }
    Ok(text.to_string())
}

/// The merged atlas of `--slurm -o OUT`: a file name (not `/`, `.`, `..` nor a path ending in
/// `/`), not a folder, made absolute. Refused up front, not by the merge after the whole array.
fn slurm_output(output: &Path) -> CliResult<PathBuf> {
    let text = script_path("-o", output)?;
    let last = text.rsplit('/').next().unwrap_or_default();
    if last.is_empty() || last == "." || last == ".." {
        return Err(usage(format!(
            "-o {text}: --slurm needs a file name for the merged atlas, not a folder"
        )));
    }
    let out =
        rubscope::io::resolved(output).map_err(|e| io_error("find the folder of", output, e))?;
    if out.is_dir() {
        return Err(usage(format!(
            "-o {text} is a folder: --slurm needs a file name for the merged atlas"
        )));
    }
    script_path("-o", &out)?;
    Ok(out)
}

/// The list file of `atlas merge --list`: one shard path a line.
const MAX_LIST_BYTES: u64 = (MAX_SLURM_TASKS as u64) * 4097;

/// The submission script for `n` array tasks (see the README's Slurm section). The preset and
/// the list of shard files are written beside the output, into `OUT.shards/`, and the script
/// names them: it carries no user text but paths and grid specs, each quoted by [`shell_quote`].
fn slurm_script(args: &AtlasArgs, atlas: &Atlas, preset: &Preset, n: usize) -> CliResult {
    let rows = atlas.grid.y.count;
    if n == 0 || n > MAX_SLURM_TASKS.min(rows) {
        return Err(usage(format!(
            "--slurm N must be in 1..={} (at most one task per row: the grid has {rows} rows)",
            MAX_SLURM_TASKS.min(rows)
        )));
    }
    if args.shard.is_some() {
        return Err(usage(
            "--slurm and --shard exclude each other (each task gets its shard)",
        ));
    }
    let output = args
        .output
        .as_deref()
        .ok_or_else(|| usage("--slurm needs -o FILE: where the merge job writes the atlas"))?;
    let out = slurm_output(output)?;
    let exe = std::env::current_exe()
        .and_then(|p| p.canonicalize())
        .map_err(|e| CliError {
            message: format!("cannot find the rubscope executable: {e}"),
            code: 1,
        })?;
    let exe = script_path("the rubscope executable", &exe)?;
    let out = out.display().to_string();
    let shards = format!("{out}.shards");
    let ext = format_name(args.format);
    let preset_file = format!("{shards}/preset.toml");
    let list_file = format!("{shards}/shards.list");
    std::fs::create_dir_all(&shards).map_err(|e| io_error("create", Path::new(&shards), e))?;
    let mut preset_toml = preset.to_toml();
    if !preset_toml.ends_with('\n') {
        preset_toml.push('\n');
    }
    write_atomically(Path::new(&preset_file), preset_toml.as_bytes())?;
    let list: String = (0..n)
        .map(|i| format!("{shards}/shard-{i}.{ext}\n"))
        .collect();
    write_atomically(Path::new(&list_file), list.as_bytes())?;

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
    // The largest task: ⌈rows / n⌉ rows on its one CPU.
    let per_task = CostEstimate::new(
        rows.div_ceil(n),
        atlas.grid.x.count,
        atlas.periods_per_cell(),
        1,
    );
    let mut s = String::new();
    let _ = write!(
        s,
        r#"#!/usr/bin/env bash
# rubscope atlas on Slurm, generated by `rubscope atlas --slurm {n}` (rubscope {version}).
# Grid: x {x}, y {y} ({cells} cells), direction {direction}; {n} array tasks.
# Estimate for the largest task: {estimate}.
#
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

array=$(sbatch --parsable --array=0-{last} --job-name=rubscope-atlas --cpus-per-task=1 --requeue \
  --chdir="$shards" --output="$shards/slurm-%A_%a.out" ${{SBATCH_OPTS:-}} <<'RUBSCOPE_TASK'
#!/usr/bin/env bash
exec {exe_q} --preset {preset_q} atlas {flags} \
  --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" --threads "${{SLURM_CPUS_PER_TASK:-1}}" \
  -o {shards_q}/shard-"$SLURM_ARRAY_TASK_ID".{ext}
RUBSCOPE_TASK
)
array=${{array%%;*}}

merge=$(sbatch --parsable --dependency=afterok:"$array" --kill-on-invalid-dep=yes \
  --job-name=rubscope-atlas-merge --chdir="$shards" --output="$shards/slurm-merge-%j.out" \
  ${{SBATCH_OPTS:-}} <<'RUBSCOPE_MERGE'
#!/usr/bin/env bash
exec {exe_q} atlas merge --list {list_q} -o {out_q}
RUBSCOPE_MERGE
)
merge=${{merge%%;*}}
printf 'submitted array job %s ({n} tasks) and merge job %s (runs after all succeed): %s\n' \
  "$array" "$merge" "$out"
printf '%s %s\n' "$array" "$merge" >"$shards/jobs"
"#,
        version = env!("CARGO_PKG_VERSION"),
        x = atlas.grid.x.spec(),
        y = atlas.grid.y.spec(),
        cells = atlas.grid.cells(),
        estimate = per_task.line(),
        direction = atlas.direction,
        exe_q = shell_quote(&exe),
        out_q = shell_quote(&out),
        shards_q = shell_quote(&shards),
        last = n - 1,
        preset_q = shell_quote(&preset_file),
        list_q = shell_quote(&list_file),
    );
    print(&s)
}

/// Write `text` to stdout through the data commands' [`Output`]: a failing stdout
/// (`>/dev/full`) is a one-line error, a reader that has gone (`| head`) is not an error.
fn print(text: &str) -> CliResult {
    let mut out = Output::open(&OutputArgs {
        format: Format::Csv,
        output: None,
    })?;
    out.write_str(text)?;
    out.finish()
}

/// CPU seconds used by this process so far (all threads).
fn cpu_seconds() -> f64 {
    // SAFETY: getrusage only writes the struct it is given.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) } != 0 {
        return f64::NAN;
    }
    let t = |v: libc::timeval| v.tv_sec as f64 + v.tv_usec as f64 * 1e-6;
    t(u.ru_utime) + t(u.ru_stime)
}

/// `atlas --bench`: cells per second on one thread, then on all cores, of one atlas. CPU time is
/// reported too: on a loaded machine wall-clock speed-ups say little, CPU seconds per cell do.
fn bench(args: &AtlasArgs, preset: &Preset) -> CliResult {
    let atlas = build_atlas(args, preset, true)?;
    let threads = thread_count(args.threads);
    super::say(&format!(
        "rubscope: atlas bench {} × {} on 1 thread, then on {threads}",
        atlas.grid.x.spec(),
        atlas.grid.y.spec()
    ));
    let b = timings(&atlas, threads)?;
    let mut text = b.lines().join("\n");
    text.push('\n');
    print(&text)
}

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

impl AtlasBench {
    /// The text lines `rubscope atlas --bench` and `rubscope bench --atlas` print.
    pub fn lines(&self) -> Vec<String> {
        let cells = self.cells as f64;
        vec![
            format!("atlas {} ({} cells)", self.grid, self.cells),
            format!(
                "  1 thread:  {:.2} s wall, {:.2} s CPU: {:.1} cells/s/core ({:.1} per CPU second)",
                self.one_thread_s,
                self.one_thread_cpu_s,
                self.cells_per_s_per_core,
                cells / self.one_thread_cpu_s
            ),
            format!(
                "  {} threads: {:.2} s wall, {:.2} s CPU: {:.1} cells/s, speed-up {:.2}× ({} cores seen)",
                self.threads,
                self.threads_s,
                self.threads_cpu_s,
                cells / self.threads_s,
                self.speedup,
                self.cores
            ),
        ]
    }
}

/// Time `atlas` on one thread, then on `threads` (every row, nothing written).
pub fn timings(atlas: &Atlas, threads: usize) -> CliResult<AtlasBench> {
    let rows: Vec<usize> = (0..atlas.grid.y.count).collect();
    let time = |threads: usize| -> CliResult<(f64, f64)> {
        let (t, cpu) = (Instant::now(), cpu_seconds());
        atlas.run_rows(&rows, threads, &CancelToken::new(), &|_| {})?;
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
/// `preset`'s other parameters and transient settings.
pub fn bench_atlas(preset: &Preset) -> CliResult<Atlas> {
    let grid = AtlasGrid {
        x: Axis::parse("--x", "omega=2:6.5:91").map_err(usage)?,
        y: Axis::parse("--y", "mu=0:0.4:21").map_err(usage)?,
    };
    let atlas = Atlas::of_preset(preset, grid, Direction::Up, None, false);
    atlas.validate().map_err(usage)?;
    Ok(atlas)
}

/// The class of every cell of an atlas file (`None` where the row is not there yet).
fn read_classes(
    path: &Path,
    grid: &AtlasGrid,
    format: Format,
) -> CliResult<Vec<Option<CellClass>>> {
    let scan = scan(path, grid, format)?;
    let mut file = std::fs::File::open(path).map_err(|e| io_error("read", path, e))?;
    let nx = grid.x.count;
    let mut cells = vec![None; nx * grid.y.count];
    let mut buf = Vec::new();
    let bad = |j: usize| CliError {
        message: format!(
            "{}: row y = {} has a cell of no known class",
            path.display(),
            grid.y.value_at(j)
        ),
        code: 1,
    };
    for &(j, off, len) in &scan.rows {
        file.seek(SeekFrom::Start(off))
            .and_then(|_| {
                buf.resize(len as usize, 0);
                file.read_exact(&mut buf)
            })
            .map_err(|e| io_error("read", path, e))?;
        let text = String::from_utf8_lossy(&buf);
        let row = &mut cells[j * nx..(j + 1) * nx];
        match format {
            Format::Csv => {
                for (i, line) in text.lines().enumerate() {
                    let f: Vec<&str> = line.split(',').collect();
                    let class =
                        CellClass::from_name(f[2], f[3].parse().ok()).ok_or_else(|| bad(j))?;
                    row[i] = Some(class);
                }
            }
            Format::Json => {
                let v: Value = serde_json::from_str(&text).map_err(|_| bad(j))?;
                for (i, c) in v["cells"].as_array().into_iter().flatten().enumerate() {
                    let class = CellClass::from_name(
                        c["class"].as_str().unwrap_or(""),
                        c["period"].as_u64().map(|k| k as usize),
                    )
                    .ok_or_else(|| bad(j))?;
                    row[i] = Some(class);
                }
            }
        }
    }
    Ok(cells)
}

/// `atlas show FILE`: the map as text (the explorer's atlas view without colour).
fn show(path: &Path, width: u16, height: u16) -> CliResult {
    if !(20..=1000).contains(&width) || !(6..=500).contains(&height) {
        return Err(usage(
            "--width must be in 20..=1000 and --height in 6..=500",
        ));
    }
    let side = read_sidecar(path)?;
    let (grid, format) = sidecar_grid(path, &side)?;
    let cells = read_classes(path, &grid, format)?;
    let text = crate::tui::render_atlas_map(&grid, &cells, width, height);
    print(&text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cost_estimate_scales_with_cells_and_periods_and_divides_by_threads() {
        let base = CostEstimate::new(100, 50, 500, 2);
        assert_eq!(base.cells, 5000);
        assert!((base.cpu_s - 5000.0 * 500.0 / PERIODS_PER_CORE_SECOND).abs() < 1e-9);
        assert!((base.wall_s - base.cpu_s / 2.0).abs() < 1e-9);
        // Linear in the rows, the columns and the periods a cell.
        let ratio = |e: CostEstimate| e.cpu_s / base.cpu_s;
        assert!((ratio(CostEstimate::new(300, 50, 500, 2)) - 3.0).abs() < 1e-12);
        assert!((ratio(CostEstimate::new(100, 500, 500, 2)) - 10.0).abs() < 1e-12);
        assert!((ratio(CostEstimate::new(100, 50, 2000, 2)) - 4.0).abs() < 1e-12);
        // Wall time: the CPU time over the threads that can work at once (one per row).
        assert!((CostEstimate::new(100, 50, 500, 8).wall_s - base.cpu_s / 8.0).abs() < 1e-9);
        let few_rows = CostEstimate::new(3, 50, 500, 8);
        assert_eq!(few_rows.threads, 3);
        assert!((few_rows.wall_s - few_rows.cpu_s / 3.0).abs() < 1e-9);
        assert_eq!(CostEstimate::new(0, 50, 500, 8).threads, 1);
    }

    #[test]
    fn the_periods_a_cell_count_the_class_lambda_and_k() {
        let preset = Preset::default();
        let grid = AtlasGrid {
            x: Axis::parse("--x", "omega=2:6.5:10").unwrap(),
            y: Axis::parse("--y", "mu=0:0.4:3").unwrap(),
        };
        let (s, z) = (preset.sweep, preset.zero_one);
        let class = s.transient_periods + s.record_periods;
        let at = |lyapunov, zero_one| {
            Atlas::of_preset(&preset, grid.clone(), Direction::Up, lyapunov, zero_one)
                .periods_per_cell()
        };
        assert_eq!(at(None, false), class);
        let l = LyapunovSettings {
            intervals: 1000,
            ..LyapunovSettings::default()
        };
        // λ: its transient, then two trajectories over the discarded and averaged intervals.
        assert_eq!(
            at(Some(l), false),
            class + z.transient_periods + 2 * (l.transient_intervals + 1000)
        );
        // K: its transient and L samples four a period.
        assert_eq!(at(None, true), class + z.transient_periods + z.samples / 4);
    }

    #[test]
    fn durations_read_in_their_unit() {
        assert_eq!(duration(45.0), "45 s");
        assert_eq!(duration(12.0 * 60.0), "12 min");
        assert_eq!(duration(3.5 * 3600.0), "3.5 h");
        assert_eq!(duration(41.0 * 86_400.0), "41 days");
    }

    #[test]
    fn rows_in_memory_are_written_as_a_resumable_atlas_file() {
        let mut preset = Preset::default();
        preset.sweep.transient_periods = 30;
        preset.sweep.record_periods = 8;
        let grid = AtlasGrid {
            x: Axis::parse("--x", "omega=3.5:4.5:3").unwrap(),
            y: Axis::parse("--y", "mu=0:0.4:3").unwrap(),
        };
        let atlas = Atlas::of_preset(&preset, grid, Direction::Up, None, false);
        let cancel = CancelToken::new();
        let (r0, r2) = (
            atlas.row(0, &cancel).unwrap(),
            atlas.row(2, &cancel).unwrap(),
        );
        let dir = std::env::temp_dir().join(format!("rubscope-atlas-mem-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("atlas.csv");
        // Given out of order: written in row order.
        write_csv_with_sidecar(&path, &atlas, &preset, &[&r2, &r0]).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            text,
            format!("{CSV_HEADER}\n{}{}", r0.to_csv(), r2.to_csv())
        );
        // What a rerun of the same command checks before it resumes: the same atlas, rows 0
        // and 2 done, row 1 missing.
        let side = read_sidecar(&path).unwrap();
        let id = identity(&atlas, &preset, Format::Csv, None);
        assert_eq!(comparable(&side, true), comparable(&id, true));
        assert_eq!(side["complete"], false);
        assert_eq!(side["rows_done"], json!([0, 2]));
        let scan = scan(&path, &atlas.grid, Format::Csv).unwrap();
        assert_eq!(scan.rows.iter().map(|r| r.0).collect::<Vec<_>>(), [0, 2]);
        assert_eq!(scan.valid_len, scan.len);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
