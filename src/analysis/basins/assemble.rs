//! The rows of a basin map made one map: their attractors matched into one table
//! ([`Found::same_as`], in row order, so the numbering is the order of first appearance in
//! row-major order), each attractor described once ([`describe`]), and the fractions, the basin
//! entropy and the integrity factors.

use serde::Serialize;

use super::attractor::{AttractorKind, Found};
use super::map::{BasinProblem, BasinRow};
use super::measures::{Entropy, basin_entropy, integrity_factor};
use crate::analysis::atlas::LAMBDA_ZERO;
use crate::analysis::contact::contact_over;
use crate::analysis::lyapunov::LyapunovSettings;
use crate::analysis::run_analyses::lyapunov_of_rotor;
use crate::model::{Params, State};
use crate::orbit::{OrbitSettings, newton_fixed_point};
use crate::simulate::{CancelToken, IntegratorSettings, SimError, Simulation};

/// Periods over which an attractor's rub regime and whirl are measured.
pub const DESCRIBE_PERIODS: usize = 24;

/// An attractor of a map, described.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Attractor {
    pub id: u32,
    pub kind: AttractorKind,
    pub period: Option<usize>,
    /// Its share of the cells (or samples).
    pub fraction: f64,
    pub r_min: Option<f64>,
    pub r_max: Option<f64>,
    /// Its section points: a periodic orbit's k points (polished by Newton where it converged),
    /// an aperiodic set's ≤ 128.
    pub points: Vec<State>,
    /// Floquet multipliers (re, im), largest modulus first, of a periodic orbit Newton converged
    /// on.
    pub multipliers: Option<Vec<[f64; 2]>>,
    /// The largest Lyapunov exponent of an aperiodic attractor.
    pub lambda: Option<f64>,
    /// Decided by shooting from a transient that had not settled: "slowly converging".
    pub slowly_converging: bool,
    /// The rub regime and the whirl over [`DESCRIBE_PERIODS`] periods on it.
    pub regime: Option<String>,
    pub whirl: Option<String>,
    /// A one-line description ("period-2 · partial rub · forward whirl", "dry whip: …").
    pub label: String,
    /// Why a diverged run failed, or an unresolved one's budget.
    pub why: Option<String>,
}

impl Attractor {
    /// A full annular rub in backward whirl: the dry-whip runaway (on the paper's parameters far
    /// inside the stator, r ≈ 1 772, reached from the window's corners at nearly every ω).
    pub fn is_dry_whip(&self) -> bool {
        self.regime.as_deref() == Some("full-annular-rub")
            && self.whirl.as_deref() == Some("backward")
    }
}

/// The rows' attractors as one table: for each row, its attractors' global index.
pub fn match_rows(rows: &[&BasinRow]) -> (Vec<Found>, Vec<Vec<u32>>) {
    let mut table: Vec<Found> = Vec::new();
    let mut maps = Vec::with_capacity(rows.len());
    for row in rows {
        let map = row
            .attractors
            .iter()
            .map(|f| {
                let at = table.iter().position(|g| g.same_as(f)).unwrap_or_else(|| {
                    table.push(f.clone());
                    table.len() - 1
                });
                at as u32
            })
            .collect();
        maps.push(map);
    }
    (table, maps)
}

/// Describe `found` at `params`: a periodic orbit polished by Newton (its multipliers), an
/// aperiodic set's λ (chaotic above [`LAMBDA_ZERO`], quasi-periodic within it), and the rub
/// regime and whirl on it. Only cancellation is an error.
pub fn describe(
    params: &Params,
    integrator: &IntegratorSettings,
    found: &Found,
    id: u32,
    cancel: &CancelToken,
) -> Result<Attractor, SimError> {
    let mut a = Attractor {
        id,
        kind: found.kind,
        period: found.period,
        fraction: 0.0,
        r_min: None,
        r_max: None,
        points: found.points.clone(),
        multipliers: None,
        lambda: None,
        slowly_converging: found.shooting_mu.is_some(),
        regime: None,
        whirl: None,
        label: found.kind.name().to_string(),
        why: found.why.clone(),
    };
    let Some(&start) = found.points.last() else {
        return Ok(a);
    };
    if let (AttractorKind::Periodic, Some(k)) = (found.kind, found.period) {
        match newton_fixed_point(
            params,
            &found.points[0],
            k,
            &OrbitSettings::default(),
            cancel,
        ) {
            Ok(fp) if super::attractor::hausdorff(&fp.points, &found.points) < 1e-3 => {
                a.multipliers = Some(fp.multipliers.to_vec());
                a.points = fp.points;
            }
            Ok(_) => {}
            Err(crate::orbit::OrbitError::Cancelled) => return Err(SimError::Cancelled),
            Err(_) => {}
        }
    }
    if found.kind.is_aperiodic() {
        // δ₀ on the attractor's own scale: far inside the stator (r ≈ 1 800) an absolute 1e-7
        // is below the integrator's error and λ would measure that.
        let lyapunov = LyapunovSettings {
            separation: LyapunovSettings::AT_CURSOR.separation
                * (1.0 + super::attractor::magnitude(&start)),
            ..LyapunovSettings::AT_CURSOR
        };
        match lyapunov_of_rotor(params, integrator, start, 0, &lyapunov, cancel, |_, _| {}) {
            Ok(r) => {
                a.lambda = Some(r.lambda);
                a.kind = if r.lambda > LAMBDA_ZERO {
                    AttractorKind::Chaotic
                } else if r.lambda >= -LAMBDA_ZERO {
                    AttractorKind::QuasiPeriodic
                } else {
                    AttractorKind::Aperiodic
                };
            }
            Err(SimError::Cancelled) => return Err(SimError::Cancelled),
            Err(_) => {}
        }
    }
    let mut sim = Simulation::new(params, integrator, a.points[0]);
    match contact_over(&mut sim, DESCRIBE_PERIODS, cancel) {
        Ok(stats) => {
            a.regime = Some(stats.regime.name().to_string());
            a.whirl = Some(stats.whirl.name().to_string());
        }
        Err(SimError::Cancelled) => return Err(SimError::Cancelled),
        Err(_) => {}
    }
    let polished = Found {
        points: a.points.clone(),
        ..found.clone()
    };
    if let Some((lo, hi)) = polished.r_range() {
        a.r_min = Some(lo);
        a.r_max = Some(hi);
    }
    a.label = label(&a);
    Ok(a)
}

/// "period-2 · partial rub · forward whirl"; a full annular rub in backward whirl is dry whip.
fn label(a: &Attractor) -> String {
    let class = match (a.kind, a.period) {
        (AttractorKind::Periodic, Some(k)) if a.slowly_converging => {
            format!("period-{k} (slowly converging)")
        }
        (AttractorKind::Periodic, Some(k)) => format!("period-{k}"),
        (kind, _) => kind.name().to_string(),
    };
    let mut words = vec![class];
    if let Some(r) = &a.regime {
        words.push(r.replace('-', " "));
    }
    if let Some(w) = &a.whirl {
        words.push(format!("{w} whirl"));
    }
    let text = words.join(" · ");
    if a.is_dry_whip() {
        format!("dry whip: {text}")
    } else {
        text
    }
}

/// A whole basin map, assembled.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BasinMap {
    pub problem: BasinProblem,
    /// Each cell's attractor id, row-major (cell (i, j) at j·nx + i).
    pub labels: Vec<u32>,
    pub attractors: Vec<Attractor>,
    pub entropy: Entropy,
    /// Each attractor's integrity factor, for the attractors with a point whose projection lies
    /// in the window (a slice through the attractor, `--at` its velocities, is the one Lenci &
    /// Rega's measure is meant for: elsewhere the disc is around the point's shadow).
    pub integrity: Vec<(u32, f64)>,
}

/// Assemble the complete rows of `problem` (each row once, any order) into its map.
pub fn assemble(
    problem: &BasinProblem,
    rows: &[&BasinRow],
    cancel: &CancelToken,
) -> Result<BasinMap, SimError> {
    let (nx, ny) = (problem.slice.x.count, problem.slice.y.count);
    let mut rows = rows.to_vec();
    rows.sort_by_key(|r| r.row);
    let (table, maps) = match_rows(&rows);
    let mut labels = vec![0u32; nx * ny];
    for (row, map) in rows.iter().zip(&maps) {
        for (i, &c) in row.cells.iter().enumerate() {
            labels[row.row * nx + i] = map[c as usize];
        }
    }
    let mut attractors = Vec::with_capacity(table.len());
    for (id, found) in table.iter().enumerate() {
        attractors.push(describe(
            &problem.params,
            &problem.integrator,
            found,
            id as u32,
            cancel,
        )?);
    }
    let mut counts = vec![0usize; table.len()];
    for &l in &labels {
        counts[l as usize] += 1;
    }
    for (a, &c) in attractors.iter_mut().zip(&counts) {
        a.fraction = c as f64 / labels.len() as f64;
    }
    let window = |z: &State| {
        let (u, v) = problem.slice.project(z);
        let s = &problem.slice;
        (
            (u - s.x.from) / (s.x.to - s.x.from),
            (v - s.y.from) / (s.y.to - s.y.from),
        )
    };
    let integrity = attractors
        .iter()
        .filter_map(|a| {
            let inside =
                |&(u, v): &(f64, f64)| (0.0..=1.0).contains(&u) && (0.0..=1.0).contains(&v);
            let centres: Vec<(f64, f64)> = a.points.iter().map(window).filter(inside).collect();
            (!centres.is_empty()).then(|| (a.id, integrity_factor(&labels, nx, ny, a.id, &centres)))
        })
        .collect();
    Ok(BasinMap {
        problem: problem.clone(),
        entropy: basin_entropy(&labels, nx, ny),
        labels,
        attractors,
        integrity,
    })
}
