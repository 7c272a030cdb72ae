//! Tests of the atlas file: rows held in memory written as a file a rerun resumes.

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
