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
    }
    if let Some(s) = &a.spectrum {
        write(
            "spectrum.csv",
            io::spectrum::spectrum_points_csv(s.omega, &s.points),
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
    serde_json::json!({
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
        "atlas": c.atlas.map(|(done, total)| serde_json::json!({"rows_done": done, "rows": total})),
        "files": files,
    })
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
mod tests {
    use super::*;
    use crate::tui::app::{PlotMarker, Theme};
    use rubscope::preset::Preset;

    const THEME: Theme = Theme {
        color: false,
        marker: PlotMarker::Braille,
    };

    #[test]
    fn the_exported_preset_names_a_change_and_loads_back_to_the_same_parameters() {
        let mut app = App::new(Preset::default(), THEME);
        assert_eq!(preset_of(&app).name, "paper", "unchanged: the loaded name");
        app.session.preset.model.mu = 0.3;
        app.session.preset.model.omega = 4.5;
        let p = preset_of(&app);
        assert_eq!(p.name, "paper-modified");
        assert!(
            p.description.contains("μ 0.200 → 0.300"),
            "{}",
            p.description
        );
        let back = Preset::from_toml(&p.to_toml(), "preset.toml").expect("it loads");
        assert_eq!(back, p, "the file round-trips");
        assert_eq!((back.model.mu, back.model.omega), (0.3, 4.5));
    }

    #[test]
    fn exports_go_into_the_export_folder_and_say_its_full_path() {
        let root = scratch("folder");
        let _ = std::fs::remove_dir_all(&root);
        std::fs::create_dir_all(&root).expect("scratch folder");
        let mut app = App::new(Preset::default(), THEME);
        app.export_dir = root.clone();
        let c = Completeness::of(&app);
        let dir = default_dir(&app, &c);
        assert_eq!(dir.parent(), Some(root.as_path()));
        let text = message(3, &dir, &c);
        let full = std::path::absolute(&dir).expect("absolute");
        assert!(
            full.is_absolute() && text.contains(&full.display().to_string()),
            "{text}"
        );
        let _ = std::fs::remove_dir_all(&root);
    }

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!(
            "rubscope-export-test-{}-{name}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn an_early_export_is_marked_partial_in_name_manifest_and_message() {
        // Nothing has arrived yet: the explorer right after start.
        let app = App::new(Preset::default(), THEME);
        let c = Completeness::of(&app);
        assert!(!c.complete());
        assert!(c.missing().contains("sweep up 0/451"), "{}", c.missing());
        assert!(c.missing().contains("K–ω 0/91"), "{}", c.missing());
        let name = default_dir(&app, &c);
        let name = name.to_string_lossy();
        assert!(name.ends_with("-w3.600-up-partial"), "{name}");

        let root = scratch("partial");
        let dir = root.join("out");
        let files = export(&app, &dir, &c).unwrap();
        assert!(files.iter().all(|f| f.starts_with(&dir) && f.is_file()));
        let manifest: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap())
                .unwrap();
        assert_eq!(manifest["complete"], false);
        assert_eq!(manifest["branch"], "up");
        assert_eq!(manifest["sweeps"][0]["total"], 451);
        assert_eq!(manifest["k_omega"]["done"], 0);
        assert!(
            !root.join("out.tmp").exists(),
            "the temporary folder is renamed"
        );
        let msg = message(files.len(), &dir, &c);
        assert!(msg.contains("partial: sweep up 0/451"), "{msg}");
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn the_orbit_and_spectrum_files_have_the_command_lines_columns() {
        use rubscope::analysis::poincare::Periodicity;
        use rubscope::worker::{OrbitData, SpectrumData};
        let mut app = App::new(Preset::default(), THEME);
        let s = [0.6, 0.8, -0.1, 0.2];
        app.session.results.analysis.orbit = Some(OrbitData {
            omega: 3.6,
            phase: vec![(1.0, 0.0); 2],
            poincare: vec![(1.0, 0.0)],
            poincare_xy: vec![(0.6, 0.8)],
            xy: vec![(0.6, 0.8); 2],
            trajectory: vec![(10.0, s), (10.5, s)],
            periodicity: Periodicity::Period(1),
        });
        app.session.results.analysis.spectrum = Some(SpectrumData {
            omega: std::f64::consts::TAU,
            points: vec![(1.0, 0.5), (2.0, 0.25)],
            peaks: Vec::new(),
            broadband: 0.0,
        });
        let root = scratch("columns");
        let dir = root.join("out");
        export(&app, &dir, &Completeness::of(&app)).unwrap();
        let orbit = std::fs::read_to_string(dir.join("orbit.csv")).unwrap();
        let mut want = String::from(io::orbit::ORBIT_CSV_HEADER);
        io::orbit::orbit_csv_row(&mut want, 10.0, &s);
        io::orbit::orbit_csv_row(&mut want, 10.5, &s);
        assert_eq!(orbit, want);
        assert!(
            orbit.starts_with("t,x,y,r,rdot,theta\n10,0.6,0.8,1,"),
            "{orbit}"
        );
        let spectrum = std::fs::read_to_string(dir.join("spectrum.csv")).unwrap();
        // ω = 2π: f_ω = 1, so freq = f/f_ω.
        assert_eq!(
            spectrum,
            "freq,freq_over_omega,amplitude\n1,1,0.5\n2,2,0.25\n"
        );
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn the_atlas_is_exported_in_the_command_lines_format_and_partial_when_rows_are_missing() {
        use crate::tui::keys::Action;
        use rubscope::analysis::atlas::{AtlasRow, CSV_HEADER, Cell, CellClass};
        let mut app = App::new(Preset::default(), THEME);
        // Not opened: no atlas in the export, and it does not make the export partial.
        assert_eq!(Completeness::of(&app).atlas, None);
        app.screen = Some((80, 24));
        app.update(Action::ToggleAtlas);
        let data = app.session.results.atlas.as_mut().unwrap();
        let grid = data.grid().clone();
        let row = |j: usize| AtlasRow {
            index: j,
            y: grid.y.value_at(j),
            cells: (0..grid.x.count)
                .map(|i| Cell {
                    x: grid.x.value_at(i),
                    class: CellClass::Periodic(2),
                    r_range: Some((0.9, 1.1)),
                    lambda: None,
                    k: None,
                    failure: None,
                })
                .collect(),
        };
        let (r3, r0) = (row(3), row(0));
        data.insert(r3.clone());
        data.insert(r0.clone());
        let c = Completeness::of(&app);
        let ny = grid.y.count;
        assert_eq!(c.atlas, Some((2, ny)));
        assert!(
            c.missing().contains(&format!("atlas rows 2/{ny}")),
            "{}",
            c.missing()
        );
        let root = scratch("atlas");
        let dir = root.join("out");
        let files = export(&app, &dir, &c).unwrap();
        assert!(files.contains(&dir.join("atlas.csv")));
        assert!(files.contains(&dir.join("atlas.csv.meta.json")));
        // The rows in row order under the CLI's header, by the CLI's row writer.
        let csv = std::fs::read_to_string(dir.join("atlas.csv")).unwrap();
        assert_eq!(csv, format!("{CSV_HEADER}\n{}{}", r0.to_csv(), r3.to_csv()));
        assert!(
            csv.starts_with("x,y,class,period,r_min,r_max,lambda,k\n2,0,periodic,2,0.9,1.1,,\n")
        );
        let side: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.join("atlas.csv.meta.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(side["complete"], false);
        assert_eq!(side["rows_done"], serde_json::json!([0, 3]));
        assert_eq!(side["rows_total"], ny);
        assert_eq!(side["grid"]["y"]["name"], "mu");
        let manifest: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap())
                .unwrap();
        assert_eq!(manifest["atlas"]["rows_done"], 2);
        assert_eq!(manifest["complete"], false);
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn the_orbits_are_exported_in_the_command_lines_formats() {
        let mut app = App::new(Preset::default(), THEME);
        let root = scratch("orbits");
        let dir = root.join("out");
        // Before the family: no orbit files, and the export says the orbits are missing.
        let c = Completeness::of(&app);
        assert!(!c.orbits && c.missing().contains("orbits running"), "{c:?}");
        let family = crate::tui::view::orbits::first_doubling_family().clone();
        let point = family.branches[0].points[0].clone();
        app.session.results.root.family = Some(family.clone());
        app.session.results.analysis.floquet = Some(FloquetAtPoint::Orbit {
            period: 1,
            point: point.clone(),
        });
        let c = Completeness::of(&app);
        assert!(c.orbits, "{c:?}");
        export(&app, &dir, &c).unwrap();
        let csv = std::fs::read_to_string(dir.join("orbits.csv")).unwrap();
        assert_eq!(csv, io::family::family_csv(&family));
        let rows: usize = family
            .branches
            .iter()
            .flat_map(|b| &b.points)
            .map(|p| p.points.len())
            .sum();
        assert_eq!(csv.lines().count(), 1 + rows);
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("orbits.json")).unwrap())
                .unwrap();
        assert_eq!(json["param"], "omega");
        assert_eq!(
            json["branches"].as_array().map(Vec::len),
            Some(family.branches.len())
        );
        assert_eq!(
            json["bifurcations"].as_array().map(Vec::len),
            Some(family.bifurcations.len())
        );
        // `floquet.csv` is what `rubscope orbit --floquet --format csv` writes for this orbit
        // (the CLI's writer), and every row carries the orbit's four multipliers.
        let floquet = std::fs::read_to_string(dir.join("floquet.csv")).unwrap();
        let want = io::family::floquet_csv(
            point.param,
            1,
            point.stable,
            &point.points,
            point.mu_max,
            &point.multipliers,
        );
        assert_eq!(floquet, want);
        let mut lines = floquet.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(header.len(), 18);
        assert_eq!(&header[10..12], ["mu1_re", "mu1_im"]);
        assert_eq!(header[17], "mu4_im");
        let rows: Vec<Vec<f64>> = lines
            .map(|l| {
                l.split(',')
                    .enumerate()
                    .filter(|(i, _)| *i != 2)
                    .map(|(_, v)| v.parse().unwrap())
                    .collect()
            })
            .collect();
        assert_eq!(rows.len(), point.points.len());
        for row in &rows {
            assert_eq!(row[0], point.param);
            // Columns after dropping `stable`: mu_max at 8, the multipliers from 9.
            assert_eq!(row[8], point.mu_max);
            for (j, m) in point.multipliers.iter().enumerate() {
                assert_eq!([row[9 + 2 * j], row[10 + 2 * j]], *m, "multiplier {j}");
            }
        }
        let manifest: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap())
                .unwrap();
        assert_eq!(manifest["orbits_complete"], true);
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn a_complete_export_says_so() {
        let c = Completeness {
            sweeps: vec![(Direction::Up, 451, 451), (Direction::Down, 451, 451)],
            k_omega: (91, 91),
            analysis: true,
            orbits: true,
            atlas: None,
        };
        assert!(c.complete());
        assert_eq!(c.missing(), "");
        assert!(!message(9, Path::new("d"), &c).contains("partial"));
        let partly = Completeness {
            k_omega: (90, 91),
            ..c
        };
        assert!(!partly.complete());
        assert_eq!(partly.missing(), "K–ω 90/91");
    }

    #[test]
    fn a_failed_export_leaves_no_folder_behind() {
        let app = App::new(Preset::default(), THEME);
        let c = Completeness::of(&app);
        let root = scratch("fail");
        std::fs::create_dir_all(&root).unwrap();
        // The final name is taken by a file: the rename fails, and the temporary folder goes.
        let dir = root.join("taken");
        std::fs::write(&dir, "not a folder").unwrap();
        assert!(export(&app, &dir, &c).is_err());
        assert_eq!(
            std::fs::read_dir(&root).unwrap().count(),
            1,
            "a temporary folder is left"
        );
        assert_eq!(std::fs::read_to_string(&dir).unwrap(), "not a folder");
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn utc_stamps_are_calendar_dates() {
        assert_eq!(utc_stamp(0), "19700101-000000");
        assert_eq!(utc_stamp(951_782_400), "20000229-000000"); // a leap day
        assert_eq!(utc_stamp(1_797_171_845), "20261213-142405");
    }
}
