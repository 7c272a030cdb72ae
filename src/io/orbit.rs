//! One orbit after a transient (`rubscope orbit`): the CSV of samples (or of the stroboscopic
//! section with `--poincare`) and the JSON document.

use serde_json::json;

use crate::analysis::contact::ContactStats;
use crate::analysis::poincare::{DEFAULT_TOLERANCE, PoincareSection};
use crate::model::{Polar, State};
use crate::preset::Preset;

/// The CSV header of an orbit's samples (`rubscope orbit`, the explorer's `orbit.csv`): columns
/// `t,x,y,r,rdot,theta`, one row per sample (streamed).
pub const ORBIT_CSV_HEADER: &str = "t,x,y,r,rdot,theta
";

/// One row of [`ORBIT_CSV_HEADER`] for the state `s` at time `t`.
pub fn orbit_csv_row(out: &mut String, t: f64, s: &State) {
    use std::fmt::Write as _;
    let p = Polar::from_state(s);
    let _ = writeln!(out, "{t},{},{},{},{},{}", s[0], s[1], p.r, p.rdot, p.theta);
}

/// `rubscope orbit --format json`: `preset` (as computed, `model.omega` the run's ω), `branch`
/// (rest, up or down), `omega`, `transient_periods`, the sample arrays `t`, `x`, `y`, `r`,
/// `rdot`, `theta`, `periodicity`, the class of the section formed by every
/// `samples_per_period`-th sample (the stroboscopic points), the contact keys of the sampled
/// periods ([`super::contact::add_contact_keys`]: `contact_fraction`, `impacts_per_period`,
/// `max_penetration`, `peak_force`, `friction_energy`, `regime`, `whirl`, …) and
/// `contact_intervals`, the [start, end] times of each contact (the first 10 000;
/// `contact_intervals_dropped` says how many more there were).
pub fn orbit_json(
    computed: &Preset,
    branch: &str,
    omega: f64,
    transient_periods: usize,
    rows: &[(f64, State, Polar)],
    samples_per_period: usize,
    contact: (&ContactStats, &[(f64, f64)], u64),
) -> serde_json::Value {
    let m = samples_per_period;
    let col = |f: &dyn Fn(&(f64, State, Polar)) -> f64| rows.iter().map(f).collect::<Vec<_>>();
    let mut doc = json!({
        "preset": super::preset_json(computed, None),
        "branch": branch,
        "omega": omega,
        "transient_periods": transient_periods,
        "t": col(&|r| r.0),
        "x": col(&|r| r.1[0]),
        "y": col(&|r| r.1[1]),
        "r": col(&|r| r.2.r),
        "rdot": col(&|r| r.2.rdot),
        "theta": col(&|r| r.2.theta),
        "periodicity": PoincareSection {
            points: rows.iter().skip(m - 1).step_by(m).map(|r| (r.2.r, r.2.rdot)).collect()
        }.classify(DEFAULT_TOLERANCE).to_string(),
        "contact_intervals": contact.1,
        "contact_intervals_dropped": contact.2,
    });
    super::contact::add_contact_keys(&mut doc, contact.0);
    doc
}

/// The samples of an orbit as `rubscope orbit` writes them ([`ORBIT_CSV_HEADER`]): the
/// explorer's `orbit.csv`.
pub fn trajectory_csv(trajectory: &[(f64, State)]) -> String {
    let mut csv = String::from(ORBIT_CSV_HEADER);
    for (t, s) in trajectory {
        orbit_csv_row(&mut csv, *t, s);
    }
    csv
}

/// The stroboscopic section as columns `r,rdot`, one row per point: the explorer's
/// `poincare.csv`.
pub fn section_csv(points: &[(f64, f64)]) -> String {
    let mut csv = String::from("r,rdot\n");
    for (r, rdot) in points {
        csv.push_str(&format!("{r},{rdot}\n"));
    }
    csv
}
