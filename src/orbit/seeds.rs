//! The seeds of an orbit family: the settled periodic states of a coarse sweep up and down the
//! continuation range (a stand-in for the analysis sweep engine, which is to replace it).

use super::continuation::ContinuationSettings;
use super::shoot::max_norm_diff;
use super::{OrbitError, OrbitSettings};
use crate::model::{Params, State};
use crate::simulate::{CancelToken, Simulation};

/// Settled periodic states of a coarse sweep up and down the range: (p, state, period).
pub(super) fn sweep_seeds(
    base: &Params,
    cs: &ContinuationSettings,
    os: &OrbitSettings,
    cancel: &CancelToken,
) -> Result<Vec<(f64, State, usize)>, OrbitError> {
    let n = cs.seed_steps;
    let (lo, hi) = cs.range();
    // Seeds only need to be near an orbit (Newton polishes them): a looser tolerance and a
    // short transient from the previous point's state.
    let integ = crate::simulate::IntegratorSettings {
        rtol: os.rtol.max(1e-8),
        atol: os.atol.max(1e-8),
        ..Default::default()
    };
    let sweep = |up: bool| -> Result<Vec<(f64, State, usize)>, OrbitError> {
        let mut out = Vec::new();
        let mut state = crate::model::Rotor::initial_state();
        for i in 0..n {
            let j = if up { i } else { n - 1 - i };
            let p = lo + (hi - lo) * j as f64 / (n - 1) as f64;
            let params = cs.param.with(base, p);
            let mut sim = Simulation::new(&params, &integ, state);
            sim.settle(100, 1e-6, cancel)?;
            let x0 = *sim.state();
            let mut ring = vec![x0];
            for _ in 0..cs.max_period.min(16) {
                sim.run_period(0, |_, _| {})?;
                ring.push(*sim.state());
            }
            state = *sim.state();
            if let Some(k) = (1..ring.len()).find(|&k| max_norm_diff(&ring[k], &x0) < 1e-4) {
                out.push((p, x0, k));
            }
        }
        Ok(out)
    };
    // The two directions are independent: one thread each.
    let (up, down) = rayon::join(|| sweep(true), || sweep(false));
    let mut out = up?;
    out.extend(down?);
    Ok(out)
}
