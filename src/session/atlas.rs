//! The session's chaos atlas: the rows computed so far ([`AtlasData`], results), which atlas is
//! asked for ([`AtlasSettings`]: whether it is shown, the y parameter, λ per cell, the grid size
//! fitted to the panel, and the field its map shows — which changes nothing computed), what its
//! job must do after a change ([`AtlasSettings::plan`]) and the
//! 2-D cursor on its cells ([`AtlasCursor`], held by whoever shows the map).
//!
//! The atlas is x = ω over the preset's sweep range × y = one of
//! [`Y_CHOICES`] (μ first), each row a continuation in ω on
//! the followed branch, computed by the worker's atlas job only while the view is open (it is
//! the costliest job, and nobody should pay for a map they are not looking at). Its rows are
//! kept when the view closes, and reopening it computes only the missing ones. Moving the cursor
//! or applying a cell (ω and y from the cell) does not change what the atlas computes
//! ([`explorer_atlas`] ignores the two parameters it varies); any other change does (another y
//! parameter, λ on or off, another size, branch or parameter), and the rows of the atlas it
//! asks for are shown instead: none for a new one, those computed before for one seen earlier
//! ([`AtlasCache`] keeps the last few), of which only the missing rows are computed.

use crate::analysis::atlas::{Atlas, AtlasField, AtlasGrid, AtlasRow, Axis, Cell, CellSummary};
use crate::analysis::k_sweep::coarse_to_fine;
use crate::analysis::lyapunov::LyapunovSettings;
use crate::analysis::sweep::Direction;
use crate::model::Param;
use crate::preset::Preset;

/// The rows of one atlas as they arrive.
#[derive(Clone, Debug, PartialEq)]
pub struct AtlasData {
    atlas: Atlas,
    /// By y index.
    rows: Vec<Option<AtlasRow>>,
    /// The class and contact figures of every cell, row-major (`cells[j * x.count + i]`),
    /// `None` where the row is not in yet: what the map draws of any field, kept ready so a
    /// frame allocates nothing.
    cells: Vec<Option<CellSummary>>,
    done: usize,
}

impl AtlasData {
    /// No rows yet of `atlas`.
    pub fn new(atlas: Atlas) -> AtlasData {
        let (nx, ny) = (atlas.grid.x.count, atlas.grid.y.count);
        AtlasData {
            atlas,
            rows: vec![None; ny],
            cells: vec![None; nx * ny],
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
        for (slot, cell) in self.cells[j * nx..(j + 1) * nx].iter_mut().zip(&row.cells) {
            *slot = Some(cell.summary());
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

    /// The cells' classes and contact figures, row-major, `None` where not computed.
    pub fn cells(&self) -> &[Option<CellSummary>] {
        &self.cells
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

/// Which atlas the session computes, and whether it is shown (its job runs only then).
#[derive(Clone, Debug, PartialEq)]
pub struct AtlasSettings {
    /// Whether the atlas replaces the bifurcation diagram (and its job runs).
    pub shown: bool,
    /// Index of the y parameter in [`Y_CHOICES`].
    pub y: usize,
    /// Estimate λ in every cell, so chaotic and quasi-periodic cells are told apart (1000
    /// periods of two trajectories per cell: some fifteen times the work of the classes alone).
    pub lyapunov: bool,
    /// (x count, y count): the grid that fills the panel, fitted when the view opens.
    pub size: (usize, usize),
    /// What the map shows of every cell (`f` cycles it): the class, the rub regime, the whirl,
    /// the contact fraction or the penetration. Only drawn: the atlas computes them all.
    pub field: AtlasField,
}

impl Default for AtlasSettings {
    fn default() -> Self {
        AtlasSettings {
            shown: false,
            y: 0,
            lyapunov: false,
            size: (48, 16),
            field: AtlasField::Class,
        }
    }
}

/// The cursor on the atlas's cells: (x index, y index).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AtlasCursor {
    pub cell: (usize, usize),
}

/// What the atlas job should do after a change (see [`AtlasSettings::plan`]).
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

impl AtlasSettings {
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

    /// Bring `data` in line with what the settings ask for on `preset` and `direction` (the
    /// rows of another atlas go into `kept`, and those kept of the wanted one come out of it;
    /// whoever shows the map then puts its [`AtlasCursor`] on the cell of the current
    /// parameters), and say what the job must do, `running` telling whether it runs now. The
    /// atlas runs only while it is shown.
    pub fn plan(
        &self,
        data: &mut Option<AtlasData>,
        kept: &mut AtlasCache,
        preset: &Preset,
        direction: Direction,
        running: bool,
    ) -> Plan {
        let wanted = self.wanted(preset, direction);
        let stale = data.as_ref().is_none_or(|d| d.atlas() != &wanted);
        if stale {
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

    /// The next field of the map ([`AtlasField::next`]); nothing to compute.
    pub fn next_field(&mut self) {
        self.field = self.field.next();
    }

    /// The next y parameter of [`Y_CHOICES`].
    pub fn next_y(&mut self) {
        self.y = (self.y + 1) % Y_CHOICES.len();
    }
}

impl AtlasCursor {
    /// Put the cursor on the cell nearest `preset`'s ω and y parameter.
    pub fn place(&mut self, grid: &AtlasGrid, preset: &Preset) {
        self.cell = (
            nearest(&grid.x, preset.model.omega),
            nearest(
                &grid.y,
                grid.y.param().map_or(f64::NAN, |p| p.get(&preset.model)),
            ),
        );
    }

    /// Move the cursor by `dx` columns and `dy` rows (up is +), staying on the grid.
    pub fn move_by(&mut self, grid: &AtlasGrid, dx: i64, dy: i64) {
        let step = |at: usize, d: i64, n: usize| {
            (at as i64 + d).clamp(0, n.saturating_sub(1) as i64) as usize
        };
        self.cell = (
            step(self.cell.0, dx, grid.x.count),
            step(self.cell.1, dy, grid.y.count),
        );
    }

    /// (ω, y value) at the cursor.
    pub fn at(&self, grid: &AtlasGrid) -> (f64, f64) {
        (grid.x.value_at(self.cell.0), grid.y.value_at(self.cell.1))
    }

    /// `preset` with ω and the y parameter of the cell under the cursor, or why not.
    pub fn apply(&self, grid: &AtlasGrid, preset: &Preset) -> Result<Preset, String> {
        let (x, y) = self.at(grid);
        let mut p = preset.clone();
        for (axis, v) in [(&grid.x, x), (&grid.y, y)] {
            if let Some(param) = axis.param() {
                p.model = param.with(&p.model, v);
            }
        }
        p.validate().map_err(|e| e.to_string())?;
        Ok(p)
    }
}

/// A parameter the explorer's atlas can put on its y axis, with its default range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct YChoice {
    /// The parameter (its name is the atlas axis's, its symbol how the explorer writes it).
    pub param: Param,
    /// Default range: around the paper's value (μ = 0.2, γ = 0.75, u = 0.125, ζ = 0.6,
    /// g′ = 1.962), inside the admissible range.
    pub from: f64,
    pub to: f64,
}

/// The y parameters `y` cycles through, μ first.
pub const Y_CHOICES: [YChoice; 5] = [
    YChoice {
        param: Param::Mu,
        from: 0.0,
        to: 0.4,
    },
    YChoice {
        param: Param::Gamma,
        from: 0.5,
        to: 1.5,
    },
    YChoice {
        param: Param::U,
        from: 0.05,
        to: 0.25,
    },
    YChoice {
        param: Param::Zeta,
        from: 0.1,
        to: 1.0,
    },
    YChoice {
        param: Param::G,
        from: 0.0,
        to: 4.0,
    },
];

/// At most this many ω values per row (wider panels sample the grid).
pub const MAX_COLUMNS: usize = 400;
/// At most this many rows.
pub const MAX_ROWS: usize = 200;

/// The range of `choice` on the y axis: its default range, widened to contain `value` (the
/// explorer's current value), so that the row of the current parameters is on the map.
pub fn y_range(choice: &YChoice, value: f64) -> (f64, f64) {
    (choice.from.min(value), choice.to.max(value))
}

/// The grid of the explorer's atlas: ω over the preset's sweep range in `columns` values, the
/// y parameter over [`y_range`] in `rows` values (both clamped to 2..=[`MAX_COLUMNS`] and
/// 2..=[`MAX_ROWS`]).
pub fn grid(preset: &Preset, y: &YChoice, columns: usize, rows: usize) -> AtlasGrid {
    let value = y.param.get(&preset.model);
    let (from, to) = y_range(y, value);
    AtlasGrid {
        x: Axis {
            name: "omega".into(),
            from: preset.sweep.from,
            to: preset.sweep.to,
            count: columns.clamp(2, MAX_COLUMNS),
        },
        y: Axis {
            name: y.param.name().into(),
            from,
            to,
            count: rows.clamp(2, MAX_ROWS),
        },
    }
}

/// The atlas the explorer computes over `grid` for `preset` (continued in `direction`, with λ
/// per cell when `lyapunov`): [`Atlas::of_preset`] with the default Lyapunov settings of
/// `rubscope atlas --lyapunov`. The grid's two parameters are set to the axes' starts in the
/// model (every cell overrides them), so two atlases compare equal exactly when they compute
/// the same cells: moving the cursor or applying an atlas cell does not make the atlas stale.
pub fn explorer_atlas(
    preset: &Preset,
    grid: AtlasGrid,
    direction: Direction,
    lyapunov: bool,
) -> Atlas {
    let mut atlas = Atlas::of_preset(
        preset,
        grid,
        direction,
        lyapunov.then(LyapunovSettings::default),
        false,
    );
    for axis in [&atlas.grid.x, &atlas.grid.y] {
        if let Some(param) = axis.param() {
            atlas.params = param.with(&atlas.params, axis.from);
        }
    }
    atlas
}

/// The rows still to compute, coarse to fine (every 8th row first, then the rows halfway
/// between, …), leaving out those `done`.
pub fn row_order(done: &[bool]) -> Vec<usize> {
    coarse_to_fine(done.len())
        .into_iter()
        .filter(|&j| !done[j])
        .collect()
}

#[cfg(test)]
#[path = "atlas_tests.rs"]
mod tests;
