//! The explorer's export: the files, the manifest, partial exports, failures.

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
        serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap();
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
        contact: Default::default(),
        contact_intervals: Vec::new(),
    });
    app.session.results.analysis.spectrum = Some(SpectrumData {
        omega: std::f64::consts::TAU,
        points: vec![(1.0, 0.5), (2.0, 0.25)],
        peaks: Vec::new(),
        broadband: 0.0,
        full: vec![(1.0, 0.4, 0.1), (2.0, 0.0, 0.25)],
        directivity_1x: Some(0.6),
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
    // The full spectrum in the columns of `spectrum --full`.
    let full = std::fs::read_to_string(dir.join("full_spectrum.csv")).unwrap();
    assert_eq!(
        full,
        "freq,freq_over_omega,forward,backward\n1,1,0.4,0.1\n2,2,0,0.25\n"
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
                contact: Some(rubscope::analysis::atlas::CellContact {
                    contact_fraction: 0.25,
                    max_penetration: 0.003,
                    regime: rubscope::analysis::rub::RubRegime::PartialRub,
                    whirl: rubscope::analysis::rub::Whirl::Backward,
                }),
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
    // With the contact figures of every cell (the map's fields) after the class's columns.
    assert!(csv.starts_with(
        "x,y,class,period,r_min,r_max,lambda,k,contact_fraction,max_penetration,regime,whirl\n\
         2,0,periodic,2,0.9,1.1,,,0.25,0.003,partial-rub,backward\n"
    ));
    let side: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("atlas.csv.meta.json")).unwrap())
            .unwrap();
    assert_eq!(side["complete"], false);
    assert_eq!(side["rows_done"], serde_json::json!([0, 3]));
    assert_eq!(side["rows_total"], ny);
    assert_eq!(side["grid"]["y"]["name"], "mu");
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["atlas"]["rows_done"], 2);
    assert_eq!(manifest["atlas"]["field"], "class");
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
        serde_json::from_str(&std::fs::read_to_string(dir.join("orbits.json")).unwrap()).unwrap();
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
        serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap();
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

#[test]
fn the_contact_intervals_are_exported_beside_the_orbit_in_its_times() {
    use rubscope::analysis::poincare::Periodicity;
    use rubscope::worker::OrbitData;
    let mut app = App::new(Preset::default(), THEME);
    let s = [1.1, 0.0, 0.0, 1.0];
    app.session.results.analysis.orbit = Some(OrbitData {
        omega: 3.6,
        phase: vec![(1.1, 0.0); 2],
        poincare: vec![(1.1, 0.0)],
        poincare_xy: vec![(1.1, 0.0)],
        xy: vec![(1.1, 0.0); 2],
        trajectory: vec![(10.0, s), (10.5, s)],
        periodicity: Periodicity::Period(1),
        contact: Default::default(),
        contact_intervals: vec![(10.125, 10.25), (10.375, 10.5)],
    });
    let root = scratch("contact");
    let dir = root.join("out");
    let files = export(&app, &dir, &Completeness::of(&app)).unwrap();
    assert!(
        files.contains(&dir.join("contact_intervals.csv")),
        "{files:?}"
    );
    let csv = std::fs::read_to_string(dir.join("contact_intervals.csv")).unwrap();
    assert_eq!(csv, "start,end\n10.125,10.25\n10.375,10.5\n");
    let _ = std::fs::remove_dir_all(&root);
}
