//! The rub regime along the ω axis of a sweep: runs of consecutive steps with one regime and
//! one sense of whirl, for the band under the bifurcation diagram. The explorer's band rows and
//! the figure's strips draw the same runs.

pub use crate::analysis::rub::RegimeRun;
use crate::analysis::rub::{RubRegime, Whirl};
use crate::session::store::Branch;

/// The runs of `branch`'s computed steps, in ω order. Steps not yet computed break a run.
pub fn regime_runs(branch: &Branch) -> Vec<RegimeRun> {
    let mut steps: Vec<(f64, RubRegime, Whirl)> = branch
        .steps
        .iter()
        .flatten()
        .filter(|s| s.contact.periods > 0.0)
        .map(|s| (s.omega, s.contact.regime, s.contact.whirl))
        .collect();
    steps.sort_by(|a, b| a.0.total_cmp(&b.0));
    let spacing = grid_spacing(branch);
    let mut runs: Vec<RegimeRun> = Vec::new();
    let mut last_omega = f64::NEG_INFINITY;
    for (omega, regime, whirl) in steps {
        let adjacent = omega - last_omega <= 1.5 * spacing;
        match runs.last_mut() {
            Some(run) if adjacent && run.regime == regime && run.whirl == whirl => {
                run.to = omega + 0.5 * spacing;
            }
            _ => runs.push(RegimeRun {
                from: omega - 0.5 * spacing,
                to: omega + 0.5 * spacing,
                regime,
                whirl,
            }),
        }
        last_omega = omega;
    }
    runs
}

/// The run at ω, if any.
pub fn run_at(runs: &[RegimeRun], omega: f64) -> Option<&RegimeRun> {
    runs.iter().find(|r| omega >= r.from && omega < r.to)
}

/// Whether a run over ω ∈ [a, b) whirls backward (a band column shows it however narrow the
/// run: a backward whirl is flagged wherever it appears).
pub fn backward_within(runs: &[RegimeRun], (a, b): (f64, f64)) -> bool {
    runs.iter().any(|r| r.backward() && r.from < b && r.to > a)
}

/// The grid step of `branch` (the smallest gap between its computed steps' ω), or 0 with fewer
/// than two.
fn grid_spacing(branch: &Branch) -> f64 {
    let omegas: Vec<f64> = branch.steps.iter().flatten().map(|s| s.omega).collect();
    let gap = omegas
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .filter(|d| *d > 0.0)
        .fold(f64::INFINITY, f64::min);
    if gap.is_finite() { gap } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::contact::ContactStats;
    use crate::analysis::poincare::Periodicity;
    use crate::analysis::sweep::Direction;
    use crate::session::store::StepInfo;

    fn branch(labels: &[Option<(RubRegime, Whirl)>]) -> Branch {
        let mut b = Branch::new(Direction::Up, labels.len());
        for (i, label) in labels.iter().enumerate() {
            b.steps[i] = label.map(|(regime, whirl)| StepInfo {
                omega: 2.0 + 0.1 * i as f64,
                periodicity: Periodicity::Period(1),
                start: [0.0; 4],
                end: [0.0; 4],
                points: Vec::new(),
                contact: ContactStats {
                    periods: 1.0,
                    regime,
                    whirl,
                    ..Default::default()
                },
            });
        }
        b
    }

    #[test]
    fn runs_merge_neighbours_of_one_label_and_break_at_changes_and_gaps() {
        use RubRegime::*;
        use Whirl::*;
        let b = branch(&[
            Some((RestingContact, Mixed)),
            Some((RestingContact, Mixed)),
            Some((PartialRub, Forward)),
            Some((PartialRub, Backward)),
            None,
            Some((PartialRub, Backward)),
        ]);
        let runs = regime_runs(&b);
        let spans: Vec<(f64, f64, RubRegime, bool)> = runs
            .iter()
            .map(|r| (r.from, r.to, r.regime, r.backward()))
            .collect();
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert_eq!(spans.len(), 4, "{spans:?}");
        assert!(close(spans[0].0, 1.95) && close(spans[0].1, 2.15));
        assert_eq!(spans[0].2, RestingContact);
        assert!(close(spans[1].0, 2.15) && close(spans[1].1, 2.25) && !spans[1].3);
        assert!(close(spans[2].0, 2.25) && close(spans[2].1, 2.35) && spans[2].3);
        // The missing step at 2.4 breaks the backward run in two.
        assert!(close(spans[3].0, 2.45) && close(spans[3].1, 2.55) && spans[3].3);
        assert_eq!(run_at(&runs, 2.0).map(|r| r.regime), Some(RestingContact));
        assert!(run_at(&runs, 2.4).is_none());
        assert!(backward_within(&runs, (2.3, 2.31)) && backward_within(&runs, (2.5, 2.6)));
        assert!(!backward_within(&runs, (2.0, 2.2)));
    }
}
