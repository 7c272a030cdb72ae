//! The basin figures (`rubscope figure basins`, `rubscope figure basin-fractions`): pure
//! functions from a [`BasinMap`] or from the fractions across ω ([`FractionsAt`]) to a
//! [`Figure`]; nothing here computes dynamics.
//!
//! * **The basin map**: cell (i, j) of the slice is the rectangle
//!   [x_i − Δx/2, x_i + Δx/2] × [y_j − Δy/2, y_j + Δy/2] filled in its attractor's colour (a run
//!   of cells of one attractor along a row is one rectangle), the attractors' section points
//!   projected on the slice on top, and a legend of each attractor's label, basin fraction and
//!   integrity factor; S_b and S_bb go in the caption.
//! * **The fractions**: at ω_w the attractors' fractions f_a (Σ_a f_a = 1) are stacked in a
//!   column [ω_w − ½(ω_w − ω_{w−1}), ω_w + ½(ω_{w+1} − ω_w)]: attractor a fills
//!   [Σ_{b before a} f_b, Σ_{b before a} f_b + f_a] (divided by Σ_b f_b, so the column ends at
//!   exactly 1). The up and down sweeps' attractors are marked ▲ and × at the middle of their
//!   bands.
//!
//! **Colours.** Attractors with the same label (at the ω where each is largest) that never
//! coexist at one ω share a colour and a legend entry (a period-2 orbit the matching across ω
//! did not continue keeps the colour of its neighbour); coexisting attractors never share one.
//! Diverged starts are dark grey and unresolved ones light grey.
//!
//! **Filled rectangles.** A figure draws lines and markers, so a rectangle is one serpentine
//! polyline [`FILL_WIDTH`] units wide whose lines are at most `FILL_WIDTH − 1` canvas units
//! apart and turn 1.5 units inside the rectangle, both measured with an upper bound of the
//! canvas scale (the canvas size over the axis range): no gaps between neighbouring rectangles
//! after the canvas rounds the vertices to whole units, and at most 2.5 units beyond the
//! rectangle's edge.

use std::collections::HashMap;

use super::colour::BLACK;
use super::paper::{circle, fixed, short};
use super::{Axis, Figure, LegendAt, Mark, Marker, Panel, Rgb, Series};
use crate::analysis::basins::fractions::FractionsAt;
use crate::analysis::basins::{AttractorKind, BasinMap, Coord, Slice, SliceAxis};

/// The band colours: Okabe–Ito (without black and grey), then Paul Tol's muted colours.
pub const BASIN_COLOURS: [Rgb; 13] = [
    Rgb(0, 114, 178),
    Rgb(213, 94, 0),
    Rgb(0, 158, 115),
    Rgb(230, 159, 0),
    Rgb(86, 180, 233),
    Rgb(204, 121, 167),
    Rgb(240, 228, 66),
    Rgb(51, 34, 136),
    Rgb(136, 34, 85),
    Rgb(153, 153, 51),
    Rgb(68, 170, 153),
    Rgb(204, 102, 119),
    Rgb(221, 204, 119),
];

/// Diverged starts.
pub const DIVERGED: Rgb = Rgb(85, 85, 85);
/// Unresolved starts.
pub const UNRESOLVED: Rgb = Rgb(187, 187, 187);

const WHITE: Rgb = Rgb(255, 255, 255);

/// The line width (canvas units) a rectangle is filled with: even, so that a line through whole
/// canvas units covers whole pixels (no anti-aliased seams).
pub const FILL_WIDTH: u32 = 4;

/// How far (canvas units, at the scale's upper bound) a filled rectangle's lines stay inside
/// it: neighbouring rectangles' lines, rounded to whole units, still meet.
const FILL_INSET: f64 = 1.5;

/// The canvas size of the basin map.
const MAP_SIZE: (u32, u32) = (1700, 2250);
/// The canvas size of the fractions.
const FRACTIONS_SIZE: (u32, u32) = (2000, 1900);

/// The vertical offset (fraction units) of the up and the down mark when both sweeps are on one
/// attractor: the marks sit this far above and below the band's middle.
pub const MARK_OFFSET: f64 = 0.02;

/// A rectangle in data units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    pub x: (f64, f64),
    pub y: (f64, f64),
}

/// `rect` filled in `colour` (see the module documentation), `scale` the upper bounds of the
/// canvas units per data unit along x and y.
pub fn fill(rect: Rect, colour: Rgb, scale: (f64, f64)) -> Series {
    let w = f64::from(FILL_WIDTH);
    // Along the rectangle's longer side on the canvas.
    let along_x = (rect.x.1 - rect.x.0) * scale.0 >= (rect.y.1 - rect.y.0) * scale.1;
    let (long, across, s_long, s_across) = if along_x {
        (rect.x, rect.y, scale.0, scale.1)
    } else {
        (rect.y, rect.x, scale.1, scale.0)
    };
    let inset = |(lo, hi): (f64, f64), s: f64| {
        let d = FILL_INSET / s;
        if hi - lo > 2.0 * d {
            (lo + d, hi - d)
        } else {
            let mid = 0.5 * (lo + hi);
            (mid, mid)
        }
    };
    let (l0, l1) = inset(long, s_long);
    let (a0, a1) = inset(across, s_across);
    let step = (w - 1.0) / s_across;
    let lines = ((a1 - a0) / step).ceil() as usize + 1;
    let mut points = Vec::with_capacity(2 * lines);
    for k in 0..lines {
        let a = if lines == 1 {
            a0
        } else {
            a0 + (a1 - a0) * k as f64 / (lines - 1) as f64
        };
        // The lines turn inside the rectangle (the turns' width reaches its edge); the two free
        // ends, whose butt ends stop where they are, go to the edge itself.
        let (from, to) = match (k % 2 == 0, k == 0, k + 1 == lines) {
            (true, first, last) => (
                if first { long.0 } else { l0 },
                if last { long.1 } else { l1 },
            ),
            (false, _, last) => (l1, if last { long.0 } else { l0 }),
        };
        for l in [from, to] {
            points.push(if along_x { (l, a) } else { (a, l) });
        }
    }
    Series {
        label: None,
        points,
        mark: Mark::Line {
            width: FILL_WIDTH,
            dashed: false,
        },
        colour,
    }
}

/// The upper bounds of canvas units per data unit of a panel on a canvas of `size`.
fn scale_bound(size: (u32, u32), x: &Axis, y: &Axis) -> (f64, f64) {
    (
        f64::from(size.0) / (x.range.1 - x.range.0),
        f64::from(size.1) / (y.range.1 - y.range.0),
    )
}

/// A legend entry only: a thick stroke in `colour`.
fn swatch(label: String, colour: Rgb) -> Series {
    Series {
        label: Some(label),
        points: Vec::new(),
        mark: Mark::Line {
            width: 14,
            dashed: false,
        },
        colour,
    }
}

/// Markers in black with a white halo under them (seen on any band colour); `label` names the
/// black ones in the legend.
fn haloed(
    label: Option<String>,
    points: Vec<(f64, f64)>,
    marker: Marker,
    radius: u32,
) -> [Series; 2] {
    [
        Series {
            label: None,
            points: points.clone(),
            mark: Mark::Points {
                marker,
                radius: radius + 3,
            },
            colour: WHITE,
        },
        Series {
            label,
            points,
            mark: Mark::Points { marker, radius },
            colour: BLACK,
        },
    ]
}

/// The fixed colour of a kind that is not an attractor.
fn label_colour(kind: AttractorKind) -> Option<Rgb> {
    match kind {
        AttractorKind::Diverged => Some(DIVERGED),
        AttractorKind::Unresolved => Some(UNRESOLVED),
        _ => None,
    }
}

/// Attractors drawn in one colour and named by one legend entry.
#[derive(Clone, Debug, PartialEq)]
pub struct Group {
    /// The legend text: the attractors' label at the ω where each is largest.
    pub label: String,
    pub colour: Rgb,
    /// The attractor ids, ascending.
    pub ids: Vec<u32>,
}

/// The attractors of a fractions run grouped by label (the rules of the module documentation),
/// in the order of their first id; a label that several groups share is told apart by "(a)",
/// "(b)", ….
pub fn groups(all: &[FractionsAt]) -> Vec<Group> {
    // Per id: (largest fraction, its label, kind, the ω indices it is present at).
    let mut ids: Vec<(u32, f64, String, AttractorKind, Vec<usize>)> = Vec::new();
    let mut index: HashMap<u32, usize> = HashMap::new();
    for (w, at) in all.iter().enumerate() {
        for a in &at.attractors {
            let k = *index.entry(a.id).or_insert_with(|| {
                ids.push((a.id, f64::NEG_INFINITY, String::new(), a.kind, Vec::new()));
                ids.len() - 1
            });
            let e = &mut ids[k];
            if a.fraction > e.1 {
                (e.1, e.2, e.3) = (a.fraction, a.label.clone(), a.kind);
            }
            e.4.push(w);
        }
    }
    ids.sort_by_key(|e| e.0);
    let coexist = |a: &[usize], b: &[usize]| a.iter().any(|w| b.contains(w));
    let mut out: Vec<(Group, Vec<usize>)> = Vec::new();
    for (id, _, label, kind, at) in ids {
        if let Some((g, seen)) = out
            .iter_mut()
            .find(|(g, seen)| g.label == label && !coexist(seen, &at))
        {
            g.ids.push(id);
            seen.extend(at);
            continue;
        }
        let used = |c: Rgb| out.iter().any(|(g, _)| g.colour == c);
        let beside = |c: Rgb| {
            out.iter()
                .any(|(g, seen)| g.colour == c && coexist(seen, &at))
        };
        let colour = label_colour(kind).unwrap_or_else(|| {
            BASIN_COLOURS
                .into_iter()
                .find(|&c| !used(c))
                .or_else(|| BASIN_COLOURS.into_iter().find(|&c| !beside(c)))
                .unwrap_or(BASIN_COLOURS[out.len() % BASIN_COLOURS.len()])
        });
        out.push((
            Group {
                label,
                colour,
                ids: vec![id],
            },
            at,
        ));
    }
    let mut groups: Vec<Group> = out.into_iter().map(|(g, _)| g).collect();
    let texts: Vec<String> = groups.iter().map(|g| g.label.clone()).collect();
    for (k, g) in groups.iter_mut().enumerate() {
        let same: Vec<usize> = (0..texts.len()).filter(|&j| texts[j] == texts[k]).collect();
        if same.len() > 1 {
            let n = same.iter().position(|&j| j == k).unwrap_or(0);
            g.label = format!("{} ({})", g.label, char::from(b'a' + (n % 26) as u8));
        }
    }
    groups
}

/// One attractor's band at one ω: its column and its share of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Band {
    pub id: u32,
    /// The index of the ω in the run.
    pub at: usize,
    /// (lower, upper) ω of the column.
    pub omega: (f64, f64),
    /// (lower, upper) edge of the band, 0 ≤ lower ≤ upper ≤ 1.
    pub fraction: (f64, f64),
}

/// The columns of `omegas` (ascending): from half-way to the previous ω to half-way to the next,
/// the ends extended by half their neighbour's spacing.
pub fn columns(omegas: &[f64]) -> Vec<(f64, f64)> {
    let n = omegas.len();
    let half = |i: usize, j: usize| 0.5 * (omegas[j] - omegas[i]);
    (0..n)
        .map(|i| {
            let before = match (i, n) {
                (_, 1) => 0.05,
                (0, _) => half(0, 1),
                _ => half(i - 1, i),
            };
            let after = match (i, n) {
                (_, 1) => 0.05,
                _ if i + 1 == n => half(i - 1, i),
                _ => half(i, i + 1),
            };
            (omegas[i] - before, omegas[i] + after)
        })
        .collect()
}

/// The stacked bands of every ω (the layout of the module documentation), the attractors of
/// each ω in the order of their group in `groups`, then by id.
pub fn bands(all: &[FractionsAt], groups: &[Group]) -> Vec<Band> {
    let group_of: HashMap<u32, usize> = groups
        .iter()
        .enumerate()
        .flat_map(|(k, g)| g.ids.iter().map(move |&id| (id, k)))
        .collect();
    let omegas: Vec<f64> = all.iter().map(|a| a.omega).collect();
    let cols = columns(&omegas);
    let mut out = Vec::new();
    for (w, at) in all.iter().enumerate() {
        let mut order: Vec<(usize, u32, f64)> = at
            .attractors
            .iter()
            .map(|a| {
                let f = if a.fraction.is_finite() {
                    a.fraction.max(0.0)
                } else {
                    0.0
                };
                (group_of.get(&a.id).copied().unwrap_or(usize::MAX), a.id, f)
            })
            .collect();
        order.sort_by_key(|o| (o.0, o.1));
        let total: f64 = order.iter().map(|o| o.2).sum();
        let mut below = 0.0;
        for (_, id, f) in order {
            let (lo, hi) = if total > 0.0 {
                (below / total, (below + f) / total)
            } else {
                (0.0, 0.0)
            };
            below += f;
            out.push(Band {
                id,
                at: w,
                omega: cols[w],
                fraction: (lo, hi.min(1.0)),
            });
        }
    }
    out
}

/// Where the sweeps' marks go: (sweep name, ω, height) for each sweep at each ω, at the middle of
/// its attractor's band, sweeps on one attractor [`MARK_OFFSET`] apart about it (the first
/// above).
pub fn sweep_marks(all: &[FractionsAt], bands: &[Band]) -> Vec<(String, f64, f64)> {
    let mut out = Vec::new();
    for (w, at) in all.iter().enumerate() {
        for (k, (name, id)) in at.followed.iter().enumerate() {
            let Some(b) = bands.iter().find(|b| b.at == w && b.id == *id) else {
                continue;
            };
            let sharing: Vec<usize> = (0..at.followed.len())
                .filter(|&j| at.followed[j].1 == *id)
                .collect();
            let rank = sharing.iter().position(|&j| j == k).unwrap_or(0) as f64;
            let offset = (0.5 * (sharing.len() as f64 - 1.0) - rank) * 2.0 * MARK_OFFSET;
            let mid = 0.5 * (b.fraction.0 + b.fraction.1);
            out.push((name.clone(), at.omega, (mid + offset).clamp(0.0, 1.0)));
        }
    }
    out
}

/// The marker of a sweep's marks: ▲ up, × down.
fn sweep_marker(name: &str) -> Marker {
    match name {
        "up" => Marker::Triangle,
        "down" => Marker::Cross,
        _ => Marker::Diamond,
    }
}

/// The fractions' one panel: bands, the legend, the sweeps' marks.
pub fn fractions_panel(all: &[FractionsAt], samples: usize) -> Panel {
    let groups = groups(all);
    let bands = bands(all, &groups);
    let lo = bands.first().map_or(0.0, |b| b.omega.0);
    let hi = bands.iter().map(|b| b.omega.1).fold(lo + 1e-9, f64::max);
    let x = Axis::linear("ω", lo, hi);
    let y = Axis::linear("basin fraction", 0.0, 1.0);
    let scale = scale_bound(FRACTIONS_SIZE, &x, &y);
    let colour_of: HashMap<u32, Rgb> = groups
        .iter()
        .flat_map(|g| g.ids.iter().map(move |&id| (id, g.colour)))
        .collect();
    let mut series: Vec<Series> = groups
        .iter()
        .map(|g| swatch(g.label.clone(), g.colour))
        .collect();
    for b in bands.iter().filter(|b| b.fraction.1 > b.fraction.0) {
        let colour = colour_of.get(&b.id).copied().unwrap_or(UNRESOLVED);
        series.push(fill(
            Rect {
                x: b.omega,
                y: b.fraction,
            },
            colour,
            scale,
        ));
    }
    let marks = sweep_marks(all, &bands);
    let mut names: Vec<&str> = Vec::new();
    for (n, _, _) in &marks {
        if !names.contains(&n.as_str()) {
            names.push(n);
        }
    }
    for name in names {
        let points = marks
            .iter()
            .filter(|m| m.0 == name)
            .map(|m| (m.1, m.2))
            .collect();
        let label = format!("the {name} sweep's attractor");
        series.extend(haloed(Some(label), points, sweep_marker(name), 6));
    }
    Panel {
        title: format!(
            "Basin fractions against ω · {samples} starts at each of {} ω",
            all.len()
        ),
        x,
        y,
        series,
        legend: LegendAt::UpperRight,
        equal_scale: false,
    }
}

/// The fractions as a figure; `window` says where the starts were drawn from, `provenance` the
/// parameters.
pub fn basin_fractions(
    all: &[FractionsAt],
    samples: usize,
    window: &str,
    provenance: &[String],
) -> Figure {
    let what = format!(
        "Basin fractions across speed: at each ω, {samples} seeded starts drawn uniformly over \
         {window} of the stroboscopic section at forcing phase 0, each followed to its \
         attractor; the attractors' shares stacked to 1 (one colour per attractor, attractors of \
         one label that never coexist share a colour; attractors matched from ω to ω by the \
         distance of their section points, so that an attractor keeps its colour through a \
         period doubling or the onset of chaos, and the legend names it where it is largest). \
         ▲ and ×: the attractor the up and the down sweep \
         settled on at that ω (marks on a band's edge: the sweep's attractor drew none of the \
         starts; both on one attractor: ▲ above, × below its middle)."
    );
    Figure {
        panels: vec![fractions_panel(all, samples)],
        columns: 1,
        size: FRACTIONS_SIZE,
        caption: std::iter::once(what)
            .chain(provenance.iter().cloned())
            .collect(),
    }
}

/// A coordinate as an axis label.
fn coord_label(c: Coord) -> &'static str {
    match c {
        Coord::X => "x",
        Coord::Y => "y",
        Coord::Xdot => "ẋ",
        Coord::Ydot => "ẏ",
    }
}

/// The axis of a slice's axis: its values' cells, half a step beyond the first and last value.
fn slice_axis(a: &SliceAxis) -> Axis {
    let h = 0.5 * a.step();
    Axis::linear(coord_label(a.coord), a.from - h, a.to + h)
}

/// Each run of cells of one attractor along a row of `map`: (attractor id, its rectangle).
pub fn cell_runs(map: &BasinMap) -> Vec<(u32, Rect)> {
    let s = &map.problem.slice;
    let (nx, ny) = (s.x.count, s.y.count);
    let (hx, hy) = (0.5 * s.x.step(), 0.5 * s.y.step());
    let mut out = Vec::new();
    for j in 0..ny {
        let row = &map.labels[j * nx..(j + 1) * nx];
        let mut start = 0;
        for i in 1..=nx {
            if i == nx || row[i] != row[start] {
                out.push((
                    row[start],
                    Rect {
                        x: (s.x.value_at(start) - hx, s.x.value_at(i - 1) + hx),
                        y: (s.y.value_at(j) - hy, s.y.value_at(j) + hy),
                    },
                ));
                start = i;
            }
        }
    }
    out
}

/// The colour of each attractor of a map, by id: the palette in order, diverged and unresolved
/// grey.
pub fn map_colours(map: &BasinMap) -> HashMap<u32, Rgb> {
    let mut next = 0;
    map.attractors
        .iter()
        .map(|a| {
            let c = label_colour(a.kind).unwrap_or_else(|| {
                next += 1;
                BASIN_COLOURS[(next - 1) % BASIN_COLOURS.len()]
            });
            (a.id, c)
        })
        .collect()
}

/// The map's legend text of attractor `id`: label, fraction, integrity factor.
fn map_entry(map: &BasinMap, a: &crate::analysis::basins::Attractor) -> String {
    let integrity = map
        .integrity
        .iter()
        .find(|(id, _)| *id == a.id)
        .map_or("no point in the window".to_string(), |(_, f)| {
            format!("integrity {}", fixed(*f, 2))
        });
    format!(
        "{}: {} % of the starts, {integrity}",
        a.label,
        short(100.0 * a.fraction, 1)
    )
}

/// The basin map's one panel.
pub fn map_panel(map: &BasinMap) -> Panel {
    let s = &map.problem.slice;
    let (x, y) = (slice_axis(&s.x), slice_axis(&s.y));
    let scale = scale_bound(MAP_SIZE, &x, &y);
    let colours = map_colours(map);
    let mut series: Vec<Series> = map
        .attractors
        .iter()
        .map(|a| swatch(map_entry(map, a), colours[&a.id]))
        .collect();
    for (id, rect) in cell_runs(map) {
        series.push(fill(
            rect,
            colours.get(&id).copied().unwrap_or(UNRESOLVED),
            scale,
        ));
    }
    let positions = matches!(
        (s.x.coord, s.y.coord),
        (Coord::X, Coord::Y) | (Coord::Y, Coord::X)
    );
    // The clearance circle where it crosses the window (a window far inside the stator has
    // none: drawn clipped, it would run along the frame).
    let circle_seen = circle(1.0, 240).iter().any(|&(u, v)| {
        (x.range.0..=x.range.1).contains(&u) && (y.range.0..=y.range.1).contains(&v)
    });
    if positions && circle_seen {
        series.push(Series {
            label: Some("clearance r = 1".into()),
            points: circle(1.0, 240),
            mark: Mark::Line {
                width: 3,
                dashed: true,
            },
            colour: BLACK,
        });
    }
    let inside = |&(u, v): &(f64, f64)| {
        (x.range.0..=x.range.1).contains(&u) && (y.range.0..=y.range.1).contains(&v)
    };
    for (periodic, marker, radius, text) in [
        (true, Marker::Cross, 10, "periodic orbits' section points"),
        (false, Marker::Dot, 3, "aperiodic sets' section points"),
    ] {
        let points: Vec<(f64, f64)> = map
            .attractors
            .iter()
            .filter(|a| a.kind.has_points() && (a.kind == AttractorKind::Periodic) == periodic)
            .flat_map(|a| a.points.iter().map(|z| s.project(z)))
            .filter(inside)
            .collect();
        if !points.is_empty() {
            series.extend(haloed(Some(text.into()), points, marker, radius));
        }
    }
    Panel {
        title: format!(
            "Basins of attraction at ω = {} · {} × {} starts",
            short(map.problem.params.omega, 4),
            s.x.count,
            s.y.count
        ),
        x,
        y,
        series,
        legend: LegendAt::UpperRight,
        equal_scale: positions
            || matches!(
                (s.x.coord, s.y.coord),
                (Coord::Xdot, Coord::Ydot) | (Coord::Ydot, Coord::Xdot)
            ),
    }
}

/// The values of the coordinates that are not the slice's axes: "ẋ = 0, ẏ = 0".
fn fixed_coords(s: &Slice) -> String {
    Coord::ALL
        .into_iter()
        .filter(|&c| c != s.x.coord && c != s.y.coord)
        .map(|c| format!("{} = {}", coord_label(c), short(s.at[c.index()], 6)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The basin map as a figure with its caption.
pub fn basin_map(map: &BasinMap, provenance: &[String]) -> Figure {
    let s = &map.problem.slice;
    let e = &map.entropy;
    let what = format!(
        "Basins of attraction at ω = {} on the slice ({}, {}) of the stroboscopic section at \
         forcing phase 0 ({}): each of the {} × {} starts coloured by the attractor it goes to \
         (diverged: dark grey, unresolved: light grey), the attractors' section points projected \
         on the slice. Basin entropy S_b = {}, boundary basin entropy S_bb = {} (boxes of {} × {} \
         cells, natural logarithm; S_bb > ln 2 ≈ 0.693 over many boundary boxes where two basins meet proves a fractal boundary). Integrity \
         factor: the radius of the largest disc about an attractor's point inside its basin, the \
         window scaled to a unit square, over ½.",
        short(map.problem.params.omega, 4),
        coord_label(s.x.coord),
        coord_label(s.y.coord),
        fixed_coords(s),
        s.x.count,
        s.y.count,
        fixed(e.s_b, 3),
        fixed(e.s_bb, 3),
        e.box_cells,
        e.box_cells,
    );
    Figure {
        panels: vec![map_panel(map)],
        columns: 1,
        size: MAP_SIZE,
        caption: std::iter::once(what)
            .chain(provenance.iter().cloned())
            .collect(),
    }
}

/// The map's parameters line: the rotor, the integrator and the mapper's budget (the sweep
/// settings play no part in a basin map).
pub fn map_provenance(map: &BasinMap, origin: &str) -> String {
    let m = &map.problem.params;
    let i = &map.problem.integrator;
    let g = short;
    format!(
        "rubscope {}, {origin}: u = {}, ζ = {}, g′ = {}, μ = {}, ω_s = {}, γ = {}; {} rtol = {:e}, \
         atol = {:e}; each start followed for at most {} periods (its attractor known once its \
         section repeats to {:e}, or it meets a known attractor).",
        env!("CARGO_PKG_VERSION"),
        g(m.u, 6),
        g(m.zeta, 6),
        g(m.g, 6),
        g(m.mu, 6),
        g(m.omega_s, 6),
        g(m.gamma, 6),
        format!("{:?}", i.method).to_lowercase(),
        i.rtol,
        i.atol,
        map.problem.settings.max_periods,
        map.problem.settings.settle_tol,
    )
}

/// The window a fractions run draws its starts from: "x ∈ [−1.3, 1.3] × y ∈ [−1.3, 1.3]
/// (ẋ = 0, ẏ = 0)".
pub fn window_text(s: &Slice) -> String {
    let range = |a: &SliceAxis| {
        format!(
            "{} ∈ [{}, {}]",
            coord_label(a.coord),
            short(a.from, 6),
            short(a.to, 6)
        )
    };
    format!("{} × {} ({})", range(&s.x), range(&s.y), fixed_coords(s))
}
