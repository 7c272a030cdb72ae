//! The time series at the cursor end to end: `render time` at the paper's low speed (contact the
//! whole period: every column marked), `figure time` writing its SVG, and the shaded intervals
//! checked against the samples' own r (inside a contact interval r ≥ 1, outside r ≤ 1) and
//! against the contact fraction the integrator's events give.

mod common;

use common::{binary, ok};
use rubscope::analysis::sweep::Direction;
use rubscope::preset::Preset;
use rubscope::session::drive::{Needs, compute};
use rubscope::session::figures;

#[test]
fn at_the_papers_low_speed_every_column_is_in_contact() {
    // ω = 2.5: gravity presses the rotor into the stator, r > 1 all period (issue 22).
    let out = ok(
        &[],
        &[
            "render", "time", "--omega", "2.5", "--width", "80", "--height", "24",
        ],
    );
    let first = out.lines().next().unwrap_or_default();
    assert!(
        first.contains("Time series") && first.contains("contact 100.0%"),
        "{out}"
    );
    let row = out
        .lines()
        .find(|l| l.contains("contact│"))
        .unwrap_or_else(|| panic!("no contact row:\n{out}"));
    let marks: String = row.split('│').nth(2).unwrap_or_default().to_string();
    assert!(
        !marks.is_empty() && marks.chars().all(|c| c == '━'),
        "{row}\n{out}"
    );
}

#[test]
fn the_shaded_intervals_agree_with_the_samples_and_the_contact_fraction() {
    let mut preset = Preset::default();
    preset.model.omega = 3.6;
    let needs = Needs {
        analysis: true,
        ..Needs::default()
    };
    let session = compute(preset, Some(Direction::Up), needs).expect("the analysis");
    let ts = figures::time_series(&session).expect("the time series");
    assert!((ts.periods - 4.0).abs() < 1e-9, "{}", ts.periods);
    assert!(!ts.contact.is_empty(), "ω = 3.6 rubs (partial rub)");
    // Samples well inside an interval touch the stator, samples well outside do not (a margin
    // of 10⁻⁴ period at the ends: the samples are the dense output, the ends the events').
    let margin = 1e-4;
    let inside = |t: f64| {
        ts.contact
            .iter()
            .any(|&(a, b)| t > a + margin && t < b - margin)
    };
    let outside = |t: f64| {
        ts.contact
            .iter()
            .all(|&(a, b)| t < a - margin || t > b + margin)
    };
    let (mut n_in, mut n_out) = (0, 0);
    for s in &ts.samples {
        let (t, r) = (s[0], s[3]);
        if inside(t) {
            n_in += 1;
            assert!(
                r >= 1.0 - 1e-9,
                "r = {r} at t/T = {t}, inside a contact interval"
            );
        } else if outside(t) {
            n_out += 1;
            assert!(
                r <= 1.0 + 1e-9,
                "r = {r} at t/T = {t}, outside every contact interval"
            );
        }
    }
    assert!(n_in > 0 && n_out > 0, "{n_in} inside, {n_out} outside");
    // A period-1 motion: the share of the window in contact is the fraction over all the
    // recorded periods.
    let share: f64 = ts.contact.iter().map(|(a, b)| b - a).sum::<f64>() / ts.periods;
    let fraction = ts.stats.contact_fraction;
    assert!((share - fraction).abs() < 5e-3, "{share} vs {fraction}");
    // The title's share is the window's.
    assert_eq!(ts.window_contact_share(), share);
    assert!(
        ts.contact_words()
            .starts_with(&format!("contact {:.1}%", 100.0 * share))
    );
}

#[test]
fn figure_time_writes_four_stacked_axes() {
    let dir = std::env::temp_dir().join(format!("rubscope-time-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("time.svg");
    let out = binary()
        .args(["figure", "time", "-o"])
        .arg(&path)
        .output()
        .expect("the binary runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(
        svg.starts_with("<svg") || svg.starts_with("<?xml"),
        "{}",
        &svg[..80]
    );
    assert!(svg.contains("Time series at ω = 3.6"));
    assert_eq!(svg.matches("t / T (forcing periods)").count(), 1);
    let _ = std::fs::remove_dir_all(&dir);
}
