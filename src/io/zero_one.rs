//! The 0-1 test for chaos (`rubscope zero-one`) and K against ω along a branch
//! (`rubscope k-sweep`, the paper's Fig. 5): their CSV and JSON files.

use std::fmt::Write as _;

use serde_json::json;

use crate::analysis::k_sweep::KPoint;
use crate::analysis::sweep::{Direction, SweepSettings};
use crate::analysis::zero_one::ZeroOneSettings;
use crate::analysis::zero_one::{self, ZeroOneResult};
use crate::preset::Preset;

/// The columns of `zero-one --format csv`: one row per random c with K_c, and on every row the
/// result K (the median of K_c), its [`zero_one::verdict`] and the warnings (joined by " | ", as
/// one quoted field; empty when there are none), so a script reads K from any row. A constant
/// series, tested with no c, is one row with c and kc empty.
pub const ZERO_ONE_CSV_HEADER: &str = "c,kc,k,verdict,warnings\n";

/// The result as `zero-one --format csv` writes it ([`ZERO_ONE_CSV_HEADER`]).
pub fn zero_one_csv(result: &ZeroOneResult) -> String {
    let warnings = result.warnings.join(" | ");
    let summary = format!(
        "{},{},{}",
        result.k,
        zero_one::verdict(result.k),
        if warnings.is_empty() {
            String::new()
        } else {
            format!("\"{}\"", warnings.replace('"', "\"\""))
        }
    );
    let mut buf = String::from(ZERO_ONE_CSV_HEADER);
    for (c, k) in result.c.iter().zip(&result.kc) {
        let _ = writeln!(buf, "{c},{k},{summary}");
    }
    if result.c.is_empty() {
        let _ = writeln!(buf, ",,{summary}");
    }
    buf
}

/// `zero-one --format json`: `omega` (null for a series from a file), `k`, `verdict`, `kc` and
/// `c` (per random c), `summary` (min, q1, median, q3, max of K_c), `k_loglog` (null if not
/// finite), `warnings`, the settings `samples`, `n_cut`, `seed`, `c_range`, `preset` (as
/// computed at ω; null for a file) and `branch` (null for a file). `computed` is the preset at
/// the run's ω, `branch` its start.
pub fn zero_one_json(
    result: &ZeroOneResult,
    zo: &ZeroOneSettings,
    omega: Option<f64>,
    computed: Option<&Preset>,
    branch: Option<&str>,
) -> serde_json::Value {
    let finite = |v: f64| if v.is_finite() { json!(v) } else { json!(null) };
    json!({
        "omega": omega,
        "k": result.k,
        "verdict": zero_one::verdict(result.k),
        "kc": result.kc,
        "c": result.c,
        "summary": {
            "min": result.summary[0], "q1": result.summary[1], "median": result.summary[2],
            "q3": result.summary[3], "max": result.summary[4],
        },
        "k_loglog": finite(result.k_loglog),
        "warnings": result.warnings,
        "samples": zo.samples,
        "n_cut": zo.n_cut,
        "seed": zo.seed,
        "c_range": zo.c_range.to_string(),
        "preset": match computed {
            Some(p) => super::preset_json(p, None),
            None => json!(null),
        },
        "branch": match branch { Some(b) => json!(b), None => json!(null) },
    })
}

/// `k-sweep --format csv`: columns `omega,k[,lambda],from_cycle`, led by `direction` when both
/// branches are given (`both`), `lambda` with `--lyapunov`; `from_cycle` is the period k whose
/// settled cycle was repeated to the series length, empty where every sample was integrated.
pub fn k_omega_csv(curves: &[(Direction, Vec<KPoint>)], both: bool, lyapunov: bool) -> String {
    let mut buf = String::from(match (both, lyapunov) {
        (false, false) => "omega,k,from_cycle\n",
        (false, true) => "omega,k,lambda,from_cycle\n",
        (true, false) => "direction,omega,k,from_cycle\n",
        (true, true) => "direction,omega,k,lambda,from_cycle\n",
    });
    for (direction, results) in curves {
        for p in results {
            if both {
                let _ = write!(buf, "{direction},");
            }
            let _ = write!(buf, "{},{}", p.omega, p.k);
            if let Some(l) = p.lambda {
                let _ = write!(buf, ",{l}");
            }
            let cycle = p.from_cycle.map(|k| k.to_string()).unwrap_or_default();
            let _ = writeln!(buf, ",{cycle}");
        }
    }
    buf
}

/// `k-sweep --format json`: `preset` (with the continuation grid `grid` as its sweep),
/// `direction` (up, down or both) and `points`, every [`KPoint`] with its `direction`.
pub fn k_omega_json(
    curves: &[(Direction, Vec<KPoint>)],
    preset: &Preset,
    grid: &SweepSettings,
    direction: &str,
) -> serde_json::Value {
    let points: Vec<serde_json::Value> = curves
        .iter()
        .flat_map(|(direction, results)| {
            results.iter().map(move |p| {
                let mut v = serde_json::to_value(p).unwrap_or(json!({}));
                if let Some(o) = v.as_object_mut() {
                    o.insert("direction".into(), json!(direction.to_string()));
                }
                v
            })
        })
        .collect();
    json!({
        "preset": super::preset_json(preset, Some(grid)),
        "direction": direction,
        "points": points,
    })
}

/// The K–ω curve with the spread of K_c over the random c at each ω: columns
/// `omega,k,k_min,k_q1,k_q3,k_max` (the minimum, quartiles and maximum of K_c): the explorer's
/// `k_omega.csv`.
pub fn k_summary_csv<'a>(points: impl IntoIterator<Item = &'a KPoint>) -> String {
    let mut csv = String::from("omega,k,k_min,k_q1,k_q3,k_max\n");
    for p in points {
        let s = p.summary;
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{}",
            p.omega, p.k, s[0], s[1], s[3], s[4]
        );
    }
    csv
}

/// The 0-1 test's walk (p_c(n), q_c(n)) as columns `p,q`: the explorer's `zero_one_pq.csv`.
pub fn pq_csv(pq: &[(f64, f64)]) -> String {
    let mut csv = String::from("p,q\n");
    for (p, q) in pq {
        let _ = writeln!(csv, "{p},{q}");
    }
    csv
}

/// The mean square displacement M_c(n) as columns `n,mc`: the explorer's `zero_one_mc.csv`.
pub fn mc_csv(mc: &[(f64, f64)]) -> String {
    let mut csv = String::from("n,mc\n");
    for (n, m) in mc {
        let _ = writeln!(csv, "{n},{m}");
    }
    csv
}
