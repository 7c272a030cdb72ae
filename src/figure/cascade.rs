//! The full-spectrum cascade as a figure (`rubscope figure cascade`, the explorer's `E` while the
//! cascade is shown): ω up the y axis against f/ω on a symmetric x axis (backward whirl left of
//! zero, forward right), each row's amplitude A of z = x + iy as a shade by decade below the
//! largest: with D = ⌈log₁₀ max A⌉, a cell with 10^{D−l} ≤ A < 10^{D−l+1} takes shade l = 1…4
//! (darkest the top decade), fainter cells stay white. The ±1× (synchronous) and ±½× lines are
//! dashed and named in the legend, with the shades.
//!
//! A row is drawn as thick horizontal strokes, one per run of bins of one shade, spanning the run
//! from half a bin before its first bin to half a bin after its last.

use super::colour::{GREY, ORANGE, VERMILION};
use super::paper::{SPECTRUM_F_MAX, short};
use super::{Axis, Figure, LegendAt, Mark, Panel, Rgb, Series};

/// Decades shaded below the top one's upper end.
pub const CASCADE_DECADES: usize = 4;

/// The shades, top decade first (a sequential blue–green ramp that stays ordered in greyscale).
pub const CASCADE_SHADES: [Rgb; CASCADE_DECADES] = [
    Rgb(8, 29, 88),
    Rgb(34, 94, 168),
    Rgb(65, 182, 196),
    Rgb(199, 233, 180),
];

/// What the figure draws: the shared grid, and (ω, amplitudes on the grid) per row.
#[derive(Clone, Debug)]
pub struct CascadeData<'a> {
    /// Signed f/ω of every bin, ascending.
    pub freq_over_omega: &'a [f64],
    /// (ω, amplitude per bin), one per ω of the branch.
    pub rows: Vec<(f64, &'a [f64])>,
    /// Which sweep the rows follow ("up", "down").
    pub branch: &'a str,
    /// The cursor's ω, drawn as a grey line when inside the rows' range.
    pub cursor: Option<f64>,
}

/// The top decade D = ⌈log₁₀ max A⌉ of the positive finite amplitudes (None if there are none).
pub fn top_decade<'a>(rows: impl Iterator<Item = &'a [f64]>) -> Option<i32> {
    let max = rows
        .flatten()
        .copied()
        .filter(|a| a.is_finite() && *a > 0.0)
        .fold(0.0, f64::max);
    (max > 0.0).then(|| max.log10().ceil() as i32)
}

/// The shade of amplitude `a` under the top decade `top`: l − 1 for 10^{top−l} ≤ a < 10^{top−l+1}
/// (l = 1…[`CASCADE_DECADES`]), None below.
pub fn shade_of(a: f64, top: i32) -> Option<usize> {
    if !(a.is_finite() && a > 0.0) {
        return None;
    }
    // l = ⌈top − log₁₀ a⌉; the largest amplitude may sit on 10^top itself (l = 0): the top shade.
    let l = (f64::from(top) - a.log10()).ceil().max(1.0);
    (l <= CASCADE_DECADES as f64).then(|| l as usize - 1)
}

/// 10^k as text: "10⁻³", "1" for k = 0, "10" for k = 1.
fn power_of_ten(k: i32) -> String {
    match k {
        0 => "1".into(),
        1 => "10".into(),
        _ => {
            let digits: String = k
                .to_string()
                .chars()
                .map(|c| match c {
                    '-' => '⁻',
                    d => "⁰¹²³⁴⁵⁶⁷⁸⁹"
                        .chars()
                        .nth(d.to_digit(10).unwrap_or(0) as usize)
                        .unwrap_or('⁰'),
                })
                .collect();
            format!("10{digits}")
        }
    }
}

/// The strokes of one row: per shade, the runs of bins of that shade as (x from, x to).
fn runs(freq: &[f64], amplitude: &[f64], top: i32) -> Vec<(usize, f64, f64)> {
    let half = freq
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min)
        / 2.0;
    let half = if half.is_finite() { half } else { 0.5 };
    let mut out: Vec<(usize, f64, f64)> = Vec::new();
    let mut last: Option<(usize, usize)> = None; // (shade, index of the run's last bin)
    for (i, (&f, &a)) in freq.iter().zip(amplitude).enumerate() {
        if f.abs() > SPECTRUM_F_MAX + half {
            continue;
        }
        let Some(s) = shade_of(a, top) else {
            last = None;
            continue;
        };
        match (last, out.last_mut()) {
            (Some((ls, li)), Some(run)) if ls == s && li + 1 == i => run.2 = f + half,
            _ => out.push((s, f - half, f + half)),
        }
        last = Some((s, i));
    }
    out
}

/// A dashed vertical reference line at f/ω = `x` over ω in `range`.
fn vertical(x: f64, range: (f64, f64), label: Option<&str>, colour: Rgb) -> Series {
    Series {
        label: label.map(str::to_string),
        points: vec![(x, range.0), (x, range.1)],
        mark: Mark::Line {
            width: 3,
            dashed: true,
        },
        colour,
    }
}

/// The canvas size of the figure.
const SIZE: (u32, u32) = (1500, 1300);

/// The cascade's one panel.
pub fn cascade_panel(c: &CascadeData) -> Panel {
    let omegas = c.rows.iter().map(|r| r.0);
    let (lo, hi) = omegas
        .clone()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), w| {
            (a.min(w), b.max(w))
        });
    let (lo, hi) = if lo <= hi { (lo, hi) } else { (0.0, 1.0) };
    let n = c.rows.len().max(1);
    let step = if n > 1 {
        (hi - lo) / (n - 1) as f64
    } else {
        0.1
    };
    let range = (lo - step / 2.0, hi + step / 2.0);
    // About two thirds of the canvas height is the plot: each row a stroke at least that tall.
    let width = ((f64::from(SIZE.1) * 0.7 / n as f64).ceil() as u32).clamp(1, 60);
    let top = top_decade(c.rows.iter().map(|r| r.1)).unwrap_or(0);
    let mut series: Vec<Series> = (0..CASCADE_DECADES)
        .rev()
        .map(|l| Series {
            label: Some(format!(
                "{} ≤ A < {}",
                power_of_ten(top - l as i32 - 1),
                power_of_ten(top - l as i32)
            )),
            // A legend sample only; the strokes follow as unlabelled series.
            points: Vec::new(),
            mark: Mark::Line {
                width: 14,
                dashed: false,
            },
            colour: CASCADE_SHADES[l],
        })
        .collect();
    for &(omega, amplitude) in &c.rows {
        for (s, x0, x1) in runs(c.freq_over_omega, amplitude, top) {
            series.push(Series {
                label: None,
                points: vec![(x0, omega), (x1, omega)],
                mark: Mark::Line {
                    width,
                    dashed: false,
                },
                colour: CASCADE_SHADES[s],
            });
        }
    }
    series.push(vertical(1.0, range, Some("±1× synchronous"), VERMILION));
    series.push(vertical(-1.0, range, None, VERMILION));
    series.push(vertical(0.5, range, Some("±½× subsynchronous"), ORANGE));
    series.push(vertical(-0.5, range, None, ORANGE));
    if let Some(w) = c.cursor.filter(|w| (range.0..=range.1).contains(w)) {
        series.push(Series {
            label: Some(format!("cursor ω = {}", short(w, 3))),
            points: vec![(-SPECTRUM_F_MAX, w), (SPECTRUM_F_MAX, w)],
            mark: Mark::Line {
                width: 2,
                dashed: true,
            },
            colour: GREY,
        });
    }
    Panel {
        title: format!(
            "Full-spectrum cascade, {} branch · amplitude A of z = x + iy (white: A < {})",
            c.branch,
            power_of_ten(top - CASCADE_DECADES as i32)
        ),
        x: Axis::linear(
            "f / (ω/2π): backward whirl < 0 < forward whirl",
            -SPECTRUM_F_MAX,
            SPECTRUM_F_MAX,
        ),
        y: Axis::linear("ω", range.0, range.1),
        series,
        legend: LegendAt::UpperRight,
        equal_scale: false,
    }
}

/// The cascade as a figure with its caption.
pub fn cascade(c: &CascadeData, periods: usize, provenance: &[String]) -> Figure {
    let what = format!(
        "Full-spectrum cascade over speed: at each ω of the {} continuation sweep, the spectrum \
         of z = x + iy over {periods} forcing periods from the sweep's settled state there (Hann \
         window, centre removed), forward whirl at positive and backward at negative multiples \
         of ω/2π; shade: decade of the amplitude.",
        c.branch
    );
    Figure {
        panels: vec![cascade_panel(c)],
        columns: 1,
        size: SIZE,
        caption: std::iter::once(what)
            .chain(provenance.iter().cloned())
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shades_are_decades_below_the_top() {
        assert_eq!(top_decade([&[0.3, 0.02][..]].into_iter()), Some(0));
        assert_eq!(shade_of(0.3, 0), Some(0));
        assert_eq!(shade_of(0.05, 0), Some(1));
        assert_eq!(shade_of(1e-4, 0), Some(3));
        assert_eq!(shade_of(0.99e-4, 0), None);
        assert_eq!(shade_of(0.0, 0), None);
        assert_eq!(power_of_ten(-3), "10⁻³");
        assert_eq!(power_of_ten(-12), "10⁻¹²");
    }

    #[test]
    fn runs_join_neighbouring_bins_of_one_shade_and_skip_faint_ones() {
        let f = [-1.0, -0.5, 0.5, 1.0, 1.5];
        let a = [0.5, 0.4, 1e-9, 0.05, 0.06];
        let r = runs(&f, &a, 0);
        assert_eq!(r, vec![(0, -1.25, -0.25), (1, 0.75, 1.75)]);
    }

    #[test]
    fn the_panel_has_the_reference_lines_and_a_stroke_per_run() {
        let f = [-1.0, -0.5, 0.5, 1.0];
        let rows = [[0.0, 0.0, 0.0, 0.2], [0.0, 0.01, 0.0, 0.3]];
        let c = CascadeData {
            freq_over_omega: &f,
            rows: vec![(2.0, &rows[0][..]), (3.0, &rows[1][..])],
            branch: "up",
            cursor: Some(2.0),
        };
        let p = cascade_panel(&c);
        let labels: Vec<&str> = p.series.iter().filter_map(|s| s.label.as_deref()).collect();
        assert!(labels.contains(&"±1× synchronous") && labels.contains(&"±½× subsynchronous"));
        assert!(labels.contains(&"10⁻¹ ≤ A < 1"));
        let strokes: Vec<_> = p
            .series
            .iter()
            .filter(|s| s.label.is_none() && s.points.len() == 2 && s.points[0].1 == s.points[1].1)
            .filter(|s| s.colour != VERMILION && s.colour != ORANGE)
            .collect();
        assert_eq!(strokes.len(), 3, "1× at both ω, −½× at ω = 3");
        assert_eq!(p.x.range, (-SPECTRUM_F_MAX, SPECTRUM_F_MAX));
        assert_eq!(p.y.range, (1.5, 3.5));
    }
}
