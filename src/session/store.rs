//! The session's computed data, apart from any screen state (as bottom's `DataStore`): the zoom
//! levels with their sweeps per direction, K–ω points and orbit family, and the analysis at the
//! cursor. [`Results::eat`] stores what the worker reports; deciding which reports are current
//! (generations) and what to start next stays with the [`Session`](super::Session).

use crate::analysis::cascade::Cascade;
use crate::analysis::contact::ContactStats;
use crate::analysis::k_sweep::{KPoint, k_grid_indices, k_stride};
use crate::analysis::poincare::{Periodicity, PoincareSection};
use crate::analysis::sweep::{
    Direction, SweepSettings, SweepStep, hysteresis_ranges, sections_differ,
};
use crate::model::State;
use crate::orbit::Family;
use crate::worker::{FloquetAtPoint, OrbitData, Report, SpectrumData, ZeroOneData};

use super::atlas::{AtlasCache, AtlasData};

/// One sweep step as the view needs it.
#[derive(Clone, Debug, PartialEq)]
pub struct StepInfo {
    pub omega: f64,
    pub periodicity: Periodicity,
    /// The state the step started from (the continuation's state at ω).
    pub start: State,
    /// The state the step ended in.
    pub end: State,
    /// The recorded (r, ṙ) points, for export.
    pub points: Vec<(f64, f64)>,
    /// The contact statistics, rub regime and whirl of the recorded periods.
    pub contact: ContactStats,
}

/// One direction of a continuation sweep at one zoom level.
#[derive(Clone, Debug, PartialEq)]
pub struct Branch {
    pub direction: Direction,
    /// By grid index.
    pub steps: Vec<Option<StepInfo>>,
    /// (ω, r) of every distinct stroboscopic point (duplicates of periodic sections removed),
    /// ready for plotting.
    pub points: Vec<(f64, f64)>,
    pub done: usize,
}

impl Branch {
    pub fn new(direction: Direction, steps: usize) -> Self {
        Branch {
            direction,
            steps: vec![None; steps],
            points: Vec::new(),
            done: 0,
        }
    }

    pub fn complete(&self) -> bool {
        self.done == self.steps.len()
    }
}

/// One value per sweep direction, indexed by [`Direction`] (up, then down).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PerDirection<T>(pub [T; 2]);

impl<T> std::ops::Index<Direction> for PerDirection<T> {
    type Output = T;
    fn index(&self, d: Direction) -> &T {
        &self.0[d as usize]
    }
}

impl<T> std::ops::IndexMut<Direction> for PerDirection<T> {
    fn index_mut(&mut self, d: Direction) -> &mut T {
        &mut self.0[d as usize]
    }
}

impl<T> PerDirection<T> {
    /// The values, up then down.
    pub fn iter(&self) -> std::slice::Iter<'_, T> {
        self.0.iter()
    }
}

impl<'a, T> IntoIterator for &'a PerDirection<T> {
    type Item = &'a T;
    type IntoIter = std::slice::Iter<'a, T>;
    fn into_iter(self) -> Self::IntoIter {
        self.0.iter()
    }
}

/// The data of one ω range: the sweeps and the K–ω curve.
#[derive(Clone, Debug, PartialEq)]
pub struct Level {
    /// The sweep grid of this level (the preset's, with the zoomed range).
    pub grid: SweepSettings,
    pub branches: PerDirection<Branch>,
    /// K–ω points, by position in the K grid (see [`Level::k_grid`]).
    pub k_omega: Vec<Option<KPoint>>,
    /// Whether the sweeps began from the parent level's branch states (else from rest).
    pub seeded: bool,
    /// By grid index: whether the up and down sweeps reached different attractors (None until
    /// both have been there).
    pub differ: Vec<Option<bool>>,
    /// The periodic-orbit branches over this level's range, once computed (after the sweeps).
    pub family: Option<Family>,
    /// The full-spectrum cascade over both sweeps, once computed (after them, while shown).
    pub cascade: Option<Cascade>,
}

impl Level {
    /// An empty level over `grid`.
    pub fn new(grid: SweepSettings, seeded: bool) -> Self {
        let k = k_stride(grid.steps);
        Level {
            grid,
            branches: PerDirection([
                Branch::new(Direction::Up, grid.steps),
                Branch::new(Direction::Down, grid.steps),
            ]),
            k_omega: vec![None; grid.steps.div_ceil(k)],
            seeded,
            differ: vec![None; grid.steps],
            family: None,
            cascade: None,
        }
    }

    /// The sweep-grid indices where K is computed ([`k_grid_indices`]).
    pub fn k_grid(&self) -> Vec<usize> {
        k_grid_indices(&self.grid)
    }

    pub fn range(&self) -> (f64, f64) {
        (self.grid.from, self.grid.to)
    }

    /// The grid index nearest ω.
    pub fn nearest_index(&self, omega: f64) -> usize {
        let g = &self.grid;
        if g.steps < 2 {
            return 0;
        }
        let x = (omega - g.from) / (g.to - g.from) * (g.steps - 1) as f64;
        x.round().clamp(0.0, (g.steps - 1) as f64) as usize
    }

    pub fn branch(&self, d: Direction) -> &Branch {
        &self.branches[d]
    }

    /// The same range and seeding with nothing computed.
    fn cleared(&self) -> Level {
        Level::new(self.grid, self.seeded)
    }

    /// The ω ranges where the up and down branches differ (hysteresis).
    pub fn hysteresis(&self) -> Vec<(f64, f64)> {
        hysteresis_ranges(&self.grid, &self.differ)
    }

    /// Store one sweep step (a step already stored, or off the grid, is ignored) and, once both
    /// directions have been at its ω, whether they reached different attractors there.
    fn eat_sweep_step(&mut self, step: SweepStep) {
        let branch = &mut self.branches[step.direction];
        if step.index < branch.steps.len() && branch.steps[step.index].is_none() {
            branch.done += 1;
            branch
                .points
                .extend(distinct_r(&step.section.points).map(|r| (step.omega, r)));
            branch.steps[step.index] = Some(StepInfo {
                omega: step.omega,
                periodicity: step.periodicity,
                start: step.start,
                end: step.end,
                points: step.section.points,
                contact: step.contact,
            });
        }
        if let (Some(Some(u)), Some(Some(d))) = (
            self.branches[Direction::Up].steps.get(step.index),
            self.branches[Direction::Down].steps.get(step.index),
        ) {
            let section = |s: &StepInfo| PoincareSection {
                points: s.points.clone(),
            };
            self.differ[step.index] =
                sections_differ(&section(u), u.periodicity, &section(d), d.periodicity);
        }
    }
}

/// Everything shown for the cursor's ω.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Analysis {
    /// The ω these results are for.
    pub omega: f64,
    /// Whether the run started from the sweep's branch state (else from rest).
    pub from_branch: bool,
    pub orbit: Option<OrbitData>,
    /// The settled periodic orbit solved at `omega`, with its multipliers.
    pub floquet: Option<FloquetAtPoint>,
    pub spectrum: Option<SpectrumData>,
    pub lambda: Option<f64>,
    pub zero_one: Option<ZeroOneData>,
}

/// The distinct r values of a section (to the resolution any plot can show).
fn distinct_r(points: &[(f64, f64)]) -> impl Iterator<Item = f64> {
    let mut r: Vec<f64> = points.iter().map(|p| p.0).collect();
    r.sort_by(f64::total_cmp);
    r.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
    r.into_iter()
}

/// Everything computed: the zoom levels, outermost first, the analysis at the cursor and the
/// chaos atlas.
#[derive(Clone, Debug, PartialEq)]
pub struct Results {
    /// The outermost level: the preset's sweep range.
    pub root: Level,
    /// The zoomed levels inside `root`, outermost first; the last one (else `root`) is shown.
    pub zoomed: Vec<Level>,
    pub analysis: Analysis,
    /// The chaos atlas's rows (once the atlas has been asked for), whatever level is shown.
    pub atlas: Option<AtlasData>,
    /// The rows of the atlases shown before it (another y parameter, λ, size or parameters).
    pub atlas_kept: AtlasCache,
}

impl Results {
    /// Nothing computed yet over `grid`, with the analysis waiting at `omega`.
    pub fn new(grid: SweepSettings, omega: f64) -> Self {
        Results {
            root: Level::new(grid, false),
            zoomed: Vec::new(),
            analysis: Analysis {
                omega,
                ..Default::default()
            },
            atlas: None,
            atlas_kept: AtlasCache::default(),
        }
    }

    /// The shown level.
    pub fn level(&self) -> &Level {
        self.zoomed.last().unwrap_or(&self.root)
    }

    pub fn level_mut(&mut self) -> &mut Level {
        self.zoomed.last_mut().unwrap_or(&mut self.root)
    }

    /// The level the shown one was zoomed from, if zoomed in.
    pub fn parent(&self) -> Option<&Level> {
        match self.zoomed.len() {
            0 => None,
            1 => Some(&self.root),
            n => Some(&self.zoomed[n - 2]),
        }
    }

    /// How many times the shown level is zoomed in from the root.
    pub fn depth(&self) -> usize {
        self.zoomed.len()
    }

    /// Every level, outermost first.
    pub fn levels_mut(&mut self) -> impl Iterator<Item = &mut Level> {
        std::iter::once(&mut self.root).chain(self.zoomed.iter_mut())
    }

    /// Show a new level over `grid` inside the shown one, its sweeps seeded from it.
    pub fn zoom_in(&mut self, grid: SweepSettings) {
        self.zoomed.push(Level::new(grid, true));
    }

    /// Show the parent level again (false: not zoomed in).
    pub fn zoom_out(&mut self) -> bool {
        self.zoomed.pop().is_some()
    }

    /// Forget every level: only the root over `grid` remains, empty.
    pub fn reset(&mut self, grid: SweepSettings) {
        self.root = Level::new(grid, false);
        self.zoomed.clear();
    }

    /// Forget what every level computed, keeping the ranges.
    pub fn clear(&mut self) {
        self.levels_mut().for_each(|l| *l = l.cleared());
    }

    /// Forget the shown level's data (its range stays).
    pub fn clear_shown(&mut self) {
        let l = self.level_mut();
        *l = l.cleared();
    }

    /// Forget every level's K–ω points (they belong to the other branch).
    pub fn clear_k_omega(&mut self) {
        for l in self.levels_mut() {
            l.k_omega.iter_mut().for_each(|k| *k = None);
        }
    }

    /// The sweep step nearest `omega` on the shown level's branch `d`, if computed.
    pub fn step_at(&self, d: Direction, omega: f64) -> Option<&StepInfo> {
        let l = self.level();
        l.branch(d)
            .steps
            .get(l.nearest_index(omega))
            .and_then(|s| s.as_ref())
    }

    /// For a seeded zoomed level: the parent's branch states at the ends of the range, so the
    /// fine sweep continues the branches the outer diagram shows (up from `from`, down from `to`).
    pub fn seed_states(&self) -> Option<[State; 2]> {
        let (parent, here) = (self.parent()?, self.level());
        if !here.seeded {
            return None;
        }
        let up =
            parent.branch(Direction::Up).steps[parent.nearest_index(here.grid.from)].as_ref()?;
        let down =
            parent.branch(Direction::Down).steps[parent.nearest_index(here.grid.to)].as_ref()?;
        Some([up.start, down.start])
    }

    /// A fresh analysis at `omega`, nothing known yet.
    pub fn begin_analysis(&mut self, omega: f64, from_branch: bool) {
        self.analysis = Analysis {
            omega,
            from_branch,
            ..Default::default()
        };
    }

    /// Store the data a worker report carries, in the shown level or the analysis (reports
    /// without data — progress, finished, failed — change nothing here).
    pub fn eat(&mut self, report: Report) {
        match report {
            Report::SweepStep(step) => self.level_mut().eat_sweep_step(*step),
            Report::Orbits(family) => self.level_mut().family = Some(*family),
            Report::Cascade(c) => self.level_mut().cascade = Some(*c),
            Report::Orbit(data) => self.analysis.orbit = Some(*data),
            Report::Floquet(data) => self.analysis.floquet = Some(*data),
            Report::Spectrum(data) => self.analysis.spectrum = Some(*data),
            Report::Lyapunov { lambda, .. } => self.analysis.lambda = Some(lambda),
            Report::ZeroOne(data) => self.analysis.zero_one = Some(*data),
            Report::KPoint { point, grid_index } => {
                // `grid_index` is the K-grid position the request listed for this point.
                if let Some(slot) = self.level_mut().k_omega.get_mut(grid_index) {
                    *slot = Some(point);
                }
            }
            Report::AtlasRow(row) => {
                if let Some(atlas) = &mut self.atlas {
                    atlas.insert(*row);
                }
            }
            Report::SweepFinished { .. }
            | Report::BasinRow { .. }
            | Report::BasinMap { .. }
            | Report::Fractions(_)
            | Report::Progress { .. }
            | Report::Finished
            | Report::Failed { .. } => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::preset::Preset;

    #[test]
    fn the_root_is_shown_until_zoomed_and_cannot_be_zoomed_out_of() {
        let grid = Preset::default().sweep;
        let mut r = Results::new(grid, 3.0);
        assert_eq!(r.depth(), 0);
        assert!(r.parent().is_none() && r.seed_states().is_none());
        assert!(!r.zoom_out(), "the root level has no parent");
        assert_eq!(r.level().range(), (grid.from, grid.to));

        let mut fine = grid;
        (fine.from, fine.to) = (3.0, 3.5);
        r.zoom_in(fine);
        assert_eq!((r.depth(), r.level().range()), (1, (3.0, 3.5)));
        assert_eq!(r.parent().map(Level::range), Some((grid.from, grid.to)));
        let point = KPoint {
            index: 0,
            omega: 3.0,
            k: 0.5,
            summary: [0.5; 5],
            lambda: None,
            warnings: Vec::new(),
            from_cycle: None,
        };
        r.eat(Report::KPoint {
            grid_index: 0,
            point,
        });
        assert!(
            r.level().k_omega[0].is_some(),
            "a K point lands in the shown level"
        );
        assert!(r.root.k_omega.iter().all(Option::is_none));
        r.clear();
        assert!(r.level().k_omega.iter().all(Option::is_none));
        assert!(r.zoom_out());
        assert_eq!((r.depth(), r.level().range()), (0, (grid.from, grid.to)));
    }
}
