//! The basin figures (`figure basins`, `figure basin-fractions`): the stacked fractions' layout
//! against direct sums, a synthetic map's pixels against its labels, the sweeps' marks, the
//! colour groups, and the command line (one-line errors, atomic writes, the same data as
//! `rubscope basins`).

mod common;

use std::process::Command;

use rubscope::analysis::basins::fractions::FractionsAt;
use rubscope::analysis::basins::{
    Attractor, AttractorKind, BasinMap, BasinProblem, BasinSettings, Entropy, Slice, SliceAxis,
};
use rubscope::figure::Rgb;
use rubscope::figure::basins::{
    BASIN_COLOURS, DIVERGED, FILL_WIDTH, MARK_OFFSET, Rect, bands, basin_map, columns, fill,
    groups, map_colours, sweep_marks,
};

use common::{failed_in_one_line, fresh_dir, run};

/// An attractor with only what the figures read.
fn attractor(id: u32, kind: AttractorKind, fraction: f64, label: &str) -> Attractor {
    Attractor {
        id,
        kind,
        period: (kind == AttractorKind::Periodic).then_some(1),
        fraction,
        r_min: None,
        r_max: None,
        points: Vec::new(),
        multipliers: None,
        lambda: None,
        slowly_converging: false,
        regime: None,
        whirl: None,
        label: label.into(),
        why: None,
    }
}

fn at(omega: f64, attractors: Vec<Attractor>, followed: &[(&str, u32)]) -> FractionsAt {
    FractionsAt {
        omega,
        attractors,
        followed: followed
            .iter()
            .map(|(n, id)| (n.to_string(), *id))
            .collect(),
    }
}

/// Three ω (unevenly spaced) with two, three and one attractors.
fn run_of_three() -> Vec<FractionsAt> {
    use AttractorKind::*;
    vec![
        at(
            2.0,
            vec![
                attractor(0, Periodic, 0.7, "period-1"),
                attractor(1, Chaotic, 0.3, "chaotic"),
            ],
            &[("up", 0), ("down", 0)],
        ),
        at(
            2.1,
            vec![
                attractor(0, Periodic, 0.2, "period-1"),
                attractor(1, Chaotic, 0.45, "chaotic"),
                attractor(2, Diverged, 0.35, "diverged"),
            ],
            &[("up", 0), ("down", 1)],
        ),
        at(
            2.4,
            vec![attractor(1, Chaotic, 1.0, "chaotic")],
            &[("up", 1), ("down", 1)],
        ),
    ]
}

#[test]
fn the_stacked_bands_fill_each_column_from_zero_to_one() {
    let all = run_of_three();
    let g = groups(&all);
    let b = bands(&all, &g);
    assert_eq!(b.len(), 2 + 3 + 1);
    for (w, a) in all.iter().enumerate() {
        let mut col: Vec<_> = b.iter().filter(|b| b.at == w).collect();
        col.sort_by(|p, q| p.fraction.0.total_cmp(&q.fraction.0));
        assert_eq!(col[0].fraction.0, 0.0, "ω = {}", a.omega);
        for pair in col.windows(2) {
            assert!((pair[0].fraction.1 - pair[1].fraction.0).abs() < 1e-15);
        }
        assert!((col.last().unwrap().fraction.1 - 1.0).abs() < 1e-12);
        // Each band is its attractor's fraction (they sum to 1 here).
        for band in &col {
            let f = a
                .attractors
                .iter()
                .find(|x| x.id == band.id)
                .unwrap()
                .fraction;
            assert!((band.fraction.1 - band.fraction.0 - f).abs() < 1e-12);
        }
    }
    // Fractions that do not sum to 1 (rounded in a file) are still stacked to 1.
    let mut off = run_of_three();
    off[0].attractors[0].fraction = 0.69;
    let b = bands(&off, &groups(&off));
    let top = b.iter().filter(|b| b.at == 0).map(|b| b.fraction.1);
    assert!((top.fold(0.0, f64::max) - 1.0).abs() < 1e-12);
    // The columns tile the ω axis: half-way between neighbours, the ends by half a spacing.
    let c = columns(&[2.0, 2.1, 2.4]);
    let want = [(1.95, 2.05), (2.05, 2.25), (2.25, 2.55)];
    for (got, want) in c.iter().zip(want) {
        assert!((got.0 - want.0).abs() < 1e-12 && (got.1 - want.1).abs() < 1e-12);
    }
}

#[test]
fn a_filled_rectangle_stays_inside_and_leaves_no_gap() {
    let rect = Rect {
        x: (1.0, 2.0),
        y: (0.0, 0.25),
    };
    // 100 canvas units per data unit at most, so the rectangle is at most 100 × 25 units.
    let scale = (100.0, 100.0);
    let s = fill(rect, Rgb(1, 2, 3), scale);
    let (xs, ys): (Vec<f64>, Vec<f64>) = s.points.iter().copied().unzip();
    let lo = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let max = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    assert!(lo(&xs) >= 1.0 && max(&xs) <= 2.0, "{xs:?}");
    // Across: within 1.5 units (0.015) of the edges, and no farther in.
    assert!((lo(&ys) - 0.015).abs() < 1e-12 && (max(&ys) - 0.235).abs() < 1e-12);
    let mut levels: Vec<f64> = ys.clone();
    levels.dedup();
    for pair in levels.windows(2) {
        let gap = (pair[1] - pair[0]) * scale.1;
        assert!(
            gap > 0.0 && gap <= f64::from(FILL_WIDTH - 1) + 1e-9,
            "{levels:?}"
        );
    }
    // The two free ends reach the rectangle's edges.
    assert_eq!(s.points[0].0, 1.0);
    assert!([1.0, 2.0].contains(&s.points.last().unwrap().0));
}

#[test]
fn the_sweeps_are_marked_on_their_attractors_bands() {
    let all = run_of_three();
    let b = bands(&all, &groups(&all));
    let marks = sweep_marks(&all, &b);
    let band = |w: usize, id: u32| *b.iter().find(|b| b.at == w && b.id == id).unwrap();
    let mid = |w, id| {
        let f = band(w, id).fraction;
        0.5 * (f.0 + f.1)
    };
    let find = |name: &str, omega: f64| {
        marks
            .iter()
            .find(|m| m.0 == name && m.1 == omega)
            .unwrap()
            .2
    };
    // Both on attractor 0 at ω = 2: up above, down below the middle.
    assert!((find("up", 2.0) - (mid(0, 0) + MARK_OFFSET)).abs() < 1e-12);
    assert!((find("down", 2.0) - (mid(0, 0) - MARK_OFFSET)).abs() < 1e-12);
    // Apart at ω = 2.1: each at the middle of its own band.
    assert!((find("up", 2.1) - mid(1, 0)).abs() < 1e-12);
    assert!((find("down", 2.1) - mid(1, 1)).abs() < 1e-12);
    assert_eq!(marks.len(), 6);
}

#[test]
fn one_label_that_never_coexists_shares_a_colour_and_coexisting_ones_never_do() {
    use AttractorKind::*;
    let all = vec![
        at(1.0, vec![attractor(0, Periodic, 1.0, "period-2")], &[]),
        at(
            2.0,
            vec![
                attractor(1, Periodic, 0.5, "period-2"),
                attractor(2, Periodic, 0.3, "period-2"),
                attractor(3, Diverged, 0.2, "diverged"),
            ],
            &[],
        ),
    ];
    let g = groups(&all);
    let of = |id| g.iter().find(|g| g.ids.contains(&id)).unwrap();
    assert_eq!(of(0).ids, vec![0, 1], "0 and 1 never coexist");
    assert_ne!(of(1).colour, of(2).colour);
    assert_eq!(of(1).label, "period-2 (a)");
    assert_eq!(of(2).label, "period-2 (b)");
    assert_eq!(of(3).colour, DIVERGED);
    assert!(BASIN_COLOURS.contains(&of(0).colour));
}

/// A map on the slice (x, ẋ) of `nx × ny` cells labelled by `label(i, j)`, attractors
/// `kinds` (ids in order), no section points.
fn synthetic_map(
    nx: usize,
    ny: usize,
    kinds: &[AttractorKind],
    label: &dyn Fn(usize, usize) -> u32,
) -> BasinMap {
    let slice = Slice {
        x: SliceAxis::parse("--x", &format!("x=-1:1:{nx}")).unwrap(),
        y: SliceAxis::parse("--y", &format!("xdot=-2:2:{ny}")).unwrap(),
        at: [0.0; 4],
    };
    let labels: Vec<u32> = (0..ny)
        .flat_map(|j| (0..nx).map(move |i| (i, j)))
        .map(|(i, j)| label(i, j))
        .collect();
    let attractors = kinds
        .iter()
        .enumerate()
        .map(|(id, &k)| {
            let n = labels.iter().filter(|&&l| l == id as u32).count();
            attractor(id as u32, k, n as f64 / labels.len() as f64, k.name())
        })
        .collect();
    BasinMap {
        problem: BasinProblem {
            params: Default::default(),
            integrator: Default::default(),
            settings: BasinSettings::default(),
            slice,
        },
        labels,
        attractors,
        entropy: Entropy {
            s_b: 0.0,
            s_bb: 0.0,
            box_cells: 5,
            boxes: 0,
            boundary_boxes: 0,
        },
        integrity: Vec::new(),
    }
}

/// (width, height, RGBA pixels) of a PNG file's bytes.
fn decode_png(bytes: &[u8]) -> (usize, usize, Vec<u8>) {
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::ALPHA);
    let mut reader = decoder.read_info().expect("a PNG header");
    let mut buf = vec![0; reader.output_buffer_size().expect("a size")];
    let info = reader.next_frame(&mut buf).expect("PNG data");
    buf.truncate(info.buffer_size());
    (info.width as usize, info.height as usize, buf)
}

#[test]
fn each_cell_of_a_synthetic_map_is_drawn_in_its_attractors_colour() {
    use AttractorKind::*;
    let (nx, ny) = (7, 5);
    // Three attractors and the diverged label in a pattern no row or column repeats.
    let label = |i: usize, j: usize| ((i * 3 + j * j + i * j) % 4) as u32;
    let map = synthetic_map(nx, ny, &[Periodic, Chaotic, Periodic, Diverged], &label);
    let colours = map_colours(&map);
    let mut fig = basin_map(&map, &[]);
    // The cells alone: no legend, no caption (their swatches share the colours).
    fig.caption.clear();
    for s in &mut fig.panels[0].series {
        s.label = None;
    }
    let (png, _) = fig.to_png().unwrap();
    let (w, h, px) = decode_png(&png);
    let rgb = |x: usize, y: usize| {
        let k = 4 * (y * w + x);
        Rgb(px[k], px[k + 1], px[k + 2])
    };
    let ours: Vec<Rgb> = colours.values().copied().collect();
    // The plot is where the attractors' colours are.
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    for y in 0..h {
        for x in 0..w {
            if ours.contains(&rgb(x, y)) {
                (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
            }
        }
    }
    assert!(x1 > x0 + 200 && y1 > y0 + 200, "{x0} {y0} {x1} {y1}");
    let (cw, ch) = ((x1 - x0) as f64 / nx as f64, (y1 - y0) as f64 / ny as f64);
    for j in 0..ny {
        for i in 0..nx {
            // Cell (i, j): y up the page, so row j counts from the bottom.
            let cx = x0 as f64 + (i as f64 + 0.5) * cw;
            let cy = y1 as f64 - (j as f64 + 0.5) * ch;
            let want = colours[&label(i, j)];
            // Its middle and points near its corners (a tenth of the cell in).
            for (dx, dy) in [
                (0.0, 0.0),
                (-0.4, -0.4),
                (0.4, -0.4),
                (-0.4, 0.4),
                (0.4, 0.4),
            ] {
                let (x, y) = ((cx + dx * cw) as usize, (cy + dy * ch) as usize);
                assert_eq!(rgb(x, y), want, "cell ({i}, {j}) at pixel ({x}, {y})");
            }
        }
    }
    // No gap anywhere between cells: away from the frame and its inward ticks, every pixel is
    // an attractor's colour.
    let margin = 22;
    for y in (y0 + margin)..(y1 - margin) {
        for x in (x0 + margin)..(x1 - margin) {
            assert!(
                ours.contains(&rgb(x, y)),
                "pixel ({x}, {y}) is {:?}",
                rgb(x, y)
            );
        }
    }
}

/// The binary with SIGXFSZ ignored and files limited to 512 bytes: a write of more fails.
fn with_small_file_limit(args: &[&str]) -> std::process::Output {
    let mut c = Command::new("sh");
    c.arg("-c")
        .arg("trap '' XFSZ; ulimit -f 1; exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_rubscope"))
        .args(args)
        .env(
            "XDG_CONFIG_HOME",
            std::env::temp_dir().join("rubscope-test-no-config"),
        );
    c.output().expect("sh runs")
}

#[test]
fn a_failed_write_leaves_the_existing_file_as_it_was() {
    let dir = fresh_dir("figure-basins", "atomic");
    for name in ["old.png", "old.svg"] {
        let target = dir.join(name);
        std::fs::write(&target, b"the old figure").unwrap();
        let t = target.to_str().unwrap();
        let args = [
            "figure", "basins", "--omega", "2.5", "--x", "x=-1:1:5", "--y", "y=-1:1:5", "-o", t,
        ];
        let out = with_small_file_limit(&args);
        failed_in_one_line(&out, &args, 1, "cannot write");
        assert_eq!(std::fs::read(&target).unwrap(), b"the old figure");
    }
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 2, "no temporary file is left: {left:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_flags_get_one_line_errors_with_exit_2() {
    let cases: &[(&[&str], &str)] = &[
        (
            &[
                "figure",
                "basin-fractions",
                "--omega",
                "3",
                "--samples",
                "8",
                "-o",
                "x.png",
            ],
            "--omega: figure basin-fractions draws an ω grid",
        ),
        (
            &[
                "figure",
                "basin-fractions",
                "--omega",
                "2.4:2.6:3",
                "-o",
                "x.png",
            ],
            "needs --samples",
        ),
        (
            &["figure", "basin-fractions", "--samples", "8", "-o", "x.png"],
            "needs --omega A:B:N",
        ),
        (
            &[
                "figure",
                "basin-fractions",
                "--omega",
                "2.6:2.4:3",
                "--samples",
                "8",
                "-o",
                "x.png",
            ],
            "A must be below B",
        ),
        (
            &[
                "figure",
                "basin-fractions",
                "--omega",
                "2.4:2.6:1",
                "--samples",
                "8",
                "-o",
                "x.png",
            ],
            "N must be a whole number in 2..=",
        ),
        (
            &[
                "figure",
                "basin-fractions",
                "--omega",
                "2.4:2.6:3",
                "--samples",
                "0",
                "-o",
                "x.png",
            ],
            "--samples must be in 1..=",
        ),
        (
            &[
                "figure",
                "basin-fractions",
                "--omega",
                "2.4:2.6:x",
                "--samples",
                "8",
                "-o",
                "x.png",
            ],
            "--omega",
        ),
        (
            &[
                "figure", "basins", "--omega", "2.5", "--x", "q=0:1:3", "-o", "x.png",
            ],
            "--x: unknown coordinate `q`",
        ),
        (
            &[
                "figure", "basins", "--omega", "2.5", "--x", "y=-1:1:5", "-o", "x.png",
            ],
            "--x and --y are both `y`",
        ),
        (
            &[
                "figure",
                "basins",
                "--omega",
                "2.5",
                "--samples",
                "3",
                "-o",
                "x.png",
            ],
            "--samples: only figure basin-fractions takes it",
        ),
        (
            &["figure", "basins", "--omega", "2:3:4", "-o", "x.png"],
            "--omega A:B:N: only figure basin-fractions draws an ω grid",
        ),
        (
            &["figure", "basins", "--omega", "-1", "-o", "x.png"],
            "--omega must be in",
        ),
        (
            &["figure", "basins", "--omega", "abc", "-o", "x.png"],
            "invalid float literal",
        ),
        (
            &["figure", "basins", "--omega", "2.5", "-o", "x.txt"],
            ".svg or .png",
        ),
        (
            &[
                "figure",
                "basin-fractions",
                "--from-file",
                "f.json",
                "--omega",
                "2:3:3",
                "-o",
                "x.png",
            ],
            "--omega: with --from-file the file says what was computed",
        ),
        (
            &[
                "figure",
                "basin-fractions",
                "--from-file",
                "/no/such/f.json",
                "-o",
                "x.png",
            ],
            "--from-file /no/such/f.json: cannot read it",
        ),
        (
            &["figure", "basins", "--from-file", "f.json", "-o", "x.png"],
            "--from-file: only figure basin-fractions takes it",
        ),
        (
            &["figure", "phase", "--at", "xdot=1", "-o", "x.svg"],
            "--at: only figure basins and basin-fractions takes it",
        ),
    ];
    for (args, message) in cases {
        failed_in_one_line(&run(&[], args), args, 2, message);
    }
    assert!(!std::path::Path::new("x.png").exists());
}

#[test]
fn the_figures_draw_what_rubscope_basins_computes() {
    let dir = fresh_dir("figure-basins", "same");
    let json = dir.join("f.json");
    let svg = dir.join("f.svg");
    let grid = ["--omega", "2.4:2.6:3", "--samples", "8"];
    let mut a = vec!["basins"];
    a.extend(grid);
    a.extend(["--format", "json", "-o", json.to_str().unwrap()]);
    common::ok(&[], &a);
    let mut f = vec!["figure", "basin-fractions"];
    f.extend(grid);
    f.extend(["-o", svg.to_str().unwrap()]);
    common::ok(&[], &f);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let text = std::fs::read_to_string(&svg).unwrap();
    // Every attractor of the run is named in the legend by its label where it is largest.
    let mut best: std::collections::BTreeMap<u64, (f64, String)> = Default::default();
    for at in v["omegas"].as_array().unwrap() {
        for a in at["attractors"].as_array().unwrap() {
            let (id, f) = (a["id"].as_u64().unwrap(), a["fraction"].as_f64().unwrap());
            let label = a["label"].as_str().unwrap().to_string();
            let e = best.entry(id).or_insert((f64::NEG_INFINITY, String::new()));
            if f > e.0 {
                *e = (f, label);
            }
        }
    }
    assert!(!best.is_empty());
    for (id, (_, label)) in &best {
        assert!(
            text.contains(label.as_str()),
            "attractor {id}: {label} not in the legend"
        );
    }
    assert!(text.contains("the up sweep") && text.contains("the down sweep"));
    // Drawn again from the file: the same drawing (only the caption says where it came from).
    let again = dir.join("g.svg");
    common::ok(
        &[],
        &[
            "figure",
            "basin-fractions",
            "--from-file",
            json.to_str().unwrap(),
            "-o",
            again.to_str().unwrap(),
        ],
    );
    let drawing = |svg: &str| -> Vec<String> {
        svg.split('<')
            .filter(|e| e.starts_with("polyline") || e.starts_with("polygon"))
            .map(str::to_string)
            .collect()
    };
    let from_file = std::fs::read_to_string(&again).unwrap();
    assert!(!drawing(&text).is_empty());
    assert_eq!(drawing(&text), drawing(&from_file));
    // The map: its caption carries S_b and S_bb, its PNG decodes at its size.
    let (png, svg) = (dir.join("b.png"), dir.join("b.svg"));
    for file in [&png, &svg] {
        let map = [
            "figure",
            "basins",
            "--omega",
            "2.5",
            "--x",
            "x=-1:1:11",
            "--y",
        ];
        let mut args = map.to_vec();
        args.extend(["y=-1:1:11", "-o", file.to_str().unwrap()]);
        common::ok(&[], &args);
    }
    let (w, h, _) = decode_png(&std::fs::read(&png).unwrap());
    assert!(w > 1000 && h > 1000);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        text.contains("S_b = 0.000") && text.contains("S_bb = 0.000"),
        "one basin"
    );
    assert!(text.contains("100 % of the starts"));
    let _ = std::fs::remove_dir_all(&dir);
}
