//! Figures as files: the SVG is well-formed XML that carries the data (one marker per point, one
//! vertex per sample, after thinning only what the canvas cannot show), the PNG decodes at the
//! canvas size with its text drawn by the embedded font, and `rubscope figure` draws the data the
//! explorer computes, on the explorer's branch.

use std::path::{Path, PathBuf};
use std::process::Output;

use resvg::usvg::roxmltree;
use rubscope::figure::colour::{BLACK, BLUE, GREY, VERMILION};
use rubscope::figure::paper;
use rubscope::figure::{Axis, Figure, FileFormat, LegendAt, Mark, Marker, Panel, Rgb, Series};

mod common;

use common::QUICK;

fn hex(c: Rgb) -> String {
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}

/// The elements of an SVG document, parsed (a parse error fails the test).
struct Svg {
    text: String,
}

impl Svg {
    fn parse(text: String) -> Svg {
        let doc = roxmltree::Document::parse(&text).expect("the SVG is well-formed XML");
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        Svg { text }
    }

    fn read(path: &Path) -> Svg {
        Svg::parse(std::fs::read_to_string(path).expect("the SVG file exists"))
    }

    fn doc(&self) -> roxmltree::Document<'_> {
        roxmltree::Document::parse(&self.text).unwrap()
    }

    /// Circles filled with `colour`.
    fn dots(&self, colour: Rgb) -> usize {
        let c = hex(colour);
        self.doc()
            .descendants()
            .filter(|n| n.has_tag_name("circle") && n.attribute("fill") == Some(c.as_str()))
            .count()
    }

    /// Unfilled circles stroked with `colour`.
    fn rings(&self, colour: Rgb) -> usize {
        let c = hex(colour);
        self.doc()
            .descendants()
            .filter(|n| {
                n.has_tag_name("circle")
                    && n.attribute("stroke") == Some(c.as_str())
                    && n.attribute("fill") == Some("none")
            })
            .count()
    }

    /// Vertex counts of the polylines stroked with `colour`, largest first.
    fn polylines(&self, colour: Rgb) -> Vec<usize> {
        let c = hex(colour);
        let mut v: Vec<usize> = self
            .doc()
            .descendants()
            .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke") == Some(c.as_str()))
            .map(|n| {
                n.attribute("points")
                    .unwrap_or("")
                    .split_whitespace()
                    .count()
            })
            .collect();
        v.sort_unstable_by(|a, b| b.cmp(a));
        v
    }

    /// (cx, cy) of the circles filled with `colour`.
    fn dot_centres(&self, colour: Rgb) -> Vec<(f64, f64)> {
        let c = hex(colour);
        let num = |n: &roxmltree::Node, a| n.attribute(a).and_then(|v| v.parse().ok()).unwrap();
        self.doc()
            .descendants()
            .filter(|n| n.has_tag_name("circle") && n.attribute("fill") == Some(c.as_str()))
            .map(|n| (num(&n, "cx"), num(&n, "cy")))
            .collect()
    }

    /// The vertices of the longest polyline stroked with `colour`.
    fn longest_polyline(&self, colour: Rgb) -> Vec<(f64, f64)> {
        let c = hex(colour);
        self.doc()
            .descendants()
            .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke") == Some(c.as_str()))
            .map(|n| {
                n.attribute("points")
                    .unwrap_or("")
                    .split_whitespace()
                    .map(|p| {
                        let (x, y) = p.split_once(',').unwrap();
                        (x.parse().unwrap(), y.parse().unwrap())
                    })
                    .collect::<Vec<(f64, f64)>>()
            })
            .max_by_key(Vec::len)
            .unwrap_or_default()
    }

    /// All text, one string per text element.
    fn texts(&self) -> Vec<String> {
        self.doc()
            .descendants()
            .filter(|n| n.has_tag_name("text"))
            .map(|n| n.text().unwrap_or("").trim().to_string())
            .collect()
    }

    fn has_text(&self, needle: &str) -> bool {
        self.texts().iter().any(|t| t.contains(needle))
    }

    fn all_text(&self) -> String {
        self.texts().join(" ")
    }
}

/// A test figure: a lattice of `n` separate dots and a sine line of `m` vertices.
fn lattice_and_line(n: usize, m: usize) -> Figure {
    let dots: Vec<(f64, f64)> = (0..n).map(|i| ((i % 10) as f64, (i / 10) as f64)).collect();
    let line: Vec<(f64, f64)> = (0..m)
        .map(|i| {
            let x = 9.0 * i as f64 / (m - 1) as f64;
            (x, 5.0 + 4.0 * (x * 1.3).sin())
        })
        .collect();
    Figure {
        panels: vec![Panel {
            title: "a lattice and a sine".into(),
            x: Axis::linear("x axis", -0.5, 9.5),
            y: Axis::linear("y axis", -0.5, 10.0),
            series: vec![
                Series {
                    label: Some("lattice".into()),
                    points: dots,
                    mark: Mark::Points {
                        marker: Marker::Dot,
                        radius: 4,
                    },
                    colour: BLUE,
                },
                Series {
                    label: Some("sine".into()),
                    points: line,
                    mark: Mark::Line {
                        width: 2,
                        dashed: false,
                    },
                    colour: VERMILION,
                },
            ],
            legend: LegendAt::UpperRight,
            equal_scale: false,
        }],
        columns: 1,
        size: (1200, 900),
        caption: vec!["A caption naming the preset paper.".into()],
    }
}

#[test]
fn an_svg_is_well_formed_and_carries_every_point_and_label() {
    let fig = lattice_and_line(100, 400);
    let (text, drawn) = fig.to_svg().unwrap();
    let svg = Svg::parse(text);
    assert_eq!(drawn.counts, vec![vec![100, 400]]);
    // One dot per lattice point, plus the legend's symbol.
    assert_eq!(svg.dots(BLUE), 100 + 1);
    // The line is one polyline with a vertex per sample (they are > 1 unit apart); the legend's
    // symbol is a two-vertex line.
    assert_eq!(svg.polylines(VERMILION), vec![400, 2]);
    for label in [
        "x axis",
        "y axis",
        "a lattice and a sine",
        "lattice",
        "sine",
        "preset paper",
    ] {
        assert!(svg.has_text(label), "{label} missing: {:?}", svg.texts());
    }
    // Tick labels: 0 … 8 on x at least.
    for t in ["0", "2", "4", "6", "8"] {
        assert!(svg.texts().iter().any(|s| s == t), "tick {t}");
    }
    // Its physical size: 0.1 mm a unit.
    let doc = svg.doc();
    let root = doc.root_element();
    assert_eq!(root.attribute("width"), Some("120.0mm"));
    assert_eq!(root.attribute("viewBox"), Some("0 0 1200 900"));
}

#[test]
fn thinning_drops_only_markers_the_canvas_cannot_tell_apart() {
    // Ten points, each repeated 500 times with jitter far below a canvas unit.
    let mut fig = lattice_and_line(10, 50);
    let pts: Vec<(f64, f64)> = (0..5000)
        .map(|k| ((k % 10) as f64, 1e-6 * (k / 10) as f64))
        .collect();
    fig.panels[0].series[0].points = pts;
    let (text, drawn) = fig.to_svg().unwrap();
    assert_eq!(drawn.counts[0][0], 10);
    assert_eq!(Svg::parse(text).dots(BLUE), 10 + 1);
    // Points outside the axes are not drawn (and not counted).
    fig.panels[0].series[0].points = vec![(100.0, 1.0), (1.0, -50.0), (1.0, 1.0)];
    assert_eq!(fig.to_svg().unwrap().1.counts[0][0], 1);
}

/// (width, height, RGBA pixels) of a PNG file's bytes.
fn decode_png(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::ALPHA);
    let mut reader = decoder.read_info().expect("a PNG header");
    let mut buf = vec![0; reader.output_buffer_size().expect("a sane size")];
    let info = reader.next_frame(&mut buf).expect("PNG data");
    buf.truncate(info.buffer_size());
    assert_eq!(info.color_type, png::ColorType::Rgba);
    (info.width, info.height, buf)
}

/// Pixels in the rectangle whose colour is within `tol` of `rgb` in every channel.
fn count_pixels(img: &(u32, u32, Vec<u8>), area: (u32, u32, u32, u32), rgb: Rgb, tol: u8) -> usize {
    let (w, _, px) = img;
    let mut n = 0;
    for y in area.1..area.3 {
        for x in area.0..area.2 {
            let i = 4 * (y * w + x) as usize;
            let close = |a: u8, b: u8| a.abs_diff(b) <= tol;
            if close(px[i], rgb.0) && close(px[i + 1], rgb.1) && close(px[i + 2], rgb.2) {
                n += 1;
            }
        }
    }
    n
}

#[test]
fn a_png_decodes_at_the_canvas_size_with_its_text_drawn() {
    let fig = lattice_and_line(100, 400);
    let (bytes, drawn) = fig.to_png().unwrap();
    assert_eq!(drawn.counts, vec![vec![100, 400]]);
    let img = decode_png(&bytes);
    assert_eq!((img.0, img.1), (1200, 900));
    let all = (0, 0, 1200, 900);
    assert!(
        count_pixels(&img, (0, 0, 10, 10), Rgb(255, 255, 255), 0) == 100,
        "white paper"
    );
    // The dots (radius 4: ~50 pixels each) and the line are there in their colours.
    assert!(count_pixels(&img, all, BLUE, 8) > 100 * 30);
    assert!(count_pixels(&img, all, VERMILION, 8) > 1000);
    // Text: the caption strip (below the panel) and the y label column hold dark glyph pixels;
    // without a font they would be blank.
    let caption = count_pixels(&img, (0, 840, 1200, 900), BLACK, 60);
    assert!(caption > 300, "caption text drawn: {caption} dark pixels");
    let ylabel = count_pixels(&img, (0, 200, 60, 700), BLACK, 60);
    assert!(ylabel > 100, "rotated y label drawn: {ylabel} dark pixels");
}

#[test]
fn files_are_written_whole_and_named_by_their_extension() {
    let dir = temp_dir("write");
    let fig = lattice_and_line(20, 30);
    for (name, format) in [("a.svg", FileFormat::Svg), ("b.png", FileFormat::Png)] {
        let path = dir.join(name);
        assert_eq!(FileFormat::of_path(&path), Some(format));
        fig.write(&path, format).unwrap();
        assert!(path.metadata().unwrap().len() > 1000);
    }
    Svg::read(&dir.join("a.svg"));
    decode_png(&std::fs::read(dir.join("b.png")).unwrap());
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "no temporary files left");
    assert_eq!(
        FileFormat::of_path(Path::new("x.PNG")),
        Some(FileFormat::Png)
    );
    assert_eq!(FileFormat::of_path(Path::new("x.pdf")), None);
    let e = fig
        .write(&dir.join("missing/x.svg"), FileFormat::Svg)
        .unwrap_err();
    assert!(e.0.contains("missing/x.svg"), "{e}");
}

#[test]
fn text_with_control_characters_markup_and_bidi_overrides_still_makes_valid_svg_and_png() {
    // What a preset name or description may hold: control characters, markup, U+202E.
    let hostile = "evil\u{1}\u{1b}[31m\u{7} <b>&amp; \u{202E}txt.exe\nend";
    let mut fig = lattice_and_line(3, 3);
    fig.caption = vec![format!("preset {hostile}")];
    fig.panels[0].title = hostile.into();
    fig.panels[0].series[0].label = Some(hostile.into());
    let (text, _) = fig.to_svg().unwrap();
    // Parses as XML (roxmltree refuses control characters) …
    let svg = Svg::parse(text);
    let all = svg.all_text();
    // … with the markup as text, and nothing that is not drawable.
    assert!(all.contains("<b>&amp;"), "{all}");
    assert!(
        !all.chars().any(|c| c.is_control() || c == '\u{202E}'),
        "{all:?}"
    );
    assert!(all.contains("evil\u{FFFD}\u{FFFD}[31m\u{FFFD}"), "{all:?}");
    let (png, _) = fig.to_png().expect("the PNG renders");
    assert_eq!(decode_png(&png).0, fig.size.0);
}

#[test]
fn the_msd_figure_has_its_least_squares_lines_and_k_prime() {
    // M_c(n) = 2 n (diffusion) and M_c(n) bounded: the least-squares slopes are 2 and 0.
    let diffusive: Vec<(f64, f64)> = (1..=400).map(|n| (n as f64, 2.0 * n as f64)).collect();
    let bounded: Vec<(f64, f64)> = (1..=400).map(|n| (n as f64, 1.5)).collect();
    let walk: Vec<(f64, f64)> = (0..300).map(|i| (i as f64, (i as f64).sqrt())).collect();
    let cases = [
        paper::ZeroOneData {
            omega: 4.5,
            c: 0.7,
            pq: &walk,
            mc: &bounded,
            k: 0.0,
        },
        paper::ZeroOneData {
            omega: 5.5,
            c: 0.7,
            pq: &walk,
            mc: &diffusive,
            k: 1.0,
        },
    ];
    let (text, drawn) = paper::msd(&cases, &["from a test".into()])
        .to_svg()
        .unwrap();
    let svg = Svg::parse(text);
    for t in [
        "ω = 4.5: least squares a·n + b, slope a = 0",
        "ω = 5.5: least squares a·n + b, slope a = 2",
        "K′c(400) = 1.12",
        "from a test",
    ] {
        assert!(svg.all_text().contains(t), "{t} missing: {:?}", svg.texts());
    }
    // Panel (a): M_c curves and two fit lines; panel (b): K′_c from n = 2 on.
    assert_eq!(drawn.counts.len(), 2);
    assert_eq!(drawn.counts[1], vec![399, 399]);
    // Both curves are visible: M = 1.5 and M = 2n up to 800 on a log axis (on a linear 0–800
    // axis the bounded one is a line on the floor), each over a decade or more of the height.
    let panel = paper::msd_panel("", &cases);
    assert_eq!(panel.y.scale, rubscope::figure::Scale::Log10);
    let (lo, hi) = panel.y.range;
    assert!(lo <= 1.5 && hi >= 800.0 && hi / 1.5 > 100.0);
    // Each fit line is dashed in its own colour, darker than its curve's, never the same.
    let fits: Vec<&Series> = panel
        .series
        .iter()
        .filter(|s| matches!(s.mark, Mark::Line { dashed: true, .. }))
        .collect();
    assert_eq!(fits.len(), 2);
    assert_ne!(fits[0].colour, fits[1].colour);
    for (fit, curve) in fits.iter().zip(panel.series.iter().step_by(2)) {
        let sum = |c: Rgb| u32::from(c.0) + u32::from(c.1) + u32::from(c.2);
        assert!(sum(fit.colour) < sum(curve.colour), "darker than its curve");
    }
    // The fit of M = 2n lies on it at every drawn vertex.
    assert!(
        fits[1]
            .points
            .iter()
            .all(|p| (p.1 - 2.0 * p.0).abs() < 1e-9 * p.0)
    );
}

/// The centre and radius (canvas units) of a closed polyline meant as a circle, and the largest
/// deviation of a vertex from that radius: a circle drawn with x and y at different scales is an
/// ellipse, and its deviation is a sizeable fraction of the radius.
fn as_circle(vertices: &[(f64, f64)]) -> ((f64, f64), f64, f64) {
    let (xs, ys): (Vec<f64>, Vec<f64>) = vertices.iter().copied().unzip();
    let mid = |v: &[f64]| {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        0.5 * (lo + hi)
    };
    let c = (mid(&xs), mid(&ys));
    let radii: Vec<f64> = vertices
        .iter()
        .map(|p| (p.0 - c.0).hypot(p.1 - c.1))
        .collect();
    let r = radii.iter().sum::<f64>() / radii.len() as f64;
    let off = radii.iter().map(|d| (d - r).abs()).fold(0.0, f64::max);
    (c, r, off)
}

#[test]
fn the_x_y_orbit_has_a_round_clearance_circle_the_orbit_and_its_section() {
    // An ellipse of semi-axes 1.3 and 0.9 sampled 480 times, and three stroboscopic points.
    let xy: Vec<(f64, f64)> = (0..480)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / 480.0;
            (1.3 * t.cos(), 0.9 * t.sin())
        })
        .collect();
    let section = [(1.3, 0.0), (-0.65, 0.78), (-0.65, -0.78)];
    let o = paper::OrbitXyData {
        omega: 3.6,
        xy: &xy,
        section: &section,
        periods: 10,
        periodicity: "period-3".into(),
    };
    let (text, drawn) = paper::orbit_xy(&o, &["from a test".into()])
        .to_svg()
        .unwrap();
    let svg = Svg::parse(text);
    assert_eq!(drawn.counts, vec![vec![241, 480, 3]]);
    // The clearance circle is round: x and y are to the same scale.
    let (c, r, off) = as_circle(&svg.longest_polyline(GREY));
    assert!(r > 200.0 && off < 1.5, "radius {r}, off by {off}");
    // The section's points sit where the circle's scale puts them (canvas y points down).
    let dots = svg.dot_centres(BLACK);
    assert_eq!(dots.len(), 3 + 1, "three points and the legend's");
    for (x, y) in section {
        let want = (c.0 + x * r, c.1 - y * r);
        assert!(
            dots.iter()
                .any(|d| (d.0 - want.0).abs() < 1.5 && (d.1 - want.1).abs() < 1.5),
            "({x}, {y}) not at {want:?}: {dots:?}"
        );
    }
    assert_eq!(svg.polylines(VERMILION)[0], 480);
    for t in [
        "ω = 3.6 · period-3",
        "clearance r = 1",
        "at t₀ + kT",
        "from a test",
    ] {
        assert!(svg.all_text().contains(t), "{t}: {:?}", svg.texts());
    }
}

#[test]
fn the_floquet_figure_marks_each_multiplier_against_the_unit_circle() {
    // A real multiplier at −5 (beyond the plot's reach of 3), a complex pair inside the unit
    // circle and a small real one.
    let mu = [[-5.0, 0.0], [0.5, 0.3], [0.5, -0.3], [0.2, 0.0]];
    let f = paper::FloquetData {
        omega: 4.8,
        period: 2,
        multipliers: &mu,
        stable: false,
        mu_max: 5.0,
        source: "solved by Newton on P^2 at this ω".into(),
    };
    let (text, drawn) = paper::floquet(&f, &["from a test".into()])
        .to_svg()
        .unwrap();
    let svg = Svg::parse(text);
    // The axes Re = 0 and Im = 0, the unit circle, four marks.
    assert_eq!(drawn.counts[0][2..], [241, 4]);
    let (c, r, off) = as_circle(&svg.longest_polyline(BLACK));
    assert!(r > 100.0 && off < 1.5, "radius {r}, off by {off}");
    let dots = svg.dot_centres(VERMILION);
    assert_eq!(dots.len(), 4 + 1, "four multipliers and the legend's");
    // −5 is drawn scaled back to the reach, 3, in its direction.
    for (re, im) in [(-3.0, 0.0), (0.5, 0.3), (0.5, -0.3), (0.2, 0.0)] {
        let want = (c.0 + re * r, c.1 - im * r);
        assert!(
            dots.iter()
                .any(|d| (d.0 - want.0).abs() < 1.5 && (d.1 - want.1).abs() < 1.5),
            "μ = {re} + {im}i not at {want:?}: {dots:?}"
        );
    }
    let all = svg.all_text();
    for t in [
        "ω = 4.8 · period-2 · unstable · |μ|max 5.000",
        "−5.0000",
        "0.5000 − 0.3000i",
        "scaled back",
        "solved by Newton",
    ] {
        assert!(all.contains(t), "{t}: {:?}", svg.texts());
    }
}

/// A fresh, empty directory for one test.
fn temp_dir(tag: &str) -> PathBuf {
    common::fresh_dir("figure", tag)
}

/// A run with the small sizes ([`QUICK`]).
fn rubscope(args: &[&str]) -> Output {
    common::run(QUICK, args)
}

/// The output of a successful run with the small sizes.
fn ok(args: &[&str]) -> String {
    common::ok(QUICK, args)
}

#[test]
fn figure_phase_draws_the_explorers_up_branch_as_svg_and_png() {
    let dir = temp_dir("phase");
    let svg_path = dir.join("phase.svg");
    let png_path = dir.join("phase.png");
    // ω = 3.3: chaotic on the up branch, period-1 from rest; `--omega` as for `orbit`, and the
    // same as `--set omega` (the SVG is checked against `render --set omega=3.3`).
    ok(&[
        "figure",
        "phase",
        "--omega",
        "3.3",
        "-o",
        svg_path.to_str().unwrap(),
    ]);
    ok(&[
        "--set",
        "omega=3.3",
        "figure",
        "phase",
        "-o",
        png_path.to_str().unwrap(),
    ]);
    let svg = Svg::read(&svg_path);
    let shown = ok(&["--set", "omega=3.3", "render", "phase", "--height", "8"]);
    // The explorer tells the not-periodic section apart by λ: chaotic here, and so does the
    // figure's title.
    assert!(shown.contains("chaotic"), "{shown}");
    assert!(svg.has_text("ω = 3.3 · chaotic"), "{:?}", svg.texts());
    // The orbit: the 8 recorded periods of dense samples (960 a period), kept where the path
    // turns and thinned to the canvas; the section: the 8 recorded points.
    let orbit = svg.polylines(VERMILION);
    assert!(orbit[0] > 200 && orbit[0] <= 8 * 960, "{orbit:?}");
    assert_eq!(
        svg.dots(BLACK),
        8 + 1,
        "8 stroboscopic points and the legend's"
    );
    let caption = svg.all_text();
    for t in ["preset paper", "up sweep's state at ω = 3.3", "r", "ṙ"] {
        assert!(caption.contains(t), "{t}: {caption}");
    }
    let img = decode_png(&std::fs::read(&png_path).unwrap());
    assert_eq!((img.0, img.1), (1400, 1050));
    // From rest the orbit is a single loop: period-1.
    let rest = dir.join("rest.svg");
    ok(&[
        "--set",
        "omega=3.3",
        "figure",
        "phase",
        "--branch",
        "rest",
        "-o",
        rest.to_str().unwrap(),
    ]);
    let rest = Svg::read(&rest);
    assert!(rest.has_text("period-1") && rest.all_text().contains("started at rest"));
}

/// The distinct r values of each step of a `sweep --format json` run in `direction`.
fn distinct_points(sweep: &serde_json::Value, direction: &str) -> usize {
    sweep["steps"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| s["direction"] == direction)
        .map(|s| {
            let mut r: Vec<f64> = s["r"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            r.sort_by(f64::total_cmp);
            r.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
            r.len()
        })
        .sum()
}

#[test]
fn figure_bifurcation_draws_every_distinct_point_of_both_sweeps() {
    let dir = temp_dir("bifurcation");
    let path = dir.join("b.svg");
    // Period-1 and period-2 steps: distinct points are far apart on the canvas, so none is
    // thinned (chaotic sections can put two markers on one canvas unit).
    let grid = [
        "--set",
        "sweep.from=4.1",
        "--set",
        "sweep.to=4.7",
        "--set",
        "sweep.steps=7",
        "--set",
        "sweep.transient_periods=300",
    ];
    let mut args = grid.to_vec();
    args.extend(["figure", "bifurcation", "-o", path.to_str().unwrap()]);
    ok(&args);
    let mut args = grid.to_vec();
    args.extend(["sweep", "--format", "json"]);
    let sweep: serde_json::Value = serde_json::from_str(&ok(&args)).unwrap();
    let (up, down) = (
        distinct_points(&sweep, "up"),
        distinct_points(&sweep, "down"),
    );
    assert!(up > 7, "the period-2 steps have two points each: {up}");
    let svg = Svg::read(&path);
    assert_eq!(svg.dots(BLUE), up + 1, "up: dots, and the legend's");
    assert_eq!(
        svg.rings(VERMILION),
        down + 1,
        "down: rings, and the legend's"
    );
    for t in [
        "ω",
        "r at t₀ + kT",
        "up sweep (ω increasing)",
        "down sweep (ω decreasing)",
    ] {
        assert!(svg.has_text(t), "{t}");
    }
}

#[test]
fn figure_paper_writes_figs_2_to_5_from_one_sweep() {
    let dir = temp_dir("paper");
    let grid = ["--set", "sweep.steps=46"]; // Δω = 0.1: 3.6, 4.5, 5.5 are grid points
    let mut args = grid.to_vec();
    args.extend(["figure", "paper", "-o", dir.to_str().unwrap()]);
    ok(&args);
    let fig = |n: u8| Svg::read(&dir.join(format!("fig{n}.svg")));
    let fig3 = fig(3);
    for t in [
        "(a) ω = 3.6",
        "(b) ω = 4.5",
        "(c) ω = 5.5",
        "(d) ω = 3.6",
        "(f) ω = 5.5",
    ] {
        assert!(fig3.has_text(t), "{t}: {:?}", fig3.texts());
    }
    let fig4 = fig(4);
    for t in [
        "(a) ω = 4.5",
        "(b) ω = 5.5",
        "(c)",
        "(d)",
        "least squares a·n + b, slope a =",
        "K′c(n)",
    ] {
        assert!(fig4.has_text(t), "{t}: {:?}", fig4.texts());
    }
    // Fig. 5: one dot per K point; k-sweep on the same grid has as many rows.
    let mut args = grid.to_vec();
    args.extend(["k-sweep"]);
    let rows = ok(&args).lines().count() - 1;
    assert_eq!(rows, 46);
    assert_eq!(fig(5).dots(BLUE), rows);
    assert!(fig(2).dots(BLUE) > 46);
}

#[test]
fn figure_orbit_xy_and_floquet_draw_the_explorers_x_y_and_floquet_views() {
    let dir = temp_dir("orbit-floquet");
    let xy = dir.join("xy.svg");
    // ω = 3.3 on the up branch: not periodic, 8 distinct stroboscopic points (as for phase).
    ok(&[
        "--set",
        "omega=3.3",
        "figure",
        "orbit-xy",
        "-o",
        xy.to_str().unwrap(),
    ]);
    let svg = Svg::read(&xy);
    // The 8 stroboscopic points (those on one canvas unit drawn once) and the legend's, each a
    // sample of the orbit drawn: on its line.
    let dots = svg.dot_centres(BLACK);
    assert!(dots.len() > 2 && dots.len() <= 8 + 1, "{dots:?}");
    let orbit = svg.longest_polyline(VERMILION);
    assert!(orbit.len() > 200, "{}", orbit.len());
    let on_orbit = dots
        .iter()
        .filter(|d| orbit.iter().any(|v| (v.0 - d.0).hypot(v.1 - d.1) <= 1.5))
        .count();
    assert_eq!(on_orbit, dots.len() - 1, "all but the legend's: {dots:?}");
    let (_, r, off) = as_circle(&svg.longest_polyline(GREY));
    assert!(
        off < 1.5,
        "the clearance circle is round: radius {r}, off by {off}"
    );
    assert!(svg.has_text("ω = 3.3 · chaotic"), "{:?}", svg.texts());
    // Period 1 at ω = 4.5 on the up branch: stable, solved at the cursor.
    let fl = dir.join("floquet.svg");
    ok(&[
        "--set",
        "omega=4.5",
        "figure",
        "floquet",
        "-o",
        fl.to_str().unwrap(),
    ]);
    let svg = Svg::read(&fl);
    assert!(
        svg.has_text("ω = 4.5 · period-1 · stable · |μ|max"),
        "{:?}",
        svg.texts()
    );
    assert!(svg.all_text().contains("solved by Newton"));
    // The marks are the multipliers `orbit --floquet` finds there (the same orbit, solved by
    // the same Newton from the same branch), placed by the unit circle's centre and radius.
    let v: serde_json::Value =
        serde_json::from_str(&ok(&["orbit", "--omega", "4.5", "--floquet=json"])).unwrap();
    let (c, r, off) = as_circle(&svg.longest_polyline(BLACK));
    assert!(
        off < 1.5,
        "the unit circle is round: radius {r}, off by {off}"
    );
    let dots = svg.dot_centres(VERMILION);
    assert!(dots.len() <= 4 + 1, "{dots:?}");
    for m in v["multipliers"].as_array().unwrap() {
        let (re, im) = (m[0].as_f64().unwrap(), m[1].as_f64().unwrap());
        assert!(re.hypot(im) < 1.0, "stable at ω = 4.5: {m}");
        let want = (c.0 + re * r, c.1 - im * r);
        assert!(
            dots.iter()
                .any(|d| (d.0 - want.0).abs() < 1.5 && (d.1 - want.1).abs() < 1.5),
            "μ = {m} not at {want:?}: {dots:?}"
        );
    }
}

#[test]
fn figure_refuses_bad_names_formats_and_branches_in_one_line() {
    let dir = temp_dir("errors");
    let file = dir.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let txt = dir.join("x.txt");
    for (args, code, message) in [
        (vec!["figure", "teapot", "-o", "x.svg"], 2, "teapot"),
        (
            vec!["figure", "phase", "-o", txt.to_str().unwrap()],
            2,
            ".svg or .png",
        ),
        (
            vec!["figure", "paper", "-o", file.to_str().unwrap()],
            2,
            "writes a folder",
        ),
        (
            vec!["figure", "k-omega", "--branch", "rest", "-o", "x.svg"],
            2,
            "follows a continuation branch",
        ),
        (
            vec!["--set", "sweep.to=5", "figure", "paper", "-o", "x"],
            2,
            "must contain them",
        ),
        (
            vec!["figure", "k-omega", "--omega", "4", "-o", "x.svg"],
            2,
            "--omega: figure k-omega draws K over the sweep range",
        ),
        (
            vec!["figure", "paper", "--omega", "4", "-o", "x"],
            2,
            "--omega: figure paper draws ω = 3.6, 4.5 and 5.5",
        ),
        (
            vec!["figure", "phase", "--omega", "-1", "-o", "x.svg"],
            2,
            "--omega must be in",
        ),
        (
            vec!["figure", "cascade", "--omega", "3", "-o", "x.svg"],
            2,
            "--omega: figure cascade draws the full spectrum over the sweep range",
        ),
        (
            vec!["figure", "phase", "--full", "-o", "x.svg"],
            2,
            "--full: only figure spectrum has a full spectrum (got figure phase)",
        ),
    ] {
        let out = rubscope(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{args:?}: {stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.contains(message), "{args:?}: {stderr}");
    }
    assert!(!txt.exists());
}

#[test]
fn an_output_into_a_missing_folder_is_refused_before_computing() {
    let missing = std::env::temp_dir().join(format!("rubscope-no-such-dir-{}", std::process::id()));
    let target = missing.join("phase.svg");
    // A transient this long would run for minutes: the refusal must come first.
    let out = rubscope(&[
        "--set",
        "sweep.transient_periods=1000000",
        "figure",
        "phase",
        "-o",
        target.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("does not exist"), "{err}");
    assert!(!missing.exists());
}

/// `figure spectrum --full` is `figure full-spectrum`, byte for byte.
#[test]
fn figure_spectrum_full_is_the_full_spectrum_figure() {
    let dir = temp_dir("full");
    let (a, b) = (dir.join("a.svg"), dir.join("b.svg"));
    for (name, extra, file) in [
        ("spectrum", Some("--full"), &a),
        ("full-spectrum", None, &b),
    ] {
        let mut args = vec![
            "figure",
            name,
            "--branch",
            "rest",
            "-o",
            file.to_str().unwrap(),
        ];
        args.extend(extra);
        let out = rubscope(&args);
        assert!(out.status.success(), "{args:?}: {out:?}");
    }
    let (a, b) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert!(String::from_utf8_lossy(&a).contains("<svg"));
    assert_eq!(a, b);
}
