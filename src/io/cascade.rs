//! The full-spectrum cascade over speed (`rubscope cascade`, the explorer's `cascade.csv`): its
//! CSV and JSON files. The rows are [`analysis::cascade`](crate::analysis::cascade)'s: the
//! amplitude of the full spectrum of z = x + iy at each signed f/ω = k/P, k = ±1 … ±K (forward
//! whirl positive, backward negative), at every ω of the sweep.
//!
//! The 0 bin is **not** included (it is the orbit's centre, removed before the transform; the
//! JSON gives each row's `centre`).

use std::fmt::Write as _;

use serde_json::json;

use crate::analysis::cascade::{Cascade, CascadeRow};
use crate::analysis::sweep::SweepSettings;
use crate::preset::Preset;

/// The CSV header of a cascade of one sweep direction.
pub const CASCADE_CSV_HEADER: &str = "omega,freq_over_omega,amplitude\n";

/// The CSV header of a cascade of both directions (`--direction both`).
pub const CASCADE_CSV_HEADER_DIRECTIONS: &str = "direction,omega,freq_over_omega,amplitude\n";

/// The header for a cascade with or without the direction column.
pub fn cascade_csv_header(with_direction: bool) -> &'static str {
    if with_direction {
        CASCADE_CSV_HEADER_DIRECTIONS
    } else {
        CASCADE_CSV_HEADER
    }
}

/// The CSV lines of one row: one line per bin, f/ω ascending (backward first), led by the
/// direction when `with_direction`.
pub fn cascade_csv_rows(
    out: &mut String,
    row: &CascadeRow,
    freq_over_omega: &[f64],
    with_direction: bool,
) {
    for (f, a) in freq_over_omega.iter().zip(&row.amplitude) {
        if with_direction {
            let _ = write!(out, "{},", row.direction);
        }
        let _ = writeln!(out, "{},{f},{a}", row.omega);
    }
}

/// The whole cascade as CSV: the header, then every row in the cascade's order (the sweep's
/// visiting order, up before down).
pub fn cascade_csv(c: &Cascade, with_direction: bool) -> String {
    let mut buf = String::from(cascade_csv_header(with_direction));
    for row in &c.rows {
        cascade_csv_rows(&mut buf, row, &c.freq_over_omega, with_direction);
    }
    buf
}

/// `rubscope cascade --format json`: `window`, `periods`, `samples_per_period`, the shared grid
/// `freq_over_omega` (signed, ascending, no 0), `rows` (each `direction`, `index` in the sweep's
/// grid, `omega`, `centre` [x̄, ȳ] and `amplitude` on the grid) and `preset` (with the run's
/// sweep grid).
pub fn cascade_json(c: &Cascade, preset: &Preset, sweep: &SweepSettings) -> serde_json::Value {
    let rows: Vec<_> = c
        .rows
        .iter()
        .map(|r| {
            json!({
                "direction": r.direction.to_string(),
                "index": r.index,
                "omega": r.omega,
                "centre": [r.centre.0, r.centre.1],
                "amplitude": r.amplitude,
            })
        })
        .collect();
    json!({
        "window": c.settings.window.to_string(),
        "periods": c.settings.periods,
        "samples_per_period": c.settings.samples_per_period,
        "freq_over_omega": c.freq_over_omega,
        "rows": rows,
        "preset": super::preset_json(preset, Some(sweep)),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::cascade::{CASCADE_SPECTRUM, CascadeRow};
    use crate::analysis::sweep::Direction;

    fn tiny() -> Cascade {
        let row = |direction, index, omega: f64| CascadeRow {
            direction,
            index,
            omega,
            centre: (0.0, -1.5),
            amplitude: vec![0.25, 0.0, 0.5, 1.0],
        };
        Cascade {
            settings: CASCADE_SPECTRUM,
            freq_over_omega: vec![-1.0, -0.5, 0.5, 1.0],
            rows: vec![row(Direction::Up, 0, 2.0), row(Direction::Down, 1, 2.5)],
        }
    }

    #[test]
    fn csv_has_a_line_per_omega_and_bin_backward_negative() {
        let csv = cascade_csv(&tiny(), false);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], "omega,freq_over_omega,amplitude");
        assert_eq!(lines.len(), 1 + 2 * 4);
        assert_eq!(lines[1], "2,-1,0.25");
        assert_eq!(lines[4], "2,1,1");
        assert_eq!(lines[5], "2.5,-1,0.25");
        let both = cascade_csv(&tiny(), true);
        assert!(both.starts_with("direction,omega,freq_over_omega,amplitude\nup,2,-1,0.25\n"));
        assert!(both.ends_with("down,2.5,1,1\n"));
    }

    #[test]
    fn json_carries_the_grid_rows_and_settings() {
        let preset = Preset::load("paper").unwrap().0;
        let j = cascade_json(&tiny(), &preset, &preset.sweep);
        assert_eq!(j["freq_over_omega"].as_array().unwrap().len(), 4);
        assert_eq!(j["rows"][1]["direction"], "down");
        assert_eq!(j["rows"][1]["omega"], 2.5);
        assert_eq!(j["rows"][0]["amplitude"][3], 1.0);
        assert_eq!(j["rows"][0]["centre"][1], -1.5);
        assert_eq!(j["periods"], 32);
        assert_eq!(j["window"], "hann");
        assert!(j["preset"]["model"].is_object());
    }
}
