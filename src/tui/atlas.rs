//! The explorer's chaos atlas: the rows computed so far ([`AtlasData`], results) and what the
//! atlas view shows ([`AtlasView`]: whether it is open, the y parameter, λ per cell, the 2-D
//! cursor, the grid size fitted to the panel).
//!
//! The atlas is x = ω over the preset's sweep range × y = one of
//! [`Y_CHOICES`](rubscope::worker::atlas::Y_CHOICES) (μ first), each row a continuation in ω on
//! the followed branch, computed by the worker's atlas job only while the view is open (it is
//! the costliest job, and nobody should pay for a map they are not looking at). Its rows are
//! kept when the view closes, and reopening it computes only the missing ones. Moving the cursor
//! or applying a cell (ω and y from the cell) does not change what the atlas computes
//! ([`explorer_atlas`] ignores the two parameters it varies); any other change does (another y
//! parameter, λ on or off, another size, branch or parameter), and the rows of the atlas it
//! asks for are shown instead: none for a new one, those computed before for one seen earlier
//! ([`AtlasCache`] keeps the last few), of which only the missing rows are computed.

use rubscope::analysis::atlas::{Atlas, AtlasGrid, AtlasRow, Axis, Cell, CellClass};
use rubscope::analysis::atlas::{parameter, set_parameter};
use rubscope::analysis::sweep::Direction;
use rubscope::preset::Preset;
use rubscope::worker::atlas::{Y_CHOICES, YChoice, explorer_atlas, grid, row_order};

/// The rows of one atlas as they arrive.
#[derive(Clone, Debug, PartialEq)]
pub struct AtlasData {
    atlas: Atlas,
    /// By y index.
    rows: Vec<Option<AtlasRow>>,
    /// The class of every cell, row-major (`classes[j * x.count + i]`), `None` where the row is
    /// not in yet: what the map draws, kept ready so a frame allocates nothing.
    classes: Vec<Option<CellClass>>,
    done: usize,
}

impl AtlasData {
    /// No rows yet of `atlas`.
    pub fn new(atlas: Atlas) -> AtlasData {
        let (nx, ny) = (atlas.grid.x.count, atlas.grid.y.count);
        AtlasData {
            atlas,
            rows: vec![None; ny],
            classes: vec![None; nx * ny],
            done: 0,
        }
    }

    /// What these rows are rows of.
    pub fn atlas(&self) -> &Atlas {
        &self.atlas
    }

    pub fn grid(&self) -> &AtlasGrid {
        &self.atlas.grid
    }

    /// Take a finished row; one that is not of this grid (index or length) or already in is
    /// ignored. Returns whether it was taken.
    pub fn insert(&mut self, row: AtlasRow) -> bool {
        let nx = self.atlas.grid.x.count;
        let j = row.index;
        if row.cells.len() != nx || self.rows.get(j).is_none_or(Option::is_some) {
            return false;
        }
        for (slot, cell) in self.classes[j * nx..(j + 1) * nx]
            .iter_mut()
            .zip(&row.cells)
        {
            *slot = Some(cell.class);
        }
        self.rows[j] = Some(row);
        self.done += 1;
        true
    }

    /// Rows in so far.
    pub fn rows_done(&self) -> usize {
        self.done
    }

    pub fn complete(&self) -> bool {
        self.done == self.rows.len()
    }

    /// The cell classes, row-major, `None` where not computed.
    pub fn classes(&self) -> &[Option<CellClass>] {
        &self.classes
    }

    /// Cell (i, j), once its row is in.
    pub fn cell(&self, i: usize, j: usize) -> Option<&Cell> {
        self.rows.get(j)?.as_ref()?.cells.get(i)
    }

    /// The rows still to compute, coarse to fine.
    pub fn missing_rows(&self) -> Vec<usize> {
        let done: Vec<bool> = self.rows.iter().map(Option::is_some).collect();
        row_order(&done)
    }

    /// The rows in, in row order.
    pub fn rows(&self) -> impl Iterator<Item = &AtlasRow> {
        self.rows.iter().flatten()
    }
}

/// The rows of the atlases shown before the current one, most recent last, at most
/// [`AtlasCache::CAPACITY`] of them: switching back to one (its y parameter, λ, grid, branch
/// and parameters, i.e. the same [`Atlas`]) shows its rows at once.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AtlasCache {
    kept: Vec<AtlasData>,
}

impl AtlasCache {
    /// Every y parameter with λ on and off: a session's switching back and forth fits (each
    /// entry is a panel's worth of cells, some 10⁴ at most).
    pub const CAPACITY: usize = 2 * Y_CHOICES.len();

    /// Keep `data` for later (if it has rows), replacing an earlier copy of the same atlas; the
    /// oldest goes beyond [`Self::CAPACITY`].
    pub fn keep(&mut self, data: AtlasData) {
        if data.rows_done() == 0 {
            return;
        }
        self.kept.retain(|d| d.atlas() != data.atlas());
        self.kept.push(data);
        if self.kept.len() > Self::CAPACITY {
            self.kept.remove(0);
        }
    }

    /// Take out the rows kept of `atlas`, if any.
    pub fn take(&mut self, atlas: &Atlas) -> Option<AtlasData> {
        let i = self.kept.iter().position(|d| d.atlas() == atlas)?;
        Some(self.kept.remove(i))
    }
}

/// What the atlas view shows.
#[derive(Clone, Debug, PartialEq)]
pub struct AtlasView {
    /// Whether the atlas replaces the bifurcation diagram (and its job runs).
    pub shown: bool,
    /// Index of the y parameter in [`Y_CHOICES`].
    pub y: usize,
    /// Estimate λ in every cell, so chaotic and quasi-periodic cells are told apart (1000
    /// periods of two trajectories per cell: some fifteen times the work of the classes alone).
    pub lyapunov: bool,
    /// (x index, y index) of the cursor.
    pub cursor: (usize, usize),
    /// (x count, y count): the grid that fills the panel, fitted when the view opens.
    pub size: (usize, usize),
}

impl Default for AtlasView {
    fn default() -> Self {
        AtlasView {
            shown: false,
            y: 0,
            lyapunov: false,
            cursor: (0, 0),
            size: (48, 16),
        }
    }
}

/// What the atlas job should do after a change (see [`AtlasView::plan`]).
#[derive(Clone, Debug, PartialEq)]
pub enum Plan {
    /// Leave it as it is (running on current data, or idle with nothing to do).
    Keep,
    /// Start a new generation computing `rows` of `atlas` (this also stops a stale one).
    Start { atlas: Box<Atlas>, rows: Vec<usize> },
    /// Stop the running job (the view closed); the rows in are kept.
    Stop,
    /// Every row of the atlas shown is in (kept from before): stop a job still running on
    /// another, and compute nothing.
    Complete,
}

/// The index of the grid value of `axis` nearest `v`.
fn nearest(axis: &Axis, v: f64) -> usize {
    if axis.count < 2 || !v.is_finite() {
        return 0;
    }
    let t = (v - axis.from) / (axis.to - axis.from) * (axis.count - 1) as f64;
    t.round().clamp(0.0, (axis.count - 1) as f64) as usize
}

impl AtlasView {
    /// The y parameter.
    pub fn choice(&self) -> &'static YChoice {
        &Y_CHOICES[self.y % Y_CHOICES.len()]
    }

    /// The atlas these settings ask for with `preset`'s parameters, continued in `direction`.
    pub fn wanted(&self, preset: &Preset, direction: Direction) -> Atlas {
        let (nx, ny) = self.size;
        explorer_atlas(
            preset,
            grid(preset, self.choice(), nx, ny),
            direction,
            self.lyapunov,
        )
    }

    /// Bring `data` in line with what the view asks for on `preset` and `direction` (the rows
    /// of another atlas go into `kept`, and those kept of the wanted one come out of it; the
    /// cursor then goes to the cell of the current parameters), and say what the job must do,
    /// `running` telling whether it runs now. The atlas runs only while the view is shown.
    pub fn plan(
        &mut self,
        data: &mut Option<AtlasData>,
        kept: &mut AtlasCache,
        preset: &Preset,
        direction: Direction,
        running: bool,
    ) -> Plan {
        let wanted = self.wanted(preset, direction);
        let stale = data.as_ref().is_none_or(|d| d.atlas() != &wanted);
        if stale {
            self.place_cursor(&wanted.grid, preset);
            let now = kept.take(&wanted).unwrap_or_else(|| AtlasData::new(wanted));
            if let Some(before) = data.replace(now) {
                kept.keep(before);
            }
        }
        let Some(d) = data.as_ref() else {
            return Plan::Keep;
        };
        match (self.shown, running) {
            (false, true) => Plan::Stop,
            (false, false) => Plan::Keep,
            (true, true) if !stale => Plan::Keep,
            (true, false) if !stale && d.complete() => Plan::Keep,
            (true, _) if d.complete() => Plan::Complete,
            (true, _) => Plan::Start {
                atlas: Box::new(d.atlas().clone()),
                rows: d.missing_rows(),
            },
        }
    }

    /// Put the cursor on the cell nearest `preset`'s ω and y parameter.
    pub fn place_cursor(&mut self, grid: &AtlasGrid, preset: &Preset) {
        self.cursor = (
            nearest(&grid.x, preset.model.omega),
            nearest(&grid.y, parameter(&preset.model, &grid.y.name)),
        );
    }

    /// Move the cursor by `dx` columns and `dy` rows (up is +), staying on the grid.
    pub fn move_cursor(&mut self, grid: &AtlasGrid, dx: i64, dy: i64) {
        let step = |at: usize, d: i64, n: usize| {
            (at as i64 + d).clamp(0, n.saturating_sub(1) as i64) as usize
        };
        self.cursor = (
            step(self.cursor.0, dx, grid.x.count),
            step(self.cursor.1, dy, grid.y.count),
        );
    }

    /// (ω, y value) at the cursor.
    pub fn at_cursor(&self, grid: &AtlasGrid) -> (f64, f64) {
        (
            grid.x.value_at(self.cursor.0),
            grid.y.value_at(self.cursor.1),
        )
    }

    /// `preset` with ω and the y parameter of the cell under the cursor, or why not.
    pub fn apply(&self, grid: &AtlasGrid, preset: &Preset) -> Result<Preset, String> {
        let (x, y) = self.at_cursor(grid);
        let mut p = preset.clone();
        p.model = set_parameter(&p.model, &grid.x.name, x);
        p.model = set_parameter(&p.model, &grid.y.name, y);
        p.validate().map_err(|e| e.to_string())?;
        Ok(p)
    }

    /// The next y parameter of [`Y_CHOICES`].
    pub fn next_y(&mut self) {
        self.y = (self.y + 1) % Y_CHOICES.len();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rubscope::analysis::atlas::CellClass;

    fn row(atlas: &Atlas, j: usize, class: CellClass) -> AtlasRow {
        AtlasRow {
            index: j,
            y: atlas.grid.y.value_at(j),
            cells: (0..atlas.grid.x.count)
                .map(|i| Cell {
                    x: atlas.grid.x.value_at(i),
                    class,
                    r_range: Some((1.0, 1.0)),
                    lambda: None,
                    k: None,
                    failure: None,
                })
                .collect(),
        }
    }

    fn view(nx: usize, ny: usize) -> AtlasView {
        AtlasView {
            size: (nx, ny),
            ..Default::default()
        }
    }

    #[test]
    fn rows_land_in_place_once_and_foreign_rows_are_ignored() {
        let atlas = view(4, 10).wanted(&Preset::default(), Direction::Up);
        let mut data = AtlasData::new(atlas.clone());
        assert_eq!(data.missing_rows()[..2], [0, 8]);
        assert!(data.insert(row(&atlas, 8, CellClass::Chaotic)));
        assert!(
            !data.insert(row(&atlas, 8, CellClass::Periodic(1))),
            "twice"
        );
        assert!(
            !data.insert(row(&atlas, 10, CellClass::Chaotic)),
            "off the grid"
        );
        let mut short = row(&atlas, 2, CellClass::Chaotic);
        short.cells.pop();
        assert!(!data.insert(short), "too few cells");
        assert_eq!(data.rows_done(), 1);
        assert!(!data.complete());
        assert_eq!(data.classes()[8 * 4..9 * 4], [Some(CellClass::Chaotic); 4]);
        assert!(data.classes()[..8 * 4].iter().all(Option::is_none));
        assert_eq!(data.cell(3, 8).unwrap().class, CellClass::Chaotic);
        assert!(data.cell(3, 7).is_none());
        assert!(!data.missing_rows().contains(&8));
        for j in data.missing_rows() {
            data.insert(row(&atlas, j, CellClass::Periodic(1)));
        }
        assert!(data.complete());
        let order: Vec<usize> = data.rows().map(|r| r.index).collect();
        assert_eq!(order, (0..10).collect::<Vec<_>>());
    }

    #[test]
    fn the_cursor_maps_to_the_cells_omega_and_y_and_applies_both() {
        let preset = Preset::default(); // ω = 3.6, μ = 0.2, sweep 2 … 6.5
        let mut v = view(10, 5); // ω 2, 2.5, …, 6.5; μ 0, 0.1, …, 0.4
        let g = v.wanted(&preset, Direction::Up).grid;
        v.place_cursor(&g, &preset);
        // ω = 3.6 is nearest 3.5 (index 3); μ = 0.2 is index 2.
        assert_eq!(v.cursor, (3, 2));
        assert_eq!(v.at_cursor(&g), (3.5, 0.2));
        v.move_cursor(&g, 2, 1);
        assert_eq!(v.at_cursor(&g), (4.5, 0.30000000000000004));
        v.move_cursor(&g, 100, -100);
        assert_eq!(v.cursor, (9, 0));
        assert_eq!(v.at_cursor(&g), (6.5, 0.0));
        let p = v.apply(&g, &preset).unwrap();
        assert_eq!((p.model.omega, p.model.mu), (6.5, 0.0));
        assert_eq!(p.model.gamma, preset.model.gamma);
        // Applying a cell does not change the atlas: its rows stay valid.
        assert_eq!(
            v.wanted(&p, Direction::Up),
            v.wanted(&preset, Direction::Up)
        );
        // Another y parameter: γ, the cursor's row is γ's.
        v.next_y();
        assert_eq!(v.choice().name, "gamma");
        let g = v.wanted(&preset, Direction::Up).grid;
        assert_eq!(g.y.name, "gamma");
        v.place_cursor(&g, &preset);
        v.move_cursor(&g, 0, 1);
        let p = v.apply(&g, &preset).unwrap();
        assert_eq!(p.model.gamma, g.y.value_at(v.cursor.1));
        assert_eq!(p.model.mu, preset.model.mu);
    }

    #[test]
    fn the_job_runs_only_while_shown_resumes_missing_rows_and_restarts_when_stale() {
        let p = Preset::default();
        let mut v = view(6, 12);
        let mut data = None;
        let mut kept = AtlasCache::default();
        // Closed: nothing runs, but the data is ready for the view (and the cursor placed).
        assert_eq!(
            v.plan(&mut data, &mut kept, &p, Direction::Up, false),
            Plan::Keep
        );
        assert_eq!(data.as_ref().unwrap().rows_done(), 0);
        assert_eq!(v.cursor, (2, 6)); // ω 3.6 → 3.8 of 2, 2.9, 3.8, …; μ 0.2 → 0.218
        v.shown = true;
        let Plan::Start { atlas, rows } = v.plan(&mut data, &mut kept, &p, Direction::Up, false)
        else {
            panic!("opening starts the atlas");
        };
        assert_eq!(rows[..2], [0, 8]);
        assert_eq!(rows.len(), 12);
        // While it runs, a change that keeps the atlas (the cursor's ω, μ) changes nothing.
        let mut q = p.clone();
        q.model.omega = 5.0;
        q.model.mu = 0.1;
        assert_eq!(
            v.plan(&mut data, &mut kept, &q, Direction::Up, true),
            Plan::Keep
        );
        data.as_mut()
            .unwrap()
            .insert(row(&atlas, 0, CellClass::Chaotic));
        data.as_mut()
            .unwrap()
            .insert(row(&atlas, 8, CellClass::Chaotic));
        // Closing stops it, keeping the rows; reopening asks only for the missing ones.
        v.shown = false;
        assert_eq!(
            v.plan(&mut data, &mut kept, &q, Direction::Up, true),
            Plan::Stop
        );
        v.shown = true;
        let Plan::Start { rows, .. } = v.plan(&mut data, &mut kept, &q, Direction::Up, false)
        else {
            panic!("reopening resumes");
        };
        assert_eq!(rows.len(), 10);
        assert!(!rows.contains(&0) && !rows.contains(&8));
        // Another γ: a new atlas from scratch, which replaces the running job.
        let mut g = q.clone();
        g.model.gamma = 1.1;
        let Plan::Start { atlas, rows } = v.plan(&mut data, &mut kept, &g, Direction::Up, true)
        else {
            panic!("a stale atlas restarts");
        };
        assert_eq!(rows.len(), 12);
        assert_eq!(atlas.params.gamma, 1.1);
        assert_eq!(data.as_ref().unwrap().rows_done(), 0);
        // Complete: nothing to run, ever (idle is idle).
        for j in 0..12 {
            data.as_mut()
                .unwrap()
                .insert(row(&atlas, j, CellClass::Periodic(1)));
        }
        assert_eq!(
            v.plan(&mut data, &mut kept, &g, Direction::Up, false),
            Plan::Keep
        );
    }

    #[test]
    fn the_cache_keeps_the_last_atlases_with_rows_once_each() {
        let p = Preset::default();
        let mut kept = AtlasCache::default();
        // One atlas per γ: different parameters, so different atlases of one grid.
        let atlas = |k: usize| {
            let mut q = p.clone();
            q.model.gamma = 0.5 + 0.05 * k as f64;
            view(4, 6).wanted(&q, Direction::Up)
        };
        let with_row = |k: usize, j: usize| {
            let a = atlas(k);
            let mut d = AtlasData::new(a.clone());
            d.insert(row(&a, j, CellClass::Chaotic));
            d
        };
        kept.keep(AtlasData::new(atlas(0)));
        assert!(kept.take(&atlas(0)).is_none(), "no rows: nothing to keep");
        kept.keep(with_row(0, 1));
        kept.keep(with_row(0, 2)); // the same atlas again: replaces the first copy
        let back = kept.take(&atlas(0)).unwrap();
        assert_eq!(back.rows().map(|r| r.index).collect::<Vec<_>>(), [2]);
        assert!(kept.take(&atlas(0)).is_none(), "taken out");
        // Beyond the capacity the oldest goes.
        for k in 0..=AtlasCache::CAPACITY {
            kept.keep(with_row(k, 0));
        }
        assert!(kept.take(&atlas(0)).is_none(), "the oldest was dropped");
        for k in 1..=AtlasCache::CAPACITY {
            assert!(kept.take(&atlas(k)).is_some(), "atlas {k} is kept");
        }
    }

    #[test]
    fn switching_back_to_an_atlas_shows_its_rows_and_computes_only_the_missing() {
        let p = Preset::default();
        let mut v = view(6, 12);
        v.shown = true;
        let (mut data, mut kept) = (None, AtlasCache::default());
        let Plan::Start { atlas: mu, .. } = v.plan(&mut data, &mut kept, &p, Direction::Up, false)
        else {
            panic!("opening starts the atlas");
        };
        for j in [0, 8] {
            data.as_mut()
                .unwrap()
                .insert(row(&mu, j, CellClass::Chaotic));
        }
        // γ while μ's job runs: a new atlas, from scratch.
        v.next_y();
        let Plan::Start { atlas: gamma, rows } =
            v.plan(&mut data, &mut kept, &p, Direction::Up, true)
        else {
            panic!("another y parameter starts another atlas");
        };
        assert_eq!((gamma.grid.y.name.as_str(), rows.len()), ("gamma", 12));
        // Back to μ: its two rows at once, the ten others to compute.
        while v.choice().name != "mu" {
            v.next_y();
        }
        let Plan::Start { atlas, rows } = v.plan(&mut data, &mut kept, &p, Direction::Up, true)
        else {
            panic!("the missing rows of μ's atlas");
        };
        assert_eq!(atlas, mu);
        assert_eq!(data.as_ref().unwrap().rows_done(), 2);
        assert_eq!(rows.len(), 10);
        assert!(!rows.contains(&0) && !rows.contains(&8));
        // Complete, then λ on and off again: nothing to compute, a running job is stopped.
        for j in rows {
            data.as_mut()
                .unwrap()
                .insert(row(&mu, j, CellClass::Chaotic));
        }
        v.lyapunov = true;
        assert!(matches!(
            v.plan(&mut data, &mut kept, &p, Direction::Up, false),
            Plan::Start { .. }
        ));
        v.lyapunov = false;
        assert_eq!(
            v.plan(&mut data, &mut kept, &p, Direction::Up, true),
            Plan::Complete
        );
        assert!(data.as_ref().unwrap().complete());
        // Another parameter and back: the same.
        let mut q = p.clone();
        q.model.zeta = 0.5;
        assert!(matches!(
            v.plan(&mut data, &mut kept, &q, Direction::Up, false),
            Plan::Start { .. }
        ));
        assert_eq!(
            v.plan(&mut data, &mut kept, &p, Direction::Up, false),
            Plan::Complete
        );
    }

    #[test]
    fn what_the_atlas_computes_changes_with_the_model_the_branch_lambda_and_size() {
        let p = Preset::default();
        let v = view(10, 5);
        let base = v.wanted(&p, Direction::Up);
        let mut q = p.clone();
        q.model.gamma = 1.0;
        assert_ne!(v.wanted(&q, Direction::Up), base);
        assert_ne!(v.wanted(&p, Direction::Down), base);
        let with_lambda = AtlasView {
            lyapunov: true,
            ..v.clone()
        };
        assert!(with_lambda.wanted(&p, Direction::Up).lyapunov.is_some());
        assert_ne!(view(12, 5).wanted(&p, Direction::Up), base);
    }
}
