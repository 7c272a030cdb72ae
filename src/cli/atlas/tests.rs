//! Tests of the atlas command's cost estimate and of the periods a cell costs.

use super::*;
use rubscope::analysis::atlas::AtlasGrid;

#[test]
fn the_cost_estimate_scales_with_cells_and_periods_and_divides_by_threads() {
    let base = CostEstimate::new(100, 50, 500, 2);
    assert_eq!(base.cells, 5000);
    assert!((base.cpu_s - 5000.0 * 500.0 / PERIODS_PER_CORE_SECOND).abs() < 1e-9);
    assert!((base.wall_s - base.cpu_s / 2.0).abs() < 1e-9);
    // Linear in the rows, the columns and the periods a cell.
    let ratio = |e: CostEstimate| e.cpu_s / base.cpu_s;
    assert!((ratio(CostEstimate::new(300, 50, 500, 2)) - 3.0).abs() < 1e-12);
    assert!((ratio(CostEstimate::new(100, 500, 500, 2)) - 10.0).abs() < 1e-12);
    assert!((ratio(CostEstimate::new(100, 50, 2000, 2)) - 4.0).abs() < 1e-12);
    // Wall time: the CPU time over the threads that can work at once (one per row).
    assert!((CostEstimate::new(100, 50, 500, 8).wall_s - base.cpu_s / 8.0).abs() < 1e-9);
    let few_rows = CostEstimate::new(3, 50, 500, 8);
    assert_eq!(few_rows.threads, 3);
    assert!((few_rows.wall_s - few_rows.cpu_s / 3.0).abs() < 1e-9);
    assert_eq!(CostEstimate::new(0, 50, 500, 8).threads, 1);
}

#[test]
fn the_periods_a_cell_count_the_class_lambda_and_k() {
    let preset = Preset::default();
    let grid = AtlasGrid {
        x: Axis::parse("--x", "omega=2:6.5:10").unwrap(),
        y: Axis::parse("--y", "mu=0:0.4:3").unwrap(),
    };
    let (s, z) = (preset.sweep, preset.zero_one);
    let class = s.transient_periods + s.record_periods;
    let at = |lyapunov, zero_one| {
        Atlas::of_preset(&preset, grid.clone(), Direction::Up, lyapunov, zero_one)
            .periods_per_cell()
    };
    assert_eq!(at(None, false), class);
    let l = LyapunovSettings {
        intervals: 1000,
        ..LyapunovSettings::default()
    };
    // λ: its transient, then two trajectories over the discarded and averaged intervals.
    assert_eq!(
        at(Some(l), false),
        class + z.transient_periods + 2 * (l.transient_intervals + 1000)
    );
    // K: its transient and L samples four a period.
    assert_eq!(at(None, true), class + z.transient_periods + z.samples / 4);
}

#[test]
fn durations_read_in_their_unit() {
    assert_eq!(duration(45.0), "45 s");
    assert_eq!(duration(12.0 * 60.0), "12 min");
    assert_eq!(duration(3.5 * 3600.0), "3.5 h");
    assert_eq!(duration(41.0 * 86_400.0), "41 days");
}
