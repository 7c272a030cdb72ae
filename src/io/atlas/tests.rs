//! Tests of the atlas file: rows held in memory written as a file a rerun resumes; the contact
//! columns read back, and files written before them refused where they cannot be used.

use serde_json::json;

use super::*;
use crate::analysis::atlas::{AtlasGrid, Axis};
use crate::analysis::sweep::Direction;
use crate::simulate::CancelToken;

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
    let id = identity(&atlas, &preset, AtlasFormat::Csv, None);
    assert_eq!(comparable(&side, true), comparable(&id, true));
    assert_eq!(side["complete"], false);
    assert_eq!(side["rows_done"], json!([0, 2]));
    let scan = scan(&path, &atlas.grid, AtlasFormat::Csv).unwrap();
    assert_eq!(scan.rows.iter().map(|r| r.0).collect::<Vec<_>>(), [0, 2]);
    assert_eq!(scan.valid_len, scan.len);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A 3 × 3 atlas over ω × μ at coarse settings, and a scratch folder.
fn small_atlas(name: &str) -> (Preset, Atlas, std::path::PathBuf) {
    let mut preset = Preset::default();
    preset.sweep.transient_periods = 30;
    preset.sweep.record_periods = 8;
    let grid = AtlasGrid {
        x: Axis::parse("--x", "omega=2.5:4.5:3").unwrap(),
        y: Axis::parse("--y", "mu=0:0.4:3").unwrap(),
    };
    let atlas = Atlas::of_preset(&preset, grid, Direction::Up, None, false);
    let dir = std::env::temp_dir().join(format!("rubscope-atlas-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    (preset, atlas, dir)
}

/// The contact columns round-trip: every cell's class and contact figures read back bit for
/// bit from the CSV and the JSON file, which a rerun resumes; the same file with the columns
/// before the contact ones (an earlier rubscope's) is read by class, but resuming and merging it
/// are one-line errors that say why, and it is left as it was.
#[test]
fn the_contact_columns_round_trip_and_an_old_file_is_refused() {
    let (preset, atlas, dir) = small_atlas("contact");
    let cancel = CancelToken::new();
    let rows: Vec<AtlasRow> = (0..3).map(|j| atlas.row(j, &cancel).unwrap()).collect();
    let want: Vec<Option<crate::analysis::atlas::CellSummary>> = rows
        .iter()
        .flat_map(|r| r.cells.iter().map(|c| Some(c.summary())))
        .collect();
    assert!(want.iter().all(|c| c.unwrap().contact.is_some()));
    // The paper's low speed ω = 2.5: the rotor stays pressed into the stator (every
    // stroboscopic r above 1), so in contact all the time, without going round: resting contact.
    // Everywhere the deepest penetration is at least the deepest stroboscopic point's.
    for row in &rows {
        for c in &row.cells {
            let k = c.contact.unwrap();
            let (lo, hi) = c.r_range.unwrap();
            assert!(k.max_penetration >= hi - 1.0 - 1e-12, "{c:?}");
            if c.x == 2.5 {
                assert!(lo > 1.0, "{c:?}");
                assert_eq!(k.contact_fraction, 1.0, "{c:?}");
                assert_eq!(k.regime, crate::analysis::rub::RubRegime::RestingContact);
            } else {
                assert!(k.contact_fraction < 1.0, "{c:?}");
            }
        }
    }
    let grid = &atlas.grid;
    let csv = dir.join("atlas.csv");
    write_csv_with_sidecar(&csv, &atlas, &preset, &rows.iter().collect::<Vec<_>>()).unwrap();
    let json = dir.join("atlas.json");
    let lines: String = rows.iter().map(AtlasRow::to_json_line).collect();
    std::fs::write(&json, lines).unwrap();
    for (path, format) in [(&csv, AtlasFormat::Csv), (&json, AtlasFormat::Json)] {
        let (cells, legacy) = read_cells(path, grid, format).unwrap();
        assert!(!legacy);
        assert_eq!(cells, want, "{format:?}");
    }
    // A rerun of the same command resumes the CSV: every row is done.
    let id = identity(&atlas, &preset, AtlasFormat::Csv, None);
    let resume_it = |path: &std::path::Path| {
        let mut file = std::fs::OpenOptions::new().append(true).open(path).unwrap();
        resume(
            &mut file,
            path,
            &id,
            grid,
            AtlasFormat::Csv,
            (0, 1),
            3,
            &|_| {},
        )
    };
    assert_eq!(resume_it(&csv).unwrap().done, [0, 1, 2]);

    // The file as an earlier rubscope wrote it: the eight columns before the contact ones.
    let text = std::fs::read_to_string(&csv).unwrap();
    let old: String = text
        .lines()
        .map(|l| l.split(',').take(8).collect::<Vec<_>>().join(",") + "\n")
        .collect();
    assert!(old.starts_with(crate::analysis::atlas::LEGACY_CSV_HEADER));
    std::fs::write(&csv, &old).unwrap();
    let (cells, legacy) = read_cells(&csv, grid, AtlasFormat::Csv).unwrap();
    assert!(legacy);
    let classes = |v: &[Option<crate::analysis::atlas::CellSummary>]| {
        v.iter().map(|c| c.map(|c| c.class)).collect::<Vec<_>>()
    };
    assert_eq!(classes(&cells), classes(&want));
    assert!(cells.iter().all(|c| c.unwrap().contact.is_none()));
    let e = resume_it(&csv).err().unwrap();
    assert!(
        e.contains("predates the contact columns") && !e.contains('\n'),
        "{e}"
    );
    let e = merge(std::slice::from_ref(&csv), &dir.join("merged.csv")).unwrap_err();
    assert!(
        e.contains("predates the contact columns") && !e.contains('\n'),
        "{e}"
    );
    assert_eq!(std::fs::read_to_string(&csv).unwrap(), old);
    assert!(!dir.join("merged.csv").exists());
    // JSON rows without the contact keys: read by class, marked as old.
    let old_json: String = rows
        .iter()
        .map(|r| {
            let mut v: serde_json::Value = serde_json::from_str(&r.to_json_line()).unwrap();
            for c in v["cells"].as_array_mut().unwrap() {
                let c = c.as_object_mut().unwrap();
                for key in ["contact_fraction", "max_penetration", "regime", "whirl"] {
                    c.remove(key);
                }
            }
            v.to_string() + "\n"
        })
        .collect();
    std::fs::write(&json, &old_json).unwrap();
    let (cells, legacy) = read_cells(&json, grid, AtlasFormat::Json).unwrap();
    assert!(legacy);
    assert_eq!(classes(&cells), classes(&want));
    // Mixed: an old row after a new one is no row of this atlas.
    let mixed = rows[0].to_json_line() + old_json.lines().nth(1).unwrap() + "\n";
    std::fs::write(&json, mixed).unwrap();
    let e = scan(&json, grid, AtlasFormat::Json).err().unwrap();
    assert!(e.contains("with and without the contact keys"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Edited contact columns are refused as any edited cell: a fraction outside [0, 1], a
/// negative or infinite penetration, an unknown regime or whirl, the columns partly empty or
/// filled on a cell that recorded nothing.
#[test]
fn edited_contact_columns_are_not_cells_of_the_atlas() {
    let ok = |f: &str, p: &str, r: &str, w: &str, recorded| {
        let n = |v: &str| {
            if v.is_empty() {
                Ok(None)
            } else {
                v.parse::<f64>().map(Some).map_err(|_| ())
            }
        };
        let t = |v: &str| (!v.is_empty()).then(|| v.to_string());
        check_contact([n(f), n(p)], [t(r), t(w)], recorded)
    };
    let c = ok("0.25", "0.003", "partial-rub", "backward", true)
        .unwrap()
        .unwrap();
    assert_eq!(c.regime, crate::analysis::rub::RubRegime::PartialRub);
    assert_eq!(c.whirl, crate::analysis::rub::Whirl::Backward);
    assert_eq!(ok("", "", "", "", false).unwrap(), None);
    for (f, p, r, w, recorded, why) in [
        ("1.5", "0", "partial-rub", "forward", true, "not in [0, 1]"),
        (
            "0.5",
            "-1",
            "partial-rub",
            "forward",
            true,
            "max_penetration",
        ),
        (
            "0.5",
            "inf",
            "partial-rub",
            "forward",
            true,
            "max_penetration",
        ),
        ("0.5", "0", "rubbing", "forward", true, "regime"),
        ("0.5", "0", "partial-rub", "sideways", true, "whirl"),
        ("0.5", "", "partial-rub", "forward", true, "partly empty"),
        ("x", "0", "partial-rub", "forward", true, "not a number"),
        (
            "0.5",
            "0",
            "partial-rub",
            "forward",
            false,
            "recorded nothing",
        ),
        ("", "", "", "", true, "without its contact figures"),
    ] {
        let e = ok(f, p, r, w, recorded).unwrap_err();
        assert!(e.contains(why), "{f},{p},{r},{w}: {e}");
    }
}
