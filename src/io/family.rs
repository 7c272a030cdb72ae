//! Periodic orbits: the family of branches with their Floquet multipliers and bifurcations
//! (`rubscope continue`, the explorer's `orbits.csv`/`orbits.json`) and one orbit with its
//! multipliers (`rubscope orbit --floquet`, the explorer's `floquet.csv`).

use std::fmt::Write as _;

use serde_json::json;

use crate::model::{Param, State};
use crate::orbit::{Branch as OrbitBranch, Family, FixedPoint};
use crate::preset::Preset;

/// The columns of `rubscope continue --format csv`: one row per stroboscopic point.
pub const FAMILY_CSV_HEADER: &str = "param,period,stable,point,x,y,xdot,ydot,r,mu_max\n";

/// The columns of `rubscope orbit --floquet --format csv` (and the explorer's `floquet.csv`): the
/// family's columns and the four Floquet multipliers μ_j = re + i·im, largest modulus first, on
/// every row of the orbit.
pub const FLOQUET_CSV_HEADER: &str = "omega,period,stable,point,x,y,xdot,ydot,r,mu_max,\
    mu1_re,mu1_im,mu2_re,mu2_im,mu3_re,mu3_im,mu4_re,mu4_im\n";

/// A solved period-k orbit at ω as `rubscope orbit --floquet --format csv` writes it
/// ([`FLOQUET_CSV_HEADER`]): one row per stroboscopic point x_i, ω, k, stable, i, x, y, ẋ, ẏ,
/// r = √(x² + y²), |μ|max, then the multipliers `multipliers` (as
/// [`crate::orbit::shoot::FixedPoint::multipliers`]: (re, im), largest modulus first).
pub fn floquet_csv(
    omega: f64,
    period: usize,
    stable: bool,
    points: &[State],
    mu_max: f64,
    multipliers: &[[f64; 2]; 4],
) -> String {
    let mut mu = String::new();
    for m in multipliers {
        let _ = write!(mu, ",{},{}", m[0], m[1]);
    }
    let mut out = String::from(FLOQUET_CSV_HEADER);
    orbit_csv_rows_ending(&mut out, omega, period, stable, points, mu_max, &mu);
    out
}

/// The rows of a period-k orbit at parameter value `param`, one per stroboscopic point x_i:
/// param, k, stable, i, x, y, ẋ, ẏ, r = √(x² + y²), |μ|max.
pub fn orbit_csv_rows(
    out: &mut String,
    param: f64,
    period: usize,
    stable: bool,
    points: &[State],
    mu_max: f64,
) {
    orbit_csv_rows_ending(out, param, period, stable, points, mu_max, "");
}

/// [`orbit_csv_rows`] with `ending` (already comma-led) appended to every row.
fn orbit_csv_rows_ending(
    out: &mut String,
    param: f64,
    period: usize,
    stable: bool,
    points: &[State],
    mu_max: f64,
    ending: &str,
) {
    for (i, x) in points.iter().enumerate() {
        let _ = writeln!(
            out,
            "{param},{period},{stable},{i},{},{},{},{},{},{mu_max}{ending}",
            x[0],
            x[1],
            x[2],
            x[3],
            x[0].hypot(x[1]),
        );
    }
}

/// A family as `rubscope continue --format csv` writes it ([`FAMILY_CSV_HEADER`]).
pub fn family_csv(family: &Family) -> String {
    let mut s = String::from(FAMILY_CSV_HEADER);
    for b in &family.branches {
        for p in &b.points {
            orbit_csv_rows(&mut s, p.param, b.period, p.stable, &p.points, p.mu_max);
        }
    }
    s
}

/// The four multipliers as [re, im] pairs.
fn multipliers_json(mu: &[[f64; 2]; 4]) -> serde_json::Value {
    json!(mu.iter().map(|m| [m[0], m[1]]).collect::<Vec<_>>())
}

/// A family as `rubscope continue --format json` writes it: `param`, `from`, `to`, `tolerance`,
/// `preset`; `branches` (each `period`, `parent`, `points` — every point's `param`, `state`,
/// `points`, `r`, `stable`, `mu_max`, `multipliers`, `min_r`, `max_r`, `contact_intervals` —
/// and why it ended, `end` and `end_detail`); `bifurcations` (each `type`, `param`, `accuracy`,
/// `period`, `branch`, `state`, `multipliers`, `angle`, `detail`); `dropped` (the orbits the
/// branch cap left out, each `param`, `period`, `state`, `stable`, `source`). The settings:
/// `param` over [`from`, `to`] at `tolerance`, the preset.
pub fn family_json(
    family: &Family,
    param: Param,
    from: f64,
    to: f64,
    tolerance: f64,
    preset: &Preset,
) -> serde_json::Value {
    let branch = |b: &OrbitBranch| {
        json!({
            "period": b.period,
            "parent": b.parent,
            "points": b.points.iter().map(|p| json!({
                "param": p.param,
                "state": p.state,
                "points": p.points,
                "r": p.r,
                "stable": p.stable,
                "mu_max": p.mu_max,
                "multipliers": multipliers_json(&p.multipliers),
                "min_r": p.min_r,
                "max_r": p.max_r,
                "contact_intervals": p.contact_intervals,
            })).collect::<Vec<_>>(),
            "end": b.end.reason(),
            "end_detail": b.end.to_string(),
        })
    };
    json!({
        "param": param.name(),
        "from": from,
        "to": to,
        "tolerance": tolerance,
        "preset": super::preset_json(preset, None),
        "branches": family.branches.iter().map(branch).collect::<Vec<_>>(),
        "bifurcations": family.bifurcations.iter().map(|b| json!({
            "type": b.kind.name(),
            "param": b.param,
            "accuracy": b.accuracy,
            "period": b.period,
            "branch": b.branch,
            "state": b.state,
            "multipliers": multipliers_json(&b.multipliers),
            "angle": b.angle,
            "detail": b.detail,
        })).collect::<Vec<_>>(),
        "dropped": family.dropped,
    })
}

/// `rubscope orbit --floquet` as text: lines `omega`, `period` (stable or unstable, |μ|max),
/// one `point i` line per stroboscopic point (x, y, ẋ, ẏ, r), one `multiplier` line per
/// multiplier (re, im, |μ|), and the contact and Newton summary.
pub fn floquet_text(omega: f64, fp: &FixedPoint) -> String {
    let stable = fp.stable();
    let mut s = String::new();
    let _ = writeln!(s, "omega {}", omega);
    let _ = writeln!(
        s,
        "period {} ({} · {})",
        fp.period,
        if stable { "stable" } else { "unstable" },
        format_args!("|μ|max {:.6}", fp.mu_max())
    );
    for (i, x) in fp.points.iter().enumerate() {
        let _ = writeln!(
            s,
            "point {i}: x {:.12} y {:.12} xdot {:.12} ydot {:.12} r {:.12}",
            x[0],
            x[1],
            x[2],
            x[3],
            x[0].hypot(x[1])
        );
    }
    for m in &fp.multipliers {
        let _ = writeln!(
            s,
            "multiplier {:+.10} {:+.10}i  |μ| {:.10}",
            m[0],
            m[1],
            m[0].hypot(m[1])
        );
    }
    let _ = writeln!(
        s,
        "min r {:.10}, max r {:.10}, contact intervals {}, Newton iterations {}, residual {:.1e}",
        fp.min_r, fp.max_r, fp.contact_intervals, fp.iterations, fp.residual
    );
    s
}

/// `rubscope orbit --floquet=json`: `omega`, `period`, `stable`, `state`, `points`,
/// `multipliers`, `mu_max`, `min_r`, `max_r`, `contact_intervals`, `newton_iterations`,
/// `residual`, `branch` and `preset` (as computed: its model.omega is the ω of this orbit, as
/// `orbit`'s JSON, not the preset's cursor).
pub fn floquet_json(
    omega: f64,
    fp: &FixedPoint,
    branch: &str,
    computed: &Preset,
) -> serde_json::Value {
    json!({
        "omega": omega,
        "period": fp.period,
        "stable": fp.stable(),
        "state": fp.state(),
        "points": fp.points,
        "multipliers": multipliers_json(&fp.multipliers),
        "mu_max": fp.mu_max(),
        "min_r": fp.min_r,
        "max_r": fp.max_r,
        "contact_intervals": fp.contact_intervals,
        "newton_iterations": fp.iterations,
        "residual": fp.residual,
        "branch": branch,
        "preset": super::preset_json(computed, None),
    })
}
