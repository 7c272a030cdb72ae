//! The bifurcation diagram's files (`rubscope sweep`): one CSV row per Poincaré point, or one
//! JSON document with every step.

use std::collections::HashMap;
use std::fmt::Write as _;

use serde_json::json;

use super::contact::{add_contact_keys, contact_csv_values};
use crate::analysis::sweep::{Direction, StepEnding, SweepSettings, SweepStep};
use crate::preset::Preset;

/// How each step ended, by (direction, grid index).
pub type Endings = HashMap<(Direction, usize), StepEnding>;

/// The columns of `rubscope sweep --format csv`: the direction (`up`/`down`), ω, the section
/// point (r, ṙ), `ending`, how the step ended (settled, settled-early, full-transient, or
/// shooting: the transient ran in full without settling and its class is the stable orbit
/// Newton found from the record, whose points are the section's; the JSON's `ending.ended`),
/// and the step's contact statistics, rub regime and whirl
/// ([`super::contact::CONTACT_CSV_COLUMNS`]), on every point of the step.
pub const SWEEP_CSV_HEADER: &str = concat!(
    "direction,omega,r,rdot,ending,",
    "contact_fraction,impacts_per_period,max_penetration,regime,whirl",
    "\n"
);

/// The rows of one step ([`SWEEP_CSV_HEADER`]), one per point of its section, appended to `buf`.
pub fn sweep_csv_rows(buf: &mut String, step: &SweepStep, endings: &Endings) {
    let ending = endings
        .get(&(step.direction, step.index))
        .map_or("", |e: &StepEnding| e.name());
    let contact = contact_csv_values(&step.contact);
    for (r, rdot) in &step.section.points {
        let _ = writeln!(
            buf,
            "{},{},{},{},{ending},{contact}",
            step.direction, step.omega, r, rdot
        );
    }
}

/// `rubscope sweep --format json`: `preset` (with the run's `sweep` settings), `steps` (each with
/// `direction`, `omega`, `periodicity`, `ending` (null if unknown; for a step decided by
/// shooting `{"ended": "shooting", "period", "after", "mu_max", "multipliers"}`, the orbit's
/// least period, the transient's length, its largest |μ| and its Floquet multipliers as
/// [re, im] pairs, largest modulus first), the section's `r` and
/// `rdot` arrays, and the contact keys of [`add_contact_keys`]) and `hysteresis` (the ω ranges where the up and down branches differ, as
/// [from, to] pairs; null unless both directions ran).
pub fn sweep_json(
    preset: &Preset,
    settings: &SweepSettings,
    steps: &[SweepStep],
    endings: &Endings,
    hysteresis: Option<&[(f64, f64)]>,
) -> serde_json::Value {
    let rows: Vec<_> = steps
        .iter()
        .map(|s| {
            let mut row = json!({
                "direction": s.direction.to_string(),
                "omega": s.omega,
                "periodicity": s.periodicity.to_string(),
                "ending": endings.get(&(s.direction, s.index)).copied(),
                "r": s.section.points.iter().map(|p| p.0).collect::<Vec<_>>(),
                "rdot": s.section.points.iter().map(|p| p.1).collect::<Vec<_>>(),
            });
            add_contact_keys(&mut row, &s.contact);
            row
        })
        .collect();
    json!({
        "preset": super::preset_json(preset, Some(settings)),
        "steps": rows,
        "hysteresis": match hysteresis { Some(h) => json!(h), None => json!(null) },
    })
}

/// The explorer's diagram (`e`: `bifurcation.csv`): columns `direction,omega,r,rdot`, one row per
/// distinct section point of each step, `steps` giving (direction, ω, the step's points).
pub fn points_csv<'a>(
    steps: impl IntoIterator<Item = (Direction, f64, &'a [(f64, f64)])>,
) -> String {
    let mut csv = String::from("direction,omega,r,rdot\n");
    for (direction, omega, points) in steps {
        for (r, rdot) in points {
            let _ = writeln!(csv, "{direction},{omega},{r},{rdot}");
        }
    }
    csv
}
