//! `e` in the explorer: the data on screen as CSV files (and the preset as TOML) in a new folder,
//! with a `manifest.json` that says what the folder holds and whether it is complete.
//!
//! Jobs stream their results, so `e` pressed early exports a part of the diagram. Such an export
//! is marked as partial in three places: the folder name (`…-partial`), the manifest's `complete`
//! field (with the counts per dataset) and the status line. The folder is written under a
//! temporary name and renamed when every file is in it, so an error never leaves a half export
//! under the final name.

use std::path::{Path, PathBuf};

use rubscope::analysis::sweep::Direction;
use rubscope::io;
use rubscope::orbit::{OrbitSettings, Param};
use rubscope::worker::{FloquetAtPoint, JobKind};

use super::app::{App, JobState};

/// How much of what the explorer computes for the screen had arrived when it was exported.
#[derive(Clone, Debug, PartialEq)]
pub struct Completeness {
    /// (direction, steps done, steps in the grid) of each sweep.
    pub sweeps: Vec<(Direction, usize, usize)>,
    /// (K–ω points done, points in the K grid).
    pub k_omega: (usize, usize),
    /// Whether the orbit, its Floquet solve, spectrum, Lyapunov exponent and 0-1 test at the
    /// cursor are all in.
    pub analysis: bool,
    /// Whether the periodic-orbit family is in (or its job failed: nothing more will come).
    pub orbits: bool,
    /// (atlas rows done, rows in its grid), when the atlas is part of the export: it has been
    /// shown or has rows.
    pub atlas: Option<(usize, usize)>,
}

impl Completeness {
    /// What `app` holds now.
    pub fn of(app: &App) -> Completeness {
        let level = app.session.results.level();
        let a = &app.session.results.analysis;
        Completeness {
            sweeps: level
                .branches
                .iter()
                .map(|b| (b.direction, b.done, b.steps.len()))
                .collect(),
            k_omega: (
                level.k_omega.iter().filter(|p| p.is_some()).count(),
                level.k_omega.len(),
            ),
            analysis: a.orbit.is_some()
                && a.floquet.is_some()
                && a.spectrum.is_some()
                && a.lambda.is_some()
                && a.zero_one.is_some(),
            orbits: level.family.is_some()
                || matches!(app.session.jobs[JobKind::Orbits], JobState::Failed(_)),
            atlas: app
                .session
                .results
                .atlas
                .as_ref()
                .filter(|d| app.session.atlas.shown || d.rows_done() > 0)
                .map(|d| (d.rows_done(), d.grid().y.count)),
        }
    }

    /// Every dataset is there.
    pub fn complete(&self) -> bool {
        self.sweeps.iter().all(|&(_, done, total)| done == total)
            && self.k_omega.0 == self.k_omega.1
            && self.analysis
            && self.orbits
            && self.atlas.is_none_or(|(done, total)| done == total)
    }

    /// What is missing, e.g. "sweep up 107/451, K–ω 0/91, analysis running"; empty if complete.
    pub fn missing(&self) -> String {
        let mut parts = Vec::new();
        for &(d, done, total) in &self.sweeps {
            if done < total {
                parts.push(format!("sweep {d} {done}/{total}"));
            }
        }
        if self.k_omega.0 < self.k_omega.1 {
            parts.push(format!("K–ω {}/{}", self.k_omega.0, self.k_omega.1));
        }
        if !self.analysis {
            parts.push("analysis running".to_string());
        }
        if !self.orbits {
            parts.push("orbits running".to_string());
        }
        if let Some((done, total)) = self.atlas
            && done < total
        {
            parts.push(format!("atlas rows {done}/{total}"));
        }
        parts.join(", ")
    }
}

/// `<export folder>/rubscope-export-YYYYMMDD-HHMMSS-w<ω>-<branch>` (UTC, the cursor's ω and the followed
/// branch), ending in `-partial` when some data had not arrived yet, with `-2`, `-3`, … if that
/// exists already.
pub fn default_dir(app: &App, completeness: &Completeness) -> PathBuf {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let mut base = format!(
        "rubscope-export-{}-w{:.3}-{}",
        utc_stamp(secs),
        app.session.cursor(),
        app.session.follow
    );
    if !completeness.complete() {
        base.push_str("-partial");
    }
    let mut dir = app.export_dir.join(&base);
    let mut n = 2;
    while dir.exists() {
        dir = app.export_dir.join(format!("{base}-{n}"));
        n += 1;
    }
    dir
}

/// The preset an export records: the loaded one's name while the parameters are its own (ω
/// aside), else, as `s` would save it, `<name>-modified` with the changes in its description,
/// so loading the file gives these parameters under a name that says they are not the original.
pub fn preset_of(app: &App) -> rubscope::preset::Preset {
    if app.session.modified() {
        app.session
            .preset_to_save(&format!("{}-modified", app.session.baseline.name))
    } else {
        let mut p = app.session.preset.clone();
        p.name = app.session.baseline.name.clone();
        p
    }
}

/// `YYYYMMDD-HHMMSS` for seconds since the Unix epoch (proleptic Gregorian calendar).
pub fn utc_stamp(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    // Howard Hinnant's civil_from_days.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}{month:02}{day:02}-{:02}{:02}{:02}",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

/// Write every dataset the explorer holds, and `manifest.json`, into the new folder `dir`;
/// returns the files written (their final paths). The files are written into a temporary folder
/// beside `dir` ([`rubscope::io::AtomicFolder`]: created exclusively, under a random name), which
/// is renamed to `dir` at the end; on an error it is removed.
pub fn export(app: &App, dir: &Path, completeness: &Completeness) -> std::io::Result<Vec<PathBuf>> {
    let folder = rubscope::io::AtomicFolder::create(dir)?;
    let names = write_all(app, folder.path(), completeness)?;
    folder.commit()?;
    Ok(names.iter().map(|n| dir.join(n)).collect())
}

/// The contact intervals of the drawn periods as `start,end` (absolute times, as orbit.csv's
/// `t`): what the Time series view shades.
fn contact_intervals_csv(intervals: &[(f64, f64)]) -> String {
    let mut csv = String::from("start,end\n");
    for (a, b) in intervals {
        csv.push_str(&format!("{a},{b}\n"));
    }
    csv
}

fn write_all(app: &App, dir: &Path, completeness: &Completeness) -> std::io::Result<Vec<String>> {
    let mut files = Vec::new();
    let mut write = |name: &str, text: String| -> std::io::Result<()> {
        std::fs::write(dir.join(name), text)?;
        files.push(name.to_string());
        Ok(())
    };
    let level = app.session.results.level();
    let steps = level.branches.iter().flat_map(|branch| {
        branch
            .steps
            .iter()
            .flatten()
            .map(|step| (branch.direction, step.omega, step.points.as_slice()))
    });
    write("bifurcation.csv", io::sweep::points_csv(steps))?;
    write(
        "k_omega.csv",
        io::zero_one::k_summary_csv(level.k_omega.iter().flatten()),
    )?;
    let a = &app.session.results.analysis;
    // The same columns as `rubscope orbit` and `rubscope spectrum` (one writer for both).
    if let Some(o) = &a.orbit {
        write("orbit.csv", io::orbit::trajectory_csv(&o.trajectory))?;
        write("poincare.csv", io::orbit::section_csv(&o.poincare))?;
        write(
            "contact_intervals.csv",
            contact_intervals_csv(&o.contact_intervals),
        )?;
    }
    if let Some(s) = &a.spectrum {
        write(
            "spectrum.csv",
            io::spectrum::spectrum_points_csv(s.omega, &s.points),
        )?;
        write(
            "full_spectrum.csv",
            io::spectrum::full_points_csv(s.omega, &s.full),
        )?;
    }
    if let Some(z) = &a.zero_one {
        write("zero_one_pq.csv", io::zero_one::pq_csv(&z.pq))?;
        write("zero_one_mc.csv", io::zero_one::mc_csv(&z.mc))?;
    }
    // The periodic orbits in the command line's formats: the cursor's solved orbit as
    // `rubscope orbit --floquet --format csv`, the family as `rubscope continue`.
    if let Some(FloquetAtPoint::Orbit { period, point }) = &a.floquet {
        let csv = io::family::floquet_csv(
            point.param,
            *period,
            point.stable,
            &point.points,
            point.mu_max,
            &point.multipliers,
        );
        write("floquet.csv", csv)?;
    }
    if let Some(family) = &level.family {
        write("orbits.csv", io::family::family_csv(family))?;
        let (from, to) = level.range();
        let json = io::family::family_json(
            family,
            Param::Omega,
            from,
            to,
            OrbitSettings::default().rtol,
            &app.session.preset,
        );
        write("orbits.json", json.to_string() + "\n")?;
    }
    // The cascade (once computed, while shown) of both sweeps, as `rubscope cascade
    // --direction both` writes it.
    if let Some(c) = &level.cascade {
        write("cascade.csv", io::cascade::cascade_csv(c, true))?;
    }
    // The basin map at the cursor's ω (the fine one once assembled, else the coarse one), as
    // `rubscope basins --omega W` and `--format json` write it.
    if let Some(map) = app.session.basins.data.as_ref().and_then(|d| d.best()) {
        write("basins.csv", io::basins::basins_csv(map))?;
        let recorded = io::computed_preset(&preset_of(app), &map.problem.params);
        let json = io::basins::basins_json(map, &recorded);
        write("basins.json", json.to_string() + "\n")?;
    }
    // The fractions across ω (`f` in the basins view) of these parameters, as `rubscope basins
    // --omega A:B:N --samples M` writes its CSV.
    if let Some((key, all)) = &app.session.basins.fractions
        && *key == rubscope::session::basins::fraction_key(&app.session.preset)
    {
        write("basin_fractions.csv", io::basins::fractions_csv(all))?;
    }
    let mut preset = preset_of(app);
    preset.sweep = level.grid;
    write("preset.toml", preset.to_toml())?;
    let c = completeness;
    if c.atlas.is_some()
        && let Some(data) = &app.session.results.atlas
    {
        // The command line's atlas file and sidecar, by its writer: `rubscope atlas` with the
        // same grid and preset would resume a partial one.
        let rows: Vec<_> = data.rows().collect();
        io::atlas::write_csv_with_sidecar(
            &dir.join("atlas.csv"),
            data.atlas(),
            &app.session.preset,
            &rows,
        )
        .map_err(std::io::Error::other)?;
        files.push("atlas.csv".into());
        files.push("atlas.csv.meta.json".into());
    }
    let mut listed = files.clone();
    listed.push("manifest.json".into());
    let manifest = manifest(app, completeness, &listed);
    let text = serde_json::to_string_pretty(&manifest).map_err(std::io::Error::other)?;
    std::fs::write(dir.join("manifest.json"), text + "\n")?;
    files.push("manifest.json".into());
    Ok(files)
}

/// The export's `manifest.json`: the version, whether the export is complete and what is
/// missing, the cursor and branch, the progress of each dataset, and the `files` written.
fn manifest(app: &App, c: &Completeness, files: &[String]) -> serde_json::Value {
    let a = &app.session.results.analysis;
    let mut m = serde_json::json!({
        "rubscope_version": env!("CARGO_PKG_VERSION"),
        "complete": c.complete(),
        "missing": c.missing(),
        "cursor_omega": app.session.cursor(),
        "branch": app.session.follow.to_string(),
        "analysis_omega": a.omega,
        "sweeps": c.sweeps.iter().map(|&(d, done, total)| serde_json::json!({
            "direction": d.to_string(), "done": done, "total": total,
        })).collect::<Vec<_>>(),
        "k_omega": {"done": c.k_omega.0, "total": c.k_omega.1},
        "analysis_complete": c.analysis,
        "orbits_complete": c.orbits,
        "atlas": c.atlas.map(|(done, total)| serde_json::json!({
            "rows_done": done, "rows": total, "field": app.session.atlas.field.name(),
        })),

        "files": files,
    });
    // Only with a basin map: the manifests without one stay as they were.
    if let Some(d) = app
        .session
        .basins
        .data
        .as_ref()
        .filter(|d| d.best().is_some())
    {
        m["basins"] = serde_json::json!({
            "omega": d.omega(),
            "complete": d.complete(),
            "rows_done": d.rows_done().0,
            "rows": d.rows_done().1,
        });
    }
    m
}

/// The status line after an export.
pub fn message(files: usize, dir: &Path, completeness: &Completeness) -> String {
    let dir = full_path(dir);
    if completeness.complete() {
        format!("exported {files} files to {}", dir.display())
    } else {
        format!(
            "exported {files} files to {} — partial: {}",
            dir.display(),
            completeness.missing()
        )
    }
}

/// `path` made absolute (against the current folder), for the status line: the user sees where
/// the files went whatever folder the explorer was started in.
pub fn full_path(path: &Path) -> PathBuf {
    std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf())
}

#[cfg(test)]
#[path = "export_tests.rs"]
mod tests;

#[cfg(test)]
mod cascade_tests {
    use super::*;
    use crate::tui::app::{PlotMarker, Theme};
    use rubscope::analysis::cascade::{CASCADE_SPECTRUM, Cascade, CascadeRow};
    use rubscope::preset::Preset;

    #[test]
    fn a_computed_cascade_is_exported_with_its_direction_column() {
        let theme = Theme {
            color: false,
            marker: PlotMarker::Braille,
        };
        let mut app = App::new(Preset::default(), theme);
        let dir =
            std::env::temp_dir().join(format!("rubscope-export-cascade-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let c = Completeness::of(&app);
        let files = export(&app, &dir, &c).unwrap();
        assert!(
            !files.iter().any(|f| f.ends_with("cascade.csv")),
            "not computed"
        );
        let _ = std::fs::remove_dir_all(&dir);
        app.session.results.level_mut().cascade = Some(Cascade {
            settings: CASCADE_SPECTRUM,
            freq_over_omega: vec![-1.0, 1.0],
            rows: vec![CascadeRow {
                direction: Direction::Down,
                index: 3,
                omega: 2.5,
                centre: (0.0, -1.0),
                amplitude: vec![0.01, 0.2],
            }],
        });
        export(&app, &dir, &c).unwrap();
        let text = std::fs::read_to_string(dir.join("cascade.csv")).unwrap();
        assert_eq!(
            text,
            "direction,omega,freq_over_omega,amplitude\ndown,2.5,-1,0.01\ndown,2.5,1,0.2\n"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[cfg(test)]
mod basins_tests {
    use super::*;
    use crate::tui::app::{PlotMarker, Theme};
    use rubscope::io::basins::{BASINS_CSV_HEADER, basins_csv};
    use rubscope::preset::Preset;
    use rubscope::session::basins::{BasinsData, fine_problem, fixture};
    use rubscope::worker::Report;

    #[test]
    fn the_basin_map_is_exported_as_the_command_line_writes_it() {
        let theme = Theme {
            color: false,
            marker: PlotMarker::Braille,
        };
        let mut app = App::new(Preset::default(), theme);
        let dir =
            std::env::temp_dir().join(format!("rubscope-export-basins-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let c = Completeness::of(&app);
        let files = export(&app, &dir, &c).unwrap();
        assert!(!files.iter().any(|f| {
            f.file_name()
                .is_some_and(|n| n.to_string_lossy().contains("basins"))
        }));
        let manifest = std::fs::read_to_string(dir.join("manifest.json")).unwrap();
        assert!(!manifest.contains("basins"), "no map, no entry: {manifest}");
        let _ = std::fs::remove_dir_all(&dir);
        let fine = fine_problem(&app.session.preset);
        let map = fixture::two_halves(&fine);
        let mut data = BasinsData::new(fine);
        data.insert(
            1,
            Report::BasinMap {
                stage: 1,
                map: Box::new(map.clone()),
            },
        );
        app.session.basins.data = Some(data);
        export(&app, &dir, &c).unwrap();
        let csv = std::fs::read_to_string(dir.join("basins.csv")).unwrap();
        assert!(csv.starts_with(BASINS_CSV_HEADER));
        assert_eq!(csv.lines().count(), 1 + 101 * 101, "a line per cell");
        assert_eq!(csv, basins_csv(&map));
        // The first line is cell (0, 0): x = y = −1.3, the period-1 orbit's basin (id 0).
        assert_eq!(csv.lines().nth(1), Some("-1.3,-1.3,0"));
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("basins.json")).unwrap())
                .unwrap();
        assert_eq!(json["omega"], serde_json::json!(app.session.cursor()));
        assert_eq!(json["attractors"].as_array().map(Vec::len), Some(3));
        assert_eq!(json["attractors"][1]["kind"], "chaotic");
        assert_eq!(json["integrity"]["0"], serde_json::json!(0.25));
        let manifest: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap())
                .unwrap();
        assert_eq!(manifest["basins"]["complete"], serde_json::json!(true));
        assert!(
            !dir.join("basin_fractions.csv").exists(),
            "no fractions asked for"
        );
        let _ = std::fs::remove_dir_all(&dir);
        let at = rubscope::analysis::basins::fractions::FractionsAt {
            omega: 3.35,
            attractors: map.attractors.clone(),
            followed: vec![("up".into(), 1)],
        };
        let key = rubscope::session::basins::fraction_key(&app.session.preset);
        app.session.basins.fractions = Some((key, vec![at.clone()]));
        export(&app, &dir, &c).unwrap();
        let csv = std::fs::read_to_string(dir.join("basin_fractions.csv")).unwrap();
        assert_eq!(csv, rubscope::io::basins::fractions_csv(&[at]));
        assert!(csv.contains("\n3.35,1,chaotic,,"), "{csv}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
