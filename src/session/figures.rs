//! The session's data as publication figures ([`crate::figure`]): what `rubscope figure` writes
//! and what the explorer's `E` writes of the screen, from the same session data by the same
//! builders, so the two cannot differ. The drawing only sees plain slices; here the session's
//! results are picked out (the shown sweeps, the continued orbits and their marks, the analysis
//! at the cursor, K–ω) and the caption says where they come from.

use crate::analysis::poincare::section_shape;
use crate::analysis::point_analysis::{FloquetAtPoint, OrbitData};
use crate::analysis::sweep::{Direction, Recording};
use crate::figure::{Figure, paper, time_series as time};
use crate::preset::Preset;
use crate::session::regime_band::regime_runs;
use crate::worker::{JobKind, ORBIT_PERIODS};

use super::marks::{Mark, marked, strands};
use super::{JobState, Session, ShownBranches};
use crate::analysis::motion::motion;

/// A figure of the session's data (the names `rubscope figure` takes and `E` writes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FigureName {
    /// The bifurcation diagram (Fig. 2).
    Bifurcation,
    /// The phase portrait with the stroboscopic points (Fig. 3a–c).
    Phase,
    /// The spectrum of r (Fig. 3d–f).
    Spectrum,
    /// The full spectrum of z = x + iy (forward and backward whirl).
    FullSpectrum,
    /// x, y, r and θ̇ over the last periods with the contact intervals.
    Time,
    /// The 0-1 test's p–q walk (Fig. 4a–b).
    Pq,
    /// The 0-1 test's M_c(n) (Fig. 4c–d).
    Msd,
    /// The orbit in the (x, y) plane.
    OrbitXy,
    /// The Floquet multipliers of the orbit at the cursor.
    Floquet,
    /// K against ω (Fig. 5).
    KOmega,
    /// The full-spectrum cascade over the followed sweep.
    Cascade,
    /// Figs. 2–5 at once.
    Paper,
}

impl FigureName {
    /// The name as typed and as the explorer's files are named (`rubscope-<name>-w….svg`).
    pub fn name(self) -> &'static str {
        match self {
            FigureName::Bifurcation => "bifurcation",
            FigureName::Phase => "phase",
            FigureName::Spectrum => "spectrum",
            FigureName::FullSpectrum => "full-spectrum",
            FigureName::Time => "time",
            FigureName::Pq => "pq",
            FigureName::Msd => "msd",
            FigureName::OrbitXy => "orbit-xy",
            FigureName::Floquet => "floquet",
            FigureName::KOmega => "k-omega",
            FigureName::Cascade => "cascade",
            FigureName::Paper => "paper",
        }
    }
}

/// The figures of what the explorer shows now (`E`): the bifurcation diagram (the `shown`
/// sweeps), the figures of the analysis view (`analysis`: one, or the 0-1 test's two) and K–ω,
/// each named, or why it cannot be drawn yet.
pub fn screen_figures(
    session: &Session,
    shown: ShownBranches,
    analysis: &[FigureName],
) -> Vec<(&'static str, Result<Figure, String>)> {
    let origin = session.origin();
    let branch = Some(session.follow);
    let prov = |name| provenance(&session.preset, &origin, branch, name);
    let mut out = vec![(
        FigureName::Bifurcation.name(),
        Ok(bifurcation(session, shown, &prov(FigureName::Bifurcation))),
    )];
    for &name in analysis {
        out.push((name.name(), analysis_figure(session, name, &prov(name))));
    }
    out.push((
        FigureName::KOmega.name(),
        Ok(k_omega(session, &prov(FigureName::KOmega))),
    ));
    if session.cascade_shown {
        let name = FigureName::Cascade;
        out.push((name.name(), cascade(session, &prov(name))));
    }
    out
}

/// One figure of the analysis at the cursor (phase, spectrum, pq, msd, orbit-xy, floquet), or
/// why its data is not there.
pub fn analysis_figure(
    session: &Session,
    name: FigureName,
    provenance: &[String],
) -> Result<Figure, String> {
    Ok(match name {
        FigureName::Phase => paper::phase(&orbit(session)?, provenance),
        FigureName::Spectrum => paper::spectrum(&spectrum(session)?, provenance),
        FigureName::FullSpectrum => paper::full_spectrum(&full_spectrum(session)?, provenance),
        FigureName::Time => time::time_figure(&time_series(session)?, provenance),
        FigureName::Pq => paper::pq(&[zero_one(session)?], provenance),
        FigureName::Msd => paper::msd(&[zero_one(session)?], provenance),
        FigureName::OrbitXy => paper::orbit_xy(&orbit_xy(session)?, provenance),
        FigureName::Floquet => paper::floquet(&floquet(session)?, provenance),
        FigureName::Bifurcation => bifurcation(session, ShownBranches::Both, provenance),
        FigureName::KOmega => k_omega(session, provenance),
        FigureName::Cascade => cascade(session, provenance)?,
        FigureName::Paper => return Err("figure paper is several figures".into()),
    })
}

/// The bifurcation diagram as the explorer draws it: the `shown` sweeps, the continued orbits
/// and their marks (once the family is computed), the cursor.
pub fn bifurcation(session: &Session, shown: ShownBranches, provenance: &[String]) -> Figure {
    let level = session.results.level();
    let range = level.range();
    let sweep = |d: Direction| {
        if shown.shows(d) {
            level.branches[d].points.as_slice()
        } else {
            &[]
        }
    };
    let family = level.family.as_ref();
    let strands: Vec<_> = family
        .iter()
        .flat_map(|f| f.branches.iter().flat_map(strands))
        .collect();
    let marks: Vec<Mark> = family
        .iter()
        .flat_map(|f| f.bifurcations.iter().map(Mark::from))
        .collect();
    let marks: Vec<_> = marked(&marks, range)
        .map(|m| (m.kind, m.param, m.r))
        .collect();
    let orbits_missing = match &session.jobs[JobKind::Orbits] {
        JobState::Failed(why) => Some(format!("their continuation failed ({why})")),
        _ => None,
    };
    // The rub band of each shown sweep, as the explorer draws it under its diagram.
    let bands: Vec<(&'static str, Vec<_>)> = [Direction::Up, Direction::Down]
        .into_iter()
        .filter(|&d| shown.shows(d))
        .map(|d| {
            (
                match d {
                    Direction::Up => "up",
                    Direction::Down => "down",
                },
                regime_runs(&level.branches[d]),
            )
        })
        .filter(|(_, runs)| !runs.is_empty())
        .collect();
    paper::bifurcation(
        sweep(Direction::Up),
        sweep(Direction::Down),
        range,
        &paper::DiagramOverlay {
            strands: &strands,
            marks: &marks,
            cursor: Some(session.cursor()),
            orbits_missing,
            bands: &bands,
        },
        provenance,
    )
}

/// The full-spectrum cascade of the shown level over the followed sweep, with the cursor, or
/// why it is not there.
pub fn cascade(session: &Session, provenance: &[String]) -> Result<Figure, String> {
    let Some(c) = session.results.level().cascade.as_ref() else {
        let why = match &session.jobs[JobKind::Cascade] {
            JobState::Failed(m) => format!("it failed: {m}"),
            _ => "it follows the sweeps".into(),
        };
        return Err(format!("the full-spectrum cascade is not computed ({why})"));
    };
    let branch = session.follow.to_string();
    let data = crate::figure::cascade::CascadeData {
        freq_over_omega: &c.freq_over_omega,
        rows: c
            .rows_of(session.follow)
            .map(|r| (r.omega, r.amplitude.as_slice()))
            .collect(),
        branch: &branch,
        cursor: Some(session.cursor()),
    };
    Ok(crate::figure::cascade::cascade(
        &data,
        c.settings.periods,
        provenance,
    ))
}

/// K against ω on the followed branch (Fig. 5).
pub fn k_omega(session: &Session, provenance: &[String]) -> Figure {
    let level = session.results.level();
    let points: Vec<(f64, f64)> = level
        .k_omega
        .iter()
        .flatten()
        .map(|p| (p.omega, p.k))
        .collect();
    paper::k_omega(
        &points,
        level.range(),
        &session.follow.to_string(),
        session.preset.zero_one.c_count,
        provenance,
    )
}

fn missing(what: &str, session: &Session) -> String {
    format!(
        "no {what} was computed at ω = {} (see rubscope render params)",
        session.cursor()
    )
}

/// The analysis's orbit at the cursor, or the error saying it was not computed.
fn computed_orbit(session: &Session) -> Result<&OrbitData, String> {
    session
        .results
        .analysis
        .orbit
        .as_ref()
        .ok_or_else(|| missing("orbit", session))
}

/// The motion of the analysis's orbit as the explorer names it: "period-k", or, when it is not
/// periodic, "chaotic" or "quasi-periodic" where λ or K tell them apart (else "not periodic").
fn orbit_motion(session: &Session, o: &OrbitData) -> String {
    let a = &session.results.analysis;
    let shape = Some(section_shape(&o.poincare));
    motion(
        o.periodicity,
        shape,
        a.lambda,
        a.zero_one.as_ref().map(|z| z.k),
    )
}

/// The phase portrait's data at the cursor.
pub fn orbit(session: &Session) -> Result<paper::OrbitData<'_>, String> {
    let o = computed_orbit(session)?;
    Ok(paper::OrbitData {
        omega: o.omega,
        phase: &o.phase,
        section: &o.poincare,
        periods: o.poincare.len().min(ORBIT_PERIODS),
        periodicity: orbit_motion(session, o),
    })
}

/// The x–y orbit's data at the cursor.
pub fn orbit_xy(session: &Session) -> Result<paper::OrbitXyData<'_>, String> {
    let o = computed_orbit(session)?;
    Ok(paper::OrbitXyData {
        omega: o.omega,
        xy: &o.xy,
        section: &o.poincare_xy,
        periods: o.poincare_xy.len().min(ORBIT_PERIODS),
        periodicity: orbit_motion(session, o),
    })
}

/// Why the analysis solved no orbit at the cursor, in a few words.
pub fn floquet_failure(session: &Session) -> String {
    match &session.results.analysis.floquet {
        Some(FloquetAtPoint::NotPeriodic) => "the motion there is not periodic".into(),
        Some(FloquetAtPoint::Failed(why)) => why.clone(),
        Some(FloquetAtPoint::Orbit { .. }) | None => "the analysis has not solved it".into(),
    }
}

/// The periodic orbit the explorer's Floquet view shows at the cursor: solved there, else the
/// nearest continued one ([`Session::orbit_at_cursor`]).
pub fn floquet(session: &Session) -> Result<paper::FloquetData<'_>, String> {
    let o = session.orbit_at_cursor().ok_or_else(|| {
        format!(
            "no periodic orbit at ω = {}: {}, and no continued orbit is there",
            session.cursor(),
            floquet_failure(session)
        )
    })?;
    let p = o.point;
    let source = if o.solved {
        format!("solved by Newton on P^{} at this ω", o.period)
    } else {
        format!(
            "the continued orbit nearest the cursor's ω = {}",
            paper::short(session.cursor(), 6)
        )
    };
    Ok(paper::FloquetData {
        omega: p.param,
        period: o.period,
        multipliers: &p.multipliers,
        stable: p.stable,
        mu_max: p.mu_max,
        source,
    })
}

/// The spectrum's data at the cursor.
pub fn spectrum(session: &Session) -> Result<paper::SpectrumData<'_>, String> {
    let s = session
        .results
        .analysis
        .spectrum
        .as_ref()
        .ok_or_else(|| missing("spectrum", session))?;
    Ok(paper::SpectrumData {
        omega: s.omega,
        points: &s.points,
        broadband: s.broadband,
    })
}

/// The full spectrum's data at the cursor (from the same analysis as the spectrum of r).
pub fn full_spectrum(session: &Session) -> Result<paper::FullSpectrumData<'_>, String> {
    let s = session
        .results
        .analysis
        .spectrum
        .as_ref()
        .ok_or_else(|| missing("spectrum", session))?;
    Ok(paper::FullSpectrumData {
        omega: s.omega,
        points: &s.full,
        directivity_1x: s.directivity_1x,
    })
}

/// The time series at the cursor: the last [`time::TIME_PERIODS`] periods of the analysis's
/// orbit (the explorer's Time series view draws the same window of the same orbit).
pub fn time_series(session: &Session) -> Result<time::TimeSeries, String> {
    let o = session
        .results
        .analysis
        .orbit
        .as_ref()
        .ok_or_else(|| missing("orbit", session))?;
    if o.trajectory.is_empty() {
        return Err("the orbit at the cursor has no samples".into());
    }
    Ok(time::time_series(o, time::TIME_PERIODS))
}

/// The 0-1 test's data at the cursor (its walk must exist: a constant r has none).
pub fn zero_one(session: &Session) -> Result<paper::ZeroOneData<'_>, String> {
    let z = session
        .results
        .analysis
        .zero_one
        .as_ref()
        .ok_or_else(|| missing("0-1 test", session))?;
    if z.pq.is_empty() {
        return Err(format!(
            "the 0-1 test at ω = {} has no walk to draw: {}",
            z.omega,
            z.warnings.first().map_or("r is constant", String::as_str)
        ));
    }
    Ok(paper::ZeroOneData {
        omega: z.omega,
        c: z.c,
        pq: &z.pq,
        mc: &z.mc,
        k: z.k,
    })
}

/// The caption lines after the figure's description: where the parameters come from
/// (`origin`: "preset paper", "preset paper with --set mu=0.3", see [`Session::origin`]), the
/// parameters, the sweep, the branch (`None`: started at rest), and (for the 0-1 figures) the
/// test's settings.
pub fn provenance(
    preset: &Preset,
    origin: &str,
    branch: Option<Direction>,
    name: FigureName,
) -> Vec<String> {
    let m = &preset.model;
    let s = &preset.sweep;
    let i = &preset.integrator;
    let z = &preset.zero_one;
    let g = paper::short;
    let start = match (name, branch) {
        (FigureName::Bifurcation, _) => "both sweeps start at rest at their ends".to_string(),
        (_, None) => format!("started at rest at ω = {}", g(m.omega, 4)),
        (FigureName::KOmega | FigureName::Paper, Some(b)) => {
            format!("each ω started from the {b} sweep's state")
        }
        (_, Some(b)) => format!(
            "started from the {b} sweep's state at ω = {}",
            g(m.omega, 4)
        ),
    };
    let mut lines = vec![format!(
        "rubscope {}, {origin}: u = {}, ζ = {}, g′ = {}, μ = {}, ω_s = {}, γ = {}; \
             sweep ω {}–{} in {} steps, {} transient (ended early once periodic to {:e}) and {} \
             recorded periods at each ω ({}); {} rtol = {:e}, atol = {:e}; {start}.",
        env!("CARGO_PKG_VERSION"),
        g(m.u, 6),
        g(m.zeta, 6),
        g(m.g, 6),
        g(m.mu, 6),
        g(m.omega_s, 6),
        g(m.gamma, 6),
        g(s.from, 6),
        g(s.to, 6),
        s.steps,
        s.transient_periods,
        s.settle_tolerance,
        s.record_periods,
        match s.recording {
            Recording::EveryPeriod => "every one integrated",
            _ => "a settled stable cycle repeated",
        },
        format!("{:?}", i.method).to_lowercase(),
        i.rtol,
        i.atol,
    )];
    if matches!(
        name,
        FigureName::Pq | FigureName::Msd | FigureName::KOmega | FigureName::Paper
    ) {
        lines.push(format!(
            "0-1 test: {} samples of r every T/4 after {} periods, n_cut = {}, {} random c ({} range, seed {}).",
            z.samples, z.transient_periods, z.n_cut, z.c_count, z.c_range, z.seed
        ));
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn e_draws_the_panels_on_screen_and_says_what_it_cannot_draw_yet() {
        let session = Session::new(Preset::default());
        let shown = ShownBranches::Both;
        let screen = |view: &[FigureName]| screen_figures(&session, shown, view);
        let names = |view: &[FigureName]| -> Vec<&'static str> {
            screen(view).into_iter().map(|(n, _)| n).collect()
        };
        use FigureName::*;
        assert_eq!(names(&[Phase]), vec!["bifurcation", "phase", "k-omega"]);
        // Nothing computed yet: the diagrams are drawn (empty), the analysis says why not.
        let figs = screen(&[Phase]);
        assert!(figs[0].1.is_ok() && figs[2].1.is_ok());
        let why = figs[1].1.as_ref().err().cloned().unwrap_or_default();
        assert!(why.contains("no orbit"), "{why}");
        assert_eq!(
            names(&[Pq, Msd]),
            vec!["bifurcation", "pq", "msd", "k-omega"]
        );
        assert_eq!(
            names(&[Spectrum]),
            vec!["bifurcation", "spectrum", "k-omega"]
        );
        // The x–y orbit and the Floquet view: drawn once their data is there.
        assert_eq!(
            names(&[OrbitXy]),
            vec!["bifurcation", "orbit-xy", "k-omega"]
        );
        assert!(screen(&[OrbitXy])[1].1.is_err());
        assert_eq!(names(&[Floquet]), vec!["bifurcation", "floquet", "k-omega"]);
        let why = screen(&[Floquet])[1].1.as_ref().err().cloned();
        assert!(why.is_some_and(|w| w.contains("no periodic orbit")));
    }

    /// The figure's rub strips are the explorer's band runs: one thick line per run of the
    /// shown sweep, over the run's ω span, and a dashed one over a backward whirl.
    #[test]
    fn the_figure_draws_the_rub_band_the_explorer_draws() {
        use crate::analysis::contact::ContactStats;
        use crate::analysis::rub::{RubRegime, Whirl};
        use crate::figure::Mark as Drawn;
        use crate::session::store::StepInfo;
        let mut session = Session::new(Preset::default());
        let level = &mut session.results.root;
        let n = level.branches[Direction::Up].steps.len();
        for (i, slot) in level.branches[Direction::Up].steps.iter_mut().enumerate() {
            let omega = 2.0 + 4.5 * i as f64 / (n - 1) as f64;
            let (regime, whirl) = if omega < 3.0 {
                (RubRegime::RestingContact, Whirl::Mixed)
            } else {
                (RubRegime::PartialRub, Whirl::Backward)
            };
            *slot = Some(StepInfo {
                omega,
                periodicity: crate::analysis::poincare::Periodicity::Period(1),
                start: [0.0; 4],
                end: [0.0; 4],
                points: vec![(1.0, 0.0)],
                contact: ContactStats {
                    periods: 1.0,
                    regime,
                    whirl,
                    ..Default::default()
                },
            });
        }
        let runs = regime_runs(&session.results.root.branches[Direction::Up]);
        assert_eq!(runs.len(), 2);
        let fig = bifurcation(&session, ShownBranches::Up, &[]);
        let strips: Vec<_> = fig.panels[0]
            .series
            .iter()
            .filter(|s| matches!(s.mark, Drawn::Line { width: 9, .. }))
            .collect();
        assert_eq!(strips.len(), runs.len());
        for (strip, run) in strips.iter().zip(&runs) {
            assert_eq!((strip.points[0].0, strip.points[1].0), (run.from, run.to));
        }
        assert_eq!(strips[0].label.as_deref(), Some("rub: resting contact"));
        let backward = fig.panels[0]
            .series
            .iter()
            .find(|s| s.label.as_deref() == Some("BACKWARD whirl"))
            .expect("the backward run is flagged");
        assert_eq!(backward.points[0].0, runs[1].from);
        // Under the data (r = 1 here), inside the axis.
        let y = strips[0].points[0].1;
        assert!(y < 1.0 && y > fig.panels[0].y.range.0, "{y}");
        assert!(
            fig.caption
                .join(" ")
                .contains("rub regime along ω of the up sweep")
        );
    }

    #[test]
    fn e_and_figure_bifurcation_draw_the_continued_orbits_their_marks_and_the_cursor() {
        use crate::figure::{Mark as Drawn, Marker};
        use crate::orbit::BifurcationKind;
        let family = crate::session::fixtures::first_doubling_family().clone();
        // The located period doublings, as (ω, r of the first stroboscopic point there),
        // straight from the family.
        let doublings: Vec<(f64, f64)> = family
            .bifurcations
            .iter()
            .filter(|b| b.kind == BifurcationKind::PeriodDoubling)
            .map(|b| (b.param, b.state[0].hypot(b.state[1])))
            .collect();
        assert!(!doublings.is_empty(), "the fixture has its first doubling");
        let mut session = Session::new(Preset::default());
        session.preset.model.omega = 4.55;
        session.results.root.family = Some(family.clone());
        let fig = bifurcation(&session, ShownBranches::Both, &[]);
        let series = &fig.panels[0].series;
        let by_label = |l: &str| series.iter().find(|s| s.label.as_deref() == Some(l));
        let pd = by_label("period doubling (PD)").expect("a PD legend entry");
        assert_eq!(pd.points, doublings);
        assert!(matches!(
            pd.mark,
            Drawn::Points {
                marker: Marker::Diamond,
                ..
            }
        ));
        // Stable parts solid, unstable dashed, each named once in the legend.
        let stable = by_label("stable periodic orbit (continued)").expect("stable");
        let unstable = by_label("unstable periodic orbit (continued)").expect("unstable");
        assert!(matches!(stable.mark, Drawn::Line { dashed: false, .. }));
        assert!(matches!(unstable.mark, Drawn::Line { dashed: true, .. }));
        // Every branch point's r is on some strand (k strands for a period-k branch).
        let on_strands: usize = series
            .iter()
            .filter(|s| s.colour == crate::figure::colour::BLACK)
            .map(|s| s.points.len())
            .sum();
        let branch_points: usize = family
            .branches
            .iter()
            .map(|b| b.points.len() * b.period)
            .sum();
        assert!(
            on_strands >= branch_points,
            "{on_strands} < {branch_points}"
        );
        let cursor = by_label("cursor ω = 4.55").expect("the cursor");
        assert!(cursor.points.iter().all(|p| p.0 == 4.55));
        assert!(
            fig.caption[0].contains("dashed where unstable"),
            "{:?}",
            fig.caption
        );
    }

    #[test]
    fn e_says_the_preset_was_modified_and_what_changed() {
        let mut session = Session::new(Preset::default());
        let caption = |s: &Session| {
            screen_figures(s, ShownBranches::Both, &[FigureName::Phase])[0]
                .1
                .clone()
                .unwrap()
                .caption[1]
                .clone()
        };
        assert!(
            caption(&session).contains("preset paper:"),
            "{}",
            caption(&session)
        );
        session.preset.model.mu = 0.3;
        let text = caption(&session);
        assert!(
            text.contains("preset paper modified in the explorer (μ 0.200 → 0.300)"),
            "{text}"
        );
        assert!(text.contains("μ = 0.3"), "{text}");
    }

    #[test]
    fn e_draws_the_x_y_orbit_and_the_floquet_multipliers_at_the_cursor() {
        use crate::analysis::poincare::Periodicity;
        let mut app = Session::new(Preset::default());
        let w = app.cursor();
        app.results.analysis.omega = w;
        app.results.analysis.orbit = Some(OrbitData {
            omega: w,
            phase: vec![(1.0, 0.0); 3],
            poincare: vec![(1.0, 0.0)],
            poincare_xy: vec![(0.6, -0.8)],
            xy: vec![(0.6, -0.8), (0.0, 1.0), (-0.6, -0.8)],
            trajectory: Vec::new(),
            periodicity: Periodicity::Period(1),
            contact: Default::default(),
            contact_intervals: Vec::new(),
        });
        let screen = |s: &Session, view| {
            screen_figures(s, ShownBranches::Both, &[view])
                .remove(1)
                .1
                .unwrap()
        };
        let fig = screen(&app, FigureName::OrbitXy);
        assert!(
            fig.panels[0].title.contains("period-1"),
            "{}",
            fig.panels[0].title
        );
        let series = &fig.panels[0].series;
        assert_eq!(series[1].points.len(), 3, "the orbit");
        assert_eq!(series[2].points, vec![(0.6, -0.8)], "the section in (x, y)");
        assert!(fig.panels[0].equal_scale);
        // Not periodic, with λ > 0: named as the explorer names it, not "not periodic".
        let mut chaotic = app.results.analysis.orbit.clone().unwrap();
        chaotic.periodicity = Periodicity::NotPeriodic;
        app.results.analysis.orbit = Some(chaotic);
        app.results.analysis.lambda = Some(0.4);
        let title = screen(&app, FigureName::OrbitXy).panels[0].title.clone();
        assert!(title.ends_with("chaotic"), "{title}");
        assert_eq!(app.motion_at_cursor().as_deref(), Some("chaotic"));
        let point = crate::orbit::BranchPoint {
            param: w,
            state: [0.6, -0.8, 0.0, 0.0],
            points: vec![[0.6, -0.8, 0.0, 0.0]],
            r: 1.0,
            stable: true,
            multipliers: [[-0.5, 0.0], [0.2, 0.4], [0.2, -0.4], [0.1, 0.0]],
            mu_max: 0.5,
            min_r: 0.9,
            max_r: 1.0,
            contact_intervals: 1,
        };
        app.results.analysis.floquet = Some(FloquetAtPoint::Orbit {
            period: 1,
            point: point.clone(),
        });
        let fig = screen(&app, FigureName::Floquet);
        let panel = &fig.panels[0];
        assert!(panel.title.contains("period-1"), "{}", panel.title);
        let marks = &panel.series.last().unwrap().points;
        let want: Vec<(f64, f64)> = point.multipliers.iter().map(|m| (m[0], m[1])).collect();
        assert_eq!(
            *marks, want,
            "the multipliers (all within the plot's reach)"
        );
        assert!(
            fig.caption[0].contains("solved by Newton"),
            "{:?}",
            fig.caption
        );
    }

    #[test]
    fn the_full_spectrum_figure_puts_forward_right_and_backward_left() {
        let mut session = Session::new(Preset::default());
        session.results.analysis.spectrum = Some(crate::analysis::point_analysis::SpectrumData {
            omega: 3.6,
            points: vec![(1.0, 0.2)],
            peaks: Vec::new(),
            broadband: 0.0,
            full: vec![(1.0, 0.25, 0.05), (2.0, 1e-6, 1e-2), (5.0, 1.0, 1.0)],
            directivity_1x: Some(2.0 / 3.0),
        });
        let fig = analysis_figure(&session, FigureName::FullSpectrum, &[]).unwrap();
        let panel = &fig.panels[0];
        assert!(panel.title.contains("+0.67"), "{}", panel.title);
        let series = |label: &str| {
            panel
                .series
                .iter()
                .find(|s| s.label.as_deref() == Some(label))
                .map(|s| s.points.clone())
                .unwrap()
        };
        // Beyond 4 f_ω (the 5× bin) is off the plot; backward at −f, in increasing f.
        assert_eq!(series("forward whirl"), vec![(1.0, 0.25), (2.0, 1e-6)]);
        assert_eq!(series("backward whirl"), vec![(-2.0, 1e-2), (-1.0, 0.05)]);
        assert!(
            screen_figures(&session, ShownBranches::Both, &[FigureName::FullSpectrum])[1]
                .1
                .is_ok()
        );
    }
}
