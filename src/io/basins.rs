//! The basin map's and the basin fractions' files (`rubscope basins`, the explorer's export).
//!
//! * Map CSV: `X,Y,attractor` with X, Y the slice's axes (`x,y,attractor` on the default
//!   slice, `x,ydot,attractor` on `--y ydot=…`), a line per cell, row by row (y outer, x inner),
//!   the attractor's id of [`BasinMap::attractors`].
//! * Map JSON: `omega`, `slice` (`x`, `y` as COORD=FROM:TO:COUNT, `at`), `attractors` (each `id`,
//!   `kind`, `period`, `fraction`, `r_min`, `r_max`, `points` [[x, y, ẋ, ẏ]…], `multipliers`
//!   [[re, im]…], `lambda`, `slowly_converging`, `regime`, `whirl`, `label`, `why`), `entropy`
//!   (`S_b`, `S_bb`, `box`), `integrity` {id: factor}, `labels` (a list per row of the cells' ids)
//!   and `preset`.
//! * Fractions CSV: `omega,attractor,kind,period,fraction,followed_by`, a line per attractor per
//!   ω (`followed_by`: `up`, `down`, `up+down` or empty — the sweeps whose state at that ω is on
//!   it).
//! * Fractions JSON: `omegas` (each `omega`, `attractors` as above, `followed` {sweep: id}),
//!   `samples`, `seed`, `window`, `preset`.
//! * The rows file of a map being computed, resumed, sharded and merged: [`rows`].

use std::fmt::Write as _;

use serde_json::{Value, json};

use crate::analysis::basins::fractions::{FractionProblem, FractionsAt};
use crate::analysis::basins::{Attractor, BasinMap, Slice};
use crate::preset::Preset;

pub mod rows;

/// The map's CSV header on the default slice (x, y).
pub const BASINS_CSV_HEADER: &str = "x,y,attractor\n";

/// The fractions' CSV header.
pub const FRACTIONS_CSV_HEADER: &str = "omega,attractor,kind,period,fraction,followed_by\n";

/// The map as CSV.
pub fn basins_csv(map: &BasinMap) -> String {
    let s = &map.problem.slice;
    // The columns name the slice's axes (`x,y,attractor` on the default slice).
    let mut out = format!("{},{},attractor\n", s.x.coord.name(), s.y.coord.name());
    for j in 0..s.y.count {
        for i in 0..s.x.count {
            let _ = writeln!(
                out,
                "{},{},{}",
                s.x.value_at(i),
                s.y.value_at(j),
                map.labels[j * s.x.count + i]
            );
        }
    }
    out
}

/// The slice as the files give it.
pub fn slice_json(s: &Slice) -> Value {
    json!({
        "x": s.x.spec(),
        "y": s.y.spec(),
        "at": {"x": s.at[0], "y": s.at[1], "xdot": s.at[2], "ydot": s.at[3]},
    })
}

/// One attractor as the files give it.
pub fn attractor_json(a: &Attractor) -> Value {
    serde_json::to_value(a).unwrap_or(Value::Null)
}

/// The map as JSON.
pub fn basins_json(map: &BasinMap, preset: &Preset) -> Value {
    basins_json_with_preset(map, crate::io::preset_json(preset, None))
}

/// The map as JSON, with `preset` the preset's JSON as [`crate::io::preset_json`] gives it (a
/// merged map takes it from its shards' sidecars).
pub fn basins_json_with_preset(map: &BasinMap, preset: Value) -> Value {
    let s = &map.problem.slice;
    let labels: Vec<&[u32]> = map.labels.chunks(s.x.count).collect();
    let integrity: serde_json::Map<String, Value> = map
        .integrity
        .iter()
        .map(|(id, f)| (id.to_string(), json!(f)))
        .collect();
    json!({
        "omega": map.problem.params.omega,
        "slice": slice_json(s),
        "attractors": map.attractors.iter().map(attractor_json).collect::<Vec<_>>(),
        "entropy": map.entropy,
        "integrity": integrity,
        "labels": labels,
        "settings": map.problem.settings,
        "preset": preset,
    })
}

/// Which sweeps followed attractor `id` at this ω: `up`, `down`, `up+down` or empty.
pub fn followed_by(at: &FractionsAt, id: u32) -> String {
    at.followed
        .iter()
        .filter(|(_, a)| *a == id)
        .map(|(name, _)| name.as_str())
        .collect::<Vec<_>>()
        .join("+")
}

/// The fractions as CSV.
pub fn fractions_csv(all: &[FractionsAt]) -> String {
    let mut out = String::from(FRACTIONS_CSV_HEADER);
    for at in all {
        for a in &at.attractors {
            let period = a.period.map(|k| k.to_string()).unwrap_or_default();
            let _ = writeln!(
                out,
                "{},{},{},{period},{},{}",
                at.omega,
                a.id,
                a.kind.name(),
                a.fraction,
                followed_by(at, a.id)
            );
        }
    }
    out
}

/// The fractions as JSON.
pub fn fractions_json(problem: &FractionProblem, all: &[FractionsAt], preset: &Preset) -> Value {
    json!({
        "omegas": all.iter().map(|at| json!({
            "omega": at.omega,
            "attractors": at.attractors.iter().map(attractor_json).collect::<Vec<_>>(),
            "followed": at.followed.iter().map(|(n, id)| (n.clone(), json!(id))).collect::<serde_json::Map<_, _>>(),
        })).collect::<Vec<_>>(),
        "samples": problem.samples,
        "seed": problem.seed,
        "window": slice_json(&problem.slice),
        "settings": problem.settings,
        "preset": crate::io::preset_json(preset, None),
    })
}
